"""The headless commands ``raytree render`` and ``raytree inspect`` (docs/cli.md).

They need no display and load no GL, window or GUI module. The ``raytree``
command itself is :func:`viewer.cli.main`, which hands these two to
:func:`main` here; ``python -m tracer.cli render ...`` runs them directly.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from tracer.camera import CameraError
from tracer.loader import SceneError, load_scene
from tracer.output import OutputError, check_output, write_image


class UsageError(Exception):
    """A bad command line: reported in one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """argparse that reports a bad command line as one :class:`UsageError` line (exit 2)."""

    def error(self, message):
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def _add_overrides(p: argparse.ArgumentParser):
    g = p.add_argument_group("overrides (win over the scene file)")
    g.add_argument("--width", type=int, help="image width in pixels (MAXCOL + 1)")
    g.add_argument("--height", type=int, help="image height in pixels (MAXROW + 1)")
    g.add_argument("--spp", type=int, help="samples per pixel: 1 or k*k")
    g.add_argument("--depth", type=int, help="max_depth: 0 is plain ray casting")
    g.add_argument("--min-contribution", type=float, help="stop rays whose weight falls below this")


def add_commands(sub) -> None:
    """Add ``render`` and ``inspect`` to the sub-command parsers ``sub``."""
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



def _parser() -> argparse.ArgumentParser:
    top = Parser(prog="raytree", description="Trace images and ray trees headless.")
    add_commands(top.add_subparsers(dest="command", parser_class=Parser, required=True))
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


COMMANDS = {"render": cmd_render, "inspect": cmd_inspect}


def run(command, *args) -> int:
    """Run ``command(*args)`` as the command line does: a refusal is one line on stderr
    and exit status 2, never a traceback."""
    try:
        return command(*args)
    except (SceneError, CameraError, OutputError, UsageError) as error:
        print(error if str(error).startswith("raytree") else f"raytree: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("raytree: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader (say, `| head`) stopped early: not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


def main(argv: list[str] | None = None) -> int:
    """``raytree render`` / ``raytree inspect`` from ``argv`` (default: sys.argv[1:])."""
    argv = sys.argv[1:] if argv is None else argv

    def dispatch():
        args = _parser().parse_args(argv)
        return COMMANDS[args.command](args)
    return run(dispatch)


if __name__ == "__main__":
    sys.exit(main())
