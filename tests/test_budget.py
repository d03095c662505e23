"""The error budget (issue 11 sec. 4): the core's rows and sharing, and ``adcs budget``.

The core: each row is the chain of its own configuration (sharing parts between rows changes
no number), the rows share the noise draws, the ranking is by rms, the IGRF degree table agrees
with ``adcs float32``'s memory. The CLI: the contract's JSON keys, the options, bad input.
"""

import dataclasses
import json

import numpy as np
import pytest

from adcs_cli.core import budget, determine, onboard, tle, world
from adcs_cli.core.errors import AdcsInputError
from adcs_cli.core.propagate import Propagator

from .conftest import assert_input_error

SHORT = ("--span", "2h", "--step", "60")  # 121 epochs: fast, and enough to rank the sources


def _propagator(name):
    s = tle.select_set(tle.parse_tle_text(tle.bundled_sample_text()), name)
    return Propagator(s.line1, s.line2, name=s.name)


@pytest.fixture(scope="module")
def iss():
    return _propagator("ISS")


def _base():
    return world.World(eclipse_model="conical", truth=world.TruthAttitude(mode="tumble"))


# ---------------------------------------------------------------------------------------------
# The core


def test_the_registry_names_every_side_value_and_origin():
    names = [s.name for s in budget.SOURCES]
    assert len(names) == len(set(names))
    sensor_names = {s.name for s in budget.SOURCES} & {s.name for s in _sensor_sources()}
    # Every sensor fault of sensor_errors.SOURCES except the noise, which every row has.
    assert sensor_names == {s.name for s in _sensor_sources()} - {"sun_noise"}
    for source in budget.SOURCES:
        assert source.side in ("world", "onboard") and source.source and source.what
        assert source.realistic != source.off
        # Off is the default of the configuration: no row changes the default chain.
        w, o = budget.configure({source.name: source.off})
        assert (w, o) == (world.World(), onboard.Onboard()), source.name


def _sensor_sources():
    from adcs_cli.core import sensor_errors

    return sensor_errors.SOURCES


def test_plan_is_none_each_source_then_all():
    rows, skipped = budget.plan(available={"sun_ephemeris": "no astropy here"})
    assert rows[0] == budget.Row("none", {}) and rows[-1].source == "all"
    assert [r.source for r in rows[1:-1]] == [
        s.name for s in budget.SOURCES if s.name != "sun_ephemeris"
    ]
    assert skipped == {"sun_ephemeris": "no astropy here"}
    assert "sun_ephemeris" not in rows[-1].settings and len(rows[-1].settings) == len(rows) - 2
    only, _ = budget.plan(values={"albedo": 0.4}, only="albedo")
    assert only == [budget.Row("none", {}), budget.Row("albedo", {"albedo": 0.4}),
                    budget.Row("all", {"albedo": 0.4})]  # fmt: skip


@pytest.mark.parametrize(
    ("name", "value", "fragment"),
    [
        ("nonsense", 1.0, "unknown error source"),
        ("albedo", 1.5, "between 0 and 1"),
        ("albedo", -0.1, "between 0 and 1"),
        ("sun_noise", -0.01, ">= 0"),
        ("mag_noise", -1.0, ">= 0"),
        ("mag_bias", -5.0, ">= 0"),
        ("sun_misalignment", -1.0, ">= 0"),
        ("sun_fov", 95.0, "(0, 90]"),
        ("igrf_degree", 14, "1 to 13"),
        ("igrf_degree", 0, "1 to 13"),
        ("igrf_degree", 7.5, "1 to 13"),
        ("orbit_drift", -2.0, "between 0"),
        ("clock_offset", 1e9, "clock offset"),
        ("sun_ephemeris", "jpl", "almanac, erfa"),
    ],
)
def test_bad_settings(name, value, fragment):
    with pytest.raises(AdcsInputError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        budget.check_setting(name, value)


def test_epochs_are_bounded():
    start = _propagator("ISS").epoch
    assert budget.epochs(start, span_s=600.0, step_s=60.0).size == 11
    for span, step in ((31 * 86400.0, 60.0), (0.0, 1.0), (600.0, 0.0), (600.0, 601.0)):
        with pytest.raises(budget.BudgetInputError):
            budget.epochs(start, span_s=span, step_s=step)
    with pytest.raises(budget.BudgetInputError, match="epochs"):
        budget.epochs(start, span_s=30 * 86400.0, step_s=1.0)


@pytest.fixture(scope="module")
def short_budget(iss):
    """The ISS over 3 hours at 60 s (two eclipses), every source, chunks of 64 epochs."""
    jd = budget.epochs(iss.epoch, span_s=3 * 3600.0, step_s=60.0)
    rows, skipped = budget.plan(available={"sun_ephemeris": "not here"})
    result = budget.run(
        iss, jd, rows, seed=3, base_world=_base(), base_onboard=onboard.Onboard(),
        skipped=skipped, chunk_epochs=64,
    )  # fmt: skip
    return iss, jd, rows, result


def test_each_row_is_the_chain_of_its_own_configuration(short_budget):
    """Sharing parts between rows (the environment, the albedo, the references, the noise
    draws) changes no number: each row equals run_series of its own World and Onboard."""
    iss, jd, rows, result = short_budget
    base = dataclasses.replace(_base(), defects_seed=3)
    for row in rows:
        if row.source not in ("none", "albedo", "sun_misalignment", "igrf_degree", "all"):
            continue
        w, o = budget.configure(row.settings, base_world=base)
        chunks = determine.run_series(
            iss, jd, chunk_epochs=64, world=w, onboard=o, rng=np.random.default_rng(3)
        )
        alone = np.concatenate([c.error_deg for c in chunks])
        np.testing.assert_array_equal(result.columns[row.source]["error_deg"], alone)


def test_rows_share_the_noise_and_are_ranked(short_budget):
    _, jd, _, result = short_budget
    rms = [r.error_rms_deg for r in result.rows[1:-1]]
    assert rms == sorted(rms, reverse=True)
    assert result.rows[0].source == "none" and result.rows[-1].source == "all"
    assert result.dominant == result.rows[1].source
    # Common random numbers: a source of the magnetometer leaves the Sun's decisions alone.
    none, bias = result.columns["none"], result.columns["mag_bias"]
    assert np.array_equal(none["lit"], bias["lit"])
    # The noise-only row: NEES near 3 (the covariance describes the simulated noise), every
    # epoch either solved or decided dark, and the dark ones are the shadow.
    first = result.rows[0]
    assert 2.5 < first.nees_mean < 3.5
    assert first.epochs == jd.size and 0.5 < first.solved_epochs / first.epochs < 0.8
    for row in result.rows:
        expected = np.sqrt(max(row.error_rms_deg**2 - first.error_rms_deg**2, 0.0))
        if row.source != "none":
            assert row.added_rms_deg == pytest.approx(expected)


def test_biases_are_what_the_covariance_does_not_know(short_budget):
    """Albedo and a magnetometer bias raise the NEES past the honest limit; the ADC step of the
    sun sensors (1.4e-5 I_max) changes nothing visible."""
    _, _, _, result = short_budget
    by_name = {r.source: r for r in result.rows}
    assert by_name["albedo"].nees_mean > budget.NEES_HONEST_LIMIT
    assert by_name["mag_bias"].nees_mean > budget.NEES_HONEST_LIMIT
    assert by_name["sun_adc"].error_rms_deg == pytest.approx(by_name["none"].error_rms_deg, 1e-3)
    assert by_name["all"].error_rms_deg > by_name[result.dominant].error_rms_deg * 0.9


def test_shared_parts_are_computed_once_per_chunk(iss, monkeypatch):
    calls = {"environment": 0, "albedo": 0, "references": 0}
    for name, module in (("environment", world), ("earth_albedo", world),
                         ("references", onboard)):  # fmt: skip
        original = getattr(module, name)
        key = {"earth_albedo": "albedo"}.get(name, name)

        def counted(*args, _original=original, _key=key, **kwargs):
            calls[_key] += 1
            return _original(*args, **kwargs)

        monkeypatch.setattr(module, name, counted)
    jd = budget.epochs(iss.epoch, span_s=1800.0, step_s=60.0)
    rows, skipped = budget.plan(available={"sun_ephemeris": "not here"})
    budget.run(iss, jd, rows, seed=0, base_world=_base(), base_onboard=onboard.Onboard(),
               skipped=skipped)  # fmt: skip
    # One chunk: the orbit twice (without and with the along-track error, the latter for its
    # row and for "all"), the albedo twice (ideal faces; misaligned faces in "all"), the
    # references three times (the thesis' models, degree 8, the clock offset) plus "all".
    assert calls == {"environment": 2, "albedo": 2, "references": 4}


def test_the_degree_table_agrees_with_adcs_float32(iss):
    from adcs_cli.core import float32_analysis

    jd = budget.epochs(iss.epoch, span_s=3600.0, step_s=60.0)
    rows = budget.degree_table(
        iss, jd, [1, 8, 13], base_world=_base(), base_onboard=onboard.Onboard()
    )
    assert [r.degree for r in rows] == [1, 8, 13]
    full = rows[-1]
    assert full.field_error_max_nT == 0.0 and full.error_max_deg < 1e-9
    memory = {m["item"]: m["bytes"] for m in float32_analysis.memory_table()}
    assert full.coefficient_bytes == memory["igrf: one 5-year interval + its rate"]
    assert full.flash_bytes == full.coefficient_bytes + memory["igrf: recursion factors"]
    assert full.ram_bytes == memory["igrf: two rows of S, cos/sin(m phi)"]
    # The dipole alone misses thousands of nT; degree 8 tens.
    assert rows[0].field_error_rms_nT > 3000 and 5 < rows[1].field_error_rms_nT < 100
    assert rows[0].error_rms_deg > rows[1].error_rms_deg > full.error_rms_deg
    assert rows[0].field_error_max_nT >= rows[0].field_error_rms_nT


# ---------------------------------------------------------------------------------------------
# The CLI

ROW_KEYS = {
    "source": str, "setting": str, "error_rms_deg": float, "error_p95_deg": float,
    "error_max_deg": float, "nees_mean": float, "trusted_fraction": float,
    "eclipse_decision_error_fraction": float,
}  # fmt: skip


@pytest.fixture(scope="module")
def short_json():
    from typer.testing import CliRunner

    from adcs_cli.cli import app as app_module

    result = CliRunner().invoke(app_module.app, ["budget", *SHORT, "--json"])
    assert result.exit_code == 0, result.stderr
    return json.loads(result.stdout)


def test_cli_json_contract(short_json):
    data = short_json
    rows = data["rows"]
    assert rows[0]["source"] == "none" and rows[-1]["source"] == "all"
    for row in rows:
        for key, kind in ROW_KEYS.items():
            assert isinstance(row[key], kind), (row["source"], key)
    assert data["span"]["epochs"] == 121 and data["span"]["duration_s"] == 7200.0
    assert data["step_s"] == 60.0 and data["seed"] == 0
    assert data["span"]["from"] == "2015-03-02T12:09:17.248032"  # the TLE epoch
    assert data["truth"] == {"mode": "tumble", "rate_deg_s": 1.0}
    assert data["dominant"] == rows[1]["source"] == data["ranking"][0]
    names = {r["source"] for r in rows}
    assert {"albedo", "mag_bias", "igrf_degree", "clock_offset", "orbit_drift"} <= names
    # astropy is a test extra, so the ERFA Sun runs here.
    assert "sun_ephemeris" in names and "ERFA" in data["world_sun"]


def test_cli_text_ranks_and_is_honest_about_the_nees(run_cli):
    result = run_cli("budget", *SHORT, "--only", "albedo")
    assert result.exit_code == 0, result.stderr
    text = " ".join(result.stdout.split())
    fragments = (
        "Error budget", "none (noise)", "Dominant: albedo", "eq. (23)",
        "stops describing the real error", "Stephens", "Eclipse decisions",
    )  # fmt: skip
    for fragment in fragments:
        assert fragment in text, fragment


def test_cli_set_only_and_seed(run_cli):
    a = run_cli("budget", *SHORT, "--only", "mag_bias", "--set", "mag_bias=2000", "--json").json()
    assert [r["source"] for r in a["rows"]] == ["none", "mag_bias", "all"]
    assert a["rows"][1]["setting"] == "2000 nT" and a["rows"][1]["value"] == 2000.0
    b = run_cli("budget", *SHORT, "--only", "mag_bias", "--set", "mag_bias=2000", "--json").json()
    c = run_cli("budget", *SHORT, "--only", "mag_bias", "--set", "mag_bias=2000", "--seed", "1",
                "--json").json()  # fmt: skip
    assert a["rows"] == b["rows"] and a["rows"] != c["rows"]
    quiet = run_cli("budget", *SHORT, "--only", "mag_bias", "--set", "sun_noise=0.005",
                    "--json").json()  # fmt: skip
    assert quiet["baseline"]["sun_noise"] == 0.005
    assert quiet["rows"][0]["error_rms_deg"] < a["rows"][0]["error_rms_deg"]


def test_cli_csv_has_every_run_and_epoch(run_cli, tmp_path):
    out = tmp_path / "budget.csv"
    result = run_cli("budget", *SHORT, "--only", "albedo", "--csv", out)
    assert result.exit_code == 0, result.stderr
    lines = out.read_text().splitlines()
    assert lines[0] == "source,time_utc,error_deg,nees,trusted,onboard_dark,eclipse_decision_wrong"
    assert len(lines) == 1 + 3 * 121
    assert {ln.split(",")[0] for ln in lines[1:]} == {"none", "albedo", "all"}
    stdout = run_cli("budget", *SHORT, "--only", "albedo", "--csv", "-")
    assert stdout.exit_code == 0 and stdout.stdout.splitlines() == lines


def test_cli_plot_writes_a_png(run_cli, tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "budget.png"
    result = run_cli("budget", *SHORT, "--only", "albedo", "--plot", out)
    assert result.exit_code == 0, result.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left


def test_cli_plot_without_matplotlib_is_a_clear_error(run_cli, tmp_path, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "matplotlib" else real(name)
    )
    out = tmp_path / "b.png"
    assert_input_error(run_cli("budget", *SHORT, "--plot", out), "matplotlib", "[validate]")
    assert not out.exists()


def test_cli_without_astropy_skips_the_erfa_sun_and_says_so(run_cli, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "astropy" else real(name)
    )
    data = run_cli("budget", *SHORT, "--only", "sun_ephemeris", "--json").json()
    assert [r["source"] for r in data["rows"]] == ["none", "all"]
    assert data["skipped"][0]["source"] == "sun_ephemeris" and data["world_sun"] == "almanac"
    assert "astropy" in data["skipped"][0]["reason"]
    text = run_cli("budget", *SHORT, "--only", "sun_ephemeris").stdout
    assert "Not run: sun_ephemeris" in text


def test_cli_igrf_degrees(run_cli):
    data = run_cli("budget", *SHORT, "--only", "igrf_degree", "--igrf-degrees", "13,4,8",
                   "--json").json()  # fmt: skip
    degrees = data["igrf_degrees"]
    assert [d["degree"] for d in degrees] == [4, 8, 13]
    assert degrees[-1]["coefficient_bytes"] == 1560 and degrees[-1]["flash_bytes"] == 2860
    text = run_cli("budget", *SHORT, "--only", "igrf_degree", "--igrf-degrees", "4,8").stdout
    assert "The onboard IGRF degree" in text and "64 KB" in text


def test_cli_progress_bar_only_past_a_second(fake_progress):
    import adcs_cli.cli.budget as cli_budget

    shown, clock = fake_progress

    def run(delay):
        def inner(progress):
            for done in range(1, 5):
                clock[0] += delay
                progress(done, 4)
            return "done"

        return inner

    assert cli_budget._run_with_progress(run(0.1)) == "done" and shown == []
    cli_budget._run_with_progress(run(0.6))
    assert shown[-1] == "stopped" and 3 in shown


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("--set", "nonsense=1"), "unknown error source"),
        (("--only", "nonsense"), "unknown error source"),
        (("--set", "sun_noise=-0.01"), ">= 0"),
        (("--set", "mag_bias=-5"), ">= 0"),
        (("--set", "albedo=1.5"), "between 0 and 1"),
        (("--set", "albedo=abc"), "albedo"),
        (("--set", "albedo"), "NAME=VALUE"),
        (("--set", "igrf_degree=14"), "1 to 13"),
        (("--igrf-degrees", "0,8"), "1 to 13"),
        (("--igrf-degrees", "8,14"), "1 to 13"),
        (("--igrf-degrees", "8,x"), "--igrf-degrees"),
        (("--span", "31d"), "30 days"),
        (("--span", "forever"), "--span"),
        (("--step", "0"), "step"),
        (("--step", "-5"), "step"),
        (("--seed", "-1"), "--seed"),
        (("--truth", "spinning"), "--truth"),
        (("--model", "shadowy"), "model"),
        (("--from", "2015-13-01"), "--from"),
        (("--csv", "-", "--json"), "stdout"),
        (("--csv", "/no/such/folder/b.csv"), "folder"),
        (("--sat", "NO SUCH SAT"), "NO SUCH SAT"),
    ],
)
def test_cli_bad_input(run_cli, args, fragment):
    assert_input_error(run_cli("budget", *SHORT, *args), fragment)


def test_cli_a_span_in_the_shadow_says_so(run_cli):
    result = run_cli("budget", "--sat", "ISS", "--span", "10m", "--step", "60", "--only", "albedo")
    assert result.exit_code == 0, result.stderr
    assert "No epoch had a solution" in result.stdout and "Dominant" not in result.stdout
    data = run_cli("budget", "--sat", "ISS", "--span", "10m", "--step", "60", "--json").json()
    assert data["dominant"] is None and data["rows"][0]["error_rms_deg"] is None
    assert data["rows"][0]["trusted_fraction"] == 0.0
