"""The ray tree drawn as the lecture draws it (slides 21–23): a 2D layout, no GUI here.

Nodes are the hits of one sample's tree, labelled by object name (a ray that
leaves the scene ends in a "sky" leaf); edges are labelled R (reflected) and
T (transmitted); each hit has leaves L0, L1, ... for its shadow rays, dark when
the light is blocked.

The layout is tidy in the sense of Reingold and Tilford (1981): each subtree is
laid out on its own, then its neighbours are pushed apart just far enough that,
on every level, the right edge of one never comes within ``gap`` of the left edge
of the next, and a parent sits over the middle of its children. A node's width
is its label's width (``measure``), and labels are centred under their nodes, so
no two labels overlap however deep the tree. Positions are in points: ``x`` from
0 to ``width``, and ``level`` (depth) for the vertical.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from tracer.raytree import Ray


@dataclass
class Node:
    tag: int                 # the ray's index (viewer.overlay.numbered)
    label: str
    x: float
    level: int
    kind: str                # the ray that arrives here: primary / reflected / transmitted
    hit: bool
    children: list[int] = field(default_factory=list)


@dataclass
class Leaf:
    parent: int              # tag of the hit it starts at
    label: str               # "L0"
    x: float
    level: int
    blocked: bool
    transmittance: float


@dataclass
class Diagram:
    nodes: dict[int, Node]
    leaves: list[Leaf]
    edges: list[tuple[int, int, str]]    # (parent tag, child tag, "R" / "T" / "R (TIR)")
    levels: int
    width: float                         # points, from the leftmost label's left edge

    def label_boxes(self, measure) -> list[tuple[float, float, int, str]]:
        """(left, right, level, text) of every node and leaf label, centred on its x."""
        boxes = [(n.x - measure(n.label) / 2, n.x + measure(n.label) / 2, n.level, n.label)
                 for n in self.nodes.values()]
        return boxes + [(f.x - measure(f.label) / 2, f.x + measure(f.label) / 2, f.level, f.label)
                        for f in self.leaves]


#: Diagrams deeper than this are not laid out (a tree of a TIR-trapped ray has
#: thousands of levels; the inspector's list shows it instead).
MAX_LEVELS = 64


def character_width(text: str) -> float:
    """A stand-in for the font's measure: 7 points a character (tests, no GUI)."""
    return 7.0 * len(text)


@dataclass
class _Sub:
    """A laid-out subtree, x relative to its root: per level below the root, the
    leftmost and rightmost label edge."""
    left: list[float]
    right: list[float]
    place: list                      # (item, relative x) of every node and leaf in it


def layout(root: Ray, rays: list[Ray], measure=character_width, gap: float = 14.0) -> Diagram:
    """Lay out the tree of ``root`` (its rays numbered as in ``rays``); see the module docstring."""
    depth = max(r.depth for r in root.walk()) - root.depth
    if depth > MAX_LEVELS:
        raise ValueError(f"the tree is {depth} levels deep; the diagram shows up to {MAX_LEVELS}")
    index = {id(r): k for k, r in enumerate(rays)}
    nodes: dict[int, Node] = {}
    leaves: list[Leaf] = []
    edges: list[tuple[int, int, str]] = []

    def leaf_sub(leaf: Leaf) -> _Sub:
        half = measure(leaf.label) / 2
        return _Sub([-half], [half], [(leaf, 0.0)])

    # Children before parents, without recursion: the rays in reverse depth-first order.
    subs: dict[int, _Sub] = {}
    for ray in reversed(list(root.walk())):
        tag = index[id(ray)]
        node = Node(tag, ray.hit.object_name if ray.hit else "sky", 0.0, ray.depth - root.depth,
                    ray.kind, ray.hit is not None, [index[id(c)] for c in ray.children])
        nodes[tag] = node
        parts = []
        for s in ray.shadow:
            leaf = Leaf(tag, f"L{s.light}", 0.0, node.level + 1, s.transmittance < 1.0, s.transmittance)
            leaves.append(leaf)
            parts.append(leaf_sub(leaf))
        for child in ray.children:
            edges.append((tag, index[id(child)], "T" if child.kind == "transmitted" else
                          ("R (TIR)" if child.tir else "R")))
            parts.append(subs.pop(index[id(child)]))
        subs[tag] = _combine(node, parts, measure(node.label) / 2, gap)

    whole = subs[index[id(root)]]
    left = min(whole.left)
    for item, x in whole.place:
        item.x = x - left
    levels = 1 + max([n.level for n in nodes.values()] + [leaf.level for leaf in leaves])
    return Diagram(nodes, leaves, edges, levels, max(whole.right) - left)


def _combine(node: Node, parts: list[_Sub], half: float, gap: float) -> _Sub:
    """Put the children's subtrees side by side as close as ``gap`` allows, and ``node``
    over the middle of the first and last child."""
    if not parts:
        return _Sub([-half], [half], [(node, 0.0)])
    offsets, right = [0.0], list(parts[0].right)
    for part in parts[1:]:
        shared = min(len(right), len(part.left))
        shift = max(right[k] + gap - part.left[k] for k in range(shared))
        offsets.append(shift)
        right = [(part.right[k] + shift) if k < len(part.right) else right[k]
                 for k in range(max(len(right), len(part.right)))]
    middle = (offsets[0] + offsets[-1]) / 2
    depth = max(len(p.left) for p in parts)
    lefts, rights = [half * -1.0], [half]
    place = [(node, 0.0)]
    for level in range(depth):
        lo = [p.left[level] + o for p, o in zip(parts, offsets) if level < len(p.left)]
        hi = [p.right[level] + o for p, o in zip(parts, offsets) if level < len(p.right)]
        lefts.append(min(lo) - middle)
        rights.append(max(hi) - middle)
    for part, offset in zip(parts, offsets):
        place += [(item, x + offset - middle) for item, x in part.place]
    return _Sub(lefts, rights, place)
