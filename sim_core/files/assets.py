"""The one place that knows where the project's assets (scenes, targets) are.

In a checkout (or an editable install) they are the repository's ``assets/``
folder beside ``sim_core/``; in an installed copy (``pip install .``) they are
the ``mfcr_assets`` package data that pyproject.toml maps from that folder.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
"""The repository root in a checkout (site-packages in an installed copy)."""


def _find_assets() -> Path:
    """The folder holding ``scenes/`` and ``targets/``: the checkout's, else the installed one."""
    here = ROOT / "assets"
    if (here / "scenes").is_dir():
        return here
    spec = importlib.util.find_spec("mfcr_assets")
    if spec is not None and spec.submodule_search_locations:
        for location in spec.submodule_search_locations:
            if (Path(location) / "scenes").is_dir():
                return Path(location)
    return here  # nothing found: the paths below then name the missing folder in errors


ASSETS_DIR = _find_assets()
SCENES_DIR = ASSETS_DIR / "scenes"
"""The scene files (``*.json``) the sandbox cycles through and the paper's figures use."""
TARGETS_DIR = ASSETS_DIR / "targets"
"""The target shapes (``P.csv``, ``K.csv``, ``U.csv``) that ``--target`` accepts by name."""
RODS_DIR = ASSETS_DIR / "rods"
"""Rod parameter files (``model.rod`` blocks) that ``replay --rod`` accepts by name."""
REFERENCE_ROD = RODS_DIR / "reference.json"
"""The rod of the claims table (docs/model.md, section 8): a bending length of 10 um."""
DEFAULT_SCENE = SCENES_DIR / "fig2a.json"
"""The scene opened (or replayed) when no scene is given: the paper's Fig. 2A."""
