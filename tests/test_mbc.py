"""MBC transform (paper Eq. 1): exactness, inverse, rates."""
import numpy as np
import pytest

from rsra_common import mbc

NS = [3, 4, 5, 6]


@pytest.mark.parametrize("n", NS)
def test_inverse_is_exact(n):
    rng = np.random.default_rng(n)
    for psi1 in rng.uniform(-10, 10, 20):
        L = mbc.mbc_matrix(n, psi1)
        Linv = mbc.mbc_inverse_matrix(n, psi1)
        np.testing.assert_allclose(Linv @ L, np.eye(n), atol=1e-12)
        np.testing.assert_allclose(L @ Linv, np.eye(n), atol=1e-12)


@pytest.mark.parametrize("n", NS)
def test_round_trips(n):
    rng = np.random.default_rng(10 + n)
    for _ in range(20):
        psi1 = rng.uniform(0, 2 * np.pi)
        b = rng.normal(size=n)
        np.testing.assert_allclose(mbc.mbc_to_blades(mbc.blades_to_mbc(b, psi1), psi1), b,
                                   atol=1e-12)
        m = rng.normal(size=n)
        np.testing.assert_allclose(mbc.blades_to_mbc(mbc.mbc_to_blades(m, psi1), psi1), m,
                                   atol=1e-12)
        mr = rng.normal(size=n)
        om = rng.uniform(5, 30)
        bb, br = mbc.mbc_to_blades_rates(m, mr, psi1, om)
        m2, mr2 = mbc.blades_to_mbc_rates(bb, br, psi1, om)
        np.testing.assert_allclose(m2, m, atol=1e-12)
        np.testing.assert_allclose(mr2, mr, atol=1e-12)


@pytest.mark.parametrize("n", NS)
def test_matches_series_definition(n):
    psi1 = 0.7
    m = np.arange(1.0, n + 1)
    b = mbc.mbc_to_blades(m, psi1)
    names = mbc.mbc_names(n)
    for i in range(n):  # blade i+1
        psi = psi1 + 2 * np.pi * i / n
        s = m[0]
        for h in range(1, (n - 1) // 2 + 1):
            s += m[names.index(f"beta_{h}c")] * np.cos(h * psi)
            s += m[names.index(f"beta_{h}s")] * np.sin(h * psi)
        if n % 2 == 0:
            s += m[-1] * (-1) ** (i + 1)
        assert abs(b[i] - s) < 1e-12


@pytest.mark.parametrize("n", NS)
def test_rates_against_finite_differences(n):
    rng = np.random.default_rng(20 + n)
    om = 22.0
    m0, mr = rng.normal(size=n), rng.normal(size=n)
    psi0 = rng.uniform(0, 2 * np.pi)

    def blades(t):  # mbc moving linearly in time, rotor turning at om
        return mbc.mbc_to_blades(m0 + mr * t, psi0 + om * t)

    h = 1e-6
    fd = (blades(h) - blades(-h)) / (2 * h)
    _, br = mbc.mbc_to_blades_rates(m0, mr, psi0, om)
    np.testing.assert_allclose(br, fd, atol=1e-7)


def test_names_and_bad_n():
    assert mbc.mbc_names(5) == ["beta_0", "beta_1c", "beta_1s", "beta_2c", "beta_2s"]
    assert mbc.mbc_names(4) == ["beta_0", "beta_1c", "beta_1s", "beta_2"]
    assert mbc.mbc_names(2) == ["beta_0", "beta_1"]
    with pytest.raises(ValueError):
        mbc.mbc_matrix(1, 0.0)


def _series_blades(m, psi1, n):
    """Blade angles from MBC coordinates by the series definition (paper Eq. 1)."""
    out = np.empty(n)
    for i in range(n):
        psi = psi1 + 2 * np.pi * i / n
        s = m[0]
        for h in range(1, (n - 1) // 2 + 1):
            s += m[2 * h - 1] * np.cos(h * psi) + m[2 * h] * np.sin(h * psi)
        if n % 2 == 0:
            s += m[-1] * (-1) ** (i + 1)
        out[i] = s
    return out


@pytest.mark.parametrize("n", NS)
def test_the_simulators_blade_sensing_kernel(n):
    """The compiled sensing path against the series definition, the finite-difference blade
    rates, and the noise: blade noise maps to the MBC coordinates through the exact inverse."""
    from rsra_sim.sensor_kernels import blade_sensing
    rng = np.random.default_rng(30 + n)
    om = 22.0
    m0, mr = rng.normal(size=n), rng.normal(size=n)
    psi1 = rng.uniform(0, 2 * np.pi)
    w = np.full(n, 2.0 / n)
    w[0] = 1.0 / n
    if n % 2 == 0:
        w[-1] = 1.0 / n
    z = np.zeros
    bf, br, mm, mmr = z(n), z(n), z(n), z(n)
    noise = rng.normal(size=2 * n) * 1e-3
    blade_sensing(psi1, om, m0, mr, z(2 * n), -1, -1, w, z((n, n)), z((n, n)), z(n),
                  bf, br, mm, mmr)
    np.testing.assert_allclose(bf, _series_blades(m0, psi1, n), atol=1e-12)
    h = 1e-6
    fd = (_series_blades(m0 + mr * h, psi1 + om * h, n)
          - _series_blades(m0 - mr * h, psi1 - om * h, n)) / (2 * h)
    np.testing.assert_allclose(br, fd, atol=1e-7)
    np.testing.assert_allclose(mm, m0, atol=1e-12)
    np.testing.assert_allclose(mmr, mr, atol=1e-11)
    blade_sensing(psi1, om, m0, mr, noise, 0, n, w, z((n, n)), z((n, n)), z(n),
                  bf, br, mm, mmr)
    np.testing.assert_allclose(bf, _series_blades(m0, psi1, n) + noise[:n], atol=1e-12)
    np.testing.assert_allclose(mm, mbc.blades_to_mbc(bf, psi1), atol=1e-12)
