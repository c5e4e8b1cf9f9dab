r"""Where the columns of a round run: local threads, or tasks on a dask cluster.

A *column* is one swept value from one initial state: ``N`` transient excitation periods
without the tangent, then ``K`` kept periods carrying the tangent
:math:`\Phi = \partial x / \partial x_0` through the same event-split RK4 steps of the
compiled engine (:mod:`gearctl.engine`), re-orthonormalised at every period end
(:math:`M_k Q_{k-1} = Q_k R_k`, see :mod:`gearctl.sweeps.analysis`). The columns of a round
are the lanes of one engine call, split over threads by the engine itself
(:class:`LocalExecutor`); with a ``dask.distributed`` scheduler (:class:`DaskExecutor`) the
round is split into tasks that carry the engine's serialised CasADi Functions, compiled on
the worker and cached on its disk, so the numbers are identical to the local run.
"""

import numpy as np

from gearctl.errors import InputError, NumericalError


def run_columns(
    eng, steps: int, X0: np.ndarray, Pt: np.ndarray, Pk: np.ndarray, u: np.ndarray, workers: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Integrate columns through their transient and kept periods in one engine call each.

    Parameters
    ----------
    eng : gearctl.engine.Engine
        The model's compiled engine.
    steps : int
        RK4 steps per excitation period.
    X0 : ndarray, shape (n_states, C)
        Initial state of each column.
    Pt : ndarray, shape (n_params, C * N)
        Parameters of each transient period, ``N`` consecutive columns per column of ``X0``.
    Pk : ndarray, shape (n_params, C * K)
        Parameters of each kept period, ``K`` consecutive columns per column of ``X0``.
    u : ndarray, shape (n_inputs,)
        The inputs (held constant).
    workers : int
        Threads of the engine call.

    Returns
    -------
    X : ndarray, shape (n_states, C * K)
        The states at the kept periods' ends.
    Q : ndarray, shape (1, C * K)
        The quadratures of :math:`y^2` over each kept period.
    L : ndarray, shape (n_states, C)
        The sums of :math:`\ln|R_{ii}|` of the period-end re-orthonormalisations.
    """
    n, C = X0.shape
    n_p = Pt.shape[0]
    U = np.broadcast_to(np.asarray(u, float), (C, len(u)))

    def per_period(P):
        """(C, periods, n_p), or (C, n_p) when every period has the same parameters."""
        P = P.reshape(n_p, C, -1).transpose(1, 2, 0)
        return P[:, 0] if (P == P[:, :1]).all() else np.ascontiguousarray(P)

    N_t, K = Pt.shape[1] // C, Pk.shape[1] // C
    x = X0.T
    if N_t:
        x = eng.run(
            x, per_period(Pt), U, steps_per_period=steps, count=N_t * steps, workers=workers
        ).x
    run = eng.run(
        x,
        per_period(Pk),
        U,
        steps_per_period=steps,
        count=K * steps,
        k0=N_t * steps,
        tangent="x",
        lyapunov=True,
        every=steps,
        workers=workers,
    )
    return run.samples.transpose(2, 0, 1).reshape(n, C * K), run.quad.reshape(1, C * K), run.logs.T


def run_samples(
    eng, steps: int, X0: np.ndarray, p: np.ndarray, u: np.ndarray, periods: int, workers: int
) -> tuple[np.ndarray, np.ndarray]:
    """Integrate columns over ``periods`` excitation periods without a tangent, in one engine call.

    Parameters
    ----------
    eng : gearctl.engine.Engine
        The model's compiled engine.
    steps : int
        RK4 steps per excitation period.
    X0 : ndarray, shape (n_states, C)
        Initial state of each column (at a period start, :math:`t = 0 \bmod T`).
    p : ndarray, shape (n_params,)
        The parameters, the same for every column and period.
    u : ndarray, shape (n_inputs,)
        The inputs (held constant).
    periods : int
        Excitation periods integrated.
    workers : int
        Threads of the engine call.

    Returns
    -------
    X : ndarray, shape (C, periods, n_states)
        The stroboscopic samples :math:`x(kT)`, :math:`k = 1, \\dots,` ``periods`` (NaN after a
        failure).
    status : ndarray, shape (C,)
        The engine's status per column (0 ok, 1 blow-up, 2 too many events in one step).
    """
    C = X0.shape[1]
    P = np.broadcast_to(np.asarray(p, float), (C, len(p)))
    U = np.broadcast_to(np.asarray(u, float), (C, len(u)))
    run = eng.run(
        X0.T, P, U, steps_per_period=steps, count=periods * steps, every=steps, workers=workers
    )
    return run.samples, run.status


class LocalExecutor:
    """Runs rounds of columns in this process, the lanes of one engine call on threads.

    Parameters
    ----------
    model : Model
        The swept model (its engine is built or found in the cache).
    steps : int
        RK4 steps per excitation period.
    workers : int
        Threads.
    """

    def __init__(self, model, steps: int, workers: int):
        from gearctl.engine import engine

        self.engine, self.steps, self.workers = engine(model), steps, workers

    def batch(self) -> int:
        """Columns per round of a fresh-start sweep.

        Returns
        -------
        int
            Many lanes per engine call (the calls are cheap), few enough rounds for the
            progress report and the checkpoint.
        """
        return 64 * self.workers

    def run(
        self, X0: np.ndarray, Pt: np.ndarray, Pk: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Integrate one round of columns.

        Parameters
        ----------
        X0, Pt, Pk, u : ndarray
            As in :func:`run_columns`.

        Returns
        -------
        tuple of ndarray
            ``(X, Q, L)`` as in :func:`run_columns`.
        """
        return run_columns(self.engine, self.steps, X0, Pt, Pk, u, self.workers)

    def samples(
        self, X0: np.ndarray, p: np.ndarray, u: np.ndarray, periods: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Integrate columns over ``periods`` periods, no tangent (basins of attraction).

        Parameters
        ----------
        X0, p, u, periods
            As in :func:`run_samples`.

        Returns
        -------
        tuple of ndarray
            ``(X, status)`` as in :func:`run_samples`.
        """
        return run_samples(self.engine, self.steps, X0, p, u, periods, self.workers)

    def close(self) -> None:
        """Release what the executor holds (nothing locally)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


_WORKER_ENGINES = {}


def _worker_engine(data):
    """The engine on a dask worker, rebuilt from its serialised Functions once per process."""
    from gearctl.engine import Engine

    key = hash(tuple(data[0]))
    if key not in _WORKER_ENGINES:
        _WORKER_ENGINES[key] = Engine.deserialize(data)
    return _WORKER_ENGINES[key]


def _run_task(data, steps, X0, Pt, Pk, u, workers=1):
    """One batch of columns on a dask worker (:func:`run_columns`)."""
    return run_columns(_worker_engine(data), steps, X0, Pt, Pk, u, workers)


def _samples_task(data, steps, X0, p, u, periods):
    """:func:`run_samples` of one batch of columns on a dask worker."""
    return run_samples(_worker_engine(data), steps, X0, p, u, periods, 1)


def _lost(exc: BaseException) -> NumericalError:
    """The one-line error of a dask cluster lost mid-run."""
    what = (f"{type(exc).__name__}: {exc}".strip().splitlines() or [""])[0][:200]
    return NumericalError(
        f"scheduler: the dask cluster failed mid-run ({what}); the finished values are "
        "in the checkpoint, resume=True continues"
    )


class DaskExecutor(LocalExecutor):
    """Runs rounds of columns as tasks on a ``dask.distributed`` cluster.

    Parameters
    ----------
    model : Model
        The swept model.
    steps : int
        RK4 steps per excitation period.
    scheduler : str or distributed.Client
        The scheduler's address, or a client (then left open by :meth:`close`).

    Raises
    ------
    InputError
        When ``distributed`` is not installed or the scheduler cannot be reached.
    NumericalError
        From :meth:`run`, when the cluster is lost mid-run (the rounds finished before are
        in the checkpoint).
    """

    def __init__(self, model, steps: int, scheduler):
        try:
            from distributed import Client
        except ImportError:
            raise InputError("scheduler= needs dask.distributed: pip install distributed") from None
        if isinstance(scheduler, Client):
            self.client, self._own = scheduler, False
        else:
            try:
                self.client, self._own = Client(scheduler, timeout="10s"), True
            except (OSError, TimeoutError, ValueError) as exc:
                raise InputError(f"scheduler: cannot reach {scheduler!r}: {exc}") from None
        super().__init__(model, steps, max(1, sum(self.client.nthreads().values())))
        try:
            self.shipped = self.client.scatter(self.engine.serialize(), broadcast=True)  # once
        except Exception as exc:  # noqa: BLE001
            self.close()
            raise _lost(exc) from None

    def batch(self) -> int:
        """Columns per round of a fresh-start sweep.

        Returns
        -------
        int
            A few tasks per worker thread.
        """
        return 4 * self.workers

    def run(
        self, X0: np.ndarray, Pt: np.ndarray, Pk: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Integrate one round of columns, split into one task per worker thread.

        Parameters
        ----------
        X0, Pt, Pk, u : ndarray
            As in :func:`run_columns`.

        Returns
        -------
        tuple of ndarray
            ``(X, Q, L)`` as in :func:`run_columns`, the tasks' parts joined in order.
        """
        C = X0.shape[1]
        N, K = Pt.shape[1] // C, Pk.shape[1] // C
        parts = np.array_split(np.arange(C), min(C, self.workers))
        futures = [
            self.client.submit(
                _run_task,
                self.shipped,
                self.steps,
                X0[:, j],
                Pt[:, j[0] * N : (j[-1] + 1) * N],
                Pk[:, j[0] * K : (j[-1] + 1) * K],
                u,
                pure=False,
            )
            for j in parts
        ]
        outs = self._gather(futures)
        return tuple(np.hstack([o[i] for o in outs]) for i in range(3))

    def _gather(self, futures):
        """The tasks' results, a lost cluster as one :func:`_lost` error."""
        try:
            return self.client.gather(futures)
        except (InputError, NumericalError):
            raise
        except Exception as exc:  # noqa: BLE001 - the cluster's failures have many types
            raise _lost(exc) from None

    def samples(
        self, X0: np.ndarray, p: np.ndarray, u: np.ndarray, periods: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Integrate columns over ``periods`` periods as one task per worker thread.

        Parameters
        ----------
        X0, p, u, periods
            As in :func:`run_samples`.

        Returns
        -------
        tuple of ndarray
            ``(X, status)`` as in :func:`run_samples`, the tasks' parts joined in order.
        """
        parts = np.array_split(np.arange(X0.shape[1]), min(X0.shape[1], self.workers))
        futures = [
            self.client.submit(
                _samples_task, self.shipped, self.steps, X0[:, j], p, u, periods, pure=False
            )
            for j in parts
        ]
        outs = self._gather(futures)
        return np.concatenate([o[0] for o in outs]), np.concatenate([o[1] for o in outs])

    def close(self) -> None:
        """Close the client when this executor opened it."""
        if self._own:
            try:
                self.client.close()
            except Exception:  # noqa: BLE001 - a lost scheduler: nothing left to close
                pass


def make_executor(model, steps: int, workers: int, scheduler=None) -> LocalExecutor:
    """The executor of a sweep.

    Parameters
    ----------
    model : Model
        The swept model.
    steps : int
        RK4 steps per excitation period.
    workers : int
        Local threads (ignored with a scheduler: the cluster's threads count).
    scheduler : str or distributed.Client, optional
        Run on a dask cluster.

    Returns
    -------
    LocalExecutor
        A :class:`DaskExecutor` with ``scheduler``, else a :class:`LocalExecutor`.
    """
    if scheduler is not None:
        return DaskExecutor(model, steps, scheduler)
    return LocalExecutor(model, steps, workers)
