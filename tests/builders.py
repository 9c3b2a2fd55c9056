"""Scenes, robots and error lines for the tests: one set of builders instead of one per file.

A scene file is a JSON object; :func:`scene_dict` writes its header (``format``,
``version``) and only the parts a test gives, in the order a saved file has them
(name, model, robots, pushes), so a test that leaves a part out still exercises
the loader's default for it. :func:`scene` loads that dict the way a scene file
is loaded; :func:`scene_text` and :func:`write_scene` give it as text or as a file.

Lengths are micrometres (``polyline_um``, ``path_um``), as in the file format.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest

from sim_core.errors import InputError

if TYPE_CHECKING:
    from sim_core.model.specs import Scene

HEADER: dict[str, Any] = {"format": "mfcr-scene", "version": 1}
"""The two fields every scene file starts with (docs/scene-format.md)."""

_UNSET: Any = object()


def robot(polyline_um: Sequence[Sequence[float]], name: str | None = None, **fields: Any) -> dict[str, Any]:
    """A robot entry: its name (when given), its polyline in um, then ``fields`` (``pinned``, ...)."""
    entry: dict[str, Any] = {} if name is None else {"name": name}
    entry["polyline_um"] = [list(p) for p in polyline_um]
    entry.update(fields)
    return entry


def two_robots() -> list[dict[str, Any]]:
    """Robot ``a``, 20 um along y = 0 (points 0..4 at x = 0, 5, .., 20 at the default 5 um
    rest length), and robot ``b``, 10 um along y = 10 (3 points)."""
    return [robot([[0, 0], [20, 0]], "a"), robot([[0, 10], [10, 10]], "b")]


def scene_dict(
    robots: Sequence[Mapping[str, Any]] | None = None,
    pushes: Sequence[Mapping[str, Any]] | None = _UNSET,
    *,
    name: str | None = None,
    model: Mapping[str, Any] | None = None,
    **fields: Any,
) -> dict[str, Any]:
    """A scene file's object: the header, then ``name`` and ``model`` when given, the robots
    (default: one straight 20 um robot), the pushes (default none; ``None`` leaves the field
    out) and any further top-level ``fields``."""
    data: dict[str, Any] = dict(HEADER)
    if name is not None:
        data["name"] = name
    if model is not None:
        data["model"] = model
    data["robots"] = [dict(r) for r in robots] if robots is not None else [robot([[0, 0], [20, 0]])]
    if pushes is _UNSET:
        data["pushes"] = []
    elif pushes is not None:
        data["pushes"] = [dict(p) for p in pushes]
    data.update(fields)
    return data


def scene(*args: Any, where: str | None = None, **kwargs: Any) -> Scene:
    """The scene loaded from :func:`scene_dict` (``where`` names it in error lines)."""
    from sim_core.files.scene import scene_from_dict

    data = scene_dict(*args, **kwargs)
    return scene_from_dict(data) if where is None else scene_from_dict(data, where)


def scene_text(*args: Any, **kwargs: Any) -> str:
    """:func:`scene_dict` as the JSON text of a scene file."""
    return json.dumps(scene_dict(*args, **kwargs))


def write_scene(path: Path, data: Mapping[str, Any]) -> Path:
    """``data`` written to ``path`` as a scene file (JSON); the path, for chaining."""
    path.write_text(json.dumps(data))
    return path


def message(call: Callable[..., object], *args: Any, **kwargs: Any) -> str:
    """The one line a user reads when ``call(*args, **kwargs)`` refuses its input.

    Fails the test when the call returns, or raises anything but an ``InputError``."""
    with pytest.raises(InputError) as info:
        call(*args, **kwargs)
    return str(info.value)


def warm_commands(scratch: Path) -> None:
    """Run a replay and a sweep once in this process, so that every child it forks starts warm
    (imports done, display up); pytest's own SIGINT/SIGTERM handlers are put back after."""
    import signal

    import main
    from tests.conftest import SCENES

    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        for argv in (
            ["replay", str(SCENES / "fig3b.json"), "--engine", "plain"],
            ["sweep", str(SCENES / "fig2a.json"), "--param", "alpha=0.3:0.5:2"],
        ):
            assert main.main([*argv, "--out", str(scratch / argv[0])]) == 0
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)


def figures_as_data() -> None:
    """In a forked child of the file-system harnesses (crash, signal at every step): every
    matplotlib figure is saved as a digest of what it plots instead of a drawn PNG or SVG.

    The file is still written through the same atomic helper (same temporary file, fsync and
    rename, so the same file-system steps are counted), and two figures of different data or
    titles still differ, so a mix of an old and a new output is still seen; only the drawing,
    about 1.5 s of CPU per sweep run (90 % of it) and as much per compare run, is left out. The
    harnesses check the output folder's transaction, not the pictures (tests/draw/ does).
    The figures drawn with the project's own renderer (:mod:`draw.plot_paint`) are digested
    alike: their PNG bytes become a digest of every line's pixels and every text."""
    import hashlib

    import numpy as np
    from matplotlib.figure import Figure

    import draw.plot_paint as plot_paint
    from draw.plot import Plot

    def plot_digest(plot: Plot) -> bytes:
        digest = hashlib.sha256(repr((plot.width, plot.height)).encode())
        for panel in plot.panels:
            for series in panel.series:
                digest.update(np.asarray(series.xy, dtype=np.float64).tobytes())
        for text in plot.texts:
            digest.update(text.text.encode())
        return b"plot " + digest.hexdigest().encode() + b"\n"

    plot_paint.png_bytes = plot_digest  # type: ignore[assignment]

    def savefig(self: Figure, fname: Any, *args: Any, **kwargs: Any) -> None:
        digest = hashlib.sha256(repr(self.get_size_inches()).encode())
        for ax in self.axes:
            digest.update(ax.get_title().encode())
            for line in ax.lines:
                digest.update(np.asarray(line.get_xydata(), dtype=np.float64).tobytes())
            for coll in ax.collections:
                digest.update(np.asarray(coll.get_offsets(), dtype=np.float64).tobytes())
            for text in ax.texts:
                digest.update(text.get_text().encode())
        data = b"figure " + digest.hexdigest().encode() + b"\n"
        if hasattr(fname, "write"):
            fname.write(data)
        else:
            with open(fname, "wb") as fh:
                fh.write(data)

    Figure.savefig = savefig  # type: ignore[method-assign]


CRASH_SAMPLE_SEED = 21
"""The seed of the file-system harnesses' sample of repeated steps (:func:`steps_to_hit`)."""
CRASH_SAMPLE_SHARE = 1 / 3
"""The share of the repeated steps the harnesses still hit, besides every edge."""


def steps_to_hit(calls: Sequence[str]) -> list[int]:
    """The 1-based steps a crash or signal harness hits, from the warm run's ``calls`` (one
    ``"name path"`` per file-system call, in order).

    Every edge: the first and last step; every file opened for writing; every call but fsync,
    replace and unlink (the folders made and removed, the exchange, renames, links); the fsync
    and replace of the journal, the manifest and anything outside the work folder's ``new/``
    (the swap itself and a lone output file); the first and last output file's fsync and
    replace inside ``new/``; the first and last unlink of each run of unlinks (the cleanup).
    What is left repeats an edge's failure path: the fsync and replace of the middle output
    files (the work folder is still dead and has no journal: the old output stays) and the
    middle unlinks of a run (a folder's cleanup: the same state as the unlink before it, one
    file fewer; the same recovery). Of those a seeded sample of :data:`CRASH_SAMPLE_SHARE` is
    hit too (at least one)."""
    import random

    names = [c.partition(" ")[0] for c in calls]
    paths = [c.partition(" ")[2] for c in calls]

    def output_file(i: int) -> bool:  # the fsync or replace of an ordinary file staged in new/
        path = paths[i] if names[i] == "replace" else (paths[i - 1] if names[i - 1 : i] == ["open"] else "")
        return names[i] in ("fsync", "replace") and "/new/" in path and "mfcr-outputs" not in path

    staged = [i for i in range(len(calls)) if output_file(i)]
    first_last = {min((i for i in staged if names[i] == n), default=-1) for n in ("fsync", "replace")}
    first_last |= {max((i for i in staged if names[i] == n), default=-1) for n in ("fsync", "replace")}
    repeated = [i for i in staged if i not in first_last]
    repeated += [i for i in range(1, len(calls) - 1) if names[i - 1] == names[i] == names[i + 1] == "unlink"]
    hit = set(range(len(calls))) - set(repeated)
    if repeated:
        share = max(1, round(len(repeated) * CRASH_SAMPLE_SHARE))
        hit |= set(random.Random(CRASH_SAMPLE_SEED).sample(sorted(repeated), share))
    return sorted(i + 1 for i in hit)


PAPER_PARAMS: dict[str, dict[str, Any]] = {"fig2b-alpha-0.9": {"alpha": 0.9, "substeps": 10}}
"""Where a shipped scene departs from the paper's own parameters: Fig. 2B's alpha 0.9 ships as
its net stand-in, 20 sub-steps at 0.45, because net refuses alpha > 0.5 (docs/scene-format.md)."""


def shipped_scene(name: str, reading: str | None = None) -> Scene:
    """The shipped scene ``assets/scenes/<name>.json``; with ``reading``, under that reading
    instead of the one the file names (``net``), and then with the paper's own parameters
    (:data:`PAPER_PARAMS`) wherever that reading accepts them."""
    from sim_core.files.assets import SCENES_DIR
    from sim_core.files.scene import load_scene

    loaded = load_scene(SCENES_DIR / f"{name}.json")
    if reading is None:
        return loaded
    params = loaded.params.with_changes(reading=reading)
    # A reading that refuses the paper's value (net: alpha 0.9) keeps the stand-in.
    with contextlib.suppress(ValueError):
        params = params.with_changes(**PAPER_PARAMS.get(name, {}))
    return loaded.with_params(params)
