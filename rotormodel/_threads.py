"""BLAS threading for the many small dense solves.

Multi-threaded OpenBLAS is several times slower than one thread on the small
dense eigen-problems of a projected model (measured: a Campbell sweep 3x
slower with two threads on a 2-core machine). The solvers limit BLAS to one
thread while they run, and only then.
"""

from __future__ import annotations

from contextlib import contextmanager


_depth = 0


@contextmanager
def single_threaded_blas():
    """Limit every loaded BLAS to one thread inside the block.

    Re-entrant at no cost: inside an outer block (a Campbell sweep around its
    per-speed solves) nothing is done, since threadpoolctl's set-up (a scan of
    the loaded libraries, ~3 ms) would otherwise be paid on every call.
    """
    global _depth
    if _depth:
        _depth += 1
        try:
            yield
        finally:
            _depth -= 1
        return
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        _depth += 1
        try:
            yield
        finally:
            _depth -= 1


def one_blas_thread(func):
    """Decorator: run ``func`` with every loaded BLAS limited to one thread."""
    import functools

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with single_threaded_blas():
            return func(*args, **kwargs)

    return wrapper
