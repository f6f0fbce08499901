"""Dryden turbulence: MIL-F-8785C parameters, variance, spectrum, seeding.

The reference formulas below are written out from reference-data.md (h in ft inside the
formulas), independently of the implementation.
"""

import math

import numpy as np
import pytest
from scipy.signal import welch

from morphnav.wind import DrydenTurbulence, dryden_parameters

FT = 0.3048
KT = 1852.0 / 3600.0


def ref_lengths_ft(h):
    """(L_u, L_v, L_w) in ft at height h ft."""
    def low(hh):
        return hh / (0.177 + 0.000823 * hh) ** 1.2, hh

    if h <= 1000:
        luv, lw = low(h)
    elif h >= 2000:
        luv = lw = 1750.0
    else:
        luv0, lw0 = low(1000.0)
        f = (h - 1000) / 1000
        luv, lw = luv0 + f * (1750 - luv0), lw0 + f * (1750 - lw0)
    return luv, luv, lw


def ref_sigmas(h, w20):
    hc = min(h, 1000.0)
    sw = 0.1 * w20
    su = sw / (0.177 + 0.000823 * hc) ** 0.4
    return su, su, sw


# --- scale lengths and intensities ---------------------------------------------------


@pytest.mark.parametrize("h_ft", [100.0, 500.0, 1000.0, 1500.0, 2000.0, 3000.0])
@pytest.mark.parametrize("intensity, w20_kt", [("light", 15), ("moderate", 30), ("severe", 45)])
def test_parameters_match_reference(h_ft, intensity, w20_kt):
    d = DrydenTurbulence(h_ft * FT, intensity=intensity, seed=0)
    L = ref_lengths_ft(h_ft)
    S = ref_sigmas(h_ft, w20_kt * KT)
    assert (d.length_u, d.length_v, d.length_w) == pytest.approx([x * FT for x in L], rel=1e-12)
    assert (d.sigma_u, d.sigma_v, d.sigma_w) == pytest.approx(S, rel=1e-12)


def test_spot_values():
    # h = 100 ft: L_w = 100 ft, L_u = 100 / 0.2593**1.2 = 505.2 ft; sigma_u/sigma_w = 1.716
    p = dryden_parameters(100 * FT, 10.0)
    assert p.length_w / FT == pytest.approx(100.0)
    assert p.length_u / FT == pytest.approx(100 / 0.2593**1.2, rel=1e-9)
    assert p.length_u / FT == pytest.approx(505.2, abs=0.1)
    assert p.sigma_w == pytest.approx(1.0)
    assert p.sigma_u / p.sigma_w == pytest.approx(1.716, abs=1e-3)
    # above 2000 ft everything is 1750 ft, isotropic intensities 0.1 W20
    p = dryden_parameters(5000 * FT, 10.0)
    assert [p.length_u / FT, p.length_v / FT, p.length_w / FT] == pytest.approx([1750.0] * 3)
    assert [p.sigma_u, p.sigma_v, p.sigma_w] == pytest.approx([1.0] * 3, rel=1e-12)
    # continuity at 1000 ft and 2000 ft
    for h in (1000.0, 2000.0):
        a, b = dryden_parameters((h - 1e-6) * FT, 10.0), dryden_parameters((h + 1e-6) * FT, 10.0)
        assert a.length_u == pytest.approx(b.length_u, rel=1e-6)
        assert a.length_w == pytest.approx(b.length_w, rel=1e-6)
        assert a.sigma_u == pytest.approx(b.sigma_u, rel=1e-6)
    # below 10 ft the height is clamped to 10 ft
    a, b = dryden_parameters(0.0, 10.0), dryden_parameters(10 * FT, 10.0)
    assert (a.length_u, a.length_w, a.sigma_u) == (b.length_u, b.length_w, b.sigma_u)


def test_w20_overrides_preset():
    d = DrydenTurbulence(100.0, w20_mps=12.0, intensity="severe", seed=0)
    assert d.sigma_w == pytest.approx(1.2)
    assert d.intensity == "custom"


# --- variance and spectrum of a long seeded run --------------------------------------

V = 50.0  # m/s
DT = 0.05  # s  (fs = 20 Hz)
N = 2**19  # 26 214 s of flight
H = 20.0  # m: short scale lengths (L_u = 116 m, L_w = 20 m) keep the run short


@pytest.fixture(scope="module")
def long_run():
    d = DrydenTurbulence(H, intensity="moderate", seed=2024, airspeed_mps=V)
    return d, d.sample(N, DT)


def test_filters_have_exact_stationary_variance():
    d = DrydenTurbulence(H, intensity="moderate", seed=1, airspeed_mps=V)
    assert d.stationary_variance() == pytest.approx(
        [d.sigma_u**2, d.sigma_v**2, d.sigma_w**2], rel=1e-10)


def test_sample_variance_matches_sigma_squared(long_run):
    """Mean of x^2 (the mean is known to be 0) against sigma^2.

    For a stationary Gaussian process the variance of the time-average of x^2 over
    T_tot is (2 / T_tot) * integral_{-inf}^{inf} R(tau)^2 d tau. With T = L / V:
    u: R = s^2 exp(-|tau|/T)                 -> integral = s^4 T
    v, w: R = s^2 (1 - |tau|/(2T)) exp(-|tau|/T) -> integral = (5/8) s^4 T
    so the relative standard error is sqrt(2 T / T_tot) (u) and sqrt(5 T / (4 T_tot))
    (v, w). We allow 4 standard errors (two-sided false-failure rate ~6e-5, fixed seed).
    """
    d, x = long_run
    T_tot = N * DT
    sig2 = np.array([d.sigma_u, d.sigma_v, d.sigma_w]) ** 2
    T = np.array([d.length_u, d.length_v, d.length_w]) / V
    rel_se = np.sqrt(np.array([2.0, 1.25, 1.25]) * T / T_tot)
    ratio = np.mean(x**2, axis=0) / sig2
    assert np.all(np.abs(ratio - 1.0) < 4 * rel_se), (ratio, rel_se)
    assert np.all(rel_se < 0.02)  # the test has teeth: a factor-2 convention error fails
    assert np.abs(x.mean(axis=0)).max() < 0.05 * np.sqrt(sig2).min()


def test_autocorrelation_shape(long_run):
    """Sample autocorrelation at a few lags against the analytic Dryden correlations."""
    d, x = long_run
    for i, (L, long_form) in enumerate([(d.length_u, True), (d.length_v, False),
                                        (d.length_w, False)]):
        T = L / V
        for tau in (0.5 * T, T, 2 * T):
            k = round(tau / DT)
            tk = k * DT
            r = np.mean(x[:-k, i] * x[k:, i]) / np.mean(x[:, i] ** 2)
            expect = math.exp(-tk / T) * (1.0 if long_form else (1 - tk / (2 * T)))
            assert r == pytest.approx(expect, abs=0.04), (i, tau)


def _analytic_psd_hz(f, sigma, L, long_form):
    """One-sided PSD per Hz of the continuous process, from reference-data.md."""
    om = 2 * np.pi * np.abs(f)
    x = (L * om / V) ** 2
    if long_form:
        phi = sigma**2 * 2 * L / (np.pi * V) / (1 + x)
    else:
        phi = sigma**2 * L / (np.pi * V) * (1 + 3 * x) / (1 + x) ** 2
    return 2 * np.pi * phi  # per rad/s -> per Hz


def test_spectrum_matches_dryden_psd(long_run):
    """Welch estimate vs the analytic PSD (folded at the sample rate) in 0.02-4 Hz.

    Welch with nperseg 4096 (Hann, 50 % overlap) averages ~255 segments, so one bin has
    a relative standard error of about 1/sqrt(255 / 1.1) ~ 0.066. Each of six
    log-spaced sub-bands averages >= 5 bins (standard error <= 0.066/sqrt(5) ~ 0.03);
    we allow 12 % per sub-band (4 standard errors for the narrowest one) and 2 % on the
    whole-band mean ratio (~800 bins, about half of them independent: standard error
    ~0.0035). A wrong normalisation (factor 2) or the wrong filter form (u form for v:
    a factor 1.5 at high frequency) fails.
    """
    d, x = long_run
    fs = 1.0 / DT
    f, pxx = welch(x, fs=fs, nperseg=4096, axis=0)
    band = (f >= 0.02) & (f <= 4.0)
    ks = np.arange(-200, 201)
    edges = np.geomspace(0.02, 4.0, 7)
    params = [(d.sigma_u, d.length_u, True), (d.sigma_v, d.length_v, False),
              (d.sigma_w, d.length_w, False)]
    for i, (s, L, long_form) in enumerate(params):
        # the sampled sequence's spectrum is the continuous one folded at fs
        model = _analytic_psd_hz(f[:, None] + ks[None, :] * fs, s, L, long_form).sum(axis=1)
        ratio = pxx[:, i] / model
        assert np.mean(ratio[band]) == pytest.approx(1.0, abs=0.02), i
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            sel = (f >= lo) & (f < hi)
            assert sel.sum() >= 5
            assert np.mean(ratio[sel]) == pytest.approx(1.0, abs=0.12), (i, lo, hi)


def test_psd_method_integrates_to_variance():
    d = DrydenTurbulence(150.0, intensity="light", seed=0, airspeed_mps=30.0)
    om = np.linspace(0, 2000.0, 2_000_001)
    integral = np.trapezoid(d.psd(om), om, axis=0)
    # tail beyond 2000 rad/s: u ~ 2 s^2 V / (pi L om), v/w ~ 3 s^2 V / (pi L om)
    assert integral == pytest.approx(
        [d.sigma_u**2, d.sigma_v**2, d.sigma_w**2], rel=2e-3)


# --- seeding, stepping, axes ---------------------------------------------------------


def _run(d, n=200, dt=0.02, airspeed=30.0):
    out = []
    for _ in range(n):
        out.append(d.velocity(0.0, np.zeros(3)))
        d.advance(dt, np.zeros(3), airspeed)
    return np.array(out)


def test_same_seed_same_sequence_different_seed_different():
    a = _run(DrydenTurbulence(100.0, intensity="severe", seed=42))
    b = _run(DrydenTurbulence(100.0, intensity="severe", seed=42))
    c = _run(DrydenTurbulence(100.0, intensity="severe", seed=43))
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    assert np.ptp(a, axis=0).min() > 0


def test_reset_replays_and_seed_is_recorded():
    d = DrydenTurbulence(100.0, intensity="light", seed=5)
    assert d.seed == 5
    first = _run(d)
    d.reset()
    assert np.array_equal(first, _run(d))
    e = DrydenTurbulence(100.0, intensity="light")  # seed drawn and recorded
    f = DrydenTurbulence(100.0, intensity="light", seed=e.seed)
    assert np.array_equal(_run(e), _run(f))


def test_sample_equals_stepping():
    d = DrydenTurbulence(60.0, intensity="moderate", seed=9, airspeed_mps=35.0)
    fast = d.sample(500, 0.02)
    d.reset()
    slow = []
    for _ in range(500):
        slow.append(d.uvw)
        d.advance(0.02, np.zeros(3), None)
    assert np.allclose(fast, np.array(slow), rtol=0, atol=1e-12)
    assert d.distance_m == pytest.approx(500 * 0.02 * 35.0)


def test_velocities_of_an_interval_are_the_per_step_calls_to_the_last_bit():
    # given two copies of one turbulence, a heading and airspeeds that change between
    # intervals (0 m/s freezes it)
    a = DrydenTurbulence(120.0, intensity="moderate", seed=7, heading_rad=0.4)
    b = DrydenTurbulence(120.0, intensity="moderate", seed=7, heading_rad=0.4)
    rng = np.random.default_rng(2)
    for k in range(60):
        va = 0.0 if k % 9 == 4 else 45.0 + 10.0 * rng.random()
        n = int(rng.integers(1, 12))
        # when one flies n steps by velocity + advance, the other by one velocities call
        per_step = []
        for _ in range(n):
            per_step.append(a.velocity(0.0, np.zeros(3)))
            a.advance(0.01, np.zeros(3), va)
        # then the velocities and the state left are the same numbers
        np.testing.assert_array_equal(b.velocities(n, 0.01, va), per_step)
        np.testing.assert_array_equal(b.velocity(0.0, np.zeros(3)), a.velocity(0.0, None))
        assert b.distance_m == a.distance_m


def test_zero_airspeed_freezes_state():
    d = DrydenTurbulence(60.0, seed=3)
    v = d.velocity(0.0, np.zeros(3))
    d.advance(1.0, np.zeros(3), 0.0)
    assert np.array_equal(d.velocity(0.0, np.zeros(3)), v)


def test_axes_follow_heading():
    d = DrydenTurbulence(60.0, seed=3, heading_rad=0.0)
    u, v, w = d.uvw
    assert np.allclose(d.velocity(0.0, np.zeros(3)), [u, v, w])
    d.heading_rad = math.pi / 2  # u along East, v (to the right) along South
    assert np.allclose(d.velocity(0.0, np.zeros(3)), [-v, u, w])


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(height_m=-1.0), "height_m"),
        (dict(height_m=float("nan")), "height_m"),
        (dict(w20_mps=-3.0), "w20_mps"),
        (dict(w20_mps=float("inf")), "w20_mps"),
        (dict(intensity="extreme"), "intensity"),
        (dict(seed=-1), "seed"),
        (dict(seed=1.5), "seed"),
        (dict(airspeed_mps=0.0), "airspeed_mps"),
        (dict(heading_rad=float("nan")), "heading_rad"),
    ],
)
def test_validation(kwargs, word):
    base = dict(height_m=100.0, seed=0)
    base.update(kwargs)
    with pytest.raises(ValueError, match=word):
        DrydenTurbulence(**base)


def test_step_validation():
    d = DrydenTurbulence(100.0, seed=0)
    with pytest.raises(ValueError, match="dt"):
        d.advance(-0.1, np.zeros(3), 20.0)
    with pytest.raises(ValueError, match="airspeed"):
        d.advance(0.1, np.zeros(3), -5.0)
    with pytest.raises(ValueError, match="airspeed"):
        d.advance(0.1, np.zeros(3), None)  # no airspeed_mps set
    with pytest.raises(ValueError, match="n: must be an integer"):
        d.sample(0, 0.1, 20.0)
