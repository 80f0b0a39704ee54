"""The main job end to end: ``rotormodel demo``.

On the turbomolecular-pump example (``rotormodel.examples.turbomolecular_pump``,
its shipped rotor file with a PID a rigid-rotor design accepts) the demo runs
these steps (:mod:`fmu.demo.steps`), each returning a small dataclass
(:mod:`fmu.demo.data`):

1. builds the FE model (shaft, four flexible bladed discs, AMBs) and its
   rigid-disc equivalent, and draws the Campbell diagram with critical speeds;
2. reduces both to speed-dependent plants;
3. checks the PID on the rigid-disc model and on the bladed model over the
   speed range (stability, the unstable modes and their growth rates, ISO
   14839-3 zones, margins), and sweeps the PID's roll-off frequency against
   speed (stability map);
4. designs LQG controllers on the bladed plant, once at rest and redesigned
   per speed, and checks them;
5. runs closed-loop unbalance responses at the top speed, under the LQG that
   passes and under the PID that fails, each with its loop's growth rate (the
   failing one long enough for the growth to show);
6. exports the plant (LPV, speed input) and the discrete PID as native FMI 2.0
   FMUs (and the plant also with pythonfmu), co-simulates them with fmpy and
   compares the result with the library's own sampled-data simulation;
7. writes PNG plots (:mod:`fmu.demo.figures`), the FMUs, and ``summary.json``
   and ``report.md`` from the steps' data only (:mod:`fmu.demo.report`).

It lives in ``fmu`` because it uses all three packages (``fmu`` depends on
``rotormodel`` and ``controllers``, never the other way round).
"""

from .run import INCOMPLETE, run_demo
from .steps import DT

__all__ = ["DT", "INCOMPLETE", "run_demo"]
