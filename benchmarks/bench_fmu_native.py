"""Microseconds per communication step of the native (C) FMU of a linear plant.

For a 20-state and a 200-state continuous plant (``control.rss``, 4 inputs,
4 outputs) and the 70-state reduced rotor of ``controllers.examples`` at
1000 rad/s (5 inputs, 5 outputs), at a fixed step (the cached zero-order hold
is reused), this times in one run:

* ``numpy ZOH``: the plain Python loop ``x = Phi x + Gamma u; y = C x``;
* ``native/fmpy``: the FMI 2 FMU from fmpy's ``FMU2Slave`` (per step: set the
  inputs, doStep, get the outputs);
* ``native/ctypes``: the same three calls through ctypes with prebuilt
  argument arrays, close to the FMU's own cost plus one foreign call each;
* ``native/libcosimpy``: the FMU alone in libcosim (``step(n)``; libcosim
  reads every output after each step).

Run::

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_fmu_native.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from _fmu_loops import (best, fmpy_loop, fmpy_slave, libcosim_loop, numpy_loop, print_table,
                        rss_plant, skipped)

H = 1e-4  # communication step [s]


def rotor_plant():
    import rotormodel as rm
    from controllers.examples import staggered_rotor

    reduced = rm.reduce(staggered_rotor(0.5).assemble(), cutoff_hz=2000.0, max_speed=3000.0)
    return reduced.state_space(1000.0)


def ctypes_loop(path, h, steps):
    import ctypes

    f, ins, outs = fmpy_slave(path, h)
    # fresh function objects (dll[...] is not cached), so fmpy's keep their argtypes
    dll, c = f.dll, ctypes.c_void_p(f.component)
    vin = (ctypes.c_uint * len(ins))(*ins)
    vout = (ctypes.c_uint * len(outs))(*outs)
    u = (ctypes.c_double * len(ins))(*([1e-3] * len(ins)))
    y = (ctypes.c_double * len(outs))()
    set_real, do_step, get_real = dll["fmi2SetReal"], dll["fmi2DoStep"], dll["fmi2GetReal"]
    do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    nin, nout = ctypes.c_size_t(len(ins)), ctypes.c_size_t(len(outs))
    t = h
    t0 = time.perf_counter()
    for _ in range(steps):
        set_real(c, vin, nin, u)
        do_step(c, t, h, 1)
        get_real(c, vout, nout, y)
        t += h
    us = (time.perf_counter() - t0) / steps * 1e6
    f.terminate()
    f.freeInstance()
    return us


def main() -> None:
    from fmu.native import export_native

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        cases = [("rss 20", rss_plant(20), 20000), ("rss 200", rss_plant(200), 5000),
                 ("rotor 70", rotor_plant(), 10000)]
        for label, sys_, steps in cases:
            t0 = time.perf_counter()
            path = export_native(sys_, Path(tmp) / f"n{sys_.nstates}.fmu")
            row = {"plant": label, "export [ms]": (time.perf_counter() - t0) * 1e3,
                   "numpy ZOH": best(numpy_loop, sys_, H, steps, 1e-3),
                   "native/fmpy": best(fmpy_loop, path, H, steps, 1e-3),
                   "native/ctypes": best(ctypes_loop, path, H, steps)}
            try:
                row["native/libcosimpy"] = best(libcosim_loop, path, H, steps)
            except Exception as e:            # noqa: BLE001 - report, keep the other figures
                skipped("libcosimpy", e)
            rows.append(row)
    print_table(f"step {H:g} s; export time in ms", rows, "plant", 18)


if __name__ == "__main__":
    main()
