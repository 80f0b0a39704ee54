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

import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

H = 1e-4  # communication step [s]


def rss_plant(n: int, seed: int = 0):
    import control

    np.random.seed(seed)                      # control.rss draws from numpy's global generator
    g = control.rss(n, 4, 4, strictly_proper=True)
    return control.ss(g.A, g.B, g.C, g.D, inputs=[f"amb_{k}_i_x" for k in "abcd"],
                      outputs=[f"amb_{k}_x" for k in "abcd"], name=f"plant{n}")


def rotor_plant():
    import rotormodel as rm
    from controllers.examples import staggered_rotor

    reduced = rm.reduce(staggered_rotor(0.5).assemble(), cutoff_hz=2000.0, max_speed=3000.0)
    return reduced.state_space(1000.0)


def numpy_loop(sys_, h, steps):
    from fmu._system import zoh

    Phi, Gamma = zoh(np.asarray(sys_.A), np.asarray(sys_.B), h)
    C = np.asarray(sys_.C)
    x = np.zeros(sys_.nstates)
    u = np.full(sys_.ninputs, 1e-3)
    t0 = time.perf_counter()
    for _ in range(steps):
        x = Phi @ x + Gamma @ u
        y = C @ x
    del y
    return (time.perf_counter() - t0) / steps * 1e6


def _slave(path):
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    md = fmpy.read_model_description(str(path))
    ins = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    f = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(path)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.doStep(0.0, H)                          # the first step computes the discretization
    return f, ins, outs


def fmpy_loop(path, h, steps):
    f, ins, outs = _slave(path)
    u = [1e-3] * len(ins)
    t = h
    t0 = time.perf_counter()
    for _ in range(steps):
        f.setReal(ins, u)
        f.doStep(t, h)
        f.getReal(outs)
        t += h
    us = (time.perf_counter() - t0) / steps * 1e6
    f.terminate()
    f.freeInstance()
    return us


def ctypes_loop(path, h, steps):
    import ctypes

    f, ins, outs = _slave(path)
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


def libcosim_loop(path, h, steps):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_step_size(int(round(h * 1e9)))
    ex.add_local_slave(CosimLocalSlave(fmu_path=str(Path(path).resolve()), instance_name="bench"))
    ex.step(1)                                # initialization and the discretization
    t0 = time.perf_counter()
    ex.step(steps)
    return (time.perf_counter() - t0) / steps * 1e6


def best(fn, *args, repeat: int = 3) -> float:
    """The fastest of ``repeat`` runs (the machine is shared; the minimum is the cost)."""
    return min(fn(*args) for _ in range(repeat))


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
                   "numpy ZOH": best(numpy_loop, sys_, H, steps),
                   "native/fmpy": best(fmpy_loop, path, H, steps),
                   "native/ctypes": best(ctypes_loop, path, H, steps)}
            try:
                row["native/libcosimpy"] = best(libcosim_loop, path, H, steps)
            except Exception as e:            # noqa: BLE001 - report, keep the other figures
                print(f"libcosimpy skipped: {type(e).__name__}: {e}", file=sys.stderr)
            rows.append(row)
    cols = list(dict.fromkeys(k for r in rows for k in r))
    print("microseconds per communication step, best of 3 (OPENBLAS_NUM_THREADS="
          f"{os.environ.get('OPENBLAS_NUM_THREADS')}, step {H:g} s; export time in ms)")
    print("  ".join(f"{c:>18}" for c in cols))
    for r in rows:
        print("  ".join(f"{r[c]:>18}" if c == "plant" else f"{r[c]:>18.1f}" for c in cols))


if __name__ == "__main__":
    main()
