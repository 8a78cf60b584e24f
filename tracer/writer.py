"""A scene → the tables of a scene file (a dict that ``tomllib`` could have parsed).

``parse_scene(scene_to_dict(scene))`` gives back an equal scene, so anything that
stores a scene (a session, a lesson step) goes through the loader's checks again.
"""

from __future__ import annotations

from tracer import shapes
from tracer.scene import Scene


def _f(v):
    return [float(x) for x in v]


def scene_to_dict(scene: Scene, objects: bool = True) -> dict:
    """The scene as scene-file tables (``parse_scene`` reads it back to an equal scene);
    ``objects`` False leaves the objects out (an edit of the other tables keeps them)."""
    cam, r = scene.camera, scene.render
    data = {
        "camera": {"vrp": _f(cam.vrp), "vpn": _f(cam.vpn), "up": _f(cam.up),
                   "window": _f(cam.window), "eye": _f(cam.eye)},
        "image": {"width": scene.image.width, "height": scene.image.height},
        "render": {"max_depth": r.max_depth, "min_contribution": r.min_contribution,
                   "samples_per_pixel": r.samples_per_pixel, "sampler": r.sampler, "seed": r.seed,
                   "background": _f(r.background), "ambient": _f(r.ambient)},
        "light": [{"position": _f(l.position), "intensity": _f(l.intensity)} for l in scene.lights],
        "material": {},
        "object": [],
    }
    if r.gamma is not None:
        data["render"]["gamma"] = r.gamma
    for name, m in scene.materials.items():
        table = {"color": _f(m.color), "specular_color": _f(m.specular_color), "ka": m.ka, "kd": m.kd,
                 "ks": m.ks, "shininess": m.shininess, "kr": m.kr, "kt": m.kt, "ior": m.ior}
        if m.checker is not None:
            table["checker"] = {"color2": _f(m.checker.color2), "size": m.checker.size}
        data["material"][name] = table
    for obj in scene.objects if objects else ():
        table = {"shape": obj.kind}
        if obj.material in scene.materials:
            table["material"] = obj.material
        if obj.name:
            table["name"] = obj.name
        table.update(shapes.of(obj.shape).to_table(obj.shape))
        if obj.transform is not None:
            table["transform"] = {"matrix": [list(row) for row in obj.transform.matrix]}
        data["object"].append(table)
    return data
