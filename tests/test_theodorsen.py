import numpy as np
import pytest

from foilopt.model.theodorsen import lift_factor, theodorsen


def test_quasi_steady_limit():
    """C(k) -> 1 as k -> 0 along its small-k expansion, Re C = 1 - (pi/2) k + O(k^2 log k) and
    Im C = k (ln(k/2) + gamma) + O(k^2): the formula itself, not only the k = 0 branch, which
    returns 1 by construction."""
    assert theodorsen(0.0) == 1.0
    for k in (1e-6, 1e-4):
        c = theodorsen(k)
        assert c.real == pytest.approx(1.0 - np.pi / 2 * k, abs=5 * k**1.5)
        assert c.imag == pytest.approx(k * (np.log(k / 2) + np.euler_gamma), rel=1e-2)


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


# Theodorsen's function tabulated in the literature (Bisplinghoff, Ashley & Halfman, Table 5-1):
# k, F = Re C(k), G = Im C(k).
TABLE = [(0.1, 0.8319, -0.1723), (0.2, 0.7276, -0.1886), (0.5, 0.5979, -0.1507), (1.0, 0.5394, -0.1003)]


@pytest.mark.parametrize(("k", "F", "G"), TABLE)
def test_against_tabulated_values(k, F, G):
    c = theodorsen(k)
    assert c.real == pytest.approx(F, abs=2e-4) and c.imag == pytest.approx(G, abs=2e-4)
    assert lift_factor(k, "abs") == pytest.approx(np.hypot(F, G), abs=2e-4)
    assert lift_factor(k, "real") == pytest.approx(F, abs=2e-4)
    assert lift_factor(k, "none") == 1.0


def test_lift_factor_rejects_unknown_option():
    with pytest.raises(ValueError):
        lift_factor(0.5, "bogus")  # type: ignore[arg-type]


def test_rejects_negative_frequency():
    with pytest.raises(ValueError):
        theodorsen(-1.0)
