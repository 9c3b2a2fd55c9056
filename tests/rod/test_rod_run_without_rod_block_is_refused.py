"""A scene switched to the rod reading in code (``Scene.with_params`` drops the rod block of any
other reading) has no rod parameters: running it is refused with the one-line input error that
names the scene file, the field and what is expected, before any push starts."""

from __future__ import annotations

import pytest

from sim_core.errors import InputError
from sim_core.files.scene import load_scene
from sim_core.model.runner import run_scene
from tests.conftest import SCENES


def test_rod_reading_without_rod_block_names_file_and_field() -> None:
    path = SCENES / "fig2a.json"
    scene = load_scene(path)
    rod_scene = scene.with_params(scene.params.with_changes(reading="rod"))
    assert rod_scene.rod is None
    with pytest.raises(InputError) as caught:
        run_scene(rod_scene)
    err = caught.value
    assert str(err) == f'{path}: model.rod: required with model.reading "rod"'
    expected = 'required with model.reading "rod"'
    assert (err.where, err.field, err.expected) == (str(path), "model.rod", expected)
