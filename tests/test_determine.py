"""The whole chain (thesis Figure 12): glue checked against independent references.

Each block has its own reference tests; here the question is whether the blocks are joined
right: the same time, the same frame, the same units from one block to the next.
"""

import numpy as np
import pytest

from adcs_cli.core import determine, igrf, tle
from adcs_cli.core.propagate import Propagator
from adcs_cli.core.sun import sun_position
from adcs_cli.core.vectors import angle_deg

from .conftest import assert_input_error

ONE_ARCSEC_DEG = 1.0 / 3600.0


def _propagator(name):
    sets = tle.parse_tle_text(tle.bundled_sample_text())
    s = tle.select_set(sets, name)
    return Propagator(s.line1, s.line2, name=s.name)


@pytest.fixture(scope="module")
def aausat3():
    return _propagator("AAUSAT3")


def _chain(propagator, jd, **kw):
    kw.setdefault("A_true_body_from_eci", determine.true_attitude())
    kw.setdefault("rng", np.random.default_rng(7))
    return determine.run_chain(propagator, np.atleast_1d(jd), **kw)


def test_noise_free_chain_recovers_the_true_attitude(aausat3):
    jd = aausat3.epoch_jd_utc + np.linspace(0, 0.2, 50)
    chain = _chain(aausat3, jd, noise=determine.Noise(scale=0.0))
    lit = chain.lit
    assert lit.any()
    # Without noise the only error left is float rounding in the sensor models and SVD.
    assert np.nanmax(chain.error_deg[lit]) < 1e-6
    assert np.allclose(chain.q_est_xyzw[lit], chain.q_true_xyzw[lit], atol=1e-8)


def test_the_blocks_share_time_and_frame(aausat3):
    jd = aausat3.epoch_jd_utc + np.array([0.0, 0.05, 0.1])
    chain = _chain(aausat3, jd)
    r = aausat3.state(jd, frame="j2000").r_km
    assert np.allclose(chain.r_j2000_km, r, atol=1e-9)
    # The reference Sun is the satellite-to-Sun direction: within the 0.003 deg parallax of
    # the Earth-to-Sun one, and not equal to it (the satellite position really is used).
    parallax = angle_deg(chain.sun_j2000_unit, sun_position(jd, frame="j2000").unit)
    assert np.all(parallax < 0.003) and np.all(parallax > 0)
    # Sensors measure what the truth predicts: the magnetometer within its noise.
    predicted = np.einsum("nij,nj->ni", chain.A_true_body_from_eci, chain.b_j2000_nT)
    assert np.all(np.abs(chain.mag_body_nT - predicted) < 5 * 200 + 92)


def test_field_in_j2000_matches_ppigrf_rotated_by_erfa(aausat3):
    """b_j2000 against ppigrf (field) and ERFA's IAU 2006/2000A celestial-to-terrestrial matrix.

    Tolerance: 0.5 nT in each component. ppigrf and our IGRF agree to 1e-3 nT; the two frame
    chains (GMST82 + IAU-1980 vs ERA + IAU 2006/2000A, both with UT1 = UTC and no polar motion)
    differ by about 0.05" = 2.4e-7 rad, i.e. 0.01 nT on 45,000 nT. ppigrf's own decimal year
    convention shifts the epoch by up to a day: secular variation of up to ~150 nT/yr gives
    up to 0.4 nT, hence 0.5 nT.
    """
    erfa = pytest.importorskip("erfa")
    ppigrf = pytest.importorskip("ppigrf")
    from adcs_cli.core.julian import datetime_from_jd

    jd = aausat3.epoch_jd_utc + np.array([0.0, 0.3])
    chain = _chain(aausat3, jd)
    for i, t in enumerate(jd):
        r = chain.r_ecef_km[i]
        rr = np.linalg.norm(r)
        theta = np.degrees(np.arccos(r[2] / rr))
        phi = np.degrees(np.arctan2(r[1], r[0]))
        when = datetime_from_jd(t)
        br, bt, bp = (np.asarray(x).ravel()[0] for x in ppigrf.igrf_gc(rr, theta, phi, when))
        th, ph = np.radians(theta), np.radians(phi)
        e_r = np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
        e_t = np.array([np.cos(th) * np.cos(ph), np.cos(th) * np.sin(ph), -np.sin(th)])
        e_p = np.array([-np.sin(ph), np.cos(ph), 0.0])
        b_itrs = br * e_r + bt * e_t + bp * e_p
        tt = t + 67.184 / 86400.0  # TT - UTC from July 2012 to June 2015
        rc2t = erfa.c2t06a(tt, 0.0, t, 0.0, 0.0, 0.0)
        b_gcrs = rc2t.T @ b_itrs
        assert np.max(np.abs(chain.b_j2000_nT[i] - b_gcrs)) < 0.5, (chain.b_j2000_nT[i], b_gcrs)


def test_eclipse_epoch_gives_no_solution():
    iss = _propagator("ISS")
    chain = _chain(iss, iss.epoch_jd_utc)  # the ISS is in the Earth's shadow at its epoch
    assert chain.in_eclipse[0] and not chain.lit[0]
    # Issue 11: the faces keep their dark noise (1 % of I_max, clipped at zero), and the
    # satellite decides it is dark from the readings: |d| at or below 5 sigma of that noise.
    assert np.all(chain.sun_readings[0] < 5 * 0.01) and np.any(chain.sun_readings[0] > 0.0)
    assert np.linalg.norm(chain.sun_difference[0]) <= 5 * 0.01
    assert np.isnan(chain.error_deg[0]) and not chain.trusted[0]
    assert chain.trust_reason[0] == "eclipse" and chain.solution is None


def test_covariance_is_consistent_over_a_series(aausat3):
    """Seeded Monte Carlo over 6,000 sunlit epochs: mean NEES 3 +- 0.15 (3 sigma of the mean:
    the NEES of one epoch is chi-square with 3 dof, variance 6, so the mean's sigma is 0.03)."""
    jd = aausat3.epoch_jd_utc + np.arange(6000) * (10.0 / 86400.0)
    chain = _chain(aausat3, jd, rng=np.random.default_rng(2024))
    nees = determine.nees(chain)
    assert np.isfinite(nees[chain.lit]).all()
    assert abs(np.nanmean(nees) - 3.0) < 0.15


def test_series_is_reproducible_and_chunked(aausat3):
    jd = aausat3.epoch_jd_utc + np.arange(300) * (60.0 / 86400.0)
    options = dict(A_true_body_from_eci=determine.true_attitude())

    def errors(seed):
        chunks = determine.run_series(
            aausat3, jd, chunk_epochs=100, rng=np.random.default_rng(seed), **options
        )
        return np.concatenate([c.error_deg for c in chunks])

    a, b, c = errors(1), errors(1), errors(2)
    assert a.shape == (300,)
    assert np.array_equal(a, b, equal_nan=True)
    assert not np.array_equal(a, c, equal_nan=True)


def test_series_does_not_depend_on_the_chunk_size(aausat3):
    """Each epoch's noise is its own row of draws, so cutting the series anywhere is invisible."""
    jd = aausat3.epoch_jd_utc + np.arange(300) * (60.0 / 86400.0)
    options = dict(A_true_body_from_eci=determine.true_attitude())

    def errors(chunk_epochs):
        chunks = determine.run_series(
            aausat3, jd, chunk_epochs=chunk_epochs, rng=np.random.default_rng(5), **options
        )
        return np.concatenate([c.error_deg for c in chunks])

    whole = _chain(aausat3, jd, rng=np.random.default_rng(5), **options).error_deg
    assert np.isfinite(whole).all()
    assert np.array_equal(errors(100), whole)
    assert np.array_equal(errors(300), whole)
    # An odd chunk size changes the float rounding of the vectorised frame rotations (1e-7 km in
    # r, 6e-10 deg in the error), not the noise; a draw-order bug would show as ~1 deg.
    assert np.allclose(errors(7), whole, rtol=0.0, atol=1e-8)


def _illumination(propagator, jd):
    from adcs_cli.core import eclipse

    r = propagator.state(np.atleast_1d(jd), frame="j2000").r_km
    sun = sun_position(np.atleast_1d(jd), frame="j2000").position_km
    return eclipse.conical(r, sun).illumination


@pytest.fixture(scope="module")
def iss_penumbra():
    """The ISS leaving the Earth's shadow after its epoch, where the Sun is half hidden.

    The conical illumination rises monotonically from 0 to 1 across the exit; a 10 s grid finds
    the crossing, then bisection on (illumination - 0.5) to 1e-6 s.
    """
    iss = _propagator("ISS")
    grid = iss.epoch_jd_utc + np.arange(0, 6000, 10.0) / 86400.0
    light = _illumination(iss, grid)
    assert light[0] == 0.0  # in the umbra at the epoch
    k = int(np.argmax(light >= 0.5))
    lo, hi = grid[k - 1], grid[k]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _illumination(iss, mid)[0] < 0.5 else (lo, mid)
    return iss, 0.5 * (lo + hi)


def test_penumbra_readings_are_scaled_by_the_illumination(iss_penumbra):
    iss, jd = iss_penumbra
    chain = _chain(iss, jd, eclipse_model="conical", noise=determine.Noise(scale=0.0))
    light = chain.illumination[0]
    assert chain.in_eclipse[0] and 0.4 < light < 0.6
    # Independent of the sensor module: each face's cosine, clipped at zero, times the light.
    sun_body = chain.A_true_body_from_eci[0] @ chain.sun_j2000_unit[0]
    cosines = np.array([sun_body, -sun_body]).T.ravel()  # +X -X +Y -Y +Z -Z
    assert np.allclose(chain.sun_readings[0], light * np.maximum(cosines, 0.0), atol=1e-12)
    # Without noise the dimmer Sun still gives the exact attitude (eqs. 13-17 normalise).
    assert chain.lit[0] and chain.error_deg[0] < 1e-6


def test_penumbra_solution_has_a_larger_sun_sigma(iss_penumbra, aausat3):
    iss, jd = iss_penumbra
    chain = _chain(iss, jd, eclipse_model="conical")
    sunlit = _chain(aausat3, aausat3.epoch_jd_utc)
    assert chain.lit[0] and np.isfinite(chain.error_deg[0]) and chain.solution is not None
    # Same noise on half the signal: twice the Sun-vector sigma, so a quarter of the weight.
    # Issue 11: the signal is what the faces measure, |d|, not the true illumination: |d|
    # follows it within the noise of d along s (1.16 % of I_max, here 3 sigma).
    ratio = chain.sigma_sun_rad[0] / sunlit.sigma_sun_rad[0]
    measured = np.linalg.norm(chain.sun_difference[0])
    assert chain.illumination_estimate[0] == measured
    assert ratio == pytest.approx(1.0 / measured, rel=1e-12)
    assert measured == pytest.approx(chain.illumination[0], abs=3 * 0.0116)
    assert chain.trust_reason[0] != "eclipse"


def test_cylindrical_model_has_no_penumbra(iss_penumbra):
    iss, jd = iss_penumbra
    t = jd + np.linspace(-0.01, 0.01, 41)
    chain = _chain(iss, t)
    assert np.array_equal(chain.illumination, np.where(chain.in_eclipse, 0.0, 1.0))
    # Issue 11: only the dark noise in the shadow (below 5 sigma), and decided dark.
    assert np.all(chain.sun_readings[chain.in_eclipse] < 5 * 0.01)
    assert not chain.lit[chain.in_eclipse].any()
    assert np.all(np.isnan(chain.sigma_sun_rad[chain.in_eclipse]))


def test_true_attitude_options():
    from adcs_cli.core.attitude import A_from_q

    q = np.array([0.0, 0.0, np.sin(0.25), np.cos(0.25)])
    assert np.allclose(determine.true_attitude(q_xyzw=q), A_from_q(q))
    A = determine.true_attitude(euler_deg=(0.0, 0.0, 30.0))
    assert np.allclose(A[0], [np.cos(np.radians(30)), np.sin(np.radians(30)), 0.0])
    with pytest.raises(ValueError):
        determine.true_attitude(q_xyzw=q, euler_deg=(1, 2, 3))


def test_igrf_span_error_propagates(aausat3):
    from adcs_cli.core.julian import julian_date

    stale = pytest.warns(UserWarning, match="days from the TLE epoch")
    with stale, pytest.raises(igrf.ModelSpanError):
        _chain(aausat3, float(julian_date(2031, 1, 1)))


# --- CLI ---------------------------------------------------------------------------------

CONTRACT_KEYS = {
    "time_utc": str, "jd": float, "r_eci_km": list, "sun_eci_unit": list, "in_eclipse": bool,
    "b_eci_nT": list, "sun_body_unit": list, "mag_body_nT": list, "q_true_xyzw": list,
    "q_est_xyzw": list, "error_deg": float, "trusted": bool,
}  # fmt: skip


def test_cli_default_run_is_a_full_solution(run_cli):
    result = run_cli("determine", "--json")
    assert result.exit_code == 0, result.stderr
    data = result.json()
    for key, kind in CONTRACT_KEYS.items():
        assert isinstance(data[key], kind), key
    assert data["satellite"] == "AAUSAT3" and data["in_eclipse"] is False
    assert len(data["q_est_xyzw"]) == 4 and data["q_est_xyzw"][3] >= 0
    assert 0.0 < data["error_deg"] < 5.0


def test_cli_teaching_output_lists_every_block(run_cli):
    result = run_cli("determine")
    assert result.exit_code == 0, result.stderr
    for block in ("Julian date", "Sun vector", "SGP4", "Eclipse", "IGRF-14", "True attitude",
                  "Sensors", "Body vectors", "SVD"):  # fmt: skip
        assert block in result.stdout, block
    assert "error against the truth" in result.stdout


def test_cli_eclipse_says_so_and_does_not_pretend(run_cli):
    result = run_cli("determine", "--sat", "ISS", "--json")
    data = result.json()
    assert data["in_eclipse"] is True and data["q_est_xyzw"] is None
    assert data["error_deg"] is None and data["trusted"] is False
    text = run_cli("determine", "--sat", "ISS").stdout
    assert "unobservable" in text and "Kalman" in text


def test_cli_noise_free_and_seeds(run_cli):
    exact = run_cli("determine", "--noise", "0", "--json").json()
    assert exact["error_deg"] < 1e-5
    a = run_cli("determine", "--seed", "1", "--json").json()
    b = run_cli("determine", "--seed", "1", "--json").json()
    c = run_cli("determine", "--seed", "2", "--json").json()
    assert a == b and a["q_est_xyzw"] != c["q_est_xyzw"]


def test_cli_true_attitude_is_used(run_cli):
    data = run_cli("determine", "--true-euler-deg", "0,0,90", "--noise", "0", "--json").json()
    half = np.sqrt(0.5)
    assert np.allclose(data["q_true_xyzw"], [0, 0, half, half], atol=1e-12)
    assert np.allclose(data["q_est_xyzw"], data["q_true_xyzw"], atol=1e-7)
    data = run_cli("determine", "--true-q-xyzw", "0,0,1,1", "--json").json()
    assert np.allclose(data["q_true_xyzw"], [0, 0, half, half], atol=1e-12)


def test_cli_series_csv(run_cli, tmp_path):
    out = tmp_path / "run.csv"
    result = run_cli(
        "determine", "--sat", "ISS", "--from", "2008-09-20T12:00", "--to", "2008-09-20T14:00",
        "--step", "60", "--csv", out,
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    lines = out.read_text().splitlines()
    assert lines[0].startswith("time_utc,jd,in_eclipse,trusted,error_deg")
    assert len(lines) == 1 + 121
    flags = [row.split(",")[2] for row in lines[1:]]
    assert "1" in flags and "0" in flags  # the ISS crosses the shadow in two hours
    assert "NEES mean" in result.stdout and "in eclipse" in result.stdout


def test_cli_series_json_summary(run_cli):
    data = run_cli(
        "determine", "--sat", "ISS", "--from", "2008-09-20T12:00", "--to", "2008-09-20T13:00",
        "--step", "120", "--json",
    ).json()  # fmt: skip
    assert data["summary"]["epochs"] == 31 == len(data["epochs"])
    assert 0 < data["summary"]["eclipse_epochs"] < 31
    dark = [e for e in data["epochs"] if e["in_eclipse"]]
    assert all(e["error_deg"] is None and not e["trusted"] for e in dark)


def test_cli_time_utc_is_the_time_used_with_its_precision(run_cli):
    """To the millisecond, or to the microsecond when the time used has one (issue 10)."""
    import datetime as dt

    # The AAUSAT3 epoch of the bundled TLE, 15061.50644963, worked out from the text itself:
    # 0.50644963 d is 43757.248032 s, and the chain runs at exactly that time.
    epoch = dt.datetime(2015, 1, 1) + dt.timedelta(days=61.50644963 - 1)
    expected = epoch.isoformat(timespec="microseconds")
    assert expected == "2015-03-02T12:09:17.248032"
    assert run_cli("determine", "--json").json()["time_utc"] == expected
    assert expected in run_cli("determine").stdout
    # ... the epoch as `adcs tle parse` prints it
    parsed = run_cli("tle", "parse", "--json").json()["satellites"]
    assert expected == next(s["epoch"] for s in parsed if s["satnum"] == 39087)
    given = run_cli("determine", "--time", "2015-03-02T13:00", "--json").json()
    assert given["time_utc"] == "2015-03-02T13:00:00.000"


def test_cli_json_nulls_in_eclipse_and_numbers_in_sunlight(run_cli):
    dark = run_cli("determine", "--sat", "ISS", "--json").json()
    for key in ("q_est_xyzw", "sun_body_unit", "error_deg", "sigma_deg", "sigma_max_deg"):
        assert dark[key] is None, key
    # Issue 11: the readings in the umbra are the dark noise (below 5 sigma of 1 %), not zero.
    assert dark["illumination"] == 0.0 and max(dark["sun_readings"]) < 0.05
    lit = run_cli("determine", "--json").json()
    assert len(lit["sigma_deg"]) == 3 and all(isinstance(x, float) for x in lit["sigma_deg"])
    assert len(lit["sun_body_unit"]) == 3 and lit["illumination"] == 1.0


@pytest.mark.parametrize("spelling", ["Conical", "CONICAL", " conical "])
def test_cli_model_is_case_insensitive(run_cli, spelling):
    result = run_cli("determine", "--model", spelling, "--json")
    assert result.exit_code == 0, result.stderr
    assert result.json()["eclipse_model"] == "conical"


def test_cli_penumbra_gives_a_solution(run_cli, iss_penumbra):
    from adcs_cli.core.julian import datetime_from_jd

    _, jd = iss_penumbra
    when = datetime_from_jd(jd).isoformat()
    data = run_cli("determine", "--sat", "ISS", "--time", when, "--model", "conical", "--json")
    data = data.json()
    assert data["in_eclipse"] is True and 0.0 < data["illumination"] < 1.0
    assert data["solution"] is True and isinstance(data["error_deg"], float)
    text = run_cli("determine", "--sat", "ISS", "--time", when, "--model", "conical").stdout
    assert "PENUMBRA" in text and "error against the truth" in text


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("--time", "2015-13-01"), "--time"),
        (("--time", "2031-01-01"), "1900"),
        (("--from", "2015-03-02T12:00", "--to", "2015-03-02T11:00"), "after"),
        (("--from", "2015-03-02T12:00"), "--to"),
        (("--from", "2015-03-02", "--to", "2015-03-03", "--step", "-5"), "--step"),
        (("--from", "2015-03-02", "--to", "2016-03-03", "--step", "1"), "epochs"),
        (("--from", "2015-03-02", "--to", "2015-03-03", "--step", "1e-320"), "epochs"),
        (("--seed", "-1"), "--seed"),
        (("--time", "2015-03-02", "--from", "2015-03-02", "--to", "2015-03-03"), "not both"),
        (("--csv", "x.csv"), "--from"),
        (("--true-q-xyzw", "0,0,0,0"), "quaternion"),
        (("--true-q-xyzw", "1,2,3"), "four"),
        (("--true-euler-deg", "1,2"), "three"),
        (("--true-euler-deg", "1,2,3", "--true-q-xyzw", "0,0,0,1"), "not both"),
        (("--noise", "-1"), "noise"),
        (("--noise-sun", "nan"), "noise"),
        (("--model", "shadowy"), "model"),
        (("--max-sigma-deg", "0"), "max-sigma"),
        (("--sat", "NO SUCH SAT"), "NO SUCH SAT"),
        (("--tle", "/no/such/file.tle"), "file.tle"),
    ],
)
def test_cli_bad_input(run_cli, args, fragment):
    assert_input_error(run_cli("determine", *args), fragment)


def test_cli_csv_into_missing_folder_writes_nothing(run_cli, tmp_path):
    target = tmp_path / "nope" / "run.csv"
    result = run_cli(
        "determine", "--from", "2015-03-02T12:00", "--to", "2015-03-02T12:10", "--csv", target
    )
    assert_input_error(result, "folder")
    assert not target.exists()


def test_series_shows_a_progress_bar_only_past_a_second(aausat3, fake_progress):
    """The bar appears once collecting takes more than a second, and never for a quick run."""
    import adcs_cli.cli.determine as cli_determine

    started, clock = fake_progress  # a clock the chunks advance
    jd = aausat3.epoch_jd_utc + np.arange(30) * (60.0 / 86400.0)
    options = dict(A_true_body_from_eci=determine.true_attitude())

    def chunks(delay_s):
        for chain in determine.run_series(
            aausat3, jd, chunk_epochs=10, rng=np.random.default_rng(0), **options
        ):
            clock[0] += delay_s
            yield chain

    cli_determine._run_series_with_progress(chunks(0.1), 30)
    assert started == []
    cli_determine._run_series_with_progress(chunks(0.6), 30)
    assert started[-1] == "stopped" and 30 in started


# --- the world's truth profiles and the onboard decision (issue 11) ------------------------


def test_cli_truth_profiles(run_cli):
    fixed = run_cli("determine", "--time", "2015-03-02T13:00", "--json").json()
    tumble = run_cli(
        "determine", "--time", "2015-03-02T13:00", "--truth", "tumble", "--tumble-deg-s", "2",
        "--json",
    ).json()  # fmt: skip
    nadir = run_cli("determine", "--time", "2015-03-02T13:00", "--truth", "nadir", "--json")
    nadir = nadir.json()
    assert fixed["truth"] == "fixed" and tumble["truth"] == "tumble" and nadir["truth"] == "nadir"
    # 3042.75 s after the epoch at 2 deg/s the body has turned by 6085.5 deg = 325.5 deg.
    from adcs_cli.core.attitude import A_from_q, angle_between_attitudes_deg

    turned = angle_between_attitudes_deg(
        A_from_q(tumble["q_true_xyzw"]), A_from_q(fixed["q_true_xyzw"])
    )
    assert turned == pytest.approx(360.0 - (3042.751968 * 2.0) % 360.0, abs=1e-4)
    # Nadir: body +z toward the Earth's centre.
    z_body = A_from_q(nadir["q_true_xyzw"])[2]
    r = np.asarray(nadir["r_eci_km"])
    assert np.allclose(z_body, -r / np.linalg.norm(r), atol=1e-12)
    assert "tumbling at 2 deg/s" in run_cli("determine", "--truth", "tumble", "--tumble-deg-s",
                                            "2").stdout  # fmt: skip


def test_cli_eclipse_is_decided_from_the_readings(run_cli):
    data = run_cli("determine", "--sat", "ISS", "--json").json()
    assert data["onboard_eclipse"] is True and data["eclipse_decision_wrong"] is False
    assert 0.0 < data["sun_difference_norm"] <= data["dark_threshold"] == pytest.approx(0.05)
    text = run_cli("determine", "--sat", "ISS").stdout
    assert "decided dark" in text and "dark noise" in text


def test_cli_series_reports_the_eclipse_decisions_and_what_the_nees_means(run_cli):
    result = run_cli(
        "determine", "--sat", "ISS", "--from", "2008-09-20T12:00", "--to", "2008-09-20T13:00",
        "--step", "120",
    )  # fmt: skip
    assert "onboard eclipse decisions wrong: 0 of 31" in result.stdout
    text = " ".join(result.stdout.split())  # the console wraps at 80 columns
    assert "matches the simulated sensor noise" in text and "real errors" not in text


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("--truth", "spinning"), "--truth"),
        (("--tumble-deg-s", "2"), "--truth tumble"),
        (("--truth", "tumble", "--tumble-deg-s", "-1"), "--tumble-deg-s"),
        (("--truth", "tumble", "--tumble-deg-s", "1e9"), "--tumble-deg-s"),
        (("--truth", "tumble", "--tumble-deg-s", "fast"), "--tumble-deg-s"),
        (("--truth", "nadir", "--true-euler-deg", "1,2,3"), "nadir"),
    ],
)
def test_cli_bad_truth(run_cli, args, fragment):
    assert_input_error(run_cli("determine", *args), fragment)


@pytest.mark.parametrize(
    ("world_changes", "onboard_changes", "reused"),
    [
        ({}, {}, True),
        ({}, {"clock_offset_s": 1.0}, False),
        ({}, {"igrf_degree": 8}, False),
        ({"along_track_km_per_day": 2.0}, {}, False),
    ],
)
def test_onboard_references_reuse_the_worlds_orbit_only_where_it_is_the_same(
    aausat3, monkeypatch, world_changes, onboard_changes, reused
):
    """The default satellite asks for the world's own orbit and field: computed once, the
    same numbers to the bit as computing them again; any difference computes its own."""
    import dataclasses

    from adcs_cli.core import onboard as onboard_side
    from adcs_cli.core import orbit as orbit_module
    from adcs_cli.core import world as world_side
    from adcs_cli.core.julian import as_utc_jd

    w = dataclasses.replace(world_side.World(), **world_changes)
    o = dataclasses.replace(onboard_side.Onboard(), **onboard_changes)
    jd = as_utc_jd(aausat3.epoch_jd_utc + np.arange(50) * (30.0 / 86400.0))
    env = world_side.environment(w, aausat3, jd, warn_stale=False)
    calls = []
    real = orbit_module.orbit_and_field
    monkeypatch.setattr(
        onboard_side, "orbit_and_field", lambda *a, **k: calls.append(1) or real(*a, **k)
    )
    shared = determine.onboard_references(w, o, aausat3, jd, env)
    assert (not calls) == reused
    monkeypatch.setattr(onboard_side, "orbit_and_field", real)
    fresh = onboard_side.references(o, aausat3, onboard_side.clock(jd, o), warn_stale=False)
    for name in ("r_j2000_km", "r_ecef_km", "b_ecef_nT", "b_j2000_nT", "sun_j2000_unit"):
        np.testing.assert_array_equal(getattr(shared, name), getattr(fresh, name), err_msg=name)
