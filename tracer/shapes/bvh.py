"""A bounding volume hierarchy over a mesh's triangles: built once when the scene is
packed, walked by the kernel for every ray that might meet the mesh.

Built top-down with the surface area heuristic over binned centroids (Wald 2007):
a node's triangles are split where C_trav·(area of its box) + (area of the left box ×
triangles left) + (area of the right box × triangles right) is least, among BINS
planes on each axis; at most LEAF triangles, or no split cheaper than testing them
all, make a leaf.

The binary tree is then collapsed into an 8-wide one (:func:`_collapse`): a ray opens a
node and tests its WIDTH children's boxes at once (:mod:`tracer.kernel.slabs`, two AVX2
instructions per step for the eight), about a third as many steps down as in the
binary tree. A node is one row of the box table, the children's boxes plane by plane,
lo x of each child, lo y, lo z, hi x, hi y, hi z (column plane·WIDTH + child), so a
ray reads the near planes of all the children side by side; and one row of the item
table, an int64 per child: ``ref << 32 | count``. ``count`` > 0 is a leaf, its
triangles ``ref .. ref + count − 1``; ``count`` = 0 is the inner node ``ref``; an empty
slot has an empty box (lo = +inf, hi = −inf), which no ray meets.

The boxes are float32, rounded outward (lo down, hi up): each holds the float64 box of
its triangles, so the slab test, done in float64 on them, enters every box the exact
boxes would have let it enter (each plane's t is the float64 one of a plane at or
beyond the exact one, and rounding is monotone). They halve the table; they do not
change the speed measurably (docs/speed.md). With the items, 23 bytes a triangle for
the knot's 96k.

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
#: Deepest level split further.
MAX_DEPTH = 48
#: Children per node of the walked tree.
WIDTH = 8           # tracer.kernel.slabs tests them all at once
#: A walk's stack: opening a node puts at most WIDTH children on it and took one off,
#: at most one node per level of the tree: (WIDTH − 1)·MAX_DEPTH + 1 slots are enough.
STACK = (WIDTH - 1) * MAX_DEPTH + WIDTH
#: Low bits of an item: the triangle count (0: an inner node).
COUNT_BITS = 0xFFFFFFFF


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
def _empty(lo, hi):
    """lo, hi ← the empty box (+inf, −inf), in place."""
    for axis in range(3):
        lo[axis], hi[axis] = np.inf, -np.inf


@njit(cache=True)
def _build(lo, hi, centroid):
    """Top-down binned SAH over the triangles' boxes (lo, hi) and centroids.

    Returns the node boxes, each node's (left, right) children (−1, −1 for a leaf),
    its (first, count) into ``order``, and ``order``. Children are made after their
    parent, so a node's index is below its children's. Written element by element, not
    with whole-array assignments: numba compiles each of those into broadcasting code of
    its own, and with them this function's first compile took 4.8-5.3 s instead of 2.4.
    """
    n = lo.shape[0]
    order = np.arange(n)
    cap = 2 * n + 1
    box_lo, box_hi = np.empty((cap, 3)), np.empty((cap, 3))
    child = np.full((cap, 2), -1, np.int64)
    span = np.zeros((cap, 2), np.int64)
    todo = np.empty((cap, 4), np.int64)        # node, first, count, depth
    nodes, top = 1, 1
    todo[0, 0], todo[0, 1], todo[0, 2], todo[0, 3] = 0, 0, n, 0
    bin_lo, bin_hi = np.empty((BINS, 3)), np.empty((BINS, 3))
    right_lo, right_hi = np.empty((BINS, 3)), np.empty((BINS, 3))   # boxes of bins b.. BINS−1
    bin_n = np.empty(BINS, np.int64)
    b_lo, b_hi, c_lo, c_hi = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    l_lo, l_hi = np.empty(3), np.empty(3)
    while top > 0:
        top -= 1
        node, first, count, depth = todo[top, 0], todo[top, 1], todo[top, 2], todo[top, 3]
        _empty(b_lo, b_hi)
        _empty(c_lo, c_hi)
        for m in range(first, first + count):
            k = order[m]
            _grow(b_lo, b_hi, lo[k], hi[k])
            _grow(c_lo, c_hi, centroid[k], centroid[k])
        for axis in range(3):
            box_lo[node, axis], box_hi[node, axis] = b_lo[axis], b_hi[axis]
        span[node, 0], span[node, 1] = first, count
        if count <= LEAF or depth >= MAX_DEPTH:
            continue
        best_cost, best_axis, best_split = count * _area(b_lo, b_hi), -1, 0
        for axis in range(3):
            extent = c_hi[axis] - c_lo[axis]
            if extent <= 0.0:
                continue
            for b in range(BINS):
                bin_n[b] = 0
                _empty(bin_lo[b], bin_hi[b])
            for m in range(first, first + count):
                k = order[m]
                b = _bin(centroid[k, axis], c_lo[axis], extent)
                bin_n[b] += 1
                _grow(bin_lo[b], bin_hi[b], lo[k], hi[k])
            _empty(right_lo[BINS - 1], right_hi[BINS - 1])
            _grow(right_lo[BINS - 1], right_hi[BINS - 1], bin_lo[BINS - 1], bin_hi[BINS - 1])
            for b in range(BINS - 2, -1, -1):
                _empty(right_lo[b], right_hi[b])
                _grow(right_lo[b], right_hi[b], right_lo[b + 1], right_hi[b + 1])
                _grow(right_lo[b], right_hi[b], bin_lo[b], bin_hi[b])
            _empty(l_lo, l_hi)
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
        child[node, 0], child[node, 1] = nodes, nodes + 1
        todo[top, 0], todo[top, 1], todo[top, 2], todo[top, 3] = nodes, first, left, depth + 1
        todo[top + 1, 0], todo[top + 1, 1], todo[top + 1, 2], todo[top + 1, 3] = (nodes + 1, first + left,
                                                                                  count - left, depth + 1)
        top += 2
        nodes += 2
    return box_lo[:nodes], box_hi[:nodes], child[:nodes], span[:nodes], order


@njit(cache=True)
def _collapse(child, box_lo, box_hi, span):
    """The binary tree's nodes gathered WIDTH at a time (Dammertz et al. 2008, "Shallow
    bounding volume hierarchies"): a wide node starts from one binary node and opens the
    inner member with the largest surface area, replacing it by its two children, while
    it has room. Wide nodes are numbered depth first, so a subtree lies together.

    Returns each wide node's binary members (−1 for an empty slot); a member that is a
    leaf holds triangles, one that is inner is the next wide node down. Element by
    element, as :func:`_build`.
    """
    cap = max(child.shape[0] // 2, 1)            # at most one wide node per binary inner node
    members = np.full((cap, WIDTH), -1, np.int64)
    below = np.full((cap, WIDTH), -1, np.int64)  # the wide node an inner member became
    todo = np.empty((cap, 3), np.int64)          # binary node, parent wide node, its slot
    todo[0, 0], todo[0, 1], todo[0, 2] = 0, -1, 0
    top, wide = 1, 0
    while top > 0:
        top -= 1
        start, parent, slot = todo[top, 0], todo[top, 1], todo[top, 2]
        if parent >= 0:
            below[parent, slot] = wide
        node, wide = wide, wide + 1
        members[node, 0], size = start, 1
        while size < WIDTH:
            widest, area = -1, -1.0
            for k in range(size):
                m = members[node, k]
                if child[m, 0] >= 0 and _area(box_lo[m], box_hi[m]) > area:
                    widest, area = k, _area(box_lo[m], box_hi[m])
            if widest < 0:
                break
            m = members[node, widest]
            members[node, widest], members[node, size] = child[m, 0], child[m, 1]
            size += 1
        for k in range(size - 1, -1, -1):        # pushed last to first: slot 0 numbered next
            m = members[node, k]
            if child[m, 0] >= 0:
                todo[top, 0], todo[top, 1], todo[top, 2] = m, node, k
                top += 1
    return members[:wide], below[:wide]


def _outward32(x: np.ndarray, down: bool) -> np.ndarray:
    """float32 of x rounded away from the box: never above x (``down``) or never below."""
    x32 = x.astype(np.float32)
    if down:
        return np.where(x32 > x, np.nextafter(x32, np.float32(-np.inf)), x32)
    return np.where(x32 < x, np.nextafter(x32, np.float32(np.inf)), x32)


def build(triangles: np.ndarray):
    """The hierarchy over ``triangles`` (n, 3, 3): (node boxes (m, 6·WIDTH) float32, node
    items (m, WIDTH) int64, ``order``, the faces in leaf order). See the module docstring."""
    triangles = np.ascontiguousarray(triangles, dtype=np.float64)
    lo, hi = triangles.min(axis=1), triangles.max(axis=1)
    box_lo, box_hi, child, span, order = _build(lo, hi, triangles.mean(axis=1))
    members, below = _collapse(child, box_lo, box_hi, span)
    empty = members < 0
    m = np.where(empty, 0, members)
    boxes = np.empty((len(members), 6, WIDTH), np.float32)
    boxes[:, :3] = np.where(empty[:, None], np.inf, _outward32(box_lo[m], down=True).transpose(0, 2, 1))
    boxes[:, 3:] = np.where(empty[:, None], -np.inf, _outward32(box_hi[m], down=False).transpose(0, 2, 1))
    leaf = (child[m, 0] < 0) & ~empty
    items = np.where(leaf, (span[m, 0] << 32) | span[m, 1], np.where(empty, 0, below << 32))
    return boxes.reshape(len(members), 6 * WIDTH), items, order
