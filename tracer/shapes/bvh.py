"""A bounding volume hierarchy over a mesh's triangles: built once when the scene is
packed, walked by the kernel for every ray that might meet the mesh.

Built top-down with the surface area heuristic over binned centroids (Wald 2007):
a node's triangles are split where C_trav·(area of its box) + (area of the left box ×
triangles left) + (area of the right box × triangles right) is least, among BINS
planes on each axis; at most LEAF triangles, or no split cheaper than testing them
all, make a leaf.

Nodes are stored in depth-first order with a *skip* index each: the node after its
whole subtree. So an inner node's children are the next node and that one's skip.
The nearest hit walks near child first, with the far one on a small stack in its own
frame (:mod:`tracer.kernel.scratch`), so a hit found early cuts off the boxes behind
it; counting and any-hit walks need no stack at all: a box the ray meets, go to the
next node, a box it misses, jump to its skip.
Triangles are reordered so that each leaf's are contiguous; ``order`` maps them back
to the mesh's faces.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Centroid bins per axis, and triangles a leaf may hold.
BINS, LEAF = 12, 4
#: Cost of a box test against one triangle test (the heuristic's C_trav / C_isect).
TRAVERSAL = 1.0
#: Deepest level split further: a walk's stack (tracer.kernel.scratch.STACK slots) holds
#: at most one node per level.
MAX_DEPTH = 48
#: Node columns: bounds (float rows) and skip / first triangle / triangle count (int rows).
N_SKIP, N_FIRST, N_COUNT = 0, 1, 2


@njit(cache=True)
def _area(lo, hi):
    """Half the surface area of the box (lo, hi): what the heuristic weighs."""
    dx, dy, dz = max(hi[0] - lo[0], 0.0), max(hi[1] - lo[1], 0.0), max(hi[2] - lo[2], 0.0)
    return dx * dy + dy * dz + dz * dx


@njit(cache=True)
def _grow(lo, hi, a_lo, a_hi):
    """lo, hi ← the box around both (lo, hi) and (a_lo, a_hi), in place."""
    for axis in range(3):
        lo[axis] = min(lo[axis], a_lo[axis])
        hi[axis] = max(hi[axis], a_hi[axis])


@njit(cache=True)
def _bin(x, low, extent):
    return min(int(BINS * (x - low) / extent), BINS - 1)


@njit(cache=True)
def _build(lo, hi, centroid):
    """Top-down binned SAH over the triangles' boxes (lo, hi) and centroids.

    Returns the node boxes, each node's (left, right) children (−1, −1 for a leaf),
    its (first, count) into ``order``, and ``order``. Children are made after their
    parent, so a node's index is below its children's.
    """
    n = lo.shape[0]
    order = np.arange(n)
    cap = 2 * n + 1
    box_lo, box_hi = np.empty((cap, 3)), np.empty((cap, 3))
    child = -np.ones((cap, 2), np.int64)
    span = np.zeros((cap, 2), np.int64)
    todo = np.empty((cap, 4), np.int64)        # node, first, count, depth
    nodes, top = 1, 1
    todo[0] = (0, 0, n, 0)
    bin_lo, bin_hi = np.empty((BINS, 3)), np.empty((BINS, 3))
    right_lo, right_hi = np.empty((BINS, 3)), np.empty((BINS, 3))   # boxes of bins b.. BINS−1
    bin_n = np.empty(BINS, np.int64)
    b_lo, b_hi, c_lo, c_hi = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    l_lo, l_hi = np.empty(3), np.empty(3)
    while top > 0:
        top -= 1
        node, first, count, depth = todo[top]
        b_lo[:], b_hi[:] = np.inf, -np.inf
        c_lo[:], c_hi[:] = np.inf, -np.inf
        for m in range(first, first + count):
            k = order[m]
            _grow(b_lo, b_hi, lo[k], hi[k])
            _grow(c_lo, c_hi, centroid[k], centroid[k])
        box_lo[node], box_hi[node] = b_lo, b_hi
        span[node] = (first, count)
        if count <= LEAF or depth >= MAX_DEPTH:
            continue
        best_cost, best_axis, best_split = count * _area(b_lo, b_hi), -1, 0
        for axis in range(3):
            extent = c_hi[axis] - c_lo[axis]
            if extent <= 0.0:
                continue
            bin_n[:] = 0
            bin_lo[:], bin_hi[:] = np.inf, -np.inf
            for m in range(first, first + count):
                k = order[m]
                b = _bin(centroid[k, axis], c_lo[axis], extent)
                bin_n[b] += 1
                _grow(bin_lo[b], bin_hi[b], lo[k], hi[k])
            right_lo[BINS - 1], right_hi[BINS - 1] = bin_lo[BINS - 1], bin_hi[BINS - 1]
            for b in range(BINS - 2, -1, -1):
                right_lo[b], right_hi[b] = right_lo[b + 1], right_hi[b + 1]
                _grow(right_lo[b], right_hi[b], bin_lo[b], bin_hi[b])
            l_lo[:], l_hi[:] = np.inf, -np.inf
            nl = 0
            for split in range(1, BINS):
                _grow(l_lo, l_hi, bin_lo[split - 1], bin_hi[split - 1])
                nl += bin_n[split - 1]
                nr = count - nl
                if nl == 0 or nr == 0:
                    continue
                cost = TRAVERSAL * _area(b_lo, b_hi) + nl * _area(l_lo, l_hi) + nr * _area(right_lo[split], right_hi[split])
                if cost < best_cost:
                    best_cost, best_axis, best_split = cost, axis, split
        if best_axis < 0:                       # no split pays: a (large) leaf
            continue
        extent = c_hi[best_axis] - c_lo[best_axis]
        i, j = first, first + count - 1          # partition order[first:first+count] in place
        while i <= j:
            if _bin(centroid[order[i], best_axis], c_lo[best_axis], extent) < best_split:
                i += 1
            else:
                order[i], order[j] = order[j], order[i]
                j -= 1
        left = i - first
        child[node] = (nodes, nodes + 1)
        todo[top] = (nodes, first, left, depth + 1)
        todo[top + 1] = (nodes + 1, first + left, count - left, depth + 1)
        top += 2
        nodes += 2
    return box_lo[:nodes], box_hi[:nodes], child[:nodes], span[:nodes], order


@njit(cache=True)
def _depth_first(child):
    """Node indices in depth-first order, and each one's skip (the next node after its subtree)."""
    n = child.shape[0]
    preorder = np.empty(n, np.int64)
    position = np.empty(n, np.int64)
    stack = np.empty(n, np.int64)
    stack[0], top, k = 0, 1, 0
    while top > 0:
        top -= 1
        node = stack[top]
        preorder[k], position[node] = node, k
        k += 1
        if child[node, 0] >= 0:
            stack[top], stack[top + 1] = child[node, 1], child[node, 0]   # left first
            top += 2
    skip = np.empty(n, np.int64)
    size = np.ones(n, np.int64)
    for k in range(n - 1, -1, -1):             # subtree sizes, children first
        node = preorder[k]
        if child[node, 0] >= 0:
            size[node] = 1 + size[child[node, 0]] + size[child[node, 1]]
    for node in range(n):
        skip[position[node]] = position[node] + size[node]
    return preorder, skip


def build(triangles: np.ndarray):
    """The hierarchy over ``triangles`` (n, 3, 3): (node bounds (m, 6) float, node ints
    (m, 3): skip, first, count; ``order``, the faces in leaf order)."""
    triangles = np.ascontiguousarray(triangles, dtype=np.float64)
    lo, hi = triangles.min(axis=1), triangles.max(axis=1)
    box_lo, box_hi, child, span, order = _build(lo, hi, triangles.mean(axis=1))
    preorder, skip = _depth_first(child)
    bounds = np.hstack([box_lo[preorder], box_hi[preorder]])
    ints = np.empty((len(preorder), 3), np.int64)
    ints[:, N_SKIP] = skip
    ints[:, N_FIRST], ints[:, N_COUNT] = span[preorder, 0], np.where(child[preorder, 0] >= 0, 0, span[preorder, 1])
    return bounds, ints, order
