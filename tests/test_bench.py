"""raytree bench (benchmarks/): the error figures, the Pareto front, the advice, and the
whole report end to end on a tiny configuration. No timing is asserted anywhere."""

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import tracer
from benchmarks import run, scaling, sweep
from benchmarks.machine import LoadMeter, Timing
from benchmarks.errors import STEP, image_error, pareto_front, recommend, truncation_bound

MIRRORS = run.SCENES / "mirrors.toml"


# --- error figures on known answers ------------------------------------------------------

def test_an_image_against_itself_has_no_error():
    image = np.random.default_rng(1).uniform(-0.5, 1.5, (6, 8, 3))
    assert image_error(image, image) == {"rmse": 0.0, "max_abs": 0.0, "share_off": 0.0}


def test_a_uniform_offset_gives_its_own_size_as_rmse_and_max():
    reference = np.full((4, 5, 3), 0.5)
    small = image_error(reference + 0.5 * STEP, reference)
    assert small["rmse"] == pytest.approx(0.5 * STEP) and small["max_abs"] == pytest.approx(0.5 * STEP)
    assert small["share_off"] == 0.0
    large = reference.copy()
    large[0, 0, 1] += 2 * STEP                     # one channel of one pixel of 20
    e = image_error(large, reference)
    assert e["share_off"] == pytest.approx(1 / 20)
    assert e["max_abs"] == pytest.approx(2 * STEP)
    assert e["rmse"] == pytest.approx(2 * STEP / math.sqrt(60))


def test_errors_are_on_displayed_values_clamped_and_gamma_corrected():
    reference = np.full((2, 2, 3), 1.0)
    assert image_error(reference * 3.0, reference)["max_abs"] == 0.0     # both show white
    quarter = np.full((2, 2, 3), 0.25)
    assert image_error(quarter, np.zeros((2, 2, 3)), gamma=2.0)["max_abs"] == pytest.approx(0.5)


@pytest.fixture(scope="module")
def mirrors():
    return sweep.SceneTracer(tracer.load_scene(MIRRORS), 24, 18)


def test_the_sweep_traces_exactly_the_image_of_tracer_render(mirrors):
    setting = sweep.Setting(spp=4, sampler="jitter", max_depth=3, min_contribution=0.01, seed=5)
    image, rays, _ = mirrors.render(setting)
    result = tracer.render(mirrors.scene_for(setting))
    assert np.array_equal(image, result.image) and rays == result.rays.total


def test_the_reference_against_itself_is_exact_and_a_shallow_image_is_not(mirrors):
    ref = sweep.reference(mirrors, spp=4)
    again = mirrors.render(ref.setting)[0]
    assert image_error(again, ref.image) == {"rmse": 0.0, "max_abs": 0.0, "share_off": 0.0}
    shallow = image_error(mirrors.render(dataclasses.replace(ref.setting, max_depth=1))[0], ref.image)
    assert shallow["rmse"] > 0.01 and shallow["max_abs"] > 0.1 and shallow["share_off"] > 0.1
    # two facing mirrors keep 85 % per bounce: 0.85^33 is still 0.5 %, so the reference goes deeper
    assert ref.setting.max_depth >= 32
    assert ref.bound <= STEP / 4 or ref.depth_change <= STEP / 4


def test_error_falls_as_max_depth_grows_towards_the_reference(mirrors):
    ref = sweep.reference(mirrors, spp=1)
    rmse = [image_error(mirrors.render(dataclasses.replace(ref.setting, max_depth=d))[0], ref.image)["rmse"]
            for d in (0, 1, 2, 4, 8)]
    assert all(a > b for a, b in zip(rmse, rmse[1:]))


def test_truncation_bound_holds_what_deeper_rays_add(mirrors):
    for depth in (1, 2, 4, 8):
        bound = truncation_bound(mirrors.scene_for(sweep.Setting(max_depth=depth)))
        shallow = mirrors.render(sweep.Setting(max_depth=depth))[0]
        deep = mirrors.render(sweep.Setting(max_depth=64))[0]
        assert 0 < np.abs(deep - shallow).max() <= bound


def test_truncation_bound_is_zero_without_mirrors_and_infinite_at_kr_one():
    scene = tracer.parse_scene({"object": [{"shape": "sphere", "material": "m"}],
                                "material": {"m": {"kd": 0.5, "kr": 0.0}}, "light": [{}]})
    assert truncation_bound(scene) == 0.0
    mirror = dataclasses.replace(scene, materials={"m": tracer.scene.Material(ka=0.0, kd=0.0, ks=0.0, kr=1.0)})
    assert truncation_bound(mirror) == math.inf


# --- the Pareto front and the advice -------------------------------------------------------

def test_pareto_front_on_a_hand_made_set():
    points = [(1.0, 5.0), (2.0, 3.0), (2.0, 4.0), (3.0, 3.0), (4.0, 1.0), (0.5, 10.0), (5.0, 1.0), (1.0, 5.0)]
    assert pareto_front(points) == [5, 0, 1, 4]
    assert pareto_front([]) == []
    assert pareto_front([(1.0, 2.0)]) == [0]


def test_pareto_front_ties_errors_within_the_margin():
    points = [(1.0, 1.000), (2.0, 0.995), (3.0, 0.5)]
    assert pareto_front(points) == [0, 1, 2]
    assert pareto_front(points, tie=0.01) == [0, 2]


def test_recommend_live_and_final_from_the_measurements():
    rows = [{"label": "a", "seconds": 0.01, "rmse": 0.10, "share_off": 0.50},
            {"label": "b", "seconds": 0.05, "rmse": 0.05, "share_off": 0.20},
            {"label": "c", "seconds": 0.50, "rmse": 0.01, "share_off": 0.005},
            {"label": "d", "seconds": 2.00, "rmse": 0.005, "share_off": 0.001},
            {"label": "slow and bad", "seconds": 3.0, "rmse": 0.2, "share_off": 0.9}]
    advice = recommend(rows, lambda r: r["seconds"] <= 0.1)
    assert advice["live"]["label"] == "b" and advice["final"]["label"] == "c" and advice["final_meets"]
    none_fit = recommend(rows, lambda r: False)
    assert none_fit["live"]["label"] == "a" and not none_fit["live_fits"]
    noisy = [dict(r, share_off=0.3) for r in rows]       # nothing reaches 1 %: within 1.25x of the best RMSE
    assert recommend(noisy, lambda r: True)["final"]["label"] == "d"
    close = [dict(r, rmse=0.0055 if r["label"] == "c" else r["rmse"], share_off=0.3) for r in rows]
    assert recommend(close, lambda r: True)["final"]["label"] == "c"


# --- timings, load and scaling helpers (no timing is asserted) -------------------------------

def test_timing_median_and_spread():
    t = Timing(runs=[0.3, 0.1, 0.2])
    assert (t.median, t.low, t.high) == (0.2, 0.1, 0.3) and t.spread == pytest.approx(1.0)


def test_load_meter_reports_shares_between_zero_and_one():
    with LoadMeter() as meter:
        sum(i * i for i in range(200_000))
    load = meter.load
    assert load.seconds > 0 and len(load.load_before) == 3
    if load.others_share is not None:
        assert 0.0 <= load.others_share <= 1.0 and 0.0 < load.own_share <= 1.0
    assert "load average" in load.summary()


def test_slope_of_a_power_law():
    xs = [1, 10, 100, 1000]
    assert scaling.slope(xs, [3 * x ** 1.5 for x in xs]) == pytest.approx(1.5)


def test_generated_torus_has_the_asked_triangles_and_closes():
    vertices, faces = scaling.torus(1000)
    assert abs(len(faces) - 1000) <= 60
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert (counts == 2).all()                    # every edge shared by two triangles: no hole


# --- end to end ---------------------------------------------------------------------------------

TINY = dataclasses.replace(
    run.QUICK, name="tiny", scenes=(("mirrors", MIRRORS, 16, 12), ("whitted (default)", run.SCENES / "whitted.toml", 16, 12)),
    reference_spp=4, spps=(1, 4), depths=(0, 1, 2), thresholds=(0.0, 0.1), repeats=1, headline=(16, 12),
    cast=(16, 12), external_peers=False, compile_cold=False, single=True, scaling_width=16, scaling_height=12,
    scaling_widths=(8, 16), scaling_spheres=(1, 4), scaling_triangles=(200, 800), scaling_lights=(1, 2))


def test_the_bench_runs_end_to_end_and_writes_its_report(tmp_path, capsys):
    results = run.run(TINY, tmp_path, log=lambda message: None)
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "{" not in report and "}" not in report          # every figure formatted in
    for heading in ("## Machine and load", "## Headline", "## Speed against error", "### What to use",
                    "## Precision: float32 against float64", "## Ray casting against Embree and Mitsuba 3", "## Scaling"):
        assert heading in report
    for name in ("error_vs_time.png", "error_maps_mirrors.png", "error_maps_whitted.png", "scaling.png"):
        assert f"({name})" in report
        with Image.open(tmp_path / name) as png:
            assert png.format == "PNG" and png.size[0] > 100
    data = json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))
    assert data["headline"]["rays"] == results["headline"]["rays"] > 0
    lines = (tmp_path / "sweep.csv").read_text(encoding="utf-8").splitlines()
    assert len(lines) == 1 + sum(len(s["rows"]) for s in results["sweeps"])
    for s in results["sweeps"]:
        assert s["advice"]["live"]["label"] in report and any(r["pareto"] for r in s["rows"])
        depth0 = next(r for r in s["rows"] if r["group"] == "depth" and r["max_depth"] == 0)
        assert depth0["rmse"] > 0            # the truncated tree misses the mirrors' light
    printed = capsys.readouterr().out
    assert "## Headline" in printed and "What to use" in printed
    cases = results["precision"]["hard_cases"]
    assert len(cases) == 11 and all(x["case"] in report for x in cases)
    far = next(x for x in cases if x["case"] == "moved 1e4")
    assert far["share_off"] > 0.1 > next(x for x in cases if x["case"] == "ball on floor")["share_off"]
    for s in results["sweeps"]:
        assert {x["precision"] for x in s["rows"]} == {"float64", "float32"}
        assert {s["advice"][k]["precision"] for k in ("live", "final")} == {"float64"}   # advice in the model's
    assert "float32 speed-up" in report and "float64 stays the default" in report
    assert "Speed probe (the default scene at 160×120" in report and results["headline_load"].probe is not None


def test_quick_leaves_the_float32_build_out_and_says_so():
    from benchmarks import report

    assert not run.QUICK.single and run.FULL.single
    assert "Not measured in this run" in "\n".join(report.precision_section({"precision": None, "config": run.QUICK}))
    settings = sweep.sweep_settings(3, (1, 4), (0, 1), (0.0, 0.1), single=False)
    assert {s.precision for _, s in settings} == {"float64"}


def test_raytree_bench_is_a_command_that_refuses_a_file_as_its_folder(tmp_path):
    import viewer.cli
    with pytest.raises(SystemExit) as exit_:
        viewer.cli.main(["bench", "--help"])
    assert exit_.value.code == 0
    target = tmp_path / "report.md"
    target.write_text("x")
    assert viewer.cli.main(["bench", "-o", str(target)]) == 2


def loaded(code: str, names) -> list[str]:
    """Which of ``names`` a fresh interpreter has imported after running ``code``."""
    probe = f"import sys\n{code}\nprint(' '.join(m for m in {tuple(names)!r} if m in sys.modules))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          cwd=Path(__file__).resolve().parents[1])
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def test_the_bench_loads_no_gl_and_the_tracer_no_bench():
    assert loaded("import benchmarks.run, benchmarks.report", ("moderngl", "glfw", "imgui_bundle", "OpenGL")) == []
    assert loaded("import tracer; tracer.render(tracer.load_scene().with_settings(width=4, height=3))",
                  ("matplotlib", "benchmarks", "embreex", "mitsuba")) == []


def test_a_run_is_flagged_busy_by_what_others_took_not_by_its_own_load_average():
    """The load average counts this benchmark's own last minute: where the other
    processes' share is measured, that decides; without it, the load average does."""
    from benchmarks.machine import BUSY_SHARE, Load

    own_minute = Load(load_before=(1.9, 1.5, 1.0), others_share=0.0, steal_share=0.0)
    assert not own_minute.busy
    assert Load(load_before=(0.0, 0.0, 0.0), others_share=BUSY_SHARE + 0.05).busy
    assert Load(load_before=(0.0, 0.0, 0.0), others_share=0.02, steal_share=BUSY_SHARE).busy
    assert Load(load_before=(8.0, 8.0, 8.0)).busy and not Load(load_before=(0.0, 0.0, 0.0)).busy


def test_a_stretch_is_flagged_slowed_by_its_speed_probe_against_the_run_s_fastest():
    """On a virtual machine the host can slow the guest with nothing in /proc to show for
    it: each stretch's probe (the same small render before and after it) tells."""
    import time

    from benchmarks import report
    from benchmarks.machine import SLOW_PROBE, Load

    def load(*probe):
        return Load(load_before=(0.0, 0.0, 0.0), others_share=0.0, steal_share=0.0, probe=probe or None)

    calm = {"headline_load": load(0.010, 0.011), "sweeps": [{"name": "mirrors", "load": load(0.010, 0.010)}],
            "precision_load": load(0.011, 0.010), "casting_load": load(), "scaling_load": load(0.010, 0.010),
            "load": load(0.010, 0.010)}
    assert report.fastest_probe(calm) == 0.010 and report.headline_slowed(calm) == ""
    slowed = {**calm, "headline_load": load(0.016, 0.011)}
    assert load(0.016, 0.011).slowed(0.010) == pytest.approx(1.6) and load(0.011, 0.011).slowed(0.010) is None
    assert SLOW_PROBE < 1.6 and "took 16.0 ms, 1.60× the run's fastest, 10.0 ms" in report.headline_slowed(slowed)

    calls = iter([0.25, 0.5])

    def probe():
        time.sleep(0.05)                       # the probe's own time is outside the stretch
        return next(calls)

    with LoadMeter(probe) as meter:
        pass
    assert meter.load.probe == (0.25, 0.5) and meter.load.seconds < 0.05
    assert "the speed probe 250.0 ms before, 500.0 ms after" in meter.load.summary()


def test_the_plots_label_times_and_counts_as_people_read_them():
    from benchmarks.plots import count_label, seconds_label

    assert [seconds_label(x) for x in (5e-5, 2e-3, 0.1, 1.0, 12.0)] == ["50 µs", "2 ms", "100 ms", "1 s", "12 s"]
    assert [count_label(x) for x in (1, 500, 3000, 20000, 1e6)] == ["1", "500", "3,000", "20k", "1M"]


@pytest.mark.parametrize("width", [3.0, 6.0])   # inches: the scaling panels are ~3.3 wide, the others ~6
@pytest.mark.parametrize("low, high", [(2e-3, 4e-3), (3e-3, 2e-2), (1.6e-3, 9e-2), (1e-4, 2e-1)])
def test_a_narrow_panels_time_labels_do_not_run_into_each_other(low, high, width):
    """The report's panels are narrow; on one, matplotlib's own labels of the ticks
    between powers of ten (2×10⁻³, 3×10⁻³, …) overlapped. Each range keeps at least two
    labels, and no two of them touch."""
    import matplotlib.pyplot as plt

    from benchmarks import plots

    fig, ax = plt.subplots(figsize=(width, 2.5), dpi=110)
    ax.plot([low, high], [1, 2], "o")
    ax.set_xscale("log")
    plots._log_axis(ax.xaxis)
    fig.canvas.draw()
    x0, x1 = ax.get_xlim()
    shown = [t for t in ax.xaxis.get_ticklabels(which="both")
             if t.get_visible() and t.get_text() and x0 <= t.get_position()[0] <= x1]
    boxes = [t.get_window_extent(fig.canvas.get_renderer()) for t in shown]
    plt.close(fig)
    assert len(shown) >= 2, [t.get_text() for t in shown]
    assert not any(a.overlaps(b) for k, a in enumerate(boxes) for b in boxes[k + 1:]), [t.get_text() for t in shown]
