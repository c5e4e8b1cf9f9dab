"""Single-threaded BLAS for code that solves many small dense systems.

Harmonic balance's Newton systems (a few hundred rows) and the linear analysis's batches of
small matrices gain nothing from BLAS threads, which on a loaded machine make NumPy's ``eig``
and ``solve`` 10-35x slower (measured on 2 shared cores).
"""

import functools
from collections.abc import Callable
from functools import lru_cache


@lru_cache(maxsize=1)
def _controller():
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()  # found once: a fresh threadpool_limits scans the libraries


def single_threaded(func: Callable) -> Callable:
    """Run ``func`` with single-threaded BLAS.

    Parameters
    ----------
    func : callable
        The function to wrap.

    Returns
    -------
    callable
        ``func`` under a BLAS thread limit of 1.
    """

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with _controller().limit(limits=1, user_api="blas"):
            return func(*args, **kwargs)

    return wrapper
