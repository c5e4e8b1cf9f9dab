"""Benchmark: the PEM mesh stiffness of the 35/58 pair of Wang et al. 2017 (Table 1) over one mesh cycle, with its Fourier series.

gearctl's vectorised Gauss-Legendre integrals against the loop users write today (as ROSS does): one
``scipy.integrate.quad`` per contact point, term and tooth (bending, shear, axial; the Hertz and
fillet terms are closed forms in both), at the same 160 contact points, in the same process. Prints
the time of each, their ratio and the largest relative difference of the single-pair stiffness.
Run: ``python benchmarks/stiffness.py [--quick]``.
"""

import argparse
import math
import time

import numpy as np
from scipy.integrate import quad

from gearctl.gears import PemPair, fillet_compliance, hertz_stiffness, mesh_stiffness
from gearctl.gears.geometry import GearPair


def quad_tooth(pair, i, phi, E, nu, bore_radius):
    """Compliance of tooth i at contact pressure angle phi: one quad per term (the usual loop)."""
    rb, rf, tb, L = (
        pair.base_radius(i),
        pair.root_radius(i),
        pair.base_half_angle(i),
        pair.face_width,
    )
    G = E / (2 * (1 + nu))
    a1 = math.tan(phi) - tb
    rc, psi_c = rb / math.cos(phi), tb - (math.tan(phi) - phi)
    xc, yc = rc * math.sin(psi_c), rc * math.cos(psi_c)
    c, s = math.cos(a1), math.sin(a1)

    def profile(p):  # y, h, dy/dphi on the involute
        r, psi = rb / math.cos(p), tb - (math.tan(p) - p)
        return (
            r * math.cos(psi),
            r * math.sin(psi),
            r * math.tan(p) * (math.cos(psi) + math.sin(psi) * math.tan(p)),
        )

    def terms(y, h):
        return (
            (c * (yc - y) - xc * s) ** 2 / (E * 2 * h**3 * L / 3),
            1.2 * c**2 / (G * 2 * h * L),
            s**2 / (E * 2 * h * L),
        )

    phi0 = math.acos(rb / rf) if rf > rb else 0.0
    total = 0.0
    for k in range(3):
        total += quad(lambda p: terms(*profile(p)[:2])[k] * profile(p)[2], phi0, phi)[0]
        if rf < rb:
            hb = rb * math.sin(tb)
            total += quad(lambda y: terms(y, hb)[k], math.sqrt(rf**2 - hb**2), rb * math.cos(tb))[0]
    theta_f = pair.root_half_angle(i)
    return total + float(
        fillet_compliance(yc - rf, 2 * rf * theta_f, a1, rf / bore_radius, theta_f, E, L)
    )


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true", help="fewer points and repeats")
    args = ap.parse_args()
    quick = args.quick
    pair, E, nu = GearPair(35, 58, 3.0, 20.0), 206000.0, 0.3
    bore = (pair.root_radius(1) / 2, pair.root_radius(2) / 2)
    pem = PemPair(pair, E, nu, bore)
    sigma = pair.contact_ratio * (np.polynomial.legendre.leggauss(160)[0] + 1) / 2
    if quick:
        sigma = sigma[::8]
    mesh_stiffness(pair, "pem")  # warm up
    reps = 3 if quick else 10
    t0 = time.perf_counter()
    for _ in range(reps):
        k_fast = pem.stiffness(sigma)
    t_fast = (time.perf_counter() - t0) / reps
    t0 = time.perf_counter()
    k_quad = []
    for s in sigma:
        p1, p2 = (float(a) for a in pem.contact_angles(s))
        c = (
            1 / hertz_stiffness(E, nu, pair.face_width)
            + quad_tooth(pair, 1, p1, E, nu, bore[0])
            + quad_tooth(pair, 2, p2, E, nu, bore[1])
        )
        k_quad.append(1e3 / c)
    t_quad = time.perf_counter() - t0
    t0 = time.perf_counter()
    mesh_stiffness(pair, "pem")
    t_full = time.perf_counter() - t0
    err = np.max(np.abs(k_fast / np.array(k_quad) - 1))
    print(
        f"{len(sigma)} contact points: gearctl {t_fast * 1e3:.2f} ms, quad loop {t_quad * 1e3:.0f} ms, "
        f"ratio {t_quad / t_fast:.0f}x, largest relative difference {err:.1e}"
    )
    print(
        f"full mesh_stiffness (Fourier series, waveform on 801 points, components): {t_full * 1e3:.0f} ms"
    )


if __name__ == "__main__":
    main()
