"""Every study script runs in its quick mode (so none rots), writes its table, and one key
number per study is compared with the published value it reproduces (or, where the source
gives none, with the independent reference the study uses)."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

STUDIES = sorted(
    p
    for p in (Path(__file__).resolve().parents[2] / "studies").glob("*.py")
    if p.name != "common.py"
)


def _rows(md, first):
    """The cells of the markdown table rows whose first cell is ``first``."""
    out = []
    for line in md.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0] == first:
            out.append(cells)
    return out


def chaos_control(md):
    # Wang et al. 2017 Figs. 13-15: the nonlinear law gives P2 at gain 0.04 and P1 at 0.07
    nonlinear = {r[2]: (r[3], r[4]) for r in _rows(md, "nonlinear") if len(r) > 4}
    assert nonlinear["0.04"] == ("2", "2") and nonlinear["0.07"] == ("1", "1"), nonlinear


def continuation(md):
    # Wang et al. 2017 section 3.3: P2 -> P1 at Omega = 2.0; our upper PD point is within 5 %
    row = _rows(md, "PD")[0]
    pd = float(row[1])
    assert abs(pd - 2.0) / 2.0 < 0.05 and pd == pytest.approx(1.92194814, abs=1e-5), pd
    # location precision (Brent's bracket) and discretisation error (step refinement) are two columns:
    # the second is RK4's h^4 error at 128 steps (quick), far above the first, of observed order 4
    precision, discretisation, order = float(row[2]), float(row[3]), float(row[5])
    assert precision <= 1e-9 and 10 * precision < discretisation < 1e-5, row
    assert 3.5 < order < 4.5, row


def global_dynamics(md):
    # no published value: against the shooting continuation and the two-parameter curves. Every
    # stable period-1 orbit of the branch between the folds is a basin's attractor, with its DTE max
    counts = [r for r in _rows(md, "0.65") if len(r) > 4 and r[1] == "**count**"]
    assert counts, md[:2000]
    for r in counts:
        found, branch = int(r[2].split()[0]), int(r[4].split()[1])
        assert found == branch == 2, r
    m = re.search(r"worst difference \*\*([\d.e+-]+)\*\*", md)
    assert m and float(m.group(1)) < 1e-3, m
    # the noisy labelling without noise moves no cell
    clean = _rows(md, "x 0")[0]
    assert clean[4].endswith(": 0") and ": 0," in clean[4] and clean[5] == "0", clean
    # each map row that doubles its period does so at the PD curve, within a grid step
    near = [r for r in _rows(md, "0.02") + _rows(md, "0.1") if len(r) == 5 and r[2] == "P2"]
    assert near and all(float(r[4]) <= 1.0 for r in near), near


def harmonic_balance(md):
    # no published value: against shooting on the exact dead zone. HB reaches shooting's special
    # points to 1e-4 at a moderate H, its orbit error falls algebraically (the kink: H^-2 in v, H^-3
    # at best in x), and
    # the closed-form one-term balance (describing function) is gearctl's HB at H = 1
    m = re.search(r"every special point within 1e-4 of shooting: \*\*(\d+)\*\*", md)
    assert m and 2 <= int(m.group(1)) <= 64, m
    orbit = md.split("Measured algebraic order")[1].split("; special points")[0]
    orders = [float(v) for v in re.findall(r"at Omega [\d.]+: ([\d.]+)", orbit)]
    assert len(orders) >= 4 and all(1.5 < o < 4.0 for o in orders), orders
    m = re.search(r"differ by at\s+most ([\d.e+-]+) in the DTE maximum", md)
    assert m and float(m.group(1)) < 3e-3, m
    # ... to the AFT quadrature error of the kink, which falls like N^-2 with the grid
    alias = [r for r in _rows(md, "1.2") + _rows(md, "0.9") if len(r) == 5]
    assert len(alias) == 2, alias
    for row in alias:
        e8, e128 = float(row[2]), float(row[4])
        assert e128 < 1e-5 and e128 < e8 / 50, row
    # the one-term folds are off shooting's by more than the 1e-4 that H harmonics reach
    m = re.search(r"Folds of the one-term answer against shooting: closed form ([\d., ]+);", md)
    folds = [float(v) for v in m.group(1).split(",")]
    assert len(folds) == 2 and abs(folds[1] - 0.75000) > 1e-3, folds


def integrator_accuracy(md):
    # no published value: against cvodes at rtol 1e-13, event-split RK4 beats plain RK4
    rows = [r for r in _rows(md, "1.2") if len(r) == 4]
    assert rows and all(float(r[3]) < float(r[2]) for r in rows), rows
    assert float(rows[-1][3]) < 1e-6


def mesh_stiffness(md):
    # the paper gives the geometry only: the contact ratio against its hand value 1.7330
    row = _rows(md, "contact ratio eps_alpha")[0]
    assert row[1].startswith("1.7330") and float(row[2]) == float(row[3]) == 1.733, row


def periodic_orbits(md):
    # Wang et al. 2017 section 3.2: P1 -> P2 at eps = 1.885; ours by a period doubling nearby
    m = re.search(r"stable 1-([\d.]+); period-doubling ([\d.]+)", md)
    assert m and float(m.group(1)) < 1.885 and abs(float(m.group(2)) - 1.885) < 0.2, m


def samani2021_sweeps(md):
    # Samani et al. 2021 Table 2: case 2 (larger STE) has the larger RMS at each named speed
    rows = [r for r in _rows(md, "0.25") + _rows(md, "0.5") if len(r) == 10]
    assert rows and all(float(r[1]) > 0 and float(r[6]) > 0 for r in rows), rows


def wang2017_sweeps(md):
    # Wang et al. 2017 Fig. 4: chaos at zeta = 0.001, P1 at zeta = 0.25 (with the noise)
    assert _rows(md, "0.001")[0][3] == "chaotic" and _rows(md, "0.25")[0][3] == "P1"
    # section 3.2: the paper's P1 -> P2 (1.885) set beside the model's own PD point (continuation)
    row = [r for r in _rows(md, "P1 -> P2") if r[1] == "1.885"][0]
    assert "PD of the 1T orbit at 1.7468" in row[2], row
    # the exponent at eps = 2.51 with its uncertainty, and Fig. 9a's Omega = 0.2 reproduced as P1
    m = re.search(r"periods the four starts give\s+([\d.]+) \+- ([\d.]+)", md)
    assert m and abs(float(m.group(1)) - 0.060) < 0.005 and 0 < float(m.group(2)) < 0.003, m
    assert _rows(md, "0.2")[-1][2].startswith("P1"), _rows(md, "0.2")


def zajicek2017_linear(md):
    # Zajicek & Dupal 2017: the PGF borders are the Mathieu borders (characteristic values)
    rows = [r for r in _rows(md, "1.0") if len(r) == 7]
    assert rows and all(float(r[5]) < 1e-12 for r in rows), rows
    assert any(r[1] == "a_1" and r[3].startswith("1.07578468") for r in rows)


CHECKS = {
    f.__name__: f
    for f in (
        chaos_control,
        continuation,
        global_dynamics,
        harmonic_balance,
        integrator_accuracy,
        mesh_stiffness,
        periodic_orbits,
        samani2021_sweeps,
        wang2017_sweeps,
        zajicek2017_linear,
    )
}


def test_every_study_has_a_check():
    assert sorted(CHECKS) == sorted(p.stem for p in STUDIES)


@pytest.mark.parametrize("script", STUDIES, ids=[p.stem for p in STUDIES])
def test_study_quick(script, tmp_path):
    proc = subprocess.run(
        [sys.executable, str(script), "--quick", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    tables = list(tmp_path.glob("*.md"))
    assert tables, "a study must write its markdown table"
    CHECKS[script.stem]("\n".join(t.read_text() for t in tables))
