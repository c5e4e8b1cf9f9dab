"""Tooth pairs in contact and contact-line length of a helical pair, from the total contact ratio
eps_gamma = eps_alpha + eps_beta (ISO 6336-1:2019), against hand computations."""

import math

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from gearctl import plots
from gearctl.gears import mesh_stiffness
from gearctl.gears.geometry import GearPair

# Wang et al. 2017's Table 1 pair (35/58 teeth, m = 3 mm, b = 20 mm), made helical (15 deg)
Z1, Z2, MN, B, BETA = 35, 58, 3.0, 20.0, math.radians(15.0)


def _hand_ratios():
    """eps_alpha (transverse quantities, no shift: a = (z1 + z2) m_t / 2) and eps_beta by hand."""
    alpha_t = math.atan(math.tan(math.radians(20)) / math.cos(BETA))
    mt = MN / math.cos(BETA)
    r1, r2 = Z1 * mt / 2, Z2 * mt / 2
    ra1, ra2 = r1 + MN, r2 + MN
    rb1, rb2 = r1 * math.cos(alpha_t), r2 * math.cos(alpha_t)
    a = r1 + r2
    eps_a = (math.sqrt(ra1**2 - rb1**2) + math.sqrt(ra2**2 - rb2**2) - a * math.sin(alpha_t)) / (
        math.pi * mt * math.cos(alpha_t)
    )
    eps_b = B * math.sin(BETA) / (math.pi * MN)
    return eps_a, eps_b


@pytest.fixture(scope="module")
def helical():
    return mesh_stiffness(GearPair(Z1, Z2, MN, B, helix_angle=15.0), "iso6336", harmonics=20)


def test_pairs_in_contact_from_the_total_contact_ratio(helical):
    eps_a, eps_b = _hand_ratios()
    eps_g = eps_a + eps_b  # 2.198: 2 or 3 pairs (the transverse ratio alone, 1.65, says 1 or 2)
    assert helical.total_contact_ratio == pytest.approx(eps_g, rel=1e-12)
    assert helical.pair.total_contact_ratio == pytest.approx(eps_g, rel=1e-12)
    assert helical.pairs_in_contact == (math.floor(eps_g), math.ceil(eps_g)) == (2, 3)
    assert helical.contact_zones[0] == pytest.approx((0.0, eps_g - 2), rel=1e-12)


def test_pairs_in_contact_by_counting_the_teeth(helical):
    # pair n touches the face from tau = n (first slice in) to n + eps_gamma (last slice out)
    eps_g = helical.total_contact_ratio
    tau = np.linspace(0, 1, 1001)[:-1] + 0.0005
    count = sum(((tau - n) >= 0) & ((tau - n) < eps_g) for n in range(-4, 2))
    lo, hi = helical.pairs_in_contact
    assert set(count) == {lo, hi}
    (a, b) = helical.contact_zones[0]
    np.testing.assert_array_equal(count == hi, (tau >= a) & (tau < b))


def test_contact_line_length(helical):
    eps_a, eps_b = _hand_ratios()
    beta_b = math.asin(math.sin(BETA) * math.cos(math.radians(20)))
    tau = np.linspace(0, 1, 20001)[:-1]
    L = helical.contact_line_length(tau)
    # ISO 6336-1's mean contact-line length b eps_alpha / cos beta_b
    assert L.mean() == pytest.approx(B * eps_a / math.cos(beta_b), rel=1e-4)
    # by slices: 4000 transverse slices across the face, each of length b / (4000 cos beta_b)
    u = (np.arange(4000) + 0.5) / 4000 * eps_b
    t = np.array([0.1, 0.37, 0.6, 0.93])
    s = t[:, None] - u[None, :]
    inside = sum(((s - n) >= 0) & ((s - n) < eps_a) for n in range(-4, 2))
    expect = inside.sum(axis=1) * B / (4000 * math.cos(beta_b))
    np.testing.assert_allclose(helical.contact_line_length(t), expect, rtol=2e-3)
    spur = mesh_stiffness(GearPair(Z1, Z2, MN, B), "iso6336")
    np.testing.assert_allclose(spur.contact_line_length([0.1, 0.9]), [2 * B, B])


def test_the_plot_shades_what_the_total_contact_ratio_says(helical):
    fig = plots.mesh_stiffness_plot(helical)
    FigureCanvasAgg(fig).draw()
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels[0].startswith("3 pairs in contact (2 elsewhere")
    assert "eps_gamma" in labels[0] and "eps_gamma = 2.1977" in fig.axes[0].get_title()
    assert "contact-line length (right)" in labels


def test_the_command_prints_and_writes_the_total_contact_ratio(capsys):
    from gearctl.cli import main

    args = ["stiffness", "--z1", "35", "--z2", "58", "--module", "3", "--face-width", "20"]
    assert main(args + ["--helix-angle", "15"]) == 0
    eps_a, eps_b = _hand_ratios()
    assert (
        f"total eps_gamma = {eps_a + eps_b:.4f} (2 or 3 pairs in contact)"
        in capsys.readouterr().out
    )
    import json

    assert main(args + ["--helix-angle", "15", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["total_contact_ratio"] == pytest.approx(eps_a + eps_b, rel=1e-12)
    assert d["pairs_in_contact"] == [2, 3]
