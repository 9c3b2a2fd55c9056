"""Write ``long-robot-2000.json``: a 2,000-point (about 10 mm) robot with six pushes.

The replay target of ``bench/bench_commands.py``. Run from the project folder:
``python bench/scenes/make_long_robot.py``. Points are 5 um apart; pushes lift
three points up and one down by 30 um (as in Fig. 3C), then drag each end
sideways.
"""

from __future__ import annotations

import json
from pathlib import Path

POINTS = 2000
REST_UM = 5.0
LIFT_UM = 30.0


def scene() -> dict:
    """The scene as a dict in the scene-file format."""
    length = REST_UM * (POINTS - 1)

    def push(index: int, dx: float, dy: float, label: str) -> dict:
        x = REST_UM * index
        return {"label": label, "stress": [{"robot": "robot", "index": index, "path_um": [[x + dx, dy]]}]}

    last = POINTS - 1
    return {
        "format": "mfcr-scene",
        "version": 1,
        "name": "long-robot-2000",
        "description": "A 2,000-point robot (10 mm at 5 um) with six pushes: the replay benchmark scene.",
        "model": {
            "reading": "follow",
            "rest_length_um": REST_UM,
            "alpha": 0.5,
            "threshold": 0.05,
            "substeps": 10,
        },
        "robots": [{"name": "robot", "polyline_um": [[0.0, 0.0], [length, 0.0]]}],
        "pushes": [
            push(round(0.6 * last), 0.0, LIFT_UM, "lift at 60 %"),
            push(round(0.4 * last), 0.0, LIFT_UM, "lift at 40 %"),
            push(round(0.5 * last), 0.0, -LIFT_UM, "press at 50 %"),
            push(round(0.2 * last), 0.0, LIFT_UM, "lift at 20 %"),
            push(last, -20.0, 100.0, "drag the far end"),
            push(0, 20.0, 100.0, "drag the near end"),
        ],
    }


def main() -> None:
    out = Path(__file__).with_name("long-robot-2000.json")
    out.write_text(json.dumps(scene(), indent=1) + "\n", encoding="utf-8")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
