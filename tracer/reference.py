"""The lecture's ray tracer as plain Python, to read beside the slides (11–31).

    I(P) = I_local(P) + kr·I(P_r) + kt·I(P_t)                               (slide 27)
    I_local = ka·Ia·Od + Σₗ Sₗ·Iₗ·[kd·Od·max(N·Lₗ, 0) + ks·Os·max(Rₗ·V, 0)^n]  (slide 25)

:func:`trace` is that recursion as the slides draw it: find the nearest hit, shade
it, send the reflected and transmitted rays, add their colours weighted by kr and kt.
The fast path is the numba kernel (:mod:`tracer.kernel.trace`), which walks the same
tree with an explicit stack and packed arrays; ``tests/test_reference.py`` checks that
both give the same images and ray trees, to 1e-12.

Shared, not rewritten: the shape code (slides 13–14). ``first_hit``, ``crossings``,
``surface`` and ``cannot_rehit`` are the kernel's own, run as Python: numba keeps the
Python function it compiled each of them from (``py_func``), and :func:`kernel_shapes`
calls those, on ``tracer.pack.pack(scene)``, so both paths intersect with the same code
and get the same numbers. Written out here: the pixels and their rays, the recursion,
Phong shading, shadow rays, the reflected and refracted directions, and the
self-intersection rule (docs/model.md, robustness).

It is slow (pure Python, ~2·10⁴ rays/s with shadow rays on one core): for small images
and single pixels. Each tree level is two Python frames; :func:`render` and
:func:`trace_pixel` raise Python's recursion limit for the call to fit ``max_depth``.
"""

from __future__ import annotations

import contextlib
import functools
import math
import sys
from dataclasses import dataclass, field
from types import FunctionType, ModuleType, SimpleNamespace

import numpy as np

from tracer.layout import FP_OFFSET, KIND_NAMES
from tracer.pack import Packed, face_of, pack
from tracer.raytree import Hit, PixelTree, Ray, ShadowRay
from tracer.scene import Material, Scene

Vec = tuple[float, float, float]


# --- the kernel's shape code, run as Python (slides 13–14) ------------------------------

@functools.cache
def kernel_shapes() -> SimpleNamespace:
    """first_hit, crossings, surface, shading_normal, cannot_rehit: the kernel's functions,
    as plain Python.

    Each compiled function is swapped for its ``py_func``, rebuilt on a copy of its
    module's namespace where the compiled helpers it calls are swapped the same way:
    nothing below runs compiled, and nothing is compiled for it.
    """
    from tracer.kernel import dispatch  # noqa: PLC0415 -- the one import of the shape code (numba on first use)

    plain = _as_python(vars(dispatch), {})
    return SimpleNamespace(**{name: plain[name] for name in
                              ("first_hit", "crossings", "surface", "shading_normal", "cannot_rehit")})


def _as_python(namespace: dict, done: dict) -> dict:
    """A copy of a module namespace with every numba function replaced by its py_func."""
    if id(namespace) in done:
        return done[id(namespace)]
    plain = done[id(namespace)] = dict(namespace)
    for name, value in namespace.items():
        f = getattr(value, "py_func", None)
        if isinstance(f, FunctionType):
            plain[name] = FunctionType(f.__code__, _as_python(f.__globals__, done), f.__name__,
                                       f.__defaults__, f.__closure__)
        elif isinstance(value, ModuleType) and value.__name__.startswith("tracer."):
            # a shape module the dispatch calls into (``sphere.hit``): its functions too
            plain[name] = SimpleNamespace(**_as_python(vars(value), done))
    return plain


def nearest_hit(P: Packed, o: Vec, D: Vec, leaving: int) -> tuple[float, int, int] | None:
    """The closest hit (t, object, part) of o + t·D over every object but ``leaving``
    (slide 14: keep the closest hit); ties go to the earlier object. None: a miss."""
    best_t, best_k, best_part = math.inf, -1, -1
    for k in range(len(P.obj_i)):
        if k != leaving:
            t, part = kernel_shapes().first_hit(P, k, o, D, best_t)
            if t < best_t:
                best_t, best_k, best_part = t, k, part
    return (best_t, best_k, best_part) if best_k >= 0 else None


# --- 3-vectors as tuples ----------------------------------------------------------------

def add(a: Vec, b: Vec) -> Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a: Vec, b: Vec) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(a: Vec, s: float) -> Vec:
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm(a: Vec) -> float:
    return math.sqrt(dot(a, a))


def unit(a: Vec) -> Vec:
    return scale(a, 1.0 / norm(a))


def floats(a) -> Vec:
    return (float(a[0]), float(a[1]), float(a[2]))


# --- secondary rays: where they start, which way they go (slides 17–20) -----------------

def offset_size(P: Packed, p: Vec, o: Vec, t: float) -> float:
    """eps = OFFSET·(max|p| + max|o| + t): it scales with the numbers that made p (model §8)."""
    return P.fp[FP_OFFSET] * (max(map(abs, p)) + max(map(abs, o)) + t)


def spawn(p: Vec, n_out: Vec, direction: Vec, eps: float) -> Vec:
    """The origin of every secondary ray: p ± eps·n_out, on the side the ray goes."""
    return add(p, scale(n_out, eps if dot(direction, n_out) > 0.0 else -eps))


def reflect(D: Vec, N: Vec) -> Vec:
    """R = D − 2(D·N)N: the angle of incidence equals the angle of reflection (slide 18)."""
    return unit(sub(D, scale(N, 2.0 * dot(D, N))))


def refract(D: Vec, N: Vec, eta: float) -> tuple[Vec, bool]:
    """Snell's law η_i sin θi = η_t sin θt (slide 19), η = η_i/η_t; (T, tir).

    T = η·D + (η cos θi − cos θt)·N with cos θi = −D·N (slide 20). No T when
    sin²θt = η²(1 − cos²θi) ≥ 1: total internal reflection. η = 1 leaves D as it is.
    """
    if eta == 1.0:
        return D, False
    cos_i = -dot(D, N)
    cos2_t = 1.0 - eta * eta * (1.0 - cos_i * cos_i)
    if cos2_t <= 0.0:
        return D, True
    cos_t = math.sqrt(cos2_t)
    return unit(add(scale(D, eta), scale(N, eta * cos_i - cos_t))), False


# --- local illumination (slides 25–26) --------------------------------------------------

def surface_color(m: Material, p: Vec, n_out: Vec, eps: float) -> Vec:
    """Od: the material colour, or the solid checker's colour2 where ⌊x/s⌋ + ⌊y/s⌋ + ⌊z/s⌋
    is odd, taken at p − eps·n_out (just inside, so a floor on a cell boundary has one colour)."""
    if m.checker is None:
        return floats(m.color)
    q, s = sub(p, scale(n_out, eps)), m.checker.size
    cells = sum(math.floor(x / s) for x in q)
    return floats(m.checker.color2 if cells % 2 else m.color)


def phong_power(x: float, n: float) -> float:
    """(R·V)^n, x ≥ 0; a whole n ≤ 4096 by repeated squaring, as the kernel does."""
    if x == 0.0:
        return 1.0 if n == 0.0 else 0.0
    if n != math.floor(n) or n > 4096.0:
        return x ** n
    result, base, k = 1.0, x, int(n)
    while k > 0:
        if k & 1:
            result *= base
        base *= base
        k >>= 1
    return result


def ambient_term(m: Material, Ia, Od: Vec) -> Vec:
    """ka·Ia·Od: what a point gets with every light blocked (slide 26)."""
    return tuple(m.ka * Ia[c] * Od[c] for c in range(3))


@dataclass
class Context:
    """What every ray of one render needs: the scene, each object's material, the packed
    arrays the shared shape code reads, and the rays traced so far by kind (slide 17)."""

    scene: Scene
    P: Packed
    materials: list[Material]
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(KIND_NAMES, 0))

    @classmethod
    def of(cls, scene: Scene) -> Context:
        return cls(scene, pack(scene), [scene.material_of(obj) for obj in scene.objects])


def shadow_transmittance(ctx: Context, o: Vec, L: Vec, t_light: float, leaving: int):
    """Sₗ = Π kt over every surface the shadow ray crosses before the light (slides 17, 26):
    1 when lit, 0 behind anything opaque; not refracted. Returns (Sₗ, first crossed, its t)."""
    S, blocker, t_block = 1.0, -1, math.inf
    for k in range(len(ctx.materials)):
        if k == leaving:
            continue
        count, first = kernel_shapes().crossings(ctx.P, k, o, L, t_light)
        if count > 0:
            S *= ctx.materials[k].kt ** count              # kt once per crossing
            if first < t_block:
                blocker, t_block = k, float(first)
    return S, blocker, t_block


def local_illumination(ctx: Context, k: int, p: Vec, N: Vec, Ng: Vec, V: Vec, n_out: Vec, eps: float,
                       Od: Vec) -> tuple[Vec, list[ShadowRay]]:
    """I_local = ka·Ia·Od + Σₗ Sₗ·Iₗ·[kd·Od·max(N·Lₗ, 0) + ks·Os·max(Rₗ·V, 0)^n]  (slide 25).

    Rₗ = 2(N·Lₗ)N − Lₗ; no distance attenuation. A light behind the surface (N·Lₗ ≤ 0, or
    Ng·Lₗ ≤ 0 for the geometric normal Ng, which a smooth mesh's N can differ from) or at
    p itself adds nothing and gets no shadow ray. Returns I_local and the shadow rays.
    """
    m = ctx.materials[k]
    Os = floats(m.specular_color)
    I = ambient_term(m, ctx.scene.render.ambient, Od)
    shadows = []
    for light_index, light in enumerate(ctx.scene.lights):
        to_light = sub(floats(light.position), p)
        distance = norm(to_light)
        if distance == 0.0:
            continue
        L = scale(to_light, 1.0 / distance)
        n_dot_l = dot(N, L)
        if n_dot_l <= 0.0 or dot(Ng, L) <= 0.0:
            continue
        # The shadow ray runs from p (offset) to the light: t_light = |Lₗ − p|, slide 17.
        ctx.counts["shadow"] += 1
        leaving = kernel_shapes().cannot_rehit(ctx.P, k, L, n_out)
        S, blocker, t_block = shadow_transmittance(ctx, spawn(p, n_out, L, eps), L, distance, leaving)
        R = sub(scale(N, 2.0 * n_dot_l), L)                 # Rₗ = 2(N·Lₗ)N − Lₗ  (slide 25)
        r_dot_v = max(dot(R, V), 0.0)
        spec = m.ks * phong_power(r_dot_v, m.shininess) if m.ks > 0.0 else 0.0
        Il = floats(light.intensity)
        diffuse = tuple(m.kd * Od[c] * n_dot_l for c in range(3))      # kd·Od·(N·Lₗ)
        specular = tuple(spec * Os[c] for c in range(3))                # ks·Os·(Rₗ·V)^n
        I = tuple(I[c] + S * Il[c] * (diffuse[c] + specular[c]) for c in range(3))
        blocked = S < 1.0 and blocker >= 0
        shadows.append(ShadowRay(
            light=light_index, direction=list(L), transmittance=S,
            blocked_by=blocker if blocked else None, blocked_t=t_block if blocked else None,
            distance=distance, n_dot_l=n_dot_l, r_dot_v=r_dot_v,
            diffuse=list(diffuse), specular=list(specular)))
    return I, shadows


# --- the recursion (slides 15–27) -------------------------------------------------------

def k_of(kind: str, tir: bool, kr: float, kt: float) -> float:
    """The k that weighs a child ray (slide 27): kt for the transmitted ray, kr for the
    reflected one, kr + kt when the reflection is total (TIR: there is no transmitted ray)."""
    if kind == "transmitted":
        return kt
    return kr + kt if tir else kr


def combine(local, kr: float, kt: float, children) -> np.ndarray:
    """I = I_local + kr·I_r + kt·I_t  (slide 27), over the child rays that were traced."""
    I = np.array(local, dtype=np.float64)
    for child in children:
        I = I + k_of(child.kind, child.tir, kr, kt) * np.array(child.color)
    return I


def ray_color(ray: Ray, background) -> list[float]:
    """I of a ray of the tree: the background if it leaves the scene (slide 24), else
    :func:`combine` of its local term and its children's colours."""
    if ray.hit is None:
        return [float(x) for x in background]
    return [float(x) for x in combine(ray.local, ray.hit.kr, ray.hit.kt, ray.children)]


def stop_reason(ctx: Context, depth: int, weight: float) -> str | None:
    """Why a child ray of this depth and weight is not traced (slide 24), or None."""
    if depth > ctx.scene.render.max_depth:
        return "depth"
    if weight < ctx.scene.render.min_contribution:
        return "contribution"
    return None


def trace(ctx: Context, ray: Ray, leaving: int = -1) -> list[float]:
    """I of ``ray`` (slides 15–27), filling in its node of the ray tree.

    ``ray`` comes with its kind, depth, weight w, origin, unit direction D and tir;
    ``leaving`` is the object it starts on if it cannot meet that one again, else −1.
    """
    ctx.counts[ray.kind] += 1
    o, D = floats(ray.origin), floats(ray.direction)
    found = nearest_hit(ctx.P, o, D, leaving)                       # slides 13–14
    if found is None:                                               # slide 24: it leaves the scene
        ray.stop = "miss"
        ray.color = ray_color(ray, ctx.scene.render.background)
        return ray.color
    t, k, part = found
    p, n_out = (floats(v) for v in kernel_shapes().surface(ctx.P, k, part, o, D, t))
    entering = dot(D, n_out) < 0.0
    Ng = n_out if entering else scale(n_out, -1.0)                  # the normal facing the ray
    N = floats(kernel_shapes().shading_normal(ctx.P, k, part, o, D, t, Ng))   # Ng, but on a smooth mesh
    V = scale(D, -1.0)                                              # towards the ray's origin
    eps = offset_size(ctx.P, p, o, t)                               # model §8
    m, obj = ctx.materials[k], ctx.scene.objects[k]
    Od = surface_color(m, p, n_out, eps)
    I_local, ray.shadow = local_illumination(ctx, k, p, N, Ng, V, n_out, eps, Od)   # slides 25–26
    ray.local = list(I_local)
    ray.hit = Hit(t=float(t), point=list(p), normal=list(N), object=k, object_name=obj.label(k),
                  entering=entering, material=obj.material, surface_color=list(Od),
                  ambient=list(ambient_term(m, ctx.scene.render.ambient, Od)), kr=float(m.kr), kt=float(m.kt),
                  triangle=face_of(ctx.P, k, part))

    # The secondary rays (slides 17–20): T by Snell's law, unless the reflection is total.
    T, tir = None, False
    if m.kt > 0.0:
        eta = 1.0 / m.ior if entering else m.ior                    # η = η_i/η_t: into the solid, or out
        T, tir = refract(D, N, eta)
        if not tir and dot(T, Ng) >= 0.0:                           # a smooth N bent T out of the solid
            T, tir = refract(D, Ng, eta)
    children = []
    if k_of("reflected", tir, m.kr, m.kt) > 0.0:
        R = reflect(D, N)
        if dot(R, Ng) <= 0.0:                                       # ... or R into the surface
            R = reflect(D, Ng)
        children.append(("reflected", R, tir))
    if T is not None and not tir:
        children.append(("transmitted", T, False))
    # When to stop (slide 24): a child is traced only within max_depth and min_contribution.
    reasons = {}
    for kind, direction, child_tir in children:
        weight = ray.weight * k_of(kind, child_tir, m.kr, m.kt)
        reasons[kind] = stop_reason(ctx, ray.depth + 1, weight)
        if reasons[kind] is None:
            _trace_child(ctx, ray, kind, direction, weight, child_tir, k, p, n_out, eps)
    ray.stop = reasons.get("transmitted") or reasons.get("reflected")
    ray.color = ray_color(ray, ctx.scene.render.background)        # I = I_local + kr·I_r + kt·I_t
    return ray.color


def _trace_child(ctx: Context, parent: Ray, kind: str, direction: Vec, weight: float, tir: bool,
                 k: int, p: Vec, n_out: Vec, eps: float) -> None:
    """Trace a reflected or transmitted ray leaving object k at p (its origin by :func:`spawn`)."""
    child = Ray(kind=kind, depth=parent.depth + 1, weight=weight,
                origin=list(spawn(p, n_out, direction, eps)), direction=list(direction),
                hit=None, local=[0.0, 0.0, 0.0], shadow=[], children=[], tir=tir, stop=None,
                sample=parent.sample)
    parent.children.append(child)
    trace(ctx, child, leaving=kernel_shapes().cannot_rehit(ctx.P, k, direction, n_out))


# --- pixels and their rays (slides 11–12, 30–31) ----------------------------------------

_MASK = (1 << 64) - 1


def uniform(seed: int, i: int, j: int, m: int, dim: int) -> float:
    """A reproducible uniform number in [0, 1) for (seed, pixel, sample, dimension):
    splitmix64 in Python integers held to 64 bits, the kernel's numbers exactly."""
    x = seed & _MASK
    for value in (i, j, m, dim):
        x ^= value & _MASK
        x = (x + 0x9E3779B97F4A7C15) & _MASK
        x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
        x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _MASK
        x ^= x >> 31
    return float(x >> 11) * (1.0 / 9007199254740992.0)


def primary_ray(scene: Scene, i: int, j: int, m: int) -> tuple[Vec, Vec]:
    """Sample m of pixel (i, j): origin the eye, direction dir = ((u, v, 0) − e)M, unit.

    (u, v) is (u_i, v_j) = (wl + iΔu, wt − jΔv) for one sample (slides 11–12); for
    s = k² samples, the centre (grid) or a seeded random point (jitter) of sub-cell m of
    the k×k grid over [u_i ± Δu/2] × [v_j ± Δv/2] (slide 31).
    """
    cam, r = scene.camera, scene.render
    du, dv = cam.pixel_step(scene.image.width, scene.image.height)
    wl, _, _, wt = (float(x) for x in cam.window)
    u = wl + i * du                                   # u_i = wl + iΔu  (slide 11)
    v = wt - j * dv                                   # v_j = wt − jΔv
    k = math.isqrt(r.samples_per_pixel)
    if k > 1:                                         # supersampling (slide 31)
        a, b = m % k, m // k
        su, sv = 0.5, 0.5
        if r.sampler == "jitter":
            su, sv = uniform(r.seed, i, j, m, 0), uniform(r.seed, i, j, m, 1)
        u += ((a + su) / k - 0.5) * du
        v -= ((b + sv) / k - 0.5) * dv
    eu, ev, en = floats(cam.eye)
    # dir = ((u, v, 0) − e)M = (u − eu)·u + (v − ev)·v − en·n, M's rows u, v, n  (slide 12)
    d = add(add(scale(floats(cam.u), u - eu), scale(floats(cam.v), v - ev)), scale(floats(cam.n), -en))
    return floats(cam.eye_world), unit(d)


def _pixel(ctx: Context, i: int, j: int) -> PixelTree:
    """Every sample's tree of pixel (i, j); the colour is their plain average (slide 31)."""
    ctx.counts = dict.fromkeys(KIND_NAMES, 0)
    spp = ctx.scene.render.samples_per_pixel
    total, roots = (0.0, 0.0, 0.0), []
    for m in range(spp):
        o, D = primary_ray(ctx.scene, i, j, m)
        root = Ray(kind="primary", depth=0, weight=1.0, origin=list(o), direction=list(D), hit=None,
                   local=[0.0, 0.0, 0.0], shadow=[], children=[], tir=False, stop=None, sample=m)
        total = add(total, trace(ctx, root))
        roots.append(root)
    return PixelTree(pixel=(i, j), color=[c / spp for c in total], samples=roots, rays=dict(ctx.counts))


@contextlib.contextmanager
def _room_for(max_depth: int):
    """Python's recursion limit raised by two frames per tree level, for the call only."""
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(old + 2 * max_depth + 100)
    try:
        yield
    finally:
        sys.setrecursionlimit(old)


def trace_pixel(scene: Scene, i: int, j: int) -> PixelTree:
    """The ray tree of pixel (i, j) — column i, row j from the top — by :func:`trace`."""
    width, height = scene.image.width, scene.image.height
    if not (0 <= i < width and 0 <= j < height):
        raise ValueError(f"pixel ({i}, {j}) is outside the {width}x{height} image "
                         f"(columns 0..{width - 1}, rows 0..{height - 1})")
    with _room_for(scene.render.max_depth):
        return _pixel(Context.of(scene), i, j)


def render(scene: Scene) -> np.ndarray:
    """The image, (height, width, 3) linear float64: each pixel's :func:`trace_pixel` colour."""
    ctx = Context.of(scene)
    image = np.zeros((scene.image.height, scene.image.width, 3))
    with _room_for(scene.render.max_depth):
        for j in range(scene.image.height):
            for i in range(scene.image.width):
                image[j, i] = _pixel(ctx, i, j).color
    return image
