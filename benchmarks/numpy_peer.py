"""A plain-numpy wavefront Whitted tracer: the benchmark peer of the numba kernel.

It follows docs/model.md the way a competent person would write it
in numpy: every primary ray of the image at once as (N, 3) arrays, each object
intersected with vectorised formulas, then one wave of rays per depth.
Where the model leaves a choice (stable sphere quadratic, Woop's watertight triangles,
the self-intersection offset, the checker point nudged inside) it makes the kernel's,
so the images agree to rounding: a second, independent check of the kernel.

    image, rays = render(scene)     # (H, W, 3) float64, {"primary": ..., ...}

It reads the :class:`tracer.scene.Scene` dataclasses directly (not
:mod:`tracer.pack`) and never imports numba. It is not on the app's path.
Left out: the "jitter" sampler (NotImplementedError) and the kernel's mesh
bounding-box cull (an acceleration only).
"""

import math
from dataclasses import dataclass

import numpy as np

from tracer.layout import OFFSET_SCALE
from tracer.scene import Material, Scene
from tracer.shapes.box import Box
from tracer.shapes.plane import Plane
from tracer.shapes.sphere import Sphere
from tracer.shapes.triangle import Triangle

INF = np.inf


# --- vectors: rows of (N, 3) arrays; a (3,) vector broadcasts ------------------------------

def dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def unit(a):
    return a * (1.0 / np.sqrt(dot(a, a)))[:, None]


def linear(m, d):
    """The 3×3 part of m times each direction d (no translation)."""
    return np.stack([d[:, 0] * m[r, 0] + d[:, 1] * m[r, 1] + d[:, 2] * m[r, 2] for r in range(3)], axis=1)


def affine(m, p):
    """m (3×4) · [p, 1] for each row p."""
    return linear(m, p) + m[:, 3]


def col(x):
    """x as a column, to scale the rows of an (N, 3) array."""
    return np.asarray(x)[:, None]


# --- the scene, as the peer needs it --------------------------------------------------------

@dataclass
class Obj:
    """One object: its shape, transform matrices (None when untransformed), triangles, material."""

    shape: object
    material: Material
    fwd: np.ndarray | None = None   # (3, 4) object → world
    inv: np.ndarray | None = None   # (3, 4) world → object: the ray's "equivalent transformation"
    nrm: np.ndarray | None = None   # (3, 3) (M⁻¹)ᵀ: normals object → world
    tris: np.ndarray | None = None  # (F, 3, 3) object-space corners


def objects_of(scene: Scene) -> list[Obj]:
    objs = []
    for obj in scene.objects:
        o = Obj(obj.shape, scene.material_of(obj))
        if obj.transform is not None:
            forward, inverse = obj.transform.array, np.linalg.inv(obj.transform.array)
            o.fwd, o.inv, o.nrm = forward[:3], inverse[:3], inverse[:3, :3].T
        if isinstance(obj.shape, Triangle):
            o.tris = np.array(obj.shape.vertices, dtype=np.float64).reshape(1, 3, 3)
        elif not isinstance(obj.shape, (Sphere, Plane, Box)):
            o.tris = np.asarray(obj.shape.vertices, np.float64)[np.asarray(obj.shape.faces)]
        objs.append(o)
    return objs


# --- shapes (slides 13–14), in object space -------------------------------------------------

def sphere_roots(c, r, o, d):
    """Both roots of |o + t·d − c|² = r², stable (Ray Tracing Gems ch. 7):
    disc = a(r² − |f − (b'/a)d|²), q = −(b' + sign(b')√disc), t = (f·f − r²)/q and q/a."""
    f = o - c
    a, b = dot(d, d), dot(f, d)
    l = f - col(b / a) * d
    disc = a * (r * r - dot(l, l))
    with np.errstate(invalid="ignore", divide="ignore"):
        q = -(b + np.copysign(np.sqrt(disc), b))
        t0, t1 = (dot(f, f) - r * r) / q, q / a
    miss = (disc < 0.0) | (q == 0.0)
    lo, hi = np.where(t0 <= t1, t0, t1), np.where(t0 <= t1, t1, t0)
    return np.where(miss, INF, lo), np.where(miss, INF, hi)


def plane_root(q, n, o, d):
    """t = n·(q − o) · (1/(n·d)), as the kernel and the slab test compute it; parallel rays miss."""
    denom = dot(n, d)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = dot(n, q - o) * (1.0 / denom)
    return np.where(denom == 0.0, INF, t)


def box_slabs(lo, hi, o, d):
    """Kay–Kajiya slabs: (t_near, t_far, face_near, face_far), face = 2·axis + (1 at max).
    An axis with d = 0 is skipped (or misses if o is outside that slab); ties keep the lower axis."""
    t_near, t_far = np.full(len(o), -INF), np.full(len(o), INF)
    f_near, f_far, miss = np.full(len(o), -1), np.full(len(o), -1), np.zeros(len(o), bool)
    for axis in range(3):
        da, oa = d[:, axis], o[:, axis]
        flat = da == 0.0
        miss |= flat & ((oa < lo[axis]) | (oa > hi[axis]))
        with np.errstate(invalid="ignore", divide="ignore"):
            inv = 1.0 / da
            t_lo, t_hi = (lo[axis] - oa) * inv, (hi[axis] - oa) * inv
        swap = t_lo > t_hi
        t_lo, t_hi = np.where(swap, t_hi, t_lo), np.where(swap, t_lo, t_hi)
        face_lo, face_hi = np.where(swap, 2 * axis + 1, 2 * axis), np.where(swap, 2 * axis, 2 * axis + 1)
        closer = ~flat & (t_lo > t_near)
        t_near, f_near = np.where(closer, t_lo, t_near), np.where(closer, face_lo, f_near)
        closer = ~flat & (t_hi < t_far)
        t_far, f_far = np.where(closer, t_hi, t_far), np.where(closer, face_hi, f_far)
    miss |= (t_near > t_far) | (f_near < 0)
    return (np.where(miss, INF, t_near), np.where(miss, INF, t_far),
            np.where(miss, -1, f_near), np.where(miss, -1, f_far))


def shear(d):
    """Woop's per-ray axes: kz the largest |d| component, kx, ky the others (swapped if d_kz < 0)."""
    kz = np.argmax(np.abs(d), axis=1)
    kx, ky = (kz + 1) % 3, (kz + 2) % 3
    rows = np.arange(len(d))
    dz = d[rows, kz]
    kx, ky = np.where(dz < 0.0, ky, kx), np.where(dz < 0.0, kx, ky)
    return rows, kx, ky, kz, d[rows, kx] / dz, d[rows, ky] / dz, 1.0 / dz


def triangle_hit(a, b, c, o, sh):
    """Watertight ray–triangle test (Woop, Benthin & Wald 2013): edge functions U, V, W of
    the sheared corners; hit if all have one sign; t = (U·az + V·bz + W·cz)·sz / (U + V + W)."""
    rows, kx, ky, kz, sx, sy, sz = sh
    pa, pb, pc = a - o, b - o, c - o
    ax, ay = pa[rows, kx] - sx * pa[rows, kz], pa[rows, ky] - sy * pa[rows, kz]
    bx, by = pb[rows, kx] - sx * pb[rows, kz], pb[rows, ky] - sy * pb[rows, kz]
    cx, cy = pc[rows, kx] - sx * pc[rows, kz], pc[rows, ky] - sy * pc[rows, kz]
    u, v, w = cx * by - cy * bx, ax * cy - ay * cx, bx * ay - by * ax
    det = u + v + w
    miss = (((u < 0) | (v < 0) | (w < 0)) & ((u > 0) | (v > 0) | (w > 0))) | (det == 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (u * pa[rows, kz] + v * pb[rows, kz] + w * pc[rows, kz]) * sz / det
    return np.where(miss, INF, t), u, v, w, det


def to_object(obj, o, d):
    """The lecture's equivalent transformation: the ray by the inverse (d not renormalised)."""
    return (o, d) if obj.inv is None else (affine(obj.inv, o), linear(obj.inv, d))


def first_hit(obj, o, d):
    """Each ray's first root t > 0 (INF if none) and the part hit (box face, triangle index)."""
    o, d = to_object(obj, o, d)
    s, part = obj.shape, np.zeros(len(o), np.int64)
    if isinstance(s, Sphere):
        t0, t1 = sphere_roots(np.array(s.center), s.radius, o, d)
        return np.where(t0 > 0.0, t0, t1), part
    if isinstance(s, Plane):
        return plane_root(np.array(s.point), np.array(s.normal), o, d), part
    if isinstance(s, Box):
        tn, tf, fn, ff = box_slabs(np.array(s.min), np.array(s.max), o, d)
        return np.where(tn > 0.0, tn, tf), np.where(tn > 0.0, fn, ff)
    t, sh = np.full(len(o), INF), shear(d)
    for index, (a, b, c) in enumerate(obj.tris):
        ti = triangle_hit(a, b, c, o, sh)[0]
        closer = (ti > 0.0) & (ti < t)
        t, part = np.where(closer, ti, t), np.where(closer, index, part)
    return t, part


def crossings(obj, o, d, t_max):
    """How many times each segment 0 < t < t_max crosses the object's surface."""
    o, d = to_object(obj, o, d)
    s = obj.shape
    inside = lambda t: ((t > 0.0) & (t < t_max)).astype(np.int64)  # noqa: E731
    if isinstance(s, Sphere):
        return sum(map(inside, sphere_roots(np.array(s.center), s.radius, o, d)))
    if isinstance(s, Plane):
        return inside(plane_root(np.array(s.point), np.array(s.normal), o, d))
    if isinstance(s, Box):
        return sum(map(inside, box_slabs(np.array(s.min), np.array(s.max), o, d)[:2]))
    sh = shear(d)
    return sum(inside(triangle_hit(a, b, c, o, sh)[0]) for a, b, c in obj.tris)


def surface(obj, part, o, d, t):
    """Hit point reprojected onto the surface and the unit outward normal, in world space:
    sphere p ← c + r·n; plane p ← p − (n·(p − q))n; box face coordinate set exactly (others
    clamped); triangle p from its barycentric weights; normals back by (M⁻¹)ᵀ."""
    oo, dd = to_object(obj, o, d)
    p = oo + col(t) * dd
    s = obj.shape
    if isinstance(s, Sphere):
        c = np.array(s.center)
        n = unit(p - c)
        p = c + s.radius * n  # reprojected onto the sphere
    elif isinstance(s, Plane):
        q, n = np.array(s.point), np.array(s.normal)
        p = p - col(dot(n, p - q)) * n
        n = np.broadcast_to(n, p.shape)
    elif isinstance(s, Box):
        lo, hi = np.array(s.min), np.array(s.max)
        axis, at_max, rows = part // 2, part % 2 == 1, np.arange(len(p))
        p = np.minimum(np.maximum(p, lo), hi)
        p[rows, axis] = np.where(at_max, hi[axis], lo[axis])
        n = np.zeros_like(p)
        n[rows, axis] = np.where(at_max, 1.0, -1.0)
    else:
        a, b, c = obj.tris[part, 0], obj.tris[part, 1], obj.tris[part, 2]
        _, wu, wv, ww, det = triangle_hit(a, b, c, oo, shear(dd))
        with np.errstate(invalid="ignore", divide="ignore"):
            pb = (a * col(wu) + b * col(wv) + c * col(ww)) * col(1.0 / det)
        p = np.where(col(det != 0.0), pb, p)
        n = unit(np.cross(b - a, c - a))
    if obj.fwd is None:
        return p, n
    return affine(obj.fwd, p), unit(linear(obj.nrm, n))


# --- shading (slides 18–26) ----------------------------------------------------------------

def spawn(p, n_out, direction, eps):
    """The one place a secondary ray gets its origin: p pushed eps along the normal, to the side
    the ray leaves on; eps = OFFSET·(max|P| + max|O| + t) scales with the scene (model.md §8)."""
    return p + col(np.where(dot(direction, n_out) > 0.0, eps, -eps)) * n_out


def reflect(d, n):
    """R = D − 2(D·N)N  (slide 18)."""
    return unit(d + col(-2.0 * dot(d, n)) * n)


def refract(d, n, eta):
    """Snell (slides 19–20): T = η·D + (η cos θi − cos θt)·N, η = ηi/ηt, cos θi = −D·N.
    Returns (T, tir); TIR where 1 − η²(1 − cos²θi) ≤ 0; η = 1 gives T = D, never TIR."""
    cos_i = -dot(d, n)
    k = 1.0 - eta * eta * (1.0 - cos_i * cos_i)
    tir = (eta != 1.0) & (k <= 0.0)
    t = unit(d * col(eta) + n * col(eta * cos_i - np.sqrt(np.maximum(k, 0.0))))
    return np.where(col(eta == 1.0), d, t), tir


class Materials:
    """The objects' materials as arrays indexed by object number."""

    def __init__(self, objs):
        ms = [o.material for o in objs]
        for name in ("color", "specular_color", "ka", "kd", "ks", "shininess", "kr", "kt", "ior"):
            setattr(self, name, np.array([getattr(m, name) for m in ms], np.float64))
        self.checker = np.array([m.checker is not None for m in ms])
        self.color2 = np.array([m.checker.color2 if m.checker else (0.0, 0.0, 0.0) for m in ms])
        self.size = np.array([m.checker.size if m.checker else 1.0 for m in ms])


def surface_color(mats, k, p, n_out, eps):
    """Od: the colour, or the solid checker's color2 where ⌊x/s⌋ + ⌊y/s⌋ + ⌊z/s⌋ is odd, taken
    at p nudged eps inside the surface (a floor on a cell boundary gets one colour)."""
    q, s = p - col(eps) * n_out, col(mats.size[k])
    parity = np.floor(q / s).sum(axis=1) % 2.0
    odd = mats.checker[k] & (parity == 1.0)
    return np.where(col(odd), mats.color2[k], mats.color[k])


def transmittance(objs, mats, o, d, t_light):
    """Sₗ = Π kt^(crossings) over the objects the shadow ray crosses before the light (§5)."""
    s = np.ones(len(o))
    for k, obj in enumerate(objs):
        count = crossings(obj, o, d, t_light)
        s = s * np.where(count > 0, mats.kt[k] ** count, 1.0)
    return s


def local_light(scene, objs, mats, k, p, N, V, n_out, eps):
    """I_local = ka·Ia·Od + Σₗ Sₗ·Iₗ·[kd·Od·max(N·Lₗ, 0) + ks·Os·max(Rₗ·V, 0)^n],
    Rₗ = 2(N·Lₗ)N − Lₗ  (slide 25). Returns (I_local, number of shadow rays)."""
    od = surface_color(mats, k, p, n_out, eps)
    local = col(mats.ka[k]) * np.asarray(scene.render.ambient) * od
    shadow_rays = 0
    for light in scene.lights:
        position, intensity = np.array(light.position), np.array(light.intensity)
        to_light = position - p
        distance = np.sqrt(dot(to_light, to_light))
        with np.errstate(invalid="ignore", divide="ignore"):
            L = to_light * col(1.0 / distance)
            n_dot_l = dot(N, L)
        lit = np.flatnonzero((distance != 0.0) & (n_dot_l > 0.0))
        shadow_rays += len(lit)
        L, ndl, kl = L[lit], n_dot_l[lit], k[lit]
        origin = spawn(p[lit], n_out[lit], L, eps[lit])
        t_light = np.sqrt(dot(position - origin, position - origin))  # from the spawned origin
        s = transmittance(objs, mats, origin, L, t_light)
        r_dot_v = np.maximum(dot(N[lit] * col(2.0 * ndl) - L, V[lit]), 0.0)
        spec = mats.ks[kl] * r_dot_v ** mats.shininess[kl]
        diffuse = col(mats.kd[kl]) * od[lit] * col(ndl)
        local[lit] += col(s) * intensity * (diffuse + col(spec) * mats.specular_color[kl])
    return local, shadow_rays


# --- rays and the recursion (slides 11–12, 17–27, 30–31) -----------------------------------

def primary_rays(scene):
    """dir = ((u, v, 0) − e)M, normalised, from the world eye; u = wl + iΔu, v = wt − jΔv,
    moved to the centre of sub-cell m of a k×k grid when s = k² > 1 (slides 11–12, 31).
    Returns (origins, directions, pixel index j·W + i)."""
    cam, w, h, spp = scene.camera, scene.image.width, scene.image.height, scene.render.samples_per_pixel
    if scene.render.sampler == "jitter" and spp > 1:
        raise NotImplementedError("the numpy peer has no jitter sampler")
    du, dv = cam.pixel_step(w, h)
    wl, _, _, wt = cam.window
    j, i, m = (x.ravel() for x in np.mgrid[0:h, 0:w, 0:spp])
    u, v = wl + i * du, wt - j * dv
    k = math.isqrt(spp)
    if k > 1:
        u = u + (((m % k) + 0.5) / k - 0.5) * du
        v = v - (((m // k) + 0.5) / k - 0.5) * dv
    e = cam.eye
    d = col(u - e[0]) * cam.u + col(v - e[1]) * cam.v + col(np.full_like(u, -e[2])) * cam.n
    return np.broadcast_to(cam.eye_world, d.shape), unit(d), j * w + i


def nearest(objs, o, d):
    """The closest hit with t > 0 over all objects (slide 14); ties keep the earlier object."""
    best_t, best_k, best_part = np.full(len(o), INF), np.full(len(o), -1), np.zeros(len(o), np.int64)
    for k, obj in enumerate(objs):
        t, part = first_hit(obj, o, d)
        closer = (t > 0.0) & (t < best_t)
        best_t, best_k = np.where(closer, t, best_t), np.where(closer, k, best_k)
        best_part = np.where(closer, part, best_part)
    return best_t, best_k, best_part


def render(scene: Scene, offset_scale: float = OFFSET_SCALE):
    """I(P) = I_local + kr·I(P_r) + kt·I(P_t)  (slide 27), as waves of rays, one per depth.

    Each ray adds w·I_local (or w·background on a miss) to its pixel, w the product of the
    k's along its path. A child of depth ≤ max_depth and weight ≥ min_contribution is traced;
    TIR adds kt to the reflected ray's k. Returns (image (H, W, 3), rays by kind).
    """
    objs = objects_of(scene)
    mats, rs = Materials(objs), scene.render
    w, h, spp = scene.image.width, scene.image.height, rs.samples_per_pixel
    sums = np.zeros((w * h, 3))

    def add(pixel, weight, color):
        for c in range(3):
            sums[:, c] += np.bincount(pixel, weights=weight * color[:, c], minlength=w * h)

    o, d, pixel = primary_rays(scene)
    weight = np.ones(len(o))
    rays = {"primary": len(o), "reflected": 0, "transmitted": 0, "shadow": 0}
    for depth in range(rs.max_depth + 1):
        t, k, part = nearest(objs, o, d)
        miss = k < 0
        add(pixel[miss], weight[miss], np.broadcast_to(rs.background, (int(miss.sum()), 3)))
        hit = np.flatnonzero(~miss)
        o, d, t, k, part, weight, pixel = o[hit], d[hit], t[hit], k[hit], part[hit], weight[hit], pixel[hit]
        p, n_out = np.empty_like(o), np.empty_like(o)
        for index, obj in enumerate(objs):
            mine = np.flatnonzero(k == index)
            if len(mine):
                p[mine], n_out[mine] = surface(obj, part[mine], o[mine], d[mine], t[mine])
        entering = dot(d, n_out) < 0.0
        N = np.where(col(entering), n_out, -n_out)
        eps = offset_scale * (np.abs(p).max(axis=1) + np.abs(o).max(axis=1) + t)
        local, shadow_rays = local_light(scene, objs, mats, k, p, N, -d, n_out, eps)
        rays["shadow"] += shadow_rays
        add(pixel, weight, local)
        if depth == rs.max_depth:
            break
        # Children (slides 17–20): transmitted where kt > 0 and no TIR; reflected with kr (+ kt on TIR).
        kr, kt, ior = mats.kr[k], mats.kt[k], mats.ior[k]
        T, tir = refract(d, N, np.where(entering, 1.0 / ior, ior))
        tir &= kt > 0.0
        k_reflect = np.where(tir, kr + kt, kr)
        refl = (k_reflect > 0.0) & (weight * k_reflect >= rs.min_contribution)
        trans = (kt > 0.0) & ~tir & (weight * kt >= rs.min_contribution)
        R = reflect(d, N)
        o = np.concatenate([spawn(p[refl], n_out[refl], R[refl], eps[refl]),
                            spawn(p[trans], n_out[trans], T[trans], eps[trans])])
        d = np.concatenate([R[refl], T[trans]])
        weight = np.concatenate([(weight * k_reflect)[refl], (weight * kt)[trans]])
        pixel = np.concatenate([pixel[refl], pixel[trans]])
        rays["reflected"] += int(refl.sum())
        rays["transmitted"] += int(trans.sum())
        if not len(o):
            break
    return sums.reshape(h, w, 3) / spp, rays
