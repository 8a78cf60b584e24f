"""The command line of spec/cli.md: render (PNG, .npy, --stats, overrides) and inspect."""

import ast
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import tracer

SMALL = ["--width", "40", "--height", "30"]
ROOT = Path(__file__).resolve().parent.parent


def raytree(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "viewer.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd)


def test_render_npy_holds_the_linear_values_and_png_the_clamped_ones(tmp_path, whitted):
    run = raytree("render", "-o", tmp_path / "w.npy", *SMALL, "--depth", "3")
    assert run.returncode == 0, run.stderr
    values = np.load(tmp_path / "w.npy")
    expected = tracer.render(whitted.with_settings(width=40, height=30, max_depth=3)).image
    assert values.dtype == np.float64 and values.shape == (30, 40, 3)
    np.testing.assert_array_equal(values, expected)
    assert raytree("render", tracer.DEFAULT_SCENE, "-o", tmp_path / "w.png", *SMALL, "--depth", "3").returncode == 0
    png = np.asarray(Image.open(tmp_path / "w.png"))
    np.testing.assert_array_equal(png, np.rint(255 * np.clip(expected, 0, 1)).astype(np.uint8))


def test_stats_is_one_json_line_on_stderr(tmp_path):
    run = raytree("render", "-o", tmp_path / "w.png", *SMALL, "--stats")
    lines = [line for line in run.stderr.splitlines() if line.startswith("{")]
    assert len(lines) == 1
    stats = json.loads(lines[0])
    rays = stats["rays"]
    assert rays["primary"] == 40 * 30 and rays["shadow"] > 0 and rays["reflected"] > 0 and rays["transmitted"] > 0
    assert rays["total"] == rays["primary"] + rays["reflected"] + rays["transmitted"] + rays["shadow"]
    assert stats["seconds"] > 0 and stats["rays_per_second"] == pytest.approx(rays["total"] / stats["seconds"], rel=0.01)


def test_overrides_win_over_the_scene(tmp_path):
    run = raytree("render", "-o", tmp_path / "w.npy", "--width", "17", "--height", "9", "--spp", "4",
                  "--stats", "--min-contribution", "0.5")
    assert run.returncode == 0, run.stderr
    assert np.load(tmp_path / "w.npy").shape == (9, 17, 3)
    stats = json.loads(run.stderr.strip().splitlines()[-1])
    assert stats["rays"]["primary"] == 17 * 9 * 4 and stats["samples_per_pixel"] == 4


def test_inspect_json_matches_the_rendered_pixel(tmp_path, whitted):
    run = raytree("inspect", "--pixel", 100, 150, "--json")
    assert run.returncode == 0, run.stderr
    tree = json.loads(run.stdout)
    assert tree["pixel"] == [100, 150]
    image = tracer.render(whitted).image
    np.testing.assert_allclose(tree["color"], image[150, 100], atol=1e-9)


def test_inspect_text_reads_like_the_ray_tree_slide():
    run = raytree("inspect", "--pixel", 100, 150)
    assert run.returncode == 0, run.stderr
    text = run.stdout
    for piece in ("pixel (100, 150)", "primary  depth 0", "hits glass ball (object 2)", "shadow ray to L0",
                  "  reflected  depth 1", "  transmitted  depth 1", "colour I ="):
        assert piece in text


@pytest.mark.parametrize("args, message", [
    (["render", "-o", "x.jpg"], "output must end in .png or .npy"),
    (["render", "-o", "no/such/dir/x.png"], "does not exist"),
    (["render", "-o", "x.png", "--spp", "2"], "samples_per_pixel"),
    (["render", "-o", "x.png", "--width", "1"], "width"),
    (["render", "-o", "x.png", "--width", "abc"], "invalid int value"),
    (["inspect", "--pixel", "320", "0"], "outside the 320x240 image"),
    (["inspect"], "--pixel"),
    (["render", "missing.toml", "-o", "x.png"], "missing.toml: no such scene file"),
    (["frobnicate"], "unknown command 'frobnicate'"),
])
def test_bad_arguments_exit_2_with_one_line(tmp_path, args, message):
    run = raytree(*args, cwd=tmp_path)
    assert run.returncode == 2
    assert message in run.stderr and run.stderr.count("\n") == 1 and "Traceback" not in run.stderr


def test_a_bad_output_path_is_refused_before_any_tracing(tmp_path, monkeypatch, capsys):
    import tracer.cli
    import tracer.tracing

    def no_render(*args, **kwargs):
        raise AssertionError("rendered before checking the output path")
    monkeypatch.setattr(tracer.tracing, "render", no_render)
    assert tracer.cli.main(["render", "-o", str(tmp_path / "missing" / "x.png")]) == 2
    assert tracer.cli.main(["render", "-o", str(tmp_path / "x.jpg")]) == 2
    err = capsys.readouterr().err
    assert "does not exist" in err and "must end in .png or .npy" in err


def test_deep_trees_print_as_json(tmp_path):
    """A ray trapped in a glass ball for 1500 bounces: `inspect --json` still prints it
    (json's indenting encoder recurses per level, past Python's default limit)."""
    scene = tmp_path / "trapped.toml"
    scene.write_text(
        "[camera]\nwindow = [-1, 1, -1, 1]\neye = [0, 0, -0.9]\n[image]\nwidth = 3\nheight = 3\n"
        "[render]\nmax_depth = 1500\n[material.g]\nka = 0\nkd = 0\nks = 0\nkt = 1\nior = 1.5\n"
        "[[object]]\nshape = 'sphere'\nradius = 1\nmaterial = 'g'\n")
    run = raytree("inspect", scene, "--pixel", 2, 0, "--json")
    assert run.returncode == 0, run.stderr[-500:]
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(10_000)                       # a reader of so deep a tree needs it too
    try:
        ray, depth = json.loads(run.stdout)["samples"][0], 0
    finally:
        sys.setrecursionlimit(limit)
    while ray["children"]:
        ray, depth = ray["children"][0], depth + 1
    assert depth == 1500 and ray["stop"] == "depth"


GUI_MODULES = ("moderngl", "glfw", "imgui_bundle", "OpenGL", "viewer", "lessons")


def loaded(code: str, names) -> list[str]:
    """Which of ``names`` a fresh interpreter has imported after running ``code``."""
    probe = f"import sys\n{code}\nprint(' '.join(m for m in {tuple(names)!r} if m in sys.modules))"
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, run.stderr
    return run.stdout.split()


def test_import_tracer_is_light_and_a_scene_loads_no_gui_or_vtk():
    assert loaded("import tracer", ("numba", "pyvista", "vtk") + GUI_MODULES) == []
    # a shape module carries its kernel code, so loading a scene may bring numba, nothing heavier
    assert loaded("import tracer; tracer.load_scene()", ("pyvista", "vtk") + GUI_MODULES) == []


def test_render_and_inspect_through_the_raytree_command_load_no_gl(tmp_path):
    for argv in (["render", "-o", str(tmp_path / "x.png"), "--width", "8", "--height", "6"],
                 ["inspect", "--pixel", "3", "2"]):
        code = f"import contextlib, io, viewer.cli\nwith contextlib.redirect_stdout(io.StringIO()):\n    assert viewer.cli.main({argv!r}) == 0"
        assert loaded(code, ("moderngl", "glfw", "imgui_bundle", "OpenGL", "pyvista", "vtk")) == []


def test_the_tracer_imports_nothing_of_the_viewer_the_lessons_or_gl():
    """Read every import statement under tracer/ (lazy ones inside functions too): no viewer,
    lessons, GL, window or GUI module; VTK (pyvista) only where a mesh file is read or a tree exported."""
    forbidden = ("viewer", "lessons", "moderngl", "glfw", "imgui_bundle", "OpenGL")
    found, vtk = [], []
    for path in sorted((ROOT / "tracer").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            for name in names:
                top = name.split(".")[0]
                if top in forbidden:
                    found.append(f"{path.relative_to(ROOT)}: {name}")
                if top in ("pyvista", "vtk"):
                    vtk.append(str(path.relative_to(ROOT)))
    assert found == []
    assert sorted(set(vtk)) == ["tracer/export.py", "tracer/shapes/mesh.py"]


def test_an_unknown_command_names_every_command_and_the_nearest():
    run = raytree("rendr")
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert run.stderr.strip() == ("raytree: unknown command 'rendr' (did you mean 'render'?); commands: view, "
                                  "snapshot, render, inspect, lesson, bench (see raytree --help)")


def test_render_in_float32_writes_the_float32_kernels_image(tmp_path, whitted):
    run = raytree("render", "-o", tmp_path / "w.npy", *SMALL, "--precision", "float32", "--stats")
    assert run.returncode == 0, run.stderr
    expected = tracer.render(whitted.with_settings(width=40, height=30), precision="float32").image
    np.testing.assert_array_equal(np.load(tmp_path / "w.npy"), expected)
    assert json.loads(run.stderr.strip().splitlines()[-1])["precision"] == "float32"
    refused = raytree("render", "-o", tmp_path / "w.npy", "--precision", "half")
    assert refused.returncode == 2 and "invalid choice: 'half'" in refused.stderr
