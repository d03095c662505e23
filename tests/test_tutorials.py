"""The tutorials: every chapter present and complete, every example block run and matched.

The chapters' ``console`` blocks run the installed CLI (``python -m adcs_cli``) in the fixed
terminal of :mod:`adcs_cli.cli.tutorial_runner`; their ``pycon`` blocks run in-process. A chapter
whose commands or numbers drift from the CLI fails here. The matcher itself is tested on
hand-made outputs, including deliberately drifted ones, so that a passing chapter means something.
"""

import os
import re
import subprocess
import sys
import textwrap

import pytest

from adcs_cli.cli import tutorial_runner as tr
from tests.conftest import assert_input_error

EXPECTED_CHAPTERS = {
    0: "00-welcome.md",
    1: "01-julian-date.md",
    2: "02-sun-vector.md",
    3: "03-sun-sensors.md",
    4: "04-tle.md",
    5: "05-sgp4-and-frames.md",
    6: "06-eclipse.md",
    7: "07-igrf.md",
    8: "08-magnetometer.md",
    9: "09-svd.md",
    10: "10-whole-chain.md",
    11: "11-what-really-limits-the-accuracy.md",
    12: "12-attitude-through-eclipse.md",
    13: "13-porting-to-the-microcontroller.md",
    14: "14-where-next.md",
    15: "15-errata.md",
}
# Chapters planned by number and written on other branches (the accuracy budget, the filter, the
# microcontroller): accepted when present, not required.
PLANNED_CHAPTERS = {11, 12, 13}
# Each chapter has these sections (matched against its "## " headings, case-insensitive).
REQUIRED_SECTIONS = ("why", "formula", "worked example", "viewer", "exercises", "pitfalls")

CHAPTERS = tr.load_chapters()


def _by_number(number):
    return next(c for c in CHAPTERS if c.number == number)


def _headings(text):
    return [line[3:].strip().lower() for line in text.splitlines() if line.startswith("## ")]


def _section(text, keyword):
    """The text of the first '## ' section whose heading contains ``keyword``."""
    parts = re.split(r"^## ", text, flags=re.MULTILINE)
    return next(p for p in parts[1:] if keyword in p.splitlines()[0].lower())


# ---------------------------------------------------------------------------------------------
# The chapters are all there, and complete


def test_every_chapter_was_collected():
    collected = {c.number: c.filename for c in CHAPTERS}
    missing = {n: f for n, f in EXPECTED_CHAPTERS.items() if collected.get(n) != f}
    assert not missing, f"chapters missing or renamed: {missing}"
    unexpected = set(collected) - set(EXPECTED_CHAPTERS) - PLANNED_CHAPTERS
    assert not unexpected, f"chapters neither listed nor planned: {unexpected}"
    assert all(re.fullmatch(rf"{n:02d}-[a-z0-9-]+\.md", f) for n, f in collected.items())


@pytest.mark.parametrize("chapter", CHAPTERS, ids=lambda c: c.filename)
def test_chapter_has_the_required_parts(chapter):
    headings = _headings(chapter.text)
    for section in REQUIRED_SECTIONS:
        assert any(section in h for h in headings), (chapter.filename, section, headings)
    blocks = tr.parse_blocks(chapter.text, filename=chapter.filename)
    assert any(b.kind == "console" and b.steps for b in blocks), chapter.filename
    exercises = _section(chapter.text, "exercises")
    assert len(re.findall(r"^\d\. ", exercises, flags=re.MULTILINE)) >= 4, "2-3 exercises + answers"
    assert "<details>" in exercises and "</details>" in exercises and "<summary>" in exercises
    assert re.match(rf"# {chapter.number:02d} \S", chapter.text), "title line '# NN Title'"


@pytest.mark.parametrize("chapter", CHAPTERS, ids=lambda c: c.filename)
def test_chapter_points_at_the_viewer(chapter):
    viewer = _section(chapter.text, "viewer")
    assert "adcs viz" in viewer
    steps = [int(n) for n in re.findall(r"--step (\d+)", viewer)]
    assert all(1 <= n <= 7 for n in steps), steps


# ---------------------------------------------------------------------------------------------
# Every example block runs and matches


def _console_cases():
    cases = []
    for chapter in CHAPTERS:
        for block in tr.parse_blocks(chapter.text, filename=chapter.filename):
            if block.kind == "console":
                cases.append(pytest.param(chapter, block, id=f"{chapter.filename}:{block.line}"))
    return cases


@pytest.mark.parametrize(("chapter", "block"), _console_cases())
def test_console_block_matches_the_cli(chapter, block, tmp_path):
    for step in block.steps:
        outcome = tr.run_console_step(step, cwd=tmp_path)
        assert outcome.mismatch is None, (
            f"{chapter.filename}:{step.line}: $ {step.source}\n{outcome.mismatch}\n"
            f"--- actual output ---\n{outcome.output}"
        )


@pytest.mark.parametrize("chapter", CHAPTERS, ids=lambda c: c.filename)
def test_pycon_blocks_match(chapter):
    session = tr.PythonSession()
    for block in tr.parse_blocks(chapter.text, filename=chapter.filename):
        if block.kind != "pycon":
            continue
        for step in block.steps:
            outcome = session.run(step)
            assert outcome.mismatch is None, (
                f"{chapter.filename}:{step.line}: >>> {step.source}\n{outcome.mismatch}"
            )


# ---------------------------------------------------------------------------------------------
# The matcher: numbers at printed precision, '...', whitespace


@pytest.mark.parametrize(
    ("expected", "actual", "ok"),
    [
        ("angle 0.27 deg", "angle 0.2734 deg", True),
        ("angle 0.27 deg", "angle 0.2791 deg", False),
        ("angle 0.27 deg", "angle 0.265 deg", True),  # half up: 0.265 -> 0.27
        ("angle 0.27 deg", "angle 0.2649 deg", False),
        ("angle 0.2734 deg", "angle 0.27 deg", False),  # the chapter claims more digits
        ("count 12", "count 12", True),
        ("count 12", "count 13", False),
        ("count 12", "count 12.0", False),  # integers are exact
        ("b (+1,015.3, -7,475.9) nT", "b (+1,015.31, -7,475.94) nT", True),
        ("b (+1,015.3, -7,475.9) nT", "b (+1,015.31, -7,476.04) nT", False),
        ("x 0.5", "x +0.5", True),
        ("x 0.5", "x -0.5", False),
        ("m 7.71e+22 A", "m 7.7139e+22 A", True),
        ("m 7.71e+22 A", "m 7.7199e+22 A", False),
        ("a   b  c", "a b c", True),
        ("a b c", "a b d", False),
        ('{"u": [0.500978, ...], ...}', '{"u": [0.5009778611753343, -0.3], "v": 1}', True),
        ('{"u": [0.500979, ...], ...}', '{"u": [0.5009778611753343, -0.3], "v": 1}', False),
        ("JD 2458191.139583", "JD 2458191.1395833334", True),
        ("IGRF-14 eqs. 3-7", "IGRF-14 eqs. 3-7", True),
        ("IGRF-14 eqs. 3-7", "IGRF-13 eqs. 3-7", False),
    ],
)
def test_line_matching_rule(expected, actual, ok):
    assert tr.line_matches(expected, actual) is ok


def test_ellipsis_lines_skip_any_number_of_lines():
    actual = "head\none\ntwo\n\nthree\ntail 1.25\n"
    assert tr.match_output(["head", "...", "tail 1.25"], actual) is None
    assert tr.match_output(["head", "...", "two", "...", "tail 1.25"], actual) is None
    assert tr.match_output(["...", "three", "tail 1.25"], actual) is None
    assert tr.match_output(["head", "one", "two", "three", "tail 1.25"], actual) is None  # blanks
    assert tr.match_output(["head", "...", "tail 1.24"], actual) is not None
    assert tr.match_output(["head", "one"], actual) is not None  # unshown lines need '...'
    assert tr.match_output(["head", "...", "missing", "..."], actual) is not None
    assert tr.match_output(["head", "three", "..."], actual) is not None  # order matters


def test_mismatch_message_says_where():
    message = tr.match_output(["head", "one", "2.00"], "head\none\n2.01\n")
    assert "2.00" in message and "2.01" in message


DRIFTED_CHAPTER = textwrap.dedent(
    """\
    # 99 A drifted chapter

    ```console
    $ adcs sunsensor --readings 0.5,0,0,0.3,0.81,0 --json
    {{"unit_body": [{x}, -0.300587, 0.811584], ...}}
    ```
    """
)


def test_a_drifted_number_fails_and_the_true_one_passes():
    step_for = lambda x: tr.parse_blocks(DRIFTED_CHAPTER.format(x=x))[0].steps[0]  # noqa: E731
    assert tr.run_console_step(step_for("0.500978")).mismatch is None
    assert "0.500979" in tr.run_console_step(step_for("0.500979")).mismatch


def test_a_drifted_option_fails():
    text = "# 99 x\n\n```console\n$ adcs sunsensor --reading 0.5,0,0,0.3,0.81,0\n...\n```\n"
    outcome = tr.run_console_step(tr.parse_blocks(text)[0].steps[0])
    assert outcome.exit_code == 2
    assert "exit status 2" in outcome.mismatch


def test_an_expected_error_passes_only_if_it_matches():
    text = (
        "# 99 x\n\n```console\n$ adcs sunsensor --readings 0,0,0,0,0,0\n"
        "error: all six sun-sensor readings are zero ...\n```\n"
    )
    assert tr.run_console_step(tr.parse_blocks(text)[0].steps[0]).mismatch is None
    wrong = text.replace("are zero", "are negative")
    assert tr.run_console_step(tr.parse_blocks(wrong)[0].steps[0]).mismatch is not None


def test_a_drifted_python_output_fails():
    session = tr.PythonSession()
    good, bad = tr.parse_blocks("```pycon\n>>> print(1 / 8)\n0.125\n>>> 1 / 0\n0.1\n```\n")[0].steps
    assert session.run(good).mismatch is None
    assert "ZeroDivisionError" in session.run(bad).mismatch


def test_block_parsing():
    text = textwrap.dedent(
        """\
        ```console
        $ adcs svd --sun-body 0,-1,0 \\
            --sun-eci 1,0,0
        line one
        $ adcs julian 2018
        ```
        ```bash
        adcs viz
        ```
        ```pycon
        >>> for i in range(2):
        ...     print(i)
        0
        1
        ```
        """
    )
    console, pycon = tr.parse_blocks(text)
    assert [s.source for s in console.steps] == [
        "adcs svd --sun-body 0,-1,0 --sun-eci 1,0,0",
        "adcs julian 2018",
    ]
    assert console.steps[0].expected == ("line one",) and console.steps[0].line == 2
    assert pycon.steps[0].source == "for i in range(2):\n    print(i)"
    assert tr.PythonSession().run(pycon.steps[0]).mismatch is None


@pytest.mark.parametrize(
    "body",
    ["$ python -c 1\n", "$ ls\n", "output before any command\n$ adcs julian 2018\n"],
)
def test_malformed_console_blocks_are_rejected(body):
    with pytest.raises(tr.TutorialFormatError):
        tr.parse_blocks(f"```console\n{body}```\n")


def test_unclosed_fence_is_rejected():
    with pytest.raises(tr.TutorialFormatError, match="never closed"):
        tr.parse_blocks("```console\n$ adcs julian 2018\n")


def test_fixed_terminal_overrides_the_readers_settings():
    env = tr.fixed_terminal_env({"COLUMNS": "250", "FORCE_COLOR": "1", "PATH": "/bin"})
    assert env["COLUMNS"] == "100" and env["NO_COLOR"] == "1" and "FORCE_COLOR" not in env
    assert env["PATH"] == "/bin"


# ---------------------------------------------------------------------------------------------
# Finding the chapters: the package, or the checkout's tutorials/ folder


def _write_chapters(folder, numbers=(0, 1)):
    folder.mkdir(parents=True, exist_ok=True)
    for n in numbers:
        (folder / f"{n:02d}-part-{n}.md").write_text(f"# {n:02d} Part {n}\n", encoding="utf-8")
    return folder


def test_chapters_come_from_the_package_when_it_is_importable(tmp_path, monkeypatch):
    _write_chapters(tmp_path / "fake_tutorials_pkg")
    (tmp_path / "fake_tutorials_pkg" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path))
    fallback = _write_chapters(tmp_path / "fallback", numbers=(5,))
    root = tr.chapter_dir(package="fake_tutorials_pkg", fallback=fallback)
    assert [c.title for c in tr.load_chapters(root)] == ["Part 0", "Part 1"]


def test_chapters_fall_back_to_the_checkout_folder(tmp_path):
    fallback = _write_chapters(tmp_path / "tutorials", numbers=(3,))
    root = tr.chapter_dir(package="adcs_cli.no_such_package", fallback=fallback)
    assert [c.number for c in tr.load_chapters(root)] == [3]


def test_a_package_without_chapters_falls_back(tmp_path, monkeypatch):
    (tmp_path / "empty_tutorials_pkg").mkdir()
    (tmp_path / "empty_tutorials_pkg" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path))
    fallback = _write_chapters(tmp_path / "tutorials", numbers=(2,))
    root = tr.chapter_dir(package="empty_tutorials_pkg", fallback=fallback)
    assert [c.number for c in tr.load_chapters(root)] == [2]


def test_no_chapters_anywhere_is_an_input_error(tmp_path):
    with pytest.raises(tr.ChapterError, match="no tutorial chapters found"):
        tr.chapter_dir(package="adcs_cli.no_such_package", fallback=tmp_path / "none")


def test_the_installed_package_finds_every_chapter_from_any_directory(tmp_path):
    code = (
        "from adcs_cli.cli.tutorial_runner import load_chapters\n"
        "print(' '.join(c.filename for c in load_chapters()))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, env=env
    )
    assert done.returncode == 0, done.stderr
    found = done.stdout.split()
    assert found == [c.filename for c in CHAPTERS]  # the same chapters, in order
    assert set(EXPECTED_CHAPTERS.values()) <= set(found)


# ---------------------------------------------------------------------------------------------
# adcs tutorial


def test_tutorial_lists_the_chapters(run_cli):
    result = run_cli("tutorial")
    assert result.exit_code == 0, result.stderr
    for chapter in CHAPTERS:
        assert chapter.filename in result.stdout
        assert chapter.title[:20] in result.stdout


def test_tutorial_shows_a_chapter_with_rich_markdown(run_cli):
    result = run_cli("tutorial", "3")
    assert result.exit_code == 0, result.stderr
    assert "03 The sun sensors" in result.stdout
    assert "$ adcs sunsensor --readings 0.5,0,0,0.3,0.81,0" in result.stdout
    assert "<details>" not in result.stdout and "<summary>" not in result.stdout
    assert "## " not in result.stdout  # headings are rendered, not shown raw
    assert run_cli("tutorial", "sun-sensors").stdout == result.stdout


# A sentence of chapter 3's answers, and one of its worked example.
ANSWER_3 = "If all six age alike"
EXAMPLE_3 = "In eclipse every face reads only"  # issue 11: the dark noise


def test_tutorial_hides_the_answers_and_says_how_to_see_them(run_cli):
    assert ANSWER_3 in _by_number(3).text  # the phrases below are really in the chapter
    result = run_cli("tutorial", "3")
    assert EXAMPLE_3 in result.stdout and "Exercises" in result.stdout
    assert ANSWER_3 not in result.stdout
    assert "Answers: adcs tutorial 3 --answers" in result.stdout


def test_tutorial_answers_shows_the_exercises_with_their_answers(run_cli):
    result = run_cli("tutorial", "3", "--answers")
    assert result.exit_code == 0, result.stderr
    assert "03 The sun sensors" in result.stdout and "Exercises and answers" in result.stdout
    assert "I_max = 2 mA" in result.stdout  # exercise 1
    assert ANSWER_3 in result.stdout
    assert EXAMPLE_3 not in result.stdout and "Pitfalls" not in result.stdout
    assert "--answers" not in result.stdout


@pytest.mark.parametrize("chapter", CHAPTERS, ids=lambda c: c.filename)
def test_every_chapter_has_answers_to_show(run_cli, chapter):
    hidden = run_cli("tutorial", str(chapter.number)).stdout
    shown = run_cli("tutorial", str(chapter.number), "--answers").stdout
    assert f"Answers: adcs tutorial {chapter.number} --answers" in hidden
    assert "Answers" in shown and len(shown.split()) > 40


@pytest.mark.parametrize(
    ("wanted", "number"),
    [
        ("julian", 1),
        ("JULIAN", 1),
        ("jul", 1),
        ("sun-v", 2),
        ("sun-s", 3),
        ("errata", 15),
        ("w", None),
    ],
)
def test_a_chapter_is_found_by_a_unique_start_of_its_name(wanted, number):
    if number is None:  # welcome, where-next and whole-chain all start with w
        with pytest.raises(tr.ChapterError, match="ambiguous"):
            tr.find_chapter(CHAPTERS, wanted)
    else:
        assert tr.find_chapter(CHAPTERS, wanted).number == number


def test_tutorial_by_prefix_shows_the_same_chapter(run_cli):
    assert run_cli("tutorial", "julian").stdout == run_cli("tutorial", "1").stdout


def test_an_ambiguous_prefix_names_the_candidates(run_cli):
    result = run_cli("tutorial", "sun")
    assert_input_error(result, "chapter", "ambiguous", "02-sun-vector", "03-sun-sensors")


class _RecordingPager:
    """A stand-in for the system pager (less): it records what it was given."""

    def __init__(self):
        self.shown = []

    def show(self, content):
        self.shown.append(content)


def _terminal(height, *, is_terminal=True):
    import io

    from rich.console import Console

    return Console(
        file=io.StringIO(), force_terminal=is_terminal, width=100, height=height, highlight=False
    )


@pytest.mark.parametrize(
    ("height", "is_terminal", "paged"),
    [(20, True, True), (100000, True, False), (20, False, False)],
)
def test_a_long_chapter_is_paged_only_on_a_terminal(height, is_terminal, paged, monkeypatch):
    from adcs_cli.cli import tutorial

    monkeypatch.delenv("LESS", raising=False)
    out, pager = _terminal(height, is_terminal=is_terminal), _RecordingPager()
    tutorial._show(_by_number(3), answers=False, out=out, pager=pager)
    assert bool(pager.shown) is paged
    text = pager.shown[0] if paged else out.file.getvalue()
    plain = re.sub(r"\x1b\[[0-9;]*m", "", text)
    assert "03 The sun sensors" in plain and "adcs tutorial 3 --run" in plain
    if paged:
        assert "\x1b[" in text  # styles=True: the pager gets the colours
        assert out.file.getvalue() == ""  # nothing but the pager writes
        assert os.environ["LESS"] == "-R"  # so that less shows the colours


def _chapter3_commands():
    steps = [s for b in tr.parse_blocks(_by_number(3).text) for s in b.steps]
    return [s.source for s in steps if s.kind == "console"]


def test_tutorial_run_yes_runs_every_command_live(run_cli):
    result = run_cli("tutorial", "3", "--run", "--yes")
    assert result.exit_code == 0, result.stderr
    for command in _chapter3_commands():
        assert f"$ {command}\n" in result.stdout
    assert "s = d / |d| = (0.500978, -0.300587, 0.811584)" in result.stdout
    assert "error: all six sun-sensor readings are zero" in result.stdout
    assert "Enter: run it" not in result.stdout


def test_tutorial_run_pauses_before_each_command(run_cli):
    commands = _chapter3_commands()
    result = run_cli("tutorial", "3", "--run", input="\n" * len(commands))
    assert result.exit_code == 0, result.stderr
    assert result.stdout.count("Enter: run it, q: quit") == len(commands)
    assert "0.811584" in result.stdout and "Done" in result.stdout


def test_tutorial_run_stops_on_q(run_cli):
    result = run_cli("tutorial", "3", "--run", input="q\n")
    assert result.exit_code == 0, result.stderr
    assert "stopped." in result.stdout and "0.811584" not in result.stdout


@pytest.mark.parametrize("bad", ["99", "16", "sun", "abc"])
def test_tutorial_bad_chapter_is_an_input_error(run_cli, bad):
    assert_input_error(run_cli("tutorial", bad), "chapter")


@pytest.mark.parametrize(
    "args", [("--run",), ("--yes",), ("3", "--yes"), ("--answers",), ("3", "--answers", "--run")]
)
def test_tutorial_option_misuse_is_an_input_error(run_cli, args):
    assert_input_error(run_cli("tutorial", *args), "--")
