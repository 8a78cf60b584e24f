"""Where frames are drawn: a GLFW window or an EGL offscreen framebuffer.

Both targets own a moderngl context, a framebuffer, an ImGui context and an
:class:`~viewer.gl.imgui_renderer.ImGuiRenderer`, and run the *same* frame
function through :meth:`GLTarget.draw_frame`::

    def frame(ctx, fbo, width, height):   # width, height: framebuffer pixels
        fbo.clear(0.1, 0.1, 0.1, 1.0)
        ...moderngl draws...
        imgui.begin("panel"); imgui.text("hello"); imgui.end()

    run_window(frame, "raytree")                   # interactive
    rgb = render_offscreen(frame, (640, 360))      # (360, 640, 3) uint8, top row first

ImGui positions are in points; a HiDPI framebuffer has ``scale`` pixels per point.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import moderngl
import numpy as np
from imgui_bundle import imgui, implot

from viewer.fonts import load_fonts

from .imgui_renderer import ImGuiRenderer

#: ``frame(ctx, fbo, width, height)``: issue moderngl draws and imgui calls for one frame;
#: returning ``False`` asks ``run_window`` to stop (any other value, None included, goes on).
FrameFn = Callable[[moderngl.Context, moderngl.Framebuffer, int, int], None]


class GLTarget:
    """What the window and the offscreen target share: ImGui set-up and one frame.

    Subclasses set ``self.ctx`` and ``self.fbo``, call :meth:`_init_imgui`, and
    implement :meth:`framebuffer_size` and :meth:`_update_io`.
    """

    ctx: moderngl.Context
    fbo: moderngl.Framebuffer
    renderer: ImGuiRenderer

    def _init_imgui(self) -> None:
        self.imgui_context = imgui.create_context()
        imgui.set_current_context(self.imgui_context)
        self.io = imgui.get_io()
        self.io.set_ini_filename(None)  # no imgui.ini written into the working directory
        self.io.config_flags |= imgui.ConfigFlags_.docking_enable   # panes the teacher rearranges
        self.implot_context = implot.create_context()                # the convergence plot
        self.fonts = load_fonts(self.io)
        self.renderer = ImGuiRenderer(self.ctx)
        self.frame_count = 0

    def framebuffer_size(self) -> tuple[int, int]:
        """Framebuffer size in pixels."""
        raise NotImplementedError

    def _update_io(self) -> None:
        """Set io.display_size (points), io.display_framebuffer_scale and io.delta_time."""
        raise NotImplementedError

    def draw_frame(self, frame: FrameFn):
        """Run ``frame`` once between ``imgui.new_frame()`` and drawing its UI on top.

        The framebuffer is bound with viewport and scissor covering it all; the
        ImGui draw data is rendered after ``frame`` returns, over what it drew.
        Returns what ``frame`` returned (``run_window`` stops on ``False``). If ``frame``
        raises, what it left open is closed and the frame ended before the error goes on
        up: the next frame can be drawn.
        """
        imgui.set_current_context(self.imgui_context)
        implot.set_current_context(self.implot_context)
        self._update_io()
        width, height = self.framebuffer_size()
        self.fbo.use()
        self.fbo.viewport = (0, 0, width, height)
        self.fbo.scissor = (0, 0, width, height)
        imgui.new_frame()
        opened = imgui.internal.ErrorRecoveryState()
        imgui.internal.error_recovery_store_state(opened)
        try:
            result = frame(self.ctx, self.fbo, width, height)
        except Exception:
            self._recover(opened)
            raise
        imgui.render()
        self.renderer.render(imgui.get_draw_data(), self.fbo)
        self._after_frame()
        self.frame_count += 1
        return result

    def _recover(self, opened) -> None:
        """A frame raised: close what it left open (windows, children, pushed styles) and
        end it, so that the next frame can begin (ImGui's error recovery)."""
        io = imgui.get_io()
        asserting, io.config_error_recovery_enable_assert = io.config_error_recovery_enable_assert, False
        try:
            imgui.internal.error_recovery_try_to_recover_state(opened)
            imgui.render()
        finally:
            io.config_error_recovery_enable_assert = asserting
        self._after_frame()

    def _after_frame(self) -> None:
        """Hook after a frame has consumed its input (the window releases held modifiers)."""

    def present(self) -> None:
        """Show the frame (swap buffers); nothing to do offscreen."""

    def read_rgb(self) -> np.ndarray:
        """The framebuffer as an (H, W, 3) uint8 array, top row first."""
        width, height = self.framebuffer_size()
        self.fbo.use()
        data = self.fbo.read(viewport=(0, 0, width, height), components=3, alignment=1)
        return np.frombuffer(data, dtype=np.uint8).reshape(height, width, 3)[::-1].copy()

    def save_png(self, path: str | Path) -> None:
        """Write :meth:`read_rgb` as a PNG."""
        from PIL import Image

        Image.fromarray(self.read_rgb()).save(path)

    def close(self) -> None:
        """Release the renderer, the ImGui context and the GL context; idempotent."""
        if getattr(self, "imgui_context", None) is not None:
            imgui.set_current_context(self.imgui_context)
            self.renderer.release()
            implot.destroy_context(self.implot_context)
            imgui.destroy_context(self.imgui_context)
            self.imgui_context = None
        self._close_gl()

    def _close_gl(self) -> None:
        raise NotImplementedError

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Offscreen(GLTarget):
    """EGL standalone context drawing into an RGBA8 + depth framebuffer; no display needed.

    ``scale`` simulates a HiDPI screen: the framebuffer has ``size`` pixels and
    ImGui sees ``size / scale`` points.  ``delta_time`` is fixed so frames repeat
    exactly.  Input can be fed through ``self.io`` (``io.add_mouse_pos_event`` ...).
    """

    def __init__(self, size: tuple[int, int] = (640, 360), scale: float = 1.0,
                 delta_time: float = 1.0 / 60.0):
        self.size = (int(size[0]), int(size[1]))
        self.scale = float(scale)
        self.delta_time = delta_time
        self.ctx = moderngl.create_standalone_context(backend="egl", require=330)
        self.color = self.ctx.texture(self.size, 4)
        self.depth = self.ctx.depth_renderbuffer(self.size)
        self.fbo = self.ctx.framebuffer(color_attachments=[self.color], depth_attachment=self.depth)
        self._init_imgui()

    def framebuffer_size(self) -> tuple[int, int]:
        return self.size

    def _update_io(self) -> None:
        self.io.display_size = (self.size[0] / self.scale, self.size[1] / self.scale)
        self.io.display_framebuffer_scale = (self.scale, self.scale)
        self.io.delta_time = self.delta_time

    def _close_gl(self) -> None:
        if self.ctx is not None:
            self.ctx.release()
            self.ctx = None


class Window(GLTarget):
    """A GLFW window with an OpenGL 3.3 core context, vsync and GLFW input fed to ImGui.

    ``draw_frame`` polls events first; call ``present()`` after it (and after
    any ``read_rgb()``, which reads the back buffer) to show the frame.
    """

    def __init__(self, title: str = "raytree", size: tuple[int, int] = (1280, 720),
                 vsync: bool = True, visible: bool = True):
        import glfw

        from .glfw_input import GlfwInput

        self._glfw = glfw
        if not glfw.init():
            raise RuntimeError("glfw.init() failed (is there a display? DISPLAY unset?)")
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.SCALE_TO_MONITOR, True)  # HiDPI on Windows / X11
        glfw.window_hint(glfw.VISIBLE, visible)
        self.window = glfw.create_window(int(size[0]), int(size[1]), title, None, None)
        if not self.window:
            glfw.terminate()
            raise RuntimeError("glfw.create_window() failed: no OpenGL 3.3 core context")
        glfw.make_context_current(self.window)
        glfw.swap_interval(1 if vsync else 0)
        self.ctx = moderngl.create_context(require=330)
        self.fbo = self.ctx.screen
        self._init_imgui()
        self.input = GlfwInput(self.window)
        self._last_time = None
        self._windowed_rect = None

    @property
    def should_close(self) -> bool:
        return bool(self._glfw.window_should_close(self.window))

    def framebuffer_size(self) -> tuple[int, int]:
        return self._glfw.get_framebuffer_size(self.window)

    def _update_io(self) -> None:
        glfw = self._glfw
        glfw.poll_events()  # callbacks write into the (current) ImGui context's io
        self.input.flush_keys()
        win_w, win_h = glfw.get_window_size(self.window)
        fb_w, fb_h = glfw.get_framebuffer_size(self.window)
        self.io.display_size = (win_w, win_h)
        if win_w > 0 and win_h > 0:  # minimised windows have size 0
            self.io.display_framebuffer_scale = (fb_w / win_w, fb_h / win_h)
        now = glfw.get_time()
        dt = 1.0 / 60.0 if self._last_time is None else now - self._last_time
        self.io.delta_time = max(dt, 1e-4)  # ImGui asserts on delta_time <= 0
        self._last_time = now

    def present(self) -> None:
        self._glfw.swap_buffers(self.window)

    def _after_frame(self) -> None:
        self.input.flush_releases()

    def wake(self) -> None:
        """End a :meth:`wait_events` now; any thread may call it (glfwPostEmptyEvent)."""
        self._glfw.post_empty_event()

    def wait_events(self, timeout: float) -> None:
        """Sleep until input arrives or ``timeout`` seconds pass (the frame pacer's pause)."""
        if timeout > 0:
            self._glfw.wait_events_timeout(timeout)

    def toggle_fullscreen(self) -> None:
        """Switch between a window and the primary monitor's full screen (the "F" key)."""
        glfw = self._glfw
        if self._windowed_rect is None:
            self._windowed_rect = (*glfw.get_window_pos(self.window),
                                   *glfw.get_window_size(self.window))
            monitor = glfw.get_primary_monitor()
            mode = glfw.get_video_mode(monitor)
            glfw.set_window_monitor(self.window, monitor, 0, 0, mode.size.width,
                                    mode.size.height, mode.refresh_rate)
        else:
            x, y, w, h = self._windowed_rect
            glfw.set_window_monitor(self.window, None, x, y, w, h, 0)
            self._windowed_rect = None

    def _close_gl(self) -> None:
        if self.window is not None:
            self.ctx.release()
            self._glfw.destroy_window(self.window)
            self._glfw.terminate()
            self.window = None


def run_window(frame: FrameFn, title: str = "raytree", size: tuple[int, int] = (1280, 720),
               frames: int | None = None, screenshot: str | Path | None = None,
               vsync: bool = True) -> np.ndarray | None:
    """Open a window and draw ``frame`` until it is closed, ``frame`` returns ``False``,
    or ``frames`` frames are drawn.

    With ``screenshot``, the last frame's default framebuffer (unless the window
    was closed by its close button) is written there as a PNG, read before the
    buffer swap, and also returned as (H, W, 3) uint8.
    """
    last = None
    with Window(title, size, vsync=vsync) as window:
        while not window.should_close:
            keep_going = window.draw_frame(frame)
            done = keep_going is False or (frames is not None and window.frame_count >= frames)
            if done and screenshot is not None:
                last = window.read_rgb()
                from PIL import Image

                Image.fromarray(last).save(screenshot)
            window.present()
            if done:
                break
    return last


def render_offscreen(frame: FrameFn, size: tuple[int, int] = (640, 360), frames: int = 3,
                     scale: float = 1.0) -> np.ndarray:
    """Draw ``frame`` ``frames`` times into an EGL framebuffer and return the last one.

    A few frames let ImGui settle: windows auto-size on their first frames.
    Returns (H, W, 3) uint8, top row first.
    """
    with Offscreen(size, scale=scale) as target:
        for _ in range(frames):
            target.draw_frame(frame)
        return target.read_rgb()
