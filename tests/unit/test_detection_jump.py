"""The location's jump stop (gearctl.bifurcation.detection._jumps): a sign change through zero
keeps Brent going, a sign change by a jump that has been bracketed to JUMP_SHRINK of the step
stops it."""

from types import SimpleNamespace

import numpy as np

from gearctl.bifurcation.detection import JUMP_SHRINK, JUMP_SIZE, _jumps


def _seen(f, points):
    return {float(s): SimpleNamespace(tests={"LP": f(s)}) for s in points}


def _bisected(f, width=1.0, steps=40):
    """Bisect a sign change of f on [0, width]; the bracket history as _final_bracket sees it."""
    lo, hi = 0.0, width
    points = [lo, hi]
    size = JUMP_SIZE * min(abs(f(lo)), abs(f(hi)))
    verdicts = []
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        points.append(mid)
        verdicts.append(_jumps(_seen(f, points), "LP", width, size))
        lo, hi = (lo, mid) if f(lo) * f(mid) <= 0 else (mid, hi)
    return np.array(verdicts), hi - lo


def test_a_smooth_zero_is_never_a_jump():
    verdicts, _ = _bisected(lambda s: np.tanh(s - 0.3137))
    assert not verdicts.any()


def test_a_jump_is_found_once_bracketed_finely():
    verdicts, _ = _bisected(lambda s: -0.133 if s < 0.61803 else 0.036)
    first = int(np.argmax(verdicts))
    assert verdicts[first:].all()
    # bisection halves the bracket each step: the stop comes once 2^-(k+1) <= JUMP_SHRINK
    assert 0.5 ** (first + 1) <= JUMP_SHRINK < 0.5**first


def test_a_steep_but_continuous_zero_is_not_a_jump():
    # a zero crossing of slope 1e4 times the ends' size still goes through small values
    verdicts, _ = _bisected(lambda s: np.clip(1e4 * (s - 0.4), -1.0, 1.0))
    assert not verdicts.any()
