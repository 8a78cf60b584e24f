"""The lesson panel, the lesson's labels and pointers in the 3D pane, and its keys.

Each function draws what a :class:`lessons.runner.LessonRun` holds and changes it only through
its methods (a step changes the viewer state; drawing never does). The step text is Markdown,
drawn with imgui-bundle's ``rich_md`` (the former ``imgui_md``): :class:`Markdown` makes its
context in the GL target's ImGui context, and its fonts load at the first render, in the GLFW
window and the EGL offscreen target alike (ImGui 1.92 builds glyphs on demand, and
:class:`viewer.gl.imgui_renderer.ImGuiRenderer` uploads them).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from imgui_bundle import imgui

from lessons.slides import slide_names
from tracer.loader import ASSETS
from viewer.explain import formula_lines
from viewer.lines import DASHED, SOLID, LineSet
from viewer.orbit import project
from viewer.panels import begin_panel

#: right / not yet / checking, per theme (the light one is for a projector: darker inks)
VERDICT = {"dark": ((0.35, 0.8, 0.4, 1), (1.0, 0.55, 0.3, 1), (0.6, 0.7, 0.9, 1)),
           "light": ((0.05, 0.45, 0.1, 1), (0.7, 0.2, 0.0, 1), (0.15, 0.3, 0.6, 1))}
NEXT_KEYS = (imgui.Key.right_arrow, imgui.Key.space, imgui.Key.page_down)      # presenter clickers send these
PREVIOUS_KEYS = (imgui.Key.left_arrow, imgui.Key.page_up)
OBJECT_SPACE = {"dark": (0.8, 0.6, 1.0, 0.9), "light": (0.45, 0.2, 0.65, 0.9)}


#: Merged into rich_md's fonts for the glyphs Roboto lacks (Mᵀ, M⁻¹, Iₗ, →): the project's font,
#: else the system's DejaVu Sans where there is one.
MERGE_FONTS = (ASSETS / "fonts" / "DejaVuSans.ttf", Path("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"))
ESCAPE = str.maketrans({c: "\\" + c for c in "\\`*_[]<>#|~"})


class Markdown:
    """Markdown through rich_md in one ImGui context; plain wrapped text if it is missing."""

    def __init__(self):
        self._context = None
        self._imgui = None
        self.available = True

    def render(self, text: str) -> None:
        if not text:
            return
        if self.available and self._imgui is not imgui.get_current_context():
            self.close()
            try:
                from imgui_bundle import rich_md  # noqa: PLC0415
                self._md = rich_md
                options = rich_md.MarkdownOptions()
                options.font_options.merge_fonts = [str(p) for p in MERGE_FONTS if p.is_file()][:1]
                self._context = rich_md.create_context(options)
                self._imgui = imgui.get_current_context()
            except Exception:  # noqa: BLE001 -- no rich_md in this imgui-bundle: plain text below
                self.available = False
        if self.available:
            self._md.set_current_context(self._context)
            self._md.render(text)
        else:
            imgui.text_wrapped(text)

    def plain(self, text: str, colour=None) -> None:
        """A line of plain text in the Markdown's fonts (its characters escaped), wrapped."""
        if colour is not None:
            imgui.push_style_color(imgui.Col_.text, colour)
        self.render(text.translate(ESCAPE))
        if colour is not None:
            imgui.pop_style_color()

    def close(self) -> None:
        """Free its textures while the GL target still lives (Viewer.close does)."""
        if self._context is not None:
            self._md.destroy_context(self._context)
            self._context = self._imgui = None


def panel(run, rect, markdown: Markdown) -> None:
    step = run.step
    begin_panel(run.state, "lesson", rect, f"Lesson: {run.lesson.title}")
    if step is None:
        imgui.text("press → to start")
        imgui.end()
        return
    imgui.text(f"Step {step.number} of {run.count}")
    markdown.plain(slide_names(step.slides), imgui.get_style_color_vec4(imgui.Col_.text_disabled))
    _buttons(run)
    imgui.separator()
    markdown.render(f"## {step.title}\n\n{step.text}")
    right, wrong, waiting = (imgui.ImVec4(*c) for c in VERDICT[run.state.theme])
    if run.problem:
        markdown.plain(f"(this step: {run.problem})", wrong)
    expanded = run.expanded()
    if expanded is not None:
        ray, scene = expanded
        if imgui.collapsing_header(f"The {' → '.join(step.expand)} ray, number by number", imgui.TreeNodeFlags_.default_open):
            for line in formula_lines(ray, scene):
                markdown.plain(line)
    if step.watch:
        markdown.render("\n".join(f"- {w.label.translate(ESCAPE)} = **{run.value(w.quantity).translate(ESCAPE)}**"
                                   for w in step.watch))
    if step.task is not None:
        imgui.separator()
        if run.tasks_on:
            _task(run, step.task, markdown, (right, wrong, waiting))
        else:
            imgui.text_disabled("(tasks are off: a demonstration)")
    imgui.end()


def _buttons(run) -> None:
    right = imgui.get_window_pos().x + imgui.get_window_width() - imgui.get_style().window_padding.x
    if imgui.button("< Previous") and run.number > 1:
        run.previous()
    label = "Skip animation" if run.animating else "Next >"
    _flow(label, right)
    if imgui.button(label):
        run.next()
    _flow("Restart step", right)
    if imgui.button("Restart step"):
        run.restart()
    _flow("tasks", right, imgui.get_frame_height())
    changed, on = imgui.checkbox("tasks", run.tasks_on)
    if changed:
        run.set_tasks(on)


def _flow(label: str, right: float, extra: float = 0.0) -> None:
    """Put the next widget on the same line if it fits before ``right``, else on the next
    (larger text or a narrow panel wraps the row of buttons instead of clipping it)."""
    style = imgui.get_style()
    width = imgui.calc_text_size(label).x + 2 * style.frame_padding.x + extra
    if imgui.get_item_rect_max().x + style.item_spacing.x + width <= right:
        imgui.same_line()


def _task(run, task, markdown: Markdown, verdicts) -> None:
    right, wrong, waiting = verdicts
    markdown.render(f"**Task.** {task.question}")
    if task.kind == "number":
        imgui.set_next_item_width(imgui.get_content_region_avail().x * 0.45)
        entered, text = imgui.input_text("##answer", run.answer, imgui.InputTextFlags_.enter_returns_true)
        if text != run.answer:
            run.answer = text
        imgui.same_line()
        if imgui.button("Check") or entered:
            run.submit(run.answer)
    elif task.kind == "choice":
        for k, choice in enumerate(task.choices):
            if k:
                imgui.same_line()
            if imgui.radio_button(choice, run.choice == choice):
                run.choose(choice)
    else:
        imgui.text_disabled("checked live as you change the scene")
    imgui.same_line()
    if imgui.small_button("Show me"):
        run.show_answer()
    result = run.result
    if result.message:
        markdown.plain(result.message, waiting if result.right is None else right if result.right else wrong)
    if task.hint and result.right is False:
        markdown.plain(f"hint: {task.hint}", imgui.get_style_color_vec4(imgui.Col_.text_disabled))


# ---- the 3D pane ------------------------------------------------------------------------------

def annotations(run, view, proj, rect) -> None:
    """The step's labels at their projected points, on a backing box; an arrow points from the
    side at its target."""
    labels = run.labels()
    if not labels:
        return
    xy, _, visible = project(np.array([p for _, p, _ in labels]), view, proj, rect)
    draw = imgui.get_window_draw_list()
    light = run.state.theme == "light"
    ink = imgui.color_convert_float4_to_u32(imgui.ImVec4(*((0.05, 0.05, 0.1, 1) if light else (1, 0.95, 0.6, 1))))
    back = imgui.color_convert_float4_to_u32(imgui.ImVec4(*((1, 1, 0.92, 0.88) if light else (0.08, 0.08, 0.12, 0.82))))
    x0, y0, w, h = rect
    for (text, _, arrow), (px, py), ok in zip(labels, xy, visible):
        if not ok:
            continue
        size = imgui.calc_text_size(text)
        if arrow:               # the box up and to the side, towards the pane's middle
            dx = -90 if px > x0 + w / 2 else 90
            bx, by = px + dx - (size.x if dx < 0 else 0), py - 70
            draw.add_line((px, py), (bx + (size.x if dx < 0 else 0), by + size.y), ink, 2.0)
            draw.add_circle_filled((px, py), 4.0, ink)
        else:
            bx, by = px + 6, py - size.y - 4
        bx, by = min(max(bx, x0 + 2), x0 + w - size.x - 6), min(max(by, y0 + 24), y0 + h - size.y - 4)
        draw.add_rect_filled((bx - 4, by - 2), (bx + size.x + 4, by + size.y + 2), back, 4.0)
        draw.add_text((bx, by), ink, text)


def lines(run, theme: str) -> LineSet:
    """The lesson's own segments: the object-space twin of a ray and the untransformed shape."""
    parts = []
    for start, end, kind in run.segments():
        dash = DASHED if kind == "object-ray" else SOLID
        parts.append(LineSet.of(start, end, OBJECT_SPACE[theme], f"lesson-{kind}", dash, 2.0))
    return LineSet.join(parts)


def keys(run) -> bool:
    """→ / Space / PageDown: next (a running animation finishes first); ← / PageUp: previous."""
    if any(imgui.is_key_pressed(k, False) for k in NEXT_KEYS):
        run.next()
        return True
    if any(imgui.is_key_pressed(k, False) for k in PREVIOUS_KEYS):
        run.previous()
        return True
    return False


