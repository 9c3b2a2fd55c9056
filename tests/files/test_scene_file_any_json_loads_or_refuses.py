"""Property: whatever JSON a scene file holds, loading it gives a scene or an InputError.

Random JSON values (integers of hundreds of digits, non-finite floats, text with
control characters and lone surrogates, deep nesting) are put at random places of
a valid scene, and whole random documents are loaded too. Nothing else may come
out: no OverflowError, UnicodeEncodeError, RecursionError or other traceback.
Derandomized, so a failure is the same on every run.
"""

from __future__ import annotations

import json
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sim_core.errors import InputError
from sim_core.files.scene import scene_from_dict, scene_from_text
from sim_core.model.specs import Scene
from tests.conftest import SCENES

SETTINGS = settings(
    max_examples=600, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)

texts = st.text(st.characters(min_codepoint=0, max_codepoint=0x10FFFF, exclude_categories=()), max_size=40)
numbers = st.one_of(
    st.integers(),
    st.integers(min_value=10**300, max_value=10**420).map(lambda v: v * (-1) ** (v % 2)),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, -1, 2**62, 2**63, 5e-324, 1e308, -0.0]),
)
leaves = st.one_of(st.none(), st.booleans(), numbers, texts)
values = st.recursive(
    leaves,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(texts, inner, max_size=4)),
    max_leaves=12,
)
nasty = st.sampled_from(
    [
        10**400,
        -(10**400),
        2**63,
        "\ud800",
        "a\x00b",
        "\x07bell",
        "\u202e",
        "x" * 300,
        float("nan"),
        -0.0,
        [],
        {},
    ]
)
deep = st.integers(min_value=1, max_value=900).map(lambda n: json.loads("[" * n + "]" * n))

BASE = json.loads((SCENES / "fig3b.json").read_text())


def places(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path (keys and indices) into ``doc``."""
    out = [prefix]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += places(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += places(v, (*prefix, i))
    return out


PLACES = places(BASE)[1:]


def put(doc: Any, path: tuple[Any, ...], value: Any) -> Any:
    doc = json.loads(json.dumps(doc))
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return doc


def outcome(data: Any) -> str:
    try:
        scene = scene_from_dict(data, "fuzz.json")
    except InputError as err:
        text = str(err)
        assert text.startswith("fuzz.json") and "\n" not in text and len(text) < 800
        text.encode("utf-8")  # printable as one line of UTF-8
        return "refused"
    assert isinstance(scene, Scene)
    return "loaded"


@pytest.mark.slow  # hundreds of generated documents
@SETTINGS
@given(st.sampled_from(PLACES), st.one_of(nasty, nasty, values, deep))
def test_any_value_anywhere_in_a_scene_loads_or_is_an_input_error(path: tuple[Any, ...], value: Any) -> None:
    data = put(BASE, path, value)
    outcome(data)
    # and the same through the file text (NaN, huge integers and surrogates as JSON writes them)
    try:
        text = json.dumps(data)
    except (ValueError, RecursionError):
        return
    try:
        scene_from_text(text, "fuzz.json")
    except InputError as err:
        assert "\n" not in str(err)


@pytest.mark.slow  # hundreds of generated documents
@SETTINGS
@given(values)
def test_any_json_document_loads_or_is_an_input_error(value: Any) -> None:
    assert outcome(value) == "refused" or isinstance(value, dict)


def test_the_unchanged_scene_loads() -> None:
    assert outcome(BASE) == "loaded"
