"""The sandbox's reading picker offers net; net with alpha > 0.5 is refused with the reason."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim_core.files.scene import load_scene
from sim_core.model.runner import run_scene
from tests.sandbox.test_sandbox_driven_by_posted_events import drag, make_app, point_px, settle


def test_picker_offers_net_and_a_net_drag_replays_exactly(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    offered = [o[0] if isinstance(o, tuple) else o for o in app.panel.reading_menu.options_list]
    assert offered == ["follow", "two-sided", "net"]
    app.panel.show_params(app.session.params.with_changes(reading="net", alpha=0.4))
    app.do("apply_params")
    assert app.session.params.reading == "net" and app.session.params.alpha == 0.4
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 120)])
    settle(app)
    saved = load_scene(app.save())
    assert saved.params.reading == "net"
    assert np.array_equal(run_scene(saved, engine="plain").state.positions, app.session.state.positions)


def test_net_with_alpha_above_half_not_applied(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    before = app.session.params
    app.panel.show_params(before.with_changes(reading="net", alpha=0.5))
    app.panel.entries["alpha"].set_text("0.9")
    app.do("apply_params")
    assert app.session.params == before
    assert "alpha" in app.message and "zig-zag" in app.message and "not applied" in app.message
