"""Property tests of the CLI contract, one per subcommand, with generated bad (and good) input.

Issue 8 asked for the campaign that found its bugs to become a test. Each subcommand is driven
in-process (typer's CliRunner, as ``run_cli`` does) with arguments drawn by hypothesis: valid
values, edge numbers (1e308, 1e-320, -0.0, nan, inf, a hundred thousand digits), other scripts'
digits, markup, control characters and plain garbage. Every run must keep the contract of
``cli-contract.md``:

- exit status 0 or 2, never a traceback;
- on 2: nothing on stdout, exactly one ``error:`` line (stderr holds only ``error:`` and
  ``warning:`` lines);
- on 0: no ``error:`` line; with ``--json`` exactly one strict JSON object (no NaN, no
  Infinity); without it, teaching text that never says ``nan`` or ``inf``;
- no numpy floating-point warning ("overflow encountered in ...") leaks out.

Campaign size (examples per subcommand, :data:`EXAMPLES`): 3,000 invocations in all, about
80 s on the project's machine (marked ``slow``, kept in the default run); ADCS_FUZZ_SCALE=10
runs 30,000 by hand (about 25 minutes). Options are passed as ``--option=value`` and arguments
after ``--``, so that every draw has the command line's shape and only the values are fuzzed.
"""

import json
import os
import re
import string

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from sgp4 import io as sgp4_io
from typer.testing import CliRunner

from tests.conftest import FIXED_NOW

pytestmark = pytest.mark.slow

# Examples per subcommand in the default run (ADCS_FUZZ_SCALE multiplies them).
EXAMPLES = {
    "julian": 400,
    "sun": 300,
    "sunsensor": 300,
    "svd": 300,
    "igrf": 300,
    "tle parse": 250,
    "tle propagate": 300,
    "eclipse": 250,
    "determine": 200,
    "filter": 60,
    "viz": 250,
    "tutorial": 120,
    "validate": 30,
}
SCALE = int(os.environ.get("ADCS_FUZZ_SCALE", "1"))

L1 = "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927"
L2 = "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537"
SAMPLE_TIMES = ["2008-09-20T12:00", "2015-03-02T13:00", "2018-03-13T15:21", "now"]


# --- running one invocation and checking the contract ------------------------------------------


@pytest.fixture(scope="module")
def cli(tmp_path_factory):
    """``run(*args, input=None)`` in-process, with ``now`` frozen; and a folder for files."""
    from adcs_cli.cli import app as app_module
    from adcs_cli.cli import common

    patch = pytest.MonkeyPatch()
    patch.setattr(common, "utc_now", lambda: FIXED_NOW)
    import adcs_viz.app

    patch.setattr(adcs_viz.app, "App", lambda *a, **k: object())  # never start a server
    patch.setattr(adcs_viz.app, "serve_forever", lambda app, echo: None)
    folder = tmp_path_factory.mktemp("fuzz")
    # Fuzzed file names (a --csv of '-301.0', say) are written into a folder of the test's own,
    # never into the checkout.
    patch.chdir(folder)
    runner = CliRunner()

    def run(*args, input=None):
        return runner.invoke(app_module.app, [str(a) for a in args], input=input)

    run.folder = folder
    yield run
    patch.undo()


def _no_constant(name):
    raise ValueError(f"{name} in JSON output")


NOT_A_NUMBER_WORD = re.compile(r"\b(nan|inf|infinity)\b", re.IGNORECASE)


def check_contract(result, args, *, echoed=""):
    """The contract of cli-contract.md for one invocation (see the module docstring).

    ``echoed`` is other input the output may repeat (a TLE file's text): where the input itself
    says "nan" (a satellite named so), the output may too.
    """
    where = f"adcs {' '.join(map(repr, args))}"[:400]
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        import traceback

        trace = "".join(traceback.format_exception(result.exception))
        raise AssertionError(f"{where}: raised\n{trace}")
    assert result.exit_code in (0, 2), (where, result.exit_code, result.stderr)
    assert "Traceback" not in result.stderr, (where, result.stderr)
    lines = result.stderr.splitlines()
    assert all(ln.startswith(("error: ", "warning: ")) for ln in lines), (where, result.stderr)
    assert "encountered in" not in result.stderr, (where, result.stderr)  # numpy's warnings
    errors = [ln for ln in lines if ln.startswith("error: ")]
    event(f"exit {result.exit_code}")
    if result.exit_code == 2:
        assert result.stdout == "", (where, result.stdout[:300])
        assert len(errors) == 1, (where, result.stderr)
        return
    assert errors == [], (where, result.stderr)
    if "--json" in args:
        data = json.loads(result.stdout, parse_constant=_no_constant)
        assert isinstance(data, dict), where
        assert result.stdout.count("\n") == 1, where  # one object, one line
    elif args[0] != "tutorial" and not NOT_A_NUMBER_WORD.search("\n".join([*args, echoed])):
        # (a chapter's own code may say nan, and so may a name the user gave)
        found = NOT_A_NUMBER_WORD.search(result.stdout)
        assert found is None, (where, result.stdout[max(0, found.start() - 200) : found.end()])


def fuzz(name):
    """Hypothesis settings of one subcommand's property test."""
    return settings(
        max_examples=EXAMPLES[name] * SCALE,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    )


# --- strategies: values a user or a file might give --------------------------------------------

# Text that tends to break things: markup, escapes, other scripts' digits, separators.
NASTY = st.sampled_from(
    [
        "", " ", "-", "--", "nan", "inf", "-inf", "NaN", "1e308", "-1e308", "1e-320", "-0.0",
        "1e400", "0x10", "1_000", "٢٠١٨", "١", "１２", "[/bold]", "[/]", "[link=x]y[/link]",
        "\x1b[31m", "a\nb", "\t", "\x00", "9" * 100_000, "💥", "∞", "½", "²", "1,2", ",,,",
    ]
)  # fmt: skip
NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**30), 10**30).map(str),
    st.sampled_from(["0", "1", "-1", "0.5", "1e-6", "90", "360", "1e6", "6778", "7000"]),
    NASTY,
)
ANY_TEXT = st.one_of(NASTY, st.text(max_size=40), NUMBER_TEXT)


def vector_text(parts=3):
    """Comma-separated numbers (sometimes the wrong count, sometimes garbage)."""
    good = st.lists(NUMBER_TEXT, min_size=parts, max_size=parts).map(",".join)
    wrong = st.lists(NUMBER_TEXT, min_size=0, max_size=parts + 2).map(",".join)
    return st.one_of(good, good, wrong, ANY_TEXT)


TIME_TEXT = st.one_of(
    st.sampled_from(SAMPLE_TIMES),
    st.datetimes().map(lambda t: t.isoformat()),
    st.sampled_from(
        ["9999-12-31T23:59:59.9999999", "9999-12-31T23:59:59.999", "0001-01-01", "1899-12-31",
         "2030-01-01T00:00:01", "1957-10-03", "2018-02-29", "2018-03-13T25:00", "2018-03-13Z",
         "2018-03-13+01:00", "٢٠١٨-٠٣-١٣", "2018-03-13T15:21:00.123456789"]
    ),
    ANY_TEXT,
)  # fmt: skip


def option(name, values):
    """``[]`` or ``['--name=value']``."""
    return st.one_of(st.just([]), values.map(lambda v: [f"--{name}={v}"]))


def flag(name):
    return st.sampled_from([[], [f"--{name}"]])


def joined(*parts):
    """Concatenate lists of arguments drawn from strategies."""
    return st.tuples(*parts).map(lambda lists: [a for part in lists for a in part])


def edit(line, data):
    """A TLE line with a few columns replaced by characters a hand edit would put there."""
    chars = data.draw(st.lists(st.sampled_from(list(string.digits + " .+-ABCU")), max_size=6))
    start = data.draw(st.integers(0, len(line)))
    line = line[:start] + "".join(chars) + line[start + len(chars) :]
    return sgp4_io.fix_checksum(line) if data.draw(st.booleans()) and len(line) >= 69 else line


def tle_text(data):
    """The text of a TLE file: the ISS set as is, edited, with a hostile name, or garbage."""
    kind = data.draw(st.sampled_from(["good", "edited", "named", "garbage", "many"]))
    if kind == "good":
        return f"ISS (ZARYA)\n{L1}\n{L2}\n"
    if kind == "edited":
        return f"{edit(L1, data)}\n{edit(L2, data)}\n"
    if kind == "named":
        return f"{data.draw(ANY_TEXT)[:80]}\n{L1}\n{L2}\n"
    if kind == "many":
        return f"ISS (ZARYA)\n{L1}\n{L2}\n" * data.draw(st.integers(0, 12))
    return data.draw(st.text(max_size=300))


def tle_file(cli, data):
    """A path to a TLE file of :func:`tle_text` (or a path that is not one)."""
    choice = data.draw(st.sampled_from(["file", "file", "missing", "folder", "device"]))
    if choice == "file":
        path = cli.folder / f"fuzz{data.draw(st.integers(0, 9))}.tle"
        raw = tle_text(data).encode("utf-8", "surrogatepass")
        if data.draw(st.booleans()):
            raw = data.draw(st.sampled_from([b"\x00", b"\xff\xfe", b"", b"\xef\xbb\xbf"])) + raw
        path.write_bytes(raw)
        return str(path)
    return {"missing": str(cli.folder / "no-such.tle"), "folder": str(cli.folder),
            "device": "/dev/zero"}[choice]  # fmt: skip


def build(data, fields, *, max_bad=2):
    """``--name=value`` arguments from ``(name, good, bad, required)`` fields.

    Most values are drawn from ``good`` (an optional field is left out half the time) and up
    to ``max_bad`` fields from ``bad``, so that runs reach past the first check.
    """
    bad = set(data.draw(st.lists(st.integers(0, len(fields) - 1), max_size=max_bad)))
    args = []
    for i, (name, good_values, bad_values, required) in enumerate(fields):
        if i in bad:
            args.append(f"--{name}={data.draw(bad_values)}")
        elif required or data.draw(st.booleans()):
            args.append(f"--{name}={data.draw(good_values)}")
    return args


def good(*values):
    return st.sampled_from(values)


def run(cli, args, *, input=None, echoed=""):
    check_contract(cli(*args, input=input), args, echoed=echoed)


# --- one property test per subcommand ------------------------------------------------------------


@fuzz("julian")
@given(data=st.data())
def test_julian(cli, data):
    form = data.draw(st.sampled_from(["time", "jd", "both", "option"]))
    args = ["julian", *data.draw(flag("json"))]
    if form in ("jd", "both"):
        args.append(
            f"--jd={data.draw(st.one_of(good('2458191.139583', '1721425.5'), NUMBER_TEXT))}"
        )
    if form == "option":
        args.append(f"--time={data.draw(TIME_TEXT)}")
    if form in ("time", "both"):
        args += ["--", data.draw(TIME_TEXT)]
    run(cli, args)


@fuzz("sun")
@given(data=st.data())
def test_sun(cli, data):
    fields = [
        ("frame", good("mod", "j2000", "J2000 "), st.sampled_from(["eci", "teme", "x", ""]), False),
        ("r-sat-km", good("6778,0,0", "0,0,7000", "1e5,1e5,0"), vector_text(), False),
    ]
    args = ["sun", *build(data, fields), *data.draw(flag("json"))]
    args += ["--", data.draw(st.one_of(good(*SAMPLE_TIMES), TIME_TEXT))]
    run(cli, args)


@fuzz("sunsensor")
@given(data=st.data())
def test_sunsensor(cli, data):
    value = st.sampled_from(["0", "1", "0.3", "0.81", "1e308", "1.7e308", "1e-320", "5e-324"])
    readings = data.draw(st.one_of(st.lists(value, min_size=6, max_size=6).map(",".join),
                                   vector_text(6)))  # fmt: skip
    run(cli, ["sunsensor", f"--readings={readings}", *data.draw(flag("json"))])


SIGMA = st.one_of(good("0.5", "1", "1e-6", "90", "2.5"), NUMBER_TEXT)


@fuzz("svd")
@given(data=st.data())
def test_svd(cli, data):
    fields = [
        ("sun-body", good("0,-1,0", "0.2,-0.1,0.97", "1e-160,0,0"), vector_text(), True),
        ("sun-eci", good("1,0,0", "1e300,1,0"), vector_text(), True),
        ("mag-body", good("0.6,0,0.8", "0.6,0.1,0.8", "0,-1,0"), vector_text(), True),
        ("mag-eci", good("0,0.6,0.8", "1,0,0"), vector_text(), True),
        ("sigma-sun-deg", SIGMA, NUMBER_TEXT, False),
        ("sigma-mag-deg", SIGMA, NUMBER_TEXT, False),
        ("method", good("svd", "triad", "davenport"), ANY_TEXT, False),
        ("max-sigma-deg", good("5", "0.01", "180"), NUMBER_TEXT, False),
        ("min-angle-deg", good("5", "0", "90"), NUMBER_TEXT, False),
    ]
    run(cli, ["svd", *build(data, fields), *data.draw(flag("json"))])


@fuzz("igrf")
@given(data=st.data())
def test_igrf(cli, data):
    fields = [("time", good("2018-03-13T15:21", "1900-01-01", "2030-01-01"), TIME_TEXT, True)]
    if data.draw(st.booleans()):
        fields += [
            ("lat", good("59.4", "-90", "90", "0"), NUMBER_TEXT, True),
            ("lon", good("24.7", "-180", "360"), NUMBER_TEXT, True),
            ("alt-km", good("500", "-1", "0", "35786", "1e6"), NUMBER_TEXT, True),
        ]
    else:
        fields.append(("r-ecef-km", good("6778,0,0", "0,0,6357", "1e6,0,0"), vector_text(), True))
    fields.append(("degree", good("1", "13", "5"), NUMBER_TEXT, False))
    run(cli, ["igrf", *build(data, fields), *data.draw(flag("json"))])


@fuzz("tle parse")
@given(data=st.data())
def test_tle_parse(cli, data):
    args = ["tle", "parse", *data.draw(joined(option("sat", st.one_of(good("ISS", "25544"),
                                                                        ANY_TEXT)),
                                              flag("json")))]  # fmt: skip
    stdin, echoed = None, ""
    where = data.draw(st.sampled_from(["bundled", "stdin", "file"]))
    if where == "stdin":
        echoed = tle_text(data)
        stdin = echoed.encode("utf-8", "surrogatepass")
        args += ["--", "-"]
    elif where == "file":
        path = tle_file(cli, data)
        echoed = _read(path)
        args += ["--", path]
    run(cli, args, input=stdin, echoed=echoed)


def _read(path):
    try:
        with open(path, "rb") as f:
            return f.read(1 << 16).decode("utf-8", "replace")
    except OSError:
        return ""


def _tle_option(cli, data, name="tle"):
    """``--tle=FILE`` (half the time) and the file's text (what the output may echo)."""
    if not data.draw(st.booleans()):
        return [], ""
    path = tle_file(cli, data)
    return [f"--{name}={path}"], _read(path)


SAT = st.one_of(good("5", "25544", "AAUSAT3", "A0000", "iss", "ISS (ZARYA)"), ANY_TEXT)


@fuzz("tle propagate")
@given(data=st.data())
def test_tle_propagate(cli, data):
    fields = [
        ("time", good("2008-09-20T12:00", "2015-03-02T13:00", "now"), TIME_TEXT, True),
        ("frame", good("teme", "mod", "j2000", "ecef", "ECEF"), ANY_TEXT, False),
        ("sat", good("5", "25544", "AAUSAT3", "A0000", "iss"), SAT, False),
    ]
    args = ["tle", "propagate", *build(data, fields), *data.draw(flag("json"))]
    echoed = ""
    if data.draw(st.booleans()):
        path = tle_file(cli, data)
        args += ["--", path]
        echoed = _read(path)
    run(cli, args, echoed=echoed)


@fuzz("eclipse")
@given(data=st.data())
def test_eclipse(cli, data):
    form = data.draw(st.sampled_from(["time", "intervals", "vectors"]))
    model = ("model", good("cylindrical", "conical", "Conical"), ANY_TEXT, False)
    echoed = ""
    if form == "vectors":
        fields = [
            ("r-eci-km", good("7000,0,0", "-7000,0,100", "1e6,0,0", "6379,0,0"), vector_text(),
             True),
            ("sun-eci-km", good("1.496e8,0,0", "1,0,0", "1e308,0,0"), vector_text(), True),
            model,
        ]  # fmt: skip
        extra = []
    else:
        start = data.draw(good("2008-09-20T12:00", "2015-03-02T12:00", "2024-07-12T11:00"))
        if form == "time":
            fields = [("time", good(start, "now"), TIME_TEXT, True)]
        else:
            stop = start[:11] + data.draw(good("13:00", "23:59"))
            fields = [("from", good(start), TIME_TEXT, True), ("to", good(stop), TIME_TEXT, True)]
        fields += [model, ("sat", good("ISS", "5", "AAUSAT3", "ESTCUBE 1"), SAT, False)]
        extra, echoed = _tle_option(cli, data)
    run(cli, ["eclipse", *build(data, fields), *extra, *data.draw(flag("json"))], echoed=echoed)


# A series step either long enough to keep the run short, or so short the epoch cap refuses it.
STEP = st.one_of(st.floats(60.0, 86400.0).map(repr), st.floats(1e-300, 1e-4).map(repr),
                 NUMBER_TEXT)  # fmt: skip


@fuzz("determine")
@given(data=st.data())
def test_determine(cli, data):
    fields = [
        ("true-q-xyzw", good("0,0,0,1", "1e308,1e308,0,0", "0,0,1,1"), vector_text(4), False),
        ("true-euler-deg", good("10,-20,30", "0,0,90", "360,-360,0"), vector_text(), False),
        ("noise", good("0", "1", "2.5", "1000"), NUMBER_TEXT, False),
        ("noise-sun", good("0.01", "0", "1"), NUMBER_TEXT, False),
        ("noise-mag-nt", good("200", "0", "1e6"), NUMBER_TEXT, False),
        ("seed", good("0", "3", "18446744073709551615"), NUMBER_TEXT, False),
        ("model", good("cylindrical", "conical"), ANY_TEXT, False),
        ("max-sigma-deg", good("5", "0.1", "180"), NUMBER_TEXT, False),
    ]
    if data.draw(st.booleans()):
        start = data.draw(good("2015-03-02T12:00", "2008-09-20T12:00"))
        fields += [
            ("from", good(start), TIME_TEXT, True),
            ("to", good(start[:13] + ":59", start[:11] + "14:00"), TIME_TEXT, True),
            ("step", good("60", "300", "3600"), STEP, True),
            ("csv", good("-", str(cli.folder / "run.csv"), str(cli.folder / "[x].csv")),
             st.one_of(ANY_TEXT, st.just(str(cli.folder))), False),
        ]  # fmt: skip
    else:
        fields.append(("time", good("2015-03-02T13:00", "2008-09-20T12:30"), TIME_TEXT, False))
    fields.append(("sat", good("AAUSAT3", "ISS", "SWISSCUBE"), SAT, False))
    extra, echoed = _tle_option(cli, data)
    run(cli, ["determine", *build(data, fields), *extra, *data.draw(flag("json"))],
        echoed=echoed)  # fmt: skip


@fuzz("filter")
@given(data=st.data())
def test_filter(cli, data):
    # Short spans (10 to 40 minutes) and slow gyros, so that a valid run takes a fraction of a
    # second; the bad values reach every check (rates, noises, truth, span, output).
    start = data.draw(good("2015-03-02T12:20", "2008-09-20T12:40"))
    fields = [
        ("sat", good("AAUSAT3", "ISS"), SAT, True),
        ("from", good(start), TIME_TEXT, True),
        ("to", good(start[:14] + "50", start[:11] + "13:20"), TIME_TEXT, True),
        ("gyro-hz", good("1", "2"), NUMBER_TEXT, True),
        ("vector-hz", good("1", "0.5"), NUMBER_TEXT, False),
        ("arw-deg-sqrt-h", good("2", "0", "100"), NUMBER_TEXT, False),
        ("rrw-deg-h-sqrt-h", good("82.8", "0", "1e5"), NUMBER_TEXT, False),
        ("bias-deg-s", good("3", "0"), NUMBER_TEXT, False),
        ("lsb-deg-s", good("0.05", "0", "10"), NUMBER_TEXT, False),
        ("range-deg-s", good("300", "10000"), NUMBER_TEXT, False),
        ("truth", good("fixed", "tumble", "nadir", "rigid"), ANY_TEXT, False),
        ("seed", good("0", "18446744073709551615"), NUMBER_TEXT, False),
        ("csv", good(str(cli.folder / "filter.csv"), str(cli.folder / "[x].csv")),
         st.one_of(ANY_TEXT, st.just(str(cli.folder))), False),
    ]  # fmt: skip
    args = build(data, fields)
    if any(a.startswith("--truth=") for a in args):
        args += data.draw(option("rate-deg-s", st.one_of(good("0,0,1", "5,-5,2"), vector_text())))
    run(cli, ["filter", *args, *data.draw(flag("json"))])


HOSTS = st.sampled_from(["256.1.1.1", "1.2.3", "bad\nhost", "[::1]", "127.0.0.1 ", ""])


@fuzz("viz")
@given(data=st.data())
def test_viz(cli, data):
    fields = [
        ("time", good("2008-09-20T12:00", "2015-03-02T13:00"), TIME_TEXT, False),
        ("sat", good("ISS", "AAUSAT3", "5", "A0000"), SAT, False),
        ("host", good("127.0.0.1", "localhost", "::1", "0.0.0.0"), HOSTS, False),
        ("port", good("0", "65535", "8080"), NUMBER_TEXT, False),
        ("step", good("1", "5", "7"), NUMBER_TEXT, False),
    ]
    extra, echoed = _tle_option(cli, data)
    run(cli, ["viz", *build(data, fields), *extra], echoed=echoed)


@fuzz("tutorial")
@given(data=st.data())
def test_tutorial(cli, data):
    chapter = data.draw(st.one_of(good("0", "3", "12", "julian", "sun", "99", "03-sun"),
                                  ANY_TEXT))  # fmt: skip
    args = ["tutorial", *data.draw(joined(flag("answers"), flag("yes"))), "--", chapter]
    run(cli, args)


@fuzz("validate")
@given(data=st.data())
def test_validate(cli, data):
    year = data.draw(
        st.one_of(good("2019", "1950", "2099"), ANY_TEXT, st.integers(-(10**6), 10**6).map(str))
    )
    run(cli, ["validate", "sun", f"--year={year}", *data.draw(flag("json"))])
