"""Robust-stability throughput: the pump with its PID, N samples x 9 speeds, on 1 and 2 workers.

    python benchmarks/bench_robust.py [--samples 1000] [--workers 1,2]

Prints (not timed in CI): the parametric model's build time, the cost of a sample
in this process (wall and CPU time, speeds evaluated), the wall time of
the sampling on a dask LocalCluster of 1 and of 2 single-threaded worker
processes, the cost per sample, the scaling efficiency ``t_1 / (n t_n)``, and a
modelled time on 32 workers (``build + scatter + N t_sample / (32 e)`` with the
measured efficiency ``e`` of 2 workers). The sampling includes the adaptive speed
refinement; the worst-case search and the margins are left out (they do not
scale with N). The cluster is :func:`controllers.robust_search._local_client`'s
(as ``robust(client="local")``). Beside the wall time, the CPU time the workers
spent per sample (their process time, read before and after the run): on a shared
machine a worker that waits for a core shows a longer wall time, not a longer
CPU time, so the two tell the code's cost from the machine's load.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--serial", type=int, default=20,
                    help="samples timed in this process first (wall and CPU time per sample)")
    ap.add_argument("--samples-1", type=int, default=None,
                    help="samples of the 1-worker run (default: --samples); its rate is what the "
                         "efficiency and the 32-worker model use")
    args = ap.parse_args()

    from controllers.examples import PUMP_PID
    from controllers.robust import (PUMP_UNCERTAINTY, Evaluator, _controller_of, _design_plant,
                                    _nominal_values, _run, _sobol_rows)
    from controllers.robust_search import _local_client
    from rotormodel.cases import load_case, reduction_of
    from rotormodel.parametric import parametric

    case = load_case("turbomolecular-pump")
    speeds = np.linspace(0.0, 4000.0, 9)
    t0 = time.perf_counter()
    pm = parametric(case.rotor, PUMP_UNCERTAINTY, reduction=reduction_of(case), max_speed=4000.0)
    nominal = _nominal_values(pm)
    red = _design_plant(case.rotor, reduction_of(case), dict(PUMP_PID))
    law, delays = _controller_of(dict(PUMP_PID), red, case.rotor, PUMP_UNCERTAINTY, False)
    ev = Evaluator(pm, law, speeds, delays=delays, nominal=nominal)
    build = time.perf_counter() - t0
    rows = _sobol_rows(PUMP_UNCERTAINTY, args.samples, 0)
    print(f"pump, PID, {len(PUMP_UNCERTAINTY)} parameters, {pm.base.n_states}-state parametric plant "
          f"({pm.n_enrichment} enrichment vectors); build {build:.1f} s; os.cpu_count() = {os.cpu_count()}")
    print(f"load average at start: {', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    if args.serial:
        calls = [0]
        point = ev.point

        def counted(*a, **k):
            calls[0] += 1
            return point(*a, **k)

        ev.point = counted
        ev.sample(rows[0])                       # warm-up (imports, caches)
        calls[0] = 0
        t, c = time.perf_counter(), time.process_time()
        for r in rows[: args.serial]:
            ev.sample(r)
        wall, cpu = time.perf_counter() - t, time.process_time() - c
        ev.point = point
        print(f"in this process, {args.serial} samples: {wall / args.serial:.3f} s wall, "
              f"{cpu / args.serial:.3f} s CPU per sample; {calls[0] / args.serial:.1f} speeds "
              f"evaluated per sample (grid, refinement, converged minimum)")
    times, rates = {}, {}
    for n in (int(x) for x in args.workers.split(",")):
        m = args.samples_1 if (n == 1 and args.samples_1) else args.samples
        client = _local_client(n)
        try:
            t = time.perf_counter()
            evf = client.scatter(ev, broadcast=True, hash=False)
            scatter = time.perf_counter() - t
            cpu0 = client.run(time.process_time)
            t = time.perf_counter()
            out, done, _ = _run(ev, rows[:m], client, 8, False, evf)
            wall = time.perf_counter() - t
            cpu1 = client.run(time.process_time)
        finally:
            client.close()
            client.cluster.close()
        times[n] = wall
        rates[n] = m / wall
        cpu = sum(cpu1[w] - cpu0[w] for w in cpu1) / m
        unstable = int(np.count_nonzero(out[done, 0] < 0))
        print(f"{n} worker(s): {m} samples x {speeds.size} speeds in {wall:.1f} s "
              f"(scatter {scatter:.2f} s); {wall * n / m:.3f} s per sample per worker "
              f"(wall), {cpu:.3f} s CPU per sample in the workers; {unstable} unstable; "
              f"load average {os.getloadavg()[0]:.1f}")
    if 1 in rates:
        per = 1 / rates[1]
        for n in rates:
            if n > 1:
                e = rates[n] / (n * rates[1])
                t32 = build + args.samples * per / (32 * e)
                print(f"scaling efficiency on {n} workers: {e:.2f}; modelled 32 workers "
                      f"({args.samples} samples, that efficiency): {t32:.0f} s including the "
                      f"{build:.0f} s build; at efficiency 0.9: "
                      f"{build + args.samples * per / (32 * 0.9):.0f} s")
    print(f"load average at end: {', '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
