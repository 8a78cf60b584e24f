"""The ``raytree`` command: ``view`` (a GLFW window), ``snapshot`` (the same frame through
EGL), and the tracer's headless ``render`` and ``inspect`` (docs/cli.md).

GL, the window and the GUI are imported only inside the commands that draw, so
``raytree render`` and ``raytree inspect`` load none of them.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import tracer
from tracer import cli as tracer_cli
from tracer.cli import Parser, UsageError
from tracer.table import did_you_mean
from viewer import lesson_cli


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT like 1600x900, got '{text}'") from None
    if w < 320 or h < 240:
        raise argparse.ArgumentTypeError(f"size must be at least 320x240, got '{text}'")
    return w, h


def _scene(name: str | None) -> tracer.Scene:
    return tracer.load_scene(name)     # None: the built-in scene; any bad path is one clear line


def view(argv: list[str]) -> int:
    p = Parser(prog="raytree view", description="The interactive viewer (GLFW window).")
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
    need_display("raytree view")
    from viewer.state import ViewerState  # noqa: PLC0415

    def start(state):
        if args.pixel:
            state.select_pixel(tuple(args.pixel))
    return run_window(lambda: ViewerState(scene), args, start)


def need_display(prog: str) -> None:
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise UsageError(f"{prog}: no display to open a window on (DISPLAY is unset); "
                         "`raytree snapshot` draws the same frame offscreen and `raytree render` the image")


def run_window(make_state, args, start=None, title: str = "raytree") -> int:
    """The window loop of ``raytree view`` and ``raytree lesson``: ``start(state)`` may return a
    lesson run for the viewer to play (``args``: size, frames, seconds, screenshot)."""
    from viewer.app import Viewer  # noqa: PLC0415
    from viewer.gl.context import Window  # noqa: PLC0415

    try:
        window = Window(title, args.size)
    except RuntimeError as error:
        raise UsageError(f"{title}: cannot open a window: {error}") from None
    state = make_state()
    lesson = start(state) if start is not None else None
    viewer = Viewer(state, lesson)
    started = time.monotonic()
    try:
        while not window.should_close:
            drawn = time.monotonic()
            result = window.draw_frame(viewer.frame)
            if result == "fullscreen":
                window.toggle_fullscreen()
            if state.frame_shot is not None:            # "Save frame as PNG": read before the swap
                window.save_png(state.frame_shot)
                state.frame_shot_saved()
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
        state.close()
        window.close()
    return 0


def snapshot(argv: list[str]) -> int:
    p = Parser(prog="raytree snapshot",
                description="Offscreen (EGL) picture of the whole viewer frame, as PNG; no display needed. "
                            "For a lesson: one PNG per step, each animation at its end.")
    p.add_argument("scene", help="scene file (TOML), or a lesson (raytree lesson list)")
    p.add_argument("-o", "--output", required=True, help="folder for the PNG(s)")
    p.add_argument("--pixel", nargs=2, type=int, metavar=("I", "J"), help="select this pixel: its ray tree is drawn")
    p.add_argument("--size", type=_size, default=(1600, 900), help="frame size WxH (default 1600x900)")
    p.add_argument("--step", type=int, help="a lesson's step K only (default: every step)")
    args = p.parse_args(argv)
    if lesson_cli.names_a_lesson(args.scene):
        found = lesson_cli.open_lesson(args.scene, "raytree snapshot")
        steps = [lesson_cli.check_step(found, args.step, "raytree snapshot")] if args.step else None
        lesson_cli.snapshot_lesson(found, Path(args.output), args.size, steps)
        return 0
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
    from viewer.state import ViewerState  # noqa: PLC0415

    if pixel is not None:
        w, h = scene.image.width, scene.image.height
        if not (0 <= pixel[0] < w and 0 <= pixel[1] < h):
            raise UsageError(f"raytree snapshot: --pixel ({pixel[0]}, {pixel[1]}) is outside the {w}x{h} image")
    with Offscreen(size) as target:
        state = ViewerState(scene)
        viewer = Viewer(state)
        try:
            if pixel is not None:
                state.select_pixel(pixel)
            if view_from_eye:
                state.view_from_eye()
            state.wait_image(timeout=600)
            state.wait_idle(timeout=600)           # the pixel's tree, traced off the frame
            for _ in range(3):                     # ImGui settles its layout in a frame or two
                target.draw_frame(viewer.frame)
            target.save_png(path)
            return target.read_rgb(), viewer
        finally:
            viewer.close()
            state.close()


def bench(argv: list[str]) -> int:
    """``raytree bench``: the benchmark report (benchmarks/run.py); it loads no GL."""
    from benchmarks.run import main as bench_main  # noqa: PLC0415 -- matplotlib and peers only here

    return bench_main(argv)


VIEWER_COMMANDS = {"view": view, "snapshot": snapshot, "lesson": lesson_cli.lesson, "bench": bench}
NOT_YET: dict[str, str] = {}


def _help() -> str:
    top = Parser(prog="raytree", description=(
        "Teaching visualiser for viewing and recursive (Whitted) ray tracing. "
        "With no command: the viewer on the built-in Whitted 1980 scene."))
    sub = top.add_subparsers(dest="command", parser_class=Parser)
    sub.add_parser("view", help="the interactive viewer (GLFW window)", add_help=False)
    sub.add_parser("snapshot", help="offscreen (EGL) pictures of the viewer frame", add_help=False)
    tracer_cli.add_commands(sub)
    sub.add_parser("lesson", help="list the scripted lessons, or play one in the viewer", add_help=False)
    sub.add_parser("bench", help="the speed-against-error report (Markdown and plots)", add_help=False)
    for name, text in NOT_YET.items():
        sub.add_parser(name, help=f"{text} (not part of this installation yet)", add_help=False)
    return top.format_help()


def main(argv: list[str] | None = None) -> int:
    """``raytree [COMMAND ...]``; no command opens the viewer on the built-in scene."""
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        return tracer_cli.run(view, [])
    name, rest = argv[0], argv[1:]
    if name in VIEWER_COMMANDS:
        return tracer_cli.run(VIEWER_COMMANDS[name], rest)
    if name in NOT_YET:
        return tracer_cli.run(_not_yet, name)
    if name in ("-h", "--help"):
        print(_help())
        return 0
    if name not in tracer_cli.COMMANDS:
        return tracer_cli.run(_unknown, name)
    return tracer_cli.main(argv)


def _unknown(name: str) -> int:
    commands = ["view", "snapshot", *tracer_cli.COMMANDS, "lesson", "bench", *NOT_YET]
    raise UsageError(f"raytree: unknown command '{name}'{did_you_mean(name, commands)}; "
                     f"commands: {', '.join(commands)} (see raytree --help)")


def _not_yet(name: str) -> int:
    raise UsageError(f"raytree {name}: not part of this installation yet "
                     "(`raytree view`, `snapshot`, `render` and `inspect` are)")


if __name__ == "__main__":
    sys.exit(main())
