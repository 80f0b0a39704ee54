"""BLAS threading for the many small dense solves.

Multi-threaded OpenBLAS is several times slower than one thread on the small
dense eigen-problems of a projected model (measured: a Campbell sweep 3x
slower with two threads on a 2-core machine). The solvers limit BLAS to one
thread while they run, and only then.

Finding the loaded BLAS libraries (threadpoolctl walks the process's shared
objects) costs about a millisecond, more than many of the solves it wraps, so
the list is found once and kept; it is looked for again only when modules
have been imported since (a new extension module may have brought another
BLAS). Entering the block then costs a few microseconds per library, and
nothing is set when every library already runs one thread (e.g. under
``OPENBLAS_NUM_THREADS=1``, or inside an enclosing block).
"""

from __future__ import annotations

import sys
from contextlib import contextmanager

_cache: dict = {"n_modules": -1, "libraries": ()}


def _blas_libraries() -> tuple:
    """threadpoolctl's controllers of the loaded BLAS libraries (kept between calls)."""
    if _cache["n_modules"] != len(sys.modules):
        # scipy.linalg loads scipy's own OpenBLAS (a second library beside
        # numpy's): load it before the scan so that both are found
        import scipy.linalg  # noqa: F401
        from threadpoolctl import ThreadpoolController

        libraries = tuple(ThreadpoolController().select(user_api="blas").lib_controllers)
        _cache.update(n_modules=len(sys.modules), libraries=libraries)
    return _cache["libraries"]


@contextmanager
def single_threaded_blas():
    """Limit every loaded BLAS to one thread inside the block."""
    saved = [(lib, n) for lib in _blas_libraries() if (n := lib.get_num_threads()) not in (1, None)]
    for lib, _ in saved:
        lib.set_num_threads(1)
    try:
        yield
    finally:
        for lib, n in saved:
            lib.set_num_threads(n)


def one_blas_thread(func):
    """Decorator: run ``func`` with every loaded BLAS limited to one thread."""
    import functools

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with single_threaded_blas():
            return func(*args, **kwargs)

    return wrapper
