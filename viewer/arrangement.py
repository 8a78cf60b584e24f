"""How the viewer's panes are arranged: which pane sits beside which, which share a place
as tabs, which float in a window of their own and which are hidden.

Data only, with no ImGui, so that a session keeps an arrangement as JSON and a test
checks one without a display; :mod:`viewer.docking` builds it with Dear ImGui's docking
and reads back what the teacher has made of it by dragging.

An arrangement is a tree. A :class:`Split` cuts its rectangle in two across an axis:
``"x"`` puts its parts side by side, ``"y"`` one above the other, and ``at`` is the first
part's share (0 < at < 1). A :class:`Tabs` leaf holds one or more panes as tabs, ``front``
the one shown. In a session (its ``layout`` table)::

    "panes": {"split": "x", "at": 0.75, "parts": [
                {"split": "y", "at": 0.62, "parts": [{"tabs": ["scene", "image"]}, {"tabs": ["tree"]}]},
                {"tabs": ["controls", "inspector"], "front": "inspector"}]},
    "floating": {"image": [900, 80, 500, 400]},
    "hidden": ["tree"]

A pane left out of the tree, not floating and not hidden, goes back to where the default
arrangement has it.
"""

from __future__ import annotations

import dataclasses

from tracer.table import Table, show

#: Every pane, in the order the View menu lists them ("lesson" only while a lesson plays).
PANES = ("scene", "image", "controls", "inspector", "tree", "lesson")
#: Their names in the View menu and on their tabs.
TITLES = {"scene": "3D scene", "image": "Image (slides 11-13)", "controls": "Controls",
          "inspector": "Inspector: the ray tree, number by number", "tree": "Ray tree (slides 21-23)",
          "lesson": "Lesson"}
SIDE = 400.0                  # points: the right-hand column at least, at text scale 1 (its fields fit)
LESSON_SHARE = 0.56           # of the right-hand column's height, for the lesson above the controls
#: Two arrangements whose cuts differ by less than this share of their rectangles are the same.
TOLERANCE = 1e-3
FONT_SIZE, FRAME_PADDING = 15.0, 3.0   # points at text scale 1 (viewer.fonts.SIZE; ImGui's FramePadding.y)


def bar_height(text_scale: float = 1.0) -> float:
    """The menu bar's height, and a docked pane's tab bar's: the font's (its size times the
    text scale, rounded to whole points as ImGui rounds it) and the frame padding twice."""
    return float(int(FONT_SIZE * text_scale + 0.5)) + 2 * FRAME_PADDING


@dataclasses.dataclass
class Panes:
    """The viewer state's part of it: the teacher's arrangement (None: :func:`default`,
    which follows the window and the text size), the hidden panes, and a revision that
    a new build follows (a session opened, the layout reset)."""

    arrangement: "Arrangement | None" = None
    hidden: frozenset = frozenset()
    revision: int = 0

    def arranged(self, arrangement: "Arrangement") -> None:
        """What the teacher made by dragging: kept (for the session), nothing rebuilt."""
        self.arrangement = arrangement

    def load(self, arrangement: "Arrangement | None", hidden=()) -> None:
        self.arrangement, self.hidden = arrangement, frozenset(hidden)
        self.revision += 1

    def reset(self) -> None:
        """The default arrangement, every pane shown."""
        self.load(None)

    def set_shown(self, pane: str, shown: bool) -> None:
        self.hidden = self.hidden - {pane} if shown else self.hidden | {pane}


@dataclasses.dataclass(frozen=True)
class Tabs:
    panes: tuple[str, ...]
    front: str | None = None          # None: the first

    def shown(self) -> str:
        return self.front if self.front in self.panes else self.panes[0]


@dataclasses.dataclass(frozen=True)
class Split:
    axis: str                         # "x": side by side, "y": one above the other
    at: float                         # the first part's share of the rectangle
    first: "Tabs | Split"
    second: "Tabs | Split"


Node = Tabs | Split


@dataclasses.dataclass(frozen=True)
class Arrangement:
    root: Node | None                                   # None: every pane floats
    floating: tuple[tuple[str, tuple[float, float, float, float]], ...] = ()   # (pane, (x, y, w, h) points)

    def docked(self) -> tuple[str, ...]:
        return tuple(leaves(self.root)) if self.root is not None else ()


def leaves(node: Node):
    """The panes of ``node``, left to right and top to bottom."""
    if isinstance(node, Tabs):
        yield from node.panes
    else:
        yield from leaves(node.first)
        yield from leaves(node.second)


def tab_leaves(node: Node):
    """The :class:`Tabs` places of ``node``, left to right and top to bottom."""
    if isinstance(node, Tabs):
        yield node
    else:
        yield from tab_leaves(node.first)
        yield from tab_leaves(node.second)


def default(width: float, height: float, text_scale: float = 1.0, lesson: bool = False) -> Arrangement:
    """The viewer's arrangement until the teacher changes it: the 3D pane and the image side
    by side on top, the inspector and the tree diagram under them, the controls (under the
    lesson, when one plays) on the right. The right-hand column widens with the text, up to
    45% of the window, so that larger text is not cut off."""
    top = bar_height(text_scale)
    side = min(max(SIDE, 0.25 * width) * text_scale, 0.45 * width)
    upper = max(200.0, 0.62 * (height - top))
    right: Node = Tabs(("controls",))
    if lesson:
        right = Split("y", LESSON_SHARE, Tabs(("lesson",)), right)
    main = Split("y", min(upper / max(height - top, 1.0), 0.9),
                 Split("x", 0.5, Tabs(("scene",)), Tabs(("image",))),
                 Split("x", 0.5, Tabs(("inspector",)), Tabs(("tree",))))
    return Arrangement(Split("x", (width - side) / width, main, right))


def same(a: Arrangement | None, b: Arrangement | None) -> bool:
    """Whether ``a`` and ``b`` put every pane in the same place (cuts within TOLERANCE,
    floating windows within a point)."""
    if a is None or b is None:
        return a is b
    if dict(a.floating).keys() != dict(b.floating).keys():
        return False
    for pane, rect in a.floating:
        if any(abs(p - q) > 1.0 for p, q in zip(rect, dict(b.floating)[pane])):
            return False
    return _same_node(a.root, b.root)


def _same_node(a: Node | None, b: Node | None) -> bool:
    if isinstance(a, Tabs) and isinstance(b, Tabs):
        return a.panes == b.panes and a.shown() == b.shown()
    if isinstance(a, Split) and isinstance(b, Split):
        return (a.axis == b.axis and abs(a.at - b.at) < TOLERANCE
                and _same_node(a.first, b.first) and _same_node(a.second, b.second))
    return a is None and b is None


def completed(arrangement: Arrangement, panes: tuple[str, ...], hidden, width: float, height: float,
              text_scale: float = 1.0) -> Arrangement:
    """``arrangement`` with only ``panes`` (those this viewer shows), and every one of
    them that it leaves out (and does not hide) put back where :func:`default` has it:
    beside its default neighbour, cut as the default cuts them (the lesson above the
    controls), or as a tab of the first place when its neighbours are gone too."""
    root = _only(arrangement.root, panes)
    floating = tuple((p, r) for p, r in arrangement.floating if p in panes)
    placed = set(leaves(root) if root is not None else ()) | {p for p, _ in floating} | set(hidden)
    home = default(width, height, text_scale, "lesson" in panes).root
    for pane in panes:
        if pane not in placed:
            root = Tabs((pane,)) if root is None else _put_back(root, pane, home)
            placed.add(pane)
    return Arrangement(root, floating)


def _only(node: Node | None, panes) -> Node | None:
    if node is None:
        return None
    if isinstance(node, Tabs):
        kept = tuple(p for p in node.panes if p in panes)
        return Tabs(kept, node.front if node.front in kept else None) if kept else None
    first, second = _only(node.first, panes), _only(node.second, panes)
    if first is None or second is None:
        return first or second
    return dataclasses.replace(node, first=first, second=second)


def _put_back(root: Node, pane: str, home: Node) -> Node:
    """``pane`` into ``root`` where the default tree ``home`` has it: going up from its
    default place, the first split whose other part has a pane ``root`` holds cuts that
    pane's place the same way, ``pane`` on its default side."""
    present = set(leaves(root))
    for split in reversed(_ancestors(home, pane)):
        first_side = pane in set(leaves(split.first))
        beside = {p for p in leaves(split.second if first_side else split.first) if p in present}
        if beside:
            alone = Tabs((pane,))
            return _wrap(root, beside, lambda place: dataclasses.replace(
                split, first=alone if first_side else place, second=place if first_side else alone))
    return _add_tab(root, pane)                 # (a pane the default does not have)


def _ancestors(node: Node, pane: str) -> list[Split]:
    """The splits from the root of ``node`` down to ``pane``'s place."""
    if isinstance(node, Tabs):
        return []
    part = node.first if pane in set(leaves(node.first)) else node.second
    return [node] + _ancestors(part, pane)


def _wrap(node: Node, panes: set, around) -> Node:
    """``node`` with its smallest part that holds all of ``panes`` replaced by ``around(part)``."""
    if isinstance(node, Split):
        for side in ("first", "second"):
            part = getattr(node, side)
            if panes <= set(leaves(part)):
                return dataclasses.replace(node, **{side: _wrap(part, panes, around)})
    return around(node)


def _add_tab(node: Node, pane: str) -> Node:
    """``node`` with ``pane`` a tab of its first place."""
    if isinstance(node, Tabs):
        return Tabs(node.panes + (pane,), node.front)
    return dataclasses.replace(node, first=_add_tab(node.first, pane))


# ---- sessions ---------------------------------------------------------------------------------

def to_data(arrangement: Arrangement) -> dict:
    """``{"panes": tree or null, "floating": {pane: [x, y, w, h]}}`` for a session's layout."""
    return {"panes": _node_data(arrangement.root) if arrangement.root is not None else None,
            "floating": {pane: [round(float(v), 1) for v in rect] for pane, rect in arrangement.floating}}


def _node_data(node: Node) -> dict:
    if isinstance(node, Tabs):
        data = {"tabs": list(node.panes)}
        if node.front is not None and node.front != node.panes[0]:
            data["front"] = node.front
        return data
    return {"split": node.axis, "at": round(float(node.at), 4), "parts": [_node_data(node.first), _node_data(node.second)]}


def panes_data(arrangement: Arrangement | None, hidden=()) -> dict:
    """A session's ``layout.panes``, ``floating`` and ``hidden`` (panes null: the default)."""
    data = to_data(arrangement) if arrangement is not None else {"panes": None, "floating": {}}
    return {**data, "hidden": [p for p in PANES if p in hidden]}


def read_panes(file: str, layout: Table) -> tuple[Arrangement | None, tuple[str, ...]]:
    """A session's arrangement (None: the default) and hidden panes, checked."""
    panes, floating = layout.data.get("panes"), layout.data.get("floating")
    arrangement = None if panes is None and not floating else from_data(file, panes, floating)
    hidden = layout.data.get("hidden") or []
    if not (isinstance(hidden, list) and all(isinstance(p, str) for p in hidden)):
        layout.fail(f"must be a list of panes ({', '.join(PANES)}), got {show(hidden)}", "hidden")
    for pane in hidden:
        if pane not in PANES:
            layout.fail(f"must name panes among {', '.join(PANES)}, got '{pane}'", "hidden")
    return arrangement, tuple(p for p in PANES if p in hidden)


def from_data(file: str, panes, floating) -> Arrangement:
    """Check a session's ``layout.panes`` and ``layout.floating`` (raises
    :class:`tracer.table.SceneError` naming the file and the key)."""
    seen: set[str] = set()
    root = None if panes is None else _read_node(file, "layout.panes", panes, seen)
    rects = []
    if floating is not None:
        t = Table(file, "layout.floating", floating, PANES)
        for pane, rect in floating.items():
            if pane in seen:
                t.fail("is also docked in layout.panes", pane)
            if not (isinstance(rect, list) and len(rect) == 4 and all(_is_number(v) for v in rect)):
                t.fail(f"must be [x, y, width, height] in points, got {show(rect)}", pane)
            if not (rect[2] > 0 and rect[3] > 0):
                t.fail(f"must have a width and a height above 0, got {show(rect)}", pane)
            rects.append((pane, tuple(float(v) for v in rect)))
    return Arrangement(root, tuple(rects))


def _read_node(file: str, name: str, data, seen: set) -> Node:
    if isinstance(data, dict) and "tabs" in data:
        t = Table(file, name, data, ("tabs", "front"))
        tabs = data["tabs"]
        if not (isinstance(tabs, list) and tabs and all(isinstance(p, str) for p in tabs)):
            t.fail(f"must be a list of panes ({', '.join(PANES)}), got {show(tabs)}", "tabs")
        for pane in tabs:
            if pane not in PANES:
                t.fail(f"must name panes among {', '.join(PANES)}, got '{pane}'", "tabs")
            if pane in seen:
                t.fail(f"has '{pane}', which is already placed", "tabs")
            seen.add(pane)
        return Tabs(tuple(tabs), t.string("front", None, tuple(tabs)))
    t = Table(file, name, data, ("split", "at", "parts"))
    if not t.has("split"):
        t.fail("must be {\"tabs\": [...]} or {\"split\": \"x\" or \"y\", \"at\": share, \"parts\": [two]}")
    axis = t.string("split", "x", ("x", "y"))
    at = t.number("at", 0.5, above=0)
    if not at < 1:
        t.fail(f"must be < 1 (the first part's share), got {show(data['at'])}", "at")
    parts = data.get("parts")
    if not (isinstance(parts, list) and len(parts) == 2):
        t.fail(f"must be a list of two parts, got {show(parts)}", "parts")
    first, second = (_read_node(file, f"{name}.parts[{k}]", part, seen) for k, part in enumerate(parts))
    return Split(axis, at, first, second)


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and v == v and abs(v) != float("inf")
