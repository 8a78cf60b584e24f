"""The panels about the selected pixel's ray tree: the inspector (number by number, the
slide formulas filled in), the tree diagram (slides 21-23), and the 3D pane's legend
and labels.

Each function draws for a :class:`viewer.state.ViewerState` and changes it only through
its public methods.
"""

from __future__ import annotations

import weakref

import numpy as np
from imgui_bundle import imgui

from viewer.diagram import MAX_LEVELS, layout
from viewer.explain import formula_lines, num, rgb
from viewer.glyphs import shown
from viewer.orbit import project
from viewer.panels import begin_panel
from viewer.options import KINDS, LINE_MODES
from viewer.style import RAY_COLOURS

LEGEND = (("primary", "solid"), ("reflected", "dashed"), ("transmitted", "dash-dot"),
          ("shadow", "dotted"), ("blocked", "dotted, past the blocker"))
DASHES = {"solid": [(0, 28)], "dashed": [(0, 10), (16, 26)], "dash-dot": [(0, 12), (17, 19), (24, 28)]}
DOTS = [(q, q + 2) for q in range(0, 28, 5)]
TRACING = imgui.ImVec4(0.4, 0.75, 1.0, 1.0)
#: The tree each state's diagram was last scrolled to (the tree itself: a new one may
#: reuse a freed one's id): a new tree opens on its root. Weak, so a closed state goes.
_opened_on: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _u32(rgba) -> int:
    return imgui.color_convert_float4_to_u32(imgui.ImVec4(*rgba))


# ---- the 3D pane's legend and labels -----------------------------------------------------

def backed_text(draw, pos, colour: int, text: str, alpha: float = 0.75) -> None:
    """Text on a backing of the window colour, so a label stays readable over rays and lines."""
    size = imgui.calc_text_size(text)
    back = imgui.get_style_color_vec4(imgui.Col_.window_bg)
    draw.add_rect_filled((pos[0] - 2, pos[1] - 1), (pos[0] + size.x + 2, pos[1] + size.y + 1),
                         _u32((back.x, back.y, back.z, alpha)), 3.0)
    draw.add_text(pos, colour, text)


def legend(state, rect) -> None:
    """Which colour and dash is which ray: no meaning rests on colour alone. On a backing
    panel, so it reads over the checkered floor."""
    x, y, w, h = rect
    draw = imgui.get_window_draw_list()
    colours = RAY_COLOURS[state.theme]
    line = imgui.get_text_line_height() + 2
    top = y + h - line * len(LEGEND) - 6
    width = 46 + max(imgui.calc_text_size(f"{kind} ({dash})").x for kind, dash in LEGEND) + 8
    back = imgui.get_style_color_vec4(imgui.Col_.window_bg)
    draw.add_rect_filled((x + 4, top - 4), (x + width, top + line * len(LEGEND) + 2),
                         _u32((back.x, back.y, back.z, 0.85)), 4.0)
    for k, (kind, dash) in enumerate(LEGEND):
        yy = top + k * line + line / 2
        for a, b in DASHES.get(dash, DOTS):
            draw.add_line((x + 10 + a, yy), (x + 10 + b, yy), _u32(colours[kind]), 2.5)
        draw.add_text((x + 46, yy - line / 2 + 1), _u32(colours[kind]), f"{kind} ({dash})")


def scene_labels(state, labels, view, proj, rect) -> None:
    """The legend, and the frame's and markers' labels at their projected 3D points."""
    legend(state, rect)
    if not labels:
        return
    points = np.array([label.position for label in labels], dtype=np.float64)
    xy, _, visible = project(points, view, proj, rect)
    draw = imgui.get_window_draw_list()
    x, y, w, h = rect
    for label, (px, py), ok in zip(labels, xy, visible):
        if ok:                                  # above and right of its point, kept inside the view
            width = imgui.calc_text_size(label.text).x
            at = (max(x + 2, min(px + 6, x + w - width - 3)), max(y + 2, py - imgui.get_text_line_height() - 2))
            backed_text(draw, at, _u32(label.color), label.text)


# ---- the inspector -----------------------------------------------------------------------

def inspector(state, rect, expand: int | None = None) -> None:
    """The tree's rays, one line each, opening to its numbers and formulas; ``expand``
    (snapshots): that ray is shown open, scrolled to the top of the list."""
    begin_panel(state, "inspector", rect)
    if state.tree is None:
        if state.tracing:
            imgui.text_colored(TRACING, "tracing the ray tree...")
        else:
            imgui.text_wrapped("Click a pixel in the image (or step with the arrow keys) to trace it. "
                               "Its rays appear in the 3D pane and here, with the slide formulas filled in.")
        imgui.end()
        return
    right = imgui.get_cursor_screen_pos().x + imgui.get_content_region_avail().x
    for n, kind in enumerate(KINDS):
        box = imgui.get_frame_height() + imgui.get_style().item_inner_spacing.x + imgui.calc_text_size(kind).x
        if n and imgui.get_item_rect_max().x + imgui.get_style().item_spacing.x + box <= right:
            imgui.same_line()                      # the toggles wrap onto a second row when the text is large
        changed, on = imgui.checkbox(kind, kind in state.visible)
        if changed:
            state.set_visible(kind, on)
    if state.tracing:
        imgui.text_colored(TRACING, "tracing...")
    field = 0.42 * imgui.get_content_region_avail().x   # the rest is the label's, which then fits
    imgui.set_next_item_width(field)
    changed, w = imgui.slider_float("prune rays below weight", state.min_weight, 0.0, 0.5, "%.3f",
                                    imgui.SliderFlags_.always_clamp)
    if changed:
        state.set_min_weight(w)
    imgui.set_next_item_width(field)
    changed, k = imgui.combo("draw primary rays of", LINE_MODES.index(state.line_mode),
                             ["this pixel", "its row", "its column"])
    if changed:
        state.set_line_mode(LINE_MODES[k])
    if state.tree.truncated:
        imgui.text_colored(imgui.ImVec4(1, 0.6, 0.2, 1), "recording stopped at the ray cap")
    imgui.begin_child("rays", (0, 0), 0, imgui.WindowFlags_.horizontal_scrollbar)   # long rows scroll, never cut
    hovered = _ray_list(state, expand)
    imgui.end_child()
    state.hover_ray(hovered)
    imgui.end()


def _ray_list(state, expand: int | None = None) -> int | None:
    """The rays as tree nodes. A closed row out of sight is only counted, and its height
    left blank: a deep glass tree has thousands of rows, too many to draw every frame.
    Ray ``expand`` is drawn open, scrolled to the top (a snapshot's --expand)."""
    storage = imgui.get_state_storage()
    row = imgui.get_text_line_height_with_spacing()          # a closed, unframed tree node
    spacing = imgui.get_style().item_spacing.y
    top = imgui.get_scroll_y()
    bottom = top + imgui.get_window_height()
    hovered, skipped = None, 0
    for index, ray in enumerate(state.rays):
        y = imgui.get_cursor_pos_y() + skipped * row
        if (index != expand and (y + row < top or y > bottom)
                and not storage.get_int(imgui.get_id(f"###ray{index}"), 0)):
            skipped += 1
            continue
        if skipped:
            imgui.dummy((1.0, skipped * row - spacing))
            skipped = 0
        over = _ray_node(state, index, ray, index == expand)
        hovered = over if over is not None else hovered
    if skipped:
        imgui.dummy((1.0, skipped * row - spacing))
    return hovered


def _ray_node(state, index: int, ray, expand: bool = False) -> int | None:
    what = ray.hit.object_name if ray.hit else "sky"
    label = (f"{'  ' * min(ray.depth, 12)}{ray.kind}{' (TIR)' if ray.tir else ''} → {what}   w {num(ray.weight)}   "
             f"I {rgb(ray.color, 3)}###ray{index}")
    flags = imgui.TreeNodeFlags_.span_avail_width | (imgui.TreeNodeFlags_.selected if index == state.selected_ray else 0)
    if expand:
        imgui.set_scroll_here_y(0.0)
        imgui.set_next_item_open(True)
    opened = imgui.tree_node_ex(label, flags)
    hovered = index if imgui.is_item_hovered() else None
    if imgui.is_item_clicked():
        state.select_ray(index)
    if opened:
        _ray_table(index, ray)
        for line in formula_lines(ray, state.tree_scene):     # the scene the tree was traced in
            imgui.text_wrapped(shown(line))
        if ray.stop:
            imgui.text_disabled(f"stop: {ray.stop}")
        imgui.tree_pop()
    return hovered


def _ray_table(index: int, ray) -> None:
    """The ray's numbers as a two-column table whose values wrap at the pane's edge."""
    rows = [("ray", f"depth {ray.depth}, weight {num(ray.weight)}"),
            ("origin", rgb(ray.origin)), ("direction", rgb(ray.direction))]
    if ray.hit:
        h = ray.hit
        rows += [("hit", f"{h.object_name} at t = {num(h.t, 4)}, {'entering' if h.entering else 'leaving'}"),
                 ("point P", rgb(h.point)), ("normal N", rgb(h.normal)),
                 ("kr, kt", f"{num(h.kr)}, {num(h.kt)}")]
    if imgui.begin_table(f"ray numbers {index}", 2, imgui.TableFlags_.sizing_stretch_prop):
        imgui.table_setup_column("what", imgui.TableColumnFlags_.width_fixed)
        imgui.table_setup_column("value", imgui.TableColumnFlags_.width_stretch)
        for what, value in rows:
            imgui.table_next_row()
            imgui.table_next_column()
            imgui.text_disabled(what)
            imgui.table_next_column()
            imgui.text_wrapped(value)
        imgui.end_table()


# ---- the tree diagram --------------------------------------------------------------------

def diagram(state, rect) -> None:
    begin_panel(state, "tree", rect)
    if state.tree is None:
        imgui.text_disabled("the ray tree of the selected pixel is drawn here")
        imgui.end()
        return
    try:
        d = layout(state.tree.samples[0], state.rays, measure=lambda text: imgui.calc_text_size(text).x)
    except ValueError:
        imgui.text_wrapped(f"this tree is deeper than {MAX_LEVELS} levels: see the inspector's list")
        imgui.end()
        return
    line = imgui.get_text_line_height()
    pad = 2.0 * line
    avail = imgui.get_content_region_avail()
    # A level is at least a node, its label and an edge label high; wider or deeper
    # trees than the pane scroll instead of overlapping.
    dy = max(3.0 * line, (avail.y - 2 * pad) / max(d.levels - 1, 1))
    imgui.begin_child("tree", (0, 0), 0, imgui.WindowFlags_.horizontal_scrollbar)
    origin = imgui.get_cursor_screen_pos()
    spare = max(0.0, imgui.get_content_region_avail().x - 2 * pad - d.width) / 2   # centre a narrow tree
    imgui.dummy((d.width + 2 * pad, pad + (d.levels - 1) * dy + 2 * line))
    if _opened_on.get(state) is not state.tree:          # a new tree opens at its root (a deep glass
        _opened_on[state] = state.tree                   # tree's is thousands of points right of its left edge)
        root_x = pad + spare + next(node for node in d.nodes.values() if node.level == 0).x
        width = imgui.get_window_width()
        imgui.set_scroll_x(root_x - width / 2 if root_x > 0.8 * width else 0.0)

    def at(x, level):
        return (origin.x + pad + spare + x, origin.y + pad / 2 + level * dy)

    def centred(draw, point, colour, label):
        draw.add_text((point[0] - imgui.calc_text_size(label).x / 2, point[1] + 6), colour, label)

    draw = imgui.get_window_draw_list()
    colours = RAY_COLOURS[state.theme]
    text = _u32(imgui.get_style_color_vec4(imgui.Col_.text))
    for parent, child, label in d.edges:
        a, b = at(d.nodes[parent].x, d.nodes[parent].level), at(d.nodes[child].x, d.nodes[child].level)
        draw.add_line(a, b, _u32(colours[d.nodes[child].kind]), 2.0)
        # the edge's letter 70% of the way down: below the parent's label, above the child
        draw.add_text((a[0] + (b[0] - a[0]) * 0.7 + 4, a[1] + (b[1] - a[1]) * 0.7 - line / 2), text, label)
    mouse = imgui.get_mouse_pos()
    for leaf in d.leaves:
        a, b = at(d.nodes[leaf.parent].x, d.nodes[leaf.parent].level), at(leaf.x, leaf.level)
        colour = colours["blocked"] if leaf.blocked else colours["shadow"]
        draw.add_line(a, b, _u32(colour), 1.0)
        draw.add_circle_filled(b, 2.5, _u32(colour))
        centred(draw, b, _u32(colour), leaf.label)
        if imgui.is_window_hovered() and abs(mouse.x - b[0]) < 10 and abs(mouse.y - b[1] - line / 2) < line:
            imgui.set_tooltip(f"shadow ray to {leaf.label}: S = {num(leaf.transmittance)}"
                              + (" (blocked)" if leaf.blocked else " (lit)"))
    clicked = imgui.is_mouse_clicked(imgui.MouseButton_.left) and imgui.is_window_hovered()
    for tag, node in d.nodes.items():
        c = at(node.x, node.level)
        selected = tag in (state.selected_ray, state.hovered_ray)
        draw.add_circle_filled(c, 7.0 if selected else 5.0, _u32(colours[node.kind]))
        centred(draw, c, text, node.label)
        if clicked and (mouse.x - c[0]) ** 2 + (mouse.y - c[1]) ** 2 < 100:
            state.select_ray(tag)
    imgui.end_child()
    imgui.end()