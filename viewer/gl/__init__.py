"""GL foundation of the viewer: one frame function drawn in a window or offscreen.

``imgui_renderer`` draws Dear ImGui with moderngl only; ``context`` gives the two
targets (``Window`` via GLFW, ``Offscreen`` via EGL); ``demo`` is a smoke-test frame.
"""
