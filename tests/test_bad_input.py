"""Bad input never crashes, hangs or paints NaN: one test per class of bad input, each
with its own examples, run through the ``raytree`` command in-process.

The contract: exit 0 with a finite image (or tree), or exit 2 with one line on stderr
that names the file (or the option, or the output path); never a traceback, a numpy
warning, a hang, or a non-JSON ``inspect --json``. The limits are in tracer/limits.py
and docs/scene-format.md (Limits).
"""

import math
import os
import sys

import numpy as np
import pytest

import tracer
from tracer import limits

from conftest import run_raytree, strict_json

HEAD = "[camera]\nwindow = [-1, 1, -1, 1]\n[image]\nwidth = 3\nheight = 3\n"
LIGHT = "[[light]]\nposition = [2, 2, -3]\n"
BALL = '[[object]]\nshape = "sphere"\ncenter = [0, 0, 3]\n'
SCENE = HEAD + LIGHT + BALL


def raytree(*argv, seconds: float = 60) -> tuple[int, str, str]:
    """``raytree ARGV`` in this process: (exit status, stdout, stderr); a numpy warning fails."""
    return run_raytree(argv, seconds)


def refused(result, *words) -> str:
    """Exit 2 and exactly one line, holding every one of ``words``."""
    status, _, err = result
    assert status == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("raytree"), err
    for word in words:
        assert str(word) in lines[0], lines[0]
    return lines[0]


def scene_file(tmp_path, text: str, name: str = "scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def rendered(tmp_path, text: str, *options) -> np.ndarray:
    """Render ``text`` to .npy through the command; it must succeed with a finite image."""
    out = tmp_path / "image.npy"
    status, _, err = raytree("render", scene_file(tmp_path, text), "-o", out, *options)
    assert status == 0, err
    image = np.load(out)
    assert np.isfinite(image).all()
    return image


# ---- 1. what used to be a traceback --------------------------------------------------------


@pytest.mark.parametrize("text, key", [
    ("[render]\nseed = 9223372036854775808\n", "seed"),
    ("[render]\nsamples_per_pixel = 18446744073709551616\n", "samples_per_pixel"),   # (2**32)**2, a square
    ("[render]\nmax_depth = 10000000\n", "max_depth"),                               # 114 GiB of stacks
    ("[render]\nmax_depth = 4611686018427387904\n", "max_depth"),
    ("[image]\nwidth = 1000000000\n", "width"),                                      # 5 TiB
    ("[image]\nwidth = 16384\nheight = 16384\n", "pixels"),
    ("[render]\nsamples_per_pixel = 100000000\n", "samples_per_pixel"),             # 1.5 hours, 10000²
])
def test_integers_past_the_limits_are_one_line(tmp_path, text, key):
    path = scene_file(tmp_path, HEAD.replace("[image]\nwidth = 3\nheight = 3\n", "") + text + LIGHT + BALL)
    refused(raytree("render", path, "-o", tmp_path / "x.png"), path, key)
    line = refused(raytree("inspect", path, "--pixel", 0, 0), path, key)
    assert "--pixel" not in line                       # inspect used to blame the pixel


def test_a_mesh_face_index_of_2_to_the_63_is_one_line(tmp_path):
    mesh = "[[object]]\nshape = 'mesh'\nvertices = [[0, 0, 3], [1, 0, 3], [0, 1, 3]]\nfaces = [[0, 1, {}]]\n"
    for index in (2**63, 2**63 - 1):
        path = scene_file(tmp_path, HEAD + mesh.format(index))
        refused(raytree("render", path, "-o", tmp_path / "x.png"), path, "faces", index)


@pytest.mark.parametrize("option, value", [("--width", 99999999999999999999), ("--height", 1),
                                           ("--spp", 2**64), ("--depth", 10**7), ("--depth", -1),
                                           ("--min-contribution", "nan"), ("--min-contribution", "1e400")])
def test_command_line_overrides_past_the_limits_are_one_line(tmp_path, option, value):
    path = scene_file(tmp_path, SCENE)
    refused(raytree("render", path, "-o", tmp_path / "x.png", option, value), path, option)


def test_settings_from_python_and_the_viewer_keep_the_same_limits():
    scene = tracer.parse_scene({"image": {"width": 3, "height": 3}}, "s.toml")
    for changes in ({"max_depth": 10**7}, {"width": 10**9}, {"width": True}, {"samples_per_pixel": 2**64},
                    {"seed": 2**63}, {"min_contribution": "0.1"}, {"width": 8192, "height": 8192}):
        with pytest.raises(tracer.SceneError):
            scene.with_settings(**changes)
    assert scene.with_settings(max_depth=limits.MAX_DEPTH).render.max_depth == limits.MAX_DEPTH


def test_a_shape_given_as_a_list_is_one_line(tmp_path):
    path = scene_file(tmp_path, HEAD + '[[object]]\nshape = ["sphere"]\n')
    refused(raytree("render", path, "-o", tmp_path / "x.png"), path, "object 0", "shape")


@pytest.mark.parametrize("value", ["[" * 1000 + "]" * 1000, "{a = " * 1000 + "1" + "}" * 1000,
                                   "[" * 40 + "]" * 40])
def test_nesting_1000_deep_is_one_line_not_a_recursion_error(tmp_path, value):
    path = scene_file(tmp_path, f"[render]\nx = {value}\n")
    refused(raytree("render", path, "-o", tmp_path / "x.png"), path, f"more than {limits.MAX_NESTING} deep")
    deep = []
    for _ in range(5000):
        deep = [deep]
    with pytest.raises(tracer.SceneError, match="deep"):          # a dict from Python too
        tracer.parse_scene({"render": {"x": deep}}, "deep")


def test_a_mesh_file_name_of_300_characters_is_one_line(tmp_path):
    path = scene_file(tmp_path, HEAD + f"[[object]]\nshape = 'mesh'\nfile = '{'m' * 300}.ply'\n")
    refused(raytree("render", path, "-o", tmp_path / "x.png"), path, "object 0 (mesh)", "file", "too long")
    (tmp_path / "folder.ply").mkdir()
    path = scene_file(tmp_path, HEAD + "[[object]]\nshape = 'mesh'\nfile = 'folder.ply'\n")
    refused(raytree("render", path, "-o", tmp_path / "x.png"), path, "file", "folder")


def output_cases(tmp_path):
    (tmp_path / "folder.png").mkdir()
    cases = [tmp_path / "folder.png", tmp_path, "/proc/raytree.png", tmp_path / ("x" * 300 + ".png"),
             tmp_path / "missing" / "x.png"]
    if not os.access("/sys", os.W_OK) or os.geteuid() == 0:       # /sys takes no new file, even for root
        cases.append("/sys/raytree.png")
    if os.geteuid() != 0:                                          # root writes into read-only folders
        (tmp_path / "ro").mkdir(mode=0o555)
        cases.append(tmp_path / "ro" / "x.png")
    return cases


def test_output_paths_that_cannot_be_written_are_refused_before_tracing(tmp_path, monkeypatch):
    import tracer.tracing

    def no_render(*args, **kwargs):
        raise AssertionError("rendered before the output path was checked")
    monkeypatch.setattr(tracer.tracing, "render", no_render)
    path = scene_file(tmp_path, SCENE)
    for output in output_cases(tmp_path):
        refused(raytree("render", path, "-o", output), str(output)[:30])


def test_the_scene_must_be_a_regular_file(tmp_path):
    fifo = tmp_path / "scene.fifo"
    os.mkfifo(fifo)
    (tmp_path / "folder.toml").mkdir()
    for scene, what in (("/dev/zero", "device"), (fifo, "FIFO"), (tmp_path / "folder.toml", "folder"),
                        (tmp_path / ("s" * 300 + ".toml"), "too long")):
        refused(raytree("render", scene, "-o", tmp_path / "x.png", seconds=10), what)
    big = tmp_path / "big.toml"
    with open(big, "wb") as f:
        f.truncate(limits.MAX_SCENE_BYTES + 1)                    # sparse: nothing is written
    refused(raytree("render", big, "-o", tmp_path / "x.png"), big, "MiB")


# ---- 2. refusals of more than one line, 7. silently wrong ------------------------------------


@pytest.mark.parametrize("key, huge, unit", [
    ("[camera] up", "[camera]\nwindow = [-1, 1, -1, 1]\nup = [1e308, 1e308, 1e308]\n",
     "[camera]\nwindow = [-1, 1, -1, 1]\nup = [1, 1, 1]\n"),
    ("[camera] vpn", "[camera]\nwindow = [-1, 1, -1, 1]\nvpn = [1e308, 1e308, 1e308]\n",
     "[camera]\nwindow = [-1, 1, -1, 1]\nvpn = [1, 1, 1]\n"),
    ("plane normal", HEAD + "[[object]]\nshape = 'plane'\npoint = [0, -1, 0]\nnormal = [1e308, 1e308, 1e308]\n",
     HEAD + "[[object]]\nshape = 'plane'\npoint = [0, -1, 0]\nnormal = [1, 1, 1]\n"),
    ("rotation axis", HEAD + "[[object]]\nshape = 'box'\nmin = [-1, -1, 2]\nmax = [1, 0.5, 4]\n"
     "transform = { rotate = { axis = [1e308, 1e308, 1e308], degrees = 40 } }\n",
     HEAD + "[[object]]\nshape = 'box'\nmin = [-1, -1, 2]\nmax = [1, 0.5, 4]\n"
     "transform = { rotate = { axis = [1, 1, 1], degrees = 40 } }\n"),
    ("tiny vpn", "[camera]\nwindow = [-1, 1, -1, 1]\nvpn = [5e-324, 5e-324, 5e-324]\n",
     "[camera]\nwindow = [-1, 1, -1, 1]\nvpn = [1, 1, 1]\n"),
])
def test_directions_of_any_finite_size_are_normalised_without_overflow(tmp_path, key, huge, unit):
    """up = [1e308]·3 used to print two RuntimeWarnings and claim up ∥ n; vpn, a plane normal
    or a rotation axis that size overflowed to zero and rendered black or unrotated."""
    extra = LIGHT + BALL if "camera" in huge[:9] else LIGHT
    head = "" if "[image]" in huge else "[image]\nwidth = 3\nheight = 3\n"
    big, one = rendered(tmp_path, huge + head + extra), rendered(tmp_path, unit + head + extra)
    assert np.allclose(big, one, atol=1e-12, rtol=0) and one.max() > 0


def test_up_of_1e308_is_not_parallel_to_n():
    scene = tracer.parse_scene({"camera": {"up": [1e308, 1e308, 1e308]}}, "up.toml")
    assert np.allclose(scene.camera.v, [2 ** -0.5, 2 ** -0.5, 0.0])


# ---- 3. legal scenes refused ------------------------------------------------------------


def test_scale_1e_minus_5_1e5_1_is_legal_and_a_singular_one_says_its_condition_number(tmp_path):
    rendered(tmp_path, SCENE + "transform = { scale = [1e-5, 1e5, 1.0] }\n")
    path = scene_file(tmp_path, SCENE + "transform = { scale = [1e-7, 1e7, 1.0] }\n")
    refused(raytree("render", path, "-o", tmp_path / "x.png"), path, "transform", "condition number 1e+14")
    path = scene_file(tmp_path, SCENE + "transform = { scale = 1e-16 }\n")
    refused(raytree("render", path, "-o", tmp_path / "x.png"), path, "transform", "1e-15")


# ---- 4. NaN or inf from finite input ------------------------------------------------------


@pytest.mark.parametrize("text, where", [
    (SCENE + "material = 'g'\n[material.g]\nkt = 7e+299\n", "kt"),
    (HEAD + "[render]\nsamples_per_pixel = 4\n[[light]]\nintensity = [1e308, 1e308, 1e308]\n" + BALL, "intensity"),
    (HEAD + LIGHT + "[[object]]\nshape = 'plane'\npoint = [0, 1e308, 0]\n", "point"),
    (SCENE.replace("[camera]\n", "[camera]\nvrp = [-1e308, 0, 0]\n"), "vrp"),
    (SCENE + "radius = 1e-300\n", "radius"),
    (SCENE + "material = 'g'\n[material.g]\nkt = 0.5\nior = 1e-300\n", "ior"),
])
def test_magnitudes_that_cannot_be_traced_finitely_are_refused_with_their_range(tmp_path, text, where):
    path = scene_file(tmp_path, text)
    line = refused(raytree("inspect", path, "--pixel", 1, 1, "--json"), path, where)
    assert "1e15" in line or "1e-15" in line


def test_light_that_compounds_past_float64_is_refused(tmp_path):
    mirror = "[material.m]\nkr = 2\n[[object]]\nshape = 'plane'\npoint = [0, 0, 10]\nnormal = [0, 0, -1]\nmaterial = 'm'\n"
    path = scene_file(tmp_path, SCENE + "material = 'm'\n" + mirror + "[render]\nmax_depth = 2000\n")
    refused(raytree("render", path, "-o", tmp_path / "x.png"), path, "material 'm'", "max_depth <= ")
    path = scene_file(tmp_path, SCENE + "material = 'm'\n" + mirror)
    rendered(tmp_path, path.read_text())                             # at max_depth 5 it is finite
    refused(raytree("render", path, "-o", tmp_path / "x.png", "--depth", 2000), path, "command line")
    glass = "[material.g]\nkt = 1e15\n[[object]]\nshape = 'mesh'\nmaterial = 'g'\n"
    faces = ", ".join("[0, 1, 2]" for _ in range(25))
    path = scene_file(tmp_path, HEAD + LIGHT + glass + f"vertices = [[-1, -1, 4], [1, -1, 4], [0, 1, 4]]\nfaces = [{faces}]\n")
    refused(raytree("render", path, "-o", tmp_path / "x.png", "--depth", 0), path, "kt")


AT_THE_LIMITS = """
[camera]
vrp = [0, 0, -1e15]
window = [-1e15, 1e15, -1e15, 1e15]
eye = [0, 0, -1e15]
[image]
width = 3
height = 3
[render]
samples_per_pixel = 4
max_depth = 3
background = [1e15, 1e15, 1e15]
ambient = [1e15, 1e15, 1e15]
[[light]]
position = [1e15, 1e15, -1e15]
intensity = [1e15, 1e15, 1e15]
[material.m]
color = [1e15, 1e15, 1e15]
specular_color = [1e15, 1e15, 1e15]
ka = 1e15
kd = 1e15
ks = 1e15
kr = 1e15
kt = 1e15
ior = 1e15
shininess = 1e15
checker = { color2 = [1e15, 0, 1e15], size = 1e-15 }
[[object]]
shape = "sphere"
center = [0, 0, 1e15]
radius = 1e15
material = "m"
[[object]]
shape = "triangle"
vertices = [[-1e15, -1e15, 1e15], [1e15, -1e15, 1e15], [0, 1e15, 1e15]]
material = "m"
transform = { scale = 1e-15, translate = [1e15, 1e15, 1e15] }
[[object]]
shape = "cylinder"
base = [-1e15, -1e15, 1e15]
top = [1e15, 1e15, 1e15]
radius = 1e-15
material = "m"
"""


def test_a_scene_at_every_limit_gives_a_finite_image_and_valid_json(tmp_path):
    image = rendered(tmp_path, AT_THE_LIMITS)
    assert image.max() > 1e15                                     # huge, but finite
    path = scene_file(tmp_path, AT_THE_LIMITS)
    for i, j in ((0, 0), (1, 1), (2, 1)):
        status, out, err = raytree("inspect", path, "--pixel", i, j, "--json")
        assert status == 0, err
        assert all(math.isfinite(x) for x in strict_json(out)["color"])


# ---- 5. hangs and runaway output ---------------------------------------------------------


GLASS = SCENE + "material = 'g'\n[material.g]\nka = 0\nkd = 0\nks = 0\nkr = 0.1\nkt = 0.9\nior = 1.5\n"


def test_work_past_the_limit_is_refused_unless_forced(tmp_path):
    """Glass at max_depth 60 could branch into 2^61 rays: refused; the real tree is small."""
    path = scene_file(tmp_path, GLASS + "[render]\nmax_depth = 60\n")
    refused(raytree("render", path, "-o", tmp_path / "x.png"), path, "--force", "hours")
    refused(raytree("inspect", path, "--pixel", 1, 1), path, "--force")
    status, _, err = raytree("render", path, "-o", tmp_path / "x.png", "--force")
    assert status == 0 and err == "", err
    status, out, _ = raytree("inspect", path, "--pixel", 1, 1, "--json", "--force")
    assert status == 0 and strict_json(out)["rays"]["transmitted"] > 0
    status, _, err = raytree("render", path, "-o", tmp_path / "x.png", "--min-contribution", "0.01")
    assert status == 0, err                                       # a bound on the weights helps


def test_work_of_minutes_warns_and_classroom_scenes_pass():
    scene = tracer.load_scene().with_settings(width=640, height=480, samples_per_pixel=64, max_depth=20,
                                              min_contribution=0.001)
    warning, refusal = limits.work_problem(scene, 640 * 480)
    assert refusal is None and "may take up to" in warning
    assert limits.work(scene, 640 * 480)[1] < limits.MAX_SECONDS / 5          # room to spare
    assert limits.work_problem(tracer.load_scene(), 320 * 240) == (None, None)


def mirrors(depth: int) -> str:
    return (HEAD + f"[render]\nmax_depth = {depth}\n[[light]]\nposition = [0.5, 0.5, 0]\n[material.m]\n"
            "ka = 0.05\nkd = 0.05\nks = 0\nkr = 0.9\n"
            "[[object]]\nshape = 'plane'\npoint = [0, 0, 5]\nnormal = [0, 0, -1]\nmaterial = 'm'\n"
            "[[object]]\nshape = 'plane'\npoint = [0, 0, -5]\nnormal = [0, 0, 1]\nmaterial = 'm'\n")


def test_deep_trees_print_in_size_linear_in_their_rays(tmp_path):
    """Two facing mirrors, 4000 levels: the indented JSON used to pass 1 GB."""
    sizes = {}
    for depth in (1000, 4000):
        path = scene_file(tmp_path, mirrors(depth))
        status, out, err = raytree("inspect", path, "--pixel", 1, 1, "--json", "--min-contribution", 0)
        assert status == 0, err
        sizes[depth] = len(out)
        tree = tracer.trace_pixel(tracer.load_scene(path).with_settings(min_contribution=0.0), 1, 1)
        parsed, limit = strict_json(out), sys.getrecursionlimit()
        sys.setrecursionlimit(3 * depth + 1000)                    # == on nested dicts recurses too
        try:
            assert parsed == tree.to_json()                        # the schema of docs/cli.md
        finally:
            sys.setrecursionlimit(limit)
        assert max(len(line) for line in out.splitlines()) < 2000
    assert sizes[4000] < 4.5 * sizes[1000] and sizes[4000] < 1200 * 4001


def test_a_16000_level_text_tree_is_quick_and_its_indentation_bounded(tmp_path):
    path = scene_file(tmp_path, mirrors(16000))
    status, out, err = raytree("inspect", path, "--pixel", 1, 1, seconds=20)
    assert status == 0, err
    lines = out.splitlines()
    assert max(len(line) - len(line.lstrip()) for line in lines) <= 2 * (tracer.raytree.MAX_INDENT + 2)
    assert "colour I of depth 15999 = " in out


def test_the_recording_cap_holds_in_text_and_json(tmp_path):
    path = scene_file(tmp_path, mirrors(limits.MAX_DEPTH))
    status, out, _ = raytree("inspect", path, "--pixel", 1, 1, "--json", seconds=30)
    assert status == 0 and out.rstrip().endswith(
        '"truncated": true, "rays": {"primary": 1, "reflected": 20000, "transmitted": 0, "shadow": 20001}}')
    assert out.count('"kind"') == tracer.tracing.MAX_RECORDED_RAYS
    status, out, _ = raytree("inspect", path, "--pixel", 1, 1, seconds=30)
    assert status == 0 and "recording stopped at the ray cap" in out
    assert out.count("reflected  depth") == tracer.tracing.MAX_RECORDED_RAYS - 1


# ---- 6. output written elsewhere ---------------------------------------------------------


@pytest.mark.parametrize("name", ["out.NPY", "out.PNG", "out.Npy"])
def test_the_output_name_is_kept_with_its_case(tmp_path, name):
    path = scene_file(tmp_path, SCENE)
    status, _, err = raytree("render", path, "-o", tmp_path / name)
    assert status == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([name, "scene.toml"])
    if name.lower().endswith(".npy"):
        assert np.load(tmp_path / name).shape == (3, 3, 3)
    else:
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"


def test_a_refusal_leaves_an_earlier_output_untouched(tmp_path):
    out = tmp_path / "image.png"
    out.write_bytes(b"earlier")
    for text in ("[render]\nmax_depth = 10000000\n", GLASS + "[render]\nmax_depth = 60\n", "[[object]]\nshape = 1\n"):
        refused(raytree("render", scene_file(tmp_path, text), "-o", out))
        assert out.read_bytes() == b"earlier"
    status, _, _ = raytree("render", scene_file(tmp_path, SCENE), "-o", out)
    assert status == 0 and out.read_bytes()[:4] == b"\x89PNG"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".raytree-")] == []
