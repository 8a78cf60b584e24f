"""Scene files: defaults, and every refusal of docs/scene-format.md's "Bad input" list."""

import subprocess
import sys

import pytest

import tracer
from tracer.loader import SceneError

from conftest import make_scene

SPHERE = {"shape": "sphere", "center": [0, 0, 3], "radius": 1}


def test_an_empty_scene_loads_with_every_default():
    scene = make_scene({})
    assert (scene.image.width, scene.image.height) == (320, 240)
    assert scene.render.max_depth == 5 and scene.render.samples_per_pixel == 1
    assert scene.camera.window == (-1.0, 1.0, -0.75, 0.75) and scene.camera.eye == (0.0, 0.0, -2.0)
    assert scene.objects == () and scene.lights == ()


def test_the_default_scene_is_whitted_1980(whitted):
    names = [o.label(k) for k, o in enumerate(whitted.objects)]
    assert names == ["floor", "mirror ball", "glass ball"]
    assert whitted.materials["glass"].kt > 0 and whitted.materials["mirror"].kr > 0
    assert whitted.materials["floor"].checker is not None
    assert whitted.warnings == ()


BAD = [
    # (scene dict, pieces the one message must contain)
    ({"camera": {"vpn": [0, 0]}}, ["[camera]", "vpn", "list of 3 numbers"]),
    ({"camera": {"vnp": [0, 0, 1]}}, ["[camera]", "unknown key 'vnp'", "did you mean 'vpn'"]),
    ({"camera": {"vpn": [0, 0, 0]}}, ["[camera]", "vpn", "zero vector"]),
    ({"camera": {"vpn": [0, 0, 1], "angles": [0, 0]}}, ["[camera]", "both vpn and angles"]),
    ({"camera": {"window": [1, -1, -1, 1]}}, ["[camera]", "window", "wl < wr"]),
    ({"camera": {"window": [-1, 1, 1, 1]}}, ["[camera]", "window", "wb < wt"]),
    ({"camera": {"eye": [0, 0, 0]}}, ["[camera]", "eye", "en", "< 0"]),
    ({"camera": {"eye": [0, 0, 2]}}, ["[camera]", "eye", "behind the view plane"]),
    ({"camera": {"up": [0, 0, 1]}}, ["[camera]", "up", "parallel", "n = [0.0, 0.0, 1.0]"]),
    ({"camera": {"angles": [0, 0], "up": [0, 0, 5]}}, ["[camera]", "up", "parallel", "from angles"]),
    ({"camera": {"vrp": [0, "a", 0]}}, ["[camera]", "vrp", "must be a number"]),
    ({"camera": {"vrp": [0, float("nan"), 0]}}, ["[camera]", "vrp", "finite"]),
    ({"camera": {"vrp": [0, float("inf"), 0]}}, ["[camera]", "vrp", "finite"]),
    ({"image": {"width": 1}}, ["[image]", "width", ">= 2"]),
    ({"image": {"height": 240.5}}, ["[image]", "height", "integer"]),
    ({"render": {"samples_per_pixel": 3}}, ["[render]", "samples_per_pixel", "square"]),
    ({"render": {"sampler": "jiter"}}, ["[render]", "sampler", "did you mean 'jitter'"]),
    ({"render": {"max_depth": -1}}, ["[render]", "max_depth", ">= 0"]),
    ({"render": {"background": [0, 0, -1]}}, ["[render]", "background", "negative"]),
    ({"rendr": {}}, ["unknown table [rendr]", "did you mean 'render'"]),
    ({"light": {"position": [0, 0, 0]}}, ["[light]", "[[light]]"]),
    ({"light": [{"position": [0, 0]}]}, ["light 0", "position", "list of 3"]),
    ({"material": {"m": {"ior": 0}}}, ["material 'm'", "ior", "> 0"]),
    ({"material": {"m": {"ior": -1.5}}}, ["material 'm'", "ior", "> 0"]),
    ({"material": {"m": {"kd": -0.1}}}, ["material 'm'", "kd", ">= 0"]),
    ({"material": {"m": {"kr": -1}}}, ["material 'm'", "kr", ">= 0"]),
    ({"material": {"m": {"shiny": 3}}}, ["material 'm'", "unknown key 'shiny'", "shininess"]),
    ({"material": {"m": {"checker": {"size": 0}}}}, ["material 'm': checker", "size", "> 0"]),
    ({"object": [{**SPHERE, "radius": -1}]}, ["object 0 (sphere)", "radius must be > 0, got -1"]),
    ({"object": [{**SPHERE, "radius": 0}]}, ["object 0 (sphere)", "radius must be > 0"]),
    ({"object": [{"shape": "sphre"}]}, ["object 0", "shape must be one of", "did you mean 'sphere'"]),
    ({"object": [{"radius": 1}]}, ["object 0", "shape is missing"]),
    ({"object": [{**SPHERE, "colour": 1}]}, ["object 0 (sphere)", "unknown key 'colour'"]),
    ({"object": [{"shape": "plane", "normal": [0, 0, 0]}]}, ["object 0 (plane)", "normal", "zero vector"]),
    ({"object": [{"shape": "box", "min": [0, 0, 0], "max": [1, 0, 1]}]}, ["object 0 (box)", "min", "< max"]),
    ({"object": [{"shape": "triangle", "vertices": [[0, 0, 0], [1, 0, 0]]}]}, ["object 0 (triangle)", "vertices"]),
    ({"object": [SPHERE, {**SPHERE, "material": "glas"}], "material": {"glass": {}}},
     ["object 1 (sphere)", "material", "'glas'", "did you mean 'glass'"]),
    ({"object": [{"shape": "mesh", "vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, 1, 3]]}]},
     ["object 0 (mesh)", "faces", "out of range"]),
    ({"object": [{"shape": "mesh", "file": "no/such/bunny.ply"}]}, ["object 0 (mesh)", "file", "not found"]),
    ({"object": [{**SPHERE, "transform": {"scale": [1, 0, 1]}}]}, ["object 0 (sphere): transform", "singular"]),
    ({"object": [{**SPHERE, "transform": {"matrix": [[1, 0, 0, 0]] * 4}}]}, ["transform", "matrix", "last row"]),
    ({"object": [{**SPHERE, "transform": {"rotate": {"degrees": 30}}}]}, ["transform: rotate", "axis"]),
    ({"object": [{**SPHERE, "transform": {"shear": 1}}]}, ["transform", "unknown key 'shear'"]),
]


@pytest.mark.parametrize("data, pieces", BAD, ids=[p[0] if isinstance(p, str) else str(i) for i, (_, p) in enumerate(BAD)])
def test_bad_input_is_refused_with_one_message_naming_file_table_and_key(data, pieces):
    with pytest.raises(SceneError) as caught:
        make_scene(data, "lesson.toml")
    message = str(caught.value)
    assert message.startswith("lesson.toml: ")
    assert "\n" not in message
    for piece in pieces:
        assert piece in message, f"{piece!r} missing from: {message}"


def test_toml_syntax_error_names_the_line(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[camera]\nvrp = [0, 0, 0]\neye = [0, 0 -2]\n")
    with pytest.raises(SceneError, match=r"broken\.toml: TOML syntax error: .*line 3"):
        tracer.load_scene(path)


def test_unreadable_mesh_file_is_refused(tmp_path):
    (tmp_path / "junk.obj").write_bytes(b"\x00\x01 not a mesh")
    path = tmp_path / "scene.toml"
    path.write_text('[[object]]\nshape = "mesh"\nfile = "junk.obj"\n')
    with pytest.raises(SceneError, match=r"object 0 \(mesh\): file 'junk\.obj' (holds no triangles|is unreadable)"):
        tracer.load_scene(path)


def test_warnings_for_energy_gain_and_a_light_inside_an_opaque_ball():
    scene = make_scene({"material": {"hot": {"ka": 0.5, "kd": 0.5, "ks": 0.5}},
                        "light": [{"position": [0, 0, 3]}],
                        "object": [{**SPHERE, "material": "hot"}]})
    assert any("ka + kd + ks + kr + kt = 1.5 > 1" in w for w in scene.warnings)
    assert any("light 0" in w and "inside opaque object 0" in w for w in scene.warnings)


def test_zero_area_faces_are_dropped_with_a_warning():
    scene = make_scene({"object": [{"shape": "mesh", "vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]],
                                    "faces": [[0, 1, 2], [0, 1, 3]]}]})
    assert len(scene.objects[0].shape.faces) == 1
    assert any("dropped 1 zero-area face" in w for w in scene.warnings)


def test_the_command_line_exits_2_with_one_line_and_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[object]]\nshape = "sphere"\nradius = -1\n')
    run = subprocess.run([sys.executable, "-m", "tracer.cli", "render", str(bad), "-o", str(tmp_path / "x.png")],
                         capture_output=True, text=True)
    assert run.returncode == 2
    assert run.stderr.strip().count("\n") == 0
    assert "bad.toml: object 0 (sphere): radius must be > 0, got -1" in run.stderr
    assert "Traceback" not in run.stderr


def test_with_settings_checks_overrides():
    scene = make_scene({})
    assert scene.with_settings(width=64, samples_per_pixel=4).image.width == 64
    with pytest.raises(SceneError, match="samples_per_pixel"):
        scene.with_settings(samples_per_pixel=2)
    with pytest.raises(SceneError, match="width"):
        scene.with_settings(width=1)


def test_colours_on_a_byte_scale_warn_and_ordinary_ones_do_not():
    scene = make_scene({"material": {"red": {"color": [217, 38, 25]}, "plain": {"color": [0.9, 0.1, 0.1]}},
                        "render": {"background": [0.35, 0.6, 0.95]},
                        "light": [{"position": [0, 5, -5], "intensity": [255, 255, 255]},
                                  {"position": [0, 5, -5], "intensity": [2, 2, 2]}],
                        "object": [{**SPHERE, "material": "red"}, {**SPHERE, "material": "plain"}]})
    assert [w.split(": ", 1)[1] for w in scene.warnings] == [
        "material 'red': color = [217.0, 38.0, 25.0] has a component above 1: colours are linear "
        "values from 0 to 1 (for a byte value b write b/255)",
        "light 0: intensity = [255.0, 255.0, 255.0] looks like a 0-255 value: intensities are linear, "
        "1 is a full-strength light"]
    assert tracer.load_scene().warnings == ()


@pytest.mark.parametrize("camera, message", [
    ({"vpn": [0, 0, 1], "up": [0, 0, 2]},
     "test.toml: [camera]: up [0.0, 0.0, 2.0] is parallel to the view-plane normal n = [0.0, 0.0, 1.0]"),
    ({"eye": [0, 0, 2]},
     "test.toml: [camera]: eye must have en < 0 (its third component): the eye sits behind the view plane"),
])
def test_camera_refusals_read_as_sentences(camera, message):
    with pytest.raises(SceneError) as error:
        make_scene({"camera": camera})
    assert str(error.value).startswith(message)


@pytest.mark.parametrize("bad, words", [
    (float("nan"), "vertices must be a finite number, got nan"),
    (True, "vertices must be a number, got True"),
    (1e16, "vertices must have every component within ±1e15"),
    ("1", "vertices must be a number, got '1'"),
])
def test_a_bad_vertex_among_many_is_refused_as_a_lone_one_would_be(bad, words):
    """Large vertex lists are checked at numpy's speed; one bad number in them still gets
    the message the per-point check gives."""
    vertices = [[float(k), 0.0, 3.0] for k in range(300)] + [[0.0, 1.0, 3.0]]
    vertices[123][1] = bad
    faces = [[k, k + 1, 300] for k in range(299)]
    with pytest.raises(SceneError, match=r"object 0 \(mesh\): ") as refused:
        make_scene({"object": [{"shape": "mesh", "vertices": vertices, "faces": faces}]})
    assert words in str(refused.value)
