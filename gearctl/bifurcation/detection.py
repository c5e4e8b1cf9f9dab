r"""Special points of a branch: test functions, bracketing between two points, location.

At every point the Floquet multipliers :math:`\mu_i` (eigenvalues of the monodromy :math:`M`)
and the unit tangent :math:`t` give three test functions (Kuznetsov 2004, *Elements of
Applied Bifurcation Theory*, 3rd ed., Sects. 10.2--10.3; Govaerts 2000, *Numerical Methods
for Bifurcations of Dynamical Equilibria*, Ch. 4, for the bialternate product):

* fold ``LP`` (multiplier +1): :math:`\psi_{LP} = t_\lambda`, the tangent's parameter
  component, which changes sign exactly where the branch turns back;
* period doubling ``PD`` (multiplier -1): :math:`\psi_{PD} = \det(M + I) = \prod_i(\mu_i + 1)`;
* Neimark--Sacker ``NS`` (complex pair on the unit circle):
  :math:`\psi_{NS} = \prod_{i<j}(\mu_i\mu_j - 1)` (the determinant of the bialternate product
  :math:`M \odot M - I`, a polynomial in :math:`M`), counted as NS only when the pair that
  reaches :math:`\mu_i\mu_j = 1` is complex.

A sign change between two points :math:`z_a, z_b` of one discretisation is located by
Brent's method (Brent 1973, *Algorithms for Minimization without Derivatives*, Ch. 4;
``scipy.optimize.brentq``) on the arclength :math:`s \in [0, s_b]`,
:math:`s_b = \langle t_a, z_b - z_a\rangle`, each trial a corrector solve on the hyperplane
:math:`\langle t_a, z - z_a\rangle = s`, until the parameter is known to ``locate_tol``
(:math:`|d\lambda/ds| \le 1`). A corrector failure ends the search: the point keeps the
bracket reached and is only bracketed. So does a jump: when the bracket has shrunk by
:data:`JUMP_SHRINK` and the test is still at least :data:`JUMP_SIZE` of its size at the ends
of the step on both sides, the test function changes sign by a jump, not through zero (a
discretisation whose equations are only piecewise smooth, such as harmonic balance's sampled
dead zone, turns at a corner), and halving further would only place the corner more finely.
"""

import logging

import numpy as np

from gearctl.bifurcation.branch import SpecialPoint

logger = logging.getLogger(__name__)


def _test_functions(mu, t):
    """The test functions LP, PD, NS at multipliers ``mu`` and tangent ``t``."""
    n = mu.size
    pairs = [mu[i] * mu[j] - 1 for i in range(n) for j in range(i + 1, n)]
    return {
        "LP": float(t[-1]),
        "PD": float(np.prod(mu + 1).real),
        "NS": float(np.prod(pairs).real) if pairs else 1.0,
    }


def _distance(a, b):
    """Largest distance from a multiplier of ``a`` to the nearest of ``b`` (and back), relative to
    max(1, |mu|): what a step may move the multipliers by."""
    d = np.abs(a[:, None] - b[None, :]) / np.maximum(
        1.0, np.maximum(np.abs(a)[:, None], np.abs(b)[None, :])
    )
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


def _critical(type_, M):
    """The eigenvector of the critical multiplier of ``M``, and whether the type is confirmed."""
    vals, vecs = np.linalg.eig(M)
    if type_ == "LP":
        k = int(np.argmin(np.abs(vals - 1)))
    elif type_ == "PD":
        k = int(np.argmin(np.abs(vals + 1)))
    else:
        k = int(np.argmin(np.abs(np.abs(vals) - 1) + (np.abs(vals.imag) < 1e-9)))
    v = vecs[:, k]
    v = (v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))]))).real if type_ == "NS" else v.real
    confirmed = type_ != "NS" or (abs(vals[k].imag) > 1e-9 and abs(abs(vals[k]) - 1) < 1e-4)
    return v / np.linalg.norm(v), confirmed


def _detect(prob, a, b, index):
    """The special points between the points ``a`` and ``b`` of one discretisation."""
    found = []
    for type_ in prob.opts.detect:
        if np.sign(a.tests[type_]) * np.sign(b.tests[type_]) < 0:
            point = _locate(prob, a, b, type_, index)
            if point is not None:
                found.append(point)
    return found


JUMP_SHRINK = 1e-6
"""A bracket this much smaller than the step, with the test still large at both ends, is a jump."""

JUMP_SIZE = 1e-2
"""What "large" means: this fraction of the smaller of the test's sizes at the step's ends."""


class _Bracketed(Exception):
    """A corrector failure during a location, or a jump: the point stays bracketed."""


def _jumps(seen, type_, width, size):
    """Whether the smallest sign-change bracket in ``seen`` is a jump of test ``type_``."""
    s = sorted(seen)
    f = [seen[v].tests[type_] for v in s]
    k = min(
        (i for i in range(len(s) - 1) if f[i] * f[i + 1] <= 0),
        key=lambda i: s[i + 1] - s[i],
    )
    return s[k + 1] - s[k] <= JUMP_SHRINK * width and min(abs(f[k]), abs(f[k + 1])) >= size


def _final_bracket(prob, a, b, type_):
    """Brent's method on the arclength from ``a`` to ``b``; the two points of its last bracket."""
    from scipy.optimize import brentq

    c = prob.weights(a.z.size) * a.t
    seen = {0.0: a, float(c @ (b.z - a.z)): b}
    width = max(seen)
    size = JUMP_SIZE * min(abs(a.tests[type_]), abs(b.tests[type_]))

    def test(s):
        if s not in seen:
            z, _, ok = prob.correct(a.z + s * a.t, c, c @ a.z + s, a.lu)
            if not ok:
                raise _Bracketed
            seen[s] = prob.evaluate(z, a.t)
            if _jumps(seen, type_, width, size):
                logger.debug(
                    "%s location: the test function jumps; the point stays bracketed", type_
                )
                raise _Bracketed
        return seen[s].tests[type_]

    try:
        brentq(
            test,
            0.0,
            width,
            xtol=prob.opts.locate_tol,
            rtol=4 * np.finfo(float).eps,
            maxiter=100,
        )
    except _Bracketed:
        logger.debug("%s location: the corrector failed, the point stays bracketed", type_)
    s = np.array(sorted(seen))
    f = np.sign([seen[v].tests[type_] for v in s])
    k = int(np.nonzero(f[:-1] * f[1:] <= 0)[0][0])  # the final bracket [s_k, s_k+1]
    return seen[s[k]], seen[s[k + 1]]


def _locate(prob, a, b, type_, index):
    """The zero of test ``type_`` between the points ``a`` and ``b`` of one discretisation.

    Returns a :class:`SpecialPoint`, or None when an NS candidate is no complex pair on the
    unit circle.
    """
    lo, hi = _final_bracket(prob, a, b, type_)
    best = min((lo, hi), key=lambda q: abs(q.tests[type_]))
    width = abs(hi.z[-1] - lo.z[-1])
    vec, confirmed = _critical(type_, best.M)
    if not confirmed:
        return None
    tt, X = best.orbit
    return SpecialPoint(
        type=type_,
        value=float(best.z[-1]),
        y_max=float(best.y.max()),
        y_min=float(best.y.min()),
        bracket=(float(a.z[-1]), float(b.z[-1])),
        precision=float(width),
        located=bool(width <= max(prob.opts.locate_tol, 1e-8)),
        index=index,
        multipliers=best.mu,
        eigenvector=vec,
        test=float(best.tests[type_]),
        state0=np.array(prob.disc.state0(best.z[:-1])),
        params=prob.model.parameter_dict(prob.params(best.z[-1])),
        multiple=prob.disc.multiple,
        dte=best.dte,
        t=np.asarray(tt),
        x=np.asarray(X),
    )
