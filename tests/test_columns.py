"""Issue 9 sec. 2, "80 columns": every teaching output fits 80 columns and breaks nothing.

Each command runs in-process at ``COLUMNS=80``, at 100 (the tutorials' width) and on a terminal
wide enough that no paragraph wraps at all (20,000 columns, prose unlimited). The outputs must
hold the same words in the same order (only line breaks moved; tables, whose cells wrap, the
same words in any order), every line at 80 must fit, and no break the narrow terminal added may
fall

- inside a line that fits (display lines are never wrapped),
- between a number and its unit, around an operator (``=``, ``->``, ``+`` ...), or inside a
  numeric vector ``(x, y, z)`` or a quoted command;

and every such span of the wide output must appear whole on one line at 80 and at 100.
``warning:`` and ``error:`` lines are single lines by design (stderr): they are checked for
that only.
"""

import collections
import re

import pytest
from typer.testing import CliRunner

from tests.conftest import FIXED_NOW, help_examples

# A name as long as the TLE parser tolerates (69 characters), for the titles that hold a name.
LONG_NAME = "A VERY LONG SATELLITE NAME THAT A FILE MAY HOLD FOR THE COLUMNS TEST X"[:69]
ISS = (
    "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n"
    "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n"
)

# Units as the teaching texts write them (the test's own list, not the helper's).
UNITS = {
    "deg", "rad", "rad^2", "rad^-2", "rad/s", "rad/min", "km", "km/s", "km^3/s^2", "m", "s",
    "ms", "min", "h", "d", "nT", "AU", "UTC", "I_max", "%", "rev/day", "deg/s", "arcsec",
}  # fmt: skip
OPERATORS = {"=", "->", "<-", "+", "-", "*", "/", "<", ">", "<=", ">=", "~", "//", "mod"}
VECTOR = re.compile(r"\([-+]?[0-9][0-9.,e+-]*(?:, [-+]?[0-9][0-9.,e+-]*)+\)")
QUOTED_COMMAND = re.compile(r"`[^`]+`|'adcs [^']+'")
NUMBER_UNIT = re.compile(
    r"(?<![\w.])[-+]?[0-9][0-9,.]*(?:e[-+]?[0-9]+)? (?:" + "|".join(map(re.escape, UNITS)) + r")"
    r"(?![\w^/])"
)
EQUATION_SIDES = re.compile(r"(?<!\S)(?=(\S+ (?:=|->|<=|>=) \S+))")
BOX = set("─━│┃┏┓┗┛┡┩┳┻╇╋┣┫└┘┌┐├┤┬┴┼═║╭╮╰╯ ")

# Every command with its teaching output, in several forms. "table": its cells wrap, so the
# words may come in another order at 80 columns. Files: see the `files` fixture.
CASES = {
    "julian": [["julian", "2018-03-13T15:21"], ["julian", "--jd", "2458191.139583"],
               ["julian", "2018-01-31T23:59:59.5"], ["julian", "1999-12-31"]],
    "sun": [["sun", "2018-03-13T15:21"], ["sun", "2018-03-13T15:21", "--r-sat-km", "0,6778,0"],
            ["sun", "2018-03-13", "--frame", "mod", "--r-sat-km", "42164,-1000,30"]],
    "sunsensor": [["sunsensor", "--readings", "0.5,0,0,0.3,0.81,0"],
                  ["sunsensor", "--readings", "0.5,0,0,0.3,0.81,0.2"],
                  ["sunsensor", "--readings", "0.001,0,0,0,0.002,0"]],
    "tle parse": [["tle", "parse", "{sample}"], ["tle", "parse", "--sat", "25544"],
                  ["tle", "parse", "{long}"], ["tle", "parse", "{many}"],
                  ["tle", "parse", "{many}", "--sat", "A0000"]],
    "tle propagate": [["tle", "propagate", "--time", "2008-09-20T12:00"],
                      ["tle", "propagate", "--sat", "25544", "--time", "2008-09-20T12:00",
                       "--frame", "ecef"],
                      ["tle", "propagate", "{long}", "--time", "2008-09-20T12:00"],
                      ["tle", "propagate", "--sat", "AAUSAT3", "--time", "2015-05-01"]],
    "eclipse": [["eclipse", "--time", "2008-09-20T13:00"],
                ["eclipse", "--time", "2008-09-20T13:00", "--model", "conical"],
                ["eclipse", "--time", "2008-09-20T12:30", "--model", "conical"],
                ["eclipse", "--from", "2008-09-20T12:00", "--to", "2008-09-21T00:00"],
                ["eclipse", "--from", "2008-09-20T12:00", "--to", "2008-09-20T18:00",
                 "--model", "conical"],
                ["eclipse", "--tle", "{long}", "--from", "2008-09-20T12:00", "--to",
                 "2008-09-20T13:00"],
                ["eclipse", "--r-eci-km", "-6778,100,0", "--sun-eci-km", "1,0,0"],
                ["eclipse", "--r-eci-km", "-6778,100,0", "--sun-eci-km", "149597870,0,0",
                 "--model", "conical"]],
    "igrf": [["igrf", "--time", "2018-03-13T15:21", "--lat", "59.4", "--lon", "24.7",
              "--alt-km", "500"],
             ["igrf", "--time", "2024-01-01", "--r-ecef-km", "6778,0,0", "--degree", "1"],
             ["igrf", "--time", "2029-06-01", "--lat", "-89.9", "--lon", "-170", "--alt-km",
              "35786", "--degree", "8"]],
    "svd": [["svd", "--sun-body", "0,-1,0", "--sun-eci", "1,0,0", "--mag-body", "0.6,0,0.8",
             "--mag-eci", "0,0.6,0.8"],
            ["svd", "--sun-body", "0,-1,0", "--sun-eci", "1,0,0", "--mag-body", "0.6,0.1,0.8",
             "--mag-eci", "0,0.6,0.8", "--method", "triad"],
            ["svd", "--sun-body", "1,0,0", "--sun-eci", "1,0,0", "--mag-body", "2,0,0",
             "--mag-eci", "3,0,0", "--method", "triad"],
            ["svd", "--sun-body", "1,0,0", "--sun-eci", "1,0,0", "--mag-body", "1,0.02,0",
             "--mag-eci", "1,0.03,0", "--sigma-sun-deg", "20"]],
    "determine": [["determine"], ["determine", "--time", "2015-03-02T13:13", "--true-euler-deg",
                                  "10,20,30"],
                  ["determine", "--time", "2015-03-02T12:50"],
                  ["determine", "--from", "2015-03-02T12:00", "--to", "2015-03-02T14:00",
                   "--step", "30", "--csv", "{csv}"],
                  ["determine", "--from", "2015-03-02T12:45", "--to", "2015-03-02T12:55"]],
    "rotate": [["rotate", "--from", "teme", "--to", "j2000", "--time", "2018-03-13T15:21",
                "--vector", "1,0,0"],
               ["rotate", "--from", "ned", "--to", "j2000", "--time", "2018-03-13T15:21",
                "--lat", "59.4", "--lon", "24.7", "--vector", "0,0,1"],
               ["rotate", "--from", "mod", "--to", "ecef", "--time", "2018-03-13T15:21",
                "--vector", "-6778.123,12345.5,-3"],
               ["rotate", "--from", "ned", "--to", "ecef", "--lat", "59.4", "--lon", "24.7",
                "--vector", "0,0,1"],
               ["rotate", "--from", "j2000", "--to", "j2000", "--vector", "1,0,0"]],
    "attitude": [["attitude", "--euler-deg", "10,20,30"], ["attitude", "--euler-deg", "10,90,30"],
                 ["attitude", "--q-xyzw", "0,0,0.38268343,0.92387953"],
                 ["attitude", "--matrix", "-1,0,0,0,-1,0,0,0,1"],
                 ["attitude", "--rotation-vector-rad", "0,0,0"]],
    "albedo": [["albedo", "--alt-km", "500", "--sun-zenith-deg", "40"],
               ["albedo", "--alt-km", "500", "--sun-zenith-deg", "130"],
               ["albedo", "--r-eci-km", "6878,0,0", "--sun-eci-km", "1,1,0", "--euler-deg",
                "10,-20,30"]],
    "budget": [["budget", "--span", "1h", "--step", "300"],
               ["budget", "--only", "igrf_degree", "--span", "1h", "--step", "300",
                "--igrf-degrees", "4,8"]],
    "vectors": [["vectors", "--out", "{out}"],
                ["vectors", "--steps", "julian,a_to_q", "--format", "c", "--out", "{out}"]],
    "filter": [["filter", "--to", "2015-03-02T12:40", "--gyro-hz", "1"],
               ["filter", "--sat", "ISS", "--to", "2008-09-20T14:00", "--gyro-hz", "1"],
               ["filter", "--sat", "ISS", "--truth", "tumble", "--to", "2008-09-20T13:30",
                "--gyro-hz", "2", "--csv", "{csv}"],
               ["filter", "--tle", "{long}", "--to", "2008-09-20T13:00", "--gyro-hz", "1",
                "--truth", "rigid", "--rate-deg-s", "1,2,3"]],
    "float32": [["float32"]],
    "validate sun": [["validate", "sun"], ["validate", "sun", "--reference", "apparent"]],
    "tutorial": [["tutorial"]],
}  # fmt: skip
TABLES = {("tle", "parse"), ("tutorial",)}
# Not here: `adcs viz` (it serves until stopped; it prints one line with its URL) and a
# chapter shown by `adcs tutorial N` (rich Markdown of a chapter written for 100 columns).


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The files the cases name: a long TLE name, many element sets, output paths."""
    from adcs_cli.core import tle

    folder = tmp_path_factory.mktemp("columns")
    sample = tle.bundled_sample_text()
    (folder / "sample.tle").write_text(sample)
    (folder / "long.tle").write_text(f"{LONG_NAME}\n{ISS}")
    (folder / "many.tle").write_text(sample * 5)
    return {
        "sample": str(folder / "sample.tle"),
        "long": str(folder / "long.tle"),
        "many": str(folder / "many.tle"),
        "csv": str(folder / "run.csv"),
        "out": str(folder / "vectors"),
    }


@pytest.fixture
def run(monkeypatch):
    """``run(args, columns, wide=False)``: one in-process run; ``wide``: prose never wraps."""
    from adcs_cli.cli import app as app_module
    from adcs_cli.cli import common, teaching

    monkeypatch.setattr(common, "utc_now", lambda: FIXED_NOW)
    runner = CliRunner()

    def invoke(args, columns, wide=False):
        with monkeypatch.context() as m:
            if wide:
                m.setattr(teaching, "PROSE_MAX_COLUMNS", 100_000)
            env = {"COLUMNS": str(columns), "LINES": "50", "NO_COLOR": "1", "TERM": "dumb"}
            result = runner.invoke(app_module.app, args, env=env)
        assert result.exit_code == 0, (args, result.stdout, result.stderr, result.exception)
        for line in result.stderr.splitlines():  # warnings: one line each, by design
            assert line.startswith("warning: "), (args, line)
        return result.stdout

    return invoke


def test_every_command_has_cases():
    """A new command gets its cases here (the viewer only prints its URL while it serves)."""
    from adcs_cli.cli.app import app

    commands = {" ".join(path) for path, _ in _epilogs(app)}
    assert commands - {"viz"} == set(CASES), commands ^ set(CASES)


def _cases():
    for name, invocations in CASES.items():
        for k, args in enumerate(invocations):
            yield pytest.param(args, id=f"{name}-{k}")


def _tokens(text):
    """(word, line number) of every word; rule and table lines' box characters are not words."""
    return [
        (word, number)
        for number, line in enumerate(text.splitlines())
        for word in line.split()
        if not set(word) <= BOX
    ]


def _glued(left, right):
    """Whether the space between two words is inside a number-and-unit or an equation."""
    bare_left, bare_right = left.lstrip("([{"), right.rstrip(",.;:)]")
    if {left, right, bare_left, bare_right} & OPERATORS:
        return True
    return bool(re.search(r"[0-9]\)?$", left)) and bare_right in UNITS


def _protected_spans(line):
    """The character spans of a line that no wrap may cut: vectors, commands, number+unit."""
    spans = [m.span() for m in VECTOR.finditer(line)]
    spans += [m.span() for m in QUOTED_COMMAND.finditer(line)]
    return spans + [m.span() for m in NUMBER_UNIT.finditer(line)]


def _collapsed(text):
    return " ".join(text.split())


def check_fits(narrow, args):
    for line in narrow.splitlines():
        assert len(line) <= 80, (args, len(line), line)


def check_same_words(narrow, wide, args):
    words_80 = [w for w, _ in _tokens(narrow)]
    words_wide = [w for w, _ in _tokens(wide)]
    if tuple(args[:2]) in TABLES or tuple(args[:1]) in TABLES:
        assert collections.Counter(words_80) == collections.Counter(words_wide), args
    else:
        assert words_80 == words_wide, args


def check_breaks(narrow, wide, args, columns=80):
    """Every break that the narrow terminal added is at a space that may break."""
    if tuple(args[:2]) in TABLES or tuple(args[:1]) in TABLES:
        return
    narrow_tokens, wide_tokens = _tokens(narrow), _tokens(wide)
    wide_lines = wide.splitlines()
    offsets = {}  # (wide line, word index in it) -> character span
    for number, line in enumerate(wide_lines):
        for k, match in enumerate(re.finditer(r"\S+", line)):
            offsets[number, k] = match.span()
    index_in_line = collections.Counter()
    positions = []
    for _, wide_line in wide_tokens:
        positions.append((wide_line, index_in_line[wide_line]))
        index_in_line[wide_line] += 1
    for i in range(len(narrow_tokens) - 1):
        (left, line_80), (right, next_80) = narrow_tokens[i], narrow_tokens[i + 1]
        wide_line, k = positions[i]
        if line_80 == next_80 or positions[i + 1][0] != wide_line:
            continue  # not a break, or a break the wide output has too
        whole = wide_lines[wide_line]
        assert len(whole.rstrip()) > columns, (args, "a line that fits was wrapped", whole)
        assert not _glued(left, right), (args, f"broken between {left!r} and {right!r}", whole)
        cut = offsets[wide_line, k][1]  # the break is just after the left word
        for start, end in _protected_spans(whole):
            assert not start < cut < end, (args, "broken inside", whole[start:end])


def check_spans_whole(narrow, wide, args):
    """Every vector, quoted command, number with unit and ``a = b`` of the wide output is
    whole on one line at 80 columns (also inside table cells)."""
    lines_80 = [_collapsed(line) for line in narrow.splitlines()]
    for line in wide.splitlines():
        spans = [line[a:b] for a, b in _protected_spans(line)]
        spans += [m.group(1) for m in EQUATION_SIDES.finditer(line)]
        for span in spans:
            text = _collapsed(span)
            assert any(text in line_80 for line_80 in lines_80), (args, text)


@pytest.mark.parametrize("args", list(_cases()))
def test_teaching_output_fits_80_columns_and_breaks_nothing(args, files, run):
    args = [a.format(**files) for a in args]
    wide = run(args, 20_000, wide=True)
    for columns in (80, 100):  # 100: the width the tutorials show
        narrow = run(args, columns)
        if columns == 80:
            check_fits(narrow, args)
        check_same_words(narrow, wide, args)
        check_breaks(narrow, wide, args, columns)
        check_spans_whole(narrow, wide, args)


@pytest.mark.parametrize(
    "args",
    [
        ["julian", "2018-03-13T15:21"],
        ["svd", "--sun-body", "0,-1,0", "--sun-eci", "1,0,0", "--mag-body", "3,0,4",
         "--mag-eci", "0,3,4"],
        ["tle", "parse", "--sat", "25544"],
        ["determine"],
        ["eclipse", "--time", "2008-09-20T13:00", "--model", "conical"],
    ],
)  # fmt: skip
def test_a_wide_terminal_gets_wider_prose(args, run):
    """At 200 columns the paragraphs use more than 80 columns (up to the comfortable 120)."""
    from adcs_cli.cli.teaching import PROSE_MAX_COLUMNS

    lines = [ln.rstrip() for ln in run(args, 200).splitlines() if "─" not in ln]
    assert any(80 < len(ln) <= PROSE_MAX_COLUMNS for ln in lines), args


def _command_paths(typer_app, prefix=()):
    yield prefix
    for info in typer_app.registered_commands:
        yield (*prefix, info.name)
    for group in typer_app.registered_groups:
        yield from _command_paths(group.typer_instance, (*prefix, group.name))


def _epilogs(typer_app, prefix=()):
    for info in typer_app.registered_commands:
        yield (*prefix, info.name), info.epilog or ""
    for group in typer_app.registered_groups:
        yield from _epilogs(group.typer_instance, (*prefix, group.name))


def test_every_help_fits_80_columns_with_whole_examples(run):
    """``--help`` of the app, of every group and of every command fits 80 columns, and each
    example at its end stays on one line."""
    from adcs_cli.cli.app import app

    epilogs = dict(_epilogs(app))
    for path in _command_paths(app):
        text = run([*path, "--help"], 80)
        check_fits(text, path)
        if path in epilogs:
            expected = [ln.strip() for ln in epilogs[path].splitlines()[1:] if ln.strip()]
            assert help_examples(text) == expected, path
    assert len(epilogs) >= 18


# --- the helper itself ---------------------------------------------------------------------


def test_prose_breaks_only_where_it_may():
    from adcs_cli.cli.teaching import unbroken, wrap

    text = (
        "The sum is 10.5 deg about u = (+0.656059, +0.000000, -0.754710), so "
        f"{unbroken('B = U S V^T')} and JD 2458191.139583 d follow; run 'adcs sun --json' now."
    )
    for width in range(45, 100):
        lines = wrap(text, width=width, hang="  ")
        assert _collapsed(" ".join(lines)) == _collapsed(text.replace("\u00a0", " "))
        joined = "\n".join(lines)
        for span in ("10.5 deg", "u = (+0.656059, +0.000000, -0.754710),", "B = U S V^T",
                     "JD 2458191.139583 d", "'adcs sun --json'"):  # fmt: skip
            assert span in joined, (width, span, lines)
        assert all(len(ln) <= width for ln in lines if " " in ln.strip()), (width, lines)


def test_prose_keeps_its_indents_and_lets_a_long_word_run_over():
    from adcs_cli.cli.teaching import wrap

    lines = wrap("- one two three four five six", width=12, indent="", hang="  ")
    assert lines == ["- one two", "  three four", "  five six"]
    assert wrap("x " + "y" * 30, width=10) == ["x", "y" * 30]
    assert wrap("first\nsecond line", width=80, indent="  ", hang="    ") == [
        "  first",
        "    second line",
    ]


def test_a_table_shares_the_width_and_never_wraps_its_fixed_columns():
    from adcs_cli.cli.teaching import Column, column_widths

    columns = (Column("n"), Column("text", wrap=True, ratio=1), Column("value"))
    rows = [("1", "a few words of prose " * 4, "12.5 km"), ("22", "short", "-1.16060e-05")]
    widths = column_widths(columns, rows, 50)
    assert widths[0] == 2 and widths[2] == len("-1.16060e-05")
    assert sum(widths) + 3 * 2 == 50
    assert column_widths(columns, rows, 200)[1] == len(rows[0][1])  # no wider than its text


def test_a_title_too_long_for_a_rule_is_written_whole():
    from rich.console import Console

    from adcs_cli.cli.teaching import rule, show

    out = Console(width=40, record=True, no_color=True)
    show([rule(LONG_NAME)], out=out)
    text = out.export_text()
    assert _collapsed(LONG_NAME) in _collapsed(text) and "…" not in text
    assert all(len(ln) <= 40 for ln in text.splitlines())
