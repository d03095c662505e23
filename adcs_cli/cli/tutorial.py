"""``adcs tutorial``: the guided course, one chapter per step of the chain.

``adcs tutorial`` lists the chapters. ``adcs tutorial N`` shows chapter N in the terminal (rich
Markdown, paged when it is longer than the terminal) with the answers hidden; ``--answers`` shows
the exercises with their answers. ``adcs tutorial N --run`` runs the chapter's commands one by
one, live, pausing before each (``--yes``: without pausing). The chapters and the block parser
live in :mod:`adcs_cli.cli.tutorial_runner`; only typer and the standard library are imported here.
"""

import contextlib
import os
import re
import shutil
import sys
from typing import Annotated

import typer

from adcs_cli.cli.common import console, guarded


def _list(chapters):
    from adcs_cli.cli.teaching import Column, prose, show, table, unbroken

    columns = (
        Column("no.", justify="right"),
        Column("chapter", wrap=True),
        Column("file"),  # a file name cut short cannot be found
    )
    rows = [(str(c.number), c.title, c.filename) for c in chapters]
    show(
        [
            table("The adcs course: one chapter per step", columns, rows),
            prose(
                f"Read one: {unbroken('adcs tutorial N')}, or the start of its name "
                f"({unbroken('adcs tutorial 0')}, {unbroken('adcs tutorial julian')}). Its "
                f"answers: {unbroken('adcs tutorial N --answers')}. Run its commands as you "
                f"read: {unbroken('adcs tutorial N --run')} (--yes: without pausing). The same "
                "files read well on GitHub/GitLab in tutorials/."
            ),
        ],
        markup=False,
    )


ANSWERS = re.compile(r"<details>\s*<summary>(.*?)</summary>(.*?)</details>", re.DOTALL)


def _terminal_markdown(chapter, *, answers):
    """The chapter for a terminal: the <details> answers hidden, or (``answers``) shown.

    Hidden, each answer block becomes a line saying how to see it. With ``answers`` the result
    is only the exercises with their answers, the part a reader wants after trying them.
    """
    if not answers:
        hint = f"*Answers: `adcs tutorial {chapter.number} --answers`*"
        return ANSWERS.sub(hint, chapter.text)
    exercises = re.search(r"^## Exercises.*?(?=^## |\Z)", chapter.text, re.DOTALL | re.MULTILINE)
    part = exercises.group(0) if exercises else chapter.text
    title = f"# {chapter.number:02d} {chapter.title}\n\n## Exercises and answers\n"
    return title + ANSWERS.sub(r"**\1**\n\2", part.split("\n", 1)[1])


def _show(chapter, *, answers, out=None, pager=None):
    from rich.markdown import Markdown

    out = console() if out is None else out
    markdown = Markdown(_terminal_markdown(chapter, answers=answers))
    if answers:
        footer = f"\n(the whole chapter: `adcs tutorial {chapter.number}`)"
    else:
        footer = (
            f"\n(tutorials/{chapter.filename}; run its commands with "
            f"`adcs tutorial {chapter.number} --run`)"
        )
    paged = _is_long(out, markdown)
    if paged:
        os.environ.setdefault("LESS", "-R")  # less shows colours only with -R; keep the reader's
    with out.pager(pager, styles=True) if paged else contextlib.nullcontext():
        out.print(markdown)
        out.print(footer)


def _is_long(out, renderable):
    """Whether to page: only on a terminal, and only if the text is taller than the screen."""
    if not out.is_terminal:
        return False
    return len(out.render_lines(renderable, out.options, pad=False)) > out.height


def _run(chapter, *, yes):
    from adcs_cli.cli import tutorial_runner as tr

    steps = [
        step
        for block in tr.parse_blocks(chapter.text, filename=chapter.filename)
        for step in block.steps
        if step.kind == "console"
    ]
    out = sys.stdout
    colour = out.isatty()
    columns = shutil.get_terminal_size((100, 50)).columns
    out.write(f"Chapter {chapter.number}: {chapter.title} ({len(steps)} commands)\n")
    for index, step in enumerate(steps, start=1):
        out.write(f"\n[{index}/{len(steps)}] $ {step.source}\n")
        if not yes and not _go_on():
            out.write("stopped.\n")
            return
        code = tr.stream_command(step.source, out=out, colour=colour, columns=columns)
        if code != 0:
            out.write(f"(exit status {code})\n")
    out.write(
        "\nDone: every command of the chapter ran. The exercises are in the chapter; their "
        f"answers: adcs tutorial {chapter.number} --answers\n"
    )


def _go_on():
    """Pause before a command: Enter runs it, q (or the end of input) stops."""
    sys.stdout.write("  Enter: run it, q: quit > ")
    sys.stdout.flush()
    answer = sys.stdin.readline()
    if not sys.stdin.isatty():  # a terminal echoes the Enter; piped input does not
        sys.stdout.write("\n")
    return bool(answer) and answer.strip().lower() not in ("q", "quit")


def register(app):
    """Add ``adcs tutorial``."""

    @app.command("tutorial")
    @guarded
    def tutorial(
        chapter: Annotated[
            str | None,
            typer.Argument(
                metavar="[CHAPTER]",
                help="Chapter number (0-15), name or start of a name, e.g. 3, sun-sensors, julian; "
                "none: the list.",
                show_default=False,
            ),
        ] = None,
        run: Annotated[
            bool, typer.Option("--run", help="Run the chapter's commands one by one, live.")
        ] = False,
        yes: Annotated[
            bool, typer.Option("--yes", help="With --run: do not pause between commands.")
        ] = False,
        answers: Annotated[
            bool,
            typer.Option("--answers", help="Show the chapter's exercises with their answers."),
        ] = False,
    ):
        """The guided course: list the chapters, read one, or run its commands.

        A chapter is named by its number or by the start of its name (julian: 01-julian-date).
        The answers to its exercises are hidden; --answers shows them. A long chapter opens in
        a pager (less) when the output is a terminal. --run runs the chapter's `adcs` commands
        (its console blocks) live; the Python examples are for you to type.

        Each chapter covers one step of the chain (thesis Figure 12): why the satellite needs it,
        the formula with the thesis' equation numbers, a worked example with the real output,
        what to look at in the viewer (adcs viz --step N), exercises and pitfalls.

        Examples: adcs tutorial ; adcs tutorial julian ; adcs tutorial 3 --answers ;
        adcs tutorial 3 --run --yes
        """
        from adcs_cli.cli import tutorial_runner as tr

        chapters = tr.load_chapters()
        if chapter is None:
            if run or yes or answers:
                raise tr.TutorialUsageError(
                    "--run, --yes and --answers need a chapter, e.g. adcs tutorial 3 --run"
                )
            _list(chapters)
            return
        if yes and not run:
            raise tr.TutorialUsageError("--yes only goes with --run: adcs tutorial N --run --yes")
        if answers and run:
            raise tr.TutorialUsageError(
                "--answers does not go with --run: adcs tutorial N --answers shows the answers"
            )
        found = tr.find_chapter(chapters, chapter)
        if run:
            _run(found, yes=yes)
        else:
            _show(found, answers=answers)
