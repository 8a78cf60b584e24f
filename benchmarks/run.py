"""``raytree bench [--quick] [-o DIR]``: speed against error, peers, scaling, the machine.

    raytree bench --quick            # under a minute: small images, fewer settings
    raytree bench -o bench-report    # the full run: under 10 minutes on 2 cores

Writes DIR/report.md (tables), DIR/*.png (plots), DIR/results.json and DIR/sweep.csv
(every measured setting), and prints the report's summary tables.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import tracer
from benchmarks import errors, peers, precision, scaling, startup, sweep
from benchmarks.machine import LoadMeter, machine_info
from tracer.loader import ASSETS

SCENES = ASSETS / "scenes"


@dataclass(frozen=True)
class Config:
    """What one run measures. ``scenes``: (name, file, width, height)."""

    name: str
    scenes: tuple = ()
    reference_spp: int = 256
    spps: tuple = (1, 4, 16, 64)
    depths: tuple = tuple(range(11))
    thresholds: tuple = (0.0, 1e-3, 1e-2, 1e-1)
    cross: bool = True
    repeats: int = 5
    headline: tuple = (512, 384)
    cast: tuple = (640, 480)
    external_peers: bool = True
    compile_cold: bool = True
    #: The float32 build measured beside float64 (its first compile alone is ~30 s: not in --quick).
    single: bool = True
    scaling_width: int = 320
    scaling_height: int = 240
    scaling_widths: tuple = (64, 128, 256, 512, 1024)
    scaling_spheres: tuple = (1, 3, 10, 30, 100, 300, 1000)
    scaling_triangles: tuple = (1_000, 4_000, 16_000, 64_000, 256_000, 1_000_000)
    scaling_lights: tuple = (1, 2, 4, 8, 16)
    #: The viewer's full-pass target (a 1-sample pass at 640×480 in 150 ms):
    #: a setting is "live" if its pass, scaled to 640×480 pixels, fits this.
    live_seconds_640x480: float = 0.15
    extra: dict = field(default_factory=dict)


def _scenes(size: tuple, knot_size: tuple) -> tuple:
    return (("whitted (default)", SCENES / "whitted.toml", *size), ("mirrors", SCENES / "mirrors.toml", *size),
            ("glass", SCENES / "glass.toml", *size), ("knot (95,936 triangles)", SCENES / "knot.toml", *knot_size))


FULL = Config("full", scenes=_scenes((160, 120), (160, 120)))
QUICK = Config("quick", scenes=_scenes((96, 72), (64, 48)), reference_spp=64, spps=(1, 4, 16), cross=False,
               repeats=3, headline=(256, 192), cast=(320, 240), compile_cold=False, single=False, scaling_width=128,
               scaling_height=96, scaling_widths=(64, 128, 256), scaling_spheres=(1, 10, 100),
               scaling_triangles=(1_000, 10_000, 100_000), scaling_lights=(1, 4, 16))


def map_settings(base_depth: int, config: Config) -> tuple:
    """The settings whose per-pixel error is drawn: one sample, too shallow, a high
    threshold, and the most samples, all else as the scene sets it."""
    deepest = max(config.depths)
    return (sweep.Setting(max_depth=base_depth), sweep.Setting(max_depth=1),
            sweep.Setting(max_depth=deepest, min_contribution=max(config.thresholds)),
            sweep.Setting(spp=max(config.spps), sampler="jitter", max_depth=base_depth))


def speed_against_error(config: Config, log) -> list[dict]:
    """Each scene's sweep. A setting's pass at 640×480 (the viewer's) is estimated from its rays
    per pixel at the scene's best measured rate: small images' times carry fixed costs."""
    results = []
    for name, path, width, height in config.scenes:
        scene = tracer.load_scene(path)
        base_depth = min(scene.render.max_depth, max(config.depths))
        with LoadMeter(peers.speed_probe) as meter:
            tr = sweep.SceneTracer(scene, width, height)
            ref = sweep.reference(tr, config.reference_spp)
            settings = sweep.sweep_settings(base_depth, config.spps, config.depths, config.thresholds, config.cross,
                                            config.single)
            rows, maps = sweep.run_sweep(tr, settings, ref, config.repeats, map_settings(base_depth, config))
        rate = max(r["mrays_per_s"] for r in rows) * 1e6
        for r in rows:
            r["seconds_640x480"] = r["rays"] / (width * height) * 640 * 480 / rate
        # advice in the model's precision: the float32 build is weighed in its own section
        model = [r for r in rows if r["precision"] == "float64"]
        advice = errors.recommend(model, lambda r: r["seconds_640x480"] <= config.live_seconds_640x480)
        front = set(id(rows[k]) for k in errors.pareto_front([(r["seconds"], r["rmse"]) for r in rows], errors.TIE))
        for r in rows:
            r["pareto"] = id(r) in front
        results.append({"name": name, "file": path.name, "width": width, "height": height, "rows": rows,
                        "maps": maps, "reference": ref, "advice": advice, "rate": rate,
                        "gamma": tr.scene.render.gamma, "pack_seconds": tr.pack_seconds, "load": meter.load})
        log(f"  {name}: {len(rows)} settings, reference {ref.setting.label} in {ref.seconds:.1f} s "
            f"({meter.load.seconds:.0f} s in all)")
    return results


def run(config: Config, out: Path, log=print) -> dict:
    """Measure everything ``config`` asks for, write the report into ``out``; the results."""
    from benchmarks import report  # noqa: PLC0415 -- matplotlib only here

    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    with LoadMeter(peers.speed_probe) as whole:
        log(f"raytree bench ({config.name}): machine and compile times")
        info = machine_info()
        compile_ = startup.compile_times(config.compile_cold)
        if compile_["cold"]:
            log(f"  compiling the kernel took {compile_['cold']['first_render_s']:.1f} s (fresh cache)")
        default = tracer.load_scene()
        for kind in ("float64", "float32") if config.single else ("float64",):
            tracer.render(default.with_settings(width=4, height=3), precision=kind)  # compiled (or loaded) first
        with LoadMeter(peers.speed_probe) as head_meter:
            headline_scene = default.with_settings(width=config.headline[0], height=config.headline[1],
                                                   samples_per_pixel=1, max_depth=5)
            parallel = startup.parallel_check(headline_scene, config.repeats)
            head = peers.headline(headline_scene, config.repeats)
        log(f"  kernel {head['rays'] / head['kernel'].median / 1e6:.1f} Mrays/s, {head['ratio']:.1f}x the numpy peer")
        log("speed against error")
        sweeps = speed_against_error(config, log)
        with LoadMeter(peers.speed_probe) as precision_meter:
            single = None
            if config.single:
                log("precision: float32 against float64")
                single = {"headline": precision.headline(headline_scene, config.repeats),
                          "hard_cases": precision.run_hard_cases()}
                log(f"  float32 {single['headline']['speedup']:.2f}x as fast as float64 on the headline image")
        log("ray casting against the peers")
        with LoadMeter(peers.speed_probe) as cast_meter:
            casts = cast_cases(config)
        log("scaling")
        with LoadMeter(peers.speed_probe) as scale_meter:
            scales = scaling.run_scaling(config)
    results = {"config": config, "machine": info, "compile": compile_, "parallel": parallel, "headline": head,
               "headline_load": head_meter.load, "sweeps": sweeps, "precision": single,
               "precision_load": precision_meter.load, "casting": casts, "casting_load": cast_meter.load,
               "scaling": scales, "scaling_load": scale_meter.load, "load": whole.load,
               "seconds": time.perf_counter() - started, "date": time.strftime("%Y-%m-%d %H:%M")}
    text = report.write(results, out)
    write_data(results, out)
    print(report.summary(results))
    log(f"wrote {out / 'report.md'} ({results['seconds']:.0f} s)")
    return results | {"report": text}


def cast_cases(config: Config) -> list[dict]:
    w, h = config.cast
    which = peers.PEERS if config.external_peers else {k: v for k, v in list(peers.PEERS.items())[:2]}
    default = tracer.load_scene()
    knot = tracer.load_scene(SCENES / "knot.toml")
    cases = (("Whitted's 2 spheres and box", peers.cast_scene(default, [0, 1, 2], w, h)),
             ("knot mesh, 95,936 triangles", peers.cast_scene(knot, [0], w, h)))
    return [row for name, scene in cases for row in peers.casting(name, scene, config.repeats, which)]


def write_data(results: dict, out: Path) -> None:
    """Every measured setting as CSV, and the figures as JSON (no images)."""
    keys = ["scene", "group", "label", "spp", "sampler", "max_depth", "min_contribution", "seconds", "low", "high",
            "spread", "rays", "mrays_per_s", "rmse", "max_abs", "share_off", "pareto"]
    with open(out / "sweep.csv", "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        writer.writeheader()
        for s in results["sweeps"]:
            for row in s["rows"]:
                writer.writerow({"scene": s["name"], **row})

    def plain(x):
        if dataclasses.is_dataclass(x) and not isinstance(x, type):
            return plain({k: v for k, v in dataclasses.asdict(x).items() if k != "image"})
        if isinstance(x, dict):
            return {str(k): plain(v) for k, v in x.items() if k not in ("maps", "image")}
        if isinstance(x, (list, tuple)):
            return [plain(v) for v in x]
        if isinstance(x, Path):
            return str(x)
        if hasattr(x, "runs") and hasattr(x, "median"):
            return {"median": x.median, "low": x.low, "high": x.high, "runs": x.runs}
        if hasattr(x, "summary") and hasattr(x, "load_before"):
            return {**dataclasses.asdict(x), "busy": x.busy}
        if isinstance(x, (str, int, float, bool)) or x is None:
            return x
        return repr(x)
    (out / "results.json").write_text(json.dumps(plain(results), indent=1), encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    from tracer.cli import Parser, UsageError  # noqa: PLC0415
    p = Parser(prog="raytree bench", description="Speed against error: time, rays and image error for each "
               "render setting against a converged reference, the kernel against its peers, how the cost grows; "
               "written as a Markdown report with plots.")
    p.add_argument("--quick", action="store_true", help="small images and fewer settings (under a minute)")
    p.add_argument("-o", "--output", default="bench-report", help="folder for the report (default: bench-report)")
    args = p.parse_args(argv)
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise UsageError(f"raytree bench: {out} is a file; -o names the folder for the report")
    run(QUICK if args.quick else FULL, out, log=lambda m: print(m, file=sys.stderr, flush=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
