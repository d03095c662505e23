"""``adcs filter``: the JSON and CSV contract, bad input, the teaching text at 80 columns.

The numbers themselves are core/filtering.py's (tests/test_filtering.py); here the command must
hand them on unchanged, in the contract's keys and columns (cli-contract.md), and teach.
"""

import csv
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adcs_cli import lessons
from adcs_cli.cli.tle import load_one
from adcs_cli.core import filtering
from adcs_cli.core.propagate import Propagator
from tests.conftest import assert_input_error, help_examples

ADCS = str(Path(sys.executable).with_name("adcs"))
# An ISS run across an eclipse exit, a short whole eclipse not included: 50 minutes from the
# epoch (in the shadow until 12:48), the gyro at 2 Hz.
SHORT = ("filter", "--sat", "ISS", "--to", "2008-09-20T13:15", "--gyro-hz", "2")
CONTRACT_KEYS = (
    "error_rms_deg", "error_max_deg", "error_rms_eclipse_deg", "error_max_eclipse_deg",
    "nees_mean", "nis_mean", "usable_fraction_svd", "usable_fraction_filter",
    "bias_true_deg_h", "bias_est_deg_h", "reinitialisations", "outliers_rejected",
)  # fmt: skip
CONTRACT_COLUMNS = (
    ["time_utc"]
    + [f"q_true_{c}" for c in "xyzw"]
    + [f"q_est_{c}" for c in "xyzw"]
    + [f"cov_{i}{j}" for i in "123" for j in "123"]
    + ["in_eclipse", "error_deg", "svd_error_deg"]
)


@pytest.fixture(scope="module")
def short_json():
    done = subprocess.run([ADCS, *SHORT, "--json"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_json_is_one_object_with_the_contract_keys(short_json):
    record = json.loads(short_json)
    assert short_json.count("\n") == 1
    for key in CONTRACT_KEYS:
        assert key in record, key
    for key in ("reinitialisations", "outliers_rejected"):
        assert isinstance(record[key], int)
    for key in ("bias_true_deg_h", "bias_est_deg_h", "bias_sigma_deg_h"):
        assert len(record[key]) == 3 and all(isinstance(v, float) for v in record[key])
    for key in CONTRACT_KEYS[:8]:
        assert record[key] is None or isinstance(record[key], float), key
    assert record["vector_epochs"] == 2960 and record["gyro_samples"] == 5919
    assert record["satellite"] == "ISS (ZARYA)" and record["truth"]["mode"] == "nadir"
    assert record["usable_fraction_filter"] >= record["usable_fraction_svd"]


def test_json_numbers_are_the_cores(short_json):
    record = json.loads(short_json)
    element_set = load_one(None, "ISS")
    propagator = Propagator(element_set.line1, element_set.line2, name=element_set.name)
    config = filtering.Config(gyro_hz=2.0, vector_hz=1.0)
    run_span = filtering.span(propagator.epoch, record["duration_s"], config)
    s = filtering.summarise(filtering.run(propagator, run_span, config))
    assert record["error_rms_deg"] == s.error_rms_deg
    assert record["nees_mean"] == s.nees_mean
    assert record["usable_fraction_svd"] == s.usable_fraction_svd
    bias = np.rad2deg(np.asarray(s.bias_est_rad_s)) * 3600.0
    np.testing.assert_allclose(record["bias_est_deg_h"], bias, rtol=1e-15)
    # The ISS run starts in the eclipse it cannot see through (no SVD there yet): the
    # filter's eclipse error is null, not zero, and the cut eclipse is listed as such.
    assert record["error_rms_eclipse_deg"] is None
    assert [e["complete"] for e in record["eclipses"]] == [False]


def test_csv_has_the_contract_columns_and_a_row_per_vector_epoch(run_cli, tmp_path):
    target = tmp_path / "run.csv"
    result = run_cli(*SHORT, "--csv", target, "--json")
    assert result.exit_code == 0, result.stderr
    record = result.json()
    rows = list(csv.DictReader(io.StringIO(target.read_text())))
    header = target.read_text().splitlines()[0].split(",")
    assert header[: len(CONTRACT_COLUMNS)] == CONTRACT_COLUMNS
    assert len(rows) == record["vector_epochs"]
    assert (
        rows[0]["time_utc"] == record["from"]
        and rows[-1]["time_utc"] == "2008-09-20T13:14:59.104192"
    )
    waiting = [r for r in rows if r["q_est_w"] == ""]  # before the first trusted SVD: empty
    assert waiting and all(r["in_eclipse"] == "1" for r in waiting)
    started = [r for r in rows if r["q_est_w"] != ""]
    cov = np.array([[float(r[f"cov_{i}{j}"]) for i in "123" for j in "123"] for r in started])
    cov = cov.reshape(-1, 3, 3)
    np.testing.assert_array_equal(cov, np.swapaxes(cov, 1, 2))  # symmetric, rad^2
    assert np.all(np.linalg.eigvalsh(cov) > 0.0)
    errors = np.array([float(r["error_deg"]) for r in started])
    sunlit = np.array([r["in_eclipse"] == "0" for r in started])
    rms = math.sqrt(np.mean(errors[sunlit] ** 2))
    assert rms == pytest.approx(record["error_rms_deg"], rel=1e-5)  # printed to 1e-6 deg
    assert {r["in_eclipse"] for r in rows} == {"0", "1"}
    assert all(r["svd_error_deg"] == "" for r in rows if r["in_eclipse"] == "1")


def test_csv_dash_writes_only_the_csv(run_cli):
    result = run_cli("filter", "--sat", "ISS", "--gyro-hz", "1", "--to", "2008-09-20T12:30",
                     "--csv", "-")  # fmt: skip
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].startswith("time_utc,q_true_x,") and len(lines) == 1 + 260


# --- bad input -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (("--gyro-hz", "0"), ("--gyro-hz", "not a rate")),
        (("--gyro-hz", "-10"), ("--gyro-hz", "not a rate")),
        (("--vector-hz", "0"), ("--vector-hz", "not a rate")),
        (("--vector-hz", "-1"), ("--vector-hz", "not a rate")),
        (("--vector-hz", "20"), ("--vector-hz", "above the gyro rate")),
        (("--vector-hz", "3"), ("--vector-hz", "does not divide")),
        (("--gyro-hz", "5000"), ("--gyro-hz", "outside the range")),
        (("--to", "2008-09-28T12:30"), ("--from/--to", "more than 6,048,000", "7 days at 10 Hz")),
        (("--to", "2008-09-20T12:00"), ("--to must be after",)),
        (("--arw-deg-sqrt-h", "-1"), ("--arw-deg-sqrt-h", "outside the range")),
        (("--arw-deg-sqrt-h", "nan"), ("--arw-deg-sqrt-h", "not finite")),
        (("--rrw-deg-h-sqrt-h", "-0.5"), ("--rrw-deg-h-sqrt-h", "outside the range")),
        (("--rrw-deg-h-sqrt-h", "NaN"), ("--rrw-deg-h-sqrt-h", "not finite")),
        (("--bias-deg-s", "-3"), ("--bias-deg-s", "outside the range")),
        (("--lsb-deg-s", "nan"), ("--lsb-deg-s", "not finite")),
        (("--range-deg-s", "0"), ("--range-deg-s", "positive")),
        (("--truth", "tumble", "--rate-deg-s", "0,310,0"), ("--range-deg-s", "range of +-300")),
        (("--truth", "tumble", "--rate-deg-s", "50,0,0", "--range-deg-s", "40"),
         ("--rate-deg-s", "50.0 deg/s")),
        (("--truth", "tumble", "--rate-deg-s", "0,0,0"), ("--rate-deg-s", "use fixed")),
        (("--truth", "rigid", "--rate-deg-s", "300,300,0"), ("--rate-deg-s", "above 360")),
        # Found by the fuzz test: the length of this rate overflowed (a numpy warning, "inf").
        (("--truth", "tumble", "--rate-deg-s", "0,0,1.3407807929942597e+154"),
         ("--rate-deg-s", "1.34078e+154 deg/s is above 360")),
        (("--truth", "spin"), ("--truth", "spin")),
        (("--truth", "fixed", "--rate-deg-s", "1,0,0"), ("--rate-deg-s needs",)),
        (("--inertia-kg-m2", "1,1,1"), ("--inertia-kg-m2 needs --truth rigid",)),
        (("--truth", "rigid", "--inertia-kg-m2", "1,1,3"), ("--inertia-kg-m2", "triangle")),
        (("--truth", "rigid", "--inertia-kg-m2", "1,-1,1"), ("--inertia-kg-m2", "above 0")),
        (("--seed", "-1"), ("--seed",)),
        (("--gyro-hz", "١٠"), ("--gyro-hz", "ASCII digits")),
        (("--csv", "-", "--json"), ("--csv -", "--json")),
        (("--from", "2035-01-01"), ("--from", "IGRF-14")),
    ],
)  # fmt: skip
def test_bad_input_is_one_error_line(run_cli, args, fragments):
    assert_input_error(run_cli("filter", "--sat", "ISS", *args), *fragments)


def test_a_failed_run_leaves_no_csv(run_cli, tmp_path):
    target = tmp_path / "run.csv"
    assert_input_error(run_cli("filter", "--vector-hz", "3", "--csv", target), "--vector-hz")
    assert list(tmp_path.iterdir()) == []


# --- the teaching text ---------------------------------------------------------------------


def _teach(columns):
    env = {**os.environ, "COLUMNS": str(columns), "NO_COLOR": "1", "TERM": "dumb"}
    done = subprocess.run([ADCS, *SHORT], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.fixture(scope="module")
def text_80():
    return _teach(80)


def test_the_text_fits_80_columns_and_keeps_formulas_whole(text_80):
    lines = text_80.splitlines()
    assert max(len(line.rstrip()) for line in lines) <= 80
    settings = filtering.Config(gyro_hz=2.0).settings
    values = {
        "gate": f"{settings.gate_nis:.1f}", "bound": f"{settings.divergence_nis:.2f}",
        "patience": settings.divergence_patience, "rejections": settings.max_rejections,
        "bias_sigma": f"{settings.initial_bias_sigma_rad_s:.3g} rad/s",
    }  # fmt: skip
    stripped = [line.strip() for line in lines]
    for step in lessons.FILTER_STEPS:
        for formula in step.formulas:
            assert formula.format(**values) in stripped, formula
    for fixed in ("error state x = (dtheta, dbeta),  A_true = (I - [dtheta x]) A(q)",):
        assert fixed in stripped


def test_the_text_uses_a_wider_terminal(text_80):
    wide = _teach(120)
    assert max(len(line.rstrip()) for line in wide.splitlines()) > 100
    assert len(wide.splitlines()) < len(text_80.splitlines())


def test_the_text_teaches_setup_table_eclipses_and_summary(text_80):
    text = " ".join(text_80.split())
    for fragment in (
        lessons.ONE_VECTOR_IS_NOT_ENOUGH,
        "The filter's setup",
        "ADIS16405 data sheet: angle random walk",
        "2 deg/sqrt(h) = 5.818e-04 rad/sqrt(s)",
        "82.8 deg/h/sqrt(h) = 6.692e-06 rad/s^1.5",
        "Over time: 2,960 vector epochs (one row in 124 shown)",
        "Eclipses in the span: 1",
        "filter, sunlit filter, eclipse SVD only",
        "NEES mean",
        "re-initialisations 0",
    ):
        assert fragment in text, fragment
    rows = [line for line in text_80.splitlines() if line[:2] == "12" or line[:2] == "13"]
    assert len(rows) == 24
    assert rows[0].split() == ["12:25:40", "yes", "-", "-", "-", "-", "-", "waiting"]
    last = rows[-1].split()  # sunlit, the filter running: every column has a number
    assert len(last) == 6 and all(float(v.rstrip("?")) >= 0.0 for v in last[1:])


def test_user_text_is_escaped(run_cli, tmp_path):
    element_set = load_one(None, "ISS")
    tle = tmp_path / "odd.tle"
    tle.write_text(f"[bold]ISS[/]\n{element_set.line1}\n{element_set.line2}\n")
    result = run_cli("filter", "--tle", tle, "--to", "2008-09-20T12:27", "--gyro-hz", "1",
                     "--csv", tmp_path / "[red]x.csv")  # fmt: skip
    assert result.exit_code == 0, result.stderr
    assert "[bold]ISS[/]" in result.stdout and "[red]x.csv" in result.stdout


def test_help_ends_with_examples(run_cli):
    result = run_cli("filter", "--help")
    assert result.exit_code == 0
    examples = help_examples(result.stdout)
    assert examples[0].startswith("adcs filter --sat ISS")


def test_a_progress_bar_appears_only_past_a_second(fake_progress):
    import types

    from adcs_cli.cli import filter as cli_filter

    shown, clock = fake_progress  # a clock the chunks advance
    run_span = types.SimpleNamespace(vector_epochs=30)

    def chunks(delay_s):
        for _ in range(3):
            clock[0] += delay_s
            yield types.SimpleNamespace(t_s=np.zeros(10))

    assert len(list(cli_filter._with_progress(chunks(0.1), run_span))) == 3
    assert shown == []
    assert len(list(cli_filter._with_progress(chunks(0.6), run_span))) == 3
    assert shown == [20, 30, "stopped"]
