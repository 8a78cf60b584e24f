"""The 3D pane: the scene as a GL preview, the traced image on the view window, lines, points.

Not the ray tracer: objects are tessellated (``viewer.geometry``) and shaded with
Blinn–Phong, H = (L + V)/|L + V|, I = 0.2 Od + h (N·V) Od + Σ 0.8 Iₗ (Od (N·L) + ks Os (N·H)ⁿ),
from the scene's lights plus a headlight h at the observer (ka, kd are ignored: a
preview shows every surface's colour, even a mirror's of kd = 0.07). Checker materials use
the tracer's rule (``color2`` where ⌊x/s⌋ + ⌊y/s⌋ + ⌊z/s⌋ is odd, world
coordinates, the point taken just inside the surface); glass (kt > 0) is drawn
translucent, alpha = 1 − 0.8 kt, after everything else; mirrors (kr > 0) get a
sky-coloured sheen.

Lines (ray trees, the u, v, n frame, the window) and point markers are screen-space
quads, one instance per segment: 10 000 segments are one draw call, widths are
framebuffer pixels times ``width_scale`` (the pixels per point of a HiDPI frame), dashes
come from the distance along the segment in pixels, one dash unit a line width. A
``see_through`` layer is drawn as RayTree does, so rays behind objects show dimmed: its
parts behind a surface at alpha 0.3 (a depth test that passes where the surface is
nearer), then solid with the usual depth test. Past
``CACHED_SEGMENTS`` the layers are drawn so once into a texture (with their depth) when
what they depend on has stood still for a frame, and composited from it until it moves;
while it moves (a student dragging the view) the whole view is drawn at 1/DRAFT_SCALE of
the pane's resolution (1/COARSE_DRAFT_SCALE past COARSE_DRAFT_SEGMENTS) and scaled up
(with ``draft_when_moving``, as the window has it; snapshots draw each frame whole), as
ParaView reduces its image while the camera turns.

Matrices are numpy 4×4 in column-vector form (``viewer.orbit``). ``draw`` leaves
blending on and depth test and culling off, as ``ImGuiRenderer`` expects.
"""

from __future__ import annotations

import moderngl
import numpy as np

from tracer import shapes
from tracer.scene import Scene
from viewer.geometry import object_mesh, scene_extent
from viewer.lines import SOLID, LineSet

MAX_LIGHTS = 8
SEE_THROUGH_ALPHA = 0.3          # RayTree's first, depth-test-free pass
HEADLIGHT = 0.3                  # intensity of the light at the observer's eye
LINE_DEPTH_BIAS = 2e-4           # NDC z pulled towards the viewer: rays ending on a surface stay whole
POINT = 4                        # the line shader's fifth pattern: a zero-length segment drawn as a disc
PATTERN = 10                     # the column of a line row (start 3, end 3, RGBA 4) that holds its pattern

#: Line layers with more segments than this in all are drawn into a texture and reused while
#: nothing they depend on changes (the camera, the layers, the surfaces hiding them): on
#: llvmpipe 10,000 long segments cost ~130 ms a frame drawn, ~4 ms composited.
CACHED_SEGMENTS = 2000
#: While such layers move, the view is drawn at 1/DRAFT_SCALE of the resolution on each
#: axis (lines as wide in the frame's pixels) and scaled up: llvmpipe rasterises about half
#: the lines' blocks. The picture is whole again the first frame everything stands still.
DRAFT_SCALE = 2
#: Past COARSE_DRAFT_SEGMENTS in all, at 1/COARSE_DRAFT_SCALE: 10,000 long segments still
#: cost +53-64 ms of a moving frame at 1/2 on llvmpipe, +39-40 ms at 1/3 (a softer draft
#: while the view turns, as ParaView coarsens its image more the more it has to draw).
COARSE_DRAFT_SEGMENTS, COARSE_DRAFT_SCALE = 6000, 3

MESH_VS = """#version 330
uniform mat4 view; uniform mat4 proj;
in vec3 in_position; in vec3 in_normal;
out vec3 v_world; out vec3 v_normal;
void main() { v_world = in_position; v_normal = in_normal; gl_Position = proj * view * vec4(in_position, 1.0); }
"""
#: The 3D pane's shading; N_LIGHTS is compiled in (mesh_fs), one program per light count:
#: a loop with a constant count and arrays of that size unroll, and on llvmpipe that took
#: the Whitted scene's meshes from 6 to 3 ms a frame (a uniform count indexes by gathers).
MESH_FS = """#version 330
#define N_LIGHTS %d
uniform vec3 eye; uniform float headlight;
uniform vec3 light_pos[N_LIGHTS > 0 ? N_LIGHTS : 1]; uniform vec3 light_rgb[N_LIGHTS > 0 ? N_LIGHTS : 1];
uniform vec3 color; uniform vec3 color2; uniform float checker_size;   // 0: no checker
uniform vec3 spec_color; uniform float ks; uniform float shininess; uniform float kr; uniform float alpha;
in vec3 v_world; in vec3 v_normal; out vec4 f_color;
void main() {
    vec3 n_out = normalize(v_normal);
    vec3 od = color;
    if (checker_size > 0.0) {                       // the tracer's solid checker, just inside
        ivec3 c = ivec3(floor((v_world - n_out * 1e-3 * checker_size) / checker_size));
        if (((c.x + c.y + c.z) & 1) != 0) od = color2;
    }
    vec3 V = normalize(eye - v_world);
    vec3 N = dot(n_out, V) < 0.0 ? -n_out : n_out;   // two-sided: planes, triangles, insides
    vec3 rgb = 0.2 * od + headlight * max(dot(N, V), 0.0) * od;
    for (int k = 0; k < N_LIGHTS; ++k) {
        vec3 L = normalize(light_pos[k] - v_world);
        vec3 H = normalize(L + V);
        float spec = dot(N, L) > 0.0 ? pow(max(dot(N, H), 0.0), shininess) : 0.0;
        rgb += light_rgb[k] * (od * max(dot(N, L), 0.0) + max(ks, 0.6 * kr) * spec * spec_color);
    }
    vec3 R = reflect(-V, N);                        // a mirror's fake sky: brighter upwards
    vec3 sky = mix(vec3(0.25, 0.25, 0.28), vec3(0.8, 0.88, 1.0), 0.5 + 0.5 * R.y);
    f_color = vec4(mix(rgb, sky * (0.5 + 0.5 * od), 0.5 * kr), alpha);
}
"""
IMAGE_VS = """#version 330
uniform mat4 view; uniform mat4 proj;
in vec3 in_position; in vec2 in_uv; out vec2 v_uv;
void main() { v_uv = in_uv; gl_Position = proj * view * vec4(in_position, 1.0); }
"""
IMAGE_FS = """#version 330
uniform sampler2D image; uniform float alpha;
in vec2 v_uv; out vec4 f_color;
void main() { vec4 t = texture(image, v_uv); if (t.a < 0.01) discard; f_color = vec4(t.rgb, t.a * alpha); }
"""
LAYER_VS = """#version 330
in vec2 in_corner; void main() { gl_Position = vec4(in_corner, 0.0, 1.0); }
"""
LAYER_FS = """#version 330
uniform sampler2D layer; uniform sampler2D layer_depth; uniform ivec2 origin;
out vec4 f_color;
void main() {                                        // the cached lines, premultiplied, with their depth
    ivec2 texel = ivec2(gl_FragCoord.xy) - origin;
    vec4 c = texelFetch(layer, texel, 0);
    if (c.a <= 0.0) discard;
    f_color = c;
    gl_FragDepth = texelFetch(layer_depth, texel, 0).r;
}
"""
DRAFT_FS = """#version 330
uniform sampler2D layer; uniform ivec2 origin; uniform vec2 size;
out vec4 f_color;
void main() { f_color = texture(layer, (gl_FragCoord.xy - vec2(origin)) / size); }   // the draft, scaled up
"""
LINE_VS = """#version 330
uniform mat4 view; uniform mat4 proj; uniform vec2 viewport_size; uniform float depth_bias; uniform float width_scale;
in vec2 in_corner;                                   // (0 start | 1 end, −1 | +1 side)
in vec3 in_start; in vec3 in_end; in vec4 in_color; in float in_dash; in float in_width;
out vec4 v_color; out vec3 v_pos_w; flat out float v_len; flat out float v_half; flat out int v_dash;
void main() {
    vec4 a = proj * view * vec4(in_start, 1.0), b = proj * view * vec4(in_end, 1.0);
    float da = a.z + a.w, db = b.z + b.w;            // > 0 in front of the near plane
    v_color = in_color; v_dash = int(in_dash + 0.5); v_half = 0.5 * in_width * width_scale;
    if (da < 0.0 && db < 0.0) { gl_Position = vec4(0.0, 0.0, 2.0, 1.0); v_len = 0.0; v_pos_w = vec3(0.0, 0.0, 1.0); return; }
    if (da < 0.0) a = mix(a, b, da / (da - db));
    if (db < 0.0) b = mix(b, a, db / (db - da));
    vec2 sa = (a.xy / a.w * 0.5 + 0.5) * viewport_size, sb = (b.xy / b.w * 0.5 + 0.5) * viewport_size;
    float len = length(sb - sa);
    vec2 dir = len > 1e-4 ? (sb - sa) / len : vec2(1.0, 0.0), nrm = vec2(-dir.y, dir.x);
    float reach = v_half + 0.5;                      // where the fragment shader's coverage reaches 0
    bool at_end = in_corner.x > 0.5;
    vec4 p = at_end ? b : a;
    vec2 s = (at_end ? sb + dir * reach : sa - dir * reach) + nrm * in_corner.y * reach;
    gl_Position = vec4((s / viewport_size * 2.0 - 1.0) * p.w, p.z - depth_bias * p.w, p.w);
    // v_pos (pixels along and across the line) is to vary linearly on the screen. Passed as
    // (v_pos·w, w) and divided back, perspective-correct interpolation gives exactly that:
    // llvmpipe's own noperspective interpolation gave garbage for a line passing close by
    // the observer (every fragment uncovered, the line missing).
    v_pos_w = vec3(vec2(at_end ? len + reach : -reach, in_corner.y * reach) * p.w, p.w); v_len = len;
}
"""
LINE_FS = """#version 330
uniform float alpha_scale;
in vec4 v_color; in vec3 v_pos_w; flat in float v_len; flat in float v_half; flat in int v_dash;
out vec4 f_color;
vec2 v_pos;
float dot_at(float s, float centre, float r) { return clamp(r + 0.5 - length(vec2(s - centre, v_pos.y)), 0.0, 1.0); }
void main() {
    v_pos = v_pos_w.xy / v_pos_w.z;
    float s = v_pos.x, u = max(2.0 * v_half, 1.5);   // u: the pattern unit, one line width
    float cover = clamp(v_half + 0.5 - abs(v_pos.y), 0.0, 1.0)
                * clamp(v_half + 0.5 - max(-s, s - v_len), 0.0, 1.0);   // sides and square caps
    if (v_dash == 1) {                               // DASHED: 5u on, 3u off
        cover *= mod(s, 8.0 * u) < 5.0 * u ? 1.0 : 0.0;
    } else if (v_dash == 2) {                        // DOTTED: round dots every 3u
        float p = max(3.0 * u, 5.0);
        cover = dot_at(mod(s, p), 0.5 * p, v_half) * float(s > -v_half && s < v_len + v_half);
    } else if (v_dash == 3) {                        // DASH_DOT: 5u dash, gap, a dot at 7u, gap
        float m = mod(s, 9.0 * u);
        cover *= m < 5.0 * u ? 1.0 : dot_at(m, 7.0 * u, v_half);
    }
    vec3 rgb = v_color.rgb;
    if (v_dash == 4) {                               // POINT (start = end): a disc, darker rim
        cover = dot_at(s, 0.0, v_half);
        rgb = mix(rgb, 0.3 * rgb, smoothstep(v_half - 2.0, v_half - 1.0, length(v_pos)));
    }
    if (cover <= 0.0) discard;
    f_color = vec4(rgb, v_color.a * cover * alpha_scale);
}
"""

#: The same, but it never discards (a fragment it does not cover blends in with alpha 0).
#: A shader that may discard is depth-tested after it runs, one that never does before, so
#: llvmpipe drops the fragments the test rejects without shading them. It draws every
#: see-through pass (10,000 segments, the camera turning: +143-145 -> +113-121 ms of a
#: viewer frame) and the solid lines: every fragment of a solid line's quad has some
#: coverage (the quad ends where coverage reaches 0), so only dashes, dots and discs need
#: the discarding shader.
PLAIN_LINE_FS = LINE_FS.replace("    if (cover <= 0.0) discard;\n", "")
assert PLAIN_LINE_FS != LINE_FS


def _set(prog: moderngl.Program, **uniforms) -> None:
    """Set the uniforms the compiler kept (unused ones are optimised away); arrays as f4 bytes."""
    for name, value in uniforms.items():
        if name in prog and isinstance(value, np.ndarray):
            prog[name].write(np.ascontiguousarray(value, dtype="f4").tobytes())
        elif name in prog:
            prog[name].value = value


def _matrix(m) -> np.ndarray:
    return np.asarray(m, dtype="f4").T              # column-major, as GLSL reads a mat4


def image_texels(image) -> np.ndarray:
    """The texels of ``image``: (H, W, 3) uint8 as it is (an RGB texture, no copy: the
    viewer's progressive image), anything else as :func:`image_rgba8` makes it."""
    image = np.asarray(image)
    if image.dtype == np.uint8 and image.shape[2] == 3:
        return np.ascontiguousarray(image)
    return image_rgba8(image)


def image_rgba8(image) -> np.ndarray:
    """(H, W, 3|4) uint8 or float in [0, 1] (NaN = not traced yet) → (H, W, 4) uint8."""
    image = np.asarray(image)
    alpha = np.where(np.isnan(image).any(axis=2) if image.dtype.kind == "f" else False, 0, 255)
    if image.dtype != np.uint8:
        image = (np.clip(np.nan_to_num(image.astype(np.float64), nan=0.0), 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    if image.shape[2] == 3:
        image = np.dstack([image, np.broadcast_to(alpha, image.shape[:2]).astype(np.uint8)])
    return np.ascontiguousarray(image)


class SceneRenderer:
    """Draws a scene preview, the view-window image, named line layers and point markers."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._mesh_progs: dict[int, moderngl.Program] = {}    # by light count
        self.mesh_prog = self._mesh_program(0)
        self.image_prog = ctx.program(vertex_shader=IMAGE_VS, fragment_shader=IMAGE_FS)
        self.line_prog = ctx.program(vertex_shader=LINE_VS, fragment_shader=LINE_FS)
        self.plain_line_prog = ctx.program(vertex_shader=LINE_VS, fragment_shader=PLAIN_LINE_FS)
        self.line_corners = ctx.buffer(np.array([0, -1, 0, 1, 1, -1, 1, 1], "f4").tobytes())
        self.layer_prog = ctx.program(vertex_shader=LAYER_VS, fragment_shader=LAYER_FS)
        self.layer_quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], "f4").tobytes())
        self.layer_vao = ctx.vertex_array(self.layer_prog, [(self.layer_quad, "2f", "in_corner")])
        self.draft_prog = ctx.program(vertex_shader=LAYER_VS, fragment_shader=DRAFT_FS)
        self.draft_vao = ctx.vertex_array(self.draft_prog, [(self.layer_quad, "2f", "in_corner")])
        self.draft_when_moving = False        # the window's choice; snapshots draw every frame whole
        self._draft: dict | None = None       # the moving layers' framebuffer and textures
        self.overlay_revision = 0             # goes up with anything the cached lines depend on
        self._overlay_cache: dict | None = None   # framebuffer, textures, and the key it was drawn for
        self._last_overlay_key = None          # what the last frame's lines depended on
        self.meshes: list[dict] = []          # one per object: its vao, material uniforms
        self._geometry: dict = {}             # (id(object), extent or None) -> its buffers
        self.lights: list = []
        self.window: dict | None = None       # texture, vbo, vao
        self.lines: dict[str, dict] = {}      # name -> buffer, vao, count, see_through (points too)

    # --- the scene -------------------------------------------------------------------

    def set_scene(self, scene: Scene) -> None:
        """Tessellate every object in world space; planes as squares around the scene.

        An object the last scene had too (the same object: an edit of a material, a light
        or the camera keeps them) keeps its buffers, unless it is infinite and the scene's
        extent moved; only its material's uniforms are set anew. A slider on a 96k-triangle
        mesh's material does not upload the mesh again."""
        center, radius = scene_extent(scene)
        extent = (tuple(float(c) for c in center), float(radius))
        self.lights = list(scene.lights[:MAX_LIGHTS])
        self.mesh_prog = self._mesh_program(len(self.lights))
        geometry, self.meshes = {}, []
        for obj in scene.objects:
            finite = shapes.of(obj.shape).bounds(obj.shape) is not None   # else drawn around the extent
            key = (id(obj), None if finite else extent)
            entry = self._geometry.get(key)
            if entry is None or entry["object"] is not obj:
                entry = self._upload_object(obj, center, radius)
            elif entry["vao"].program is not self.mesh_prog:      # another light count: its program
                entry["vao"].release()
                entry["vao"] = self._mesh_vao(entry["vbo"], entry["ibo"])
            geometry[key] = entry
            m = scene.material_of(obj)
            uniforms = {"color": tuple(m.color), "spec_color": tuple(m.specular_color), "ks": m.ks,
                        "shininess": max(m.shininess, 1.0), "kr": m.kr, "alpha": 1.0 - 0.8 * m.kt,
                        "color2": tuple(m.checker.color2) if m.checker else (0.0, 0.0, 0.0),
                        "checker_size": m.checker.size if m.checker else 0.0}
            self.meshes.append({"vao": entry["vao"], "uniforms": uniforms, "translucent": m.kt > 0.0,
                                "center": entry["center"]})
        for key, entry in self._geometry.items():
            if geometry.get(key) is not entry:
                self._release(entry)
        self._geometry = geometry
        self.overlay_revision += 1

    def _mesh_program(self, lights: int) -> moderngl.Program:
        if lights not in self._mesh_progs:
            self._mesh_progs[lights] = self.ctx.program(vertex_shader=MESH_VS, fragment_shader=MESH_FS % lights)
        return self._mesh_progs[lights]

    def _mesh_vao(self, vbo, ibo) -> moderngl.VertexArray:
        return self.ctx.vertex_array(self.mesh_prog, [(vbo, "3f 3f", "in_position", "in_normal")],
                                     index_buffer=ibo, index_element_size=4)

    def _upload_object(self, obj, center, radius) -> dict:
        positions, normals, indices = object_mesh(obj, 1.25 * radius, center)
        vbo = self.ctx.buffer(np.hstack([positions, normals]).astype("f4").tobytes())
        ibo = self.ctx.buffer(indices.astype("u4").tobytes())
        return {"object": obj, "vao": self._mesh_vao(vbo, ibo), "vbo": vbo, "ibo": ibo,
                "center": positions.mean(axis=0)}

    def set_window_image(self, image, corners) -> None:
        """Show ``image`` (row 0 = top = the wt side, column 0 = the wl side) on the window
        with ``corners`` (wl,wb), (wr,wb), (wr,wt), (wl,wt) in world coordinates.

        Pixel (i, j)'s ray crosses the window at u_i = wl + iΔu, Δu = (wr − wl)/(W − 1)
        (slide 11), so texel centres are put on those points: the corner pixels show half.
        """
        texels = image_texels(image)
        (h, w), components = texels.shape[:2], texels.shape[2]
        if self.window is None or (self.window["texture"].size, self.window["texture"].components) != ((w, h), components):
            self.clear_window_image()
            texture = self.ctx.texture((w, h), components, texels)   # numpy row 0 → t = 0
            texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            texture.repeat_x = texture.repeat_y = False
            vbo = self.ctx.buffer(reserve=4 * 5 * 4)
            vao = self.ctx.vertex_array(self.image_prog, [(vbo, "3f 2f", "in_position", "in_uv")])
            self.window = {"texture": texture, "vbo": vbo, "vao": vao}
        else:
            self.window["texture"].write(texels)
        (s0, s1), (t_top, t_bottom) = (0.5 / w, 1.0 - 0.5 / w), (0.5 / h, 1.0 - 0.5 / h)
        uv = np.array([[s0, t_bottom], [s1, t_bottom], [s1, t_top], [s0, t_top]])
        vertices = np.hstack([np.asarray(corners, np.float64).reshape(4, 3), uv])[[0, 1, 3, 2]].astype("f4")
        if not np.array_equal(vertices, self.window.get("vertices")):    # the window moved: it hides other lines
            self.window["vertices"] = vertices
            self.window["vbo"].write(vertices.tobytes())
            self.overlay_revision += 1

    @property
    def window_texture(self) -> moderngl.Texture | None:
        """The image shown on the window (RGBA8, row 0 = top): the image pane shows it too."""
        return self.window["texture"] if self.window is not None else None

    def clear_window_image(self) -> None:
        if self.window is not None:
            self._release(self.window)
            self.window = None

    # --- lines and points --------------------------------------------------------------

    def set_lines(self, name: str, lines: LineSet | None, see_through: bool = False) -> None:
        """Upload a layer (replacing one of that name); None or an empty LineSet removes it."""
        if lines is None or len(lines) == 0:
            return self._upload(name, None, see_through)
        self._upload(name, np.hstack([lines.starts, lines.ends, lines.colors, lines.dash[:, None],
                                      np.asarray(lines.width, np.float64)[:, None]]), see_through)

    def set_points(self, name: str, positions, colors, size_px: float = 10.0, see_through: bool = False) -> None:
        """Round markers (lights, the eye) ``size_px`` pixels across, in the layer ``name``
        (shared with :meth:`set_lines`); ``colors`` (N, 4) or one RGBA."""
        p = np.asarray(positions, np.float64).reshape(-1, 3)
        colors = np.broadcast_to(np.asarray(colors, np.float64).reshape(-1, 4), (len(p), 4))
        column = np.ones((len(p), 1))
        self._upload(name, np.hstack([p, p, colors, POINT * column, size_px * column]) if len(p) else None, see_through)

    def _upload(self, name: str, rows: np.ndarray | None, see_through: bool) -> None:
        """One instance per row: start 3, end 3, RGBA 4, pattern 1 (column PATTERN), width 1 (floats). The
        solid rows and the others go in two buffers, drawn by the shader that never
        discards and by the one that does."""
        self.overlay_revision += 1
        if name in self.lines:
            self._release_layer(self.lines.pop(name))
        if rows is None:
            return
        solid = rows[:, PATTERN] == SOLID
        groups = []
        for part, discards in ((rows[solid], False), (rows[~solid], True)):
            if not len(part):
                continue
            buffer = self.ctx.buffer(part.astype("f4").tobytes())
            vaos = [self.ctx.vertex_array(prog, [
                (self.line_corners, "2f", "in_corner"),
                (buffer, "3f 3f 4f 1f 1f/i", "in_start", "in_end", "in_color", "in_dash", "in_width")])
                for prog in ((self.plain_line_prog, self.line_prog) if discards else (self.plain_line_prog,))]
            groups.append({"buffer": buffer, "count": len(part), "hidden_vao": vaos[0], "vao": vaos[-1]})
        self.lines[name] = {"groups": groups, "count": len(rows), "see_through": see_through}

    def _release_layer(self, layer: dict) -> None:
        for group in layer["groups"]:
            self._release(group)          # a solid group's two vaos are one: releasing twice is harmless

    # --- drawing ---------------------------------------------------------------------

    def draw(self, viewport, view, proj, background=(0.11, 0.11, 0.13, 1.0), width_scale: float = 1.0) -> None:
        """Draw into the bound framebuffer, only inside ``viewport`` = (x, y, w, h) in GL pixels
        (bottom-left origin); ``background`` None keeps the colour there (depth is cleared).
        Line widths and marker sizes are multiplied by ``width_scale`` (pixels per point)."""
        fbo = self.ctx.fbo
        saved = fbo.viewport, fbo.scissor
        viewport = tuple(int(v) for v in viewport)
        view, proj = np.asarray(view, np.float64), np.asarray(proj, np.float64)
        key = (view.tobytes(), proj.tobytes(), viewport[2:], float(width_scale), self.overlay_revision)
        segments = sum(layer["count"] for layer in self.lines.values())
        many = segments > CACHED_SEGMENTS
        still = key in (self._last_overlay_key, self._overlay_cache and self._overlay_cache["key"])
        self._last_overlay_key = key
        if many and not still and self.draft_when_moving and background is not None:
            scale = COARSE_DRAFT_SCALE if segments > COARSE_DRAFT_SEGMENTS else DRAFT_SCALE
            self._draw_draft(viewport, view, proj, background, width_scale, scale)   # moving: lighter, until still
        else:
            self._draw_scene(viewport, view, proj, background, width_scale, "cached" if many and still else "drawn", key)
        fbo.viewport, fbo.scissor = saved

    def _draw_scene(self, viewport, view, proj, background, width_scale: float, lines: str, key=None) -> None:
        """:meth:`draw`'s work in the bound framebuffer; the line layers ``lines`` = "drawn"
        or "cached" (composited from a texture drawn for ``key``)."""
        ctx, fbo = self.ctx, self.ctx.fbo
        fbo.viewport = fbo.scissor = viewport
        fbo.color_mask = (background is not None,) * 4
        fbo.clear(*(background or (0, 0, 0, 0)), depth=1.0, viewport=viewport)
        fbo.color_mask = (True,) * 4
        eye = -view[:3, :3].T @ view[:3, 3]
        for prog in (self.mesh_prog, self.image_prog, self.line_prog, self.plain_line_prog):
            _set(prog, view=_matrix(view), proj=_matrix(proj), viewport_size=(float(viewport[2]), float(viewport[3])))
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        ctx.enable_only(moderngl.DEPTH_TEST | moderngl.BLEND)
        self._set_lights(eye)
        for mesh in self.meshes:
            if not mesh["translucent"]:
                self._draw_mesh(mesh)
        self._draw_window_image()
        if lines == "cached":
            self._composite_overlays(viewport, key, width_scale)     # still for a frame: cache, reuse
        else:
            self._draw_overlays(width_scale)
        # Glass last, far to near, without writing depth: back faces, then front faces.
        glass = sorted((m for m in self.meshes if m["translucent"]), key=lambda m: -np.linalg.norm(m["center"] - eye))
        fbo.depth_mask = False
        ctx.enable(moderngl.CULL_FACE)
        for mesh in glass:
            for cull in ("front", "back"):
                ctx.cull_face = cull
                self._draw_mesh(mesh)
        ctx.cull_face = "back"
        ctx.disable(moderngl.CULL_FACE | moderngl.DEPTH_TEST)
        fbo.depth_mask = True

    def _draw_draft(self, viewport, view, proj, background, width_scale: float, scale: int) -> None:
        """While the camera moves over many lines: the whole view drawn at 1/``scale`` of
        ``viewport``'s size (lines as wide, in the frame's pixels) and scaled up into it."""
        ctx, fbo = self.ctx, self.ctx.fbo
        x, y, w, h = viewport
        size = (max(1, -(-w // scale)), max(1, -(-h // scale)))
        draft = self._draft
        if draft is None or draft["size"] != size:
            self._release(draft or {})
            draft = self._draft = self._target(size, readable_depth=False)
            draft["color"].filter = (moderngl.LINEAR, moderngl.LINEAR)
            draft["color"].repeat_x = draft["color"].repeat_y = False
        fbo.color_mask = (False,) * 4                    # the frame's depth cleared, as draw promises
        fbo.clear(depth=1.0, viewport=viewport)
        fbo.color_mask = (True,) * 4
        draft["fbo"].use()
        self._draw_scene((0, 0, *size), view, proj, background, width_scale * size[0] / w, "drawn")
        fbo.use()
        fbo.viewport = fbo.scissor = viewport
        draft["color"].use(0)
        _set(self.draft_prog, layer=0, origin=(x, y), size=(float(w), float(h)))
        ctx.disable(moderngl.BLEND)
        self.draft_vao.render(moderngl.TRIANGLE_STRIP)
        ctx.enable(moderngl.BLEND)

    def _set_lights(self, eye) -> None:
        pos, rgb = np.zeros((max(1, len(self.lights)), 3)), np.zeros((max(1, len(self.lights)), 3))
        for k, light in enumerate(self.lights):
            pos[k], rgb[k] = light.position, np.asarray(light.intensity) * 0.8
        _set(self.mesh_prog, light_pos=pos, light_rgb=rgb,
             eye=tuple(float(x) for x in eye), headlight=HEADLIGHT)

    def _draw_mesh(self, mesh: dict) -> None:
        _set(self.mesh_prog, **mesh["uniforms"])
        mesh["vao"].render(moderngl.TRIANGLES)

    def _draw_window_image(self) -> None:
        if self.window is not None:
            self.window["texture"].use(0)
            _set(self.image_prog, image=0, alpha=1.0)
            self.window["vao"].render(moderngl.TRIANGLE_STRIP)

    def _composite_overlays(self, viewport, key, width_scale: float) -> None:
        """The line layers as :meth:`_draw_overlays` draws them, from a texture drawn once for
        ``key`` (this camera, viewport size and these layers and surfaces), once they stood
        still for a frame. It holds the lines premultiplied (straight-alpha sources blended
        as SRC_ALPHA on colour and ONE on alpha add up to that) and their depth, which goes
        into the frame's depth buffer so glass drawn next still hides behind a line in front."""
        ctx, fbo = self.ctx, self.ctx.fbo
        x, y, w, h = viewport
        cache = self._overlay_cache
        if cache is None or cache["size"] != (w, h):
            self._release(cache or {})
            cache = self._overlay_cache = {**self._target((w, h), readable_depth=True), "key": None}
        if cache["key"] != key:
            self._draw_offscreen(cache["fbo"], width_scale)
            cache["key"] = key
            fbo.use()
            fbo.viewport = fbo.scissor = viewport
        cache["color"].use(0)
        cache["depth"].use(1)
        _set(self.layer_prog, layer=0, layer_depth=1, origin=(x, y))
        ctx.blend_func = moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA
        ctx.depth_func = "1"                             # every cached fragment, with its own depth
        self.layer_vao.render(moderngl.TRIANGLE_STRIP)
        ctx.depth_func = "<"
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA

    def _draw_offscreen(self, target: moderngl.Framebuffer, width_scale: float) -> None:
        """Into ``target`` (cleared): the opaque surfaces' depth, then the line layers over
        it, premultiplied (straight-alpha sources blended as SRC_ALPHA on colour and ONE on
        alpha add up to that)."""
        ctx = self.ctx
        target.use()
        target.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        target.color_mask = (False,) * 4                 # the surfaces that hide lines: depth only
        for mesh in self.meshes:
            if not mesh["translucent"]:
                self._draw_mesh(mesh)
        self._draw_window_image()
        target.color_mask = (True,) * 4
        ctx.blend_func = (moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA, moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA)
        self._draw_overlays(width_scale)
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA

    def _target(self, size, readable_depth: bool) -> dict:
        """An offscreen framebuffer of ``size``: an RGBA texture and a depth buffer, a texture
        read back as numbers (``readable_depth``) or a renderbuffer."""
        color = self.ctx.texture(size, 4)
        depth = self.ctx.depth_texture(size) if readable_depth else self.ctx.depth_renderbuffer(size)
        if readable_depth:
            depth.compare_func = ""                     # read as a number, not a shadow test
        return {"size": size, "color": color, "depth": depth,
                "fbo": self.ctx.framebuffer(color_attachments=[color], depth_attachment=depth)}

    def _draw_overlays(self, width_scale: float) -> None:
        """The see-through layers' parts behind a surface at alpha 0.3 (depth test GREATER,
        nothing written: where a surface is nearer than the line), then every layer solid
        with the depth test. A solid line covers its own parts in front of the surfaces, so
        the picture is RayTree's, a dimmed line under each visible one, less the halo that
        dimmed copy left at a visible line's antialiased edge."""
        ctx = self.ctx
        for prog in (self.line_prog, self.plain_line_prog):
            _set(prog, depth_bias=LINE_DEPTH_BIAS, width_scale=float(width_scale))
        _set(self.line_prog, alpha_scale=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.fbo.depth_mask = False
        ctx.depth_func = ">"
        _set(self.plain_line_prog, alpha_scale=SEE_THROUGH_ALPHA)
        for layer in self.lines.values():
            if layer["see_through"]:
                for group in layer["groups"]:
                    group["hidden_vao"].render(moderngl.TRIANGLE_STRIP, vertices=4, instances=group["count"])
        ctx.depth_func = "<"
        ctx.fbo.depth_mask = True
        _set(self.plain_line_prog, alpha_scale=1.0)
        for layer in self.lines.values():
            for group in layer["groups"]:
                group["vao"].render(moderngl.TRIANGLE_STRIP, vertices=4, instances=group["count"])

    # --- teardown --------------------------------------------------------------------

    @staticmethod
    def _release(entry: dict) -> None:
        for obj in entry.values():
            if hasattr(obj, "release"):
                obj.release()

    def _release_meshes(self) -> None:
        for entry in self._geometry.values():
            self._release(entry)
        self._geometry, self.meshes = {}, []

    def release(self) -> None:
        """Free every GL object this renderer made; idempotent."""
        if self.mesh_prog is not None:
            self._release_meshes()
            self.clear_window_image()
            for layer in self.lines.values():
                self._release_layer(layer)
            self.lines.clear()
            for target in (self._overlay_cache, self._draft):
                self._release(target or {})
            self._overlay_cache = self._draft = None
            for obj in (self.line_corners, *self._mesh_progs.values(), self.image_prog, self.line_prog,
                        self.plain_line_prog, self.layer_vao, self.draft_vao, self.layer_quad, self.layer_prog,
                        self.draft_prog):
                obj.release()
            self._mesh_progs.clear()
            self.mesh_prog = None
