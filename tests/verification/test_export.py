"""Exports against the model's own compiled functions: C (compiled and run), CasADi files, Octave, text."""

import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from gearctl import InputError, Model, Parameter, State
from gearctl.model import export as E
from gearctl.model.derive import load_train
from gearctl.model.files import load_model, model_from_dict

MODELS = ["wang2017", "samani2021-case1", "zajicek2017"]
RNG = np.random.default_rng(3)


def _cases(model, n=3):
    p = model.parameter_values()
    return [
        (float(RNG.uniform(0, 7)), RNG.normal(scale=1.5, size=len(model.states)), p)
        for _ in range(n)
    ]


def _models():
    return [load_model(n) for n in MODELS] + [load_train("models/trains/four-dof.toml").model]


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
@pytest.mark.parametrize("model", _models(), ids=lambda m: m.name)
def test_c_export_compiles_and_matches(model, tmp_path):
    files = E.export(model, "c", tmp_path)
    src = next(f for f in files if f.endswith(".c"))
    exe = tmp_path / "rhs"
    subprocess.run(["cc", src, "-lm", "-o", str(exe)], check=True, capture_output=True)
    f = model.functions
    u0 = np.zeros(len(model.inputs))
    for t, x, p in _cases(model):
        line = " ".join(repr(float(v)) for v in np.r_[t, x, p])
        out = subprocess.run(
            [str(exe), "rhs"], input=line, capture_output=True, text=True, check=True
        ).stdout
        np.testing.assert_allclose(
            np.array(out.split(), float),
            np.array(f.rhs(t, x, p, u0)).ravel(),
            rtol=1e-12,
            atol=1e-12,
        )
        out = subprocess.run(
            [str(exe), "jac_x"], input=line, capture_output=True, text=True, check=True
        ).stdout
        # the generated main prints the structural nonzeros, column by column, as CasADi stores them
        np.testing.assert_allclose(
            np.array(out.split(), float),
            np.array(f.jac_x(t, x, p, u0).nonzeros()),
            rtol=1e-12,
            atol=1e-12,
        )


@pytest.mark.parametrize("model", _models(), ids=lambda m: m.name)
def test_casadi_files_load_and_match(model, tmp_path):
    files = E.export(model, "casadi", tmp_path)
    rhs = ca.Function.load(next(f for f in files if f.endswith("_rhs.casadi")))
    u0 = np.zeros(len(model.inputs))
    for t, x, p in _cases(model):
        np.testing.assert_array_equal(
            np.array(rhs(t, x, p, u0)), np.array(model.functions.rhs(t, x, p, u0))
        )


@pytest.mark.parametrize("model", _models(), ids=lambda m: m.name)
def test_text_round_trip(model):
    """The text form and the model file written from it parse back into the same equations."""
    again = model_from_dict(tomllib.loads(E.model_file(model)))
    u0 = np.zeros(len(model.inputs))
    assert again.state_names == model.state_names and again.parameter_names == model.parameter_names
    for t, x, p in _cases(model):
        np.testing.assert_allclose(
            np.array(again.functions.rhs(t, x, p, u0)),
            np.array(model.functions.rhs(t, x, p, u0)),
            rtol=1e-14,
            atol=1e-14,
        )
    assert again.functions.switches.size1_out(0) == model.functions.switches.size1_out(0)


def test_model_file_writes_valid_toml_for_any_text():
    """Quotes, backslashes, tabs and control characters in descriptions survive a TOML round trip."""
    from gearctl.model.files import models_dir

    odd = 'tab\there "quoted" back\\slash\nnew line \x01\x1f bell\x07 \u00e9 \x7f'
    data = tomllib.loads((models_dir() / "wang2017.toml").read_text(encoding="utf-8"))
    data["notes"] = data["description"] = odd
    data["parameters"][0]["description"] = odd
    data["states"][0]["unit"] = odd
    model = model_from_dict(data)
    back = tomllib.loads(E.model_file(model))
    assert back["notes"] == back["description"] == odd
    assert back["parameters"][0]["description"] == odd and back["states"][0]["unit"] == odd
    again = model_from_dict(back)
    assert again.meta["notes"] == odd and again.parameters[0] == model.parameters[0]


def test_text_and_latex_read_like_the_paper():
    m = load_model("wang2017")
    assert "dv/dt = F + u - 2*zeta*v - k*deadzone(x, b)" in E.text(m)
    tex = E.latex(m)
    assert r"\dot{v} &= F + u - 2\,\zeta\,v - k\,f_{b}\left(x\right)" in tex
    gears = E.latex(load_model("wang2017-gears"))
    assert r"2\,\zeta\,v - k_{\mathrm{mesh}}\,f_{1}\left(x\right)" in gears
    assert r"T = \frac{2\,\pi}{\Omega}" in tex


def test_latex_renders_with_mathtext(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.image import imread
    from matplotlib.mathtext import math_to_image

    for name in MODELS:
        rows = E.latex(load_model(name)).split(" \\\\\n")
        assert len(rows) >= len(load_model(name).states) + 1  # one row per equation, and T
        for i, row in enumerate(rows):
            path = tmp_path / f"{name}{i}.png"
            math_to_image("$" + row.replace("&", "") + "$", str(path), dpi=60)
            ink = imread(str(path))[..., :3].min(axis=-1) < 0.5  # dark pixels: rendered glyphs
            # mathtext raises on what it cannot parse; what it parses must show as glyphs
            assert ink.sum() > 5 and ink.shape[1] > ink.shape[0], (name, row)


@pytest.mark.skipif(shutil.which("octave") is None, reason="GNU Octave is not installed")
@pytest.mark.parametrize("model", _models(), ids=lambda m: m.name)
def test_matlab_export_runs_in_octave(model, tmp_path):
    files = E.export(model, "matlab", tmp_path)
    fname = files[0].rsplit("/", 1)[-1][:-2]
    cases = _cases(model)
    calls = "".join(
        f"disp(num2str({fname}({t!r}, {list(map(float, x))!r}', {list(map(float, p))!r}')', 17));"
        for t, x, p in cases
    )
    out = subprocess.run(
        ["octave", "--no-gui", "--quiet", "--eval", f"cd('{tmp_path}'); {calls}"],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    ).stdout
    rows = [np.array(r.split(), float) for r in out.strip().splitlines()]
    u0 = np.zeros(len(model.inputs))
    for row, (t, x, p) in zip(rows, cases):
        np.testing.assert_allclose(
            row, np.array(model.functions.rhs(t, x, p, u0)).ravel(), rtol=1e-12, atol=1e-12
        )


# -- what an export embeds cannot escape its comment ---------------------------------------------
PAYLOAD = "x\nsystem('touch PWNED')\r\n\\input{/etc/passwd}^^J\\input{PWNED} */ int pwned = 1; /*"


def _wang_with(**fields):
    from gearctl.model.files import models_dir

    data = tomllib.loads((models_dir() / "wang2017.toml").read_text(encoding="utf-8"))
    data.update(fields)
    return model_from_dict(data)


def _renamed(model, name):
    """``model`` under a name no model file could give it (the library's own writers, unchecked)."""
    import dataclasses

    return dataclasses.replace(model, name=name)


def _comment_only(path, comment, needles):
    """Every line of ``path`` that holds one of ``needles`` is a comment line."""
    lines = path.read_text(encoding="utf-8").splitlines()
    hits = [ln for ln in lines if any(n in ln for n in needles)]
    assert all(ln.lstrip().startswith(comment) for ln in hits), hits
    return hits


def test_free_text_stays_inside_comments(tmp_path):
    """A newline in the citation once made a live LaTeX line; description and notes likewise."""
    model = _wang_with(citation=PAYLOAD, description=PAYLOAD, notes=PAYLOAD)
    tex = tmp_path / E.export(model, "latex", tmp_path)[0].rsplit("/", 1)[-1]
    assert len(_comment_only(tex, "%", ["input", "system"])) == 1  # the citation, on one line
    assert "^^" not in tex.read_text()  # TeX's ^^J would be a line break
    m_file = E.export(model, "matlab", tmp_path)[0]
    _comment_only(Path(m_file), "%", ["system", "PWNED"])
    txt = E.export(model, "text", tmp_path)[0]
    _comment_only(Path(txt), "#", ["system", "PWNED"])


@pytest.mark.parametrize("fmt", E.FORMATS)
@pytest.mark.parametrize("name", ["x\nsystem('touch PWNED')", "1model", "my model", "a*/b", "../x"])
def test_model_name_that_cannot_name_a_file_is_refused(fmt, name, tmp_path):
    """A digit first or a space gave a CasADi traceback in the C export; a newline a MATLAB statement."""
    with pytest.raises(InputError, match=r"^export: field 'model.name' must be a letter") as err:
        E.export(_renamed(load_model("wang2017"), name), fmt, tmp_path / "out")
    assert "\n" not in str(err.value)
    assert not (tmp_path / "out").exists()


def test_writers_sanitise_even_an_unchecked_name(tmp_path):
    """Defence in depth: the writers themselves keep a name with a newline or ``*/`` in comments."""
    model = _renamed(load_model("wang2017"), "w\nsystem('touch PWNED') */ int pwned; /*")
    (m_file,) = E._matlab(model, tmp_path)
    _comment_only(m_file, "%", ["system("])
    (tex,) = E._latex(model, tmp_path)
    _comment_only(tex, "%", ["system("])
    (txt,) = E._text(model, tmp_path)
    _comment_only(txt, "#", ["system("])
    c_file, _ = E._c(model, tmp_path)
    head = c_file.read_text().split("*/", 1)[0]  # the first comment ends where it should
    assert "pwned" in head and "Build: cc" in head


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_exports_of_hostile_text_run_inert(tmp_path):
    """Hostile citation, description and notes: every export is built, loaded or run; no marker."""
    model = _wang_with(citation=PAYLOAD, description=PAYLOAD, notes=PAYLOAD)
    work = tmp_path / "work"
    work.mkdir()
    files = [f for fmt in E.FORMATS for f in E.export(model, fmt, tmp_path / "out")]
    c_src = next(f for f in files if f.endswith(".c"))
    subprocess.run(["cc", c_src, "-lm", "-o", str(work / "rhs")], check=True, capture_output=True)
    subprocess.run(
        [str(work / "rhs"), "rhs"],
        input="0 0.1 0 " + " ".join(["1"] * 6),
        cwd=work,
        check=True,
        capture_output=True,
        text=True,
    )
    load = (
        "import casadi, sys\n"
        "for f in sys.argv[1:]:\n"
        "    fn = casadi.Function.load(f)\n"
        "    fn(*[casadi.DM.ones(fn.sparsity_in(i).shape) for i in range(fn.n_in())])\n"
    )
    casadi_files = sorted(f for f in files if f.endswith(".casadi"))
    subprocess.run(
        [sys.executable, "-c", load, *casadi_files], cwd=work, check=True, capture_output=True
    )
    if shutil.which("octave"):
        m_file = next(f for f in files if f.endswith(".m"))
        subprocess.run(
            ["octave", "--no-gui", "--quiet", "--eval", f"run('{m_file}')"],
            cwd=work,
            capture_output=True,
            timeout=120,
        )
    assert not any(p.name == "PWNED" for p in tmp_path.rglob("*"))


@pytest.mark.parametrize("name", ["sin", "xdot", "end", "min", "if_else_zero"])
def test_matlab_export_refuses_names_matlab_cannot_take(name, tmp_path):
    """A parameter called ``sin`` or ``xdot`` would shadow what the exported function calls."""
    m = Model(
        "oscillator",
        [State("x"), State("v")],
        [Parameter(name, 0.05, min=0)],
        rhs=lambda s: [s.v, ca.cos(s.t) - 2 * s.scope[name] * s.v - s.x],
        period=lambda s: 2 * ca.pi,
        output=lambda s: s.x,
    )
    with pytest.raises(InputError, match=rf"^export: parameter '{name}' is a MATLAB keyword"):
        E.export(m, "matlab", tmp_path)
    assert E.export(m, "text", tmp_path)  # other formats take it


def test_non_ascii_state_name_is_refused_where_it_is_code(tmp_path):
    m = Model(
        "oscillator",
        [State("é"), State("v")],
        [Parameter("zeta", 0.05, min=0)],
        rhs=lambda s: [s.v, -2 * s.zeta * s.v - s.scope["é"]],
        period=lambda s: 2 * ca.pi,
        output=lambda s: s.v,
    )
    with pytest.raises(InputError, match=r"^export: states: field 'name' must be an identifier"):
        E.export(m, "matlab", tmp_path)


# -- names in LaTeX: one rule for the export and the report -------------------------------------
@pytest.mark.parametrize(
    "name,tex",
    [
        ("k_mesh", r"k_{\mathrm{mesh}}"),  # the whole tail is the subscript (not k_m esh)
        ("phi1_dot", r"\dot{\phi}_{1}"),  # Greek, digits to the subscript, the dot on phi only
        ("x1_ddot", r"\ddot{x}_{1}"),
        ("omega_n", r"\omega_{n}"),
        ("c_gamma_alpha", r"c_{\gamma,\alpha}"),
        ("I_eq", r"I_{\mathrm{eq}}"),
        ("Fah", "F_{ah}"),  # Wang et al. 2017's F_ah
        ("eps", r"\varepsilon"),
        ("ks1", r"\mathrm{ks}_{1}"),  # a word upright, never italic letters k s
        ("a__b", "a_{b}"),
    ],
)
def test_latex_name_rule(name, tex):
    assert E.latex_name(name) == tex
    assert "_" not in tex.replace("_{", "")  # no underscore left for TeX to misread


def test_latex_dot_goes_over_the_symbol_only():
    """``\\dot`` over a whole expression (``\\dot{e_1 \\cos(\\Omega t)}``) once came out of the
    four-dof train; it is d/dt of the expression now, and a state's derivative dots its symbol."""
    from matplotlib.mathtext import MathTextParser

    tex = E.latex(load_train("models/trains/four-dof.toml").model)
    assert r"\ddot{\phi}_{1} &= " in tex and r"\dot{\phi}_{1} &= \dot{\phi}_{1}" in tex
    assert r"\frac{\mathrm{d}}{\mathrm{d}t}\left(e_{1}\,\cos\left(\Omega\,t\right)\right)" in tex
    dots = re.findall(r"\\d+ot\{([^{}]*(?:\{[^{}]*\}[^{}]*)*)\}", tex)
    assert dots and all(re.fullmatch(r"\\?[A-Za-z]+|\{[^ ]+\}", d) for d in dots), dots
    assert "mathrm{phi1_dot}" not in tex and "_dot" not in tex
    parser = MathTextParser("path")
    for row in tex.split(" \\\\\n"):
        parser.parse("$" + row.replace("&", "") + "$")  # mathtext parses every row


def test_latex_name_of_a_dotted_definition_parses():
    from matplotlib.mathtext import MathTextParser

    parser = MathTextParser("path")
    for name in ["contact_ratio_dot", "Tg", "_x", "x_ddot_dot", "theta12_dot"]:
        for dots in (0, 1, 2):
            parser.parse("$" + E.latex_name(name, dots) + "$")
