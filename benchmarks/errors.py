"""How far an image is from a converged reference, and which settings are worth their time.

Errors are measured on what the screen shows: each linear value clamped to [0, 1] and
put through the scene's gamma, as ``raytree render`` writes a PNG (tracer.output.to_8bit),
but kept in floating point, so an 8-bit step is 1/255.
"""

from __future__ import annotations

import math

import numpy as np

#: One step of an 8-bit PNG.
STEP = 1.0 / 255.0


def shown(image: np.ndarray, gamma: float | None = None) -> np.ndarray:
    """The displayed value of each channel in [0, 1] (NaN → 0, clamp, x^(1/γ))."""
    x = np.clip(np.nan_to_num(image, nan=0.0, posinf=1.0, neginf=0.0), 0.0, 1.0)
    return x ** (1.0 / gamma) if gamma else x


def error_map(image: np.ndarray, reference: np.ndarray, gamma: float | None = None) -> np.ndarray:
    """Per pixel, the largest displayed error over the three channels, (H, W)."""
    return np.abs(shown(image, gamma) - shown(reference, gamma)).max(axis=2)


def image_error(image: np.ndarray, reference: np.ndarray, gamma: float | None = None) -> dict:
    """RMSE over all channels, the largest absolute error, and the share of pixels whose
    worst channel is off by more than one 8-bit step (1/255)."""
    diff = shown(image, gamma) - shown(reference, gamma)
    worst = np.abs(diff).max(axis=2)
    return {"rmse": float(np.sqrt(np.mean(diff * diff))), "max_abs": float(worst.max()),
            "share_off": float(np.mean(worst > STEP))}


def pareto_front(points: list[tuple[float, float]], tie: float = 0.0) -> list[int]:
    """Indices of the points (time, error) that no other point beats in both, by time.

    A point is dominated when another is no slower and no worse; of exact duplicates the
    first is kept. With ``tie`` > 0, errors within that relative margin of a faster
    point's count as equal (an error change smaller than the measurement means nothing).
    """
    order = sorted(range(len(points)), key=lambda k: (points[k][0], points[k][1], k))
    front, best = [], math.inf
    for k in order:
        if points[k][1] < best * (1.0 - tie):
            front.append(k)
            best = points[k][1]
    return front


def truncation_bound(scene) -> float:
    """An upper bound on what rays deeper than scene's max_depth would add to a pixel.

    Each node's children carry kr + kt of its weight (kr + kt on total internal
    reflection too), so the weights at depth d add up to at most G^d, G = max(kr + kt),
    and each ray adds at most L = max(local light, background) times its weight (the
    bound of tracer.limits): Σ_{d > D} G^d·L = G^(D+1)·L / (1 − G). Infinite if G ≥ 1.
    """
    materials = [scene.material_of(obj) for obj in scene.objects]
    g = max((m.kr + m.kt for m in materials), default=0.0)
    if g == 0.0:
        return 0.0
    if g >= 1.0:
        return math.inf
    r = scene.render
    intensity = sum(max(light.intensity) for light in scene.lights)
    local = max(m.ka * max(r.ambient) * max(m.color) + intensity * (m.kd * max(m.color) + m.ks * max(m.specular_color))
                for m in materials)
    if any(m.checker is not None for m in materials):
        local = max(local, max(m.ka * max(r.ambient) * max(m.checker.color2)
                               + intensity * (m.kd * max(m.checker.color2) + m.ks * max(m.specular_color))
                               for m in materials if m.checker is not None))
    return g ** (r.max_depth + 1) * max(local, max(r.background)) / (1.0 - g)


#: Errors closer than this (relative) count as equal on the report's Pareto fronts.
TIE = 0.01


def recommend(rows: list[dict], fits_live, final_share: float = 0.01, close: float = 1.25) -> dict:
    """From measured rows (``seconds``, ``rmse``, ``share_off``, ``label``) on the Pareto front:

    * live: the most accurate setting for which ``fits_live(row)`` holds, else the fastest;
    * final: the fastest setting with at most ``final_share`` of its pixels off by more
      than 1/255; if none is, the fastest whose RMSE is within ``close`` times the
      smallest measured (past it, more time buys little).
    """
    front = [rows[k] for k in pareto_front([(r["seconds"], r["rmse"]) for r in rows], TIE)]
    fits = [r for r in front if fits_live(r)]
    live = min(fits, key=lambda r: r["rmse"]) if fits else front[0]
    good = [r for r in front if r["share_off"] <= final_share]
    if good:
        final = min(good, key=lambda r: r["seconds"])
    else:
        best = min(r["rmse"] for r in front)
        final = min((r for r in front if r["rmse"] <= close * best), key=lambda r: r["seconds"])
    return {"live": live, "final": final, "final_meets": bool(good), "live_fits": bool(fits)}
