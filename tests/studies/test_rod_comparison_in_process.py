"""The side-by-side comparison with the rod (sim_core.studies.compare), called in-process: the
readings it takes, where its errors point, the rows it writes (push, label, reading) and
the options it passes on to the runs (frames, engine)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from sim_core.errors import InputError
from sim_core.files.scene import scene_from_dict
from sim_core.model.params import READINGS
from sim_core.model.readings.registry import get_engine
from sim_core.rod.params import rod_from_dict
from sim_core.studies.compare import compare, parse_readings, rod_for
from tests.builders import scene_dict

ROD = {"bending_stiffness_nN_um2": 1000.0, "mu": 0.5, "normal_load_nN_per_um": 2.0}


def tiny(alpha: float = 0.5, rod: dict | None = None, where: str = "tiny.json"):
    """A 40 um robot (9 points at 5 um) pushed twice at its end, 5 um each."""
    model: dict = {"reading": "follow", "alpha": alpha, "rest_length_um": 5.0}
    if rod is not None:
        model.update(reading="rod", rod=rod)
    return scene_from_dict(
        scene_dict(
            [{"name": "r", "polyline_um": [[0, 0], [40, 0]]}],
            [
                {"label": "up", "stress": [{"index": 8, "path_um": [[40, 5]]}]},
                {"label": "back", "stress": [{"index": 8, "path_um": [[40, 0]]}]},
            ],
            name="tiny",
            model=model,
        ),
        where,
    )


# ---- parse_readings


def test_rod_alone_means_every_geometric_reading():
    assert parse_readings("rod") == list(READINGS) == ["follow", "two-sided", "net"]


def test_a_list_keeps_its_order_drops_repeats_and_the_rod():
    assert parse_readings(" net , rod,follow,net ") == ["net", "follow"]


def test_a_list_without_the_rod_names_the_option_and_what_it_needs():
    with pytest.raises(InputError) as err:
        parse_readings("follow,net")
    assert (
        str(err.value)
        == "command line: --compare: expected a list that holds 'rod' (the reference), got 'follow,net'"
    )


def test_an_unknown_reading_lists_the_known_ones():
    with pytest.raises(InputError) as err:
        parse_readings("rod,bogus")
    assert (
        str(err.value)
        == "command line: --compare: expected readings from follow, two-sided, net, rod, got 'bogus'"
    )


def test_errors_are_placed_where_the_caller_says():
    """A sweep or a scene file can carry the list: the error names that place and field."""
    with pytest.raises(InputError) as err:
        parse_readings("follow", "sweep.json", "compare")
    assert str(err.value).startswith("sweep.json: compare: expected a list that holds 'rod'")
    with pytest.raises(InputError) as err:
        parse_readings("rod,x", "sweep.json", "compare")
    assert str(err.value).startswith("sweep.json: compare: expected readings from")


# ---- rod_for

NEEDS = (
    'model.rod: comparing with the rod needs its parameters: a scene with model.reading "rod" and a '
    "model.rod block, or --rod ROD.json"
)


def test_the_given_rod_wins_over_the_scenes_own():
    given = rod_from_dict({"bending_stiffness_nN_um2": 7.0})
    scene = tiny(rod=ROD)
    assert rod_for(scene, given) is given
    assert rod_for(scene, None).bending_stiffness == 1000.0


def test_no_rod_anywhere_names_the_scene_file():
    with pytest.raises(InputError) as err:
        rod_for(tiny(), None)
    assert str(err.value) == f"tiny.json: {NEEDS}"


def test_no_rod_for_a_scene_made_in_code_names_the_caller_place():
    scene = replace(tiny(), source=None)
    with pytest.raises(InputError) as err:
        rod_for(scene, None)
    assert str(err.value) == f"command line: {NEEDS}"
    with pytest.raises(InputError) as err:
        rod_for(scene, None, "sandbox")
    assert str(err.value) == f"sandbox: {NEEDS}"


# ---- compare


def test_a_reading_that_refuses_the_scene_names_its_file_field_and_the_way_out():
    """net takes alpha <= 0.5 only: at 0.9 the error says so and lists the other readings."""
    scene = tiny(alpha=0.9)
    with pytest.raises(InputError) as err:
        compare(scene, ["follow", "net"], rod_from_dict(ROD))
    text = str(err.value)
    assert text.startswith("tiny.json: model.alpha: under reading net: expected alpha <= 0.5")
    assert text.endswith("; compare without it (--compare follow,rod)")
    with pytest.raises(InputError) as err:
        compare(replace(scene, source=None), ["net"], rod_from_dict(ROD))
    assert str(err.value).startswith("tiny: model.alpha: under reading net:")


def test_rows_name_each_push_its_label_and_the_reading():
    c = compare(tiny(), ["follow", "two-sided"], rod_from_dict(ROD))
    assert [(r.push, r.label, r.reading) for r in c.rows] == [
        (0, "up", "follow"),
        (1, "back", "follow"),
        (0, "up", "two-sided"),
        (1, "back", "two-sided"),
    ]
    assert c.readings == ["follow", "two-sided"]
    assert list(c.results) == ["follow", "two-sided", "rod"]
    assert c.results["rod"].scene.rod.bending_stiffness == 1000.0
    assert c.results["rod"].scene.params.reading == "rod"
    assert c.results["follow"].scene.params.reading == "follow"
    assert c.converged


def test_frames_are_kept_only_when_asked_for_every_reading_and_the_rod():
    rod = rod_from_dict(ROD)
    plain = compare(tiny(), ["follow"], rod)
    assert all(p.frames is None for res in plain.results.values() for p in res.pushes)
    kept = compare(tiny(), ["follow"], rod, keep_frames=True)
    for res in kept.results.values():
        for p in res.pushes:
            assert p.frames is not None and len(p.frames) == p.steps
            assert (p.frames[-1] == p.final).all()


def test_the_geometric_runs_use_the_engine_asked_for():
    """A relaxation function passed as the engine is the one that runs."""
    plain = get_engine("plain")
    calls = []

    def counting(*args, **kwargs):
        calls.append(1)
        return plain(*args, **kwargs)

    c = compare(tiny(), ["follow"], rod_from_dict(ROD), engine=counting)
    assert calls
    reference = compare(tiny(), ["follow"], rod_from_dict(ROD), engine="plain")
    assert (c.results["follow"].state.positions == reference.results["follow"].state.positions).all()
