"""The timing loops of the FMU benchmarks (bench_fmu_native.py, bench_fmu_pythonfmu.py).

Each loop returns microseconds per communication step of size ``h`` [s],
after a first step that builds the FMU's cached zero-order hold.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def rss_plant(n: int, seed: int = 0):
    """A stable random ``n``-state plant with 4 inputs and 4 outputs named like bearing signals."""
    import control

    np.random.seed(seed)                      # control.rss draws from numpy's global generator
    g = control.rss(n, 4, 4, strictly_proper=True)
    return control.ss(g.A, g.B, g.C, g.D, inputs=[f"amb_{k}_i_x" for k in "abcd"],
                      outputs=[f"amb_{k}_x" for k in "abcd"], name=f"plant{n}")


def numpy_loop(sys_, h: float, steps: int, u: float) -> float:
    """The plain Python loop ``x = Phi x + Gamma u; y = C x`` (inputs all ``u``)."""
    from fmu._system import zoh

    Phi, Gamma = zoh(np.asarray(sys_.A), np.asarray(sys_.B), h)
    C = np.asarray(sys_.C)
    x = np.zeros(sys_.nstates)
    uu = np.full(sys_.ninputs, u)
    t0 = time.perf_counter()
    for _ in range(steps):
        x = Phi @ x + Gamma @ uu
        y = C @ x
    del y
    return (time.perf_counter() - t0) / steps * 1e6


def fmpy_slave(path, h: float):
    """An FMI 2 slave of fmpy in step mode after one step of ``h``, its input and output references."""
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
    f.doStep(0.0, h)                          # the first step computes the discretization
    return f, ins, outs


def fmpy_loop(path, h: float, steps: int, u: float) -> float:
    """Per step through fmpy: set the inputs (all ``u``), doStep, get the outputs."""
    f, ins, outs = fmpy_slave(path, h)
    uu = [u] * len(ins)
    t = h
    t0 = time.perf_counter()
    for _ in range(steps):
        f.setReal(ins, uu)
        f.doStep(t, h)
        f.getReal(outs)
        t += h
    us = (time.perf_counter() - t0) / steps * 1e6
    f.terminate()
    f.freeInstance()
    return us


def libcosim_loop(path, h: float, steps: int) -> float:
    """The FMU alone in libcosim, ``step(steps)`` (libcosim reads every output after each step)."""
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


def skipped(what: str, error: Exception) -> None:
    """Report a figure that could not be measured (the others are kept)."""
    print(f"{what} skipped: {type(error).__name__}: {error}", file=sys.stderr)


def print_table(conditions: str, rows: list[dict], label: str, width: int) -> None:
    """The figures in microseconds, one column per key (first seen first), ``label`` as it is."""
    cols = list(dict.fromkeys(k for r in rows for k in r))
    print("microseconds per communication step, best of 3 (OPENBLAS_NUM_THREADS="
          f"{os.environ.get('OPENBLAS_NUM_THREADS')}, {conditions})")
    print("  ".join(f"{c:>{width}}" for c in cols))
    for r in rows:
        print("  ".join(f"{r[c]!s:>{width}}" if c == label else f"{r[c]:>{width}.1f}"
                        for c in cols))
