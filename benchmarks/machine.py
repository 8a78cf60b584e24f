"""The machine a benchmark ran on, how busy it was, and repeated timings.

A timing on a shared machine moves with what else runs there, so every figure comes
with its spread, and the report says how much of the CPU other processes took while it
ran: from /proc/stat (all CPUs' busy time) less this process's own CPU time.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from dataclasses import dataclass, field

#: A run is flagged as disturbed when other processes took more than this share of the
#: CPUs, or, where that cannot be measured, the 1-minute load average was above this many
#: runnable tasks per usable core.
BUSY_SHARE = 0.10
BUSY_LOAD_PER_CORE = 0.25
#: A stretch is flagged as slowed when its speed probe (the same small piece of work, timed
#: before and after it) took this many times the fastest probe of the run: on a virtual
#: machine the host can slow the guest with no steal time and no other process showing
#: (on this project's machine three full runs within an hour gave headline medians of 81,
#: 88 and 57 ms, each with 0% taken by others).
SLOW_PROBE = 1.2


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def usable_cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def machine_info() -> dict:
    import numba  # noqa: PLC0415
    import numpy as np  # noqa: PLC0415
    return {"cpu": cpu_model(), "cores": os.cpu_count(), "cores_usable": usable_cores(),
            "numba_threads": numba.get_num_threads(), "python": platform.python_version(),
            "platform": platform.platform(), "numpy": np.__version__, "numba": numba.__version__}


def _proc_stat() -> tuple[float, float, float] | None:
    """(busy, steal, total) CPU seconds over all CPUs since boot, or None off Linux."""
    try:
        with open("/proc/stat", encoding="utf-8") as f:
            fields = [float(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    hz = os.sysconf("SC_CLK_TCK")
    user, nice, system, idle, iowait, irq, softirq, steal = (fields + [0.0] * 8)[:8]
    busy = user + nice + system + irq + softirq
    return busy / hz, steal / hz, (busy + idle + iowait + steal) / hz


def _own_cpu() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


@dataclass
class Load:
    """How busy the machine was over one stretch of the benchmark."""

    load_before: tuple[float, float, float]
    load_after: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seconds: float = 0.0
    others_share: float | None = None   # share of all CPUs used by other processes
    steal_share: float | None = None    # share taken by the hypervisor (a VM's neighbours)
    own_share: float = 0.0              # share this process (and its children) used
    probe: tuple[float, float] | None = None   # the speed probe's seconds, before and after

    def slowed(self, best: float) -> float | None:
        """How many times the run's fastest probe ``best`` this stretch's slower probe took,
        if that is more than SLOW_PROBE; else None."""
        if self.probe is None or best <= 0.0:
            return None
        ratio = max(self.probe) / best
        return ratio if ratio > SLOW_PROBE else None

    @property
    def busy(self) -> bool:
        """Whether other work took a share of the CPUs worth a warning: measured (Linux's
        /proc/stat, less this process), else guessed from the load average, which counts
        this benchmark's own work of the last minute too (so it is the fallback only)."""
        if self.others_share is not None:
            return self.others_share + (self.steal_share or 0.0) > BUSY_SHARE
        return self.load_before[0] > BUSY_LOAD_PER_CORE * usable_cores()

    def summary(self) -> str:
        parts = [f"load average {self.load_before[0]:.2f} before, {self.load_after[0]:.2f} after"]
        if self.others_share is not None:
            parts.append(f"other processes used {self.others_share:.0%} of the CPUs")
        if self.steal_share:
            parts.append(f"the hypervisor took {self.steal_share:.0%}")
        parts.append(f"this benchmark {self.own_share:.0%}")
        if self.probe is not None:
            parts.append(f"the speed probe {self.probe[0] * 1e3:.1f} ms before, {self.probe[1] * 1e3:.1f} ms after")
        return ", ".join(parts)


class LoadMeter:
    """``with LoadMeter(probe) as m: ...`` then ``m.load``: the machine's load over the block,
    and, with ``probe`` (a function returning the seconds a fixed piece of work took), how
    fast the machine ran just before and just after it (outside the measured stretch)."""

    def __init__(self, probe=None):
        self._probe = probe

    def __enter__(self) -> LoadMeter:
        before = self._probe() if self._probe is not None else None
        self.load = Load(load_before=os.getloadavg())
        self._before = before
        self._stat, self._own, self._start = _proc_stat(), _own_cpu(), time.perf_counter()
        return self

    def __exit__(self, *exc) -> None:
        load = self.load
        load.seconds = time.perf_counter() - self._start
        load.load_after = os.getloadavg()
        own = _own_cpu() - self._own
        stat = _proc_stat()
        if self._stat is not None and stat is not None and stat[2] > self._stat[2]:
            total = stat[2] - self._stat[2]
            busy, steal = stat[0] - self._stat[0], stat[1] - self._stat[1]
            load.others_share = max(0.0, (busy - own) / total)
            load.steal_share = max(0.0, steal / total)
            load.own_share = min(1.0, own / total)
        else:
            load.own_share = own / max(load.seconds * usable_cores(), 1e-9)
        if self._probe is not None:
            load.probe = (self._before, self._probe())


@dataclass
class Timing:
    """Repeated wall-clock timings of one thing: the median carries, the spread qualifies it."""

    runs: list[float] = field(default_factory=list)

    @property
    def median(self) -> float:
        return statistics.median(self.runs)

    @property
    def low(self) -> float:
        return min(self.runs)

    @property
    def high(self) -> float:
        return max(self.runs)

    @property
    def spread(self) -> float:
        """(max − min) / median: how far apart the repeats landed."""
        return (self.high - self.low) / self.median if self.median > 0 else 0.0

    def text(self, digits: int = 3) -> str:
        return f"{self.median:.{digits}g} s (±{self.spread / 2:.0%})"

