"""Shared helpers: scenes written inline as the dicts a TOML file parses to."""

import copy

import numpy as np
import pytest

import tracer


def make_scene(data: dict, name: str = "test.toml") -> tracer.Scene:
    return tracer.parse_scene(copy.deepcopy(data), name)


def pixel_color(scene: tracer.Scene, i: int, j: int) -> np.ndarray:
    return np.array(tracer.trace_pixel(scene, i, j).color)


@pytest.fixture(scope="session")
def whitted():
    return tracer.load_scene()


#: A camera at the origin looking along +z with an odd pixel count, so pixel
#: (1, 1) of a 3x3 image goes exactly through the window centre.
AXIS_CAMERA = {
    "camera": {"vrp": [0, 0, 0], "vpn": [0, 0, 1], "up": [0, 1, 0],
               "window": [-1, 1, -1, 1], "eye": [0, 0, -2]},
    "image": {"width": 3, "height": 3},
}
