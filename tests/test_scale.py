"""Self-intersection at any scale (model.md §8, hard cases 1-3): the Whitted scene scaled by
1e-3 or 1e5, or moved 1e4 from the origin, renders the same image."""

import copy
import tomllib

import numpy as np
import pytest

import tracer

POINTS = {("camera", "vrp"), ("light", "position"), ("object", "center"), ("object", "min"), ("object", "max")}
LENGTHS = {("camera", "window"), ("camera", "eye"), ("object", "radius")}


CHECKER = 0.75   # the floor's checker size in whitted.toml


def moved(data: dict, scale: float, shift: float) -> dict:
    """The scene with every length times ``scale``, then moved by about (shift, shift, shift):
    by a whole even number of (scaled) checker cells, so the world-space checker stays put."""
    data = copy.deepcopy(data)
    cell = 2 * CHECKER * scale
    shift = cell * round(shift / cell)
    for table, key in POINTS | LENGTHS:
        for t in data[table] if isinstance(data[table], list) else [data[table]]:
            if key in t:
                value = np.array(t[key], dtype=float) * scale + (shift if (table, key) in POINTS else 0.0)
                t[key] = value.tolist() if value.ndim else float(value)
    for m in data["material"].values():
        if "checker" in m:
            m["checker"]["size"] *= scale
    return data


@pytest.fixture(scope="module")
def whitted_data():
    return tomllib.loads(tracer.DEFAULT_SCENE.read_text())


def image(data) -> np.ndarray:
    return tracer.render(tracer.parse_scene(data).with_settings(width=160, height=120)).image


@pytest.mark.parametrize("scale, shift", [(1e-3, 0.0), (1e5, 0.0), (1.0, 1e4), (1e-3, 1e4 * 1e-3), (1.0, 1e5)])
def test_the_image_does_not_depend_on_scale_or_position(whitted_data, scale, shift):
    reference = image(whitted_data)
    other = image(moved(whitted_data, scale, shift))
    difference = np.abs(other - reference).max(axis=2)
    # Only pixels whose ray grazes an edge (silhouette, checker or shadow boundary,
    # often seen through the glass ball) may flip: the rounding of the moved numbers
    # decides them. Acne or leaks would change whole regions.
    flipped = difference > 1 / 255
    assert flipped.mean() < 0.002, f"{flipped.sum()} of {flipped.size} pixels differ visibly"
    assert np.quantile(difference, 0.99) < 1e-6


def test_without_the_offset_acne_appears(whitted):
    """The negative control (hard case 5): the same comparison is alive."""
    scene = whitted.with_settings(width=160, height=120)
    good = tracer.render(scene).image
    bad = tracer.render(scene, offset_scale=0.0).image
    differs = np.abs(bad - good).max(axis=2) > 1e-6
    assert differs.mean() > 0.05
