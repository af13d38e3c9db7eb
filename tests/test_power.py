"""Power, radio rate and harvest speed of a sensor set (placement.power), and their study-file keys."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from placement.config import parse_config
from placement.errors import ConfigError
from placement.power import DEFAULT_HARVEST_UW, harvest_speed_kmh, power_uW, radio_kbps
from placement.robustness import revolutions_per_s, update_hz
from placement.sensors import Placement, SensorSet, SensorType, default_catalog, measure, parse_rate_suffix

CAT = default_catalog()

# Set 1: one accelerometer reading radial and lateral, always on (duty 1.0), at the catalog rate.
ACC = SensorSet((Placement("sidewall_r", "accelerometer", (1, 3), 1),))
# Set 2: duty-gated: two 2-axis strain gauges at the crown (gated ±30°) and one displacement probe.
GATED = SensorSet((Placement("crown", "strain_gauge", (1, 2), 2), Placement("sidewall_l", "displacement", (3,), 1)))


def test_catalog_power_figures_follow_the_datasheets() -> None:
    acc, sg, disp = CAT["accelerometer"], CAT["strain_gauge"], CAT["displacement"]
    # ADXL373: 19 µA × 2.5 V = 47.5 µW at 2560 Hz, scaled ×(10000/2560) with e = 1.
    assert acc.power_uW == pytest.approx(47.5 * 10_000 / 2560) == pytest.approx(185.546875)
    # 1 kΩ bridge at 1 V: 1²/1000 Ω = 1 mW, + ~1 mW ΣΔ ADC; LDC1612 class: 3 mA × 3.3 V.
    assert sg.power_uW == pytest.approx(2000.0) and disp.power_uW == pytest.approx(9900.0)
    assert (acc.duty, sg.duty, disp.duty) == (1.0, pytest.approx(1 / 6), pytest.approx(1 / 6))
    assert (acc.power_per_axis, sg.power_per_axis, disp.power_per_axis) == (False, True, True)
    assert (acc.bits_per_sample, sg.bits_per_sample, disp.bits_per_sample) == (12, 24, 28)


def test_power_of_two_sets_by_hand() -> None:
    # ACC: 1 sensor × 185.546875 µW (per sensor, not per axis) × duty 1.0 = 185.546875 µW.
    assert power_uW(ACC, CAT) == pytest.approx(185.546875)
    # GATED: strain 2 sensors × 2 axes × 2000 µW × (60/360) = 1333.33 µW;
    #        displacement 1 × 1 axis × 9900 µW × (60/360) = 1650 µW;  total 2983.33 µW.
    assert power_uW(GATED, CAT) == pytest.approx(2 * 2 * 2000 / 6 + 9900 / 6) == pytest.approx(2983.3333333)
    assert power_uW(SensorSet(()), CAT) == 0.0


def test_radio_of_two_sets_by_hand() -> None:
    # raw, ACC: 10000 samples/s × duty 1.0 × 2 axes × 1 sensor × 12 bit = 240000 bit/s = 240 kbit/s,
    # whatever the speed (samples per revolution × revolutions per second = the rate).
    for v in (30.0, 100.0):
        assert radio_kbps(ACC, CAT, v, mode="raw") == pytest.approx(240.0)
    # raw, GATED: strain 5000 × (1/6) × 2 axes × 2 × 24 bit = 80000 bit/s;
    #             displacement 4000 × (1/6) × 1 × 1 × 28 bit = 18666.67 bit/s;  98.667 kbit/s.
    assert radio_kbps(GATED, CAT, 100.0, mode="raw") == pytest.approx(80.0 + 18.6666667)
    # features: 20 features × 32 bit × update rate.  At 100 km/h: 27.778 m/s / (2π · 0.30813 m)
    # = 14.348 rev/s; GATED's least count is 1, so 14.348 estimates/s → 9.182 kbit/s.
    rev = 100 / 3.6 / (2 * math.pi * 0.3081)
    assert radio_kbps(GATED, CAT, 100.0, mode="features", n_features=20) == pytest.approx(20 * 32 * rev / 1000, rel=1e-3)
    assert radio_kbps(GATED, CAT, 100.0, mode="features", n_features=20) == pytest.approx(
        20 * 32 * update_hz(GATED, speed_kmh=100.0) / 1000
    )  # the same update rate as robustness
    # two sensors at every placement pass the patch twice per revolution: twice the rate
    two = SensorSet((Placement("crown", "strain_gauge", (1,), 2),))
    assert radio_kbps(two, CAT, 60.0, mode="features", n_features=5, bits_per_feature=16) == pytest.approx(
        5 * 16 * 2 * revolutions_per_s(60.0) / 1000
    )
    assert radio_kbps(GATED, CAT, 100.0, mode="features", n_features=3, update_hz=10.0) == pytest.approx(3 * 32 * 10 / 1000)
    with pytest.raises(ConfigError, match="^n_features: radio mode 'features' needs"):
        radio_kbps(GATED, CAT, 100.0, mode="features")
    with pytest.raises(ConfigError, match="^radio_mode: must be one of features, raw"):
        radio_kbps(GATED, CAT, 100.0, mode="bursts")  # type: ignore[arg-type]


def test_revolutions_match_robustness() -> None:
    from placement.power import _revolutions_per_s

    for v in (10.0, 70.0, 100.0):
        assert _revolutions_per_s(v) == revolutions_per_s(v)


def test_harvest_curve_interpolation() -> None:
    curve = dict(DEFAULT_HARVEST_UW)  # {30: 50, 60: 150, 100: 300} µW
    # at the curve's points
    assert harvest_speed_kmh(50.0, curve) == pytest.approx(30.0)
    assert harvest_speed_kmh(150.0, curve) == pytest.approx(60.0)
    assert harvest_speed_kmh(300.0, curve) == pytest.approx(100.0)
    # between: 185.55 µW lies on 60→100 km/h: 60 + (185.55 − 150)/(300 − 150) · 40 = 69.48 km/h
    assert harvest_speed_kmh(185.546875, curve) == pytest.approx(60 + 35.546875 / 150 * 40)
    assert harvest_speed_kmh(100.0, curve) == pytest.approx(45.0)  # 30 + 50/100 · 30
    # below the first point: linear from (0 km/h, 0 µW): 20 µW → 30 · 20/50 = 12 km/h
    assert harvest_speed_kmh(20.0, curve) == pytest.approx(12.0)
    assert harvest_speed_kmh(0.0, curve) == 0.0
    # above the last point: never supplied
    assert harvest_speed_kmh(300.001, curve) == math.inf
    assert math.isnan(harvest_speed_kmh(math.nan, curve))
    # a flat stretch: the first speed where the power is reached
    assert harvest_speed_kmh(100.0, {30.0: 100.0, 60.0: 100.0, 90.0: 200.0}) == pytest.approx(30.0)
    # monotone in the power
    powers = np.linspace(0, 300, 61)
    speeds = [harvest_speed_kmh(p, curve) for p in powers]
    assert all(b >= a for a, b in zip(speeds, speeds[1:]))
    # the points are read by ascending speed, whatever their order in the mapping
    assert harvest_speed_kmh(100.0, {100.0: 300.0, 30.0: 50.0, 60.0: 150.0}) == pytest.approx(45.0)
    with pytest.raises(ConfigError, match=r"^harvest_uW: power must not fall as speed rises"):
        harvest_speed_kmh(10.0, {60.0: 10.0, 30.0: 20.0})


@pytest.mark.parametrize("sensor", ["accelerometer", "strain_gauge", "displacement"])
def test_a_lower_rate_costs_no_more_power_and_sends_fewer_raw_bits(sensor: str) -> None:
    full = SensorSet((Placement("crown", sensor, (1, 2), 1),))
    slow = SensorSet((Placement("crown", sensor, (1, 2), 1, CAT[sensor].sample_rate_hz / 4),))
    e = CAT[sensor].power_rate_exponent
    assert power_uW(slow, CAT) == pytest.approx(power_uW(full, CAT) * 0.25**e)
    assert power_uW(slow, CAT) <= power_uW(full, CAT)
    assert radio_kbps(slow, CAT, 100.0, mode="raw") == pytest.approx(radio_kbps(full, CAT, 100.0, mode="raw") / 4)
    # the study-wide rate of a type applies where a placement has none of its own
    assert power_uW(full, CAT, {sensor: CAT[sensor].sample_rate_hz / 4}) == pytest.approx(power_uW(slow, CAT))
    if e > 0:
        assert power_uW(slow, CAT) < power_uW(full, CAT)


def test_at_rate_is_a_real_loss_of_information() -> None:
    # A harmonic above the lower rate's Nyquist frequency survives at the catalog rate only.
    n, spin = 1024, 2 * math.pi * 10.0  # 10 rev/s
    angle = -np.pi + 2 * np.pi * np.arange(n) / n
    clean = np.sin(200 * angle)[None, None, :]  # 2000 Hz at 10 rev/s
    quiet = SensorType("probe", "U", "m", 1.0, 1.0, 0.0, 0.0, 10.0, 10_000.0, power_uW=100.0)

    def measured(sensor: SensorType) -> np.ndarray:
        kw = dict(axes=(1,), spin_rad_s=np.array([spin]), radius_m=np.array([0.3]), angle=angle, rng=np.random.default_rng(0))
        return measure(clean, sensor, **kw).values

    assert np.allclose(measured(quiet), clean)
    slow = quiet.at_rate(2_000.0)  # Nyquist 1000 Hz < 2000 Hz
    assert slow.sample_rate_hz == 2000.0 and slow.power_uW == pytest.approx(20.0)  # e = 1
    assert np.allclose(measured(slow), 0.0, atol=1e-9)
    p = Placement("crown", "accelerometer", (1,), 1, 2_000.0)
    assert p.sensor_type(CAT) == CAT["accelerometer"].at_rate(2_000.0)
    assert Placement("crown", "accelerometer", (1,)).sensor_type(CAT) is CAT["accelerometer"]


def test_rate_override_rescales_power_unless_power_is_given() -> None:
    acc = CAT["accelerometer"]
    half = CAT.with_overrides({"accelerometer": {"sample_rate_hz": 5_000.0}})["accelerometer"]
    assert half.power_uW == pytest.approx(acc.power_uW / 2)
    stated = CAT.with_overrides({"accelerometer": {"sample_rate_hz": 5_000.0, "power_uW": 70.0}})["accelerometer"]
    assert (stated.sample_rate_hz, stated.power_uW) == (5_000.0, 70.0)


def test_key_round_trip_with_and_without_rate() -> None:
    plain = SensorSet((Placement("crown", "accelerometer", (1, 3), 1), Placement("rim_l", "strain_gauge", (2,), 2)))
    assert plain.key == "rim_l:strain_gauge:2x2|crown:accelerometer:13x1"  # unchanged without a rate
    rated = SensorSet((Placement("crown", "accelerometer", (1, 3), 1, 2000.0), Placement("rim_l", "strain_gauge", (2,), 2, 312.5)))
    assert rated.key == "rim_l:strain_gauge:2x2@312.5|crown:accelerometer:13x1@2000"
    for s in (plain, rated):
        back = []
        for token in s.key.split("|"):
            head, rate = parse_rate_suffix(token)
            position, sensor, rest = head.split(":")
            axes, count = rest.split("x")
            back.append(Placement(position, sensor, tuple(int(a) for a in axes), int(count), rate))
        assert SensorSet(tuple(back)) == s and SensorSet(tuple(back)).key == s.key
    assert parse_rate_suffix("crown:accelerometer:13x1") == ("crown:accelerometer:13x1", None)
    odd = Placement("crown", "accelerometer", (1,), 1, 1234.5678901)
    assert parse_rate_suffix(odd.key)[1] == odd.sample_rate_hz  # exact, not rounded
    for bad in ("crown:accelerometer:1x1@", "crown:accelerometer:1x1@fast", "crown:accelerometer:1x1@0", "crown:accelerometer:1x1@-5",
                "crown:accelerometer:1x1@inf", "crown:accelerometer:1x1@2000@3000"):
        with pytest.raises(ConfigError, match="the rate after '@' must be one number of Hz > 0"):
            parse_rate_suffix(bad)
    with pytest.raises(ConfigError, match=r"^crown\.accelerometer: sample_rate_hz must be a finite number > 0"):
        Placement("crown", "accelerometer", (1,), 1, 0.0)


# --------------------------------------------------------------------------- config


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"energy": {"harvest_uW": {30: 50}}}, r"^energy\.harvest_uW: needs at least 2 points"),
        ({"energy": {"harvest_uW": {60: 50, 30: 80}}}, r"^energy\.harvest_uW: power must not fall as speed rises, got 30\.0: 80\.0 then 60\.0: 50\.0"),
        ({"energy": {"harvest_uW": {0: 0, 30: 80}}}, r"^energy\.harvest_uW: speeds must be > 0 km/h"),
        ({"energy": {"harvest_uW": {30: 80, 60: 40}}}, r"^energy\.harvest_uW: power must not fall as speed rises"),
        ({"energy": {"harvest_uW": {30: -1, 60: 40}}}, r"^energy\.harvest_uW: powers must be >= 0"),
        ({"energy": {"radio_mode": "stream"}}, r"^energy\.radio_mode: must be one of 'features' or 'raw'"),
        ({"energy": {"bits_per_feature": 0}}, r"^energy\.bits_per_feature: must be >= 1"),
        ({"sensors": {"strain_gauge": {"duty": 0}}}, r"^sensors\.strain_gauge\.duty: must be > 0"),
        ({"sensors": {"strain_gauge": {"duty": 1.2}}}, r"^sensors\.strain_gauge\.duty: must be <= 1"),
        ({"sensors": {"accelerometer": {"power_uW": -3}}}, r"^sensors\.accelerometer\.power_uW: must be >= 0"),
        ({"sensors": {"accelerometer": {"power_rate_exponent": -1}}}, r"^sensors\.accelerometer\.power_rate_exponent: must be >= 0"),
        ({"sensors": {"accelerometer": {"bits_per_sample": 0}}}, r"^sensors\.accelerometer\.bits_per_sample: must be >= 1"),
        ({"search": {"max_power_uW": 0}}, r"^search\.max_power_uW: must be > 0"),
        ({"search": {"max_radio_kbps": -1}}, r"^search\.max_radio_kbps: must be > 0"),
        ({"search": {"max_harvest_speed_kmh": 0}}, r"^search\.max_harvest_speed_kmh: must be > 0"),
        ({"search": {"objectives": ["cost", "power"]}}, r"^search\.objectives: unknown objective 'power'; did you mean 'power_uW'\?"),
        ({"space": {"sample_rates": {"accelerometer": [5000, 2000]}}}, r"^space\.sample_rates: accelerometer: rates must be Hz in \(0, 100000\], each once, ascending"),
        ({"space": {"sample_rates": {"accelerometer": [2000, 2000]}}}, r"^space\.sample_rates: accelerometer: rates must be Hz"),
        ({"space": {"sample_rates": {"accelerometer": [200000]}}}, r"^space\.sample_rates: accelerometer: rates must be Hz"),
        ({"space": {"sample_rates": {"accelerometer": []}}}, r"^space\.sample_rates: accelerometer: rates must be Hz"),
        ({"space": {"sample_rates": {"accelerometr": [1000]}}}, r"^space\.sample_rates: unknown sensor type 'accelerometr'; did you mean 'accelerometer'\?"),
    ],
)
def test_energy_keys_are_checked_in_one_line(raw: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as info:
        parse_config({"name": "x", **raw}, check_data=False)
    assert "\n" not in str(info.value)


def test_energy_keys_reach_the_catalog_and_objectives() -> None:
    config = parse_config(
        {
            "name": "x",
            "sensors": {"strain_gauge": {"power_uW": 500, "duty": 0.25, "power_rate_exponent": 0.5, "bits_per_sample": 16, "power_per_axis": False}},
            "energy": {"harvest_uW": {20: 10, 80: 400}, "radio_mode": "raw", "bits_per_feature": 16},
            "space": {"sample_rates": {"strain_gauge": [1000, 2500]}},
            "search": {"objectives": ["cost", "mre", "power_uW", "radio_kbps"]},
        },
        check_data=False,
    )
    sg = config.catalog()["strain_gauge"]
    assert (sg.power_uW, sg.duty, sg.power_rate_exponent, sg.bits_per_sample, sg.power_per_axis) == (500.0, 0.25, 0.5, 16, False)
    assert config.energy.harvest_uW == {20.0: 10.0, 80.0: 400.0} and config.energy.radio_mode == "raw"
    assert config.space.sample_rates == {"strain_gauge": [1000.0, 2500.0]}
    assert config.metric_names() == ["cost", "mre", "power_uW", "radio_kbps"]
    assert parse_config({"name": "x"}, check_data=False).energy.harvest_uW == dict(DEFAULT_HARVEST_UW)
    # the study.yaml a run writes (JSON dump: speeds as text, sorted as text) reads back
    dumped = yaml.safe_load(yaml.safe_dump(config.model_dump(mode="json")))
    assert all(isinstance(k, str) for k in dumped["energy"]["harvest_uW"])
    assert parse_config(dumped, check_data=False) == config
    assert list(parse_config({"name": "x", "energy": {"harvest_uW": {"100.0": 3, "30.0": 1}}}, check_data=False).energy.harvest_uW) == [30.0, 100.0]


_SMALL = {"name": "x", "data": {"design": {"name": "paper", "n": 20}}}


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        # least: one 1-axis accelerometer, 185.5 µW at 10 kHz
        ({"search": {"max_power_uW": 100}}, r"^search\.max_power_uW: 100 µW is below the least-power sensor of the space \(one 1-axis accelerometer at rim_l, 185\.5 µW\).*raise it to at least 185\.6"),
        # 185.5 µW is reached at 69.48 km/h on the default curve
        ({"search": {"max_harvest_speed_kmh": 50}}, r"^search\.max_harvest_speed_kmh: .* only at 69\.48 km/h.*raise it to at least 69\.48"),
        # a strain gauge alone: 2000 µW × 1/6 = 333 µW, above the curve's 300 µW
        ({"space": {"types": ["strain_gauge"]}, "search": {"max_harvest_speed_kmh": 100}}, r"^search\.max_harvest_speed_kmh: .* at no speed \(its last point gives 300 µW\)"),
        # features: 1 feature × 32 bit × 14.35 /s = 0.459 kbit/s
        ({"search": {"max_radio_kbps": 0.2}}, r"^search\.max_radio_kbps: 0\.2 kbit/s is below .*0\.4592 kbit/s, radio_mode features"),
        # raw: the least is one 1-axis displacement probe, 4000 × 1/6 × 28 bit = 18.67 kbit/s
        ({"search": {"max_radio_kbps": 5}, "energy": {"radio_mode": "raw"}}, r"^search\.max_radio_kbps: .*one 1-axis displacement at rim_l, 18\.67 kbit/s, radio_mode raw"),
        ({"space": {"types": ["strain_gauge"], "sample_rates": {"accelerometer": [1000]}}}, r"^space\.sample_rates\.accelerometer: type is not in space\.types"),
    ],
)
def test_infeasible_energy_budgets_are_refused_before_the_search(raw: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as info:
        parse_config({**_SMALL, **raw})
    assert "\n" not in str(info.value)


def test_a_budget_met_at_a_lower_searched_rate_is_accepted() -> None:
    # 100 µW refuses the catalog's 10 kHz accelerometer but admits it at 2 kHz (37.1 µW).
    config = parse_config({**_SMALL, "search": {"max_power_uW": 100, "max_harvest_speed_kmh": 30, "max_radio_kbps": 0.46},
                           "space": {"sample_rates": {"accelerometer": [2000, 5000]}}})
    assert config.search.max_power_uW == 100.0
