"""The limits a scene and a run must keep, each with its reason (docs/scene-format.md, Limits).

Within them every number the tracer computes stays finite in float64, every array it
allocates fits in memory, and every run ends. They are far above any classroom scene:
lessons use up to 640×480 pixels, 64 samples and max_depth ~20; the two-mirror hard
case inspects one pixel at max_depth in the thousands. Nothing here imports numba.
"""

from __future__ import annotations

import math
import os
import stat

import numpy as np

#: TOML integers are 64-bit (and the kernel stores its integers as int64).
INT64_MIN, INT64_MAX = -(2**63), 2**63 - 1

#: Image sides and pixel count: a render holds about 100 bytes per pixel (the sums,
#: the pixel list, the image), 1.7 GB at 4096 × 4096; a side may be longer (a panorama).
MAX_SIDE = 16_384
MAX_PIXELS = 4096 * 4096
#: A 64 × 64 grid per pixel: past that the sub-cells are finer than anything visible.
MAX_SAMPLES = 64 * 64
#: The recorded tree keeps at most 20 000 rays (tracing.MAX_RECORDED_RAYS): a deeper path
#: could be neither inspected nor shown; each level also costs the renderer stack memory.
MAX_DEPTH = 20_000

#: Every number but a direction: products of three such numbers (the triangle test, a
#: quadratic under a transform) stay far inside float64's 1e308, and at 1e15 float64 still
#: resolves a unit object to 1/8. Directions (vpn, up, normals, axes) may be any finite
#: size: they are normalised, by the largest component first.
MAX_MAGNITUDE = 1e15
#: The least radius, ior, checker size and eye distance −en: their squares and inverses
#: stay normal float64 numbers (a scene cannot span more than ~30 orders anyway).
MIN_POSITIVE = 1e-15
#: A transform's largest stretch over its smallest (its condition number, σmax/σmin):
#: float64's 16 digits leave 4 in its inverse at 1e12 (scale [1e-5, 1e5, 1] has 1e10).
MAX_CONDITION = 1e12
#: A pixel may not be able to grow past 1e300: float64 ends at 1.8e308.
MAX_VALUE_LOG10 = 300.0

#: Arrays and tables inside one another: a scene needs 6 (a transform matrix's rows in an
#: object in the object array); deeper is no scene, and would exhaust Python's recursion.
MAX_NESTING = 32
#: tomllib reads about 4 MB/s: 16 MiB (an inline mesh of ~350 000 triangles) takes seconds.
MAX_SCENE_BYTES = 16 * 2**20
#: A mesh file: 256 MiB is a binary STL of ~5 million triangles.
MAX_MESH_BYTES = 256 * 2**20

#: The work estimate counts ray-object tests; 1e8 a second is what two cores manage (the
#: Whitted scene at 640×480×16: 3.4e7 rays × 3 objects in 0.95 s).
TESTS_PER_SECOND = 1e8
#: Warn past 3 minutes of estimated work, refuse past 24 hours unless --force.
WARN_SECONDS = 180.0
MAX_SECONDS = 24 * 3600.0

DOCS = "see Limits in docs/scene-format.md"


def e(x: float) -> str:
    """1e+15 written as 1e15, as the docs write the limits."""
    return f"{x:.0e}".replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


def unit(v) -> np.ndarray:
    """v/|v|, first scaled by the power of two 2^−k that brings max|vᵢ| into [0.5, 1).

    The scaling is exact, so an ordinary vector gives the very bits of v/|v|, and a
    vector of 1e308 (or of 5e-324) no longer overflows (underflows) in |v|. The zero
    vector gives zeros.
    """
    v = np.asarray(v, dtype=np.float64)
    big = float(np.abs(v).max())
    if not big > 0.0:
        return np.zeros_like(v)
    w = np.ldexp(v, -math.frexp(big)[1])
    return w / np.linalg.norm(w)


def file_problem(path, max_bytes: int) -> str | None:
    """Why ``path`` cannot be read as a file of at most ``max_bytes``, or None.

    Only stat is used: a FIFO or a device (/dev/zero) is refused without being opened.
    """
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return "no such file"
    except OSError as error:
        return f"cannot be read: {error.strerror}"
    if not stat.S_ISREG(st.st_mode):
        kind = ("a folder" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a file")
        return f"is {kind}, not a regular file"
    if st.st_size > max_bytes:
        return f"is {st.st_size / 2**20:.1f} MiB, above the limit of {max_bytes // 2**20} MiB ({DOCS})"
    return None


def read_bounded(path, max_bytes: int) -> bytes:
    """The bytes of a file, read with a bound: ValueError past ``max_bytes`` (a file may grow
    after :func:`file_problem` looked at it)."""
    with open(path, "rb") as f:
        data = f.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise ValueError(f"is above the limit of {max_bytes // 2**20} MiB ({DOCS})")
    return data


def _plain_table(rows: list) -> bool:
    """Whether ``rows`` is a list of lists of plain values (numbers, booleans, strings) with
    every integer in int64: checked at once, as a mesh's vertex and face lists are large."""
    if {type(row) for row in rows} != {list}:
        return False
    kinds = {type(x) for row in rows for x in row}
    if not kinds <= {int, float, bool, str}:
        return False
    if int in kinds:
        ints = [x for row in rows for x in row if type(x) is int]
        return INT64_MIN <= min(ints) and max(ints) <= INT64_MAX
    return True


def structure_problem(data) -> tuple[tuple, str] | None:
    """(where, why) for nesting deeper than MAX_NESTING or an integer outside int64, or None.

    Walks without recursion, so a document nested 1000 deep is measured, not followed.
    """
    stack = [(data, ())]
    while stack:
        node, path = stack.pop()
        if len(path) >= MAX_NESTING:
            return path, (f"nests arrays or tables more than {MAX_NESTING} deep "
                          f"(a scene needs 6; {DOCS})")
        if isinstance(node, list) and len(path) + 1 < MAX_NESTING and _plain_table(node):
            continue                            # a mesh's rows of numbers, all in range: nothing to find
        for key, value in (node.items() if isinstance(node, dict) else enumerate(node)):
            if isinstance(value, (dict, list)):
                stack.append((value, (*path, key)))
            elif isinstance(value, int) and not isinstance(value, bool) and not INT64_MIN <= value <= INT64_MAX:
                text = str(value) if value.bit_length() < 1000 else f"of about {int(value.bit_length() * 0.30103)} digits"
                return (*path, key), (f"integer {text} is outside the 64-bit range "
                                      f"{INT64_MIN}..{INT64_MAX} that TOML and the tracer allow")
    return None


# ---- what a scene can cost, and how large its light can grow ----------------------------


def _used_materials(scene) -> list:
    return [(obj.material, scene.material_of(obj)) for obj in scene.objects]


def tree_nodes(scene) -> float:
    """An upper bound on the rays of one primary ray's tree, shadow rays not counted.

    At depth d there are at most b^d rays (b = 2 where some material has both kr and kt,
    1 where it has either, 0 where none does); their weights add up to at most G^d,
    G = max(kr + kt) (a TIR ray carries kr + kt), so with min_contribution c > 0 at most
    ⌊G^d / c⌋ of them reach c and are traced (slide 24). Infinite if it passes 1e300.
    """
    materials = [m for _, m in _used_materials(scene)]
    b = 2 if any(m.kr > 0 and m.kt > 0 for m in materials) else 1 if any(
        m.kr > 0 or m.kt > 0 for m in materials) else 0
    if b == 0:
        return 1.0
    log_g = math.log10(max(m.kr + m.kt for m in materials))
    c = scene.render.min_contribution
    total = 1.0                                      # the primary ray
    for d in range(1, scene.render.max_depth + 1):
        log_count = d * math.log10(b)
        if c > 0:
            log_count = min(log_count, d * log_g - math.log10(c))
        if log_count > MAX_VALUE_LOG10:
            return math.inf
        count = math.floor(10.0 ** log_count * (1 + 1e-12))
        if count == 0 and log_g <= 0:
            break
        total += count
    return total


def tests_per_ray(scene) -> int:
    """Ray-object tests per ray: every object, and each triangle of a mesh (no BVH)."""
    return len(scene.objects) + sum(len(obj.shape.faces) for obj in scene.objects if obj.kind == "mesh")


def work(scene, pixels: int) -> tuple[float, float]:
    """(ray-object tests, seconds at TESTS_PER_SECOND): an upper bound, pixels × samples ×
    tree rays (each with a shadow ray per light) × tests per ray."""
    rays = pixels * scene.render.samples_per_pixel * tree_nodes(scene) * (1 + len(scene.lights))
    tests = rays * max(1, tests_per_ray(scene))
    return tests, tests / TESTS_PER_SECOND


def duration(seconds: float) -> str:
    if not math.isfinite(seconds) or seconds > 1e9 * 86400:
        return "longer than the age of the universe"
    for unit_seconds, name in ((86400 * 365, "years"), (86400, "days"), (3600, "hours"), (60, "minutes")):
        if seconds >= 2 * unit_seconds:
            return f"{seconds / unit_seconds:,.0f} {name}"
    return f"{seconds:.0f} seconds"


def _count(x: float) -> str:
    return f"{x:,.0f}" if x < 1e6 else f"{x:.3g}"


def work_problem(scene, pixels: int, what: str = "render") -> tuple[str | None, str | None]:
    """(warning, refusal) for the work of tracing ``pixels`` pixels of ``scene``."""
    tests, seconds = work(scene, pixels)
    if seconds <= WARN_SECONDS:
        return None, None
    r = scene.render
    how = (f"an upper bound: {pixels:,} pixel(s) × {r.samples_per_pixel} sample(s) × up to "
           f"{_count(tree_nodes(scene))} rays per tree to max_depth {r.max_depth}, each with "
           f"{len(scene.lights)} shadow ray(s), × {_count(max(1, tests_per_ray(scene)))} object tests, "
           f"at {e(TESTS_PER_SECOND)} tests/s")
    if seconds <= MAX_SECONDS:
        return f"this {what} may take up to {duration(seconds)} ({how})", None
    return None, (f"this {what} could take up to {duration(seconds)} ({how}), past the limit of "
                  f"{MAX_SECONDS / 3600:.0f} hours: lower {'the image size, ' if pixels > 1 else ''}"
                  f"samples_per_pixel or max_depth, raise min_contribution, or pass --force to run it anyway")


def _crossings(obj) -> int:
    """How many times a shadow ray can cross the object's surface."""
    if obj.kind == "mesh":
        return len(obj.shape.faces)
    return 1 if obj.kind in ("plane", "triangle") else 2


def _log10(x: float) -> float:
    return math.log10(x) if x > 0 else -math.inf


def growth_problem(scene) -> str | None:
    """Why a pixel of ``scene`` could pass 1e300 (and float64 overflow to inf), or None.

    A pixel sums over its samples and the rays of each tree w·I_local (or w·background);
    the weights w at depth d add up to at most G^d (G = max(kr + kt)), and I_local is at
    most ka·Ia·Od + Σₗ Sₗ·Iₗ·(kd·Od + ks·Os), where Sₗ, a product of kt over the
    surfaces crossed, passes 1 only through a kt > 1.
    """
    used = _used_materials(scene)
    r = scene.render
    if not used:
        return None
    light = max((max(l.intensity) for l in scene.lights), default=0.0)
    log_s, kt_name, kt = 0.0, None, 1.0
    for (name, m), obj in zip(used, scene.objects):
        if m.kt > 1:
            log_s += _crossings(obj) * math.log10(m.kt)
            if m.kt > kt:
                kt_name, kt = name, m.kt
    local = 0.0
    for _, m in used:
        od = max(max(m.color), max(m.checker.color2) if m.checker else 0.0)
        local = max(local, m.ka * max(r.ambient) * od + len(scene.lights) * light
                    * (m.kd * od + m.ks * max(m.specular_color)))
    log_value = max(_log10(local) + log_s, _log10(max(r.background)))
    name, g = max(((n, m.kr + m.kt) for n, m in used), key=lambda x: x[1])
    log_weights = math.log10(r.max_depth + 1) + r.max_depth * max(0.0, math.log10(g) if g > 0 else 0.0)
    total = math.log10(r.samples_per_pixel) + log_weights + log_value
    if total <= MAX_VALUE_LOG10:
        return None
    if log_weights >= log_s:
        depth = max(0, math.floor((MAX_VALUE_LOG10 - total + r.max_depth * math.log10(g)) / math.log10(g)))
        return (f"material '{name}': kr + kt = {g:g} > 1 compounds over max_depth = {r.max_depth} to a ray "
                f"weight of 1e{r.max_depth * math.log10(g):.0f}, so a pixel could reach 1e{total:.0f}, past "
                f"float64's 1e308: keep kr + kt <= 1, or max_depth <= {depth} ({DOCS})")
    return (f"material '{kt_name}': kt = {kt:g} > 1 compounds over the surfaces a shadow ray can cross "
            f"to a transmittance of 1e{log_s:.0f}, so a pixel could reach 1e{total:.0f}, past float64's "
            f"1e308: keep kt <= 1 ({DOCS})")
