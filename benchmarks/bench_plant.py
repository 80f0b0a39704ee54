"""Benchmark of the plant: reduction of a ~1,500-DOF bladed AMB rotor, then plants
and their eigenvalues at 100 speeds.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_plant.py``. Prints the
figures (nothing is asserted on time) and the reduced plant's eigenvalue error
against the full model at three speeds.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg as la  # noqa: E402

import rotormodel as rm  # noqa: E402


def bench_rotor() -> rm.Rotor:
    """A 0.8 m shaft with five staggered blade rows on two radial AMBs and a thrust AMB."""
    steel = rm.Material(E=211e9, rho=7810.0)
    alu = rm.Material(E=72e9, rho=2800.0)
    n = 64
    shaft = [rm.ShaftElement(0.8 / n, 0.05, steel) for _ in range(n)]
    rows = [rm.BladeRow(24, 0.07, 0.14, area=(20e-6, 12e-6), i2=(8e-12, 4e-12), i3=(1.2e-10, 6e-11),
                        stagger=(0.5, 0.7), material=alu, n_elements=14, node=node, name=f"row{k + 1}")
            for k, node in enumerate((16, 24, 32, 40, 48))]
    discs = [rm.RigidDisc.from_geometry(r.node, 0.05, 0.14, 0.015, alu) for r in rows]
    ambs = [rm.MagneticBearing("amb_a", 4, sensor_node=2, k_i=150.0, k_s=4e5),
            rm.MagneticBearing("amb_b", n - 4, sensor_node=n - 2, k_i=150.0, k_s=4e5),
            rm.MagneticBearing("amb_z", 0, axes=("z",), k_i=150.0, k_s=2e5)]
    return rm.Rotor(shaft=shaft, discs=discs, blade_rows=rows, magnetic_bearings=ambs,
                    force_inputs=[rm.ForceInput("unbalance", 32)])


def main() -> None:
    t0 = time.perf_counter()
    model = bench_rotor().assemble()
    t_asm = time.perf_counter() - t0
    print(f"model: {model.n_dofs} DOFs, {len(model.input_names)} inputs, "
          f"{len(model.output_names)} outputs; assembly {t_asm:.3f} s")
    for method in ("modal", "craig-bampton"):
        t0 = time.perf_counter()
        red = rm.reduce(model, method, cutoff_hz=3000.0, max_speed=3000.0)
        t_red = time.perf_counter() - t0
        speeds = np.linspace(0.0, 3000.0, 100)
        red.state_space(0.0)   # warm-up: the first call imports python-control (~1 s, once)
        t0 = time.perf_counter()
        for w in speeds:
            plant = red.state_space(w)
            la.eigvals(plant.A)
        t_plants = time.perf_counter() - t0
        t0 = time.perf_counter()
        chk = red.check([0.0, 1500.0, 3000.0])
        t_chk = time.perf_counter() - t0
        print(f"{method:>13}: reduction {t_red:.2f} s -> {red.n_states} states; "
              f"100 plants + eigenvalues {t_plants:.2f} s; max eigenvalue error below 3 kHz "
              f"vs full model {chk.max_relative_error.max():.1e} over {chk.n_compared.min()}+ modes "
              f"(check {t_chk:.1f} s)")


if __name__ == "__main__":
    main()
