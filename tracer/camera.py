"""The viewing coordinate system (slides 2–12): VRP, VPN, up → u, v, n, M; window, eye, pixels.

    v = up' / |up'|,   up' = up − (up·n) n        (slide 4)
    u = n × v                                     (left-handed: u right, v up, n into the scene)
    M = [u; v; n]  (rows)                         (slide 7)
    WCS → VCS:  [a b c] = (p − r) Mᵀ              (slide 8)
    VCS → WCS:  p = [a b c] M + r
    pixel (i, j) = (u_i, v_j, 0),  u_i = wl + iΔu,  v_j = wt − jΔv    (slide 11)
    dir_ij = ((u_i, v_j, 0) − e) M                (slide 12)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from tracer.limits import unit

Vec3 = tuple[float, float, float]

#: |up' | below this (relative to |up|) counts as "up parallel to n": no v exists.
PARALLEL_TOLERANCE = 1e-6


class CameraError(ValueError):
    """The camera has no valid VCS (for example, ``up`` parallel to ``n``)."""


def angles_to_vpn(phi_deg: float, theta_deg: float) -> Vec3:
    """n = (sin φ cos θ, sin φ sin θ, cos φ)  (slide 3)."""
    phi, theta = np.radians(phi_deg), np.radians(theta_deg)
    return (
        float(np.sin(phi) * np.cos(theta)),
        float(np.sin(phi) * np.sin(theta)),
        float(np.cos(phi)),
    )


@dataclass(frozen=True)
class Camera:
    """The lecture's camera. ``vpn`` and ``up`` need not be unit; ``eye`` is in VCS."""

    vrp: Vec3 = (0.0, 0.0, 0.0)
    vpn: Vec3 = (0.0, 0.0, 1.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    window: tuple[float, float, float, float] = (-1.0, 1.0, -0.75, 0.75)
    eye: Vec3 = (0.0, 0.0, -2.0)

    def __post_init__(self):
        self.M  # noqa: B018 -- derive the frame now so a bad camera fails at construction

    @cached_property
    def n(self) -> np.ndarray:
        """n = vpn/|vpn|, scaled by a power of two first (exact), so any finite vpn gives it."""
        n = unit(self.vpn)
        if not n.any():
            raise CameraError(f"vpn {list(self.vpn)} has zero length: it gives no view direction n")
        return n

    @cached_property
    def v(self) -> np.ndarray:
        # up scaled by a power of two (exact, so the same bits as up itself for any usual
        # up): up·n cannot overflow for up = [1e308, 1e308, 1e308].
        up = np.asarray(self.up, dtype=np.float64)
        big = float(np.abs(up).max()) if np.isfinite(up).all() else 0.0
        up = np.ldexp(up, -math.frexp(big)[1]) if big > 0.0 else up
        up_prime = up - np.dot(up, self.n) * self.n
        length = np.linalg.norm(up_prime)
        if not length > PARALLEL_TOLERANCE * np.linalg.norm(up):
            raise CameraError(
                f"up {list(self.up)} is parallel to the view-plane normal n = "
                f"{np.round(self.n, 6).tolist()}: up' = up − (up·n)n is zero, so v is undefined; "
                "choose an up that is not along n"
            )
        return up_prime / length

    @cached_property
    def u(self) -> np.ndarray:
        return np.cross(self.n, self.v)

    @cached_property
    def M(self) -> np.ndarray:
        """3×3, rows u, v, n: a VCS row vector times M is a WCS direction."""
        return np.vstack([self.u, self.v, self.n])

    @cached_property
    def eye_world(self) -> np.ndarray:
        """eye = e M + r  (slide 10, step 3)."""
        return self.to_wcs(self.eye)

    def to_vcs(self, p) -> np.ndarray:
        """[a b c] = (p − r) Mᵀ  (slide 8). ``p`` may be (3,) or (N, 3)."""
        return (np.asarray(p, dtype=np.float64) - np.asarray(self.vrp)) @ self.M.T

    def to_wcs(self, abc) -> np.ndarray:
        """p = [a b c] M + r  (slide 8). ``abc`` may be (3,) or (N, 3)."""
        return np.asarray(abc, dtype=np.float64) @ self.M + np.asarray(self.vrp)

    def pixel_step(self, width: int, height: int) -> tuple[float, float]:
        """Δu = (wr − wl)/MAXCOL, Δv = (wt − wb)/MAXROW  (slide 11)."""
        wl, wr, wb, wt = self.window
        return (wr - wl) / (width - 1), (wt - wb) / (height - 1)

    def pixel_point(self, i, j, width: int, height: int) -> np.ndarray:
        """The window point (u_i, v_j, 0) of pixel (i, j), row 0 at the top, in VCS."""
        du, dv = self.pixel_step(width, height)
        wl, _, _, wt = self.window
        i, j = np.broadcast_arrays(np.asarray(i, dtype=np.float64), np.asarray(j, dtype=np.float64))
        return np.stack([wl + i * du, wt - j * dv, np.zeros_like(i)], axis=-1)

    def primary_direction(self, i, j, width: int, height: int) -> np.ndarray:
        """dir_ij = ((u_i, v_j, 0) − e) M  (slide 12), not normalised, in WCS."""
        return (self.pixel_point(i, j, width, height) - np.asarray(self.eye)) @ self.M

    def window_corners_world(self) -> np.ndarray:
        """The window's corners (wl,wb), (wr,wb), (wr,wt), (wl,wt) on the view plane, in WCS."""
        wl, wr, wb, wt = self.window
        return self.to_wcs([[wl, wb, 0.0], [wr, wb, 0.0], [wr, wt, 0.0], [wl, wt, 0.0]])
