"""Whole filaments through a skeleton's graph, paired at junctions by tangent continuity.

Steps of :func:`strokes` on one region's :class:`~observe.skeleton_graph.SkeletonGraph`
(lengths in skeleton px; ``width`` is the region's mean width):

1. **Spurs** go: a branch from a junction to an end shorter than
   ``SPUR_WIDTHS`` widths is the skeleton's whisker at a blunt end or a bulge.
2. **Junction complexes**: junctions joined by a branch shorter than
   ``MERGE_WIDTHS`` widths are one node (two filaments crossing at a shallow
   angle leave two forks joined by a short shared stretch).
3. **Trimming**: near a junction the skeleton bends towards the fork, so each
   branch end there is cut back by ``width + 1`` px from the node's pixels;
   what remains gives the end's heading and curvature (over ``TANGENT_PX``).
4. **Pairing**: at each junction, the two ends that continue each other best
   pair up, then the next two, while the cost is under ``MAX_TURN_DEG``. The
   cost of a pair is how far the path through the gap turns beyond what each
   end's own curvature predicts: turning from the incoming heading to the
   chord between the two trimmed ends, then from the chord to the outgoing
   heading, each less half the gap times that end's curvature. Straight
   across a crossing costs nothing, so crossing filaments pair straight across
   (two robots); at a touch (a letter P's end on its stem) the stem's halves
   pair and the touching end, arriving across, stays an end.
5. **Chaining**: a filament starts at an unpaired end, runs along its branch,
   through the pairing at the next node, and so on to the next unpaired end.
   What is left after that has no ends: a closed ring, cut where its signal
   is weakest (the caller's ``weakness``).

Each :class:`Stroke` is the (row, col) pixel path with a bridge through each
junction (a cubic Hermite curve between the trimmed ends, along their
headings), and says what each end is: ``"end"`` (a free tip of the skeleton)
``"junction"`` (a filament stopping where it touches another or itself;
the path then ends at the junction's centre) or ``"ring"`` (a closed ring's cut: its
two ends meet, and neither is a tip).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .skeleton_graph import Branch, SkeletonGraph

SPUR_WIDTHS = 1.5
MERGE_WIDTHS = 6.0
TANGENT_PX = 12.0
MAX_TURN_DEG = 150.0
CURVE_TURN_DEG = 20.0


@dataclass
class Stroke:
    """One filament's path through the skeleton: (n, 2) (row, col) and the kind of each end."""

    pixels: np.ndarray
    ends: tuple[str, str]


@dataclass
class _End:
    """A branch's side at a junction: the trimmed end point, heading into the node, curvature."""

    branch: int
    side: int  # 0: the branch's start, 1: its stop
    point: np.ndarray
    heading: float  # radians, travelling towards the node
    curvature: float  # 1/px, travelling towards the node


def _oriented(b: Branch, side: int) -> np.ndarray:
    """The branch's pixels from ``side`` outwards (side 0: as stored)."""
    return b.pixels.astype(np.float64) if side == 0 else b.pixels[::-1].astype(np.float64)


def _prune(graph: SkeletonGraph, width: float) -> tuple[list[Branch], dict[int, np.ndarray]]:
    """Steps 1 and 2: spurs dropped, junction complexes merged; the branches left (node numbers
    are the merged nodes') and each junction node's pixels (its merged short branches included)."""
    kinds = graph.node_kind
    branches = sorted(graph.branches, key=lambda b: b.length)
    degree = np.zeros(len(kinds), dtype=np.int64)
    for b in branches:
        for n in (b.start, b.stop):
            if n >= 0:
                degree[n] += 1
    kept_spurs = []
    for b in branches:  # shortest first, and never the last two branches of a fork
        sides = [n for n in (b.start, b.stop) if n >= 0]
        fork = [n for n in sides if kinds[n] == "junction"]
        if len(sides) == 2 and len(fork) == 1 and degree[fork[0]] >= 3 and b.length < SPUR_WIDTHS * width + 2:
            degree[fork[0]] -= 1
        else:
            kept_spurs.append(b)
    branches = kept_spurs
    parent = list(range(len(kinds)))

    def root(n: int) -> int:
        while parent[n] != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n

    kept, absorbed = [], []
    for b in branches:
        both_forks = b.start >= 0 and kinds[b.start] == kinds[b.stop] == "junction"
        if both_forks and b.length < MERGE_WIDTHS * width:
            parent[root(b.start)] = root(b.stop)
            absorbed.append(b)
        else:
            kept.append(b)
    pixels: dict[int, list[np.ndarray]] = {}
    for n, kind in enumerate(kinds):
        if kind == "junction":
            pixels.setdefault(root(n), []).append(graph.node_pixels[n])
    for b in absorbed:
        pixels[root(b.start)].append(b.pixels)
    out = [
        Branch(b.pixels, root(b.start) if b.start >= 0 else -1, root(b.stop) if b.stop >= 0 else -1, b.closed)
        for b in kept
    ]
    # a tiny loop at one junction is a hole in the region, not a curl
    out = [b for b in out if b.closed or b.start != b.stop or b.length >= 3 * width]
    return out, {n: np.concatenate(v).astype(np.float64) for n, v in pixels.items()}


def _trimmed(
    graph: SkeletonGraph, node_sets: dict[int, np.ndarray], b: Branch, side: int, width: float
) -> np.ndarray:
    """The branch from ``side`` outwards without its pixels within ``width + 1`` px of that junction."""
    p = _oriented(b, side)
    node = b.start if side == 0 else b.stop
    if node < 0 or graph.node_kind[node] != "junction":
        return p
    near = node_sets[node]
    d = np.sqrt(((p[:, None, :] - near[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
    far = np.flatnonzero(d > width + 1)
    if len(far) == 0:
        return p[-1:]
    return p[far[0] :]


def _end_of(branch_id: int, side: int, outward: np.ndarray) -> _End:
    """Heading and curvature, travelling towards the node, of a trimmed branch end (``outward``
    runs from the node away): the heading over the first ``TANGENT_PX``; the curvature from the
    change of heading between the next two ``TANGENT_PX`` stretches, where the fork no longer
    bends the skeleton (none if the branch is too short)."""
    cum = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(outward, axis=0).T))))
    span = min(TANGENT_PX, cum[-1] / 3)
    if span < 1.0:
        return _End(branch_id, side, outward[0], 0.0, 0.0)
    q = [np.array([np.interp(k * span, cum, outward[:, i]) for i in (0, 1)]) for k in range(4)]
    heading = math.atan2(*(q[0] - q[1]))  # travelling inwards: from q1 to q0
    h_mid, h_far = math.atan2(*(q[1] - q[2])), math.atan2(*(q[2] - q[3]))
    return _End(branch_id, side, outward[0], heading, _wrap(h_mid - h_far) / span)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def pair_cost(a: _End, b: _End) -> float:
    """How much a path from end ``a`` through the node to end ``b`` turns beyond what the two ends'
    curvatures predict, radians (see the module docstring, 4). The turn a curvature predicts is
    held to ``CURVE_TURN_DEG``: a skeleton's curvature next to a fork is a rough estimate."""
    chord = b.point - a.point
    gap = float(math.hypot(*chord))
    out = _wrap(b.heading + math.pi)  # b's heading points into the node; leaving is the reverse
    lim = math.radians(CURVE_TURN_DEG)
    turn_a = float(np.clip(0.5 * a.curvature * gap, -lim, lim))
    turn_b = float(np.clip(-0.5 * b.curvature * gap, -lim, lim))
    if gap < 1.0:
        return abs(_wrap(out - a.heading))
    hc = math.atan2(*chord)
    return abs(_wrap(hc - a.heading) - turn_a) + abs(_wrap(out - hc) - turn_b)


def _pairs(ends: list[_End]) -> dict[tuple[int, int], tuple[int, int]]:
    """Greedy pairing at one node, best continuation first (step 4)."""
    costs = sorted(
        (pair_cost(ends[i], ends[j]), i, j) for i in range(len(ends)) for j in range(len(ends)) if i != j
    )
    used: set[int] = set()
    out: dict[tuple[int, int], tuple[int, int]] = {}
    for cost, i, j in costs:
        if i in used or j in used or cost > math.radians(MAX_TURN_DEG):
            continue
        used |= {i, j}
        ki, kj = (ends[i].branch, ends[i].side), (ends[j].branch, ends[j].side)
        out[ki], out[kj] = kj, ki
    return out


def _hermite(a: np.ndarray, ha: float, b: np.ndarray, hb: float) -> np.ndarray:
    """Points every ~1 px from ``a`` to ``b`` leaving ``a`` along heading ``ha`` and arriving at
    ``b`` along ``hb`` (headings as atan2(drow, dcol) would give: (sin, cos) = (drow, dcol))."""
    gap = float(math.hypot(*(b - a)))
    n = max(2, math.ceil(gap) + 1)
    t = np.linspace(0.0, 1.0, n)[1:-1, None]
    ta = gap * np.array([math.sin(ha), math.cos(ha)])
    tb = gap * np.array([math.sin(hb), math.cos(hb)])
    h00, h10, h01, h11 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2
    return h00 * a + h10 * ta + h01 * b + h11 * tb


def strokes(graph: SkeletonGraph, width: float, weakness: Callable[[np.ndarray], int]) -> list[Stroke]:
    """Every whole filament of one region's skeleton graph (see the module docstring).

    ``weakness(pixels)`` gives the index of the weakest pixel of a closed path, where it is cut.
    """
    branches, node_sets = _prune(graph, width)
    trimmed = {
        (k, s): _trimmed(graph, node_sets, b, s, width) for k, b in enumerate(branches) for s in (0, 1)
    }
    ends: dict[tuple[int, int], _End] = {}
    at_node: dict[int, list[_End]] = {}
    for k, b in enumerate(branches):
        for s, n in ((0, b.start), (1, b.stop)):
            if n >= 0 and graph.node_kind[n] == "junction":
                ends[(k, s)] = _end_of(k, s, trimmed[(k, s)])
                at_node.setdefault(n, []).append(ends[(k, s)])
    pairing: dict[tuple[int, int], tuple[int, int]] = {}
    for here in at_node.values():
        pairing.update(_pairs(here))
    walk = _Walk(graph, branches, trimmed, pairing, ends, node_sets)
    out = []
    for k, b in enumerate(branches):
        for s in (0, 1):
            if not b.closed and (k, s) not in pairing and k not in walk.visited:
                out.append(walk.run(k, s))
    for k, b in enumerate(branches):
        if k not in walk.visited:  # no end left: a ring, cut at its weakest pixel
            ring = walk.run(k, 0)
            px = ring.pixels[:-1] if b.closed else ring.pixels
            cut = weakness(px)
            out.append(Stroke(np.concatenate([px[cut:], px[:cut]]), ("ring", "ring")))
    return out


@dataclass
class _Walk:
    """Step 5: chaining branches through the pairing into strokes."""

    graph: SkeletonGraph
    branches: list[Branch]
    trimmed: dict[tuple[int, int], np.ndarray]
    pairing: dict[tuple[int, int], tuple[int, int]]
    ends: dict[tuple[int, int], _End]
    node_sets: dict[int, np.ndarray]

    def __post_init__(self) -> None:
        self.visited: set[int] = set()

    def _node(self, k: int, s: int) -> int:
        b = self.branches[k]
        return b.start if s == 0 else b.stop

    def _piece(self, k: int, s: int) -> np.ndarray:
        """Branch ``k`` from side ``s``, trimmed at both junctions."""
        p = self.trimmed[(k, s)]
        cut = len(self.branches[k].pixels) - len(self.trimmed[(k, 1 - s)])
        return p[: max(1, len(p) - cut)]

    def _kind(self, k: int, s: int) -> str:
        n = self._node(k, s)
        return "end" if n < 0 else self.graph.node_kind[n]

    def run(self, k: int, s: int) -> Stroke:
        """The stroke that starts at side ``s`` of branch ``k``."""
        first = (k, s)
        pieces = []
        if self._kind(k, s) == "junction":
            pieces.append(self.node_sets[self._node(k, s)].mean(axis=0)[None, :])
        while True:
            self.visited.add(k)
            pieces.append(self._piece(k, s))
            other = (k, 1 - s)
            nxt = self.pairing.get(other)
            if nxt is None or nxt[0] in self.visited or nxt == first:
                break
            a, b = self.ends[other], self.ends[nxt]
            pieces.append(_hermite(a.point, a.heading, b.point, _wrap(b.heading + math.pi)))
            k, s = nxt
        last = self._kind(k, 1 - s) if self.pairing.get((k, 1 - s)) is None else "end"
        if last == "junction":
            pieces.append(self.node_sets[self._node(k, 1 - s)].mean(axis=0)[None, :])
        if self.branches[k].closed:
            last = "end"
        return Stroke(np.concatenate(pieces), (self._kind(*first), last))
