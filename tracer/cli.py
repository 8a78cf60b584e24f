"""The ``raytree`` command (shared/spec/cli.md).

``render`` and ``inspect`` live here and need no display. The commands that
open a window or draw offscreen (``view``, ``snapshot``, ``lesson``) belong to
the viewer package, which this module imports only when one of them is asked
for, so the tracer itself never loads GL, a window or a GUI.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys

from tracer.camera import CameraError
from tracer.loader import SceneError, load_scene
from tracer.output import OutputError, check_output, write_image


class UsageError(Exception):
    """A bad command line: reported in one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def _add_overrides(p: argparse.ArgumentParser):
    g = p.add_argument_group("overrides (win over the scene file)")
    g.add_argument("--width", type=int, help="image width in pixels (MAXCOL + 1)")
    g.add_argument("--height", type=int, help="image height in pixels (MAXROW + 1)")
    g.add_argument("--spp", type=int, help="samples per pixel: 1 or k*k")
    g.add_argument("--depth", type=int, help="max_depth: 0 is plain ray casting")
    g.add_argument("--min-contribution", type=float, help="stop rays whose weight falls below this")


def _parser() -> argparse.ArgumentParser:
    top = _Parser(prog="raytree", description=(
        "Teaching visualiser for viewing and recursive (Whitted) ray tracing. "
        "With no command: the main job on the built-in Whitted 1980 scene."))
    sub = top.add_subparsers(dest="command", parser_class=_Parser)

    r = sub.add_parser("render", help="trace a whole image headless (PNG or .npy)",
                       description="Trace a whole image. .npy holds the linear float64 values; "
                                   ".png clamps to [0, 1] and stores round(255x).")
    r.add_argument("scene", nargs="?", help="scene file (TOML); default: the built-in Whitted scene")
    r.add_argument("-o", "--output", required=True, help="OUT.png or OUT.npy")
    r.add_argument("--stats", action="store_true",
                   help="print rays by kind, seconds and rays/s as one JSON line on stderr")
    _add_overrides(r)

    i = sub.add_parser("inspect", help="trace one pixel and print its ray tree",
                       description="Trace pixel (I, J) — column I, row J from the top — and print "
                                   "every ray of its tree.")
    i.add_argument("scene", nargs="?", help="scene file (TOML); default: the built-in Whitted scene")
    i.add_argument("--pixel", nargs=2, type=int, metavar=("I", "J"), required=True)
    i.add_argument("--json", action="store_true", help="print the ray-tree JSON instead of text")
    _add_overrides(i)

    for name, text in (("view", "the interactive viewer (GLFW window)"),
                       ("snapshot", "offscreen pictures of the viewer frame"),
                       ("lesson", "list or open the scripted lessons"),
                       ("bench", "the speed-against-error report")):
        v = sub.add_parser(name, help=text, add_help=False)
        v.add_argument("rest", nargs=argparse.REMAINDER)
    return top


def _scene(args):
    scene = load_scene(args.scene)
    for warning in scene.warnings:
        print(f"raytree: warning: {warning}", file=sys.stderr)
    changes = {key: value for key, value in (
        ("width", args.width), ("height", args.height), ("samples_per_pixel", args.spp),
        ("max_depth", args.depth), ("min_contribution", args.min_contribution)) if value is not None}
    return scene.with_settings(**changes) if changes else scene


def _progress():
    if not sys.stderr.isatty():
        return None

    def report(done, total):
        end = "\n" if done == total else ""
        print(f"\rraytree: rendering {100 * done // total:3d}%", end=end, file=sys.stderr, flush=True)
    return report


def cmd_render(args) -> int:
    from tracer.tracing import render  # noqa: PLC0415

    scene = _scene(args)
    output = check_output(args.output)          # before the render, not after it
    result = render(scene, progress=_progress())
    write_image(output, result.image, scene.render.gamma)
    if args.stats:
        print(json.dumps({**result.stats(), "width": scene.image.width, "height": scene.image.height,
                          "samples_per_pixel": scene.render.samples_per_pixel,
                          "max_depth": scene.render.max_depth}), file=sys.stderr)
    return 0


def cmd_inspect(args) -> int:
    from tracer.raytree import format_tree, trace_pixel  # noqa: PLC0415

    scene = _scene(args)
    i, j = args.pixel
    try:
        tree = trace_pixel(scene, i, j)
    except ValueError as error:
        raise UsageError(f"raytree inspect: --pixel: {error}") from None
    if args.json:
        # json's indenting encoder recurses about three frames per tree level.
        sys.setrecursionlimit(max(sys.getrecursionlimit(), 4 * scene.render.max_depth + 1000))
        print(json.dumps(tree.to_json(), indent=2))
    else:
        print(format_tree(tree, scene))
    return 0


def _viewer_command(name: str, argv: list[str]) -> int:
    if importlib.util.find_spec("viewer.cli") is None:
        raise UsageError(f"raytree {name}: the viewer is not part of this installation yet; "
                         "`raytree render` and `raytree inspect` work without it")
    from viewer.cli import main as viewer_main  # noqa: PLC0415 -- GL only for these commands

    return viewer_main(name, argv)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        if not argv:
            return _main_job()
        if argv[0] in ("view", "snapshot", "lesson", "bench"):
            return _viewer_command(argv[0], argv[1:])
        args = _parser().parse_args(argv)
        return {"render": cmd_render, "inspect": cmd_inspect}[args.command](args)
    except (SceneError, CameraError, OutputError, UsageError) as error:
        print(error if str(error).startswith("raytree") else f"raytree: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("raytree: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader (say, `| head`) stopped early: not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


def _main_job() -> int:
    """No arguments: the viewer on the built-in Whitted scene."""
    return _viewer_command("view", [])


if __name__ == "__main__":
    # Run as `python -m tracer.cli`: use the importable module's main, so the error
    # classes the viewer raises (tracer.cli.UsageError) are the ones caught here.
    from tracer.cli import main as _main

    sys.exit(_main())
