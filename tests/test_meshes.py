"""Mesh files through pyvista (every format it reads, clear refusals naming the file and
the object), the shipped meshes and their scenes, and ray trees and scenes exported to
pyvista: as a notebook user and as `raytree inspect --vtp/--vtm` would."""

import base64
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import tracer

ROOT = Path(__file__).resolve().parent.parent


def write_formats(folder: Path) -> dict[str, Path]:
    """A small closed mesh (an octahedron) written in each format, and a glTF written by hand."""
    import pyvista

    octahedron = pyvista.PolyData(
        np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float),
        faces=np.array([[3, 0, 2, 4], [3, 2, 1, 4], [3, 1, 3, 4], [3, 3, 0, 4],
                        [3, 2, 0, 5], [3, 1, 2, 5], [3, 3, 1, 5], [3, 0, 3, 5]]).ravel())
    files = {}
    for suffix in ("ply", "obj", "stl", "vtp", "vtk"):
        files[suffix] = folder / f"octahedron.{suffix}"
        octahedron.save(files[suffix])
    points = np.asarray(octahedron.points, np.float32)
    indices = octahedron.faces.reshape(-1, 4)[:, 1:].astype(np.uint16).ravel()
    blob = points.tobytes() + indices.tobytes()
    gltf = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
            "buffers": [{"byteLength": len(blob),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
            "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": points.nbytes},
                            {"buffer": 0, "byteOffset": points.nbytes, "byteLength": indices.nbytes}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 6, "type": "VEC3",
                           "min": [-1, -1, -1], "max": [1, 1, 1]},
                          {"bufferView": 1, "componentType": 5123, "count": 24, "type": "SCALAR"}]}
    files["gltf"] = folder / "octahedron.gltf"
    files["gltf"].write_text(json.dumps(gltf))
    return files


def scene_with(path: Path, folder: Path) -> Path:
    scene = folder / f"scene-{path.suffix[1:]}.toml"
    scene.write_text(f'[camera]\nvrp = [0, 0, 3]\neye = [0, 0, -4]\n[image]\nwidth = 24\nheight = 18\n'
                     f'[[light]]\nposition = [2, 3, -2]\n'
                     f'[[object]]\nshape = "mesh"\nfile = "{path.name}"\ntransform = {{ translate = [0, 0, 3] }}\n')
    return scene


def test_every_format_pyvista_reads_gives_the_same_triangles_and_picture(tmp_path):
    images = {}
    for suffix, path in write_formats(tmp_path).items():
        scene = tracer.load_scene(scene_with(path, tmp_path))
        mesh = scene.objects[0].shape
        assert len(mesh.faces) == 8 and mesh.file == path.name, suffix
        images[suffix] = tracer.render(scene).image
    first = images.pop("ply")
    assert (first.sum(-1) > 0).mean() > 0.1
    for suffix, image in images.items():
        assert np.abs(image - first).max() < 1e-6, suffix      # STL and glTF hold float32 vertices


def test_inspect_names_the_triangle_a_ray_hits_in_text_and_json(tmp_path):
    """The file's octahedron seen head on: a pixel near the centre meets one of the four
    faces around its vertex nearest the eye, (0, 0, −1), and `raytree inspect` names that
    face of the file (its index in the file's faces), in the text and in the JSON alike."""
    scene = scene_with(write_formats(tmp_path)["ply"], tmp_path)
    text = subprocess.run([sys.executable, "-m", "viewer.cli", "inspect", str(scene), "--pixel", "12", "9"],
                          capture_output=True, text=True)
    data = subprocess.run([sys.executable, "-m", "viewer.cli", "inspect", str(scene), "--pixel", "12", "9", "--json"],
                          capture_output=True, text=True)
    assert text.returncode == 0 and data.returncode == 0, text.stderr + data.stderr
    face = json.loads(data.stdout)["samples"][0]["hit"]["triangle"]
    assert face in range(4, 8)                     # a face with vertex 5 (0, 0, −1): the side the eye sees
    assert f"(object 0, triangle {face})" in text.stdout.splitlines()[2]


@pytest.mark.parametrize("content, message", [
    (None, r"file 'gone\.ply' not found"),
    (b"", r"file 'bad\.ply' (holds no triangles|is unreadable)"),
    (b"ply\nformat ascii 1.0\nelement vertex 0\nend_header\n", r"file 'bad\.ply' (holds no triangles|is unreadable)"),
])
def test_a_missing_unreadable_or_empty_file_names_the_file_and_object(tmp_path, content, message):
    name = "gone.ply" if content is None else "bad.ply"
    if content is not None:
        (tmp_path / name).write_bytes(content)
    scene = tmp_path / "s.toml"
    scene.write_text(f'[[object]]\nshape = "sphere"\n[[object]]\nshape = "mesh"\nfile = "{name}"\n')
    with pytest.raises(tracer.SceneError, match=r"s\.toml: object 1 \(mesh\): " + message):
        tracer.load_scene(scene)
    run = subprocess.run([sys.executable, "-m", "viewer.cli", "render", str(scene), "-o", str(tmp_path / "x.png")],
                         capture_output=True, text=True)
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1 and "Traceback" not in run.stderr


def test_the_shipped_meshes_and_their_scenes():
    knot = tracer.load_scene(ROOT / "assets" / "scenes" / "knot.toml")
    assert knot.objects[0].shape.smooth and len(knot.objects[0].shape.faces) > 90_000
    image = tracer.render(knot.with_settings(width=40, height=30)).image
    assert np.isfinite(image).all() and image.std() > 0.05
    assert (ROOT / "assets" / "meshes" / "README.md").read_text().count("licence") >= 1


def test_a_tree_and_its_scene_in_pyvista(whitted):
    tree = tracer.trace_pixel(whitted, 100, 150)
    lines = tracer.to_pyvista(tree)
    rays = list(tree.walk())
    shadow = sum(len(r.shadow) for r in rays)
    assert lines.n_cells == len(rays) + shadow
    kinds = [str(k) for k in lines.field_data["kind_name"]]
    assert [kinds[k] for k in lines.cell_data["kind"][:len(rays)] if kinds[k] != "shadow"][0] == "primary"
    assert np.allclose(lines.points[0], rays[0].origin) and np.allclose(lines.points[1], rays[0].hit.point)
    assert set(lines.cell_data) >= {"kind", "depth", "weight"}
    scene = tracer.scene_to_pyvista(whitted)
    assert list(scene.keys()) == [o.label(k) for k, o in enumerate(whitted.objects)]
    ball = scene["glass ball"]
    centre = next(o.shape.center for o in whitted.objects if o.name == "glass ball")
    radius = next(o.shape.radius for o in whitted.objects if o.name == "glass ball")
    assert np.allclose(np.linalg.norm(ball.points - centre, axis=1), radius, atol=1e-6)


def test_inspect_writes_vtp_and_vtm(tmp_path):
    import pyvista

    vtp, vtm = tmp_path / "tree.vtp", tmp_path / "tree.vtm"
    run = subprocess.run([sys.executable, "-m", "viewer.cli", "inspect", "--pixel", "100", "150",
                          "--vtp", str(vtp), "--vtm", str(vtm)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert pyvista.read(vtp).n_cells > 5
    both = pyvista.read(vtm)
    assert list(both.keys()) == ["ray tree", "scene"] and both["ray tree"].n_cells == pyvista.read(vtp).n_cells
    bad = subprocess.run([sys.executable, "-m", "viewer.cli", "inspect", "--pixel", "1", "1", "--vtp",
                          str(tmp_path / "tree.vtk")], capture_output=True, text=True)
    assert bad.returncode == 2 and "must end in .vtp" in bad.stderr
