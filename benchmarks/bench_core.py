"""Benchmark of the FE core: assembly, modes and a 51-speed Campbell sweep.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_core.py``. Prints the
figures; nothing is asserted on time. The projected solver's eigenvalues are
compared with a dense solve of the full first-order problem at a few speeds.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import rotormodel as rm  # noqa: E402


def bench_rotor(n_elements: int) -> rm.Rotor:
    """A 1 m steel shaft with two discs on two damped bearings."""
    steel = rm.Material(E=211e9, rho=7810.0, nu=0.3)
    L = 1.0 / n_elements
    shaft = [rm.ShaftElement(L, 0.06 if i < n_elements // 2 else 0.05, steel) for i in range(n_elements)]
    return rm.Rotor(
        shaft=shaft,
        discs=[rm.RigidDisc.from_geometry(n_elements // 3, 0.06, 0.35, 0.04, steel),
               rm.RigidDisc.from_geometry(2 * n_elements // 3, 0.05, 0.25, 0.05, steel)],
        bearings=[rm.Bearing(0, 5e7, 7e7, kzz=1e8, cxx=500, cyy=500, czz=200),
                  rm.Bearing(n_elements, 5e7, 7e7, cxx=500, cyy=500)],
        constraints=[rm.Constraint(0, ("rz",))],
    )


def main() -> None:
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import rotormodel"], check=True)
    t_import_proc = time.perf_counter() - t
    out = subprocess.run([sys.executable, "-X", "importtime", "-c", "import rotormodel"],
                         capture_output=True, text=True, check=True).stderr
    cum = [int(l.split("|")[1]) for l in out.splitlines() if l.strip().endswith("rotormodel")]
    print(f"import rotormodel: {cum[-1] / 1e6:.3f} s (cumulative import time; "
          f"whole interpreter start + import {t_import_proc:.3f} s)")
    speeds = np.linspace(0.0, 3000.0, 51)
    n_modes = 12
    for n_el in (30, 300):
        t0 = time.perf_counter()
        rotor = bench_rotor(n_el)
        model = rotor.assemble()
        t_asm = time.perf_counter() - t0
        t0 = time.perf_counter()
        res = model.modes(speed=1500.0, n_modes=n_modes)
        t_modes = time.perf_counter() - t0
        t0 = time.perf_counter()
        camp = model.campbell(speeds, n_modes=n_modes, progress=False)
        t_camp = time.perf_counter() - t0
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        # accuracy against the dense first-order solve at three speeds
        errs = []
        t0 = time.perf_counter()
        for w in (0.0, 1500.0, 3000.0):
            ref = model.modes(speed=w, n_modes=n_modes, method="dense").eigenvalues
            got = model.modes(speed=w, n_modes=n_modes, method="projected").eigenvalues
            errs.append(np.max(np.abs(got - ref) / np.abs(ref)))
        t_dense = (time.perf_counter() - t0) / 3
        print(f"{n_el:4d} elements ({model.n_dofs} DOFs): assemble {t_asm:.3f} s, "
              f"modes {t_modes:.3f} s, campbell 51 speeds x {n_modes} modes {t_camp:.3f} s, "
              f"max rel. eigenvalue error vs dense {max(errs):.1e} "
              f"(dense solve {t_dense:.2f} s per speed), peak RSS before the dense check {peak:.0f} MiB")
        assert res.n_modes == n_modes and camp.n_branches == n_modes


if __name__ == "__main__":
    main()
