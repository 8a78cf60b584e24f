"""Local illumination (slides 25–26), shadow rays, and the directions of secondary rays (18–20).

``spawn`` is the one place where a secondary ray gets its origin: it owns the
self-intersection rule (docs/model.md, robustness).
"""

import math

from tracer.kernel.dispatch import cannot_rehit, crossings, occludes, shading_normal, surface
from tracer.kernel.vec import inline, dot, jit, madd, max_abs, mul, norm, put3, row3, sub, unit
from tracer.layout import (
    FP_AMBIENT, FP_OFFSET, L_INTENSITY, L_POSITION, M_CHECKER, M_CHECKER_SIZE, M_COLOR,
    M_COLOR2, M_KA, M_KD, M_KS, M_KT, M_SHININESS, M_SPECULAR, RC_SHADOWS, RC_TRUNCATED,
    S_BLOCK_T, S_BLOCKER, S_DIFFUSE, S_DIRECTION, S_DISTANCE, S_LIGHT, S_N_DOT_L, S_NODE,
    S_R_DOT_V, S_SPECULAR, S_TRANSMITTANCE,
)


@inline
def offset_size(packed, p, o, t):
    """How far a secondary ray starts off the surface: OFFSET·(max|P| + max|O| + t), P the hit point.

    It scales with the magnitude of the numbers that made the hit point, so the
    rule holds at any scene scale and distance from the origin (Ray Tracing Gems
    ch. 6; docs/hard-cases.md items 1–3), where a fixed ε fails.
    """
    return packed.fp[FP_OFFSET] * (max_abs(p) + max_abs(o) + t)


@jit
def spawn(p, n_out, direction, eps):
    """Origin of a secondary ray leaving surface point p: pushed by eps along the
    normal, to the side the ray goes (outside for reflected and shadow rays,
    inside for transmitted ones: hard case 6)."""
    return madd(p, n_out, eps if dot(direction, n_out) > 0.0 else -eps)


@jit
def reflect(d, n):
    """R = D − 2(D·N)N  (slide 18, for the incoming direction D)."""
    return unit(madd(d, n, -2.0 * dot(d, n)))


@jit
def refract(d, n, eta):
    """Snell's law (slides 19–20): T = η·D + (η cos θi − cos θt)·N, η = ηi/ηt.

    D and N unit, N facing D (cos θi = −D·N > 0). Returns (T, tir): ``tir`` is
    True when 1 − η²(1 − cos²θi) ≤ 0 (total internal reflection, no T).
    η = 1 exactly gives T = D with no TIR at any angle (hard case 19).
    """
    if eta == 1.0:
        return d, False
    cos_i = -dot(d, n)
    cos2_t = 1.0 - eta * eta * (1.0 - cos_i * cos_i)
    if cos2_t <= 0.0:
        return d, True
    cos_t = math.sqrt(cos2_t)
    return unit(madd(mul(d, eta), n, eta * cos_i - cos_t)), False


@inline
def surface_color(packed, obj, p, n_out, eps):
    """Od at p: the material colour, or the solid checker's two colours where
    ⌊x/s⌋ + ⌊y/s⌋ + ⌊z/s⌋ is even / odd. The point is taken just inside the
    surface, so a floor lying on a cell boundary (y = 0) gets one colour."""
    m = packed.mat[obj]
    if m[M_CHECKER] == 0.0:
        return row3(m, M_COLOR)
    q = madd(p, n_out, -eps)
    s = m[M_CHECKER_SIZE]
    cells = int(math.floor(q[0] / s)) + int(math.floor(q[1] / s)) + int(math.floor(q[2] / s))
    return row3(m, M_COLOR2) if cells & 1 else row3(m, M_COLOR)


@jit
def phong_power(x, n):
    """x^n for the specular term, x ≥ 0. A whole n (the usual case) is computed by
    repeated squaring, several times faster than pow() and as accurate."""
    if x == 0.0:
        return 1.0 if n == 0.0 else 0.0
    if n != float(math.floor(n)) or n > 4096.0:
        return x ** n
    result, base, power = 1.0, x, int(n)
    while power > 0:
        if power & 1:
            result *= base
        base *= base
        power >>= 1
    return result


@jit
def per_crossing(kt, count):
    """kt once per crossing, kt^count by multiplying: libm's pow() took 5% of a Whitted
    image. A call of its own, so the inlined tracer around it keeps its shape (written
    inline, the same loop slowed the knot's mesh walks 8-15%)."""
    s = 1.0
    for _ in range(count):
        s *= kt
    return s


@inline
def shadow_transmittance(packed, o, d, t_light, early_exit, skip, casters, light):
    """Sₗ: the product of kt over every surface the shadow ray crosses before the light.

    Returns (S, first blocker or −1, its t). Shadow rays are not refracted.
    Object ``skip`` is the one the ray leaves and cannot meet again. With
    ``early_exit`` (an image, not a recorded tree) an opaque object only asks
    whether anything of it lies on the way, and the first one found ends the ray.
    Only the objects in row ``light`` of ``casters`` are tested (its count, then the
    objects, in order: batch.shadow_casters), or every object where it has no rows.
    """
    s, blocker, t_block = 1.0, -1, math.inf
    everyone = casters.shape[0] == 0
    for i in range(packed.obj_i.shape[0] if everyone else int(casters[light, 0])):
        obj = i if everyone else int(casters[light, 1 + i])
        if obj == skip:
            continue
        if early_exit and packed.mat[obj, M_KT] == 0.0:
            # an opaque surface anywhere on the way is all that matters (any hit, no count)
            if occludes(packed, obj, o, d, t_light):
                return 0.0, obj, math.inf
            continue
        count, first = crossings(packed, obj, o, d, t_light)
        if count > 0:
            s *= per_crossing(packed.mat[obj, M_KT], count)
            if first < t_block:
                blocker, t_block = obj, first
            if s == 0.0 and early_exit:
                break
    return s, blocker, t_block


@inline
def local_light(packed, obj, p, N, Ng, V, n_out, eps, node, shadows, rc, record, counts, casters):
    """I_local = ka·Ia·Od + Σₗ Sₗ·Iₗ·[kd·Od·max(N·Lₗ, 0) + ks·Os·max(Rₗ·V, 0)^n]  (slide 25).

    Rₗ = 2(N·Lₗ)N − Lₗ; no distance attenuation. A light with N·Lₗ ≤ 0 (or at p
    itself) adds nothing and casts no shadow ray; so does one behind the geometric
    surface (Ng·Lₗ ≤ 0), where a smooth mesh's N could still face it. Returns (I_local, Od).
    """
    m = packed.mat[obj]
    od = surface_color(packed, obj, p, n_out, eps)
    os_ = row3(m, M_SPECULAR)
    ka, kd, ks, shininess = m[M_KA], m[M_KD], m[M_KS], m[M_SHININESS]
    ia = row3(packed.fp, FP_AMBIENT)
    r, g, b = ka * ia[0] * od[0], ka * ia[1] * od[1], ka * ia[2] * od[2]
    for light in range(packed.lights.shape[0]):
        to_light = sub(row3(packed.lights[light], L_POSITION), p)
        distance = norm(to_light)
        if distance == 0.0:
            continue
        L = mul(to_light, 1.0 / distance)
        n_dot_l = dot(N, L)
        if n_dot_l <= 0.0 or dot(Ng, L) <= 0.0:
            continue
        origin = spawn(p, n_out, L, eps)
        t_light = distance   # from the offset origin it is longer by at most eps: no surface fits there
        counts[3] += 1
        s, blocker, t_block = shadow_transmittance(packed, origin, L, t_light, not record,
                                                   cannot_rehit(packed, obj, L, n_out), casters, light)
        r_dot_v = max(dot(madd(mul(N, 2.0 * n_dot_l), L, -1.0), V), 0.0)
        spec = ks * phong_power(r_dot_v, shininess) if ks > 0.0 else 0.0
        il = row3(packed.lights[light], L_INTENSITY)
        diffuse = (kd * od[0] * n_dot_l, kd * od[1] * n_dot_l, kd * od[2] * n_dot_l)
        specular = (spec * os_[0], spec * os_[1], spec * os_[2])
        r += s * il[0] * (diffuse[0] + specular[0])
        g += s * il[1] * (diffuse[1] + specular[1])
        b += s * il[2] * (diffuse[2] + specular[2])
        if record and rc[RC_TRUNCATED] == 0:
            row = rc[RC_SHADOWS]
            if row >= shadows.shape[0]:
                rc[RC_TRUNCATED] = 1
                continue
            rc[RC_SHADOWS] += 1
            rec = shadows[row]
            rec[S_NODE], rec[S_LIGHT] = node, light
            put3(rec, S_DIRECTION, L)
            rec[S_DISTANCE], rec[S_TRANSMITTANCE] = t_light, s
            rec[S_BLOCKER], rec[S_BLOCK_T] = blocker, t_block
            rec[S_N_DOT_L], rec[S_R_DOT_V] = n_dot_l, r_dot_v
            put3(rec, S_DIFFUSE, diffuse)
            put3(rec, S_SPECULAR, specular)
    return (r, g, b), od


@inline
def shade_hit(packed, obj, part, o, d, t, node, shadows, rc, record, counts, casters):
    """The ray o + t·d's hit on object ``obj`` shaded (slides 14, 25–26): the point p, its
    outward normal, whether the ray enters the object, the geometric normal Ng facing the
    ray, the shading normal N (Ng itself but on a smooth mesh), the offset of the rays that
    leave p, and (I_local, Od)."""
    p, n_out = surface(packed, obj, part, o, d, t)
    entering = dot(d, n_out) < 0.0
    Ng = n_out if entering else mul(n_out, -1.0)
    N = shading_normal(packed, obj, part, o, d, t, Ng)
    eps = offset_size(packed, p, o, t)
    local, od = local_light(packed, obj, p, N, Ng, mul(d, -1.0), n_out, eps, node, shadows, rc, record, counts,
                            casters)
    return p, n_out, entering, Ng, N, eps, local, od


@jit
def transmitted(d, N, Ng, eta):
    """T for the incoming D (slides 19–20) and whether it is TIR: refracted about N, or
    about Ng where a smooth normal N bent T out of the solid."""
    T, tir = refract(d, N, eta)
    if not tir and dot(T, Ng) >= 0.0:
        T, tir = refract(d, Ng, eta)
    return T, tir


@jit
def reflected(d, N, Ng):
    """R for the incoming D (slide 18): about N, or about Ng where a smooth normal N bent R
    into the surface."""
    R = reflect(d, N)
    if dot(R, Ng) <= 0.0:
        R = reflect(d, Ng)
    return R
