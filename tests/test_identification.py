"""Noise identification (tuning=identified) recovers a simulated sensor grade's own noise.

The log is simulated with a known grade (conf/sensors); identification sees only the SensorLog's
streams (its truth is used here by the test alone, to state what should come out). Tolerances are
those of the estimators on this log's length, stated per figure: 15 % for white noise read from
hundreds to thousands of samples (the relative std of a std estimate from n samples is 1/√(2n),
≈ 2–5 % here, plus the estimator's bias from the signal), and 3 stated prior stds for biases.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

from fusion_arch.identification import (
    IdentificationSettings,
    allan_random_walks,
    heading_disagreement_terms,
    identify_tuning,
    robust_white_std,
    stationary_intervals,
    structure_walk,
)
from fusion_arch.log import SENSOR_PARAMETERS, SensorLog
from fusion_arch.simulation import simulate
from fusion_arch.tuning import matched_tuning

CONF = Path(__file__).resolve().parents[1] / "conf"


@cache
def _sensors(grade: str):
    return instantiate(OmegaConf.load(CONF / "sensors" / f"{grade}.yaml"))


@cache
def _log(grade: str, seed: int = 7) -> SensorLog:
    """30 s standing, a loop of straights and arcs, 20 s standing, more turning; no magnetic
    disturbance (the compass's noise alone)."""
    spec = OmegaConf.load(CONF / "scenario" / "paper_corridor.yaml")
    spec.name = "identification_loop"
    spec.primitives = [
        {"type": "stop", "duration_s": 30.0},
        {"type": "straight", "distance_m": 4.0, "speed_mps": 0.4},
        {"type": "arc", "radius_m": 1.0, "angle_deg": 180.0, "speed_mps": 0.3},
        {"type": "straight", "distance_m": 4.0, "speed_mps": 0.4},
        {"type": "arc", "radius_m": 0.8, "angle_deg": 180.0, "speed_mps": 0.3},
        {"type": "stop", "duration_s": 20.0},
        {"type": "arc", "radius_m": 1.5, "angle_deg": -270.0, "speed_mps": 0.35},
        {"type": "straight", "distance_m": 3.0, "speed_mps": 0.4},
        {"type": "stop", "duration_s": 5.0},
    ]
    spec.magnetic_environment.dipoles = []
    return simulate(instantiate(spec), _sensors(grade), runs=1, seed=seed)


def _identified(grade: str):
    return identify_tuning(_log(grade))


def test_stationary_segments_are_the_stops() -> None:
    log = _log("mems_2012_white_encoders")
    intervals = stationary_intervals(log.streams["encoders"], 0.01, 2.0, 0.25)
    # three stops of 30 s, 20 s and 5 s; the first starts at the log's start
    assert len(intervals) == 3
    lengths = [t1 - t0 for t0, t1 in intervals]
    assert lengths[0] == pytest.approx(29.5, abs=0.3)
    assert lengths[1] == pytest.approx(19.5, abs=0.6)
    assert lengths[2] == pytest.approx(4.5, abs=0.6)
    truth = log.truth
    for t0, t1 in intervals:
        inside = (truth.t >= t0) & (truth.t <= t1)
        assert np.all(np.abs(truth.v[inside]) < 1e-9)


@pytest.mark.parametrize("grade", ["mems_2012_white_encoders", "mems_modern"])
def test_gyro_and_accelerometer_noise_recovered(grade: str) -> None:
    matched = matched_tuning(_sensors(grade))
    tuning = _identified(grade).tuning
    assert tuning.gyro_noise_density == pytest.approx(matched.gyro_noise_density, rel=0.15)
    assert tuning.accel_noise_density == pytest.approx(matched.accel_noise_density, rel=0.15)


@pytest.mark.parametrize("grade", ["mems_2012_white_encoders", "mems_modern"])
def test_biases_recovered_within_their_stated_prior(grade: str) -> None:
    log = _log(grade)
    tuning = _identified(grade).tuning
    truth = log.truth.sensor_parameters
    for name in ("b_gyro", "b_acc_x", "b_acc_y"):
        prior = tuning.priors[name]
        true_value = float(np.atleast_1d(truth[name])[0])
        # the drifting bias's value at the first stationary segment is what is measured
        track = log.truth.sensor_parameter_tracks.get(name)
        if track is not None:
            true_value = float(np.mean(track[0]))
        assert abs(prior.mean - true_value) <= 3 * prior.std, name
        # and the prior is informative: narrower than the grade's own turn-on prior
        assert prior.std < _sensors(grade).parameter_priors()[name].std, name


def test_vibration_while_moving_is_accelerometer_noise() -> None:
    """White vibration of 0.2 m/s² added to both accelerometer axes while the robot moves (a
    real robot's motors and wheels; the stops stay quiet): the standstill Allan figure cannot see
    it, the lateral residual a_y − v·ω does, and the identified per-sample noise is the total
    √(σ² + 0.2²) within 15 % (the grade's σ alone is 20× smaller)."""
    log = _log("mems_modern")
    acc = log.streams["accelerometer"]
    moving = np.interp(acc.t, log.truth.t, np.abs(log.truth.v)) > 1e-6
    rng = np.random.default_rng(5)
    values = acc.values.copy()
    values[:, moving] += rng.normal(0.0, 0.2, size=values[:, moving].shape)
    shaken = SensorLog(
        streams={
            **log.streams,
            "accelerometer": type(acc)(t=acc.t, values=values, attrs=acc.attrs),
        },
        initial_pose=log.initial_pose,
        nominal_track_width_m=log.nominal_track_width_m,
    )
    quiet = identify_tuning(log).tuning.noise["accelerometer"].per_sample_std
    identified = identify_tuning(shaken)
    std = identified.tuning.noise["accelerometer"].per_sample_std
    grade = float(quiet[0])
    assert grade < 0.2 / 10
    np.testing.assert_allclose(std, np.hypot(grade, 0.2), rtol=0.15)
    assert identified.figures["accel_moving_std_m_per_s2"] == pytest.approx(float(std[0]))


def test_white_encoder_noise_recovered() -> None:
    tuning = _identified("mems_2012_white_encoders").tuning
    assert tuning.encoder_speed_std == pytest.approx(0.008, rel=0.15)  # m/s, the grade's figure


def test_compass_noise_recovered() -> None:
    sensors = _sensors("mems_2012_white_encoders")
    tuning = _identified("mems_2012_white_encoders").tuning
    assert tuning.compass_std == pytest.approx(matched_tuning(sensors).compass_std, rel=0.15)


def test_track_scale_from_gyro_ratio() -> None:
    log = _log("mems_2012_white_encoders", seed=11)
    tuning = identify_tuning(log).tuning
    expected, true_gyro = _raw_track_ratio(log, 1.0)
    # the ratio confounds the gyro's scale error (1 + s_gyro)^±1; 1 % for the rest
    assert abs((1.0 + tuning.priors["s_track"].mean) - expected) <= expected * (
        abs(true_gyro) + 0.01
    )
    assert tuning.priors["s_track"].std >= 0.05


def _raw_track_ratio(log: SensorLog, overstatement: float) -> tuple[float, float]:
    """(1 + s_track) that raw wheel speeds show — the true track scale over the mean wheel scale
    (raw = true / (1 + s)), times how much the encoders overstate turns — and s_gyro."""
    p = {k: float(np.atleast_1d(v)[0]) for k, v in log.truth.sensor_parameters.items()}
    mean_wheel = 1.0 + 0.5 * (p["s_left"] + p["s_right"])
    return overstatement * (1.0 + p["s_track"]) / mean_wheel, p["s_gyro"]


def test_identification_never_reads_truth() -> None:
    log = _log("mems_2012_white_encoders")
    blind = SensorLog(
        streams=log.streams,
        initial_pose=log.initial_pose,
        nominal_track_width_m=log.nominal_track_width_m,
    )
    a = identify_tuning(log)
    b = identify_tuning(blind)
    assert a.figures == b.figures


def _skid_steer(log: SensorLog, noise_m_per_s: float = 0.0) -> SensorLog:
    """``log`` (without truth) with encoders that overstate every turn 3× (a skid steer) and,
    where a wheel moves, white noise of ``noise_m_per_s`` on each wheel speed."""
    enc = log.streams["encoders"]
    v = enc.values.copy()
    mean = 0.5 * (v[..., 0] + v[..., 1])
    half = 0.5 * (v[..., 1] - v[..., 0])
    v[..., 0], v[..., 1] = mean - 3.0 * half, mean + 3.0 * half
    if noise_m_per_s > 0:
        noise = np.random.default_rng(5).normal(0.0, noise_m_per_s, v.shape)
        v += np.where(np.abs(v) > 0, noise, 0.0)
    streams = {**log.streams, "encoders": type(enc)(t=enc.t, values=v, attrs=enc.attrs)}
    return SensorLog(
        streams=streams,
        initial_pose=log.initial_pose,
        nominal_track_width_m=log.nominal_track_width_m,
    )


def test_skid_steer_track_width_identified() -> None:
    """A log whose encoders overstate every turn 3× (a skid steer) gets s_track ≈ 2."""
    log = _log("mems_2012_white_encoders")
    prior = identify_tuning(_skid_steer(log)).tuning.priors["s_track"]
    expected, true_gyro = _raw_track_ratio(log, 3.0)
    assert abs((1.0 + prior.mean) - expected) <= expected * (abs(true_gyro) + 0.01)
    assert prior.std >= 0.25 * 2.0 * 0.95


@pytest.mark.parametrize("noise_m_per_s", [0.3, 1.0])
def test_track_width_is_not_diluted_by_noisy_wheel_speeds(noise_m_per_s: float) -> None:
    """The same skid steer with white noise on each wheel speed (as a wheel controller's jittery
    odometry): the track ratio must come out as without it. Fitting the gyro rate on the noisy
    encoder rate (the regressor with the noise) biased 1 + s_track high, by 0.26 at 0.3 m/s and
    2.6 at 1 m/s per 100 Hz sample here (of 3.14); the gyro as the regressor does not."""
    log = _log("mems_2012_white_encoders")
    prior = identify_tuning(_skid_steer(log, noise_m_per_s)).tuning.priors["s_track"]
    expected, true_gyro = _raw_track_ratio(log, 3.0)
    assert abs((1.0 + prior.mean) - expected) <= expected * (abs(true_gyro) + 0.05)


def test_allan_of_white_noise() -> None:
    rng = np.random.default_rng(3)
    period, density = 0.01, 1e-3
    samples = rng.normal(0.0, density / np.sqrt(period), size=20_000)
    n, k, tau = allan_random_walks([samples], period, 1.0)
    assert n == pytest.approx(density, rel=0.05)
    # white noise alone: the excess over N²/τ is sampling noise, below what σ(τ) itself reads
    assert k < density * np.sqrt(3.0) / tau


def test_allan_of_a_rate_random_walk() -> None:
    rng = np.random.default_rng(5)
    period, density, walk = 0.01, 1e-3, 1e-4  # N [rad/√s], K [rad/s/√s]
    white = rng.normal(0.0, density / np.sqrt(period), size=200_000)
    drift = np.cumsum(rng.normal(0.0, walk * np.sqrt(period), size=white.size))
    n, k, tau = allan_random_walks([white + drift], period, 1.0)
    assert n == pytest.approx(density, rel=0.1)
    assert tau >= 200.0
    assert k == pytest.approx(walk, rel=0.5)  # a few degrees of freedom at the longest τ


def test_robust_white_std_ignores_a_smooth_signal_and_spikes() -> None:
    rng = np.random.default_rng(4)
    t = np.arange(5000) * 0.02
    x = np.sin(0.5 * t) + rng.normal(0.0, 0.01, t.size)
    x[::500] += 5.0
    assert robust_white_std(x) == pytest.approx(0.01, rel=0.1)


def test_settings_refuse_bad_values() -> None:
    with pytest.raises(ValueError, match="stationary_speed_m_per_s"):
        IdentificationSettings(stationary_speed_m_per_s=-1.0)
    with pytest.raises(ValueError, match="unknown identification settings"):
        IdentificationSettings.from_mapping({"stationary_speed": 1.0})


def test_parameter_names_are_known() -> None:
    tuning = _identified("mems_2012_white_encoders").tuning
    assert set(tuning.priors) <= set(SENSOR_PARAMETERS)


def test_wheel_scales_are_not_estimated_without_another_sensor() -> None:
    """A log of wheel speeds alone cannot observe a wheel scale: its prior std is 0."""
    log = _log("mems_2012_white_encoders")
    wheels_only = SensorLog(
        streams={"encoders": log.streams["encoders"]},
        initial_pose=log.initial_pose,
        nominal_track_width_m=log.nominal_track_width_m,
    )
    alone = identify_tuning(wheels_only).tuning
    for name in ("s_left", "s_right", "s_track"):
        assert alone.priors[name].std == 0.0, name
    aided = _identified("mems_2012_white_encoders").tuning
    assert aided.priors["s_left"].std > 0 and aided.priors["s_track"].std > 0


def _gauss_markov_disagreement(deflections_deg: float) -> tuple[np.ndarray, np.ndarray, float]:
    """(t, d, white std): 50 min at 30 Hz of a Gauss–Markov disturbance (σ 2°, T 20 s) plus white
    noise (0.5°), with two one-minute half-sine deflections of ``deflections_deg`` (a parked van)."""
    rng = np.random.default_rng(3)
    dt, correlation, sigma, white = 1.0 / 30.0, 20.0, np.radians(2.0), np.radians(0.5)
    t = np.arange(0.0, 3000.0, dt)
    a = np.exp(-dt / correlation)
    drive = rng.normal(0.0, sigma * np.sqrt(1.0 - a * a), t.size)
    process = np.zeros(t.size)
    for i in range(1, t.size):
        process[i] = a * process[i - 1] + drive[i]
    d = process + rng.normal(0.0, white, t.size)
    for start in (700.0, 2100.0):
        inside = (t >= start) & (t < start + 60.0)
        d[inside] += np.radians(deflections_deg) * np.sin(np.pi * (t[inside] - start) / 60.0)
    return t, d, white


def _sigma_d_deg(t: np.ndarray, d: np.ndarray, white: float, robust: bool) -> float:
    """σ_d [deg] of the Gauss–Markov process the structure function sizes (module doc)."""
    q, tau_d = structure_walk(t, d, white**2, 0.0, robust=robust)
    return float(np.degrees(np.sqrt(q * q * tau_d / (2.0 * 0.9))))


def test_robust_structure_function_sizes_an_intermittent_disturbance_by_its_typical_stretch():
    """A stationary Gauss–Markov disturbance gets the same σ_d from the median as from the mean
    (both within 15 % of the true 2°, 60-odd correlation times); two 30° deflections over 4 % of
    the log inflate the mean's σ_d beyond 2× while the median's stays within 15 %."""
    t, clean, white = _gauss_markov_disagreement(0.0)
    _, deflected, _ = _gauss_markov_disagreement(30.0)
    assert _sigma_d_deg(t, clean, white, robust=False) == pytest.approx(2.0, rel=0.15)
    assert _sigma_d_deg(t, clean, white, robust=True) == pytest.approx(2.0, rel=0.15)
    assert _sigma_d_deg(t, deflected, white, robust=False) > 2.0 * 2.0
    assert _sigma_d_deg(t, deflected, white, robust=True) == pytest.approx(2.0, rel=0.15)


def _heading_disagreement(
    seed: int, walk: float, disturbance_deg: float, bias: float = 0.0
) -> tuple[np.ndarray, np.ndarray, float]:
    """(t, d, white std): 10 min at 30 Hz of compass − integrated gyro — the integral of a gyro
    bias random walk ``walk`` [rad/s/√s] from a start bias missed by ``bias`` [rad/s], a
    Gauss–Markov compass disturbance (σ ``disturbance_deg``, T 20 s) and 0.5° of white compass
    noise."""
    rng = np.random.default_rng(seed)
    dt, white, correlation_s = 1.0 / 30.0, np.radians(0.5), 20.0
    t = np.arange(0.0, 600.0, dt)
    drift = bias + walk * np.sqrt(dt) * np.cumsum(rng.normal(size=t.size))
    a, sigma = np.exp(-dt / correlation_s), np.radians(disturbance_deg)
    drive = rng.normal(0.0, sigma * np.sqrt(1.0 - a * a), t.size)
    process = np.zeros(t.size)
    process[0] = rng.normal(0.0, sigma)
    for i in range(1, t.size):
        process[i] = a * process[i - 1] + drive[i]
    return t, np.cumsum(drift * dt) + process + rng.normal(0.0, white, t.size), white


def _terms(seed: int, walk: float, disturbance_deg: float, bias: float = 0.0):
    """(the K bound [rad/s/√s] with σ_b0 = ``bias``, σ_d [deg]) from one such disagreement."""
    t, d, white = _heading_disagreement(seed, walk, disturbance_deg, bias)
    terms = heading_disagreement_terms(t, d, white**2, 0.0)
    return terms.gyro_walk_bound(bias), float(np.degrees(terms.disturbance_std))


def test_heading_disagreement_tells_a_drifting_gyro_from_a_compass_disturbance() -> None:
    """Eight 10-minute logs of each kind. A drifting gyro (K = 5e-5 rad/s/√s, the held-out-like
    grade's) under a clean compass is not read as a compass disturbance of a parked car's size
    (σ_d < 1° in each; the structure function read as one saturating disturbance,
    ``structure_walk``, gave 5–10° on ``parking_lot_tour`` without parked cars) and its K is seen
    (the bound at least 0.4 K in each, the median within 2× of K). A compass disturbance (σ_d 2°,
    T 20 s) under a steady gyro is sized (median σ_d within 25 % of 2°) and not read as gyro
    drift (median K bound below a third of the drifting gyro's). A start bias missed by
    3e-4 rad/s and known to be that uncertain, with no walk, is not read as one (the bound
    below 1e-5 in each: read about zero instead of about the median, D(τ) had made it
    1.4e-5–1.2e-4 for misses of 1e-4–1e-3)."""
    k_true = 5e-5
    drifting = np.array([_terms(seed, k_true, 0.0) for seed in range(8)])
    disturbed = np.array([_terms(seed, 0.0, 2.0) for seed in range(8)])
    missed = np.array([_terms(seed, 0.0, 0.0, bias=3e-4) for seed in range(8)])
    assert np.all(drifting[:, 1] < 1.0)
    assert np.all(drifting[:, 0] >= 0.4 * k_true)
    assert 0.5 * k_true <= np.median(drifting[:, 0]) <= 2.0 * k_true
    assert np.median(disturbed[:, 1]) == pytest.approx(2.0, rel=0.25)
    assert np.median(disturbed[:, 0]) < np.median(drifting[:, 0]) / 3.0
    assert np.all(missed[:, 0] < 1e-5)
