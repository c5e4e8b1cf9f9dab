"""The engine against closed forms: a stiffness that jumps in time (Meissner's equation)."""

import casadi as ca
import numpy as np
import pytest
from scipy.linalg import expm

import gearctl.engine as engine_module
from gearctl import Model, Parameter, State, waveforms
from gearctl.engine import engine
from gearctl.orbits import Shooting, find_orbit


def meissner(contact_ratio=1.6, ratio=1.8):
    """x'' + 2 zeta x' + k(t) x = F cos(Omega t), k the rectangular mesh wave (double contact over eps - 1)."""
    return Model(
        "meissner",
        [State("x"), State("v")],
        [
            Parameter("zeta", 0.05),
            Parameter("F", 0.2),
            Parameter("Omega", 1.3, min=0, strict_min=True),
        ],
        rhs=lambda s: [
            s.v,
            s.F * ca.cos(s.Omega * s.t)
            - 2 * s.zeta * s.v
            - waveforms.rectangular_mesh(s.Omega * s.t, contact_ratio, ratio) * s.x,
        ],
        period=lambda s: 2 * ca.pi / s.Omega,
        output=lambda s: s.x,
    )


def exact_monodromy(zeta, Omega, contact_ratio=1.6, ratio=1.8):
    """Product of the constant-coefficient exponentials: k_hi on the first (eps - 1) T, k_lo on the rest."""
    d = contact_ratio - 1
    k_lo = 1 / (1 + (ratio - 1) * d)
    k_hi = ratio * k_lo
    T = 2 * np.pi / Omega

    def A(k):
        return np.array([[0.0, 1.0], [-k, -2 * zeta]])

    return expm(A(k_lo) * (1 - d) * T) @ expm(A(k_hi) * d * T)


def test_jumps_in_time_are_recorded():
    s = meissner().symbolic
    assert s.jump_expr.size2() == 2 and s.switch_expr.numel() == 0


@pytest.mark.parametrize("Omega", [1.3, 2.9])
def test_meissner_monodromy_to_1e8(Omega):
    """The jump instants (0 and (eps - 1) T) fall between grid points: the engine steps to them, so the
    monodromy keeps RK4's order (a fixed grid stepping across them would be first order)."""
    m = meissner()
    p = m.parameter_values({"Omega": Omega})
    M = engine(m).run(np.zeros((1, 2)), p, steps_per_period=256, count=256, tangent="x").tangent[0]
    np.testing.assert_allclose(M, exact_monodromy(0.05, Omega), rtol=0, atol=1e-8)
    errs = [
        np.abs(
            engine(m).run(np.zeros((1, 2)), p, steps_per_period=n, count=n, tangent="x").tangent[0]
            - exact_monodromy(0.05, Omega)
        ).max()
        for n in (32, 64)
    ]
    assert np.log2(errs[0] / errs[1]) > 3.5  # fourth order through the jumps


def test_shooting_multipliers_on_the_rectangular_stiffness():
    m = meissner()
    orbit = find_orbit(m, {"Omega": 1.3}, method=Shooting())
    exact = np.sort_complex(np.linalg.eigvals(exact_monodromy(0.05, 1.3)))
    np.testing.assert_allclose(np.sort_complex(orbit.multipliers), exact, rtol=0, atol=1e-8)
    # the periodic response of the linear system: (I - M) x0 = x_T(0), with x_T(0) from the engine
    p = m.parameter_values({"Omega": 1.3})
    xT0 = engine(m).run(np.zeros((1, 2)), p, steps_per_period=256, count=256).x[0]
    np.testing.assert_allclose(
        orbit.state0,
        np.linalg.solve(np.eye(2) - exact_monodromy(0.05, 1.3), xT0),
        rtol=0,
        atol=1e-8,
    )


def meissner_kappa(contact_ratio=1.6, ratio=1.8):
    """The rectangular stiffness scaled by a fluctuation parameter: k = 1 + kappa (k_rect - 1)."""
    return Model(
        "meissner-kappa",
        [State("x"), State("v")],
        [
            Parameter("zeta", 0.02),
            Parameter("kappa", 1.0, min=0),
            Parameter("F", 0.0),
            Parameter("Omega", 1.3, min=0, strict_min=True),
        ],
        rhs=lambda s: [
            s.v,
            s.F * ca.cos(s.Omega * s.t)
            - 2 * s.zeta * s.v
            - (1 + s.kappa * (waveforms.rectangular_mesh(s.Omega * s.t, contact_ratio, ratio) - 1))
            * s.x,
        ],
        period=lambda s: 2 * ca.pi / s.Omega,
        output=lambda s: s.x,
    )


def test_pgf_borders_of_the_rectangular_stiffness_converge_without_a_sampling_floor():
    """The jump at (eps - 1) T = 0.6 T falls between FFT samples; the Fourier coefficients come from
    quadrature between the jumps, so the PGF borders converge to Meissner's exact ones as N grows
    (a sampled FFT stalls at 1.9e-3)."""
    from scipy.optimize import brentq

    from gearctl import linear

    m = meissner_kappa()
    Omega, zeta = 1.9, 0.02
    d = 0.6
    T = 2 * np.pi / Omega

    def char(kappa, sign):
        k_lo = 1 + kappa * (1 / (1 + 0.8 * d) - 1)
        k_hi = 1 + kappa * (1.8 / (1 + 0.8 * d) - 1)
        A = lambda k: np.array([[0.0, 1.0], [-k, -2 * zeta]])  # noqa: E731
        M = expm(A(k_lo) * (1 - d) * T) @ expm(A(k_hi) * d * T)
        return np.linalg.det(np.eye(2) - sign * M)

    grid = np.linspace(0.05, 3.0, 300)
    exact = sorted(
        brentq(char, a, b, args=(s,), xtol=1e-14)
        for s in (1, -1)
        for a, b in zip(grid[:-1], grid[1:])
        if char(a, s) * char(b, s) < 0
    )
    assert exact
    errors = []
    for N in (20, 40, 80, 160):
        got = [
            v
            for v, _ in linear.fluctuation_borders(
                m,
                "kappa",
                {"Omega": Omega, "zeta": zeta},
                harmonics=N,
                window=(0.05, 3.0),
                all=True,
            )
        ]
        assert len(got) == len(exact), (N, got, exact)
        errors.append(max(abs(g - e) for g, e in zip(got, exact)))
    assert all(b < a / 4 for a, b in zip(errors, errors[1:])), (
        errors
    )  # measured: like N^-3, 7.9e-6 at N = 10
    assert errors[-1] < 1e-8, (
        errors
    )  # no floor (an FFT of samples: 4.5e-4 at N = 160, 4.5e-3 at N = 20)
    # the Floquet witness: the engine's monodromy steps to the jumps; borders by Brent on det(I -+ M)
    chart = linear.stability_chart(
        m,
        "Omega",
        [Omega],
        "kappa",
        np.linspace(0.05, 3.0, 30),
        {"zeta": zeta},
        method="floquet",
        steps=512,
    )
    floquet = chart.borders_at(Omega)
    assert len(floquet) == len(exact) and max(abs(g - e) for g, e in zip(floquet, exact)) < 1e-8


def test_virtual_machine_steps_to_the_same_jumps():
    """Without a compiler the Python kernel splits at the same jump instants: the same monodromy."""
    from gearctl.engine import Engine, _functions

    m = meissner()
    p = m.parameter_values()
    a = engine(m).run(np.zeros((1, 2)), p, steps_per_period=64, count=64, tangent="x")
    b = Engine(*_functions(m), compile=False).run(
        np.zeros((1, 2)), p, steps_per_period=64, count=64, tangent="x"
    )
    np.testing.assert_allclose(a.tangent, b.tangent, rtol=0, atol=1e-13)


def test_engine_logs_its_compilation_cache_hits_and_fallback(tmp_path, monkeypatch, caplog):
    """info with the seconds and the file when a model's engine is compiled; debug on a cache hit
    and when it runs on CasADi's virtual machine."""
    import logging

    from gearctl.engine import Engine, _dimensions, _fingerprint, _functions

    monkeypatch.setenv("GEARCTL_CACHE", str(tmp_path))
    m = meissner(ratio=1.7)
    build = dict(key=_fingerprint(m), name=m.name)
    with caplog.at_level(logging.DEBUG, logger="gearctl.engine"):
        first = Engine(lambda: _functions(m), _dimensions(m), **build)
        if not first.compiled:
            pytest.skip("no C compiler")
        Engine(lambda: _functions(m), _dimensions(m), **build)
        Engine(*_functions(m), compile=False, name=m.name)
    compiled = [r for r in caplog.records if "compiled in" in r.getMessage()]
    assert len(compiled) == 1 and compiled[0].levelno == logging.INFO
    lib = next(tmp_path.glob("gearctl_engine_*.so"))
    assert "model meissner" in compiled[0].getMessage() and str(lib) in compiled[0].getMessage()
    hits = [r for r in caplog.records if "cached library" in r.getMessage()]
    assert len(hits) == 1 and hits[0].levelno == logging.DEBUG and str(lib) in hits[0].getMessage()
    vm = [r for r in caplog.records if "virtual machine" in r.getMessage()]
    assert len(vm) == 1 and vm[0].levelno == logging.DEBUG and "meissner" in vm[0].getMessage()


def test_engine_never_loads_a_planted_library_and_falls_back_on_a_silent_compiler(
    tmp_path, monkeypatch
):
    """Issue 14: a library planted under the engine's cache name (no recorded hash; its constructor
    writes a marker) is not loaded but rebuilt; a compiler that exits 0 without output leaves the
    engine on CasADi's VM with the same numbers."""
    import hashlib
    import subprocess

    from gearctl.engine import Engine, _dimensions, _fingerprint, _functions, codegen

    if codegen.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setattr(codegen, "_warned", set())
    monkeypatch.setattr(codegen, "_verified", {})
    cache = tmp_path / "cache"
    monkeypatch.setenv("GEARCTL_CACHE", str(cache))
    m = meissner(ratio=1.65)
    key, run = _fingerprint(m), dict(steps_per_period=64, count=64 * 3, tangent="x")
    p = m.parameter_values({})
    marker, c = tmp_path / "constructor-ran", tmp_path / "planted.c"
    c.write_text(
        "#include <stdio.h>\n__attribute__((constructor)) static void planted(void) {"
        f' FILE *f = fopen("{marker}", "w"); if (f) fclose(f); }}\n'
    )
    digest = hashlib.sha256(
        (key + " ".join(engine_module._FLAGS) + ca.__version__).encode()
    ).hexdigest()[:24]
    cache.mkdir(mode=0o700)
    lib = cache / f"gearctl_engine_{digest}.so"
    subprocess.run([codegen.compiler(), "-shared", "-fPIC", "-o", lib, c], check=True)
    vm = Engine(*_functions(m), compile=False).run([[0.1, 0.0]], p, **run)
    e = Engine(lambda: _functions(m), _dimensions(m), key=key, name=m.name)
    assert e.compiled and not marker.exists() and codegen.verified(lib)
    np.testing.assert_allclose(e.run([[0.1, 0.0]], p, **run).tangent, vm.tangent, atol=1e-12)

    script = tmp_path / "cc"
    script.write_text("#!/bin/sh\nexit 0\n")
    script.chmod(0o755)
    monkeypatch.setenv("CC", str(script))
    monkeypatch.setenv("GEARCTL_CACHE", str(tmp_path / "other"))
    with pytest.warns(RuntimeWarning, match="exited 0 without writing the library"):
        e = Engine(lambda: _functions(m), _dimensions(m), key=key, name=m.name)
    assert not e.compiled
    np.testing.assert_array_equal(e.run([[0.1, 0.0]], p, **run).tangent, vm.tangent)
