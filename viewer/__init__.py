"""raytree's viewer: it shows what the tracer returns, and traces nothing itself.

State, no GL: ``state`` (ViewerState: scene, edits, undo, selection, view, sessions) with
``state_files`` (opening and saving), ``edits`` (each edit read back by the scene loader),
``session`` (the session file's schema), ``history``, ``options``; background work in
``requests``/``worker``/``jobs`` (trees) and ``files`` (files), ``watch``.
Drawing: ``app`` (Viewer.frame, into any framebuffer), the panels ``menus``, ``panels``,
``tree_panels``, ``glyphs`` (text the font can draw); ``gl/`` (contexts, renderers, the
input queue ``keys``); ``cli`` (``raytree view`` / ``snapshot``).
"""
