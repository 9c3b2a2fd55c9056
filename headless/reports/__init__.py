"""The files a run writes: figures, exports (JSON, CSV), snapshots, frames, comparison reports."""
