"""Build ``wang2017_orbits.npz``: reference period-1 orbits of wang2017 and their monodromies.

For Omega in (1.2, 1.45, 1.8, 2.5), wang2017 defaults otherwise: Newton on x(T; x0) - x0 = 0
with the event-aware DOP853 integrator of ``wang2017_reference.py`` (rtol 1e-12), the
monodromy from the variational equation through the same pieces. The guess is the orbit of
the Numba shooting kernel (``benchmarks/peers/numba_kernels.py``, 256 RK4 steps), which is
within ~1e-9 of it. Also stores the differences to a solve at rtol 1e-13 (self-consistency).
Run: ``python tests/reference/make_wang2017_orbits.py`` (a few seconds; needs numba).
"""

import sys
from pathlib import Path

import numpy as np

from wang2017_reference import ATOL, RTOL, periodic_orbit

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks" / "peers"))
from numba_kernels import shoot  # noqa: E402

OUT = Path(__file__).with_name("wang2017_orbits.npz")
OMEGAS = (1.2, 1.45, 1.8, 2.5)


def main():
    rows = []
    print(f"{'Omega':>6} {'x0':>26} {'multipliers':>44} {'|r|':>8} {'d x0 1e-13':>10} {'d M 1e-13':>10}"
          f" {'|x0 - numba|':>12}")
    for Om in OMEGAS:
        guess, _, it = shoot(Om)
        if it < 0:
            raise RuntimeError(f"numba shooting failed at Omega = {Om}")
        x0, M, res = periodic_orbit(guess, Om)
        x0t, Mt, _ = periodic_orbit(x0, Om, rtol=RTOL / 10, atol=ATOL / 10)
        mu = np.sort_complex(np.linalg.eigvals(M))
        rows.append((x0, M, mu, res, np.abs(x0t - x0).max(), np.abs(Mt - M).max()))
        print(f"{Om:6.2f} {np.array2string(x0, precision=10):>26} {np.array2string(mu, precision=8):>44} {res:8.1e}"
              f" {rows[-1][4]:10.1e} {rows[-1][5]:10.1e} {np.abs(x0 - guess).max():12.1e}")
    x0, M, mu, res, dx, dM = (np.array(c) for c in zip(*rows))
    np.savez_compressed(OUT, omega=np.array(OMEGAS), state0=x0, monodromy=M, multipliers=mu, residual=res,
                        check_state0=dx, check_monodromy=dM, rtol=RTOL, atol=ATOL,
                        method="Newton on the event-aware solve_ivp DOP853 period map; variational equation for M")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
