"""The plant object: SI state, elevon mixing and saturation, wind, turbulence, divergence."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import aircraft.properties as P
from aircraft.plant import Command, Plant, PlantDivergence, PlantSettings
from aircraft.wind import WindSettings, draw_wind_intensity_mps

pytestmark = pytest.mark.integration  # starts subprocesses

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def plant():
    return Plant(PlantSettings(latitude_deg=45.5, longitude_deg=9.8, heading_deg=90.0))


def test_trimmed_start_in_si(plant):
    s = plant.state
    assert s.time_s == 0.0
    assert s.airspeed_mps == pytest.approx(13.5, abs=1e-6)
    assert s.h_m == pytest.approx(100.0, abs=1e-6)
    assert s.alpha_rad == pytest.approx(plant.trim_result.alpha_rad, abs=1e-9)
    assert s.psi_rad == pytest.approx(math.pi / 2, abs=1e-9)
    assert (s.north_m, s.east_m) == pytest.approx((0.0, 0.0), abs=1e-6)
    assert s.lat_deg == pytest.approx(45.5) and s.lon_deg == pytest.approx(9.8)
    assert s.longitudinal.shape == (5,) and s.lateral.shape == (4,)


def test_trimmed_flight_holds_for_ten_seconds():
    plant = Plant(PlantSettings(heading_deg=90.0))
    plant.run(plant.trim_command, 1000)
    s = plant.state
    assert s.time_s == pytest.approx(10.0)
    assert s.east_m == pytest.approx(13.5 * 10.0, rel=0.01)  # flying east
    assert abs(s.north_m) < 2.0
    assert s.h_m == pytest.approx(100.0, abs=1.0)
    assert s.airspeed_mps == pytest.approx(13.5, abs=0.1)
    assert abs(s.phi_rad) < 0.01
    # battery: 10 s at about 31.7 W from 133.2 kJ
    assert 100.0 - s.battery_soc_pct == pytest.approx(
        100 * 10 * plant.trim_result.battery_power_w / 133200.0, rel=0.02)


def test_elevon_mixing_and_saturation():
    plant = Plant()
    fdm = plant.fdm
    for elevator, aileron, left, right in [
        (0.10, 0.05, 0.15, 0.05),      # left = e + a, right = e - a
        (0.50, 0.00, 0.20, 0.20),      # elevator saturates at +0.2
        (0.00, -0.50, -0.20, 0.20),    # aileron saturates at -0.2
        (-0.30, 0.30, 0.00, -0.40),    # both saturated
    ]:
        fdm[P.ELEVATOR_CMD], fdm[P.AILERON_CMD] = elevator, aileron
        for _ in range(20):  # 0.2 s: servos settle
            fdm.run()
        assert fdm[P.ELEVON_LEFT_POS] == pytest.approx(left, abs=1e-12)
        assert fdm[P.ELEVON_RIGHT_POS] == pytest.approx(right, abs=1e-12)
        assert fdm[P.ELEVATOR_POS_RAD] == pytest.approx((left + right) / 2 * math.radians(30))
        assert fdm[P.AILERON_POS_RAD] == pytest.approx((left - right) / 2 * math.radians(30))


@pytest.mark.slow
def test_servo_rate_limit():
    plant = Plant()
    fdm = plant.fdm
    start = fdm[P.ELEVON_LEFT_POS]
    fdm[P.ELEVATOR_CMD] = start + 0.15
    fdm.run()
    # 10 full-travel units per second: 0.1 in one 0.01 s step
    assert fdm[P.ELEVON_LEFT_POS] - start == pytest.approx(0.1, abs=1e-9)


def test_positive_aileron_rolls_right():
    plant = Plant()
    trim = plant.trim_command
    plant.run(Command(trim.throttle, trim.elevator, 0.05), 50)
    assert plant.state.phi_rad > 0.05 and plant.state.p_radps > 0.0


def _fly(wind: WindSettings, seconds: float = 20.0) -> np.ndarray:
    plant = Plant(PlantSettings(heading_deg=30.0, wind=wind))
    trim = plant.trim_command
    track = []
    for _ in range(int(seconds * 10)):
        plant.run(trim, 10)
        s = plant.state
        track.append((s.north_m, s.east_m, s.h_m, s.phi_rad, s.airspeed_mps))
    return np.array(track)


@pytest.mark.slow
def test_steady_wind_drifts_the_track():
    still = _fly(WindSettings(intensity_mps=0.0))
    blown = _fly(WindSettings(toward_deg=120.0, intensity_mps=1.0))  # air moves toward ESE
    drift = blown[-1, :2] - still[-1, :2]
    expected = 20.0 * np.array([math.cos(math.radians(120)), math.sin(math.radians(120))])
    np.testing.assert_allclose(drift, expected, atol=0.5)


@pytest.mark.slow
def test_turbulence_same_seed_same_trajectory_bit_for_bit():
    wind = WindSettings(toward_deg=45.0, intensity_mps=0.7, turbulence_wind_20ft_mps=3.0,
                        turbulence_seed=11)
    first, second = _fly(wind), _fly(wind)
    assert np.array_equal(first, second)
    other = _fly(WindSettings(toward_deg=45.0, intensity_mps=0.7,
                              turbulence_wind_20ft_mps=3.0, turbulence_seed=12))
    assert not np.array_equal(first, other)
    calm = _fly(WindSettings(toward_deg=45.0, intensity_mps=0.7))
    assert np.std(first[:, 3]) > 2 * np.std(calm[:, 3])  # turbulence shakes the roll


def test_wind_intensity_draw_is_seeded_and_bounded():
    draws = [draw_wind_intensity_mps(np.random.default_rng(5), 1.0) for _ in range(3)]
    assert draws[0] == draws[1] == draws[2]
    many = [draw_wind_intensity_mps(np.random.default_rng(i), 1.0) for i in range(500)]
    assert -1.0 <= min(many) < -0.9 and 0.9 < max(many) <= 1.0


def test_divergence_is_a_clear_exception():
    plant = Plant()
    with pytest.raises(PlantDivergence) as caught:
        for _ in range(3000):
            plant.run(Command(1.0, -0.2, 0.2), 1)  # full up elevon, full roll: departs
    assert caught.value.reason.split(" ")[0] in {"stall", "departure", "ground", "airspeed"}
    assert "plant diverged at t =" in str(caught.value)


def test_dive_into_the_ground_is_reported():
    plant = Plant(PlantSettings(altitude_m=20.0))
    with pytest.raises(PlantDivergence, match="ground contact|departure"):
        plant.run(Command(0.0, 0.2, 0.0), 3000)


@pytest.mark.parametrize("field, value", [("airspeed_mps", -1.0), ("mass_scale", 0.0),
                                          ("latitude_deg", 91.0), ("altitude_m", 1.0)])
def test_bad_settings(field, value):
    with pytest.raises(ValueError, match=field):
        PlantSettings(**{field: value})


@pytest.mark.slow
def test_no_jsbsim_output_unless_asked(tmp_path):
    code = ("from aircraft.plant import Plant, PlantSettings\n"
            "p = Plant(PlantSettings(jsbsim_output_csv=%r))\n"
            "p.run(p.trim_command, 200)\n"
            "q = Plant()\nq.run(q.trim_command, 200)\n") % str(tmp_path / "asked.csv")
    subprocess.run([sys.executable, "-c", code], cwd=tmp_path, check=True,
                   env={"PYTHONPATH": str(REPO), "PATH": ""})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["asked.csv"]
    lines = (tmp_path / "asked.csv").read_text().splitlines()
    assert len(lines) > 10 and "Time" in lines[0]
