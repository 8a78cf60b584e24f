"""Benchmarks of the tracer, run from outside it: ``raytree bench`` (:mod:`benchmarks.run`).

The numpy wavefront peer (``numpy_peer``), the report's parts (speed against error, peers,
scaling, the machine and its load) and the older one-purpose scripts (``bench_*.py``).
Nothing here is imported by ``tracer``; matplotlib, Embree and Mitsuba only by the report.
"""
