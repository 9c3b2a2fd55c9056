"""A parameter sweep as a library: the grid, the runs in chunks, the files streamed to disk.

The grid is the product of the swept ranges (the first ``--param`` varies
slowest); variant ``i`` is computed from ``i`` (:class:`Grid`), so a grid of
10^6 variants is never held in memory. Variants run in chunks
(:func:`run_chunk`, a module-level function so pool and Dask workers can
import it); each chunk's rows are formatted on the worker and come back as
text, which :func:`run_study` writes to one part file per chunk in a
``.parts`` folder as chunks finish, in any order. At the end the parts are
concatenated in chunk order into the output files, and the folder removed.
So memory stays flat whatever the number of variants (only the chunks in
flight are held) and the bytes written do not depend on where, in which
order or in how many chunks the variants ran.

Files (in the folder given, normally a staged folder that replaces ``--out``
only when complete):

- ``results.csv``: the tidy table, one row per variant: ``variant``, every
  swept parameter, then every measure (:data:`MEASURES` per robot, and
  ``converged``, ``steps``, ``reasons``); ``results.parquet`` too when pyarrow
  is installed;
- ``shapes.csv``: every point of every final shape (``variant, <params>,
  robot, point, x_um, y_um``), unless ``shapes=False``;
- ``sweep.json``: the grid and per variant its values, convergence, steps,
  stop reasons and (with shapes) final shape.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import shutil
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np

from sim_core import InputError
from sim_core.execution import Executor, Where
from sim_core.files import atomic_write_with
from sim_core.model import ChainState, Scene

if TYPE_CHECKING:
    from sim_core.studies import VariantResult

MEASURES = ("tip_x_um", "tip_y_um", "tip_moved_um", "max_moved_um", "mean_moved_um")
"""Per robot: its last point's final position, how far that point moved, and
the largest and mean distance any of its points moved over the whole scene, um."""

CHUNK_MAX = 2000
"""At most this many variants per chunk: its text (a few MB) is what a worker holds."""
CHUNKS_PER_WORKER = 4
"""At least this many chunks per worker, for load balance and a smooth progress bar."""
IN_PROCESS_BELOW = 2000
"""Grids smaller than this run in this process unless ``--workers`` says otherwise: batched, they
take well under a second (Fig. 2A), less than starting a pool."""
OVERLAY_MAX = 1000
"""At most this many variants (evenly spaced in index) are drawn in the overlay."""


@dataclass(frozen=True)
class ParamRange:
    """One ``--param``: a model parameter and the values it takes."""

    text: str
    name: str
    values: tuple[float | int | str, ...]


class Grid:
    """The product of the ranges; variant ``i``'s values computed from ``i`` (first range slowest)."""

    def __init__(self, ranges: Sequence[ParamRange]) -> None:
        self.names = [r.name for r in ranges]
        self.values = [r.values for r in ranges]
        self.size = math.prod(len(v) for v in self.values)

    def __len__(self) -> int:
        return self.size

    def point(self, index: int) -> dict[str, float | int | str]:
        """The parameter values of variant ``index``."""
        out: dict[str, float | int | str] = {}
        rest = index
        for name, values in zip(reversed(self.names), reversed(self.values)):
            rest, k = divmod(rest, len(values))
            out[name] = values[k]
        return {n: out[n] for n in self.names}


def num(v: float | int | str) -> str:
    """A value as the files write it: ``repr`` of a float (round-trips), an int or a reading name as is."""
    return repr(v) if isinstance(v, float) else str(v)


def csv_cell(text: str) -> str:
    """``text`` quoted for CSV when it needs it."""
    if any(c in text for c in ',"\n\r'):
        return '"' + text.replace('"', '""') + '"'
    return text


def table_header(names: Sequence[str], robots: Sequence[str]) -> str:
    """The header line of ``results.csv`` (robot names prefix the measures when there are several)."""
    per_robot = [m if len(robots) == 1 else f"{r}.{m}" for r in robots for m in MEASURES]
    return ",".join(["variant", *names, "converged", "steps", "reasons", *map(csv_cell, per_robot)]) + "\n"


def shapes_header(names: Sequence[str]) -> str:
    """The header line of ``shapes.csv``."""
    return ",".join(["variant", *names, "robot", "point", "x_um", "y_um"]) + "\n"


@dataclass
class ChunkOut:
    """What one chunk sends back: its files' text, counts, errors and the finals to draw."""

    start: int
    count: int
    table: str
    shapes: str
    entries: str
    stuck: int
    errors: list[tuple[int, str, str, str]]
    kept: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)


def run_chunk(
    scene: Scene,
    names: Sequence[str],
    start: int,
    points: Sequence[dict[str, float | int | str]],
    engine: str,
    shapes: bool,
    keep_every: int,
) -> ChunkOut:
    """Run variants ``start, start + 1, ...`` (their values ``points``) and format their rows.

    This is a worker's task. Bad input in a variant travels back as
    ``(index, where, field, expected)`` (an :class:`InputError` does not
    unpickle: its constructor takes three arguments).
    """
    from sim_core.studies import VariantError, run_scene_variants

    initial = scene.initial_state()
    table: list[str] = []
    shape_rows: list[str] = []
    entries: list[str] = []
    errors: list[tuple[int, str, str, str]] = []
    kept: dict[int, dict[str, np.ndarray]] = {}
    stuck = 0
    ready = _chunk_variants(scene, start, points, errors)
    # One batched call per push over the chunk's variants (bit-identical to one at a time).
    results = run_scene_variants([variant for _, _, variant in ready], engine=engine)
    done: list[tuple[int, dict[str, float | int | str], VariantResult]] = []
    starts: list[ChainState] = []
    for (index, values, variant), res in zip(ready, results):
        if isinstance(res, VariantError):
            errors.append(_variant_error(index, values, res.error))
            continue
        done.append((index, values, res))
        starts.append(initial if "rest_length_um" not in names else variant.initial_state())
    cells = _measure_cells([res.final for _, _, res in done], starts)
    for (index, values, res), measures in zip(done, cells):
        stuck += not res.converged
        row, rows_of_shapes, entry = _variant_rows(index, values, names, res, measures, shapes)
        table.append(row)
        shape_rows += rows_of_shapes
        entries.append(entry)
        if index % keep_every == 0:
            kept[index] = res.final
    return ChunkOut(
        start=start,
        count=len(points),
        table=_lines(table),
        shapes=_lines(shape_rows),
        entries=",".join(entries),
        stuck=stuck,
        errors=errors,
        kept=kept,
    )


def _chunk_variants(
    scene: Scene,
    start: int,
    points: Sequence[dict[str, float | int | str]],
    errors: list[tuple[int, str, str, str]],
) -> list[tuple[int, dict[str, float | int | str], Scene]]:
    """``(index, values, variant scene)`` of the chunk's variants the model accepts; the others'
    errors appended to ``errors``. All at once in the usual case, one at a time (to name each bad
    variant) only when some variant is refused."""
    from sim_core.studies import param_variants

    try:
        variants = param_variants(scene, points)
    except (InputError, ValueError):
        pass
    else:
        return [(index, values, v) for (index, values), v in zip(enumerate(points, start), variants)]
    ready = []
    for index, values in enumerate(points, start):
        try:
            (variant,) = param_variants(scene, [values])
        except InputError as err:  # a ParamError too (its where is empty)
            errors.append(_variant_error(index, values, err))
            continue
        except ValueError as err:
            field_name, _, expected = str(err).partition(": ")
            errors.append((index, f"variant {index} ({_values_text(values)})", field_name, expected))
            continue
        ready.append((index, values, variant))
    return ready


def _lines(rows: list[str]) -> str:
    """``rows`` as text, each line ended by a newline (one join, no string per line)."""
    return "\n".join(rows) + "\n" if rows else ""


def _variant_rows(
    index: int,
    values: dict[str, float | int | str],
    names: Sequence[str],
    res: VariantResult,
    measures: list[str],
    shapes: bool,
) -> tuple[str, list[str], str]:
    """One variant's results.csv row (``measures``: its cells of :func:`_measure_cells`), its
    shapes.csv rows (with ``shapes``) and its sweep.json entry.

    Each coordinate is formatted once (``repr``, which is also what ``json`` writes for a finite
    float; a robot's coordinates in one ``repr`` of their list, one C call) and used in both
    files: the bytes are those of ``json.dumps(entry, separators=(",", ":"))`` and of the
    per-cell join, the rows joined in C (``map`` over ``zip``) instead of one f-string each."""
    head = ",".join([str(index), *(num(values[n]) for n in names)])
    shape_rows: list[str] = []
    finals: list[str] = []
    for robot, pts in res.final.items():
        if shapes:
            cells = _reprs(pts)
            xs, ys = cells[0::2], cells[1::2]
            prefix = f"{head},{csv_cell(robot)}"
            shape_rows += map(",".join, zip(itertools.repeat(prefix), _point_labels(len(xs)), xs, ys))
            pairs = "],[".join(map(",".join, zip(xs, ys)))
            finals.append(json.dumps(robot) + (":[[" + pairs + "]]" if xs else ":[]"))
    reasons = ";".join(res.reasons)
    row = ",".join([head, str(res.converged), str(sum(res.steps)), reasons, *measures])
    given = ",".join(_json_key(k) + _json_value(v) for k, v in values.items())
    entry = (
        f'{{"index":{index},"values":{{{given}}},'
        f'"converged":{"true" if res.converged else "false"},"steps":[{",".join(map(str, res.steps))}],'
        f'"reasons":[{",".join(map(_json_text, res.reasons))}]'
    )
    entry += (',"final_um":{' + ",".join(finals) + "}}") if shapes else "}"
    return row, shape_rows, entry


def _measure_cells(finals: list[dict[str, np.ndarray]], starts: list[ChainState]) -> list[list[str]]:
    """Per variant its :data:`MEASURES` cells, robot after robot (``finals``: its final (n, 2)
    points per robot, um; ``starts``: the state it started from). Variants that share a start
    are computed as one (V, n) array per robot, elementwise and per-row reductions, so each cell
    has the bits of the same computation on the variant alone (a row's max and mean are those of
    the row taken by itself)."""
    out: list[list[str]] = [[] for _ in finals]
    groups: dict[int, list[int]] = {}
    for k, state in enumerate(starts):
        groups.setdefault(id(state), []).append(k)
    for members in groups.values():
        state = starts[members[0]]
        for robot in finals[members[0]]:
            pts = np.stack([finals[k][robot] for k in members])
            moved = np.sqrt(((pts - state.points(robot)) ** 2).sum(axis=2))
            table = [pts[:, -1, 0], pts[:, -1, 1], moved[:, -1], moved.max(axis=1), moved.mean(axis=1)]
            cells = _reprs(np.stack(table, axis=1))
            width = len(table)
            for j, k in enumerate(members):
                out[k] += cells[width * j : width * (j + 1)]
    return out


def _reprs(pts: np.ndarray) -> list[str]:
    """``repr`` of every coordinate of ``pts`` in order (x0, y0, x1, ...): one ``repr`` of the
    list, split (a float's repr never holds ", ")."""
    if pts.size == 0:
        return []
    return repr(pts.ravel().tolist())[1:-1].split(", ")


@functools.lru_cache(maxsize=4)
def _point_labels(count: int) -> list[str]:
    """``"0"`` .. ``str(count - 1)``: the point column of shapes.csv, made once per robot size."""
    return [str(i) for i in range(count)]


@functools.lru_cache(maxsize=64)
def _json_text(text: str) -> str:
    """``json.dumps(text)`` (a reason or a reading name: a handful of distinct values)."""
    return json.dumps(text)


def _json_key(name: str) -> str:
    return _json_text(name) + ":"


def _json_value(v: float | int | str) -> str:
    """``json.dumps(v)``: a finite float's ``repr`` (what json writes), the rest through json."""
    if type(v) is float and math.isfinite(v):
        return repr(v)
    return json.dumps(v)


def _variant_error(
    index: int, values: dict[str, float | int | str], err: InputError
) -> tuple[int, str, str, str]:
    """A variant's bad input as ``(index, where, field, expected)``."""
    where = f"variant {index} ({_values_text(values)})" + (f": {err.where}" if err.where else "")
    return (index, where, err.field, err.expected)


def _values_text(values: dict[str, float | int | str]) -> str:
    return ", ".join(f"{k}={num(v)}" for k, v in values.items())


def chunk_bounds(total: int, workers: int) -> list[tuple[int, int]]:
    """``(start, stop)`` of each chunk: at least CHUNKS_PER_WORKER per worker, at most CHUNK_MAX long;
    in this process (one worker) CHUNK_MAX long, so the batched push gets the most variants a call."""
    per_chunk = total if workers == 1 else math.ceil(total / (workers * CHUNKS_PER_WORKER))
    size = max(1, min(CHUNK_MAX, per_chunk))
    return [(i, min(total, i + size)) for i in range(0, total, size)]


@dataclass
class StudyResult:
    """Summary of a finished sweep (the files are written)."""

    total: int
    stuck: int
    kept: dict[int, dict[str, np.ndarray]]
    files: list[str]
    keep_every: int


ProgressFn = Callable[[int, int], None]


def run_study(
    scene: Scene,
    ranges: Sequence[ParamRange],
    folder: Path,
    *,
    where: Where,
    engine: str = "auto",
    shapes: bool = True,
    on_progress: ProgressFn | None = None,
    executor: Executor | None = None,
    on_started: Callable[[], None] | None = None,
) -> StudyResult:
    """Run the sweep and write its files into ``folder`` (see the module docstring).

    Raises :class:`InputError` for the variant with the lowest index whose
    values the model rejects or whose push cannot start (after every chunk ran,
    so which one is reported does not depend on timing). ``on_started()`` is
    called once the chunks are handed out (see :meth:`Executor.run`).
    """
    grid = Grid(ranges)
    total = len(grid)
    keep_every = max(1, math.ceil(total / OVERLAY_MAX))
    parts = folder / ".parts"
    parts.mkdir(parents=True, exist_ok=True)
    done = stuck = 0
    errors: list[tuple[int, str, str, str]] = []
    kept: dict[int, dict[str, np.ndarray]] = {}
    own = executor is None
    ex = Executor(_local_where(where, total)) if executor is None else executor
    bounds: list[tuple[int, int]] = []

    def tasks() -> Iterator[tuple[Any, ...]]:
        # Built one at a time as workers free up: a chunk's values exist only while it is in flight.
        for a, b in bounds:
            points = [grid.point(i) for i in range(a, b)]
            yield (scene, grid.names, a, points, engine, shapes, keep_every)

    try:
        if own:
            ex.__enter__()
        bounds += chunk_bounds(total, ex.parallel_workers())
        _warm_before_fork(scene, engine, where, ex)
        for k, out in ex.run(run_chunk, tasks(), on_started):
            _write_parts(parts, k, out, shapes)
            done += out.count
            stuck += out.stuck
            errors += out.errors
            kept.update(out.kept)
            if on_progress is not None:
                on_progress(done, total)
    except BaseException:
        if own:
            ex.close(cancel=True)
        raise
    else:
        if own:
            ex.close()
    if errors:
        raise InputError(*min(errors)[1:])
    files = _merge_parts(folder, scene, ranges, grid, len(bounds), shapes)
    return StudyResult(total=total, stuck=stuck, kept=kept, files=files, keep_every=keep_every)


def _local_where(where: Where, total: int) -> Where:
    """``where`` for a pool this study makes itself: a small grid runs in this process."""
    if where.workers is None and not where.on_dask and total < IN_PROCESS_BELOW:
        # Batched, a small grid takes less time here than forking workers and sending chunks.
        return replace(where, workers=1)
    return where


def _warm_before_fork(scene: Scene, engine: str, where: Where, ex: Executor) -> None:
    """Load the batched kernel once here, before local workers fork: they inherit it."""
    if not where.on_dask and ex.parallel_workers() > 1:
        from sim_core.studies import warm_up_batched

        warm_up_batched(scene.params, engine)


def _write_parts(parts: Path, k: int, out: ChunkOut, shapes: bool) -> None:
    # One part file per chunk, named by its place: the merge is in grid order.
    (parts / f"{k:08d}.table").write_text(out.table, encoding="utf-8")
    (parts / f"{k:08d}.json").write_text(out.entries, encoding="utf-8")
    if shapes:
        (parts / f"{k:08d}.shapes").write_text(out.shapes, encoding="utf-8")


def _merge_parts(
    folder: Path, scene: Scene, ranges: Sequence[ParamRange], grid: Grid, n_chunks: int, shapes: bool
) -> list[str]:
    """Merge the chunks' part files into the study's files (then remove them); their names."""
    parts = folder / ".parts"
    robots = [r.name for r in scene.initial_state().robots]
    # Each merged file is written atomically (temp file, fsync, rename), in the order the
    # sweep always wrote them, the new table last; a full disk names the file.
    files = []
    if shapes:
        _merge(folder / "shapes.csv", shapes_header(grid.names), parts, "shapes", n_chunks)
        files.append("shapes.csv")
    _merge_json(folder / "sweep.json", scene, ranges, parts, n_chunks)
    files.append("sweep.json")
    _merge(folder / "results.csv", table_header(grid.names, robots), parts, "table", n_chunks)
    files.insert(0, "results.csv")
    shutil.rmtree(parts)
    if write_parquet(folder / "results.csv", folder / "results.parquet"):
        files.insert(1, "results.parquet")
    return files


def _write_json_head(out: TextIO, scene: Scene, ranges: Sequence[ParamRange]) -> None:
    """Write the start of ``sweep.json`` up to its variants list: exactly the bytes of
    ``json.dumps(doc, separators=(",", ":"))``, but each range's values in blocks,
    so a range of 10^6 values never exists as one string (nor as 10^6 small ones)."""
    head = {"format": "mfcr-sweep", "version": 1, "scene": scene.source, "scene_name": scene.name}
    out.write(json.dumps(head, separators=(",", ":"))[:-1] + ',"params":[')
    for k, r in enumerate(ranges):
        out.write(("," if k else "") + '{"name":' + json.dumps(r.name) + ',"values":[')
        for at in range(0, len(r.values), JSON_BLOCK):
            block = r.values[at : at + JSON_BLOCK]
            out.write(("," if at else "") + ",".join(json.dumps(v) for v in block))
        out.write('],"arg":' + json.dumps(r.text) + "}")
    out.write('],"variants":[')


JSON_BLOCK = 10_000
"""Values written at a time by :func:`_write_json_head`."""


def _merge(target: Path, header: str, parts: Path, kind: str, count: int) -> None:
    def write(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8", newline="") as out:
            out.write(header)
            for k in range(count):
                with (parts / f"{k:08d}.{kind}").open(encoding="utf-8", newline="") as part:
                    shutil.copyfileobj(part, out, 1 << 20)

    atomic_write_with(target, write)


def _merge_json(target: Path, scene: Scene, ranges: Sequence[ParamRange], parts: Path, count: int) -> None:
    atomic_write_with(target, lambda tmp: _write_json(tmp, scene, ranges, parts, count))


def _write_json(path: str, scene: Scene, ranges: Sequence[ParamRange], parts: Path, count: int) -> None:
    with open(path, "w", encoding="utf-8", newline="") as out:
        _write_json_head(out, scene, ranges)
        first = True
        for k in range(count):
            with (parts / f"{k:08d}.json").open(encoding="utf-8") as part:
                text = part.read()
            if not text:
                continue
            if not first:
                out.write(",")
            out.write(text)
            first = False
        out.write("]}\n")


def write_parquet(csv_path: Path, parquet_path: Path) -> bool:
    """Write the table as Parquet too when pyarrow is installed (streamed in batches); True if written."""
    try:
        from pyarrow import csv as pa_csv
        from pyarrow import parquet as pq
    except ImportError:
        return False
    reader = pa_csv.open_csv(str(csv_path))
    with pq.ParquetWriter(str(parquet_path), reader.schema) as writer:
        for batch in reader:
            writer.write_batch(batch)
    return True
