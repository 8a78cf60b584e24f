"""The ``raytree`` command: ``view`` (a GLFW window), ``snapshot`` (the same frame through
EGL), and the tracer's headless ``render`` and ``inspect`` (docs/cli.md).

GL, the window and the GUI are imported only inside the commands that draw, so
``raytree render`` and ``raytree inspect`` load none of them.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
import traceback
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
    p.add_argument("scene", nargs="?", help="scene file (TOML) or a saved session (.json: its scene, pixel, "
                   "view and pane layout); default: the built-in Whitted scene")
    p.add_argument("--size", type=_size, default=(1600, 900), help="window size WxH (default 1600x900)")
    p.add_argument("--pixel", nargs=2, type=int, metavar=("I", "J"), help="select this pixel first")
    p.add_argument("--frames", type=int, help=argparse.SUPPRESS)       # tests: stop after N frames
    p.add_argument("--seconds", type=float, help=argparse.SUPPRESS)    # tests: stop after S seconds
    p.add_argument("--screenshot", help=argparse.SUPPRESS)             # tests: save the last frame
    args = p.parse_args(argv)
    session = args.scene is not None and Path(args.scene).suffix.lower() == ".json"
    if session:
        from viewer.session import load_session  # noqa: PLC0415

        scene = load_session(args.scene).scene     # a bad session: one line naming the file and key
    else:
        scene = _scene(args.scene)
    for warning in scene.warnings:
        print(f"raytree: warning: {warning}", file=sys.stderr)
    need_display("raytree view")
    from viewer.state import ViewerState  # noqa: PLC0415

    def start(state):
        if session:
            state.open_session(args.scene)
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
    state.progressive.wake = window.wake           # a new image's coarse pass is shown at once
    lesson = start(state) if start is not None else None
    viewer = Viewer(state, lesson)
    started = time.monotonic()
    try:
        while not window.should_close:
            drawn = time.monotonic()
            result = draw_frame(window, viewer)
            if result == "fullscreen":
                window.toggle_fullscreen()
            if viewer.shot_due:                         # "Save frame as PNG": read before the swap
                state.save_frame(window.read_rgb())     # ... and written off the frame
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


def draw_frame(target, viewer) -> str | None:
    """One frame of the window loop. A frame that raises does not close the window: the
    error is printed once (with its traceback) and said in the Controls' refusal line."""
    try:
        return target.draw_frame(viewer.frame)
    except Exception as error:  # noqa: BLE001 -- whatever went wrong, the class keeps its window
        text = f"{type(error).__name__}: {error}"
        if text not in _reported:
            _reported.add(text)
            traceback.print_exc()
        viewer.state.message = f"internal error ({text}); the window goes on, details on the terminal"
        return None


_reported: set[str] = set()


def _scale(text: str) -> float:
    try:
        scale = float(text)
    except ValueError:
        scale = float("nan")
    if not 0.5 <= scale <= 4.0:
        raise argparse.ArgumentTypeError(f"scale must be a number from 0.5 to 4, got '{text}'")
    return scale


def _parsed(parse):
    def parse_arg(text: str):
        try:
            return parse(text)
        except ValueError as error:
            raise argparse.ArgumentTypeError(str(error).removeprefix("--view ").removeprefix("--expand ")) from None
    return parse_arg


def snapshot(argv: list[str]) -> int:
    from viewer.snapshot import Options, parse_expand, parse_view  # noqa: PLC0415 -- imports no GL

    p = Parser(prog="raytree snapshot",
               description="Offscreen (EGL) picture of the whole viewer frame, or of one pane, as PNG; no display "
                           "needed. For a lesson: one PNG per step, each animation at its end. docs/cli.md")
    p.add_argument("scene", help="scene file (TOML), or a lesson (raytree lesson list)")
    p.add_argument("-o", "--output", required=True, help="folder for the PNG(s)")
    p.add_argument("--pixel", nargs=2, type=int, metavar=("I", "J"), help="select this pixel: its ray tree is drawn")
    p.add_argument("--size", type=_size, default=(1600, 900), help="frame size WxH in pixels (default 1600x900)")
    p.add_argument("--scale", type=_scale, default=1.0,
                   help="text, panels and lines this many times bigger in the same --size (default 1; "
                        "1.5 for a slide at 1920x1080)")
    p.add_argument("--theme", choices=("dark", "light"), default="dark", help="light: the projector theme")
    p.add_argument("--view", type=_parsed(parse_view), metavar="eye|YAW,PITCH[,DISTANCE]",
                   help="the 3D pane from the lecture's eye, or from an observer at these angles (degrees; "
                        "the start is 215,22) and distance (scene units; default: the whole scene in view)")
    p.add_argument("--expand", type=_parsed(parse_expand), metavar="RAY",
                   help="open this ray of the inspector, with its formulas: its number (0 is the primary ray) "
                        "or its path, like primary/reflected (needs --pixel)")
    p.add_argument("--pane", choices=("scene", "image", "tree", "inspector", "lesson"),
                   help="this pane alone over the whole frame (lesson: a lesson's text)")
    p.add_argument("--step", type=int, help="a lesson's step K only (default: every step)")
    args = p.parse_args(argv)
    if _points_too_small(args.size, args.scale):
        w, h = args.size
        raise UsageError(f"raytree snapshot: --size {w}x{h} at --scale {args.scale:g} lays out "
                         f"{w / args.scale:.0f}x{h / args.scale:.0f} points; at least 320x240 are needed")
    options = Options(size=args.size, scale=args.scale, theme=args.theme, pane=args.pane)
    out = Path(args.output)
    if lesson_cli.names_a_lesson(args.scene):
        found = lesson_cli.open_lesson(args.scene, "raytree snapshot")
        for flag, value in (("--pixel", args.pixel), ("--view", args.view), ("--expand", args.expand)):
            if value is not None:
                raise UsageError(f"raytree snapshot: {flag} is for a scene: each step of lesson {found.name} "
                                 "sets its own pixel, view and rays (--size, --scale, --theme, --pane apply)")
        steps = [lesson_cli.check_step(found, args.step, "raytree snapshot")] if args.step else None
        lesson_cli.snapshot_lesson(found, out, steps=steps, options=options)
        return 0
    if args.pane == "lesson":
        raise UsageError("raytree snapshot: --pane lesson is for a lesson; a scene has scene, image, tree, inspector")
    if args.expand is not None and args.pixel is None:
        raise UsageError("raytree snapshot: --expand opens a ray of the selected pixel's tree: give --pixel I J too")
    scene = _scene(args.scene)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{Path(args.scene).stem}{'-' + args.pane if args.pane else ''}.png"
    options = dataclasses.replace(options, pixel=tuple(args.pixel) if args.pixel else None,
                                  view=args.view, expand=args.expand)
    take_snapshot(scene, path, options=options)
    print(f"raytree: wrote {path}", file=sys.stderr)
    return 0


def _points_too_small(size, scale: float) -> bool:
    return size[0] / scale < 320 or size[1] / scale < 240


def take_snapshot(scene: tracer.Scene, path, size=(1600, 900), pixel=None, options=None):
    """Draw the viewer frame for ``scene`` into an EGL framebuffer, the image fully traced and
    the pixel's tree arrived, and save it as PNG; ``options``: a ``viewer.snapshot.Options``
    (else ``size`` and ``pixel``). Returns the ``viewer.snapshot.Shot``."""
    from PIL import Image  # noqa: PLC0415

    from viewer.snapshot import Options, snap_scene  # noqa: PLC0415

    options = options or Options(size=size, pixel=None if pixel is None else tuple(pixel))
    if options.pixel is not None:
        w, h = scene.image.width, scene.image.height
        i, j = options.pixel
        if not (0 <= i < w and 0 <= j < h):
            raise UsageError(f"raytree snapshot: --pixel ({i}, {j}) is outside the {w}x{h} image")
    try:
        shot = snap_scene(scene, options)
    except ValueError as error:                # --expand names a ray the tree does not have
        raise UsageError(f"raytree snapshot: {error}") from None
    Image.fromarray(shot.rgb).save(path)
    return shot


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
