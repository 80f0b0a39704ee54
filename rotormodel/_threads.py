"""BLAS threading for the many small dense solves.

Multi-threaded OpenBLAS is several times slower than one thread on the small
dense eigen-problems of a projected model (measured: a Campbell sweep 3x
slower with two threads on a 2-core machine). The solvers limit BLAS to one
thread while they run, and only then.
"""

from __future__ import annotations

from contextlib import contextmanager


@contextmanager
def single_threaded_blas():
    """Limit every loaded BLAS to one thread inside the block."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


def one_blas_thread(func):
    """Decorator: run ``func`` with every loaded BLAS limited to one thread."""
    import functools

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with single_threaded_blas():
            return func(*args, **kwargs)

    return wrapper
