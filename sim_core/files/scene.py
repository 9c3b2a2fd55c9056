"""Scene files: load, validate and save (format ``mfcr-scene``, version 1).

The format is documented in ``docs/scene-format.md``. Loading checks the
whole file before anything runs: every problem is reported as an
:class:`~sim_core.errors.InputError` naming the file and the field. Only
JSON is read (never pickle or eval), so a scene file cannot run code.
"""

from __future__ import annotations

import itertools
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sim_core.errors import InputError, ParamError, shown
from sim_core.model.chain import MIN_LENGTH_FRACTION, resample_polyline
from sim_core.model.params import (
    MATERIAL_FIELDS,
    MAX_COORDINATE_UM,
    PARAM_NAMES,
    ROD_READING,
    Material,
    ModelParams,
)
from sim_core.model.specs import FORMAT, VERSION, PushSpec, RobotSpec, Scene, StressSpec
from sim_core.rod.params import RodInputError, RodParams, rod_from_dict

from .atomic import atomic_write_text
from .json_errors import describe as describe_json_error
from .userfile import MAX_INPUT_MB, read_user_text

VIEW_FIELDS = ("center_um", "span_um")
MAX_NAME_CHARS = 200
"""Longest scene or robot name (it becomes a file or folder name, a CSV cell)."""
IMAGE_FIELDS = ("path", "um_per_px", "origin_um", "size_px")
MAX_POINTS_PER_ROBOT = 2_000_000
"""A robot resampled into more points than this is refused (memory, and time per step)."""


COMPACT_ABOVE_POINTS = 10_000
"""Scenes with more waypoints and polyline points than this are written without indent:
JSON's indented writer is pure Python (seconds per 10^6 points) and triples the size."""


def scene_to_json(scene: Scene) -> str:
    """The scene as file text (JSON, two-space indent, trailing newline; compact for
    very large scenes, see :data:`COMPACT_ABOVE_POINTS`)."""
    size = sum(len(r.polyline_um) for r in scene.robots)
    size += sum(len(s.path_um) for p in scene.pushes for s in p.stress)
    if size > COMPACT_ABOVE_POINTS:
        return json.dumps(scene.to_dict(), separators=(",", ":")) + "\n"
    return json.dumps(scene.to_dict(), indent=2) + "\n"


def save_scene(scene: Scene, path: str | os.PathLike[str]) -> None:
    """Write ``scene`` to ``path`` atomically."""
    atomic_write_text(path, scene_to_json(scene))


def load_scene(path: str | os.PathLike[str], max_mb: float = MAX_INPUT_MB) -> Scene:
    """Read and validate a scene file (at most ``max_mb`` MB); raise :class:`InputError` on any problem."""
    where = str(path)
    text = read_user_text(path, "a scene file (JSON)", max_mb)
    return scene_from_text(text, where)


def scene_from_text(text: str, where: str = "<scene>") -> Scene:
    """Parse and validate scene JSON text; ``where`` names it in errors."""
    data = parse_json(text, where)
    scene = scene_from_dict(data, where)
    return scene


def parse_json(text: str, where: str) -> Any:
    """JSON without duplicate keys; syntax errors name the line.

    ``NaN``, ``Infinity`` and ``-Infinity`` (which JSON does not allow) are
    read as floats on purpose: every value of a scene then goes through its
    field's check, which rejects a non-finite number *naming the field*
    (``model.alpha: expected a finite number, got nan``) instead of only
    saying that the file contains a NaN somewhere.
    """

    def no_constants(name: str) -> Any:
        return float(name)

    def no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in pairs:
            if k in out:
                raise _JsonValueError(f"duplicate key {k!r}")
            out[k] = v
        return out

    try:
        return json.loads(text, parse_constant=no_constants, object_pairs_hook=no_duplicates)
    except _JsonValueError as err:
        raise InputError(where, "", f"invalid JSON: {err}") from None
    except json.JSONDecodeError as err:
        what = "truncated JSON" if err.pos >= len(text.rstrip()) else "invalid JSON"
        line, msg = describe_json_error(text, err)
        raise InputError(where, f"line {line}", f"{what}: {msg}") from None
    except RecursionError:
        raise InputError(where, "", "invalid JSON: nested too deeply") from None
    except ValueError:  # Python refuses integer literals of thousands of digits
        raise InputError(where, "", "invalid JSON: a number too long to read (thousands of digits)") from None


class _JsonValueError(ValueError):
    pass


class _Checker:
    """Field-by-field validation with messages that name the field."""

    def __init__(self, where: str) -> None:
        self.where = where

    def fail(self, field_name: str, expected: str) -> InputError:
        return InputError(self.where, field_name, expected)

    def obj(
        self, value: Any, name: str, allowed: Sequence[str], required: Sequence[str] = ()
    ) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(name, f"expected an object, got {_kind(value)}")
        for key in value:
            if key not in allowed:
                raise self.fail(
                    f"{name}.{key}" if name else key,
                    f"unknown field; expected one of {', '.join(allowed)}",
                )
        for key in required:
            if key not in value:
                raise self.fail(f"{name}.{key}" if name else key, "required field is missing")
        return value

    def number(self, value: Any, name: str, *, positive: bool = False, minimum: float | None = None) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(name, f"expected a number, got {_kind(value)}")
        if isinstance(value, int) and value.bit_length() > 1000:  # float() would overflow
            raise self.fail(name, f"expected a finite number, got {shown(value)}")
        if not math.isfinite(value):
            raise self.fail(name, f"expected a finite number, got {value!r}")
        if positive and not value > 0:
            raise self.fail(name, f"expected a number > 0, got {shown(value)}")
        if minimum is not None and value < minimum:
            raise self.fail(name, f"expected a number >= {minimum:g}, got {shown(value)}")
        return float(value)

    def integer(self, value: Any, name: str, *, minimum: int = 0) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise self.fail(name, f"expected an integer, got {_kind(value)}")
        if value.bit_length() > 62:  # beyond every bound of the format, and of a C long
            raise self.fail(name, f"expected an integer below 2**62, got {shown(value)}")
        if value < minimum:
            raise self.fail(name, f"expected an integer >= {minimum}, got {shown(value)}")
        return int(value)

    def string(self, value: Any, name: str) -> str:
        if not isinstance(value, str):
            raise self.fail(name, f"expected a string, got {_kind(value)}")
        if "\x00" in value:
            raise self.fail(name, "expected text without NUL characters")
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:
            raise self.fail(name, "expected text (found a lone UTF-16 surrogate such as \\ud800)") from None
        return value

    def name(self, value: Any, name: str) -> str:
        """A name (scene, robot): a string without control characters, at most 200 characters."""
        text = self.string(value, name)
        if any(ord(ch) < 32 or 127 <= ord(ch) < 160 for ch in text):
            raise self.fail(name, f"expected a name without control characters, got {shown(text)}")
        if len(text) > MAX_NAME_CHARS:
            raise self.fail(name, f"expected a name of at most {MAX_NAME_CHARS} characters, got {len(text)}")
        return text

    def xy(self, value: Any, name: str) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(name, f"expected a point [x_um, y_um], got {_kind(value)}")
        return (self.coordinate(value[0], f"{name}[0]"), self.coordinate(value[1], f"{name}[1]"))

    def coordinate(self, value: Any, name: str) -> float:
        v = self.number(value, name)
        if abs(v) > MAX_COORDINATE_UM:
            raise self.fail(name, f"expected a coordinate within +-{MAX_COORDINATE_UM:g} um, got {v!r}")
        return v

    def xy_list(self, value: Any, name: str, minimum: int) -> tuple[tuple[float, float], ...]:
        if not isinstance(value, list):
            raise self.fail(name, f"expected a list of points [[x_um, y_um], ...], got {_kind(value)}")
        if len(value) < minimum:
            raise self.fail(name, f"expected at least {minimum} point(s), got {len(value)}")
        fast = _plain_points(value)
        if fast is not None:
            return fast
        return tuple(self.xy(p, f"{name}[{i}]") for i, p in enumerate(value))


def _plain_points(value: list[Any]) -> tuple[tuple[float, float], ...] | None:
    """The points of a long list in one pass when every one is a valid ``[x, y]`` (None
    otherwise, and the point-by-point check then names the first bad one)."""
    if len(value) < 64:
        return None
    number = (int, float)
    if not all(
        type(p) is list and len(p) == 2 and type(p[0]) in number and type(p[1]) in number for p in value
    ):
        return None
    try:
        arr = np.array(value, dtype=np.float64)
    except (OverflowError, ValueError):
        return None
    if not (np.isfinite(arr).all() and np.abs(arr).max() <= MAX_COORDINATE_UM):
        return None
    return tuple(map(tuple, arr.tolist()))


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, str):
        return f"a string ({shown(value[:30])})"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "an object"
    return f"{type(value).__name__} {shown(value)}"


TOP_FIELDS = ("format", "version", "name", "description", "model", "robots", "pushes", "view", "image")
MODEL_FIELDS = (*PARAM_NAMES, "material", "rod")
ROBOT_FIELDS = ("name", "polyline_um", "pinned")
PUSH_FIELDS = ("label", "pins", "stress", "release_step")
STRESS_FIELDS = ("robot", "index", "near_um", "path_um", "path_steps")


def scene_from_dict(data: Any, where: str = "<scene>") -> Scene:
    """Validate a parsed scene (a dict as JSON gives it) and build the :class:`Scene`."""
    c = _Checker(where)
    top = c.obj(data, "", TOP_FIELDS, required=("format", "version", "robots"))
    if top["format"] != FORMAT:
        raise c.fail("format", f"expected {FORMAT!r}, got {shown(top['format'])}")
    if isinstance(top["version"], bool) or top["version"] != VERSION:
        raise c.fail("version", f"expected {VERSION}, got {shown(top['version'])}")
    name = c.name(top.get("name", Path(where).stem or "scene"), "name")
    description = c.string(top.get("description", ""), "description")

    params, material = _model(c, top.get("model", {}))
    rod = _rod(c, top.get("model", {}), params)
    robots = _robots(c, top["robots"], params)
    counts = {r.name: len(resample_polyline(r.polyline_um, params.rest_length_um)[0]) for r in robots}
    pinned_now = {r.name: set(r.pinned) for r in robots}
    raw_pushes = top.get("pushes", [])
    if not isinstance(raw_pushes, list):
        raise c.fail("pushes", f"expected a list of pushes, got {_kind(raw_pushes)}")
    pushes = tuple(
        _push(c, p, f"pushes[{i}]", counts, pinned_now, len(robots)) for i, p in enumerate(raw_pushes)
    )
    view: dict[str, Any] | None = None
    if "view" in top:
        v = c.obj(top["view"], "view", VIEW_FIELDS)
        view = {}
        if "center_um" in v:
            view["center_um"] = list(c.xy(v["center_um"], "view.center_um"))
        if "span_um" in v:
            span = c.number(v["span_um"], "view.span_um", positive=True)
            if not 1e-6 <= span <= 2 * MAX_COORDINATE_UM:
                raise c.fail("view.span_um", f"expected 1e-06 .. {2 * MAX_COORDINATE_UM:g} um, got {span!r}")
            view["span_um"] = span
    image = _image(c, top["image"]) if "image" in top else None
    return Scene(
        params=params,
        robots=robots,
        pushes=pushes,
        name=name,
        description=description,
        material=material,
        view=view,
        image=image,
        rod=rod,
        source=where,
    )


def _image(c: _Checker, raw: Any) -> dict[str, Any]:
    """The ``image`` record: the micrograph's path, scale, origin and size in px."""
    v = c.obj(raw, "image", IMAGE_FIELDS, required=("path", "um_per_px"))
    path = c.string(v["path"], "image.path")
    if not path:
        raise c.fail("image.path", "expected a non-empty file path")
    image: dict[str, Any] = {"path": path}
    s = c.number(v["um_per_px"], "image.um_per_px", positive=True)
    if s > MAX_COORDINATE_UM:
        raise c.fail("image.um_per_px", f"expected at most {MAX_COORDINATE_UM:g} um per px, got {s!r}")
    image["um_per_px"] = s
    image["origin_um"] = list(c.xy(v.get("origin_um", [0.0, 0.0]), "image.origin_um"))
    if "size_px" in v:
        size = v["size_px"]
        if not isinstance(size, list) or len(size) != 2:
            raise c.fail("image.size_px", f"expected [width_px, height_px], got {_kind(size)}")
        image["size_px"] = [c.integer(size[0], "image.size_px[0]", minimum=1),
                            c.integer(size[1], "image.size_px[1]", minimum=1)]
    return image


def _model(c: _Checker, raw: Any) -> tuple[ModelParams, Material | None]:
    m = c.obj(raw, "model", MODEL_FIELDS)
    values: dict[str, Any] = {}
    defaults = ModelParams()
    for key in PARAM_NAMES:
        if key not in m:
            continue
        f = f"model.{key}"
        if key == "reading":
            values[key] = c.string(m[key], f)
        elif key in ("substeps", "max_steps"):
            values[key] = c.integer(m[key], f, minimum=1)
        elif key in ("threshold", "tolerance_um"):
            values[key] = c.number(m[key], f, minimum=0)
        else:
            values[key] = c.number(m[key], f, positive=True)
    material = None
    if "material" in m:
        if "alpha" in m:
            raise c.fail("model.material", "give either model.alpha or model.material, not both")
        mat = c.obj(m["material"], "model.material", MATERIAL_FIELDS, required=MATERIAL_FIELDS)
        material = Material(
            **{
                key: (
                    c.number(mat[key], f"model.material.{key}", minimum=-0.999)
                    if key == "poisson_ratio"
                    else c.number(mat[key], f"model.material.{key}", positive=True)
                )
                for key in MATERIAL_FIELDS
            }
        )
        try:
            alpha = material.alpha(
                values.get("rest_length_um", defaults.rest_length_um),
                values.get("dt_s", defaults.dt_s),
            )
        except ZeroDivisionError:  # A * l * rho underflowed to 0: the formula's alpha is unbounded
            alpha = math.inf
        if not (math.isfinite(alpha) and 0 < alpha <= 1):
            raise c.fail(
                "model.material",
                f"the paper's formula alpha = E/(2(1+nu)) * dt^2 / (2 A l rho) gives alpha = {alpha:.6g}; "
                "expected 0 < alpha <= 1 (change dt_s, area or density, or give model.alpha)",
            )
        values["alpha"] = alpha
    try:
        params = ModelParams(**values)
    except ParamError as err:
        raise err.at(c.where, "model.") from None
    return params, material


def _rod(c: _Checker, model: dict[str, Any], params: ModelParams) -> RodParams | None:
    """The ``model.rod`` block: required under the rod reading, refused under any other."""
    if params.reading != ROD_READING:
        if "rod" in model:
            raise c.fail(
                "model.rod",
                f'a rod block needs model.reading "rod", got {params.reading!r} '
                "(remove the block or change the reading)",
            )
        return None
    if "rod" not in model:
        raise c.fail("model.rod", 'required with model.reading "rod" (bending stiffness, friction)')
    try:
        return rod_from_dict(model["rod"])
    except RodInputError as err:
        raise c.fail(f"model.rod.{err.field}" if err.field else "model.rod", err.expected) from None


def _robots(c: _Checker, raw: Any, params: ModelParams) -> tuple[RobotSpec, ...]:
    if not isinstance(raw, list) or not raw:
        raise c.fail("robots", f"expected a non-empty list of robots, got {_kind(raw)}")
    robots = []
    names: set[str] = set()
    for i, r in enumerate(raw):
        f = f"robots[{i}]"
        r = c.obj(r, f, ROBOT_FIELDS, required=("polyline_um",))
        name = c.name(r.get("name", "robot" if len(raw) == 1 else f"robot{i + 1}"), f"{f}.name")
        if not name:
            raise c.fail(f"{f}.name", "expected a non-empty name")
        if name in names:
            raise c.fail(f"{f}.name", f"expected a unique name, {name!r} is used twice")
        names.add(name)
        poly = c.xy_list(r["polyline_um"], f"{f}.polyline_um", minimum=2)
        length = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(poly))
        rest = params.rest_length_um
        # A cheap count first, so a robot of 10^12 points is refused before any is made; near
        # the limit the resampled points themselves are counted (the end adds one, see
        # resample_polyline), so the limit holds at its exact edge.
        if _point_count(length / rest) > MAX_POINTS_PER_ROBOT + 1:
            raise _too_many_points(c, f, length, rest, _point_count(length / rest))
        try:
            pts, _ = resample_polyline(poly, rest)
        except ValueError:
            raise c.fail(
                f"{f}.polyline_um",
                f"expected a polyline at least {MIN_LENGTH_FRACTION * rest:g} um long "
                "(a millionth of the rest length)",
            ) from None
        if len(pts) > MAX_POINTS_PER_ROBOT:
            raise _too_many_points(c, f, length, rest, len(pts))
        pinned = _indices(c, r.get("pinned", []), f"{f}.pinned", len(pts))
        robots.append(RobotSpec(name, poly, pinned))
    return tuple(robots)


def _point_count(ratio: float) -> float:
    """About how many points :func:`resample_polyline` makes of a robot ``ratio`` rest lengths
    long: one per rest length, the start, and the end when it falls between two."""
    if not ratio < 1e15:
        return ratio
    whole = math.floor(ratio + 1e-9)
    return whole + 1 + (1 if ratio - whole > MIN_LENGTH_FRACTION else 0)


def _too_many_points(c: _Checker, f: str, length: float, rest: float, count: float) -> InputError:
    shown_count = f"{int(count):,}" if count < 1e15 else f"{count:.3g}"
    return c.fail(
        f"{f}.polyline_um",
        f"a {length:.6g} um robot at rest length {rest:g} um would have {shown_count} points; "
        f"expected at most {MAX_POINTS_PER_ROBOT:,} (give a larger model.rest_length_um)",
    )


def _indices(c: _Checker, raw: Any, name: str, count: int) -> tuple[int, ...]:
    if not isinstance(raw, list):
        raise c.fail(name, f"expected a list of point indices, got {_kind(raw)}")
    out = []
    for k, v in enumerate(raw):
        i = c.integer(v, f"{name}[{k}]")
        if i >= count:
            raise c.fail(
                f"{name}[{k}]", f"expected an index 0..{count - 1} (the robot has {count} points), got {i}"
            )
        out.append(i)
    return tuple(sorted(set(out)))


def _push(
    c: _Checker,
    raw: Any,
    f: str,
    counts: dict[str, int],
    pinned_now: dict[str, set[int]],
    n_robots: int,
) -> PushSpec:
    p = c.obj(raw, f, PUSH_FIELDS, required=("stress",))
    label = c.string(p.get("label", ""), f"{f}.label")
    pins = _pins(c, p.get("pins", []), f, counts, pinned_now)
    stress_raw = p["stress"]
    if not isinstance(stress_raw, list) or not stress_raw:
        raise c.fail(f"{f}.stress", f"expected a non-empty list of stress points, got {_kind(stress_raw)}")
    chosen: set[tuple[str, int]] = set()
    stress = [
        _stress(c, entry, f"{f}.stress[{k}]", counts, pinned_now, n_robots, chosen)
        for k, entry in enumerate(stress_raw)
    ]
    release = c.integer(p.get("release_step", 0), f"{f}.release_step")
    return PushSpec(stress=tuple(stress), release_step=release, pins=tuple(pins), label=label)


def _pins(
    c: _Checker, raw_pins: Any, f: str, counts: dict[str, int], pinned_now: dict[str, set[int]]
) -> list[tuple[str, tuple[int, ...]]]:
    """A push's pin changes; updates ``pinned_now`` (robot -> pinned indices from now on)."""
    if not isinstance(raw_pins, list):
        raise c.fail(f"{f}.pins", f"expected a list of {{robot, pinned}} objects, got {_kind(raw_pins)}")
    pins: list[tuple[str, tuple[int, ...]]] = []
    for k, entry in enumerate(raw_pins):
        fe = f"{f}.pins[{k}]"
        e = c.obj(entry, fe, ("robot", "pinned"), required=("robot", "pinned"))
        robot = _robot_name(c, e["robot"], f"{fe}.robot", counts)
        idx = _indices(c, e["pinned"], f"{fe}.pinned", counts[robot])
        pins.append((robot, idx))
        pinned_now[robot] = set(idx)
    return pins


def _stress(
    c: _Checker,
    entry: Any,
    fs: str,
    counts: dict[str, int],
    pinned_now: dict[str, set[int]],
    n_robots: int,
    chosen: set[tuple[str, int]],
) -> StressSpec:
    """One stress point of a push; ``chosen`` holds the push's indexed points so far."""
    s = c.obj(entry, fs, STRESS_FIELDS, required=("path_um",))
    if "robot" in s:
        robot = _robot_name(c, s["robot"], f"{fs}.robot", counts)
    elif n_robots == 1:
        robot = next(iter(counts))
    else:
        raise c.fail(f"{fs}.robot", "required field is missing (the scene has several robots)")
    if ("index" in s) == ("near_um" in s):
        raise c.fail(fs, "expected exactly one of index or near_um")
    index = near = None
    if "index" in s:
        index = c.integer(s["index"], f"{fs}.index")
        if index >= counts[robot]:
            raise c.fail(
                f"{fs}.index",
                f"expected an index 0..{counts[robot] - 1} "
                f"(robot {robot!r} has {counts[robot]} points), got {index}",
            )
        if index in pinned_now[robot]:
            raise c.fail(
                f"{fs}.index", f"point {index} of robot {robot!r} is pinned; a stress point must be free"
            )
        if (robot, index) in chosen:
            raise c.fail(
                f"{fs}.index", f"point {index} of robot {robot!r} is already a stress point of this push"
            )
        chosen.add((robot, index))
    else:
        near = c.xy(s["near_um"], f"{fs}.near_um")
        if len(pinned_now[robot]) >= counts[robot]:
            raise c.fail(f"{fs}.near_um", f"every point of robot {robot!r} is pinned; no free point to push")
    path = c.xy_list(s["path_um"], f"{fs}.path_um", minimum=1)
    steps = _path_steps(c, s["path_steps"], fs, len(path)) if "path_steps" in s else None
    return StressSpec(robot=robot, path_um=path, index=index, near_um=near, path_steps=steps)


def _path_steps(c: _Checker, ps: Any, fs: str, count: int) -> tuple[int, ...]:
    """The time steps at which each of ``count`` waypoints became known (non-decreasing)."""
    if not isinstance(ps, list) or len(ps) != count:
        raise c.fail(f"{fs}.path_steps", f"expected a list of {count} step numbers, one per waypoint")
    if all(type(v) is int for v in ps) and min(ps) >= 0 and max(ps).bit_length() <= 62:
        steps = tuple(ps)  # the common case in one pass (a tracked push of 10^6 rows)
    else:
        steps = tuple(c.integer(v, f"{fs}.path_steps[{j}]") for j, v in enumerate(ps))
    if any(b < a for a, b in itertools.pairwise(steps)):
        raise c.fail(f"{fs}.path_steps", "expected non-decreasing step numbers")
    return steps


def _robot_name(c: _Checker, value: Any, f: str, counts: dict[str, int]) -> str:
    name = c.string(value, f)
    if name not in counts:
        robots = ", ".join(counts)
        raise c.fail(f, f"expected the name of a robot of this scene ({robots}), got {shown(name)}")
    return name
