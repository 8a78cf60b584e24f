"""The kernel's one place that branches on an object's shape, generated from the registry.

Each shape module (:mod:`tracer.shapes`) gives its kernel functions in object space;
this module carries the ray there by the inverse transform (slide 14, "transforming an
object equals applying the inverse transformation to the ray") and the point and
normal back, and picks the shape's function by its code. The branches are generated
from :data:`tracer.shapes.SHAPES`, so a new shape needs no line here;
``print(tracer.kernel.dispatch.SOURCE)`` shows them. For the sphere, code 0::

    if kind == 0:
        return sphere.hit(packed.obj_f[obj], o, d, t_max)

A shape is handed its row and the tables its ``TABLES`` names (a triangle its rows
of the triangle table, a mesh those and its hierarchy's nodes), nothing else.
"""

from tracer.kernel.vec import INF, affine, dot, inline, linear, unit
from tracer.layout import O_BVH_COUNT, O_BVH_START, O_KIND, O_TRANSFORMED, O_TRI_COUNT, O_TRI_START, R_SKIP
from tracer.shapes import SHAPES, module

_MODULES = {name: module(name) for name in SHAPES}


#: What each packed table hands a shape: its own rows, by the start and count in obj_i.
_TABLE_ARGUMENTS = {
    "triangles": ("packed.tris[packed.obj_i[obj, O_TRI_START]:packed.obj_i[obj, O_TRI_START]"
                  " + packed.obj_i[obj, O_TRI_COUNT]]",),
    "normals": ("packed.tri_normals[packed.obj_i[obj, O_TRI_START]:packed.obj_i[obj, O_TRI_START]"
                " + packed.obj_i[obj, O_TRI_COUNT]]",),
    "bvh": ("packed.bvh_f[packed.obj_i[obj, O_BVH_START]:packed.obj_i[obj, O_BVH_START]"
            " + packed.obj_i[obj, O_BVH_COUNT]]",
            "packed.bvh_i[packed.obj_i[obj, O_BVH_START]:packed.obj_i[obj, O_BVH_START]"
            " + packed.obj_i[obj, O_BVH_COUNT]]"),
}


def _generate() -> str:
    """The branching functions ``_hit``, ``_crossings``, ``_occludes``, ``_surface``,
    ``_leaves_for_good``: for each shape, its function with its row and its tables."""
    def branches(call: str, fallback: str, optional: str | None = None) -> str:
        lines = []
        for code, name in enumerate(SHAPES):
            shape = _MODULES[name]
            args = ", ".join(["packed.obj_f[obj]"] + [a for table in shape.TABLES for a in _TABLE_ARGUMENTS[table]])
            text = (f"{name}.{call.format(args=args)}" if optional is None or hasattr(shape, optional.split("(")[0])
                    else call.format(args=args).replace(call.split("(")[0], f"{name}.crossings", 1) + "[0] > 0")
            lines.append(f"    {'if' if code == 0 else 'elif'} kind == {code}:\n        return {text}\n")
        return "".join(lines) + f"    return {fallback}\n"
    return (
        "def _hit(packed, obj, kind, o, d, t_max):\n"
        + branches("hit({args}, o, d, t_max)", "INF, -1")
        + "\n\ndef _crossings(packed, obj, kind, o, d, t_max):\n"
        + branches("crossings({args}, o, d, t_max)", "0, INF")
        + "\n\ndef _occludes(packed, obj, kind, o, d, t_max):\n"
        + branches("occludes({args}, o, d, t_max)", "False", optional="occludes")
        + "\n\ndef _surface(packed, obj, kind, part, o, d, t):\n"
        + branches("surface({args}, part, o, d, t)", "(INF, INF, INF), (0.0, 0.0, 0.0)")
        + "\n\ndef _shading_normal(packed, obj, kind, part, o, d, t):\n"
        + "".join(f"    {'if' if code == 0 else 'elif'} kind == {code}:\n        return "
                  + (f"{name}.shading_normal({', '.join(['packed.obj_f[obj]'] + [a for table in _MODULES[name].TABLES for a in _TABLE_ARGUMENTS[table]])}, part, o, d, t)\n"
                     if hasattr(_MODULES[name], "shading_normal") else "(0.0, 0.0, 0.0), False\n")
                  for code, name in enumerate(SHAPES)) + "    return (0.0, 0.0, 0.0), False\n"
        + "\n\ndef _leaves_for_good(kind, outward):\n"
        + "".join(f"    {'if' if code == 0 else 'elif'} kind == {code}:\n        return {name}.leaves_for_good(outward)\n"
                  for code, name in enumerate(SHAPES)) + "    return False\n"
    )


def _generate_batch() -> str:
    """``_hit_batch``: the nearest hits of a batch of rays (columns of ``a``) with object
    ``obj``, kept in ``tt``, ``oo``, ``pp`` (t, object, part; the batch's nearest so far).

    For each shape a loop over the batch, the shape chosen once for the batch and the
    ray carried into object space in the loop. The loop body is the shape's own ``hit``
    with a masked update and no branch of its own, so where ``hit`` is inlined (a shape
    with ``VECTOR_HIT``: the sphere, the box) the compiler tests several rays at once in
    vector registers. For a sphere, code 0, untransformed::

        for k in range(n):
            skip, old_t, old_o, old_p = a[SKIP, k], tt[k], oo[k], pp[k]
            o, d = (a[0, k], a[1, k], a[2, k]), (a[3, k], a[4, k], a[5, k])
            t, part = _batch_hit_sphere(r0, o, d, old_t)
            ok = (t < old_t) & (skip != me)
            tt[k] = t if ok else old_t
            ...
    """
    lines = ["def _hit_batch(packed, obj, kind, a, n, tt, oo, pp):",
             "    me = float(obj)",
             "    transformed = packed.obj_i[obj, O_TRANSFORMED] != 0",
             "    inv = packed.obj_inv[obj]"]
    for code, name in enumerate(SHAPES):
        shape = _MODULES[name]
        tables = ["packed.obj_f[obj]"] + [a for table in shape.TABLES for a in _TABLE_ARGUMENTS[table]]
        lines.append(f"    {'if' if code == 0 else 'elif'} kind == {code}:")
        lines.extend(f"        r{i} = {table}" for i, table in enumerate(tables))
        rows = ", ".join(f"r{i}" for i in range(len(tables)))
        for moved in (True, False):
            lines += [f"        {'if transformed' if moved else 'else'}:",
                      "            for k in range(n):",
                      "                skip, old_t, old_o, old_p = a[SKIP, k], tt[k], oo[k], pp[k]",
                      "                o, d = (a[0, k], a[1, k], a[2, k]), (a[3, k], a[4, k], a[5, k])"]
            if moved:
                lines.append("                o, d = affine(inv, o), linear(inv, d)")
            lines += [f"                t, part = _batch_hit_{name}({rows}, o, d, old_t)",
                      "                ok = (t < old_t) & (skip != me)",
                      "                tt[k] = t if ok else old_t",
                      "                oo[k] = me if ok else old_o",
                      "                pp[k] = part if ok else old_p"]
    return "\n".join(lines) + "\n"


SOURCE = _generate() + "\n\n" + _generate_batch()
_namespace = {"INF": INF, "SKIP": R_SKIP, "O_TRANSFORMED": O_TRANSFORMED, "affine": affine, "linear": linear,
              "O_TRI_START": O_TRI_START, "O_TRI_COUNT": O_TRI_COUNT,
              "O_BVH_START": O_BVH_START, "O_BVH_COUNT": O_BVH_COUNT, **_MODULES}
# A shape whose hit vectorises (VECTOR_HIT) has it inlined into its batch loop, where a
# call would keep the loop scalar; the others call theirs (inlining it would only make
# the first compile longer).
_namespace.update({f"_batch_hit_{name}": inline(shape.hit.py_func) if getattr(shape, "VECTOR_HIT", False)
                   else shape.hit for name, shape in _MODULES.items()})
exec(compile(SOURCE, __file__, "exec"), _namespace)  # noqa: S102 -- our own generated source, shown in SOURCE
_hit, _crossings, _occludes, _surface, _shading_normal, _leaves_for_good, hit_batch = (
    inline(_namespace[name]) for name in ("_hit", "_crossings", "_occludes", "_surface", "_shading_normal",
                                          "_leaves_for_good", "_hit_batch"))


@inline
def to_object(packed, obj, o, d):
    """The ray o + t·d carried into object ``obj``'s space by its inverse transform;
    d is not renormalised, so t stays the world's t."""
    if packed.obj_i[obj, O_TRANSFORMED] == 0:
        return o, d
    return affine(packed.obj_inv[obj], o), linear(packed.obj_inv[obj], d)


@inline
def first_hit(packed, obj, o, d, t_max):
    """Nearest root of object ``obj`` with 0 < t < t_max, as (t, part); (inf, −1) if none.

    ``part`` tells :func:`surface` where it was hit: the box face, the triangle, the cap.
    """
    o, d = to_object(packed, obj, o, d)
    return _hit(packed, obj, packed.obj_i[obj, O_KIND], o, d, t_max)


@inline
def crossings(packed, obj, o, d, t_max):
    """How many times the segment 0 < t < t_max crosses object ``obj``'s surface, and the first t.

    A shadow ray's transmittance is the product of kt over the surfaces it crosses
    (slide 26 and the model's shadow rule): a glass ball crossed through counts twice.
    """
    o, d = to_object(packed, obj, o, d)
    return _crossings(packed, obj, packed.obj_i[obj, O_KIND], o, d, t_max)


@inline
def occludes(packed, obj, o, d, t_max):
    """Does the segment 0 < t < t_max meet object ``obj`` at all? (A shadow ray past an
    opaque object needs no more; a mesh stops at the first triangle it finds.)"""
    o, d = to_object(packed, obj, o, d)
    return _occludes(packed, obj, packed.obj_i[obj, O_KIND], o, d, t_max)


@inline
def surface(packed, obj, part, o, d, t):
    """Hit point reprojected onto object ``obj``'s surface and its unit outward normal, in
    world space; normals go back by the inverse transpose (M⁻¹)ᵀ."""
    oo, dd = to_object(packed, obj, o, d)
    p, n = _surface(packed, obj, packed.obj_i[obj, O_KIND], part, oo, dd, t)
    if packed.obj_i[obj, O_TRANSFORMED] == 0:
        return p, n
    return affine(packed.obj_fwd[obj], p), unit(linear(packed.obj_nrm[obj], n))


@inline
def shading_normal(packed, obj, part, o, d, t, N):
    """The unit normal that shades the hit, on the side of N (the geometric normal facing
    the ray): N itself, unless the shape interpolates one (a smooth mesh)."""
    if packed.tri_normals.shape[0] == 0:        # no smooth mesh in the scene
        return N
    oo, dd = to_object(packed, obj, o, d)
    n, interpolated = _shading_normal(packed, obj, packed.obj_i[obj, O_KIND], part, oo, dd, t)
    if not interpolated:
        return N
    if packed.obj_i[obj, O_TRANSFORMED] != 0:
        n = linear(packed.obj_nrm[obj], n)
    n = unit(n)
    return n if dot(n, N) >= 0.0 else (-n[0], -n[1], -n[2])


@inline
def cannot_rehit(packed, obj, direction, n_out):
    """``obj`` if a ray leaving its surface along ``direction`` cannot meet it again, else −1.

    Exact geometry, not a tolerance: a plane or a lone triangle is met at most once,
    and a convex solid is never met again by a ray going outwards. Such rays skip the
    object altogether, which also saves the test.
    """
    if _leaves_for_good(packed.obj_i[obj, O_KIND], dot(direction, n_out) > 0.0):
        return obj
    return -1
