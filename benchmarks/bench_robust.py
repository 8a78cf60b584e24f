"""What the robust measures cost in the compiled kernel, beside what they buy in accuracy.

    .venv/bin/python benchmarks/bench_robust.py

Each robust routine of ``tracer/kernel`` is timed against the textbook one, both
compiled by numba with the same options, on the same rays (median of 5 runs of
1,000,000 calls), and the error each makes on its hard case is printed beside.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
from numba import njit

from tracer.shapes.sphere import roots as sphere_roots
from tracer.shapes.triangle import watertight as triangle_hit
from tracer.kernel.vec import OPTIONS, cross, dot, sub

O = {k: v for k, v in OPTIONS.items() if k != "cache"}


@njit(**O)
def naive_sphere(center, radius, o, d):
    """Textbook b² − 4ac."""
    f = sub(o, center)
    a, b, c = dot(d, d), 2.0 * dot(f, d), dot(f, f) - radius * radius
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return math.inf, math.inf
    s = math.sqrt(disc)
    return (-b - s) / (2.0 * a), (-b + s) / (2.0 * a)


@njit(**O)
def moller_trumbore(a, b, c, o, d):
    e1, e2 = sub(b, a), sub(c, a)
    p = cross(d, e2)
    det = dot(e1, p)
    if abs(det) < 1e-12:
        return math.inf
    inv = 1.0 / det
    s = sub(o, a)
    u = dot(s, p) * inv
    if u < 0.0 or u > 1.0:
        return math.inf
    q = cross(s, e1)
    v = dot(d, q) * inv
    if v < 0.0 or u + v > 1.0:
        return math.inf
    return dot(e2, q) * inv


@njit(**O)
def spheres(fn, origins, dirs, out):
    for k in range(len(origins)):
        o = (origins[k, 0], origins[k, 1], origins[k, 2])
        d = (dirs[k, 0], dirs[k, 1], dirs[k, 2])
        out[k] = fn((0.0, 0.0, 0.0), 1.0, o, d)[0]


@njit(**O)
def woop(a, b, c, o, d):
    return triangle_hit(a, b, c, o, d)[0]


@njit(**O)
def triangles(fn, origins, dirs, out):
    for k in range(len(origins)):
        o = (origins[k, 0], origins[k, 1], origins[k, 2])
        d = (dirs[k, 0], dirs[k, 1], dirs[k, 2])
        t1 = fn((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), o, d)
        t2 = fn((0.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0), o, d)
        out[k] = min(t1, t2)


def timed(run) -> float:
    run()
    times = []
    for _ in range(5):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    n = 1_000_000
    rng = np.random.default_rng(1)
    out = np.empty(n)

    # Spheres: rays from distance D at the unit sphere (hits and misses).
    rows = []
    for distance in (10.0, 1e6, 1e8):
        origins = np.tile([0.0, 0.0, -distance], (n, 1))
        aim = np.c_[rng.uniform(-1.5, 1.5, (n, 2)), np.zeros(n)]
        dirs = aim - origins
        dirs /= np.linalg.norm(dirs, axis=1)[:, None]
        # Exact: the line passes the centre at distance |o × d| = D·√(dx² + dy²) (no cancellation).
        exact_hit = distance * np.hypot(dirs[:, 0], dirs[:, 1]) < 1.0
        row = [f"{distance:g}"]
        for fn in (sphere_roots, naive_sphere):
            seconds = timed(lambda fn=fn: spheres(fn, origins, dirs, out))
            wrong = np.mean(np.isfinite(out) != exact_hit)
            row += [1e9 * seconds / n, wrong]
        rows.append(row)
    print("sphere at distance D: ns per ray and fraction of wrong hit/miss answers")
    print(f"{'D':>8} {'stable ns':>10} {'wrong':>8} {'naive ns':>10} {'wrong':>8} {'cost':>7}")
    for d, s_ns, s_wrong, n_ns, n_wrong in rows:
        print(f"{d:>8} {s_ns:10.1f} {s_wrong:8.2%} {n_ns:10.1f} {n_wrong:8.2%} {s_ns / n_ns - 1:+7.0%}")

    # Triangles: a unit quad split along its diagonal, rays aimed exactly at the diagonal.
    s = rng.uniform(0.0, 1.0, n)
    targets = np.c_[s, s, np.zeros(n)]
    origins = targets + np.c_[rng.uniform(-0.3, 0.3, (n, 2)), np.full(n, -2.0)]
    dirs = targets - origins
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    print("\nshared edge of two triangles, rays at the diagonal: ns per ray (two triangles) and misses")
    results = {}
    for name, fn in (("watertight (Woop)", woop), ("Moller-Trumbore", moller_trumbore)):
        seconds = timed(lambda fn=fn: triangles(fn, origins, dirs, out))
        results[name] = 1e9 * seconds / n
        print(f"  {name:20s} {results[name]:6.1f} ns   misses {np.mean(~np.isfinite(out)):.3%}")
    print(f"  cost of watertightness: {results['watertight (Woop)'] / results['Moller-Trumbore'] - 1:+.0%}")


if __name__ == "__main__":
    main()
