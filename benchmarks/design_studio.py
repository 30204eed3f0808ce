"""The design studio's refresh after a slider move: the steady state, the deck profile, the
feasibility report and the redrawn figure (and, with the viewer, the meshcat animation sent).

Each figure is the median of several moves of the force-amplitude slider (the studio's own
callback, as a click runs it), on the reference machine by the linear model and by collocation,
and on the hexapod by the linear model (its deck on 5 points).
Run: python benchmarks/design_studio.py
"""

from __future__ import annotations

import contextlib
import io
import statistics
import time as clock

from pneuvib.viewer.design_studio import DesignStudio


def refresh_times(machine: str, method: str, viewer: bool, moves: int) -> list[float]:
    with contextlib.redirect_stdout(io.StringIO()):  # outside a notebook the studio's displays print their reprs
        studio = DesignStudio(machine, method=method, viewer=viewer)
        slider = studio.controls["force_amplitude"]
        times = []
        try:
            for i in range(moves):
                start = clock.perf_counter()
                slider.value = slider.value * (1.02 if i % 2 == 0 else 1 / 1.02)
                times.append(clock.perf_counter() - start)
        finally:
            studio.close()
    return times


def main():
    print(f"{'machine':10s} {'route':9s} {'viewer':6s} {'median refresh':>15s} {'slowest':>9s}")
    for machine, method, viewer, moves in (
        ("reference", "linear", False, 9),
        ("reference", "linear", True, 9),
        ("reference", "periodic", False, 9),
        ("reference", "periodic", True, 9),
        ("hexapod", "linear", False, 3),
    ):
        times = refresh_times(machine, method, viewer, moves)
        print(
            f"{machine:10s} {method:9s} {'yes' if viewer else 'no':6s} {statistics.median(times) * 1e3:12.0f} ms {max(times) * 1e3:6.0f} ms"
        )


if __name__ == "__main__":
    main()
