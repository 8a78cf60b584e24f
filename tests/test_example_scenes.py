"""Every scene under assets/scenes/ loads cleanly and traces a picture (docs/scene-format.md)."""

from pathlib import Path

import numpy as np
import pytest

import tracer

SCENES = sorted((Path(tracer.DEFAULT_SCENE).parent).glob("*.toml"))


def test_the_examples_are_there():
    names = {path.name for path in SCENES}
    assert {"whitted.toml", "ray-tree.toml", "ellipsoid.toml", "mirrors.toml"} <= names


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.name)
def test_an_example_scene_loads_without_warnings_and_renders_a_picture(path):
    scene = tracer.load_scene(path)
    assert scene.warnings == ()
    assert scene.objects and scene.lights
    image = tracer.render(scene.with_settings(width=32, height=24)).image
    assert image.shape == (24, 32, 3)
    assert np.isfinite(image).all()
    flat = image.reshape(-1, 3)
    assert np.ptp(flat, axis=0).max() > 0.05, "the picture is one flat colour"


def test_ray_tree_scene_is_the_tree_of_slides_21_to_23():
    """The pixel its comments name: the eye ray hits Obj 1, whose R ray hits Obj 2, whose
    T ray hits Obj 3, and which casts a lit shadow ray to each of the two lights."""
    scene = tracer.load_scene(Path(tracer.DEFAULT_SCENE).parent / "ray-tree.toml")
    assert "--pixel 127 104" in scene.source.read_text(encoding="utf-8")
    root = tracer.trace_pixel(scene, 127, 104).samples[0]
    assert root.hit.object_name == "Obj 1" and root.hit.kr > 0 and root.hit.kt > 0
    children = {ray.kind: ray for ray in root.children}
    assert set(children) == {"reflected", "transmitted"}
    assert children["reflected"].hit.object_name == "Obj 2"
    assert children["transmitted"].hit.object_name == "Obj 3"
    assert [(s.light, s.transmittance) for s in root.shadow] == [(0, 1.0), (1, 1.0)]
    assert all(not ray.children for ray in children.values())
