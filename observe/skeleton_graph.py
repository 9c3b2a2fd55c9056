"""A one-pixel skeleton as a graph: nodes at its ends and junctions, branches between them.

A skeleton pixel with one 8-neighbour is an **end**; one with three or more
is a **junction** pixel, and junction pixels that touch form one junction
node (a thick crossing leaves a small cluster of them). A **branch** is the
chain of two-neighbour pixels from one node to the next, both nodes' pixels
included; a ring with no node at all is one branch from a pixel back to
itself (``closed``).

Built here on ``scipy.sparse.csgraph`` rather than with ``skan``: skan 0.13
compiles its numba classes when imported and its graph kernels on the first
call, 3.7 s and 14 s measured on this project's machine, where the whole
``trace`` of a 2048 x 2048 image takes about 1 s.
Positions are (row, col) pixel indices of the skeleton's own array.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_OFFSETS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


@dataclass
class Branch:
    """One branch: its pixels in order and the nodes at its two sides (-1: none, a closed ring).

    Attributes:
        pixels: (n, 2) (row, col), from the ``start`` node's pixel to the ``stop`` node's.
        start, stop: node numbers.
        closed: a ring with no node (``start == stop == -1``).
    """

    pixels: np.ndarray
    start: int
    stop: int
    closed: bool = False

    @property
    def length(self) -> float:
        """Arc length through the pixel centres, px."""
        return float(np.hypot(*np.diff(self.pixels, axis=0).T).sum()) if len(self.pixels) > 1 else 0.0


@dataclass
class SkeletonGraph:
    """Nodes (each a set of pixels, its kind ``"end"`` or ``"junction"``) and branches."""

    node_pixels: list[np.ndarray]
    node_kind: list[str]
    branches: list[Branch]

    def centre(self, node: int) -> np.ndarray:
        """Mean (row, col) of a node's pixels."""
        return self.node_pixels[node].mean(axis=0)


def _neighbours(skeleton: np.ndarray) -> tuple[np.ndarray, list[list[int]]]:
    """The skeleton's pixels (n, 2) and each one's 8-neighbours (indices into that list)."""
    rr, cc = np.nonzero(skeleton)
    index = -np.ones((skeleton.shape[0] + 2, skeleton.shape[1] + 2), dtype=np.int64)
    index[rr + 1, cc + 1] = np.arange(len(rr))
    around = np.stack([index[rr + 1 + dr, cc + 1 + dc] for dr, dc in _OFFSETS], axis=1)
    return np.column_stack((rr, cc)), [[int(j) for j in row if j >= 0] for row in around]


def build_graph(skeleton: np.ndarray) -> SkeletonGraph:
    """The graph of a boolean skeleton image (see the module docstring)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    pix, nbrs = _neighbours(skeleton)
    degree = np.array([len(n) for n in nbrs], dtype=np.int64)
    is_node = degree != 2
    # Junction pixels that touch are one node: components of the junction-to-junction links.
    junction = np.flatnonzero(degree >= 3)
    pos = {int(j): k for k, j in enumerate(junction)}
    links = [(pos[int(j)], pos[i]) for j in junction for i in nbrs[int(j)] if i in pos]
    a, b = (np.array(x, dtype=np.int64) for x in zip(*links)) if links else (np.zeros(0, int),) * 2
    m = len(junction)
    _, comp = connected_components(coo_matrix((np.ones(len(a)), (a, b)), shape=(m, m)), directed=False)
    node_of = -np.ones(len(pix), dtype=np.int64)
    node_pixels: list[np.ndarray] = []
    node_kind: list[str] = []
    for c in range(int(comp.max()) + 1 if m else 0):
        members = junction[comp == c]
        node_of[members] = len(node_pixels)
        node_pixels.append(pix[members])
        node_kind.append("junction")
    for e in np.flatnonzero(degree <= 1):
        node_of[e] = len(node_pixels)
        node_pixels.append(pix[[e]])
        node_kind.append("end")
    branches = _walk_branches(pix, nbrs, is_node, node_of)
    return SkeletonGraph(node_pixels, node_kind, branches)


def _walk_branches(
    pix: np.ndarray, nbrs: list[list[int]], is_node: np.ndarray, node_of: np.ndarray
) -> list[Branch]:
    """Every branch: from each node pixel along each non-node neighbour to the next node; then rings."""
    seen = np.zeros(len(pix), dtype=bool)
    branches: list[Branch] = []
    used_links: set[tuple[int, int]] = set()
    for s in np.flatnonzero(is_node):
        for first in nbrs[int(s)]:
            if is_node[first]:
                # two node pixels side by side: a one-step branch, unless both are one junction node
                if node_of[first] != node_of[s] and (first, int(s)) not in used_links:
                    used_links.add((int(s), first))
                    branches.append(Branch(pix[[int(s), first]], int(node_of[s]), int(node_of[first])))
                continue
            if seen[first]:
                continue
            chain = [int(s), first]
            seen[first] = True
            while not is_node[chain[-1]]:
                nxt = [j for j in nbrs[chain[-1]] if j != chain[-2] and (is_node[j] or not seen[j])]
                if not nxt:
                    break
                # a node pixel first: the chain ends where it meets one
                step = next((j for j in nxt if is_node[j]), nxt[0])
                chain.append(step)
                seen[step] = True
            stop = int(node_of[chain[-1]]) if is_node[chain[-1]] else int(node_of[s])
            branches.append(Branch(pix[chain], int(node_of[s]), stop))
    for s in np.flatnonzero(~is_node & ~seen):
        if seen[s]:
            continue
        chain = [int(s)]
        seen[s] = True
        while True:
            nxt = [j for j in nbrs[chain[-1]] if not seen[j]]
            if not nxt:
                break
            chain.append(nxt[0])
            seen[nxt[0]] = True
        branches.append(Branch(pix[[*chain, chain[0]]], -1, -1, closed=True))
    return branches


def longest_path(skeleton: np.ndarray) -> np.ndarray:
    """The longest shortest path (graph diameter) of a skeleton's pixels, (n, 2) as (row, col): the
    fallback where the graph leaves no whole filament (a skeleton that is all junctions)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    rr, cc = np.nonzero(skeleton)
    n = len(rr)
    if n <= 1:
        return np.column_stack((rr, cc))
    index = -np.ones(skeleton.shape, dtype=np.int64)
    index[rr, cc] = np.arange(n)
    rows, cols = skeleton.shape
    src, dst, w = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r2, c2 = rr + dr, cc + dc
        ok = (r2 >= 0) & (r2 < rows) & (c2 >= 0) & (c2 < cols)
        j = np.full(n, -1, dtype=np.int64)
        j[ok] = index[r2[ok], c2[ok]]
        has = j >= 0
        src.append(np.flatnonzero(has))
        dst.append(j[has])
        w.append(np.full(int(has.sum()), math.hypot(dr, dc)))
    graph = coo_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))), shape=(n, n)).tocsr()
    d0 = dijkstra(graph, directed=False, indices=0)
    d0[~np.isfinite(d0)] = -1
    a = int(np.argmax(d0))
    da, pred = dijkstra(graph, directed=False, indices=a, return_predecessors=True)
    da[~np.isfinite(da)] = -1
    b = int(np.argmax(da))
    path = [b]
    while path[-1] != a:
        path.append(int(pred[path[-1]]))
    idx = np.asarray(path[::-1])
    return np.column_stack((rr[idx], cc[idx]))
