"""``raytree view`` (a GLFW window) and ``raytree snapshot`` (the same frame through EGL).

Called by :func:`tracer.cli.main` for the commands that need GL.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import tracer
from tracer.cli import UsageError, _Parser


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT like 1600x900, got '{text}'") from None
    if w < 320 or h < 240:
        raise argparse.ArgumentTypeError(f"size must be at least 320x240, got '{text}'")
    return w, h


def _scene(name: str | None) -> tracer.Scene:
    if name is None:
        return tracer.load_scene()
    if not Path(name).exists():
        raise UsageError(f"raytree: {name}: no such scene file (lessons come with the lessons package)")
    return tracer.load_scene(name)


def view(argv: list[str]) -> int:
    p = _Parser(prog="raytree view", description="The interactive viewer (GLFW window).")
    p.add_argument("scene", nargs="?", help="scene file (TOML); default: the built-in Whitted scene")
    p.add_argument("--size", type=_size, default=(1600, 900), help="window size WxH (default 1600x900)")
    p.add_argument("--pixel", nargs=2, type=int, metavar=("I", "J"), help="select this pixel first")
    p.add_argument("--frames", type=int, help=argparse.SUPPRESS)       # tests: stop after N frames
    p.add_argument("--seconds", type=float, help=argparse.SUPPRESS)    # tests: stop after S seconds
    p.add_argument("--screenshot", help=argparse.SUPPRESS)             # tests: save the last frame
    args = p.parse_args(argv)
    scene = _scene(args.scene)
    for warning in scene.warnings:
        print(f"raytree: warning: {warning}", file=sys.stderr)
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise UsageError("raytree view: no display to open a window on (DISPLAY is unset); "
                         "`raytree snapshot` draws the same frame offscreen and `raytree render` the image")
    from viewer.app import Viewer  # noqa: PLC0415
    from viewer.gl.context import Window  # noqa: PLC0415

    try:
        window = Window("raytree", args.size)
    except RuntimeError as error:
        raise UsageError(f"raytree view: cannot open a window: {error}") from None
    viewer = Viewer(scene)
    if args.pixel:
        viewer.select_pixel(tuple(args.pixel))
    started = time.monotonic()
    try:
        while not window.should_close:
            drawn = time.monotonic()
            result = window.draw_frame(viewer.frame)
            if result == "fullscreen":
                window.toggle_fullscreen()
            if viewer.frame_shot is not None:           # "Save frame as PNG": read before the swap
                window.save_png(viewer.frame_shot)
                viewer.status, viewer.frame_shot = f"saved {viewer.frame_shot.resolve()}", None
            last = (result == "quit" or (args.frames is not None and window.frame_count >= args.frames)
                    or (args.seconds is not None and time.monotonic() - started >= args.seconds))
            if last and args.screenshot:
                window.save_png(args.screenshot)
            window.present()
            if last:
                break
            # Pace the frames (input wakes the loop at once: see Viewer.frame_interval).
            window.wait_events(viewer.frame_interval() - (time.monotonic() - drawn))
    finally:
        viewer.close()
        window.close()
    return 0


def snapshot(argv: list[str]) -> int:
    p = _Parser(prog="raytree snapshot",
                description="Offscreen (EGL) picture of the whole viewer frame, as PNG; no display needed.")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("-o", "--output", required=True, help="folder for the PNG(s)")
    p.add_argument("--pixel", nargs=2, type=int, metavar=("I", "J"), help="select this pixel: its ray tree is drawn")
    p.add_argument("--size", type=_size, default=(1600, 900), help="frame size WxH (default 1600x900)")
    args = p.parse_args(argv)
    scene = _scene(args.scene)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{Path(args.scene).stem}.png"
    take_snapshot(scene, path, args.size, tuple(args.pixel) if args.pixel else None)
    print(f"raytree: wrote {path}", file=sys.stderr)
    return 0


def take_snapshot(scene: tracer.Scene, path, size=(1600, 900), pixel=None, view_from_eye: bool = False):
    """Draw the viewer frame for ``scene`` into an EGL framebuffer, the image fully traced."""
    from viewer.app import Viewer  # noqa: PLC0415
    from viewer.gl.context import Offscreen  # noqa: PLC0415

    if pixel is not None:
        w, h = scene.image.width, scene.image.height
        if not (0 <= pixel[0] < w and 0 <= pixel[1] < h):
            raise UsageError(f"raytree snapshot: --pixel ({pixel[0]}, {pixel[1]}) is outside the {w}x{h} image")
    with Offscreen(size) as target:
        viewer = Viewer(scene)
        try:
            if pixel is not None:
                viewer.select_pixel(pixel)
            if view_from_eye:
                viewer.view_from_eye()
            viewer.progressive.wait(timeout=600)
            for _ in range(3):                     # ImGui settles its layout in a frame or two
                target.draw_frame(viewer.frame)
            target.save_png(path)
            return target.read_rgb(), viewer
        finally:
            viewer.close()


def main(name: str, argv: list[str]) -> int:
    if name == "view":
        return view(argv)
    if name == "snapshot":
        return snapshot(argv)
    raise UsageError(f"raytree {name}: not part of this installation yet "
                     "(`raytree view`, `snapshot`, `render` and `inspect` are)")
