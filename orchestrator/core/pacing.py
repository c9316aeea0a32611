"""Real-time pacing of a run (libcosim's ``real_time_config``): each communication point released at an absolute
deadline, t0 + n·h/F of wall time after the loop began, so a late step does not push every later one back (no drift
over a long run), and the lateness of each release kept for the run's statistics.

The pacer sleeps until shortly before a deadline (the OS wakes a sleeper late by up to a scheduler tick) and spins
on the clock for the rest. The clock is an object, so that the tests drive a fake one instead of the wall.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

#: the last stretch before a deadline spent spinning, not sleeping: time.sleep wakes up to ~1 ms late on Linux
SPIN_NS = 1_000_000
#: a point released later than this after its deadline is missed too (the OS woke the sleeper past the spin)
SLACK_NS = 100_000


class Clock(Protocol):
    """What a pacer reads and waits on."""

    def now_ns(self) -> int: ...

    def sleep_ns(self, duration: int) -> None: ...


class WallClock:
    """The machine's monotonic clock (time.perf_counter_ns) and time.sleep."""

    now_ns = staticmethod(time.perf_counter_ns)

    @staticmethod
    def sleep_ns(duration: int) -> None:
        time.sleep(duration / 1e9)


@dataclass(frozen=True)
class RealTime:
    """A scenario's ``realtime``: run at ``factor`` times real time; ``strict``: a missed deadline is a fault."""

    factor: float = 1.0
    strict: bool = False


class Pacer:
    """Releases communication point n of a run at its deadline and measures how late each release was.

    A deadline is missed when the point is reached after its deadline: the step before it (with the exchange and
    the recording) took longer than h/F of wall time, on top of whatever slack the earlier steps left."""

    def __init__(self, config: RealTime, step: float, points: int, clock: Clock | None = None) -> None:
        self.config, self.clock = config, clock or WallClock()
        self.period_ns = step / config.factor * 1e9  # float: n·period rounded per point, no sum of rounded periods
        self.step = step
        # ms per released point, float32: 4 bytes a step (40 MB for 10^7 steps), to 7 digits
        self.lateness = np.zeros(points, dtype=np.float32)
        self.misses = 0
        self.released = 0
        self.first_miss: int | None = None
        self.started_ns = self.released_ns = 0

    def start(self) -> None:
        """Point 0 is released now: every deadline counts from here."""
        self.started_ns = self.released_ns = self.clock.now_ns()
        self.released = 1

    def wait(self, n: int) -> bool:
        """Wait for point n's deadline; whether it was missed (reached after its deadline, or released more than
        SLACK_NS after it)."""
        clock = self.clock
        deadline = self.started_ns + round(n * self.period_ns)
        now = clock.now_ns()
        missed = now > deadline
        if not missed:
            if deadline - now > SPIN_NS:
                clock.sleep_ns(deadline - now - SPIN_NS)
            now = clock.now_ns()
            while now < deadline:
                now = clock.now_ns()
            missed = now - deadline > SLACK_NS
        if missed:
            self.misses += 1
            if self.first_miss is None:
                self.first_miss = n
        self.lateness[n] = (now - deadline) / 1e6
        self.released, self.released_ns = n + 1, now
        return missed

    def report(self) -> dict[str, Any]:
        """What meta.json and metrics.json say of the pacing: the factor asked, the factor achieved (simulated time
        over the wall time from point 0's release to the last point's), the misses and the lateness (ms)."""
        late = self.lateness[1 : self.released].astype(np.float64)  # point 0 is the origin, never late
        wall_ns = self.released_ns - self.started_ns  # to the last release: what came after it is no step
        simulated = (self.released - 1) * self.step
        achieved = simulated / (wall_ns / 1e9) if wall_ns > 0 else float(self.config.factor)
        return {
            "factor": self.config.factor,
            "strict": self.config.strict,
            "achieved_factor": achieved,
            "deadline_misses": self.misses,
            "deadlines": max(self.released - 1, 0),
            "lateness_ms": {
                "median": float(np.median(late)) if late.size else 0.0,
                "p99": float(np.percentile(late, 99)) if late.size else 0.0,
                "max": float(late.max()) if late.size else 0.0,
            },
        }


def behind(report: dict[str, Any]) -> str | None:
    """One line saying that a run could not keep up with its real-time factor; None when it missed no deadline."""
    if not report.get("deadline_misses"):
        return None
    late = report["lateness_ms"]
    return (
        f"could not keep up with real time x{report['factor']:g}: achieved x{report['achieved_factor']:.3g}, "
        f"{report['deadline_misses']} of {report['deadlines']} deadlines missed (lateness p99 {late['p99']:.3g} "
        f"ms, max {late['max']:.3g} ms)"
    )
