"""The panes as Dear ImGui dock windows: built from a :class:`viewer.arrangement.Arrangement`
with ImGui's dock builder, and read back as one after the teacher has dragged a divider,
moved a pane into another's tabs, or pulled one out into a window of its own.

The dock space sits in a host window of its own at a rectangle the viewer gives (under the
menu bar), not over ImGui's viewport, so that where each pane lands follows from the
arrangement and the window size alone: :func:`rects` computes it with no ImGui, as Dear
ImGui's ``DockNodeTreeUpdatePosSize`` does (the two parts of a split share its length less
the 2-point splitter, the first rounded to whole points), and the builder gives every node
that exact size. A snapshot records the panes' rectangles from :func:`rects` on a machine
with no GL, and they are where the frame draws them.
"""

from __future__ import annotations

from imgui_bundle import imgui

from viewer.arrangement import PANES, TITLES, Arrangement, Split, Tabs, leaves, same, tab_leaves

D = imgui.internal
HOST = "###raytree dock host"
SPLITTER = 2.0            # points between the two parts of a split (IMGUI_DOCK_SPLITTER_SIZE)
MIN_PART = 32.0           # ImGui's WindowMinSize: a part is at least half of twice this
HOST_FLAGS = (imgui.WindowFlags_.no_title_bar | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_resize
              | imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_bring_to_front_on_focus
              | imgui.WindowFlags_.no_nav_focus | imgui.WindowFlags_.no_background | imgui.WindowFlags_.no_docking
              | imgui.WindowFlags_.no_scrollbar | imgui.WindowFlags_.no_saved_settings)
#: Every node: a pane closes by its tab's own button (one per tab, not one more per node).
NODE_FLAGS = D.DockNodeFlagsPrivate_.no_close_button | D.DockNodeFlagsPrivate_.no_window_menu_button
#: Frames after a build before what ImGui shows is taken as the built arrangement (the
#: windows find their nodes on the first).
SETTLE = 2


def window_name(pane: str, title: str | None = None) -> str:
    """The pane's ImGui window: its title, and ``###pane`` so that the title may change."""
    return f"{title or TITLES[pane]}###{pane}"


# ---- where each pane lands, with no ImGui -------------------------------------------------------

def rects(arrangement: Arrangement, area) -> dict[str, tuple]:
    """Each pane's rectangle (x, y, w, h, in points) in the dock space ``area``: the front
    tab of each place gets the place's, a floating pane its own. (A hidden pane is not in
    the arrangement built: :func:`viewer.arrangement.completed` leaves it out.)"""
    out = dict(arrangement.floating)
    if arrangement.root is not None:
        _place(arrangement.root, tuple(area), out)
    return out


def _place(node, rect, out) -> None:
    if isinstance(node, Tabs):
        out[node.shown()] = rect
        return
    first, second = _parts(node, rect)
    _place(node.first, first, out)
    _place(node.second, second, out)


def _parts(node: Split, rect):
    """The two parts of a split's rectangle, as ImGui sizes them."""
    x, y, w, h = rect
    axis = 0 if node.axis == "x" else 1
    length = (w, h)[axis]
    avail = max(length - SPLITTER, 0.0)
    low = float(int(min(avail, 2 * MIN_PART) * 0.5))
    size0 = max(low, float(int(avail * node.at + 0.5)))
    size1 = avail - size0
    if axis == 0:
        return (x, y, size0, h), (x + size0 + SPLITTER, y, size1, h)
    return (x, y, w, size0), (x, y + size0 + SPLITTER, w, size1)


# ---- building it in ImGui and reading it back ---------------------------------------------------

class Docking:
    """The dock space of one ImGui context: :meth:`dock_space` once a frame before the
    panes' windows, :meth:`read` after them."""

    def __init__(self):
        self.built_key = None
        self.frames = 0               # since the last build
        self.baseline: Arrangement | None = None   # what ImGui showed once the build settled
        self.arrangement: Arrangement | None = None
        self.to_place: dict[str, tuple] = {}       # floating panes: their rectangle, on the frame after a build
        self.dock_id = 0

    def dock_space(self, arrangement: Arrangement, area, key) -> None:
        """Submit the dock space over ``area``; (re)build ``arrangement`` in it when ``key``
        changed (its floating panes then take their rectangles: :meth:`place`)."""
        x, y, w, h = area
        imgui.set_next_window_pos((x, y))
        imgui.set_next_window_size((w, h))
        imgui.push_style_var(imgui.StyleVar_.window_padding, (0.0, 0.0))
        imgui.push_style_var(imgui.StyleVar_.window_rounding, 0.0)
        imgui.push_style_var(imgui.StyleVar_.window_border_size, 0.0)
        imgui.begin(HOST, None, HOST_FLAGS)
        imgui.pop_style_var(3)
        dock_id = imgui.get_id("panes")
        if key != self.built_key:
            self._build(dock_id, arrangement, (w, h))
            self.built_key, self.frames, self.baseline = key, 0, None
        self.arrangement = arrangement
        self.frames += 1
        imgui.dock_space(dock_id, (w, h), NODE_FLAGS)
        imgui.end()
        self.dock_id = dock_id

    def _build(self, dock_id: int, arrangement: Arrangement, size) -> None:
        D.dock_builder_remove_node(dock_id)
        D.dock_builder_add_node(dock_id, D.DockNodeFlagsPrivate_.dock_space)
        D.dock_builder_set_node_size(dock_id, size)
        if arrangement.root is not None:
            self._split(dock_id, arrangement.root, (0.0, 0.0, *size))
        for pane, _ in arrangement.floating:
            D.dock_builder_dock_window(f"###{pane}", 0)      # out of any node: its own window
        D.dock_builder_finish(dock_id)
        self.to_place = dict(arrangement.floating)

    def _split(self, node_id: int, node, rect) -> None:
        if isinstance(node, Tabs):
            for pane in node.panes:
                D.dock_builder_dock_window(f"###{pane}", node_id)
            return
        first, second = _parts(node, rect)
        result = D.dock_builder_split_node(node_id, imgui.Dir.left if node.axis == "x" else imgui.Dir.up, node.at)
        for child, part, sub in ((result.id_at_dir, first, node.first), (result.id_at_opposite_dir, second, node.second)):
            D.dock_builder_set_node_size(child, (part[2], part[3]))     # exactly what rects() computes
            self._split(child, sub, part)

    def place(self, pane: str) -> None:
        """Before a floating pane's window begins: where the arrangement puts it, once."""
        rect = self.to_place.pop(pane, None)
        if rect is not None:
            imgui.set_next_window_pos(rect[:2])
            imgui.set_next_window_size(rect[2:])

    def select_fronts(self) -> None:
        """The frame after a build, when the windows are in their nodes: each leaf's front tab."""
        if self.frames != 1 or self.arrangement is None or self.arrangement.root is None:
            return
        for node in tab_leaves(self.arrangement.root):
            if node.front is not None and node.front != node.panes[0]:
                window = D.find_window_by_name(f"###{node.front}")
                if window is not None and window.dock_node is not None:
                    window.dock_node.selected_tab_id = window.tab_id

    def read(self, panes) -> Arrangement | None:
        """What ImGui shows now, as an arrangement, once the last build has settled; None
        before, or when it is still the arrangement built."""
        if self.frames <= SETTLE:
            return None
        now = read_arrangement(panes, self.dock_id)
        if self.baseline is None:
            self.baseline = now
            return None
        if same(now, self.baseline):
            return None
        self.baseline = now
        return now


def read_arrangement(panes, dock_id: int) -> Arrangement:
    """The dock tree ImGui holds for ``panes`` (those shown: a hidden one is not in it), and
    the panes that float."""
    leaf_of, floating, nodes, parent_of = {}, [], {}, {}
    for pane in panes:
        window = D.find_window_by_name(f"###{pane}")
        if window is None:
            continue
        node = window.dock_node
        if node is None or window.dock_id == 0:
            floating.append((pane, (window.pos.x, window.pos.y, window.size.x, window.size.y)))
            continue
        leaf_of[pane] = node.id_
        while node is not None and node.id_ != dock_id:     # up to the dock space
            nodes[node.id_] = node
            parent = node.parent_node
            parent_of[node.id_] = parent.id_ if parent is not None else None
            node = parent
        if node is not None:
            nodes[node.id_] = node
    children: dict[int, list] = {}
    for child, parent in parent_of.items():
        if parent is not None:
            children.setdefault(parent, []).append(child)
    root = _read_node(dock_id, nodes, children, leaf_of) if dock_id in nodes else None
    return Arrangement(root, tuple(floating))


def _read_node(node_id: int, nodes, children, leaf_of):
    node = nodes[node_id]
    kids = children.get(node_id, [])
    if not kids:
        here = [p for p, n in leaf_of.items() if n == node_id]
        order = _tab_order(node)
        here.sort(key=lambda p: order.get(p, len(order) + PANES.index(p)))
        if not here:
            return None
        front = node.visible_window.name.rpartition("###")[2] if node.visible_window is not None else None
        return Tabs(tuple(here), front if front in here and front != here[0] else None)
    axis = 0 if node.split_axis == 0 else 1
    kids.sort(key=lambda k: (nodes[k].pos.x, nodes[k].pos.y)[axis])
    parts = [(_read_node(k, nodes, children, leaf_of), nodes[k]) for k in kids]
    parts = [(p, n) for p, n in parts if p is not None]
    if len(parts) == 1:
        return parts[0][0]
    if not parts:
        return None
    (first, a), (second, b) = parts[:2]
    size_a, size_b = (_length(a, axis), _length(b, axis))
    return Split("x" if axis == 0 else "y", size_a / max(size_a + size_b, 1e-9), first, second)


def _length(node, axis: int) -> float:
    ref = (node.size_ref.x, node.size_ref.y)[axis]
    return ref if ref > 0 else (node.size.x, node.size.y)[axis]


def _tab_order(node) -> dict[str, int]:
    """Pane -> its place in the node's tab bar (the teacher may have dragged tabs round)."""
    bar = node.tab_bar
    if bar is None:
        return {}
    order = {}
    for k in range(bar.tabs.size()):
        window = bar.tabs[k].window
        if window is not None:
            order[window.name.rpartition("###")[2]] = k
    return order
