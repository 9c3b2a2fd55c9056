"""Write the letter targets P.csv, K.csv and U.csv (run from the project folder).

Each letter is drawn with the arc length of the robot it is meant for, so a
perfect plan is possible (a chain cannot stretch):

- P (for ``assets/scenes/fig4b-P.json``, robot (0,0)-(0,190), 190 um): a
  stem up to (0,190) and a bowl 40 um wide and 40 um high that turns
  clockwise from the top of the stem and closes on it at (0,150), as the
  paper's path (0,190) -> (51,163) -> (53,102) -> (2,70) turns; the stem is
  what is left of the 190 um (87 um), so the letter is 87 um tall.
- K (for ``fig4b-K.json``): the left robot (0,5)-(0,154) is the bar; the
  right robot (149 um) is folded in the middle into two 74.5 um arms that
  meet the bar at (0,96), as the paper describes, opening at +-50 degrees.
- U (for ``fig4b-U.json``, robot (0,0)-(191,0), 191 um): two upright arms
  60 um apart joined by a half circle of radius 30 um whose bottom is the
  middle of the robot, (95.5,0).

Rows are in the order of the robot's points (index 0 first).
"""

from __future__ import annotations

import math
from pathlib import Path

HERE = Path(__file__).resolve().parent


def arc(
    cx: float, cy: float, r: float, a0_deg: float, a1_deg: float, step_deg: float = 7.5
) -> list[tuple[float, float]]:
    """Points on a circle from angle a0 to a1 (degrees), ends included."""
    n = max(2, math.ceil(abs(a1_deg - a0_deg) / step_deg) + 1)
    out = []
    for k in range(n):
        a = math.radians(a0_deg + (a1_deg - a0_deg) * k / (n - 1))
        out.append((cx + r * math.cos(a), cy + r * math.sin(a)))
    return out


def letter_p(length: float = 190.0, top: float = 190.0, width: float = 40.0, radius: float = 20.0) -> list:
    stem = length - 2 * (width - radius) - math.pi * radius
    pts = [(0.0, top - stem), (0.0, top)]
    pts += arc(width - radius, top - radius, radius, 90.0, -90.0)
    pts.append((0.0, top - 2 * radius))
    return pts


def letter_k(arm: float = 74.5, vertex: tuple[float, float] = (0.0, 96.0), angle_deg: float = 50.0) -> dict:
    dx, dy = arm * math.cos(math.radians(angle_deg)), arm * math.sin(math.radians(angle_deg))
    vx, vy = vertex
    return {
        "left": [(0.0, 5.0), (0.0, 154.0)],
        "right": [(vx + dx, vy - dy), vertex, (vx + dx, vy + dy)],
    }


def letter_u(length: float = 191.0, middle: float = 95.5, radius: float = 30.0) -> list:
    arm = (length - math.pi * radius) / 2
    pts = [(middle - radius, radius + arm)]
    pts += arc(middle, radius, radius, 180.0, 360.0)
    pts.append((middle + radius, radius + arm))
    return pts


def write(name: str, rows: list[str]) -> None:
    (HERE / name).write_text("\n".join(rows) + "\n", encoding="utf-8")


def main() -> None:
    fmt = "{:.3f},{:.3f}"
    write("P.csv", ["x_um,y_um"] + [fmt.format(x, y) for x, y in letter_p()])
    write("U.csv", ["x_um,y_um"] + [fmt.format(x, y) for x, y in letter_u()])
    rows = ["robot,x_um,y_um"]
    for robot, pts in letter_k().items():
        rows += [f"{robot}," + fmt.format(x, y) for x, y in pts]
    write("K.csv", rows)


if __name__ == "__main__":
    main()
