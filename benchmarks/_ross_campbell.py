"""The benchmark rotor in ROSS: time ``run_campbell`` and print JSON.

Runs in an interpreter where ``ross`` (ross-rotordynamics) is installed and
imports nothing from this project: ``bench_core.py`` passes the rotor as plain
numbers on standard input (JSON) and reads one JSON object from the
line of standard output that starts with ``MARKER``. See ``benchmarks/README.md`` for the set-up.

Input (JSON): ``{"rotor": {...}, "speeds": [...], "n_modes": 8,
"compare_speeds": [...], "n_timed_speeds": null | int}``, the rotor as written
by ``bench_core.rotor_spec``. With ``n_timed_speeds`` set, only that many
speeds (evenly picked from ``speeds``) are timed and the time is scaled to the
full sweep; ROSS solves each speed independently (one ``run_modal`` each, MAC
tracking is negligible), so the cost is proportional to the number of speeds.
"""

from __future__ import annotations

import json
import sys
import time

MARKER = "ROSS_CAMPBELL_RESULT "


def build(spec: dict):
    """The ROSS rotor of ``spec`` (SI units throughout)."""
    import ross as rs

    mat = spec["material"]
    steel = rs.Material(name="bench_steel", rho=mat["rho"], E=mat["E"], Poisson=mat["nu"])
    # Timoshenko beam: shear (Cowper's coefficient), rotary inertia and gyroscopic
    # terms, ROSS's defaults, stated here so that a change of default shows.
    shaft = [rs.ShaftElement(L=e["length"], idl=e["inner_diameter"], odl=e["outer_diameter"],
                             material=steel, n=i, shear_effects=True, rotary_inertia=True,
                             gyroscopic=True, shear_method_calc="cowper")
             for i, e in enumerate(spec["shaft"])]
    discs = [rs.DiskElement(n=d["node"], m=d["mass"], Id=d["transverse_inertia"], Ip=d["polar_inertia"])
             for d in spec["discs"]]
    bearings = [rs.BearingElement(n=b["node"], kxx=b["kxx"], kyy=b["kyy"], kzz=b["kzz"],
                                  cxx=b["cxx"], cyy=b["cyy"], czz=b["czz"])
                for b in spec["bearings"]]
    return rs.Rotor(shaft, discs, bearings)


def main() -> None:
    job = json.load(sys.stdin)
    t0 = time.perf_counter()
    import numpy as np
    import ross

    t_import = time.perf_counter() - t0
    speeds = np.asarray(job["speeds"], float)
    n_modes = int(job["n_modes"])
    # ROSS compiles its mode-shape routines with numba on the first modal
    # analysis of a process (tens of seconds): a one-off cost like an import,
    # paid here on a separate rotor object and reported on its own. The timed
    # rotor is a new object, since ROSS memoizes run_modal per speed on it.
    t0 = time.perf_counter()
    build(job["rotor"]).run_modal(speed=float(speeds[0]), num_modes=2 * (n_modes + 2))
    t_first_modal = time.perf_counter() - t0
    timed = speeds
    n_timed = job.get("n_timed_speeds")
    if n_timed is not None and n_timed < speeds.size:
        timed = speeds[np.unique(np.linspace(0, speeds.size - 1, int(n_timed)).round().astype(int))]
    # best of `repeat`, each on a new rotor object (run_modal is memoized per
    # speed on the object), as the rotormodel side takes its best
    t_all = []
    for _ in range(max(1, int(job.get("repeat", 1)))):
        t0 = time.perf_counter()
        rotor = build(job["rotor"])
        t_build = time.perf_counter() - t0
        t0 = time.perf_counter()
        rotor.run_campbell(timed, frequencies=n_modes)
        t_all.append((time.perf_counter() - t0) * speeds.size / timed.size)
    t_campbell = min(t_all)

    compare = {}
    for w in job["compare_speeds"]:
        # the same call run_campbell makes per speed (num_modes = 2 (frequencies + 2))
        modal = rotor.run_modal(speed=float(w), num_modes=2 * (n_modes + 2))
        ev = np.asarray(modal.evalues)
        compare[repr(float(w))] = {"re": ev.real.tolist(), "im": ev.imag.tolist()}

    out = {"ross_version": ross.__version__, "numpy_version": np.__version__,
               "python": sys.version.split()[0], "n_dofs": int(rotor.ndof),
               "t_import": t_import, "t_first_modal": t_first_modal, "t_build": t_build, "t_campbell": t_campbell,
               "t_campbell_all": t_all,
               "n_timed_speeds": int(timed.size), "n_speeds": int(speeds.size),
               "eigenvalues": compare}
    # ROSS's dependencies print notices on standard output at import: the result
    # is the one line that starts with the marker.
    print(MARKER + json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
