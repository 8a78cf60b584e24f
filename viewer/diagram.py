"""The ray tree drawn as the lecture draws it (slides 21–23): a 2D layout, no GUI here.

Nodes are the hits of one sample's tree, labelled by object name (a ray that
leaves the scene ends in a "sky" leaf); edges are labelled R (reflected) and
T (transmitted); each hit has leaves L0, L1, ... for its shadow rays, dark when
the light is blocked. Positions are in a unit box: x in [0, 1], y = depth level.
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


def layout(root: Ray, rays: list[Ray]) -> Diagram:
    """A tidy layout: leaves (shadow leaves and childless hits) get consecutive x
    slots from left to right, and each hit sits over the middle of its children."""
    index = {id(r): k for k, r in enumerate(rays)}
    nodes: dict[int, Node] = {}
    leaves: list[Leaf] = []
    edges: list[tuple[int, int, str]] = []
    slot = [0]

    def place(ray: Ray, level: int) -> float:       # iterative enough: depth ≤ max_depth levels
        tag = index[id(ray)]
        xs = []
        for s in ray.shadow:
            leaves.append(Leaf(tag, f"L{s.light}", slot[0], level + 1, s.transmittance < 1.0, s.transmittance))
            xs.append(slot[0])
            slot[0] += 1
        for child in ray.children:
            edge = "T" if child.kind == "transmitted" else ("R (TIR)" if child.tir else "R")
            edges.append((tag, index[id(child)], edge))
            xs.append(place(child, level + 1))
        if not xs:
            xs.append(slot[0])
            slot[0] += 1
        x = (min(xs) + max(xs)) / 2
        label = ray.hit.object_name if ray.hit else "sky"
        nodes[tag] = Node(tag, label, x, level, ray.kind, ray.hit is not None,
                          [index[id(c)] for c in ray.children])
        return x

    stack_limit_safe(root)
    place(root, 0)
    width = max(slot[0] - 1, 1)
    for node in nodes.values():
        node.x /= width
    for leaf in leaves:
        leaf.x /= width
    levels = 1 + max([n.level for n in nodes.values()] + [leaf.level for leaf in leaves])
    return Diagram(nodes, leaves, edges, levels)


#: Diagrams deeper than this are not laid out (a tree of a TIR-trapped ray has
#: thousands of levels; the inspector's list shows it instead).
MAX_LEVELS = 64


def stack_limit_safe(root: Ray) -> None:
    depth = max(r.depth for r in root.walk()) - root.depth
    if depth > MAX_LEVELS:
        raise ValueError(f"the tree is {depth} levels deep; the diagram shows up to {MAX_LEVELS}")
