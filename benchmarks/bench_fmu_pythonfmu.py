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

import tempfile
from pathlib import Path

from _fmu_loops import (best, fmpy_loop, libcosim_loop, numpy_loop, print_table, rss_plant,
                        skipped)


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
            sys_ = rss_plant(n)
            row = {"states": n, "numpy ZOH": best(numpy_loop, sys_, h, steps, 1.0)}
            p = export_pythonfmu(sys_, Path(tmp) / f"py{n}.fmu")
            row["pythonfmu/fmpy"] = best(fmpy_loop, p, h, steps, 1.0)
            row["pythonfmu/libcosimpy"] = best(libcosim_loop, p, h, steps)
            if export_native is not None:
                try:
                    q = export_native(sys_, Path(tmp) / f"c{n}.fmu")
                    row["native/fmpy"] = best(fmpy_loop, q, h, steps, 1.0)
                    row["native/libcosimpy"] = best(libcosim_loop, q, h, steps)
                except Exception as e:            # noqa: BLE001 - report, keep the other figures
                    skipped("native FMU", e)
            rows.append(row)
    print_table(f"step {h:g} s, 4 inputs, 4 outputs", rows, "states", 20)


if __name__ == "__main__":
    main()
