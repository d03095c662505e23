"""Shared test fixtures: the CLI runner and strict, offline reference libraries."""

import datetime as _dt
import json

import pytest
from typer.testing import CliRunner

# Reference data must come from what is installed: never download during tests.
try:
    from astropy.utils import iers

    iers.conf.auto_download = False
    iers.conf.auto_max_age = None
except ImportError:  # astropy is a test extra; tests that need it import it themselves
    pass

FIXED_NOW = _dt.datetime(2024, 7, 12, 12, 0, 0)


class CliResult:
    """What one ``adcs`` invocation did: exit code, stdout, stderr."""

    def __init__(self, result):
        self.exit_code = result.exit_code
        self.stdout = result.stdout
        self.stderr = result.stderr
        self.exception = result.exception

    def json(self):
        """The single JSON object on stdout (fails the test if there is anything else)."""
        return json.loads(self.stdout)


@pytest.fixture
def run_cli(monkeypatch):
    """Run ``adcs ARGS...`` in-process; ``now`` is frozen at :data:`FIXED_NOW`."""
    from adcs_cli.cli import app as app_module
    from adcs_cli.cli import common

    monkeypatch.setattr(common, "utc_now", lambda: FIXED_NOW)
    runner = CliRunner()

    def run(*args, input=None):
        result = runner.invoke(app_module.app, [str(a) for a in args], input=input)
        return CliResult(result)

    return run


@pytest.fixture
def fake_progress(monkeypatch):
    """A progress bar that records what it is told, and a clock that the test advances.

    Returns ``(shown, clock)``: ``shown`` lists each ``update``'s count and "stopped";
    ``clock[0]`` is what ``time.perf_counter`` returns. Every command starts its bar through
    ``adcs_cli.cli.determine._start_progress``.
    """
    shown, clock = [], [0.0]

    class FakeProgress:
        def update(self, task, completed):
            shown.append(completed)

        def stop(self):
            shown.append("stopped")

    monkeypatch.setattr("adcs_cli.cli.determine._start_progress", lambda n: (FakeProgress(), 0))
    monkeypatch.setattr("time.perf_counter", lambda: clock[0])
    return shown, clock


def assert_input_error(result, *fragments):
    """The contract for bad input: exit 2, one ``error:`` line, no traceback, empty stdout."""
    assert result.exit_code == 2, (result.exit_code, result.stdout, result.stderr)
    assert result.stdout == "", result.stdout
    lines = [ln for ln in result.stderr.splitlines() if not ln.startswith("warning:")]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment.lower() in lines[0].lower(), (fragment, lines[0])


def help_examples(stdout):
    """The example lines at the end of a command's ``--help`` (after its "Examples:" line)."""
    lines = [ln.strip() for ln in stdout.splitlines() if ln.strip()]
    assert "Examples:" in lines, stdout
    return lines[lines.index("Examples:") + 1 :]


@pytest.fixture(scope="session", autouse=True)
def _nothing_written_into_the_checkout():
    """No test leaves a file in the repository's top folder (a fuzzed --csv name, say)."""
    import os
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]

    def listing():
        return {
            name
            for name in os.listdir(repo)
            if not (name.startswith(".") or name.endswith(".egg-info") or name == "build")
        }

    before = listing()
    yield
    assert listing() == before, f"files written into the checkout: {listing() - before}"
