"""raytree's viewer: it shows what the tracer returns, and traces nothing itself.

State, no GL: ``state`` (ViewerState: scene, edits, undo, selection, view, sessions),
with ``history``, ``edits``, ``requests``/``worker``/``jobs`` (trees traced off the frame), ``watch``.
Drawing: ``app`` (Viewer.frame, into any framebuffer), the panels ``menus``, ``panels``,
``tree_panels``; ``gl/`` (contexts, renderers); ``cli`` (``raytree view`` / ``snapshot``).
"""
