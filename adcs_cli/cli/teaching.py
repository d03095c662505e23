"""Width-aware teaching text: prose that wraps at the terminal's width, display lines that never do.

Every command writes its teaching output as a list of *items* and prints it with :func:`show`:

- a ``str`` is a **display line**: a formula, a vector, a matrix row, a column ruler, a short
  label and value. It is printed as written and never wrapped, so write it to fit in 80 columns
  (split a long formula into aligned lines by hand, shorten a label).
- :func:`prose` is a **paragraph**: it wraps at the terminal's width (up to
  :data:`PROSE_MAX_COLUMNS`), breaking only at a space that may break. It never breaks

  - between a number and its unit: ``10.5 deg``, ``148,696,019 km``, ``15:21:00 UTC``;
  - around an operator: ``JD = 2458191.139583 d``, ``L >> 1``, ``1 deg -> a_sun``;
  - inside a parenthesised or bracketed list: ``(+0.656059, +0.000000, -0.754710)``;
  - after ``eq.``, ``eqs.``, ``sec.`` or ``fig.``: ``eq. (9)``;
  - inside a span marked :func:`unbroken`: a command, a path with spaces, a formula such as
    ``B = U S V^T`` whose terms are not joined by operators.

- :func:`rule` is a heading rule; a title too long for one line is written as a paragraph
  over a plain rule instead of being cut.
- :func:`table` is a table whose columns fit the terminal: ``Column(wrap=False)`` columns
  (numbers, values with units) are never wrapped; ``Column(wrap=True)`` columns (words) wrap as
  prose does and share the rest of the width where it saves the most lines (then by ``ratio``).
- ``""`` is an empty line; anything else (a rich renderable) is printed by rich as it is.

A glued run longer than the line (a very long equation) is not broken: it runs past the edge,
which ``tests/test_columns.py`` catches at ``COLUMNS=80``. A new command follows the same
pattern::

    from adcs_cli.cli.teaching import prose, rule, show, unbroken

    show([
        rule("[bold]The step[/] (thesis eq. 9)"),
        "eq. (9)  lambda = L + 1.915 sin g + 0.020 sin 2g",   # display: fits 80 by hand
        prose(f"The result is {x:.3f} deg; run {unbroken('adcs sun --json')} for the JSON."),
    ])

Texts shared with the viewer (:mod:`adcs_cli.lessons`) are plain sentences: the CLI shows them
with :func:`prose`, so the rules above protect their numbers without any marking.
"""

import re
from dataclasses import dataclass

# Prose wraps at the terminal's width, but no wider than this: lines much longer than about
# 120 characters are hard to read back to their start.
PROSE_MAX_COLUMNS = 120

NO_BREAK_SPACE = "\u00a0"


def _word_set(text):
    """The words of ``text`` as a set (the lists below read better without quotes)."""
    return frozenset(text.split())


# Tokens that bind to both neighbours: an equation never breaks around them.
OPERATORS = _word_set(
    "= == != ~ ≈ < > <= >= << >> ≤ ≥ -> <- => <=> → ← ⇔ + - − * / // × · ± +/- @ ^ | := mod"
)
# Function names bind to both neighbours as operators do ("1.915 sin g", "1 + tr A").
FUNCTIONS = _word_set("sin cos tan asin acos atan atan2 sqrt exp log log2 log10 tr det diag")
# Tokens that bind to the token after them ("eq. (9)", "sec. 3.2", "JD 2458191.5").
LABELS = _word_set(
    "eq. eqs. Eq. Eqs. sec. Sec. fig. Fig. no. No. chapter Chapter table Table figure Figure "
    "JD JDN MJD jd fr lat lon"
)
# Units that bind to the number before them ("10.5 deg"), as the teaching texts write them.
UNITS = _word_set(
    """
    deg deg^2 deg/s deg/h deg/day rad rad^2 rad^-2 rad/s rad/min mrad urad µrad arcsec arcmin " '
    km km^2 km^3 km/s km^3/s^2 m m/s cm mm um µm nm s s^-1 ms us µs ns min h d day days
    rev rev/day rev/day^2 rev/day^3
    yr year years nT nT^2 uT µT mT G T AU UTC TT UT1 TAI K W mW Hz kHz MHz % dB B KB kB MB
    KiB MiB bit bits byte bytes cycles flops sigma σ x × I_max
    January February March April May June July August September October November December
    BC AD
    """
)
_TRAILING = ",.;:)]}'\"!?"
_BRACKETED = re.compile(r"\([^()]*\)|\[[^\[\]]*\]")
# A command quoted in prose: 'adcs sun --json' or `adcs sun --json`.
_QUOTED_COMMAND = re.compile(r"'adcs [^']*'|`[^`]*`")
# A list of numbers or short symbols: "+0.656059, +0.000000, -0.754710", "1, 1, d", "jd, fr".
_ITEM = r"\s*(?:[-+−]?[0-9][^\s,]*|[^\s,]{1,5})\s*"
_LIST_OF_TOKENS = re.compile(rf"{_ITEM}(?:,{_ITEM})+")
_EXPONENT = re.compile(r"[0-9][eE][-+]?[0-9]")


@dataclass(frozen=True)
class Prose:
    """A paragraph: wrapped at the terminal's width, continuation lines indented by ``hang``."""

    text: str
    indent: str
    hang: str


@dataclass(frozen=True)
class Column:
    """A column of :func:`table`: its header, whether it wraps, its share of the free width."""

    header: str
    wrap: bool = False
    ratio: int = 1
    justify: str = "left"


@dataclass(frozen=True)
class Table:
    """Rows of plain-text cells (no markup; a newline starts a new line in a cell)."""

    title: str
    columns: tuple
    rows: tuple


@dataclass(frozen=True)
class Rule:
    """A heading rule (rich's ``Rule``) with a title in rich markup."""

    title: str


def prose(text, *, indent=None, hang=None):
    """A paragraph of ``text`` (rich markup allowed when shown with markup).

    ``indent`` (spaces, or a number of them) starts the first line; by default the text's own
    leading spaces. ``hang`` starts the continuation lines; by default the same as ``indent``.
    A newline in ``text`` starts a new line of the same paragraph.
    """
    stripped = text.lstrip(" ")
    if indent is None:
        indent = text[: len(text) - len(stripped)]
    indent = " " * indent if isinstance(indent, int) else indent
    hang = indent if hang is None else (" " * hang if isinstance(hang, int) else hang)
    return Prose(stripped, indent, hang)


def unbroken(text):
    """``text`` as one span that a paragraph never breaks (its spaces become no-break spaces)."""
    return str(text).replace(" ", NO_BREAK_SPACE)


def unbroken_in(text, spans):
    """``text`` with each of ``spans`` (formulas it quotes) made :func:`unbroken`.

    For text written elsewhere (a core module's explanation) whose formulas the automatic
    rules cannot see: ``unbroken_in(note, ["b^2 acos((c - x)/b) - c y"])``.
    """
    for span in spans:
        text = text.replace(span, unbroken(span))
    return text


def rule(title=""):
    """A heading rule with ``title``, always rich markup (escape what a user supplied)."""
    return Rule(title)


def table(title, columns, rows):
    """A table that fits the terminal (see :class:`Column`); ``title`` (plain text) may be ""."""
    return Table(title, tuple(columns), tuple(tuple(str(c) for c in row) for row in rows))


def prose_width(out):
    """The width paragraphs wrap at on console ``out``: the terminal's, at most the maximum."""
    return max(20, min(out.width, PROSE_MAX_COLUMNS))


# --- where a paragraph may break ------------------------------------------------------------


def _is_number(token):
    """A number, or a term that ends in one ("(0.5", "sqrt(0.1/3)"): what a unit may follow."""
    end = token.rstrip(")")
    return bool(end) and end[-1].isdigit()


def _glued(left, right):
    """Whether the space between the tokens ``left`` and ``right`` must not break."""
    bare_left, bare_right = left.strip("([{"), right.rstrip(_TRAILING)
    if {left, right, bare_left, bare_right} & (OPERATORS | FUNCTIONS) or left in LABELS:
        return True
    return _is_number(left) and right.rstrip(_TRAILING) in UNITS


def _protected_ranges(plain):
    """Character ranges a paragraph never breaks inside: bracketed lists (vectors), commands."""
    ranges = []
    for match in _BRACKETED.finditer(plain):
        inside = match.group()[1:-1]
        letters = re.sub(r"[A-Za-z_]", "a", _EXPONENT.sub("0", inside))
        if _LIST_OF_TOKENS.fullmatch(inside) or "a" not in letters:
            ranges.append(match.span())
    return ranges + [match.span() for match in _QUOTED_COMMAND.finditer(plain)]


def words(plain):
    """The unbreakable words of one line of prose: ``(start, end)`` offsets into ``plain``.

    A word is a run of tokens (text between spaces) joined by spaces that must not break.
    """
    tokens = [m.span() for m in re.finditer(r"[^ ]+", plain)]
    if not tokens:
        return []
    protected = _protected_ranges(plain)
    out = [list(tokens[0])]
    for (a_start, a_end), (b_start, b_end) in zip(tokens, tokens[1:], strict=False):
        inside = any(start < a_end and b_start < end for start, end in protected)
        if inside or _glued(plain[a_start:a_end], plain[b_start:b_end]):
            out[-1][1] = b_end
        else:
            out.append([b_start, b_end])
    return [tuple(w) for w in out]


def wrap_offsets(plain, *, width, first, rest, spans=None):
    """Greedy line breaking of one line of prose: ``(start, end)`` offsets of each output line.

    ``first`` and ``rest`` are the widths the indents take on the first and later lines. A word
    longer than a line gets a line of its own (and runs past the edge). ``spans``: the line's
    :func:`words`, if already known.
    """
    from rich.cells import cell_len

    lines = []
    for start, end in words(plain) if spans is None else spans:
        room = width - (first if len(lines) == 1 else rest)
        if lines and cell_len(plain[lines[-1][0] : end]) <= room:
            lines[-1][1] = end
        else:
            lines.append([start, end])
    return [tuple(line) for line in lines]


def wrap(text, *, width, indent="", hang=""):
    """``text`` (plain, no markup) wrapped as :func:`show` wraps a paragraph: a list of lines."""
    lines = []
    for part in text.split("\n"):
        spans = wrap_offsets(part, width=width, first=len(indent), rest=len(hang)) or [(0, 0)]
        for start, end in spans:
            lead = hang if lines else indent
            lines.append(lead + part[start:end].replace(NO_BREAK_SPACE, " "))
    return lines


# --- printing ---------------------------------------------------------------------------------


def _paragraph_lines(item, width, markup):
    """The lines of a paragraph as rich Texts (markup read once, so a style may span lines)."""
    from rich.text import Text

    whole = Text.from_markup(item.text) if markup else Text(item.text)
    first, rest = len(item.indent), len(item.hang)
    lines = []
    for part in whole.split("\n", allow_blank=True):
        spans = wrap_offsets(part.plain, width=width, first=first, rest=rest) or [(0, 0)]
        for start, end in spans:
            line = Text(item.hang if lines else item.indent)
            line.append_text(part[start:end])
            line.plain = line.plain.replace(NO_BREAK_SPACE, " ")
            lines.append(line)
    return lines


# rich's box.SIMPLE_HEAD without its edges: three columns (padding, the invisible vertical line,
# padding) between two columns, nothing at the sides.
_TABLE_EDGES = 0
_TABLE_GAP = 3


def _cell_width(cell):
    from rich.cells import cell_len

    return max(cell_len(line) for line in cell.split("\n"))


def _longest_word(cell):
    from rich.cells import cell_len

    return max(
        (cell_len(line[a:b]) for line in cell.split("\n") for a, b in words(line)), default=0
    )


def column_widths(columns, rows, width):
    """The width of each column of a table ``width`` columns wide.

    Fixed columns are as wide as their widest cell. The wrapped ones start at their longest
    word; the free width then goes, a few columns at a time, where it saves the most lines of
    the table, and what is left (when nothing saves a line) by ``ratio``, no column wider than
    its widest cell.
    """
    cells = [[c.header, *(row[i] for row in rows)] for i, c in enumerate(columns)]
    natural = [max(_cell_width(cell) for cell in column) for column in cells]
    least = [
        max(_longest_word(cell) for cell in column) if c.wrap else natural[i]
        for i, (c, column) in enumerate(zip(columns, cells, strict=True))
    ]
    widths = list(least)
    free = width - _TABLE_EDGES - _TABLE_GAP * (len(columns) - 1) - sum(widths)
    lines = _LineCounts(cells)
    while free > 0:
        step = _best_step(columns, widths, natural, free, lines)
        if step is None:
            break
        column, extra = step
        widths[column] += extra
        free -= extra
    _share_by_ratio(columns, widths, natural, free)
    return widths


class _LineCounts:
    """How many lines each cell takes at a given column width (remembered)."""

    def __init__(self, cells):
        self.words = [[[words(line) for line in cell.split("\n")] for cell in col] for col in cells]
        self.plain = [[cell.split("\n") for cell in col] for col in cells]
        self.known = {}

    def __call__(self, column, row, width):
        key = column, row, width
        if key not in self.known:
            self.known[key] = sum(
                max(1, len(wrap_offsets(line, width=width, first=0, rest=0, spans=spans)))
                for line, spans in zip(
                    self.plain[column][row], self.words[column][row], strict=True
                )
            )
        return self.known[key]

    def height(self, widths):
        """The table's lines (header included) at these column widths."""
        rows = len(self.plain[0])
        return sum(max(self(c, r, w) for c, w in enumerate(widths)) for r in range(rows))


def _best_step(columns, widths, natural, free, lines):
    """(column, extra width) that saves the most lines per column of width, or None."""
    now = lines.height(widths)
    best, best_gain = None, 0.0
    for i, column in enumerate(columns):
        if not column.wrap:
            continue
        for extra in range(1, min(free, natural[i] - widths[i]) + 1):
            trial = [*widths[:i], widths[i] + extra, *widths[i + 1 :]]
            saved = now - lines.height(trial)
            if saved > 0:
                gain = saved / extra
                if gain > best_gain:
                    best, best_gain = (i, extra), gain
                break
    return best


def _share_by_ratio(columns, widths, natural, free):
    """Give ``free`` columns to the wrapped columns by their ratio, up to their widest cell."""
    growing = [i for i, c in enumerate(columns) if c.wrap and widths[i] < natural[i]]
    while free > 0 and growing:
        total_ratio = sum(columns[i].ratio for i in growing)
        given = 0
        for i in growing:
            share = max(1, free * columns[i].ratio // total_ratio)
            step = min(share, natural[i] - widths[i], free - given)
            widths[i] += step
            given += step
        free -= given
        growing = [i for i in growing if widths[i] < natural[i]]
        if not given:
            break


def _rich_table(item, width):
    from rich import box
    from rich.table import Table as RichTable
    from rich.text import Text

    widths = column_widths(item.columns, item.rows, width)
    out = RichTable(box=box.SIMPLE_HEAD, pad_edge=False, show_edge=False)
    for column, w in zip(item.columns, widths, strict=True):
        out.add_column(
            column.header, justify=column.justify, width=w, no_wrap=True, overflow="fold"
        )
    for row in item.rows:
        cells = []
        for column, w, cell in zip(item.columns, widths, row, strict=True):
            lines = wrap(cell, width=w) if column.wrap else cell.split("\n")
            cells.append(Text("\n".join(lines)))
        out.add_row(*cells)
    return out


def _rule_fits(title, width):
    from rich.cells import cell_len
    from rich.text import Text

    return cell_len(Text.from_markup(title).plain) + 4 <= width


def show(items, *, markup=True, out=None):
    """Print teaching items (see the module's docstring) on ``out`` (a rich console).

    ``markup``: whether the strings are rich markup (escape what a user supplied with
    :func:`adcs_cli.cli.common.user_text`) or plain text.
    """
    from rich.rule import Rule as RichRule
    from rich.text import Text

    if out is None:
        from adcs_cli.cli.common import console

        out = console()
    width = prose_width(out)
    for item in items:
        if isinstance(item, str):
            line = Text.from_markup(item) if markup else Text(item)
            line.plain = line.plain.replace(NO_BREAK_SPACE, " ")
            out.print(line, soft_wrap=True)
        elif isinstance(item, Prose):
            for line in _paragraph_lines(item, width, markup):
                out.print(line, soft_wrap=True)
        elif isinstance(item, Table):
            if item.title:
                show([prose(item.title)], markup=False, out=out)
            out.print(_rich_table(item, out.width))
            out.print()
        elif isinstance(item, Rule):  # the title is always markup (escape what users supply)
            if _rule_fits(item.title, out.width):
                out.print(RichRule(Text.from_markup(item.title)))
            else:
                show([prose(item.title)], out=out)
                out.print(RichRule())
        else:
            out.print(item)
