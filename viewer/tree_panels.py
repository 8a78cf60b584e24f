"""The panels about the selected pixel's ray tree: the inspector (number by number, the
slide formulas filled in), the tree diagram (slides 21-23), and the 3D pane's legend
and labels.

Each function draws for a :class:`viewer.state.ViewerState` and changes it only through
its public methods.
"""

from __future__ import annotations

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


def _u32(rgba) -> int:
    return imgui.color_convert_float4_to_u32(imgui.ImVec4(*rgba))


# ---- the 3D pane's legend and labels -----------------------------------------------------

def legend(state, rect) -> None:
    """Which colour and dash is which ray: no meaning rests on colour alone."""
    x, y, w, h = rect
    draw = imgui.get_window_draw_list()
    colours = RAY_COLOURS[state.theme]
    line = imgui.get_text_line_height() + 2
    top = y + h - line * len(LEGEND) - 6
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
    for label, (px, py), ok in zip(labels, xy, visible):
        if ok:
            draw.add_text((px + 4, py - 8), _u32(label.color), label.text)


# ---- the inspector -----------------------------------------------------------------------

def inspector(state, rect) -> None:
    begin_panel("Inspector: the ray tree, number by number", rect)
    if state.tree is None:
        if state.tracing:
            imgui.text_colored(TRACING, "tracing the ray tree...")
        else:
            imgui.text_wrapped("Click a pixel in the image (or step with the arrow keys) to trace it. "
                               "Its rays appear in the 3D pane and here, with the slide formulas filled in.")
        imgui.end()
        return
    for kind in KINDS:
        changed, on = imgui.checkbox(kind, kind in state.visible)
        if changed:
            state.set_visible(kind, on)
        imgui.same_line()
    if state.tracing:
        imgui.text_colored(TRACING, "tracing...")
    imgui.new_line()
    changed, w = imgui.slider_float("prune rays below weight", state.min_weight, 0.0, 0.5, "%.3f",
                                    imgui.SliderFlags_.always_clamp)
    if changed:
        state.set_min_weight(w)
    changed, k = imgui.combo("draw primary rays of", LINE_MODES.index(state.line_mode),
                             ["this pixel", "its row", "its column"])
    if changed:
        state.set_line_mode(LINE_MODES[k])
    if state.tree.truncated:
        imgui.text_colored(imgui.ImVec4(1, 0.6, 0.2, 1), "recording stopped at the ray cap")
    imgui.begin_child("rays")
    hovered = _ray_list(state)
    imgui.end_child()
    state.hover_ray(hovered)
    imgui.end()


def _ray_list(state) -> int | None:
    """The rays as tree nodes. A closed row out of sight is only counted, and its height
    left blank: a deep glass tree has thousands of rows, too many to draw every frame."""
    storage = imgui.get_state_storage()
    row = imgui.get_text_line_height_with_spacing()          # a closed, unframed tree node
    spacing = imgui.get_style().item_spacing.y
    top = imgui.get_scroll_y()
    bottom = top + imgui.get_window_height()
    hovered, skipped = None, 0
    for index, ray in enumerate(state.rays):
        y = imgui.get_cursor_pos_y() + skipped * row
        if (y + row < top or y > bottom) and not storage.get_int(imgui.get_id(f"###ray{index}"), 0):
            skipped += 1
            continue
        if skipped:
            imgui.dummy((1.0, skipped * row - spacing))
            skipped = 0
        over = _ray_node(state, index, ray)
        hovered = over if over is not None else hovered
    if skipped:
        imgui.dummy((1.0, skipped * row - spacing))
    return hovered


def _ray_node(state, index: int, ray) -> int | None:
    what = ray.hit.object_name if ray.hit else "sky"
    label = (f"{'  ' * ray.depth}{ray.kind}{' (TIR)' if ray.tir else ''} -> {what}   w {num(ray.weight)}   "
             f"I {rgb(ray.color, 3)}###ray{index}")
    flags = imgui.TreeNodeFlags_.span_avail_width | (imgui.TreeNodeFlags_.selected if index == state.selected_ray else 0)
    opened = imgui.tree_node_ex(label, flags)
    hovered = index if imgui.is_item_hovered() else None
    if imgui.is_item_clicked():
        state.select_ray(index)
    if opened:
        imgui.text(f"depth {ray.depth}, weight {num(ray.weight)}, origin {rgb(ray.origin)}, direction {rgb(ray.direction)}")
        if ray.hit:
            h = ray.hit
            imgui.text(f"t = {num(h.t, 4)}  point {rgb(h.point)}  normal {rgb(h.normal)}  "
                       f"{'entering' if h.entering else 'leaving'} {h.object_name}  kr = {num(h.kr)}, kt = {num(h.kt)}")
        for line in formula_lines(ray, state.tree_scene):     # the scene the tree was traced in
            imgui.text(shown(line))
        if ray.stop:
            imgui.text_disabled(f"stop: {ray.stop}")
        imgui.tree_pop()
    return hovered


# ---- the tree diagram --------------------------------------------------------------------

def diagram(state, rect) -> None:
    begin_panel("Ray tree (slides 21-23)", rect)
    if state.tree is None:
        imgui.text_disabled("the ray tree of the selected pixel is drawn here")
        imgui.end()
        return
    try:
        d = layout(state.tree.samples[0], state.rays)
    except ValueError:
        imgui.text_wrapped(f"this tree is deeper than {MAX_LEVELS} levels: see the inspector's list")
        imgui.end()
        return
    origin = imgui.get_cursor_screen_pos()
    avail = imgui.get_content_region_avail()
    pad = 40.0
    width, height = max(avail.x - 2 * pad, 1), max(avail.y - 2 * pad, 1)
    dy = height / max(d.levels - 1, 1)

    def at(x, level):
        return (origin.x + pad + x * width, origin.y + pad / 2 + level * dy)

    draw = imgui.get_window_draw_list()
    colours = RAY_COLOURS[state.theme]
    text = _u32(imgui.get_style_color_vec4(imgui.Col_.text))
    for parent, child, label in d.edges:
        a, b = at(d.nodes[parent].x, d.nodes[parent].level), at(d.nodes[child].x, d.nodes[child].level)
        draw.add_line(a, b, _u32(colours[d.nodes[child].kind]), 2.0)
        draw.add_text(((a[0] + b[0]) / 2 + 4, (a[1] + b[1]) / 2 - 8), text, label)
    mouse = imgui.get_mouse_pos()
    for leaf in d.leaves:
        a, b = at(d.nodes[leaf.parent].x, d.nodes[leaf.parent].level), at(leaf.x, leaf.level)
        colour = colours["blocked"] if leaf.blocked else colours["shadow"]
        draw.add_line(a, b, _u32(colour), 1.0)
        draw.add_text((b[0] - 7, b[1] + 2), _u32(colour), leaf.label)
        if imgui.is_window_hovered() and abs(mouse.x - b[0]) < 10 and abs(mouse.y - b[1] - 8) < 10:
            imgui.set_tooltip(f"shadow ray to {leaf.label}: S = {num(leaf.transmittance)}"
                              + (" (blocked)" if leaf.blocked else " (lit)"))
    clicked = imgui.is_mouse_clicked(imgui.MouseButton_.left) and imgui.is_window_hovered()
    for tag, node in d.nodes.items():
        c = at(node.x, node.level)
        selected = tag in (state.selected_ray, state.hovered_ray)
        draw.add_circle_filled(c, 7.0 if selected else 5.0, _u32(colours[node.kind]))
        draw.add_text((c[0] + 8, c[1] - 7), text, node.label)
        if clicked and (mouse.x - c[0]) ** 2 + (mouse.y - c[1]) ** 2 < 100:
            state.select_ray(tag)
    imgui.end()
