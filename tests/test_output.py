"""Issue 9 sec. 2: output conventions, ``adcs tle parse`` of many sets, and an ASCII terminal.

- Output: ``--csv -`` is stdout; files follow the umask (and links and devices are written
  through, issue 8 sec. 8); a sampled table says "one row in N shown"; a warning repeated by
  every chunk is printed once; no stray newline on stderr when it is a pipe.
- ``adcs tle parse``: one line per set beyond six sets (paged on a terminal); ``--sat``.
- Encoding: ``PYTHONIOENCODING=ascii`` or ``LC_ALL=C`` never give a traceback.
"""

import json
import os
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from tests.conftest import assert_input_error

NAME = "ISS (ZARYA)"
L1 = "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927"
L2 = "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537"
SERIES = ("determine", "--from", "2015-03-02T12:00", "--to", "2015-03-02T12:10")
ADCS = str(Path(sys.executable).with_name("adcs"))  # the installed entry point


# --- Output: --csv - and files ------------------------------------------------------------------


def test_csv_dash_writes_the_csv_to_stdout_and_nothing_else(run_cli, tmp_path):
    to_stdout = run_cli(*SERIES, "--csv", "-")
    assert to_stdout.exit_code == 0, to_stdout.stderr
    to_file = tmp_path / "run.csv"
    assert run_cli(*SERIES, "--csv", to_file).exit_code == 0
    assert to_stdout.stdout == to_file.read_text()
    lines = to_stdout.stdout.splitlines()
    assert lines[0].startswith("time_utc,jd,") and len(lines) == 1 + 11
    assert to_stdout.stderr == ""


def test_csv_dash_and_json_cannot_share_stdout(run_cli):
    assert_input_error(run_cli(*SERIES, "--csv", "-", "--json"), "--csv -", "--json")


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_a_new_csv_file_follows_the_umask(run_cli, tmp_path, umask, mode):
    target = tmp_path / "run.csv"
    old = os.umask(umask)
    try:
        result = run_cli(*SERIES, "--csv", target)
    finally:
        os.umask(old)
    assert result.exit_code == 0, result.stderr
    assert stat.S_IMODE(target.stat().st_mode) == mode


def test_an_existing_csv_file_keeps_its_mode(run_cli, tmp_path):
    target = tmp_path / "run.csv"
    target.write_text("old\n")
    target.chmod(0o640)
    assert run_cli(*SERIES, "--csv", target).exit_code == 0
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    assert target.read_text().startswith("time_utc,")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv"]  # no temporary left


def test_a_csv_symlink_is_written_through_and_stays_a_link(run_cli, tmp_path):
    real = tmp_path / "data" / "real.csv"
    real.parent.mkdir()
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    assert run_cli(*SERIES, "--csv", link).exit_code == 0
    assert link.is_symlink() and real.read_text().startswith("time_utc,")


def test_a_csv_pipe_is_written_through(run_cli, tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_text()), daemon=True)
    reader.start()
    result = run_cli(*SERIES, "--csv", fifo)
    reader.join(timeout=30)
    assert result.exit_code == 0, result.stderr
    assert stat.S_ISFIFO(fifo.stat().st_mode)  # still the pipe, not a file put in its place
    assert received and received[0].startswith("time_utc,")


def test_a_csv_device_node_is_written_through_not_replaced(run_cli, tmp_path):
    node = tmp_path / "null"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # a /dev/null of our own
    except PermissionError:
        pytest.skip("creating a device node needs root")
    assert run_cli(*SERIES, "--csv", node).exit_code == 0
    assert stat.S_ISCHR(node.stat().st_mode)


def test_a_failed_series_leaves_no_csv_and_no_stdout(run_cli, tmp_path):
    target = tmp_path / "run.csv"
    result = run_cli("determine", "--from", "2029-12-31T23:00", "--to", "2030-01-02",
                     "--csv", target)  # fmt: skip
    assert_input_error(result, "IGRF-14")
    assert list(tmp_path.iterdir()) == []


def test_a_sampled_table_says_one_row_in_n_without_a_csv(run_cli):
    result = run_cli("determine", "--from", "2015-03-02T12:00", "--to", "2015-03-02T14:00",
                     "--step", "60")  # fmt: skip
    assert result.exit_code == 0, result.stderr
    text = " ".join(result.stdout.split())
    assert "121 epochs every 60 s (one row in 6 shown)" in text
    rows = [ln for ln in result.stdout.splitlines() if ln.startswith("2015-03-02T")]
    assert len(rows) == 21  # rows 0, 6, ..., 120


def test_a_table_with_every_row_says_nothing_about_sampling(run_cli):
    result = run_cli(*SERIES)
    assert "one row in" not in result.stdout


def test_a_series_all_in_eclipse_prints_no_nan(run_cli):
    # The ISS is in the Earth's shadow at its epoch, for half an hour.
    result = run_cli("determine", "--sat", "ISS", "--from", "2008-09-20T12:26",
                     "--to", "2008-09-20T12:30")  # fmt: skip
    assert result.exit_code == 0, result.stderr
    assert "nan" not in result.stdout.lower() and "no epoch of the series had a solution" in (
        " ".join(result.stdout.split())
    )


def test_the_stale_tle_warning_is_printed_once_per_run(run_cli):
    # 17,281 epochs, three chunks, each once warned by SGP4 of the TLE's age.
    result = run_cli("determine", "--from", "2015-04-02T12:00", "--to", "2015-04-03T12:00",
                     "--step", "5", "--json")  # fmt: skip
    assert result.exit_code == 0
    warnings = [ln for ln in result.stderr.splitlines() if ln.startswith("warning:")]
    assert len(warnings) == 1, result.stderr
    assert "32.0 days from the TLE epoch" in warnings[0]  # the span's far end, not a chunk's
    assert len(result.json()["epochs"]) == 17281


def test_no_progress_bar_when_stderr_is_not_a_terminal():
    from adcs_cli.cli import determine

    assert determine._start_progress(10) == (None, None)


@pytest.mark.slow
def test_no_stray_newline_on_stderr_when_piped(tmp_path):
    """The reproduction: a series that takes over a second, stderr a pipe: nothing on it."""
    done = subprocess.run(
        [ADCS, *SERIES[:2], "2015-03-02T12:00", "--to", "2015-03-09T12:00", "--step", "10",
         "--csv", str(tmp_path / "run.csv")],
        capture_output=True, timeout=300, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stderr == b""


# --- adcs tle parse of many sets --------------------------------------------------------------


def catalogue(tmp_path, count):
    path = tmp_path / "many.tle"
    path.write_text(f"{NAME}\n{L1}\n{L2}\n" * (count - 1) + f"{'N' * 24}\n{L1}\n{L2}\n")
    return path


def test_many_sets_give_one_line_each_within_80_columns(run_cli, tmp_path):
    result = run_cli("tle", "parse", catalogue(tmp_path, 40))
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    rows = [ln for ln in lines if "25544" in ln and "2008-09-20 12:25" in ln]
    assert len(rows) == 40
    assert all(len(ln) <= 80 for ln in lines), max(map(len, lines))
    assert "NNNNNNNNNNNNNNNNNNN..." in result.stdout  # long names are cut with '...'
    assert "40 element sets, one line each" in result.stdout and "FILE --sat" in result.stdout
    assert "--sat NAME_OR_NUMBER" in result.stdout
    assert "Table 1" not in result.stdout  # no field tables


def test_six_sets_still_get_their_field_tables(run_cli):
    out = run_cli("tle", "parse").stdout
    assert out.count("Table 1: the fields of TLE line 1") == 6


def test_sat_picks_one_set_for_the_full_tables(run_cli, tmp_path):
    path = catalogue(tmp_path, 40)
    result = run_cli("tle", "parse", path, "--sat", "N" * 24)
    assert result.exit_code == 0, result.stderr
    assert result.stdout.count("Table 1: the fields of TLE line 1") == 1
    assert "input line 118" in result.stdout
    data = run_cli("tle", "parse", path, "--sat", "25544", "--json").json()
    assert [s["name"] for s in data["satellites"]] == [NAME]


def test_sat_that_matches_nothing(run_cli):
    assert_input_error(run_cli("tle", "parse", "--sat", "NOPE"), "--sat", "NOPE", "available")


def test_many_sets_are_paged_on_a_terminal(run_cli, tmp_path, monkeypatch):
    from adcs_cli.cli import tle as cli_tle

    paged = []
    monkeypatch.setattr(cli_tle, "_on_terminal", lambda: True)
    monkeypatch.setattr(cli_tle, "_pager", paged.append)
    result = run_cli("tle", "parse", catalogue(tmp_path, 40))
    assert result.exit_code == 0
    assert len(paged) == 1 and paged[0].count("2008-09-20 12:25") == 40
    assert result.stdout == ""  # shown in the pager only


def test_long_field_tables_are_paged_on_a_terminal(monkeypatch):
    import io

    from rich.console import Console

    from adcs_cli.cli import common
    from adcs_cli.cli import tle as cli_tle

    paged = []
    monkeypatch.setattr(
        common, "console", lambda: Console(file=io.StringIO(), force_terminal=True, height=40)
    )
    monkeypatch.setattr(cli_tle, "_pager", paged.append)
    cli_tle._page(lambda out: out.print("line\n" * 100))
    assert len(paged) == 1 and paged[0].count("line") == 100
    cli_tle._page(lambda out: out.print("short"))
    assert len(paged) == 1  # what fits the screen is printed, not paged


# --- Encoding: an ASCII-only terminal or pipe -------------------------------------------------

TEACHING = [
    ("julian", "2018-03-13T15:21"),
    ("julian", "--jd", "2458191.139583"),
    ("sun", "2018-03-13T15:21", "--r-sat-km", "6778,0,0"),
    ("sunsensor", "--readings", "0.5,0,0,0.3,0.81,0"),
    ("tle", "parse"),
    ("tle", "propagate", "--time", "2008-09-20T12:00"),
    ("eclipse", "--time", "2008-09-20T13:00", "--model", "conical"),
    ("eclipse", "--from", "2008-09-20T12:00", "--to", "2008-09-20T18:00"),
    ("igrf", "--time", "2018-03-13T15:21", "--lat", "59.4", "--lon", "24.7", "--alt-km", "500"),
    ("svd", "--sun-body", "0,-1,0", "--sun-eci", "1,0,0", "--mag-body", "0.6,0,0.8",
     "--mag-eci", "0,0.6,0.8"),
    ("determine",),
    ("filter", "--sat", "ISS", "--gyro-hz", "1", "--to", "2008-09-20T13:00"),
    ("tutorial",),
    ("tutorial", "4"),
    ("tutorial", "7", "--answers"),
    ("--help",),
    ("julian", "٢٠١٨-٠٣-١٣"),  # an error echoing non-ASCII input
]  # fmt: skip


def _run(args, **env):
    environment = {k: v for k, v in os.environ.items() if k not in ("LANG", "LC_ALL")}
    environment.update(env, COLUMNS="100")
    return subprocess.run([ADCS, *args], capture_output=True, env=environment, timeout=300)


@pytest.mark.slow
@pytest.mark.parametrize("args", TEACHING, ids=lambda a: " ".join(a)[:40])
def test_an_ascii_only_output_falls_back_to_ascii(args):
    done = _run(args, PYTHONIOENCODING="ascii")
    assert done.returncode in (0, 2), done.stderr
    assert b"Traceback" not in done.stderr
    assert all(b < 0x80 for b in done.stdout + done.stderr)
    if done.returncode == 0:
        assert done.stdout.strip()


def test_the_ascii_fallback_spells_out_what_it_replaces():
    from adcs_cli.cli.common import _ascii_replace, ascii_fallback

    ascii_fallback()  # registers the handler
    text = "51.6° σ=0.5 10⁻⁴ μ ─ A ᵀ Ü ẑ ٢"
    assert text.encode("ascii", "adcs-ascii") == b"51.6 deg sigma=0.5 10^-4 mu - A ^T U z \\u0662"
    assert callable(_ascii_replace)


@pytest.mark.slow
@pytest.mark.parametrize("args", [("tle", "parse"), ("tutorial", "4"), ("determine",)])
def test_a_c_locale_gives_no_traceback(args):
    done = _run(args, LC_ALL="C")
    assert done.returncode == 0 and b"Traceback" not in done.stderr, done.stderr


def test_json_is_ascii_whatever_the_names(run_cli, tmp_path):
    path = tmp_path / "named.tle"
    path.write_text(f"SAT ÄÖÜ σ\n{L1}\n{L2}\n", encoding="utf-8")
    out = run_cli("tle", "parse", path, "--json").stdout
    assert out.isascii() and json.loads(out)["satellites"][0]["name"] == "SAT ÄÖÜ σ"
