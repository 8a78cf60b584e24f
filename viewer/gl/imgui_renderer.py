"""Dear ImGui draw data rendered with moderngl only.

One shader program, one vertex buffer and one index buffer (grown, never
shrunk), and the textures ImGui 1.92 asks for through ``RendererHasTextures``
(``draw_data.textures``: create / update / destroy).  A port of imgui-bundle's
``python_backends/opengl_base_backend.py`` from PyOpenGL to moderngl, so the
same code draws into a GLFW window's framebuffer or an EGL offscreen one.

Texture ids handed to ImGui are GL names (``texture.glo``), so the app shows its
own moderngl textures with::

    imgui.image(imgui.ImTextureRef(tex.glo), (w, h), uv0=(0, 1), uv1=(1, 0))

(uv0/uv1 flip the rows: GL stores row 0 at the bottom, ImGui draws it on top).
"""

from __future__ import annotations

import ctypes

import moderngl
import numpy as np
from imgui_bundle import imgui

VERTEX_SHADER = """
#version 330
uniform mat4 ProjMtx;
in vec2 Position;
in vec2 UV;
in vec4 Color;
out vec2 Frag_UV;
out vec4 Frag_Color;
void main() {
    Frag_UV = UV;
    Frag_Color = Color;
    gl_Position = ProjMtx * vec4(Position.xy, 0.0, 1.0);
}
"""

FRAGMENT_SHADER = """
#version 330
uniform sampler2D Texture;
in vec2 Frag_UV;
in vec4 Frag_Color;
out vec4 Out_Color;
void main() {
    Out_Color = Frag_Color * texture(Texture, Frag_UV.st);
}
"""

# ImDrawVert is {ImVec2 pos; ImVec2 uv; ImU32 col}: 20 bytes, colour as 4 normalised bytes.
_VERTEX_FORMAT = "2f 2f 4f1"
assert imgui.VERTEX_SIZE == 20 and imgui.INDEX_SIZE == 4, "unexpected ImDrawVert/ImDrawIdx layout"


def ortho_projection(x: float, y: float, w: float, h: float) -> np.ndarray:
    """Orthographic matrix mapping ImGui's display rect (y down) to clip space (y up).

    ``[x, x+w] -> [-1, 1]`` and ``[y, y+h] -> [1, -1]``; returned column-major,
    as GLSL reads a ``mat4`` uniform.
    """
    left, right, top, bottom = x, x + w, y, y + h
    return np.array([
        [2.0 / (right - left), 0.0, 0.0, 0.0],
        [0.0, 2.0 / (top - bottom), 0.0, 0.0],
        [0.0, 0.0, -1.0, 0.0],
        [(right + left) / (left - right), (top + bottom) / (bottom - top), 0.0, 1.0],
    ], dtype="f4")


def _vector_bytes(vector, item_size: int) -> bytes:
    """Copy an ImVector (vtx_buffer / idx_buffer) out of C++ memory."""
    return ctypes.string_at(vector.data_address(), vector.size() * item_size)


class ImGuiRenderer:
    """Renders ``imgui.get_draw_data()`` into any moderngl framebuffer.

    Create it after ``imgui.create_context()`` with the moderngl context the
    frames will be drawn in; call :meth:`render` once per frame after
    ``imgui.render()``; call :meth:`release` before ``imgui.destroy_context()``.

    The renderer leaves blending on (``SRC_ALPHA, ONE_MINUS_SRC_ALPHA``), depth
    test and culling off, and the scissor at the whole framebuffer; a frame
    that needs other state sets it itself before drawing.
    """

    def __init__(self, ctx: moderngl.Context):
        if not imgui.get_current_context():
            raise RuntimeError("create an ImGui context (imgui.create_context()) first")
        self.ctx = ctx
        self.program = ctx.program(vertex_shader=VERTEX_SHADER, fragment_shader=FRAGMENT_SHADER)
        self.program["Texture"] = 0
        self.vbo = ctx.buffer(reserve=64 * 1024, dynamic=True)
        self.ibo = ctx.buffer(reserve=32 * 1024, dynamic=True)
        self.vao = ctx.vertex_array(
            self.program,
            [(self.vbo, _VERTEX_FORMAT, "Position", "UV", "Color")],
            index_buffer=self.ibo,
            index_element_size=4,
        )
        #: GL name -> moderngl texture, for ImGui's own textures and wrapped app textures.
        self.textures: dict[int, moderngl.Texture] = {}
        self._owned: set[int] = set()  # the GL names this renderer created (and may delete)

        io = imgui.get_io()
        io.backend_flags |= imgui.BackendFlags_.renderer_has_textures
        platform_io = imgui.get_platform_io()
        max_size = ctx.info["GL_MAX_TEXTURE_SIZE"]
        platform_io.renderer_texture_max_width = max_size
        platform_io.renderer_texture_max_height = max_size

    # --- textures: the RendererHasTextures protocol -------------------------------------

    def update_textures(self, textures) -> None:
        """Serve ImGui's texture requests (``draw_data.textures``): create, update, destroy."""
        for tex in textures:
            if tex.status != imgui.ImTextureStatus.ok:
                self._update_texture(tex)

    def _update_texture(self, tex: imgui.ImTextureData) -> None:
        status = tex.status
        if status == imgui.ImTextureStatus.want_create:
            if tex.format != imgui.ImTextureFormat.rgba32:
                raise ValueError(f"ImGui texture #{tex.unique_id}: only rgba32 is supported")
            pixels = tex.get_pixels_array()
            texture = self.ctx.texture((tex.width, tex.height), 4, pixels.tobytes())
            # Bilinear sampling is what ImGui's baked anti-aliased lines expect.
            texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
            texture.repeat_x = texture.repeat_y = False
            self.textures[texture.glo] = texture
            self._owned.add(texture.glo)
            tex.set_tex_id(texture.glo)
            tex.status = imgui.ImTextureStatus.ok
        elif status == imgui.ImTextureStatus.want_updates:
            texture = self.textures[tex.tex_id]
            pixels = tex.get_pixels_array().reshape(tex.height, tex.width, 4)
            # Only regions never used before are written, so uploading them now is safe.
            for r in tex.updates:
                block = np.ascontiguousarray(pixels[r.y:r.y + r.h, r.x:r.x + r.w])
                texture.write(block.tobytes(), viewport=(r.x, r.y, r.w, r.h))
            tex.status = imgui.ImTextureStatus.ok
        elif status == imgui.ImTextureStatus.want_destroy and tex.unused_frames > 0:
            self._destroy_texture(tex)

    def _destroy_texture(self, tex: imgui.ImTextureData) -> None:
        texture = self.textures.pop(tex.tex_id, None)
        if texture is not None and tex.tex_id in self._owned:
            self._owned.discard(tex.tex_id)
            texture.release()
        tex.set_tex_id(0)  # ImTextureID_Invalid
        tex.status = imgui.ImTextureStatus.destroyed

    def _texture_for(self, glo: int) -> moderngl.Texture:
        """The moderngl texture to bind for an ImGui texture id (a GL name).

        App textures not seen before are wrapped with ``ctx.external_texture``,
        which only records the name: the wrapper binds it, never deletes it.
        """
        texture = self.textures.get(glo)
        if texture is None:
            texture = self.ctx.external_texture(glo, (1, 1), 4, 0, "f1")
            self.textures[glo] = texture
        return texture

    # --- drawing ------------------------------------------------------------------------

    def render(self, draw_data: imgui.ImDrawData, framebuffer: moderngl.Framebuffer) -> None:
        """Draw ``draw_data`` into ``framebuffer``.

        ImGui works in points; the framebuffer has ``framebuffer_scale`` pixels
        per point (2 on a HiDPI screen), so the viewport and the scissor rects
        are scaled by it, while the projection stays in points.
        """
        self.update_textures(draw_data.textures)
        sx, sy = draw_data.framebuffer_scale.x, draw_data.framebuffer_scale.y
        pos, size = draw_data.display_pos, draw_data.display_size
        fb_w, fb_h = int(size.x * sx), int(size.y * sy)
        if fb_w <= 0 or fb_h <= 0 or draw_data.cmd_lists_count == 0:
            return

        vertices, indices, batches = self._gather(draw_data)
        self._upload(vertices, indices)

        ctx = self.ctx
        framebuffer.use()
        framebuffer.viewport = (0, 0, fb_w, fb_h)
        ctx.enable_only(moderngl.BLEND)
        # ImGui's recommended blend: premultiply colour, keep destination alpha meaningful.
        ctx.blend_func = (moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA,
                          moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA)
        ctx.blend_equation = moderngl.FUNC_ADD
        ctx.wireframe = False
        self.program["ProjMtx"].write(ortho_projection(pos.x, pos.y, size.x, size.y).tobytes())

        for first, count, clip, tex_id in batches:
            # Clip rect: points -> framebuffer pixels, then flip y (GL's origin is bottom-left).
            x0, y0 = (clip.x - pos.x) * sx, (clip.y - pos.y) * sy
            x1, y1 = (clip.z - pos.x) * sx, (clip.w - pos.y) * sy
            x0, y0 = max(x0, 0.0), max(y0, 0.0)
            x1, y1 = min(x1, fb_w), min(y1, fb_h)
            if x1 <= x0 or y1 <= y0:
                continue
            framebuffer.scissor = (int(x0), int(fb_h - y1), int(x1 - x0), int(y1 - y0))
            self._texture_for(tex_id).use(0)
            self.vao.render(moderngl.TRIANGLES, vertices=count, first=first)

        framebuffer.scissor = (0, 0, fb_w, fb_h)

    @staticmethod
    def _gather(draw_data: imgui.ImDrawData):
        """All draw lists as one vertex array, one index array and (first, count, clip, tex) batches.

        Each list's indices start at 0, so they are shifted by the number of
        vertices before it: one upload per frame instead of one per list.
        """
        vertex_parts, index_parts, batches = [], [], []
        vertex_base = index_base = 0
        for cmd_list in draw_data.cmd_lists:
            vertex_parts.append(_vector_bytes(cmd_list.vtx_buffer, imgui.VERTEX_SIZE))
            idx = np.frombuffer(_vector_bytes(cmd_list.idx_buffer, imgui.INDEX_SIZE), dtype="u4")
            index_parts.append(idx + np.uint32(vertex_base))
            for cmd in cmd_list.cmd_buffer:
                if cmd.elem_count == 0:
                    continue
                first = index_base + cmd.idx_offset
                batches.append((first, cmd.elem_count, cmd.clip_rect, cmd.get_tex_id()))
            vertex_base += cmd_list.vtx_buffer.size()
            index_base += idx.size
        return b"".join(vertex_parts), np.concatenate(index_parts).tobytes(), batches

    def _upload(self, vertices: bytes, indices: bytes) -> None:
        """Write the frame's geometry, growing the buffers (x2) when it does not fit."""
        for buffer, data in ((self.vbo, vertices), (self.ibo, indices)):
            if len(data) > buffer.size:
                buffer.orphan(max(len(data), 2 * buffer.size))
            buffer.write(data)

    # --- teardown -----------------------------------------------------------------------

    def release(self) -> None:
        """Destroy ImGui's textures (telling ImGui so) and the GL objects; idempotent."""
        if self.program is None:
            return
        if imgui.get_current_context():
            for tex in imgui.get_platform_io().textures:
                if tex.status != imgui.ImTextureStatus.destroyed and tex.ref_count == 1:
                    self._destroy_texture(tex)
            imgui.get_io().backend_flags &= ~imgui.BackendFlags_.renderer_has_textures
        for glo in list(self._owned):
            self.textures.pop(glo).release()
        self._owned.clear()
        self.textures.clear()
        for obj in (self.vao, self.vbo, self.ibo, self.program):
            obj.release()
        self.program = None
