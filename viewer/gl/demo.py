"""A tiny frame that exercises the GL foundation: moderngl geometry with depth, ImGui, an image.

    python -m viewer.gl.demo                          # a window (Esc quits)
    python -m viewer.gl.demo --offscreen out.png      # EGL, no display needed
    python -m viewer.gl.demo --frames 5 --screenshot out.png   # window, N frames, then PNG

Two triangles, the *nearer one drawn first*: where they overlap the near one
must stay on top, which only the depth test gives.  The ImGui panel shows text,
a button and an ``imgui.image`` of a moderngl checkerboard texture.
"""

from __future__ import annotations

import argparse

import moderngl
import numpy as np
from imgui_bundle import imgui

CLEAR = (0.10, 0.10, 0.12)
NEAR_RGB = (230, 159, 0)     # Okabe-Ito orange
FAR_RGB = (86, 180, 233)     # Okabe-Ito sky blue
CHECKER_RGB = ((255, 255, 255), (0, 158, 115))  # white, bluish green

# (x, y, z) in clip space; smaller z is nearer with the default depth test (LESS).
NEAR_TRIANGLE = [(0.10, -0.80, 0.0), (0.90, -0.80, 0.0), (0.50, 0.80, 0.0)]
FAR_TRIANGLE = [(0.00, 0.90, 0.5), (0.99, 0.90, 0.5), (0.99, -0.70, 0.5)]

VERTEX_SHADER = """
#version 330
in vec3 in_pos;
in vec3 in_color;
out vec3 color;
void main() { color = in_color; gl_Position = vec4(in_pos, 1.0); }
"""
FRAGMENT_SHADER = """
#version 330
in vec3 color;
out vec4 frag;
void main() { frag = vec4(color, 1.0); }
"""


def checkerboard(cells: int = 8) -> np.ndarray:
    """(cells, cells, 3) uint8 checkerboard of the two CHECKER_RGB colours."""
    i, j = np.indices((cells, cells))
    return np.array(CHECKER_RGB, dtype=np.uint8)[(i + j) % 2]


class DemoFrame:
    """The frame callable ``frame(ctx, fbo, width, height)``; returns False on Esc.

    GL resources are made on the first call for each context, so one instance
    can draw in a window and offscreen.  ``rects`` records where the widgets
    landed (in points) and ``clicks`` counts button presses, for the tests.
    """

    def __init__(self):
        self._ctx = None
        self.clicks = 0
        self.rects: dict[str, tuple[float, float, float, float]] = {}

    def _create(self, ctx: moderngl.Context) -> None:
        self._ctx = ctx
        self.program = ctx.program(vertex_shader=VERTEX_SHADER, fragment_shader=FRAGMENT_SHADER)
        rows = [(*p, *(c / 255 for c in NEAR_RGB)) for p in NEAR_TRIANGLE]
        rows += [(*p, *(c / 255 for c in FAR_RGB)) for p in FAR_TRIANGLE]
        self.vbo = ctx.buffer(np.array(rows, dtype="f4").tobytes())
        self.vao = ctx.vertex_array(self.program, [(self.vbo, "3f 3f", "in_pos", "in_color")])
        # GL rows go bottom-up: flip so row 0 of the array is the image's top.
        self.checker = ctx.texture((8, 8), 3, checkerboard()[::-1].tobytes())
        self.checker.filter = (moderngl.NEAREST, moderngl.NEAREST)

    def __call__(self, ctx: moderngl.Context, fbo: moderngl.Framebuffer,
                 width: int, height: int) -> None:
        if ctx is not self._ctx:
            self._create(ctx)
        fbo.clear(*CLEAR, 1.0)
        ctx.enable_only(moderngl.DEPTH_TEST)
        self.vao.render(moderngl.TRIANGLES)  # near triangle first, then the far one
        self._gui()
        return not imgui.is_key_pressed(imgui.Key.escape)  # Esc ends the demo

    def _gui(self) -> None:
        imgui.set_next_window_pos((10, 10), imgui.Cond_.always)
        imgui.set_next_window_size((240, 220), imgui.Cond_.always)
        imgui.begin("raytree demo")
        imgui.text("raytree")
        self._record("text")
        if imgui.button("Trace"):
            self.clicks += 1
        self._record("button")
        imgui.text(f"clicks: {self.clicks}")
        imgui.image(imgui.ImTextureRef(self.checker.glo), (96, 96), uv0=(0, 1), uv1=(1, 0))
        self._record("image")
        self.rects["window"] = (*imgui.get_window_pos(),
                                *(imgui.get_window_pos() + imgui.get_window_size()))
        imgui.end()

    def _record(self, name: str) -> None:
        lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        self.rects[name] = (lo.x, lo.y, hi.x, hi.y)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m viewer.gl.demo", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--offscreen", metavar="PNG", help="render with EGL into this PNG")
    parser.add_argument("--frames", type=int, default=None, help="stop after N frames")
    parser.add_argument("--screenshot", metavar="PNG", help="window: save the last frame")
    parser.add_argument("--size", default="640x360", help="WIDTHxHEIGHT (default 640x360)")
    parser.add_argument("--scale", type=float, default=1.0, help="offscreen HiDPI scale")
    args = parser.parse_args(argv)
    size = tuple(int(v) for v in args.size.lower().split("x"))

    from .context import render_offscreen, run_window

    if args.offscreen:
        from PIL import Image

        rgb = render_offscreen(DemoFrame(), size, frames=args.frames or 3, scale=args.scale)
        Image.fromarray(rgb).save(args.offscreen)
    else:
        frame = DemoFrame()
        run_window(frame, "raytree GL demo", size, frames=args.frames,
                   screenshot=args.screenshot)
        print(f"clicks: {frame.clicks}")  # read by tests/test_viewer_gl.py


if __name__ == "__main__":
    main()
