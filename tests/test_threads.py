"""The BLAS thread limit of the solvers: one thread inside, the caller's setting after.

Reference: threadpoolctl's own report of the loaded libraries
(``threadpool_info``, a fresh scan each call), independent of the cached
controllers that ``single_threaded_blas`` keeps.
"""

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from rotormodel._threads import one_blas_thread, single_threaded_blas


def _blas_threads() -> list[int]:
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


def test_one_thread_inside_and_restored_after():
    import scipy.linalg  # noqa: F401  (both numpy's and scipy's OpenBLAS loaded)

    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_threads()
        assert before and all(n == 2 for n in before)
        with single_threaded_blas():
            assert all(n == 1 for n in _blas_threads())
            with single_threaded_blas():        # nested: nothing to change, still one
                assert all(n == 1 for n in _blas_threads())
            assert all(n == 1 for n in _blas_threads())
        assert _blas_threads() == before


def test_restored_after_an_exception():
    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_threads()
        try:
            with single_threaded_blas():
                raise RuntimeError("inside")
        except RuntimeError:
            pass
        assert _blas_threads() == before


def test_decorator_limits_the_call():
    @one_blas_thread
    def inside(x):
        return _blas_threads(), np.linalg.norm(x)

    with threadpool_limits(limits=2, user_api="blas"):
        counts, norm = inside(np.array([3.0, 4.0]))
        assert all(n == 1 for n in counts) and norm == 5.0
        assert all(n == 2 for n in _blas_threads())
