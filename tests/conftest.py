import numpy as np
import pytest

from gearctl.cli import main
from gearctl.model.files import load_model


@pytest.fixture(scope="session")
def wang():
    return load_model("wang2017")


def wang_rhs(t, z, zeta, eps, Fm, Fah, b, Omega):
    """Wang et al. (2017)'s reconstructed equation, written by hand in NumPy (independent of the model file)."""
    x, v = z
    f = x - b if x > b else (x + b if x < -b else 0.0)
    return [
        v,
        Fm + Fah * Omega**2 * np.cos(Omega * t) - 2 * zeta * v - (1 + eps * np.cos(Omega * t)) * f,
    ]


def run(capsys, *argv):
    """``gearctl ARGV`` in this process: the exit status, stdout and stderr."""
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def json_output(argv):
    """The JSON ``gearctl ARGV`` prints (it must exit 0), read without capsys (module fixtures)."""
    import contextlib
    import io
    import json

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(list(argv))
    assert code == 0
    return json.loads(buf.getvalue())
