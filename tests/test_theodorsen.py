import numpy as np
import pytest

from foilopt.model.theodorsen import lift_factor, theodorsen


def test_quasi_steady_limit():
    assert theodorsen(0.0) == 1.0


def test_known_value_at_half():
    c = theodorsen(0.5)
    assert c.real == pytest.approx(0.5979, abs=5e-5)
    assert c.imag == pytest.approx(-0.1507, abs=5e-5)


def test_tends_to_half_at_high_frequency():
    ks = np.array([10.0, 100.0, 1000.0])
    c = theodorsen(ks)
    assert np.all(np.abs(c - 0.5) < 0.1 / ks * 10)
    assert abs(c[-1] - 0.5) < 1e-3
    # monotone approach of the real part from above
    assert np.all(np.diff(c.real) < 0)


def test_lift_factor_options():
    k = 0.5
    assert lift_factor(k, "none") == 1.0
    assert lift_factor(k, "abs") == pytest.approx(abs(theodorsen(k)))
    assert lift_factor(k, "real") == pytest.approx(theodorsen(k).real)
    with pytest.raises(ValueError):
        lift_factor(k, "bogus")  # type: ignore[arg-type]


def test_rejects_negative_frequency():
    with pytest.raises(ValueError):
        theodorsen(-1.0)
