"""The Dryden lateral gust's figures, and the heading wander it forces on a track holder."""

import math

import numpy as np
import pytest

from aircraft.wind import dryden_lateral_gust, dryden_lateral_psd, track_hold_heading_wander_radps


def test_low_altitude_intensity_and_scale_follow_mil_f_8785c():
    """At 100 m (328 ft), W20 = 1 m/s: sigma_v = 0.1 / 0.447^0.4, L_v = 328 ft / 0.447^1.2."""
    sigma, scale = dryden_lateral_gust(100.0, 1.0)
    base = 0.177 + 0.000823 * 100.0 / 0.3048
    assert sigma == pytest.approx(0.1 / base**0.4)
    assert scale == pytest.approx(100.0 / base**1.2)
    assert sigma == pytest.approx(0.138, abs=1e-3)
    with pytest.raises(ValueError, match="1000 ft"):
        dryden_lateral_gust(400.0, 1.0)


def test_the_spectrum_integrates_to_the_variance():
    sigma, scale, v = 0.5, 200.0, 13.5
    w = np.linspace(0.0, 2000.0, 2_000_001)
    total = np.trapezoid(dryden_lateral_psd(w, sigma, scale, v), w)
    tail = sigma**2 * 3.0 * v / (math.pi * scale * w[-1])  # integral of the w^-2 tail
    assert total + tail == pytest.approx(sigma**2, rel=1e-3)


def test_the_wander_matches_a_synthesised_gust():
    """An independent estimate: the gust synthesised on an FFT grid as cosines with random
    phases (each carrying Phi(w_k) dw of the variance), 1 s means of its crab angle v_g / V,
    and the mean |difference| of consecutive ones."""
    v, h, dt, n = 13.5, 100.0, 0.05, 20 * 2**17
    sigma, scale = dryden_lateral_gust(h, 1.0)
    rng = np.random.default_rng(7)
    omega = 2.0 * math.pi * np.fft.rfftfreq(n, dt)
    amplitude = np.sqrt(2.0 * dryden_lateral_psd(omega, sigma, scale, v) * omega[1])
    amplitude[0] = 0.0
    spectrum = 0.5 * n * amplitude * np.exp(1j * rng.uniform(0.0, 2.0 * math.pi, omega.size))
    gust = np.fft.irfft(spectrum, n)
    assert gust.std() == pytest.approx(sigma, rel=0.05)
    means = (gust / v).reshape(-1, 20).mean(axis=1)
    measured = np.mean(np.abs(np.diff(means)))
    assert track_hold_heading_wander_radps(v, h, 1.0) == pytest.approx(measured, rel=0.01)


def test_the_wander_grows_with_the_gust_and_falls_with_the_speed():
    slow, fast = (track_hold_heading_wander_radps(v, 100.0, 1.0) for v in (9.45, 17.55))
    assert slow > fast > 0.0
    assert track_hold_heading_wander_radps(13.5, 100.0, 2.0) == pytest.approx(
        2.0 * track_hold_heading_wander_radps(13.5, 100.0, 1.0))
    assert track_hold_heading_wander_radps(13.5, 100.0, 0.0) == 0.0
