r"""Brute-force parameter sweeps: bifurcation diagrams, frequency responses, Lyapunov exponents.

One entry function, :func:`sweep`. For every value of the swept parameter it integrates
``transient`` excitation periods, then keeps ``periods`` more and records, per kept period
:math:`k`, the stroboscopic sample :math:`x(kT)` (all states; its DTE is the bifurcation
diagram), the quadrature of :math:`y^2` (the RMS of the DTE) and the tangent of that period
(the Lyapunov exponents). Everything runs in the compiled engine (:mod:`gearctl.engine`): the
values of a round are the lanes of one call, split over threads, so no Python runs inside a
value.

Starts
    ``"carry"`` (default): forward (``up``) and backward (``down``) sweeps where the final
    state of one value is the initial state of the next (hysteresis and jumps, as in the
    frequency-response diagrams of Samani et al. 2021). ``"fresh"``: every value starts from
    the same initial state (the bifurcation diagrams of Wang et al. 2017); the values are
    independent, so the direction only orders them and ``both`` repeats the same points.
    Several initial states give several branches (coexisting attractors).

Where things live
    :mod:`~gearctl.sweeps.run`
        :func:`sweep`: plan, execute round by round, record.
    :mod:`~gearctl.sweeps.options`
        :class:`SweepOptions`, the validated settings that define the numbers.
    :mod:`~gearctl.sweeps.schedule`
        :class:`SweepPlan`: chains, sweep order, rounds, parameter columns.
    :mod:`~gearctl.sweeps.analysis`
        Period detection (:func:`detect_period`), Lyapunov exponents by the QR method of
        Benettin et al. (1980) and Wolf et al. (1985) (:func:`lyapunov_spectrum`) with their
        finite-time uncertainty (:func:`finite_time_lyapunov`), RMS, and
        :func:`classify_response`.
    :mod:`~gearctl.sweeps.noise`
        Truncated-Gaussian parameter perturbations per excitation period
        (:func:`perturbed_parameters`).
    :mod:`~gearctl.sweeps.executor`
        Local threads or a ``dask.distributed`` cluster (identical numbers).
    :mod:`~gearctl.sweeps.checkpoint`
        The JSON-lines checkpoint: every finished value appended at once, ``resume=True``
        finishes an interrupted run with the numbers of an uninterrupted one.
    :mod:`~gearctl.sweeps.points`
        The results, :class:`SweepPoint` and :class:`SweepResult`.

References
----------
Samani, F. S., Salajegheh, M., Molaie, M. (2021). Nonlinear vibration of the spiral bevel gear
under periodic torque considering multiple elastic deformation evaluations due to different
bearing supports. SN Applied Sciences.

Wang, J., Wang, H., Guo, L. (2017). Analysis of nonlinear dynamics and chaos control in gear
transmission system with stochastic perturbation. Mechanika.
"""

from gearctl.sweeps.analysis import (
    KINDS,
    FiniteTimeLyapunov,
    classify_response,
    detect_period,
    finite_time_lyapunov,
    lyapunov_spectrum,
    rms_from_quadrature,
)
from gearctl.sweeps.noise import perturbed_parameters
from gearctl.sweeps.options import DIRECTIONS, STARTS, SweepOptions
from gearctl.sweeps.phase_portraits import portraits
from gearctl.sweeps.points import SweepPoint, SweepResult
from gearctl.sweeps.run import sweep
from gearctl.sweeps.schedule import SweepPlan

__all__ = [
    "portraits",
    "DIRECTIONS",
    "KINDS",
    "STARTS",
    "FiniteTimeLyapunov",
    "SweepOptions",
    "SweepPlan",
    "SweepPoint",
    "SweepResult",
    "classify_response",
    "detect_period",
    "finite_time_lyapunov",
    "lyapunov_spectrum",
    "perturbed_parameters",
    "rms_from_quadrature",
    "sweep",
]
