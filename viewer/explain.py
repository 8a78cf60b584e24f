"""The slide formulas with one ray's numbers substituted, for the inspector (no GUI here).

    I = ka·Ia·Od + Σₗ Sₗ·Iₗ·[kd·Od·(N·Lₗ) + ks·Os·(Rₗ·V)^n] + kr·I_r + kt·I_t   (slides 25–27)

Every number shown is the recorded one, so a student can redo the pixel by hand
and land on the colour the tracer computed.
"""

from __future__ import annotations

import numpy as np

from tracer.raytree import Ray
from tracer.reference import combine
from tracer.scene import Scene


def rgb(v, digits: int = 3) -> str:
    return "(" + ", ".join(f"{x:.{digits}f}" for x in v) + ")"


def num(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}" if abs(x) < 1e-3 and x != 0 else f"{x:.{digits}f}".rstrip("0").rstrip(".") or "0"


def formula_lines(ray: Ray, scene: Scene) -> list[str]:
    """Lines that substitute this ray's numbers into the Whitted / Phong formula."""
    if ray.hit is None:
        return ["the ray leaves the scene (slide 24): I = background", f"I = {rgb(ray.color)}"]
    h = ray.hit
    obj = scene.objects[h.object]
    m = scene.material_of(obj)
    ia = scene.render.ambient
    lines = [
        "I = ka·Ia·Od + Σ Sₗ·Iₗ·[kd·Od·(N·Lₗ) + ks·Os·(Rₗ·V)^n] + kr·I_r + kt·I_t",
        f"ambient  ka·Ia·Od = {num(m.ka)}·{rgb(ia, 2)}·{rgb(h.surface_color, 2)} = {rgb(h.ambient)}",
    ]
    for s in ray.shadow:
        light = scene.lights[s.light]
        lines.append(
            f"L{s.light}  S = {num(s.transmittance)}, Iₗ = {rgb(light.intensity, 2)}: "
            f"[{num(m.kd)}·Od·{num(s.n_dot_l)} + {num(m.ks)}·{rgb(m.specular_color, 2)}·{num(s.r_dot_v)}^{num(m.shininess)}]"
            f" = [{rgb(s.diffuse)} + {rgb(s.specular)}]")
    if not ray.shadow and scene.lights:
        lines.append("no light faces this point (N·L ≤ 0 for every light): no shadow rays")
    lines.append(f"I_local = {rgb(ray.local)}")
    terms = []
    for child in ray.children:
        if child.kind == "transmitted":
            terms.append(f"kt·I_t = {num(h.kt)}·{rgb(child.color)}")
        elif child.tir:
            terms.append(f"(kr+kt)·I_r = {num(h.kr + h.kt)}·{rgb(child.color)}  (total internal reflection)")
        else:
            terms.append(f"kr·I_r = {num(h.kr)}·{rgb(child.color)}")
    if terms:
        lines.append(" + ".join(terms))
    if ray.stop:
        lines.append({"depth": "no further rays: max_depth reached (slide 24)",
                      "contribution": "no further rays: weight below min_contribution (slide 24)",
                      "miss": ""}[ray.stop])
    lines.append(f"I = {rgb(ray.color)}")
    return [line for line in lines if line]


def recompute(ray: Ray, scene: Scene) -> np.ndarray:
    """The colour from the numbers :func:`formula_lines` shows (a test checks it is I)."""
    if ray.hit is None:
        return np.array(scene.render.background)
    h = ray.hit
    light_sum = sum((s.transmittance * np.array(scene.lights[s.light].intensity)
                     * (np.array(s.diffuse) + np.array(s.specular)) for s in ray.shadow), np.zeros(3))
    return combine(np.array(h.ambient) + light_sum, h.kr, h.kt, ray.children)
