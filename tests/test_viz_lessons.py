"""Teaching text written once (adcs_cli/lessons.py), rendered by the tour and by the CLI, and
quoted by the chapters as written."""

import re
from pathlib import Path

import pytest

from adcs_cli import lessons

CHAPTERS = sorted((Path(__file__).resolve().parent.parent / "tutorials").glob("[0-9][0-9]-*.md"))
QUOTE_START_WORDS = 6  # a chapter sentence starting with these many words of a lesson quotes it


def _plain(text):
    """Text as a reader sees it: no markdown emphasis or code marks, one space between words."""
    text = re.sub(r"[*`]", "", text)
    return re.sub(r"\s+", " ", text).strip()


def _sentences(text):
    """The lesson's sentences that hold no placeholder (those a chapter could quote)."""
    parts = re.split(r"(?<=[.!?])\s+(?=[A-Z])", _plain(text))
    return [p for p in parts if "{" not in p and len(p.split()) >= QUOTE_START_WORDS + 2]


def _all_lessons():
    shared = {
        "WHY_NOON": lessons.WHY_NOON,
        "TLE_IS_A_FIT": lessons.TLE_IS_A_FIT,
        "NO_SUN_IN_ECLIPSE": lessons.NO_SUN_IN_ECLIPSE,
        "ONE_VECTOR_IS_NOT_ENOUGH": lessons.ONE_VECTOR_IS_NOT_ENOUGH,
    }
    tour = {f"TOUR[{i}]": words.text for i, words in enumerate(lessons.TOUR)}
    return {**shared, **tour}


def _chapter_quotes():
    """(lesson, sentence, chapter, matches) for every chapter sentence that starts a lesson's."""
    found = []
    for path in CHAPTERS:
        chapter = _plain(path.read_text(encoding="utf-8"))
        for name, text in _all_lessons().items():
            for sentence in _sentences(text):
                start = " ".join(sentence.split()[:QUOTE_START_WORDS])
                if start in chapter:
                    found.append((name, sentence, path.name, sentence in chapter))
    return found


def test_every_chapter_quote_of_a_lesson_matches_the_lesson():
    quotes = _chapter_quotes()
    assert quotes, "no chapter quotes a lesson: the check below would check nothing"
    wrong = [(name, chapter, sentence) for name, sentence, chapter, ok in quotes if not ok]
    assert wrong == []


def test_the_tour_renders_the_lessons():
    from adcs_viz import tour

    assert [step.words for step in tour.STEPS] == list(lessons.TOUR)
    values = {
        "jd": "2454730.017825",
        "period_min": "91.6",
        "b_nT": "22 405",
        "error": "here 0.34° off",
        "eclipse_note": "",
        "albedo_note": "",
    }
    for index, words in enumerate(lessons.TOUR):
        shown = tour.markdown(index, values)
        assert words.title in shown and words.equations in shown
        assert f"{index + 1}/{len(lessons.TOUR)}" in shown
    assert _plain(lessons.NO_SUN_IN_ECLIPSE) in _plain(tour.markdown(2, values))
    assert _plain(lessons.WHY_NOON) in _plain(tour.markdown(0, values))


def test_the_cli_prints_the_same_lessons(run_cli):
    from adcs_cli.cli import julian, tle

    assert julian.WHY_NOON is lessons.WHY_NOON
    assert lessons.TLE_IS_A_FIT in tle.LESSON
    teaching = run_cli("sunsensor", "--readings", "0.5,0,0,0.3,0.8,0")
    assert teaching.exit_code == 0
    assert lessons.NO_SUN_IN_ECLIPSE in _plain(teaching.stdout)
    assert _plain(lessons.WHY_NOON) in _plain(run_cli("julian", "2018-03-13T15:21").stdout)


@pytest.mark.parametrize("name", ["WHY_NOON", "TLE_IS_A_FIT", "NO_SUN_IN_ECLIPSE"])
def test_shared_lessons_are_plain_sentences(name):
    text = getattr(lessons, name)
    # Rendered by rich and by markdown alike: no markup of either, no placeholders.
    assert not re.search(r"[\[\]*_`{}<>]", text), text
    assert text.endswith(".")


def test_chapter_12_shows_the_filters_formulas_as_adcs_filter_prints_them():
    """The MEKF's steps are written once (lessons.FILTER_STEPS): the CLI prints them, chapter 12
    quotes the formulas of propagation, update and reset line for line."""
    chapter = next(p for p in CHAPTERS if p.name.startswith("12-")).read_text(encoding="utf-8")
    lines = {line.strip() for line in chapter.splitlines()}
    quoted = [s for s in lessons.FILTER_STEPS if s.name in ("propagate", "update", "reset")]
    assert len(quoted) == 3
    for step in quoted:
        for formula in step.formulas:
            assert formula in lines, formula
