"""Running the robust study's samples (in this process or on dask) and the worst-case search.

Importable from :mod:`controllers.robust`.
"""

from __future__ import annotations

import numpy as np

from .robust_report import WorstCase


# ---------------------------------------------------------------------------
# running the samples


def _local_client(n_workers: int | None = None):
    """A local dask cluster: one single-threaded worker per core, one BLAS thread each.

    The workers keep glibc's own allocator settings: dask starts its workers with
    ``MALLOC_TRIM_THRESHOLD_=65536`` (to hand freed memory back to the system),
    and setting that variable at all also fixes glibc's mmap threshold at
    128 KiB, so that every matrix above it (a reduced model's, a closed
    loop's) is mapped and unmapped anew, page by page: measured on the
    pump, 25 times the page faults of a plain process and a sample 15-50 %
    slower. The study's memory is a few matrices per sample; nothing needs
    trimming. Dask's statistical profiler (a thread sampling every worker's
    stack each 10 ms) is off as well.
    """
    import os

    import dask
    from dask.distributed import Client, LocalCluster

    n = int(n_workers) if n_workers else (os.cpu_count() or 1)
    threads = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    # the variables set before the worker process starts (BLAS reads its thread
    # count when it loads), without the allocator's
    spawn = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ", {}).items()
             if k != "MALLOC_TRIM_THRESHOLD_"}
    with dask.config.set({"distributed.nanny.pre-spawn-environ": {**spawn, **threads},
                          "distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, env=threads)
    return Client(cluster)


def _run(evaluator, rows, client, chunk: int, progress: bool, scattered=None):
    """Least damping and its speed per row; the rows finished if interrupted.

    With a client, ``scattered`` is the evaluator already on the workers (sent once).
    """
    n = rows.shape[0]
    out = np.full((n, 2), np.nan)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n, desc="robust", unit="sample")
    complete = True
    try:
        if client is None:
            for i in range(0, n, chunk):
                out[i:i + chunk] = evaluator.samples(rows[i:i + chunk])
                if bar is not None:
                    bar.update(min(chunk, n - i))
        else:
            from dask.distributed import as_completed

            ev = scattered if scattered is not None else client.scatter(evaluator, broadcast=True,
                                                                        hash=False)
            futures = {}
            for i in range(0, n, chunk):
                fut = client.submit(_task, ev, rows[i:i + chunk], pure=False)
                futures[fut] = i
            try:
                for fut in as_completed(futures):
                    i = futures[fut]
                    res = fut.result()
                    out[i:i + res.shape[0]] = res
                    if bar is not None:
                        bar.update(res.shape[0])
            finally:
                # an interrupted run: what is still queued is dropped
                for fut in futures:
                    if not fut.done():
                        fut.cancel()
    except KeyboardInterrupt:
        complete = False
    finally:
        if bar is not None:
            bar.close()
    done = ~np.isnan(out[:, 0])
    return out, done, complete and bool(done.all())


def _task(evaluator, rows):
    return evaluator.samples(rows)


def _search(evaluator, start_values, start_speed, speeds, maxfev: int):
    """Bounded local search (Powell) over the unit parameter box and the speed."""
    from scipy.optimize import minimize

    ps = evaluator.model.parameters
    lo, hi = float(speeds[0]), float(speeds[-1])
    span = max(hi - lo, 1e-300)

    def x_of(z):
        return np.array([p.value(np.clip(zi, 0, 1)) for p, zi in zip(ps, z[:-1])]), \
            lo + np.clip(z[-1], 0, 1) * span

    def f(z):
        v, w = x_of(z)
        return evaluator.damping(v, w)

    z0 = np.concatenate([[float(p.unit(v)) for p, v in zip(ps, start_values)], [(start_speed - lo) / span]])
    z0 = np.clip(z0, 0.0, 1.0)
    res = minimize(f, z0, method="Powell", bounds=[(0.0, 1.0)] * z0.size,
                   options={"maxfev": int(maxfev), "xtol": 1e-4, "ftol": 1e-10})
    z = res.x if res.fun <= f(z0) else z0
    v, w = x_of(z)
    return float(min(res.fun, f(z0))), v, float(w)


def _search_task(evaluator, start_values, start_speed, speeds, maxfev):
    from rotormodel._threads import one_blas_thread

    return one_blas_thread(_search)(evaluator, start_values, start_speed, speeds, maxfev)


def _worst_case(ev, best, pm, check_model: bool, starts: int, curve_points: int = 41) -> WorstCase:
    d, values, w = best
    ws, dv = ev.over_speed(values)
    k = int(np.argmin(dv))
    if dv[k] < d:
        d, w = float(dv[k]), float(ws[k])
    # the curve of the report: the refined speeds, a plotting grid and the worst point
    red = ev.model.reduced(values)
    grid = np.linspace(ws[0], ws[-1], int(curve_points)) if curve_points > 1 else ws[:0]
    extra = np.setdiff1d(np.concatenate([grid, [w]]), ws)
    ws = np.concatenate([ws, extra])
    dv = np.concatenate([dv, [ev.point(values, x, red).damping for x in extra]])
    order = np.argsort(ws)
    ws, dv = ws[order], dv[order]
    full_d = err = None
    if check_model:
        full = pm.full(values)
        full_d = float(ev.point(values, w, reduced=full).damping)
        err = abs(full_d - d)
    return WorstCase(float(d), {p.name: float(v) for p, v in zip(pm.parameters, values)}, float(w),
                     ws, dv, full_d, err, starts)
