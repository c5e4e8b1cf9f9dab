"""Figures a person can read (issue 15, item 7): no offset notation, direction legends only
when they tell branches apart, special-point labels that do not overlap, clean log ticks and
the control signal named for what it is."""

import types

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.text import Text

from gearctl import plots
from gearctl.plots.style import place_labels, tidy
from gearctl.simulation import simulate
from gearctl.sweeps import sweep


def _offsets(fig):
    """The offset texts matplotlib would print over the axes of ``fig``."""
    fig.canvas.draw() if hasattr(fig.canvas, "draw") else None
    fig._get_renderer()
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    return [
        axis.get_major_formatter().get_offset()
        for a in fig.axes
        for axis in (a.xaxis, a.yaxis)
        if a.get_visible() and axis.get_scale() == "linear"
    ]


@pytest.fixture(scope="module")
def period1(wang):
    """A period-1 response: its Poincare samples agree to rounding (1e-16)."""
    return simulate(wang, {"Omega": 0.6}, transient=300, periods=12, steps_per_period=128)


def test_a_period_1_poincare_map_has_no_offset_and_a_sensible_range(period1):
    spread = np.ptp(period1.poincare, axis=1)
    assert spread.max() < 1e-9 * np.abs(period1.poincare).max()  # the case of the issue
    fig = plots.poincare_plot(period1)
    assert _offsets(fig) == ["", ""]
    ax = fig.axes[0]
    for lim, centre in (
        (ax.get_xlim(), period1.poincare[0, 0]),
        (ax.get_ylim(), period1.poincare[1, 0]),
    ):
        # 10 % of the centre (our widening) or matplotlib's own ~11 % for an exact constant
        assert 0.1 * abs(centre) * (1 - 1e-9) <= lim[1] - lim[0] <= 0.12 * abs(centre)
        assert lim[0] < centre < lim[1]


def test_every_plot_of_a_simulation_has_plain_ticks(period1):
    for f in (plots.time_series_plot, plots.phase_portrait_plot, plots.poincare_plot):
        assert set(_offsets(f(period1))) == {""}


def test_tidy_leaves_a_wide_axis_alone():
    fig = Figure()
    ax = fig.add_subplot()
    ax.plot([1000.0, 1000.5], [0.0, 1.0])  # 5e-4 relative: narrow, not tiny... widened
    ax2 = fig.add_subplot()
    ax2.plot([0.0, 1.0], [2.0, 3.0])
    before = ax2.get_xlim(), ax2.get_ylim()
    tidy(fig)
    assert (ax2.get_xlim(), ax2.get_ylim()) == before
    assert ax.get_xlim()[1] - ax.get_xlim()[0] == pytest.approx(100.025, rel=1e-3)


def _swept(wang, **kw):
    return sweep(wang, "Omega", np.linspace(1.0, 1.2, 3), transient=20, periods=4, workers=1, **kw)


def test_a_legend_only_when_branches_differ(wang):
    fresh = _swept(wang, start="fresh", direction="both")
    up = _swept(wang)
    both = _swept(wang, direction="both")
    for f in (plots.bifurcation_plot, plots.sweep_curve_plot):
        assert f(fresh).axes[0].get_legend() is None  # fresh: up and down are one branch
        assert f(up).axes[0].get_legend() is None
        texts = [t.get_text() for t in f(both).axes[0].get_legend().get_texts()]
        assert texts == ["forward (up)", "backward (down)"]


def _boxes(ax):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = ax.get_figure(root=True)
    FigureCanvasAgg(fig).draw()  # the drawn figure: every label at its final place
    renderer = fig.canvas.get_renderer()
    return [Text.get_window_extent(t, renderer) for t in ax.texts]


def _no_overlap(boxes):
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            assert not a.overlaps(b), (a, b)


def test_placed_labels_do_not_overlap():
    fig = Figure(figsize=(5, 4))
    ax = fig.add_subplot()
    pts = [(1.0, 1.0), (1.01, 1.0), (1.02, 1.005), (1.0, 0.995), (1.5, 2.0)]
    ax.plot(*zip(*pts), "o")
    ax.set_xlim(0.5, 2)
    ax.set_ylim(0, 3)
    place_labels(ax, pts, [f"PD {x:.5g}" for x, _ in pts])
    assert len(ax.texts) == 5
    _no_overlap(_boxes(ax))
    # the old fixed offset (4, 5) points: these labels overlapped
    fig2 = Figure(figsize=(5, 4))
    ax2 = fig2.add_subplot()
    ax2.set_xlim(0.5, 2)
    ax2.set_ylim(0, 3)
    for x, y in pts:
        ax2.annotate(f"PD {x:.5g}", (x, y), textcoords="offset points", xytext=(4, 5), fontsize=7)
    with pytest.raises(AssertionError):
        _no_overlap(_boxes(ax2))


def _point(kind, value, y):
    return types.SimpleNamespace(type=kind, value=value, dte=np.array([y]))


def _branch(multiple, specials, values):
    pts = [
        types.SimpleNamespace(
            value=v, stable=True, dte=np.array([np.sin(v)]), y_max=1.2, multipliers=[0.5, 0.1j]
        )
        for v in values
    ]
    return types.SimpleNamespace(
        points=pts, special_points=specials, multiple=multiple, param="Omega", model="m"
    )


def test_the_cascade_labels_do_not_overlap():
    # the PD points of wang2017's cascade (studies/results/continuation.md), close together
    pd = [1.9219, 1.8121, 1.7404, 1.6624, 1.5656, 1.483]
    branches = [
        _branch(2**j, [_point("PD", v, np.sin(v) + 0.003 * j) for v in pd[2 * j : 2 * j + 2]], pd)
        for j in range(3)
    ]
    fig = plots.branch_plot(branches)
    ax = fig.axes[0]
    assert len(ax.texts) == 6
    _no_overlap(_boxes(ax))


def test_multiplier_moduli_on_whole_decades():
    br = _branch(1, [_point("PD", 1.2, 0.0)], np.linspace(1, 2, 30))
    for q, v in zip(br.points, np.linspace(1, 2, 30)):
        q.multipliers = [np.exp(3 * v), 1e-4 * v]
    fig = plots.branch_multipliers_plot(br)
    a1 = fig.axes[0]
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    ticks = [t for t in a1.yaxis.get_majorticklocs() if a1.get_ylim()[0] <= t <= a1.get_ylim()[1]]
    assert 2 <= len(ticks) <= 6
    np.testing.assert_allclose(np.log10(ticks), np.round(np.log10(ticks)))  # decades only
    assert not any(t.get_text() for t in a1.yaxis.get_minorticklabels())
    assert a1.get_ylim() == pytest.approx((1e-4, 1e3))
