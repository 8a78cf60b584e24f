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
from pathlib import Path

import numpy as np

from tracer import limits
from tracer.camera import CameraError
from tracer.loader import DEFAULT_SCENE, SceneError, load_scene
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
    p.add_argument("--force", action="store_true",
                   help="trace even where the work estimate passes its limit (24 hours)")


def add_commands(sub) -> None:
    """Add ``render`` and ``inspect`` to the sub-command parsers ``sub``."""
    r = sub.add_parser("render", help="trace a whole image headless (PNG or .npy)",
                       description="Trace a whole image. .npy holds the linear float64 values; "
                                   ".png clamps to [0, 1] and stores round(255x).")
    r.add_argument("scene", nargs="?", help="scene file (TOML); default: the built-in Whitted scene")
    r.add_argument("-o", "--output", required=True, help="OUT.png or OUT.npy")
    r.add_argument("--stats", action="store_true",
                   help="print rays by kind, seconds and rays/s as one JSON line on stderr")
    r.add_argument("--precision", choices=("float64", "float32"), default="float64",
                   help="the kernel's float type: float64, the model's (default), or its float32 build, "
                        "to see what single precision does to a scene (docs/speed.md)")
    _add_overrides(r)

    i = sub.add_parser("inspect", help="trace one pixel and print its ray tree",
                       description="Trace pixel (I, J) — column I, row J from the top — and print "
                                   "every ray of its tree.")
    i.add_argument("scene", nargs="?", help="scene file (TOML); default: the built-in Whitted scene")
    i.add_argument("--pixel", nargs=2, type=int, metavar=("I", "J"), required=True)
    i.add_argument("--json", action="store_true", help="print the ray-tree JSON instead of text")
    i.add_argument("--vtp", metavar="OUT.vtp", help="also write the tree's rays as VTK line segments (pyvista, ParaView)")
    i.add_argument("--vtm", metavar="OUT.vtm", help="also write the tree with the scene's objects as one VTK multiblock")
    _add_overrides(i)



def _parser() -> argparse.ArgumentParser:
    top = Parser(prog="raytree", description="Trace images and ray trees headless.")
    add_commands(top.add_subparsers(dest="command", parser_class=Parser, required=True))
    return top


#: The overrides, by the setting each one changes.
OPTIONS = {"width": "--width", "height": "--height", "samples_per_pixel": "--spp", "max_depth": "--depth",
           "min_contribution": "--min-contribution"}


def _scene(args, pixels=None, what: str = "render"):
    """The scene with the overrides, checked, and its warnings (the work estimate's too),
    for the command to print once it refuses nothing: a refusal is the one line printed."""
    scene = load_scene(args.scene)
    file = Path(args.scene) if args.scene is not None else DEFAULT_SCENE
    changes = {key: getattr(args, option[2:].replace("-", "_")) for key, option in OPTIONS.items()}
    changes = {key: value for key, value in changes.items() if value is not None}
    if changes:
        names = {key: option if option[2:] == key else f"{option} ({key})" for key, option in OPTIONS.items()}
        scene = scene.with_settings(where=f"{file}: command line", names=names, **changes)
    if pixels is None:
        pixels = scene.image.width * scene.image.height
    warning, refusal = limits.work_problem(scene, pixels, what)
    if refusal and not args.force:
        raise SceneError(f"{file}: {refusal}")
    return scene, (*scene.warnings, *((f"{file}: {warning}",) if warning else ()))


def _warn(warnings) -> None:
    for line in warnings:
        print(f"raytree: warning: {line}", file=sys.stderr)


def _progress():
    if not sys.stderr.isatty():
        return None

    def report(done, total):
        end = "\n" if done == total else ""
        print(f"\rraytree: rendering {100 * done // total:3d}%", end=end, file=sys.stderr, flush=True)
    return report


def cmd_render(args) -> int:
    from tracer.tracing import render  # noqa: PLC0415

    output = check_output(args.output)          # before the render, not after it
    scene, warnings = _scene(args)
    _warn(warnings)
    result = render(scene, progress=_progress(), precision=args.precision)
    _check_finite(scene, np.isfinite(result.image).all())
    write_image(output, result.image, scene.render.gamma)
    if args.stats:
        print(json.dumps({**result.stats(), "width": scene.image.width, "height": scene.image.height,
                          "samples_per_pixel": scene.render.samples_per_pixel,
                          "max_depth": scene.render.max_depth, "precision": args.precision}), file=sys.stderr)
    return 0


def cmd_inspect(args) -> int:
    from tracer.raytree import format_tree, to_json_text, trace_pixel  # noqa: PLC0415

    scene, warnings = _scene(args, pixels=1, what="inspect")
    exports = [(check_output(path, (suffix,)), suffix) for path, suffix in ((args.vtp, ".vtp"), (args.vtm, ".vtm")) if path]
    i, j = args.pixel
    width, height = scene.image.width, scene.image.height
    if not (0 <= i < width and 0 <= j < height):
        raise UsageError(f"raytree inspect: --pixel: pixel ({i}, {j}) is outside the {width}x{height} image "
                         f"(columns 0..{width - 1}, rows 0..{height - 1})")
    _warn(warnings)
    tree = trace_pixel(scene, i, j)
    try:
        text = to_json_text(tree)                 # checks every number, for the text too
    except ValueError:
        text = None
    _check_finite(scene, text is not None)
    print(text if args.json else format_tree(tree, scene))
    for path, suffix in exports:
        from tracer import export  # noqa: PLC0415 -- pyvista only when a tree is exported

        export.write_vtp(tree, path) if suffix == ".vtp" else export.write_vtm(tree, scene, path)
        print(f"raytree: wrote {path}", file=sys.stderr)
    return 0


def _check_finite(scene, finite: bool) -> None:
    """The last guard of "a finite scene gives a finite image": the loader's limits are
    meant to make this unreachable, and the fuzzing suite (tests/test_fuzz.py) checks it."""
    if not finite:
        file = scene.source if scene.source is not None else "<scene>"
        raise SceneError(f"{file}: tracing gave a value that is not finite (NaN or inf), so nothing "
                         "is written; the scene passed every limit, so this is a bug: please report it "
                         "with the scene")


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
        args, unknown = _parser().parse_known_args(argv)
        if unknown:      # named with the command, not as the top-level parser would
            raise UsageError(f"raytree {args.command}: unrecognized arguments: {' '.join(unknown)} "
                             f"(see raytree {args.command} --help)")
        return COMMANDS[args.command](args)
    return run(dispatch)


if __name__ == "__main__":
    sys.exit(main())
