"""Benchmark of the closed-loop verdict on the turbomolecular-pump example.

``stability()`` as it runs now (converged sensitivity peaks over the band,
adaptive speed refinement with onset speeds) against the fixed-grid check it
replaces (eigenvalues at the sampled speeds only, ``max |S|`` on 2000
log-spaced points from 1 Hz to 10 kHz by a dense solve per frequency), on the
bladed model (unstable) and its rigid-disc model (stable: peaks measured), at
the rotor file's 9 speeds with the sensitivity at the first and last.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_verdict.py``. Prints the
figures (nothing is asserted on time; on a shared machine they vary).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402
from unittest import mock  # noqa: E402

import numpy as np  # noqa: E402

import sys  # noqa: E402

import controllers as ct  # noqa: E402
from rotormodel.cases import load_case, reduce_case, rigid_disc_case, speeds_of  # noqa: E402

_module = sys.modules["controllers.stability"]       # the module (ct.stability is the function)


def fixed_grid(reduced, controller, speeds):
    """The fixed-grid check: eigenvalues at the sampled speeds, grid maximum of |S|."""
    rep = ct.stability(reduced, controller, speeds, sensitivity_speeds=[], refine=False)
    grid = np.geomspace(1.0, 1e4, 2000)
    peaks = {}
    with mock.patch.object(_module, "_modal_form", lambda sys: None):     # dense solves
        for w in (speeds[0], speeds[-1]):
            for axis, L in ct.loop_gains(reduced.state_space(float(w)), controller, grid).items():
                peaks[axis] = max(peaks.get(axis, 0.0), float(np.max(np.abs(1 / (1 + L)))))
    return rep, peaks


def main() -> None:
    case = load_case(example="turbomolecular-pump")
    speeds = speeds_of(case)
    for name, c in (("bladed", case), ("rigid-disc", rigid_disc_case(case))):
        reduced = reduce_case(c)
        pid = ct.design(reduced, c.controller, rotor=c.rotor, name="pid")
        ct.stability(reduced, pid, speeds[:1], sensitivity_speeds=[])          # warm-up
        t0 = time.perf_counter()
        old, old_peaks = fixed_grid(reduced, pid, speeds)
        t_old = time.perf_counter() - t0
        t0 = time.perf_counter()
        new = ct.stability(reduced, pid, speeds)
        t_new = time.perf_counter() - t0
        print(f"{name} model ({reduced.n_states} states, {speeds.size} speeds, band "
              f"{new.band_hz:g} Hz):")
        print(f"  fixed grid       {t_old:6.2f} s  stable={old.stable}  peaks "
              + ", ".join(f"{v:.3f}" for v in old_peaks.values()))
        print(f"  converged/refined {t_new:5.2f} s  stable={new.stable}  added speeds "
              f"{new.added_speeds}, onsets {np.round(new.onset_speeds, 1).tolist()}, peaks "
              + ", ".join("unstable" if np.isnan(v) else f"{v:.3f}" for v in new.sensitivity_peaks.values()))
        print(f"  ratio {t_new / t_old:.2f} (required <= 2)")


if __name__ == "__main__":
    main()
