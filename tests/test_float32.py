"""The float32 build of the kernel (tracer.float32): float32 throughout, the model's image
within float32's rounding, and the model's float64 kernel left as it was."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import tracer
from tracer import layout as L
from tracer.compile_apart import COMPILE_HERE
from tracer.pack import pack

from benchmarks.errors import image_error

_CHECK = """
import json, numba, tracer, tracer.float32 as single
from tracer.float32.kernel import trace
from tracer.kernel import vec
tracer.render(tracer.load_scene().with_settings(width=4, height=3), precision="float32")
control = numba.njit(vec.dot.py_func)
control((1.0, 2.0, 3.0), (4.0, 5.0, 6.0))
print(json.dumps({"single": single.double_operations(trace.render_runs),
                  "control": single.double_operations(control)}))
"""


@pytest.mark.slow
def test_the_float32_kernel_does_no_float64_arithmetic(tmp_path):
    """Compiled afresh (numba shows no code it loaded from its cache), the whole image
    kernel, every shape included, holds no double add, multiply, divide, compare or
    square root; a float64 dot product, compiled beside it, shows the count can fail."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), COMPILE_HERE: "1"}   # the IR is this process's
    done = subprocess.run([sys.executable, "-c", _CHECK], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    counts = json.loads(done.stdout.strip().splitlines()[-1])
    assert counts["single"] == {}
    assert counts["control"].get("fmul") == 3 and counts["control"].get("fadd") == 2


def test_a_float32_image_is_the_float64_one_within_float32_rounding():
    scene = tracer.load_scene().with_settings(width=96, height=72)
    double, single = tracer.render(scene), tracer.render(scene, precision="float32")
    assert single.image.dtype == np.float64 and single.image.shape == double.image.shape
    error = image_error(single.image, double.image, scene.render.gamma)
    assert error["share_off"] < 0.005 and error["rmse"] < 0.01, error
    assert abs(single.rays.total - double.rays.total) <= 0.001 * double.rays.total
    assert not np.array_equal(single.image, double.image)      # it is another computation


def test_float32_fails_far_from_the_origin_where_float64_holds():
    """Hard case 3 in float32: 10,000 units out, float32 resolves 0.001 and the offset
    (1e-5 of the magnitudes) is a third of a unit: the picture falls apart."""
    from benchmarks.precision import ball_on_floor

    near, far = ball_on_floor(), ball_on_floor(shift=1e4)
    off = {name: image_error(tracer.render(s, precision="float32").image, tracer.render(s).image)["share_off"]
           for name, s in (("near", near), ("far", far))}
    assert off["near"] < 0.01 and off["far"] > 0.1, off
    np.testing.assert_allclose(tracer.render(far).image, tracer.render(near).image, atol=1e-6)


def test_packing_follows_the_precision():
    scene = tracer.load_scene(tracer.loader.ASSETS / "scenes" / "knot.toml")
    single, double = pack(scene, precision="float32"), pack(scene)
    for a, b in zip(single, double):
        assert a.dtype == (np.float32 if b.dtype == np.float64 else b.dtype)
    assert single.fp[L.FP_OFFSET] == np.float32(L.OFFSET_SCALE_SINGLE) and double.fp[L.FP_OFFSET] == L.OFFSET_SCALE
    assert pack(scene, 0.0, "float32").fp[L.FP_OFFSET] == 0.0
    with pytest.raises(ValueError, match="precision must be one of float64, float32, got 'half'"):
        pack(scene, precision="half")


def test_the_float32_source_is_the_kernel_rewritten_and_written_once(tmp_path):
    import tracer.float32 as single

    for relative, text in single._sources().items():
        assert (single.FOLDER / relative).read_text() == text
    sphere = (single.FOLDER / "shapes" / "sphere.py").read_text()
    assert "from tracer.float32.kernel.roots import" in sphere and "_REAL(0.0) < t < t_max" in sphere
    assert "REAL = _numpy.float32" in (single.FOLDER / "kernel" / "vec.py").read_text()
    single._write(tmp_path, {"a/b.py": "x = 1\n"})
    stamp = (tmp_path / "a" / "b.py").stat().st_mtime_ns
    single._write(tmp_path, {"a/b.py": "x = 1\n"})
    assert (tmp_path / "a" / "b.py").stat().st_mtime_ns == stamp


def test_the_far_away_example_is_whitted_in_float64_and_falls_apart_in_float32():
    folder = tracer.loader.ASSETS / "scenes"
    whitted = tracer.load_scene(folder / "whitted.toml").with_settings(width=80, height=60)
    far = tracer.load_scene(folder / "far-away.toml").with_settings(width=80, height=60)
    reference = tracer.render(whitted).image
    assert image_error(tracer.render(far).image, reference)["max_abs"] < 1e-3
    assert image_error(tracer.render(far, precision="float32").image, reference)["share_off"] > 0.2
