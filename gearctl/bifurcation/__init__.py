r"""Continuation of periodic orbits in a parameter, with bifurcation detection, branch
switching at period doublings and two-parameter curves of folds and period doublings.

A periodic orbit of period :math:`nT` is a zero of the discretised boundary-value problem
:math:`r(w, \lambda) = 0` of :mod:`gearctl.orbits`; its solutions in :math:`(w, \lambda)`
are followed by pseudo-arclength continuation (Keller 1977; Allgower & Georg 1990), their
folds, period doublings and Neimark--Sacker points detected by test functions of the
Floquet multipliers and located by Brent's method (Kuznetsov 2004, Ch. 10), and the
period-doubling cascade followed by branch switching (Doedel, Keller & Kernévez 1991) to
Feigenbaum's ratios (Feigenbaum 1978).

Where each part lives:

* :mod:`~gearctl.bifurcation.options` -- :class:`ContinuationOptions` (step control);
* :mod:`~gearctl.bifurcation.branch` -- the results :class:`Branch`, :class:`BranchPoint`,
  :class:`SpecialPoint`, :data:`END_REASONS`, and the branch file
  (:func:`save_branch`, :func:`load_branch`);
* :mod:`~gearctl.bifurcation.problem` -- the bordered corrector problem and the evaluation
  of a point (tangent, multipliers, test functions), the refit of a collocation mesh;
* :mod:`~gearctl.bifurcation.palc` -- the predictor-corrector stepping and
  :func:`continuation`;
* :mod:`~gearctl.bifurcation.detection` -- test functions, bracketing, location;
* :mod:`~gearctl.bifurcation.switching` -- switching at PD points, :func:`cascade`,
  :class:`Cascade`, :func:`feigenbaum_ratios`;
* :mod:`~gearctl.bifurcation.curves` -- :func:`two_parameter`, :class:`Curves`,
  :class:`Curve`;
* :mod:`~gearctl.bifurcation.harmonic` -- :func:`harmonic_response`, the frequency response
  by harmonic balance with its accuracy and Hill stability per point, :class:`HarmonicBranch`.
"""

from gearctl.bifurcation.branch import (
    END_REASONS,
    FAILURES,
    Branch,
    BranchPoint,
    KeptOrbit,
    Restart,
    SpecialPoint,
    load_branch,
    save_branch,
)
from gearctl.bifurcation.curves import Curve, Curves, two_parameter
from gearctl.bifurcation.diagram import BifurcationStudy, study
from gearctl.bifurcation.harmonic import HarmonicBranch, harmonic_response
from gearctl.bifurcation.options import TYPES, ContinuationOptions
from gearctl.bifurcation.palc import continuation
from gearctl.bifurcation.switching import Cascade, cascade, feigenbaum_ratios

__all__ = [
    "BifurcationStudy",
    "study",
    "END_REASONS",
    "FAILURES",
    "HarmonicBranch",
    "TYPES",
    "Branch",
    "BranchPoint",
    "Cascade",
    "ContinuationOptions",
    "Curve",
    "Curves",
    "KeptOrbit",
    "Restart",
    "SpecialPoint",
    "cascade",
    "continuation",
    "feigenbaum_ratios",
    "harmonic_response",
    "load_branch",
    "save_branch",
    "two_parameter",
]
