"""Microseconds per communication step of the FMUs of a linear plant.

For a 20-state and a 200-state continuous plant (4 inputs, 4 outputs, fixed
step, so the cached zero-order hold is reused) this times, in one run:

* ``numpy ZOH``: the plain loop ``x = Phi x + Gamma u; y = C x`` in Python;
* ``pythonfmu/fmpy``: the pythonfmu FMU driven from fmpy in this process
  (per step: set 4 inputs, doStep, get 4 outputs);
* ``pythonfmu/libcosimpy``: the same FMU alone in libcosim (``step(n)``;
  libcosim reads every output after each step);
* ``native/fmpy``, ``native/libcosimpy``: the C FMU of ``fmu.export_native``,
  when it is available and builds.

Run::

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_fmu_pythonfmu.py
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def plant(n: int, seed: int = 0):
    import control

    np.random.seed(seed)                      # control.rss draws from numpy's global generator
    g = control.rss(n, 4, 4, strictly_proper=True)
    return control.ss(g.A, g.B, g.C, g.D, inputs=[f"amb_{k}_i_x" for k in "abcd"],
                      outputs=[f"amb_{k}_x" for k in "abcd"], name=f"plant{n}")


def numpy_loop(sys, h, steps):
    from fmu._system import zoh

    Phi, Gamma = zoh(np.asarray(sys.A), np.asarray(sys.B), h)
    C = np.asarray(sys.C)
    x = np.zeros(sys.nstates)
    u = np.ones(sys.ninputs)
    t0 = time.perf_counter()
    for _ in range(steps):
        x = Phi @ x + Gamma @ u
        y = C @ x
    del y
    return (time.perf_counter() - t0) / steps * 1e6


def fmpy_loop(path, h, steps):
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    md = fmpy.read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ins = [vr[v.name] for v in md.modelVariables if v.causality == "input"]
    outs = [vr[v.name] for v in md.modelVariables if v.causality == "output"]
    d = fmpy.extract(str(path))
    f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="bench")
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    u = [1.0] * len(ins)
    f.doStep(0.0, h)                          # first step builds the ZOH cache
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


def libcosim_loop(path, h, steps):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_step_size(int(round(h * 1e9)))
    slave = CosimLocalSlave(fmu_path=str(Path(path).resolve()), instance_name="bench")
    ex.add_local_slave(slave)
    ex.step(1)                                # initialization and the ZOH cache
    t0 = time.perf_counter()
    ex.step(steps)
    return (time.perf_counter() - t0) / steps * 1e6


def best(fn, *args, repeat: int = 3) -> float:
    """The fastest of ``repeat`` runs (the machine is shared; the minimum is the cost)."""
    return min(fn(*args) for _ in range(repeat))


def main() -> None:
    from fmu.pythonfmu_export import export_pythonfmu

    try:
        from fmu.native import export_native
    except ImportError:
        export_native = None
    h = 1e-4
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n, steps in ((20, 20000), (200, 5000)):
            sys_ = plant(n)
            row = {"states": n, "numpy ZOH": best(numpy_loop, sys_, h, steps)}
            p = export_pythonfmu(sys_, Path(tmp) / f"py{n}.fmu")
            row["pythonfmu/fmpy"] = best(fmpy_loop, p, h, steps)
            row["pythonfmu/libcosimpy"] = best(libcosim_loop, p, h, steps)
            if export_native is not None:
                try:
                    q = export_native(sys_, Path(tmp) / f"c{n}.fmu")
                    row["native/fmpy"] = best(fmpy_loop, q, h, steps)
                    row["native/libcosimpy"] = best(libcosim_loop, q, h, steps)
                except Exception as e:            # noqa: BLE001 - report, keep the other figures
                    print(f"native FMU skipped: {type(e).__name__}: {e}", file=sys.stderr)
            rows.append(row)
    cols = list(dict.fromkeys(k for r in rows for k in r))
    print("microseconds per communication step, best of 3 (OPENBLAS_NUM_THREADS="
          f"{os.environ.get('OPENBLAS_NUM_THREADS')}, step {h:g} s, 4 inputs, 4 outputs)")
    print("  ".join(f"{c:>20}" for c in cols))
    for r in rows:
        print("  ".join(f"{r[c]:>20.1f}" if c != "states" else f"{r[c]:>20d}" for c in cols))


if __name__ == "__main__":
    main()
