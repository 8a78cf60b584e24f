"""The observer's camera of the 3D pane: numpy only, no GL.

The lecture's camera (VRP, VPN, up → u, v, n; window; eye) makes the traced
image. The 3D pane needs a *second* camera that looks at all of it from outside:
an orbit camera turning around a target point. Its matrices follow OpenGL's
conventions (eye space looks down −z, clip space −w ≤ x, y, z ≤ w) and are
numpy float32 4×4 in column-vector form, ``clip = P · V · [p, 1]``: upload
``M.T`` (or ``M.T.tobytes()``) for a GLSL ``mat4``.

"View from the eye" lines the pane up with the traced image: the lecture's
basis (u = n × v right, v up, n forward) is exactly ``look_at`` from the eye
along n with the same up, because both make v by Gram–Schmidt,
v ∝ up − (up·n) n (slide 4).
"""

from __future__ import annotations

import math

import numpy as np

from tracer.camera import Camera

PITCH_LIMIT = 89.0           # degrees: keep the orbit away from the up axis, where look_at fails
# Bounded navigation, in radii of the scene's bounding sphere: from this far out the scene
# still fills a seventh of the pane; the target (looked at) stays this near its centre.
FAR_LIMIT, NEAR_LIMIT, PAN_LIMIT = 20.0, 1e-3, 2.0


def _unit(v) -> np.ndarray:
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def look_at(eye, target, up) -> np.ndarray:
    """World → eye space: rows s = f × up', u = s × f, −f, with f = (target − eye)/|…|."""
    eye = np.asarray(eye, np.float64)
    f = _unit(np.asarray(target, np.float64) - eye)
    s = _unit(np.cross(f, np.asarray(up, np.float64)))
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m.astype(np.float32)


def perspective(fov_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """gluPerspective: vertical field of view ``fov_deg``, width/height ``aspect``."""
    f = 1.0 / math.tan(math.radians(fov_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = f / aspect, f
    m[2, 2], m[2, 3] = (far + near) / (near - far), 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m.astype(np.float32)


def frustum(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """glFrustum: an off-axis perspective, the near-plane rectangle given directly."""
    m = np.zeros((4, 4))
    m[0, 0], m[0, 2] = 2 * near / (right - left), (right + left) / (right - left)
    m[1, 1], m[1, 2] = 2 * near / (top - bottom), (top + bottom) / (top - bottom)
    m[2, 2], m[2, 3] = (far + near) / (near - far), 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m.astype(np.float32)


def fov_for_window(window, eye_en: float) -> float:
    """Vertical field of view of the lecture camera, in degrees:

        fov = 2 atan((wt − wb) / (2 |e_n|))

    where e_n is the eye's n coordinate (−E: the eye is E behind the view
    plane). Exact only when the window is centred on the eye's foot
    (wl + wr = 2 e_u, wb + wt = 2 e_v); otherwise use :func:`window_frustum`.
    The matching aspect (width/height) is :func:`window_aspect`.
    """
    _, _, wb, wt = window
    return math.degrees(2.0 * math.atan((wt - wb) / (2.0 * abs(eye_en))))


def window_aspect(window) -> float:
    """(wr − wl) / (wt − wb): the viewport aspect at which the window is not stretched."""
    wl, wr, wb, wt = window
    return (wr - wl) / (wt - wb)


def window_frustum(camera: Camera, near: float, far: float) -> np.ndarray:
    """The projection that maps the lecture's window exactly onto the viewport, with the
    view of :func:`view_from_eye`: an off-axis frustum scaled from the window (at
    distance E = |e_n|) to the near plane, (w − e) · near / E."""
    wl, wr, wb, wt = camera.window
    eu, ev, en = camera.eye
    k = near / abs(en)
    return frustum((wl - eu) * k, (wr - eu) * k, (wb - ev) * k, (wt - ev) * k, near, far)


def view_from_eye(camera: Camera) -> OrbitCamera:
    """An orbit camera at the lecture's eye looking along n (at the eye's foot on the
    view plane), with the lecture's up and field of view: it sees what the tracer traced."""
    eye = camera.eye_world
    target = eye + abs(camera.eye[2]) * camera.n
    orbit = OrbitCamera(target, 1.0, 0.0, 0.0, up=camera.up)
    orbit.look_from(eye, target, camera.up, fov_for_window(camera.window, camera.eye[2]))
    return orbit


def project(points, view, proj, viewport):
    """World points → (screen (N,2), depth (N,), visible (N,)) for labels drawn with ImGui.

    ``viewport`` is the pane's (x, y, w, h) with a *top-left* origin, y down (ImGui's
    convention, in its units); screen = (x + (ndc_x + 1)/2 w, y + (1 − ndc_y)/2 h).
    ``depth`` is the window depth in [0, 1] (GL's default depth range); ``visible``
    says the point is in front of the camera and inside the view volume.
    """
    p = np.asarray(points, np.float64).reshape(-1, 3)
    clip = np.c_[p, np.ones(len(p))] @ (np.asarray(proj, np.float64) @ np.asarray(view, np.float64)).T
    w = clip[:, 3]
    safe = np.where(np.abs(w) > 1e-12, w, 1e-12)
    ndc = clip[:, :3] / safe[:, None]
    x, y, width, height = viewport
    screen = np.stack([x + (ndc[:, 0] + 1.0) * 0.5 * width, y + (1.0 - ndc[:, 1]) * 0.5 * height], -1)
    visible = (w > 0) & np.all(np.abs(ndc) <= 1.0, axis=1)
    return screen, (ndc[:, 2] + 1.0) * 0.5, visible


class OrbitCamera:
    """An observer turning around ``target`` at ``distance``, independent of the scene.

    The eye sits at target + distance · d, with d from yaw (around ``up``) and
    pitch (above the plane ⟂ up)::

        d = cos(pitch) (sin(yaw) e₂ + cos(yaw) e₁) + sin(pitch) ŵ

    ŵ = up, e₁ = z made ⟂ ŵ, e₂ = ŵ × e₁ (for up = y: e₁ = z, e₂ = x).
    """

    degrees_per_pixel = 0.4      # rotate(): mouse pixels → degrees
    zoom_factor = 0.9            # zoom(): distance × zoom_factor per step in

    def __init__(self, target, distance: float, yaw_deg: float, pitch_deg: float,
                 fov_deg: float = 40.0, up=(0.0, 1.0, 0.0)):
        self.target = np.asarray(target, np.float64).copy()
        self.distance = float(distance)
        self.yaw = float(yaw_deg)
        self.pitch = float(pitch_deg)
        self.fov = float(fov_deg)
        self.up = _unit(up)

    def _basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = self.up
        ref = np.array([0.0, 0.0, 1.0]) if abs(w[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        e1 = _unit(ref - np.dot(ref, w) * w)
        return e1, np.cross(w, e1), w

    def direction(self) -> np.ndarray:
        """Unit vector from the target to the eye."""
        e1, e2, w = self._basis()
        yaw, pitch = math.radians(self.yaw), math.radians(self.pitch)
        return math.cos(pitch) * (math.sin(yaw) * e2 + math.cos(yaw) * e1) + math.sin(pitch) * w

    def eye_position(self) -> np.ndarray:
        return self.target + self.distance * self.direction()

    def view_matrix(self) -> np.ndarray:
        return look_at(self.eye_position(), self.target, self.up)

    def projection_matrix(self, aspect: float, near: float | None = None, far: float | None = None) -> np.ndarray:
        """Perspective of vertical fov ``self.fov``; near/far default to distance/100 and ×100."""
        near = self.distance * 0.01 if near is None else near
        far = self.distance * 100.0 if far is None else far
        return perspective(self.fov, aspect, near, far)

    def rotate(self, dx: float, dy: float) -> None:
        """Mouse drag by (dx, dy) pixels, y down: right turns the scene right, down looks from above."""
        self.yaw -= dx * self.degrees_per_pixel
        self.pitch = float(np.clip(self.pitch + dy * self.degrees_per_pixel, -PITCH_LIMIT, PITCH_LIMIT))

    def zoom(self, steps: float) -> None:
        """Scroll: ``steps`` > 0 moves closer (distance × 0.9 per step)."""
        self.distance *= self.zoom_factor ** steps

    def pan(self, dx: float, dy: float, viewport_height: float = 600.0) -> None:
        """Move the target with the mouse by (dx, dy) pixels (y down) in a pane of that height:
        the scene follows the mouse at the target's depth."""
        view = self.view_matrix().astype(np.float64)
        right, up = view[0, :3], view[1, :3]
        per_pixel = 2.0 * self.distance * math.tan(math.radians(self.fov) / 2.0) / viewport_height
        self.target = self.target + per_pixel * (-dx * right + dy * up)

    def fit(self, center, radius: float, aspect: float = 1.0) -> None:
        """Look at ``center`` from far enough that a sphere of ``radius`` fills the view."""
        half = math.radians(self.fov) / 2.0
        half = min(half, math.atan(math.tan(half) * aspect))   # the narrower of the two fovs
        self.target = np.asarray(center, np.float64).copy()
        self.distance = 1.05 * float(radius) / math.sin(half)

    def finite(self) -> bool:
        return bool(np.isfinite(self.target).all() and np.isfinite([self.distance, self.yaw, self.pitch]).all())

    def near(self, center, radius: float) -> bool:
        """Whether the camera is within the bounds :meth:`keep_near` keeps it in."""
        if not self.finite():
            return False
        slack = 1.0 + 1e-9
        return (NEAR_LIMIT * radius / slack <= self.distance <= FAR_LIMIT * radius * slack
                and float(np.linalg.norm(self.target - np.asarray(center, np.float64))) <= PAN_LIMIT * radius * slack)

    def keep_near(self, center, radius: float) -> bool:
        """Bounded navigation: the distance kept within [NEAR_LIMIT, FAR_LIMIT]·radius and
        the target within PAN_LIMIT·radius of ``center``, so the scene stays in view.
        False where the camera is not finite (only a reset brings it back)."""
        if not self.finite() or not (np.isfinite(center).all() and 0.0 < radius < math.inf):
            return self.finite()
        center = np.asarray(center, np.float64)
        self.distance = float(np.clip(self.distance, NEAR_LIMIT * radius, FAR_LIMIT * radius))
        offset = self.target - center
        far = float(np.linalg.norm(offset))
        if far > PAN_LIMIT * radius:
            self.target = center + offset * (PAN_LIMIT * radius / far)
        return True

    def look_from(self, eye, target, up, fov_deg: float) -> None:
        """Stand exactly at ``eye`` looking at ``target`` with ``up`` (yaw and pitch solved
        from d = (eye − target)/|…|; pitch is not clamped, so the view is exact)."""
        self.up = _unit(up)
        self.target = np.asarray(target, np.float64).copy()
        offset = np.asarray(eye, np.float64) - self.target
        self.distance = float(np.linalg.norm(offset))
        d = offset / self.distance
        e1, e2, w = self._basis()
        self.pitch = math.degrees(math.asin(float(np.clip(np.dot(d, w), -1.0, 1.0))))
        self.yaw = math.degrees(math.atan2(float(np.dot(d, e2)), float(np.dot(d, e1))))
        self.fov = float(fov_deg)
