"""Benchmark of the FE core: import time and a 51-speed Campbell sweep, against ROSS.

One command prints every figure (``benchmarks/README.md`` has the set-up and
the figures measured)::

    python benchmarks/bench_core.py --ross-python /path/to/ross-venv/bin/python

Nothing is asserted on time. Each measurement runs in a fresh interpreter
(``--worker``), because the BLAS thread count is fixed when numpy is first
imported and the peak resident memory of a process only grows:

* threads ``one``: ``OPENBLAS_NUM_THREADS=1`` (and ``OMP_``/``MKL_``), set
  before numpy loads; ``default``: those variables removed, the library's own
  choice (rotormodel still limits BLAS to one thread inside its solvers);
* the rotor (a 1 m steel shaft, two rigid discs, two damped bearings) at 30
  and 300 elements; ``rotor.assemble().campbell(speeds, n_modes=8)`` on a
  freshly assembled model each repeat (the Ritz basis is built inside the
  timing), best of ``--repeat``;
* peak resident memory (``ru_maxrss``) of that process after the sweeps;
* accuracy: the sweep's eigenvalues at a few speeds against the dense
  quadratic eigenproblem built here from ``model.M, C, G, K, K_w, M_ni`` with
  scipy (independent of the project's solvers), and the modal assurance
  criterion of each branch between consecutive speeds (``CampbellResult.mac``);
* ROSS (``--ross-python``, an interpreter with ross-rotordynamics): the same
  rotor built in both codes (``rotor_spec``), ``run_campbell(speeds,
  frequencies=8)`` timed in the same thread setting, best of
  ``--ross-repeat`` sweeps on new rotor objects (as rotormodel's side is
  best of ``--repeat``: on a shared virtual machine, whose speed drifts by
  up to 1.6x for seconds at a time, minima compare like with like), in
  ``--rounds`` interleaved rounds (each times both codes in turn, and each
  side's best over all rounds is taken, so that neither is measured only in
  a slow or a fast spell), eigenvalues compared at the first and the last
  speed, and the time ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
SPEEDS = (0.0, 3000.0, 51)          # rad/s: first, last, count
N_MODES = 8
# the project's performance goals: elements -> (sweep time [s], ratio to ROSS, peak memory [MiB])
GOALS = {30: (0.1, 50.0, None), 300: (0.6, 1000.0, 300.0)}
IMPORT_GOAL = 0.3      # s, `import rotormodel`
ROSS_HINT = ("python3.13 -m venv venv-ross && venv-ross/bin/pip install ross-rotordynamics; "
             "then: python benchmarks/bench_core.py --ross-python venv-ross/bin/python")


# ---------------------------------------------------------------- the rotor

def rotor_spec(n_elements: int) -> dict:
    """The benchmark rotor as plain SI numbers, read by both codes.

    A 1 m steel shaft (60 mm diameter on the first half, 50 mm on the second)
    in ``n_elements`` equal elements, rigid discs at the nodes ``n/3`` and
    ``2n/3`` (mass and inertias of uniform annuli), bearings at both ends
    (5e7 / 7e7 N/m, 500 N s/m laterally; the first also axial, 1e8 N/m and
    200 N s/m).
    """
    L = 1.0 / n_elements
    shaft = [{"length": L, "inner_diameter": 0.0,
              "outer_diameter": 0.06 if i < n_elements // 2 else 0.05} for i in range(n_elements)]
    discs = []
    for node, (di, do, w) in ((n_elements // 3, (0.06, 0.35, 0.04)),
                              (2 * n_elements // 3, (0.05, 0.25, 0.05))):
        # the formulas of RigidDisc.from_geometry, written out so ROSS gets numbers
        m = 7810.0 * 3.141592653589793 / 4.0 * (do**2 - di**2) * w
        jp = m * (do**2 + di**2) / 8.0
        discs.append({"node": node, "mass": m, "polar_inertia": jp,
                      "transverse_inertia": jp / 2.0 + m * w**2 / 12.0})
    bearings = [{"node": 0, "kxx": 5e7, "kyy": 7e7, "kzz": 1e8, "cxx": 500.0, "cyy": 500.0, "czz": 200.0},
                {"node": n_elements, "kxx": 5e7, "kyy": 7e7, "kzz": 0.0, "cxx": 500.0, "cyy": 500.0,
                 "czz": 0.0}]
    return {"material": {"E": 211e9, "rho": 7810.0, "nu": 0.3},
            "shaft": shaft, "discs": discs, "bearings": bearings}


def build_rotor(spec: dict, *, fix_torsion: bool = True):
    """The rotormodel ``Rotor`` of ``spec``.

    ``fix_torsion``: the rotation ``rz`` of node 0 fixed (the benchmark rotor of
    the figures). ROSS cannot fix a DOF, so the rotor compared with ROSS is
    free in torsion in both codes (a rigid-body rotation at zero frequency).
    """
    import rotormodel as rm

    mat = spec["material"]
    steel = rm.Material(E=mat["E"], rho=mat["rho"], nu=mat["nu"])
    return rm.Rotor(
        shaft=[rm.ShaftElement(e["length"], e["outer_diameter"], steel, inner_diameter=e["inner_diameter"])
               for e in spec["shaft"]],
        discs=[rm.RigidDisc(node=d["node"], mass=d["mass"], polar_inertia=d["polar_inertia"],
                            transverse_inertia=d["transverse_inertia"]) for d in spec["discs"]],
        bearings=[rm.Bearing(b["node"], b["kxx"], b["kyy"], kzz=b["kzz"], cxx=b["cxx"], cyy=b["cyy"],
                             czz=b["czz"]) for b in spec["bearings"]],
        constraints=[rm.Constraint(0, ("rz",))] if fix_torsion else [],
    )


def bench_rotor(n_elements: int):
    """The benchmark rotor (torsion fixed at node 0) with ``n_elements`` shaft elements."""
    return build_rotor(rotor_spec(n_elements))


# ---------------------------------------------------------------- references

def dense_eigenvalues(model, speed: float):
    """All eigenvalues of ``M q'' + (C + w G) q' + (K + w K_c + w^2 (K_w - M_ni)) q = 0``.

    Dense, from the model's sparse matrices, through none of the project's
    solvers. With ``mu = 1 / s`` the problem is ``mu^2 K q + mu D q + M q = 0``
    and its companion matrix ``[[0, I], [-K^-1 M, -K^-1 D]]`` (LAPACK ``geev``,
    balanced) gives the low modes as its largest eigenvalues, to full relative
    accuracy. The QZ solve of the pencil ``[[0, I], [-K, -D]] - s [[I, 0], [0, M]]``
    does not: its backward error is relative to ``|K|``, and on this rotor it
    puts the lowest eigenvalues 1e-7 (relative) off, while their residual
    ``sigma_min(s^2 M + s D + K)`` is 1e4 times larger than that of the sweep's
    values (measured at 30 elements). ``K(w)`` must be non-singular (no
    rigid-body mode).
    """
    import numpy as np
    import scipy.linalg as la

    n = model.n_dofs
    K = model.K.toarray() + speed**2 * (model.K_w - model.M_ni).toarray()
    if model.K_c is not None:
        K = K + speed * model.K_c.toarray()
    D = model.C.toarray() + speed * model.G.toarray()
    X = la.solve(K, np.hstack([model.M.toarray(), D]), overwrite_a=True, check_finite=False)
    T = np.block([[np.zeros((n, n)), np.eye(n)], [-X[:, :n], -X[:, n:]]])
    mu = la.eigvals(T, overwrite_a=True, check_finite=False)
    return 1.0 / mu[np.abs(mu) > 0.0]


def accuracy(camp, model, speeds_to_check) -> list[dict]:
    """Largest relative distance of the sweep's eigenvalues to the dense ones, per speed.

    Each finite branch eigenvalue is matched to the nearest dense eigenvalue
    (relative to its modulus; absolute for a zero one). At the first speed the
    branches are the lowest modes, so the set must also be the dense lowest
    ``n_branches`` (by frequency, upper half-plane): ``lowest_found``.
    """
    import numpy as np

    out = []
    for w in speeds_to_check:
        k = int(np.argmin(np.abs(camp.speeds - w)))
        ref = dense_eigenvalues(model, float(camp.speeds[k]))
        ref = ref[np.isfinite(ref) & (ref.imag >= -1e-9 * np.abs(ref))]
        got = camp.eigenvalues[k]
        got = got[np.isfinite(got)]
        nearest = np.array([np.argmin(np.abs(ref - s)) for s in got])
        err = np.abs(got - ref[nearest]) / np.where(np.abs(ref[nearest]) > 0, np.abs(ref[nearest]), 1.0)
        row = {"speed": float(camp.speeds[k]), "max_rel_error": float(err.max()),
               "n_compared": int(got.size)}
        if k == 0:
            lowest = np.argsort(np.abs(ref.imag), kind="stable")[: camp.n_branches]
            row["lowest_found"] = bool(set(nearest.tolist()) == set(lowest.tolist()))
        out.append(row)
    return out


# ---------------------------------------------------------------- workers

def worker(job: dict) -> dict:
    """One process: time the sweep, read the peak memory, then check accuracy."""
    t0 = time.perf_counter()
    import numpy as np

    import rotormodel

    from threadpoolctl import threadpool_info

    t_import = time.perf_counter() - t0
    speeds = np.linspace(*SPEEDS)
    spec = rotor_spec(job["n_elements"])
    fix_torsion = job["variant"] == "bench"
    n_modes = N_MODES if fix_torsion else N_MODES + 1     # + the rigid-body torsion branch
    # a small sweep first: the solvers' own imports (scipy.sparse.linalg, ...)
    # happen on first use and are not part of the timed sweeps
    build_rotor(rotor_spec(6), fix_torsion=fix_torsion).assemble().campbell(speeds[:3], n_modes=4,
                                                                           progress=False)
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    t_asm, t_camp = [], []
    for _ in range(job["repeat"]):
        t0 = time.perf_counter()
        model = build_rotor(spec, fix_torsion=fix_torsion).assemble()
        t1 = time.perf_counter()
        camp = model.campbell(speeds, n_modes=n_modes, progress=False)
        t2 = time.perf_counter()
        t_asm.append(t1 - t0)
        t_camp.append(t2 - t1)
    rss_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    mac = camp.mac[1:]
    rigid = [b for b in range(camp.n_branches) if np.all(np.nan_to_num(camp.frequencies_hz[:, b]) == 0.0)]
    out = {"n_elements": job["n_elements"], "variant": job["variant"], "n_dofs": model.n_dofs,
           "n_modes": n_modes, "rigid_branches": len(rigid),
           "rotormodel_file": rotormodel.__file__,
           "blas_threads": sorted({lib["num_threads"] for lib in threadpool_info()
                                   if lib["user_api"] == "blas"}),
           "t_import_numpy_rotormodel": t_import, "t_assemble": min(t_asm),
           "t_campbell": min(t_camp), "t_campbell_all": t_camp,
           "rss_before_mib": rss_before, "rss_peak_mib": rss_peak,
           "mac_min": float(np.nanmin(mac)), "mac_median": float(np.nanmedian(mac)),
           "n_lost": int(np.isnan(camp.frequencies_hz).sum())}
    elastic = [b for b in range(camp.n_branches) if b not in rigid]
    out["eigenvalues"] = {repr(float(speeds[k])): {"re": camp.eigenvalues[k, elastic].real.tolist(),
                                                   "im": camp.eigenvalues[k, elastic].imag.tolist()}
                          for k in (0, speeds.size - 1)}
    if job["check_speeds"]:
        t0 = time.perf_counter()
        out["accuracy"] = accuracy(camp, model, job["check_speeds"])
        out["t_dense_per_speed"] = (time.perf_counter() - t0) / len(job["check_speeds"])
    return out


def thread_env(threads: str) -> dict:
    env = dict(os.environ)
    for v in THREAD_VARIABLES:
        env.pop(v, None)
        if threads == "one":
            env[v] = "1"
    return env


def run_worker(job: dict, threads: str) -> dict:
    r = subprocess.run([sys.executable, __file__, "--worker", json.dumps(job)], env=thread_env(threads),
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"worker {job} failed:\n{r.stderr}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def run_ross(python: str, n_elements: int, threads: str, n_timed: int | None, repeat: int = 1) -> dict:
    import numpy as np

    sys.path.insert(0, str(HERE))
    from _ross_campbell import MARKER

    speeds = np.linspace(*SPEEDS)
    job = {"rotor": rotor_spec(n_elements), "speeds": speeds.tolist(), "n_modes": N_MODES,
           "compare_speeds": [float(speeds[0]), float(speeds[-1])], "n_timed_speeds": n_timed,
           "repeat": repeat}
    r = subprocess.run([python, str(HERE / "_ross_campbell.py")], input=json.dumps(job),
                       env=thread_env(threads), capture_output=True, text=True)
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith(MARKER)]
    if r.returncode != 0 or not lines:
        raise RuntimeError(f"ROSS run failed:\n{r.stderr[-3000:]}")
    return json.loads(lines[-1][len(MARKER):])


def compare_with_ross(ours: dict, ross: dict) -> float:
    """Largest relative distance of our elastic eigenvalues to ROSS's, at both compared speeds."""
    import numpy as np

    worst = 0.0
    for w, e in ours["eigenvalues"].items():
        s = np.array(e["re"]) + 1j * np.array(e["im"])
        r = ross["eigenvalues"][w]
        ref = np.array(r["re"]) + 1j * np.array(r["im"])
        for x in s:
            worst = max(worst, float(np.min(np.abs(ref - x)) / abs(x)))
    return worst


# ---------------------------------------------------------------- import time

def import_times(repeat: int = 7) -> dict:
    """Best of ``repeat`` fresh interpreters: ``-X importtime`` and wall clock."""
    def importtime(code: str, module: str) -> float:
        err = subprocess.run([sys.executable, "-X", "importtime", "-c", code], capture_output=True,
                             text=True, check=True).stderr
        return int(next(ln for ln in reversed(err.splitlines())
                        if ln.strip().endswith(f"| {module}")).split("|")[1]) / 1e6

    def wall(code: str) -> float:
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True)
        return time.perf_counter() - t

    first_use = ("import rotormodel as rm, sys; sys.path.insert(0, %r); import bench_core; "
                 "bench_core.bench_rotor(30).assemble().modes(speed=0.0, n_modes=8)" % str(HERE))
    return {
        "importtime": min(importtime("import rotormodel", "rotormodel") for _ in range(repeat)),
        "wall_pass": min(wall("pass") for _ in range(repeat)),
        "wall_import": min(wall("import rotormodel") for _ in range(repeat)),
        "wall_numpy": min(wall("import numpy") for _ in range(repeat)),
        # every public name, i.e. every module the package used to import eagerly
        "wall_star": min(wall("from rotormodel import *") for _ in range(repeat)),
        "wall_first_modes": min(wall(first_use) for _ in range(3)),
    }


# ---------------------------------------------------------------- main

def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--elements", default="30,300", help="shaft element counts (default 30,300)")
    p.add_argument("--threads", default="one,default", help="thread settings: one, default or both")
    p.add_argument("--repeat", type=int, default=3, help="sweeps per process, best taken (default 3)")
    p.add_argument("--check-speeds", default="0,1500,3000",
                   help="speeds [rad/s] of the dense accuracy check ('' for none; done in the first "
                        "thread setting only)")
    p.add_argument("--ross-python", help="interpreter with ross-rotordynamics installed (default: "
                   "this one, if ross imports here)")
    p.add_argument("--ross-speeds", default="51,3",
                   help="speeds timed in ROSS per element count, the time scaled to 51 (default 51,3: "
                        "all at 30 elements, 3 at 300, where ROSS takes minutes)")
    p.add_argument("--ross-repeat", default="3,1",
                   help="ROSS sweeps per element count, best taken, each on a new rotor object "
                        "(default 3,1: 3 at 30 elements, 1 at 300)")
    p.add_argument("--rounds", default="3,1",
                   help="interleaved rounds of the ROSS comparison per element count: each round times "
                        "rotormodel's torsion-free sweep and ROSS's in turn (alternating which goes "
                        "first), and each side's best over all rounds is compared (default 3,1)")
    p.add_argument("--json", help="also write every figure to this file")
    p.add_argument("--worker", help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.worker:
        print(json.dumps(worker(json.loads(a.worker))))
        return

    elements = [int(x) for x in a.elements.split(",")]
    threads = [t.strip() for t in a.threads.split(",")]
    for t in threads:
        if t not in ("one", "default"):
            raise ValueError(f"--threads: {t!r} is not 'one' or 'default'")
    checks = [float(x) for x in a.check_speeds.split(",")] if a.check_speeds.strip() else []
    ross_speeds = [int(x) for x in a.ross_speeds.split(",")]
    ross_speeds += [ross_speeds[-1]] * (len(elements) - len(ross_speeds))
    ross_repeat = [int(x) for x in a.ross_repeat.split(",")]
    ross_repeat += [ross_repeat[-1]] * (len(elements) - len(ross_repeat))
    rounds = [max(1, int(x)) for x in a.rounds.split(",")]
    rounds += [rounds[-1]] * (len(elements) - len(rounds))
    report: dict = {"python": sys.version.split()[0], "cpus": os.cpu_count(),
                    "load_average": os.getloadavg()}
    print(f"python {report['python']}, {report['cpus']} CPUs, load average "
          f"{' '.join(f'{x:.2f}' for x in report['load_average'])}")

    imp = import_times()
    report["import"] = imp
    print(f"import rotormodel: {imp['importtime']:.4f} s (-X importtime, best of 7); fresh "
          f"interpreter {imp['wall_import']:.3f} s wall (bare 'pass' {imp['wall_pass']:.3f} s, "
          f"'import numpy' {imp['wall_numpy']:.3f} s, 'from rotormodel import *' {imp['wall_star']:.3f} s); "
          f"import + assemble + first modes at 30 elements {imp['wall_first_modes']:.3f} s wall")

    ross_ok = False
    if a.ross_python is None:
        import importlib.util

        if importlib.util.find_spec("ross") is not None:     # ROSS in this interpreter
            a.ross_python = sys.executable
    if a.ross_python:
        probe = subprocess.run([a.ross_python, "-c", "import ross; print(ross.__version__)"],
                               capture_output=True, text=True)
        ross_ok = probe.returncode == 0
        print(f"ROSS: {probe.stdout.strip().splitlines()[-1] if ross_ok else 'not importable'} "
              f"({a.ross_python})")
    if not ross_ok:
        print(f"ROSS not run (not importable here, and no --ross-python); to compare: {ROSS_HINT}")

    n_speeds = SPEEDS[2]
    report["runs"] = []
    for t_i, t in enumerate(threads):
        for n_el, n_ross, n_rep, n_rounds in zip(elements, ross_speeds, ross_repeat, rounds):
            job = {"n_elements": n_el, "variant": "bench", "repeat": a.repeat,
                   "check_speeds": checks if t_i == 0 else []}
            r = run_worker(job, t)
            row = {"threads": t, "rotormodel": r}
            acc = ""
            if "accuracy" in r:
                worst = max(x["max_rel_error"] for x in r["accuracy"])
                low = all(x.get("lowest_found", True) for x in r["accuracy"])
                acc = (f"; eigenvalues vs dense at {len(r['accuracy'])} speeds: max rel. error "
                       f"{worst:.1e}{'' if low else ' (NOT the lowest modes at speed 0)'}")
            print(f"[threads {t:7s} BLAS {r['blas_threads']}] {n_el:4d} elements ({r['n_dofs']} DOFs): "
                  f"campbell {n_speeds} speeds x {r['n_modes']} modes {r['t_campbell']:.3f} s "
                  f"(best of {a.repeat}: {', '.join(f'{x:.3f}' for x in r['t_campbell_all'])}), "
                  f"assemble {r['t_assemble']:.3f} s, peak RSS {r['rss_peak_mib']:.0f} MiB "
                  f"({r['rss_before_mib']:.0f} before); MAC min {r['mac_min']:.3f} "
                  f"median {r['mac_median']:.4f}, lost {r['n_lost']}{acc}")
            if ross_ok:
                # the machine's speed drifts for seconds at a time: both sides are
                # timed in turn, round after round, and each side's best is taken
                ours_all, ross_all = [], []
                for rnd in range(n_rounds):
                    for side in (("ours", "ross") if rnd % 2 == 0 else ("ross", "ours")):
                        if side == "ours":
                            ours_all.append(run_worker({"n_elements": n_el, "variant": "ross",
                                                        "repeat": a.repeat, "check_speeds": []}, t))
                        else:
                            ross_all.append(run_ross(a.ross_python, n_el, t,
                                                     None if n_ross >= n_speeds else n_ross, n_rep))
                ours = min(ours_all, key=lambda x: x["t_campbell"])
                ross = min(ross_all, key=lambda x: x["t_campbell"])
                ours = dict(ours, t_campbell_all=[x for o in ours_all for x in o["t_campbell_all"]])
                ross = dict(ross, t_campbell_all=[x for r_ in ross_all for x in r_["t_campbell_all"]])
                agree = compare_with_ross(ours, ross)
                ratio = ross["t_campbell"] / ours["t_campbell"]
                row.update(rotormodel_free_torsion=ours, ross=ross, ross_agreement=agree, ratio=ratio)
                timed = ("" if ross["n_timed_speeds"] == n_speeds else
                         f", {ross['n_timed_speeds']} speeds timed and scaled to {n_speeds}")
                print(f"    vs ROSS {ross['ross_version']} (torsion free in both; {ross['n_dofs']} DOFs; "
                      f"{n_rounds} interleaved round{'s' if n_rounds > 1 else ''}): "
                      f"ROSS run_campbell {ross['t_campbell']:.2f} s{timed} (best of {len(ross['t_campbell_all'])}: "
                      f"{', '.join(f'{x:.2f}' for x in ross['t_campbell_all'])}; after its one-off numba "
                      f"compilation, {ross['t_first_modal']:.1f} s in the first run_modal), rotormodel "
                      f"{ours['t_campbell']:.3f} s (best of {len(ours['t_campbell_all'])}: "
                      f"{', '.join(f'{x:.3f}' for x in ours['t_campbell_all'])}; {ours['n_modes']} branches, "
                      f"{ours['rigid_branches']} rigid) -> {ratio:.0f}x; eigenvalues at {SPEEDS[0]:g} and {SPEEDS[1]:g} rad/s "
                      f"agree to {agree:.1e} relative")
            report["runs"].append(row)
    print(f"goals: import {imp['importtime']:.4f} s <= {IMPORT_GOAL} s "
          f"{'met' if imp['importtime'] <= IMPORT_GOAL else 'NOT met'}")
    for row in report["runs"]:
        r = row["rotormodel"]
        goal = GOALS.get(r["n_elements"])
        if goal is None:
            continue
        t_goal, ratio_goal, mem_goal = goal
        parts = [f"time {r['t_campbell']:.3f} s <= {t_goal} s {'met' if r['t_campbell'] <= t_goal else 'NOT met'}"]
        if "ratio" in row:
            parts.append(f"ROSS ratio {row['ratio']:.0f}x >= {ratio_goal:.0f}x "
                         f"{'met' if row['ratio'] >= ratio_goal else 'NOT met'}")
        if mem_goal is not None:
            parts.append(f"peak {r['rss_peak_mib']:.0f} MiB < {mem_goal:.0f} MiB "
                         f"{'met' if r['rss_peak_mib'] < mem_goal else 'NOT met'}")
        print(f"goals, {r['n_elements']} elements, threads {row['threads']}: " + "; ".join(parts))
    if a.json:
        Path(a.json).write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
