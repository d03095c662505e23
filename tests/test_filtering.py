"""The filter over a span (core/filtering.py): the world, the gyro, the SVD and the MEKF together.

Checked here: the pieces come from the world and the onboard side unchanged (the truth is the
world's, the SVD column is ``adcs determine``'s chain at the same epochs); noise-free sensors
and an ideal gyro give the truth to rounding through the whole chain; the results do not depend
on the chunking; the summary equals the statistics computed afresh from every epoch; the
eclipses are the world's; bad settings are input errors. The filter's consistency over a Monte
Carlo is tests/test_mekf.py's (a synthetic scenario, 50 runs); one seeded run of the real
chain is checked here against the same bounds where one run can be.
"""

import dataclasses

import numpy as np
import pytest

from adcs_cli.cli.tle import load_one
from adcs_cli.core import determine, eclipse, filtering, gyro, mekf, world
from adcs_cli.core.attitude import A_from_q, angle_between_attitudes_deg
from adcs_cli.core.propagate import Propagator

# Within this of each other, two attitudes are the same to rounding: the quaternion round trip
# (A -> q -> A) and the frame interpolation (within 1e-5 arcsec, frames.interpolated) are the
# only differences; 1e-9 deg is 4e-6 arcsec.
SAME_ATTITUDE_DEG = 1e-9


@pytest.fixture(scope="module")
def iss():
    element_set = load_one(None, "ISS")
    return Propagator(element_set.line1, element_set.line2, name=element_set.name)


def run_all(propagator, config, *, start_s=0.0, duration_s=3000.0, **options):
    run_span = filtering.span(propagator.epoch.plus_seconds(start_s), duration_s, config)
    return filtering.concatenate(filtering.run(propagator, run_span, config, **options))


def quiet_sides():
    return determine.sides(noise=determine.Noise(scale=0.0))


# --- built on the world and the onboard side ---------------------------------------------------


@pytest.mark.parametrize("mode", ["fixed", "tumble", "nadir"])
def test_the_truth_is_the_worlds(iss, mode):
    config = filtering.Config(gyro_hz=2.0, vector_hz=1.0, truth=filtering.Truth(mode=mode))
    e = run_all(iss, config, duration_s=600.0)
    A_world = world.true_attitude(config.world_with_truth, iss, e.jd_utc)
    assert np.max(angle_between_attitudes_deg(A_from_q(e.q_true_xyzw), A_world)) < SAME_ATTITUDE_DEG


def test_the_svd_column_is_the_chain_of_adcs_determine(iss):
    # The same sensor draws (the run's sensor stream) through determine.run_chain at the same
    # epochs: the SVD-only error and trust are the chain's.
    config = filtering.Config(gyro_hz=2.0, vector_hz=1.0, truth=filtering.Truth(mode="tumble"))
    e = run_all(iss, config, start_s=1000.0, duration_s=900.0)
    sensors = np.random.SeedSequence(config.seed).spawn(3)[2]
    chain = determine.run_chain(
        iss, e.jd_utc, rng=np.random.default_rng(sensors), world=config.world_with_truth
    )
    np.testing.assert_array_equal(e.svd_trusted, chain.trusted)
    np.testing.assert_array_equal(e.onboard_dark, ~chain.lit)
    np.testing.assert_array_equal(e.in_eclipse, chain.in_eclipse)
    np.testing.assert_allclose(e.svd_error_deg, chain.error_deg, atol=SAME_ATTITUDE_DEG)
    assert np.any(e.onboard_dark) and np.any(~e.onboard_dark)  # both sides of an eclipse exit


def test_the_gyro_bias_is_farrenkopfs_and_drawn_from_the_turn_on_sigma(iss):
    spec = gyro.GyroSpec(sigma_v_rad_sqrt_s=0.0, sigma_u_rad_s_sqrt_s=0.0, lsb_rad_s=0.0)
    config = filtering.Config(gyro_hz=1.0, vector_hz=1.0, gyro=spec, seed=5)
    e = run_all(iss, config, duration_s=300.0)
    bias_stream = np.random.SeedSequence(5).spawn(3)[1]
    drawn = gyro.draw_initial_bias(spec, np.random.default_rng(bias_stream), 1)[0]
    # No rate random walk: the true bias stays the turn-on bias at every epoch.
    np.testing.assert_array_equal(
        e.bias_true_rad_s, np.broadcast_to(drawn, e.bias_true_rad_s.shape)
    )


# --- exactness and invariance --------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["fixed", "tumble", "nadir", "rigid"])
def test_noise_free_sensors_and_an_ideal_gyro_give_the_truth_to_rounding(iss, mode):
    w, o = quiet_sides()
    config = filtering.Config(
        gyro_hz=2.0, vector_hz=1.0, gyro=gyro.GyroSpec.ideal(), world=w, onboard=o,
        truth=filtering.Truth(mode=mode),
    )  # fmt: skip
    e = run_all(iss, config, start_s=1000.0, duration_s=4000.0)  # an eclipse exit, then sunlight
    assert np.any(e.in_eclipse & e.usable)  # the filter coasts through the end of an eclipse
    # Rounding of ~6000 propagations and ~9000 updates: 1e-11 deg measured, 1e-9 allowed.
    assert np.nanmax(e.error_deg) < SAME_ATTITUDE_DEG
    assert np.nanmax(e.svd_error_deg) < SAME_ATTITUDE_DEG


FIELDS = [f.name for f in dataclasses.fields(filtering.Epochs)]


def differences(a, b):
    out = {}
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        if name == "jd_utc":
            x, y = np.stack([x.day, x.fraction]), np.stack([y.day, y.fraction])
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if x.shape != y.shape:
            out[name] = np.inf
        elif not np.array_equal(x, y, equal_nan=True):
            out[name] = float(np.nanmax(np.abs(x - y)))
    return out


@pytest.mark.parametrize("mode", ["nadir", "rigid"])
def test_the_results_do_not_depend_on_the_chunking(iss, mode):
    config = filtering.Config(gyro_hz=4.0, vector_hz=2.0, truth=filtering.Truth(mode=mode), seed=3)
    whole = run_all(iss, config, start_s=1000.0, duration_s=2500.0, chunk_steps=100_000)
    # Chunks whose vector epochs are each 64 or more take the same frame branch as one batch
    # (frames.interpolated): the same numbers to the bit.
    for chunk_steps in (1000, 4097):
        chunked = run_all(iss, config, start_s=1000.0, duration_s=2500.0, chunk_steps=chunk_steps)
        assert differences(whole, chunked) == {}, chunk_steps
    # Short chunks evaluate the frames exactly instead of interpolating (1e-5 arcsec apart):
    # the same run to rounding, the same decisions.
    short = run_all(iss, config, start_s=1000.0, duration_s=2500.0, chunk_steps=37)
    decisions = ("active", "usable", "started", "sun_rejected", "mag_rejected", "in_eclipse",
                 "onboard_dark", "svd_trusted", "outliers_rejected",
                 "reinitialisations")  # fmt: skip
    for name in decisions:
        np.testing.assert_array_equal(getattr(short, name), getattr(whole, name))
    np.testing.assert_allclose(short.error_deg, whole.error_deg, atol=SAME_ATTITUDE_DEG)
    np.testing.assert_allclose(short.svd_error_deg, whole.svd_error_deg, atol=SAME_ATTITUDE_DEG)


def test_each_chunk_holds_at_most_its_share_of_the_span(iss):
    config = filtering.Config(gyro_hz=10.0, vector_hz=1.0)
    run_span = filtering.span(iss.epoch, 1200.0, config)
    sizes = [e.t_s.size for e in filtering.run(iss, run_span, config, chunk_steps=2000)]
    assert sizes == [201, 200, 200, 200, 200, 200]  # the first has the start epoch too
    assert sum(sizes) == run_span.vector_epochs


# --- the summary, the eclipses ------------------------------------------------------------------


@pytest.fixture(scope="module")
def iss_orbit(iss):
    """Two hours from the ISS epoch (in eclipse at the start), gyro 2 Hz, vectors 1 Hz."""
    config = filtering.Config(gyro_hz=2.0, vector_hz=1.0, seed=1)
    run_span = filtering.span(iss.epoch, 7200.0, config)
    chunks = list(filtering.run(iss, run_span, config, chunk_steps=3000))
    return config, run_span, chunks, filtering.concatenate(chunks)


def rms(values):
    return float(np.sqrt(np.mean(values**2))) if values.size else float("nan")


def test_the_summary_is_the_statistics_of_every_epoch(iss_orbit):
    _, _, chunks, e = iss_orbit
    s = filtering.summarise(chunks)
    sunlit, dark = e.usable & ~e.in_eclipse, e.usable & e.in_eclipse
    relative = 1e-12  # sums gathered chunk by chunk, not in one pass
    assert s.epochs == e.t_s.size and s.eclipse_epochs == np.count_nonzero(e.in_eclipse)
    assert s.error_rms_deg == pytest.approx(rms(e.error_deg[sunlit]), rel=relative)
    assert s.error_max_deg == np.max(e.error_deg[sunlit])
    assert s.error_rms_eclipse_deg == pytest.approx(rms(e.error_deg[dark]), rel=relative)
    assert s.error_max_eclipse_deg == np.max(e.error_deg[dark])
    solved = np.isfinite(e.svd_error_deg)
    assert s.svd_error_rms_deg == pytest.approx(rms(e.svd_error_deg[solved]), rel=relative)
    assert s.nees_mean == pytest.approx(np.mean(e.nees[e.usable]), rel=relative)
    nis = np.concatenate([e.nis_sun[~e.sun_rejected], e.nis_mag[~e.mag_rejected]])
    assert s.nis_mean == pytest.approx(np.nanmean(nis), rel=relative)
    assert s.usable_fraction_svd == np.mean(e.svd_trusted)
    assert s.usable_fraction_filter == np.mean(e.active & ~e.diverged)
    assert s.first_estimate_s == e.t_s[np.argmax(e.active)]
    assert s.outliers_rejected == np.count_nonzero(e.sun_rejected | e.mag_rejected)
    np.testing.assert_array_equal(s.bias_est_rad_s, e.bias_est_rad_s[-1])


def test_the_eclipses_are_the_worlds_shadow(iss, iss_orbit):
    _, run_span, chunks, e = iss_orbit
    s = filtering.summarise(chunks)
    vector_dt = 1.0
    # The ISS starts in the shadow: a first stretch cut by the span, then one whole eclipse.
    assert [r.complete for r in s.eclipses] == [False, True]
    whole = s.eclipses[1]
    # The shadow's own entry and exit (located to 1 ms) lie within one vector step of the
    # stretch's first epoch in the shadow and of the first one after it.
    t0 = run_span.start
    found = eclipse.eclipse_intervals(iss, jd_start=t0, jd_stop=t0.plus_seconds(7200.0))
    entry_s = float(found[1].start_jd_utc.seconds_since(t0))
    exit_s = float(found[1].end_jd_utc.seconds_since(t0))
    assert 0.0 <= whole.start_s - entry_s < vector_dt
    assert 0.0 <= whole.end_s + vector_dt - exit_s < vector_dt
    inside = (e.t_s >= whole.start_s) & (e.t_s <= whole.end_s)
    assert whole.error_max_deg == np.max(e.error_deg[inside])
    assert whole.sigma_max_deg == np.max(e.sigma_deg[inside])


def test_the_filter_covers_the_eclipse_the_svd_cannot(iss_orbit):
    # One seeded run of the real chain. The Monte Carlo of tests/test_mekf.py holds the error
    # inside the 3-sigma ellipsoid in 99 % of the eclipse epochs over 50 runs; one run's
    # eclipse epochs are one correlated excursion (this seed's reaches 13.7 deg, beyond the
    # linearisation's 10 deg), so it is held to 97 % here. A NIS near 2, and the filter usable
    # where the SVD is not.
    _, _, chunks, e = iss_orbit
    s = filtering.summarise(chunks)
    assert s.inside_3sigma_eclipse_fraction >= 0.97
    assert 1.9 < s.nis_mean < 2.1  # 2 +- 5 sigma of the mean of ~7000 chi-square(2) values
    assert s.usable_fraction_filter > s.usable_fraction_svd + 0.2
    assert not np.any(e.svd_trusted & e.in_eclipse)  # no Sun vector in the shadow
    assert np.all(e.usable[e.t_s > s.first_estimate_s])  # and no divergence
    # The sigma grows through the eclipse and falls within a few updates of its exit.
    whole = s.eclipses[1]
    at = {k: np.flatnonzero(e.t_s == t)[0] for k, t in (("in", whole.start_s),
                                                         ("out", whole.end_s))}  # fmt: skip
    assert e.sigma_deg[at["out"]] > 5 * e.sigma_deg[at["in"]]
    assert e.sigma_deg[at["out"] + 5] < 0.3 * e.sigma_deg[at["out"]]
    # The bias estimate ends within 3 sigma of the true bias, per axis.
    miss = np.abs(np.subtract(s.bias_est_rad_s, s.bias_true_rad_s))
    assert np.all(miss < 3.0 * np.asarray(s.bias_sigma_rad_s))


# --- bad settings -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("options", "setting", "fragment"),
    [
        ({"gyro_hz": 0.0}, "gyro_hz", "not a rate"),
        ({"gyro_hz": -10.0}, "gyro_hz", "not a rate"),
        ({"vector_hz": float("nan")}, "vector_hz", "not a rate"),
        ({"gyro_hz": 2000.0}, "gyro_hz", "above 1000"),
        ({"vector_hz": 20.0}, "vector_hz", "above the gyro rate"),
        ({"vector_hz": 3.0}, "vector_hz", "does not divide"),
        ({"truth": filtering.Truth("tumble", (0.0, 0.0, 350.0))}, "range", "range of [+]-300"),
        ({"seed": -1}, "seed", "seed"),
    ],
)
def test_bad_settings_are_input_errors_that_name_the_setting(options, setting, fragment):
    with pytest.raises(filtering.FilterRunError, match=fragment) as caught:
        filtering.Config(**options)
    assert caught.value.setting == setting


@pytest.mark.parametrize(
    ("options", "setting"),
    [
        ({"mode": "spin"}, "truth"),
        ({"mode": "tumble", "rate_body_deg_s": (0.0, 0.0, 0.0)}, "rate"),
        ({"rate_body_deg_s": (0.0, 400.0, 0.0)}, "rate"),
        ({"rate_body_deg_s": (0.0, np.nan, 0.0)}, "rate"),
        ({"mode": "rigid", "inertia_kg_m2": (1.0, 1.0, 3.0)}, "inertia"),
        ({"mode": "rigid", "inertia_kg_m2": (1.0, -1.0, 1.0)}, "inertia"),
    ],
)
def test_bad_truth_profiles_are_input_errors(options, setting):
    with pytest.raises(filtering.FilterRunError) as caught:
        filtering.Truth(**options)
    assert caught.value.setting == setting


def test_a_span_over_a_week_at_10_hz_is_refused(iss):
    config = filtering.Config(gyro_hz=10.0)
    week_s = 7 * 86400.0
    assert filtering.span(iss.epoch, week_s, config).gyro_samples == filtering.MAX_GYRO_SAMPLES
    with pytest.raises(filtering.FilterRunError, match="7 days at 10 Hz"):
        filtering.span(iss.epoch, week_s + 1.0, config)
    with pytest.raises(filtering.FilterRunError, match="shorter than one vector interval"):
        filtering.span(iss.epoch, 0.5, filtering.Config(gyro_hz=10.0, vector_hz=1.0))
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(filtering.FilterRunError):
            filtering.span(iss.epoch, bad, config)


def test_the_peak_rate_bounds_the_rigid_bodys_rate(iss):
    truth = filtering.Truth("rigid", rate_body_deg_s=(2.0, -1.0, 5.0))
    config = filtering.Config(gyro_hz=5.0, vector_hz=1.0, truth=truth)
    run_span = filtering.span(iss.epoch, 200.0, config)
    rigid = filtering._RigidBody(truth)
    _, omega = rigid.motion(np.arange(run_span.gyro_samples + 1) / config.gyro_hz)
    assert np.max(np.abs(np.rad2deg(omega))) <= truth.peak_rate_deg_s
    assert mekf.CHUNK_STEPS == filtering.CHUNK_STEPS


@pytest.mark.slow  # 12 runs of 93 minutes through the whole chain: about 8 s
def test_a_monte_carlo_of_the_chain_stays_inside_3_sigma_through_the_eclipse(iss):
    """The issue's 99 % through eclipse, on the real chain (tests/test_mekf.py: a synthetic one).

    12 seeded runs of the ISS from the end of its first eclipse through the next (93 minutes,
    31 of them in the shadow), nadir pointing, the ADIS16405: the error inside the 3-sigma
    ellipsoid in 99.3 % of the eclipse epochs (measured), no divergence, and the NEES there
    near 3 (3.4: a mean over 12 correlated stretches of 1884 epochs each).
    """
    inside, nees, runs = [], [], 12
    for seed in range(runs):
        config = filtering.Config(gyro_hz=1.0, vector_hz=1.0, seed=seed)
        e = run_all(iss, config, start_s=1400.0, duration_s=5600.0)
        dark = e.in_eclipse & e.usable
        assert dark.sum() == 1884 and e.reinitialisations == 0
        inside.append(np.mean(e.nees[dark] <= filtering.CHI2_3_INSIDE_3SIGMA))
        nees.append(np.mean(e.nees[dark]))
    assert np.mean(inside) >= 0.99
    assert 2.5 < np.mean(nees) < 4.5


def test_the_3_sigma_ellipsoid_is_scipys_chi_square_quantile():
    from scipy import stats

    quantile = stats.chi2.ppf(stats.norm.cdf(3.0) - stats.norm.cdf(-3.0), 3)
    assert quantile == pytest.approx(filtering.CHI2_3_INSIDE_3SIGMA, abs=5e-3)
