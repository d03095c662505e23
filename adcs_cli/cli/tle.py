"""``adcs tle``: two-line element sets. ``adcs tle parse`` reads them column by column.

The sub-app also hosts ``adcs tle propagate`` (module :mod:`adcs_cli.cli.tle_propagate`).
Other commands that take a TLE file use :func:`load_sets` and :func:`load_one`, so that every
command reads files, stdin and the bundled sample the same way and with the same errors.
"""

import sys

import typer

from adcs_cli import lessons
from adcs_cli.cli import common
from adcs_cli.cli.common import JSON_HELP, guarded

tle_app = typer.Typer(
    help="TLEs: parse them column by column, propagate them with SGP4.\n\n"
    "Examples: adcs tle parse ; adcs tle parse my.tle --json",
    no_args_is_help=True,
)

BUNDLED_SOURCE = "bundled sample.tle"
STDIN_SOURCE = "<stdin>"


def register(app):
    """Add ``adcs tle`` (with ``parse`` and ``propagate``) to the main app."""
    from adcs_cli.cli import tle_propagate

    tle_propagate.register(tle_app)
    app.add_typer(tle_app, name="tle")


# ---------------------------------------------------------------------------------------------
# Reading TLE input, shared with the other commands

READ_CHUNK_BYTES = 1 << 20  # 1 MiB at a time: binary data is refused at its first chunk


def _chunks(stream, source):
    """Text chunks of a binary stream: UTF-8 (a byte-order mark dropped), bounded in size.

    A NUL byte or bytes that are not UTF-8 mean a binary file: an input error at the first
    chunk that shows it, so ``/dev/zero`` or ``/dev/urandom`` are refused at once, and an endless
    stream stops at :data:`~adcs_cli.core.tle.MAX_INPUT_BYTES`.
    """
    import codecs

    from adcs_cli.core.tle import MAX_INPUT_BYTES, TleFileError

    decoder = codecs.getincrementaldecoder("utf-8-sig")()
    offset = 0
    while data := stream.read(READ_CHUNK_BYTES):
        nul = data.find(b"\x00")
        if nul >= 0:
            raise TleFileError(
                f"{source}: a NUL byte at offset {offset + nul}: this is a binary file, not a "
                "text file of TLEs"
            )
        if offset + len(data) > MAX_INPUT_BYTES:
            raise TleFileError(
                f"{source}: more than {MAX_INPUT_BYTES // 2**20} MB, the limit for a TLE file "
                "(the whole public catalogue is about 5 MB); split it"
            )
        pending = decoder.getstate()[0]
        try:
            text = decoder.decode(data)
        except UnicodeDecodeError as exc:
            byte = (pending + data)[exc.start]
            raise TleFileError(
                f"{source}: byte 0x{byte:02x} at offset {offset - len(pending) + exc.start} is "
                "not UTF-8 text: is this a binary file rather than TLEs?"
            ) from None
        offset += len(data)
        yield text
    try:
        yield decoder.decode(b"", final=True)
    except UnicodeDecodeError:
        raise TleFileError(
            f"{source}: the last bytes are a cut UTF-8 character: is this a binary file?"
        ) from None


def _open(path):
    """The file opened to read bytes; a missing, directory or unreadable path is an input error."""
    from adcs_cli.core.errors import shown
    from adcs_cli.core.tle import TleFileError

    try:
        return open(path, "rb")  # noqa: SIM115 (closed by iter_sets)
    except FileNotFoundError:
        raise TleFileError(f"TLE file {shown(path)} does not exist") from None
    except IsADirectoryError:
        raise TleFileError(f"{shown(path)} is a directory, not a TLE file") from None
    except PermissionError:
        raise TleFileError(f"TLE file {shown(path)} cannot be read: permission denied") from None
    except OSError as exc:
        raise TleFileError(f"TLE file {shown(path)} cannot be read: {exc.strerror}") from None


def iter_sets(path):
    """The element sets of ``path``, one at a time: None -> the bundled sample, '-' -> stdin.

    Read in chunks and parsed set by set, so memory does not grow with the file and a command
    that needs one set stops reading there. Raises :class:`~adcs_cli.core.tle.TleFileError` for
    a file that cannot be read as text and :class:`~adcs_cli.core.errors.TleError` for broken
    element sets (when they are reached).
    """
    from adcs_cli.core import tle

    if path is None:
        yield from tle.iter_tle_sets([tle.bundled_sample_text()], source=BUNDLED_SOURCE)
        return
    if path == "-":
        stream = getattr(sys.stdin, "buffer", None)
        if stream is None:  # a text-only stdin (some test harnesses): encode it back
            stream = _EncodedText(sys.stdin)
        yield from tle.iter_tle_sets(_chunks(stream, STDIN_SOURCE), source=STDIN_SOURCE)
        return
    with _open(path) as stream:
        yield from tle.iter_tle_sets(_chunks(stream, path), source=path)


class _EncodedText:
    """A text stream read as UTF-8 bytes (``read(n)`` only)."""

    def __init__(self, stream):
        self.stream = stream

    def read(self, size):
        return self.stream.read(size).encode("utf-8")


def load_sets(path):
    """All element sets of ``path`` as a list (see :func:`iter_sets`)."""
    return list(iter_sets(path))


def load_one(path, sat):
    """One element set of ``path`` (see :func:`iter_sets`): the first, or by number or name.

    Reading stops at the set chosen. A perigee below the Earth's surface is warned about.
    """
    import contextlib
    import warnings

    from adcs_cli.core.errors import AdcsInputError
    from adcs_cli.core.tle import select_set

    with contextlib.closing(iter_sets(path)) as sets:
        try:
            element_set = select_set(sets, sat)
        except AdcsInputError as exc:
            if type(exc) is not AdcsInputError:  # a broken file, not a miss
                raise
            raise AdcsInputError(f"--sat: {exc}") from None
    note = element_set.below_surface_note()
    if note:
        warnings.warn(note, UserWarning, stacklevel=2)
    return element_set


# Sputnik 1, the first satellite, was launched on 1957-10-04 (NSSDCA 1957-001B).
FIRST_LAUNCH = (1957, 10, 4)


def check_after_launch(element_set, moment, *, option="time"):
    """Refuse a time before the satellite was launched: no element set describes it.

    The launch year comes from the international designator (its first two digits, by the
    epoch-year rule: 57-99 -> 19xx); without one, the time must be after Sputnik 1's launch.
    SGP4 would give positions anyway (or a "decayed" error), and neither is true.
    """
    import datetime as dt

    from adcs_cli.core.errors import AdcsInputError
    from adcs_cli.core.timeutil import format_utc
    from adcs_cli.core.tle import four_digit_year

    designator = element_set.intl_designator
    if designator[:2].isdigit() and designator[:2].isascii():
        year = four_digit_year(int(designator[:2]))
        if moment < dt.datetime(year, 1, 1):
            raise AdcsInputError(
                f"--{option} {format_utc(moment)} is before {element_set.label} was launched "
                f"(international designator {designator}: launched in {year}); an element set "
                "describes an orbit only after the launch"
            )
    if moment < dt.datetime(*FIRST_LAUNCH):
        raise AdcsInputError(
            f"--{option} {format_utc(moment)} is before 1957-10-04, the launch of Sputnik 1, the "
            "first satellite: no element set describes such a time"
        )


def check_propagated(element_set, r_km, minutes_since_epoch):
    """Refuse SGP4 positions beyond :data:`~adcs_cli.cli.common.MAX_POSITION_KM` (no orbit).

    Far from its epoch SGP4's polynomials run away (the 2008 ISS set gives |r| = 9e18 km in the
    year 9999) without an error code; such numbers are not a position.
    """
    import numpy as np

    from adcs_cli.core.errors import PropagationError
    from adcs_cli.core.vectors import norm

    distance_km = np.asarray(norm(np.asarray(r_km, dtype=float)))
    bad = distance_km > common.MAX_POSITION_KM  # NaN rows (SGP4 errors) are raised elsewhere
    if np.any(bad):
        i = int(np.flatnonzero(bad.ravel())[0])
        days = float(np.ravel(minutes_since_epoch)[i]) / 1440.0
        raise PropagationError(
            f"{element_set.label}: SGP4 gives |r| = {float(distance_km.ravel()[i]):.3g} km at "
            f"{days:+,.1f} days from the TLE epoch, beyond {common.MAX_POSITION_KM:,.0f} km: that "
            "is no orbit; an element set cannot describe a time so far from its epoch"
        )


# ---------------------------------------------------------------------------------------------
# adcs tle parse

# Up to this many sets (the bundled sample's six) get their full field tables; more get one
# line each, and --sat picks one for the tables.
FULL_TABLES_MAX = 6


@tle_app.command("parse")
@guarded
def parse_command(
    file: str = typer.Argument(
        None,
        metavar="[FILE|-]",
        help="TLE file with 2- or 3-line sets; '-' reads stdin; none: the bundled sample.",
        show_default=False,
    ),
    sat: str | None = typer.Option(
        None,
        "--sat",
        metavar="NAME_OR_NUMBER",
        help="Only this set (name, start of a name, or catalog number), with its full tables.",
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """Read two-line element sets column by column (thesis tables 1-2).

    Prints, for every element set, the field table of the thesis filled with its values: the
    columns, the raw text, the value with its unit and what it means. Then the derived orbit
    (period, semi-major axis, perigee and apogee heights) and the checksums. A file of more
    than six sets gets one line per set; --sat picks one set for its full tables.

    Examples: adcs tle parse ; adcs tle parse my.tle --json ; adcs tle parse my.tle --sat
    25544 ; cat my.tle | adcs tle parse -
    """
    if sat is not None:
        element_set = load_one(file, sat)
        if json_output:
            common.print_json({"satellites": [element_set.contract_dict()]})
        else:
            _page(lambda out: _teach(out, [element_set]))
        return
    sets = iter_sets(file)
    if json_output:
        with common.stdout_when_done() as out:
            below = _stream_json(out, sets)
    else:
        below = _teach_all(sets, file)
    _warn_below_surface(below)


def _stream_json(out, sets):
    """``{"satellites": [...]}`` written set by set; the sets whose perigee is underground."""
    below = []
    out.write('{"satellites": [')
    for i, element_set in enumerate(sets):
        if i:
            out.write(", ")
        out.write(common.json_text(element_set.contract_dict()))
        if element_set.below_surface_note():
            below.append(element_set)
    out.write("]}\n")
    return below


def _warn_below_surface(below):
    """One warning for the sets whose perigee lies below the surface (their own, if just one)."""
    import warnings

    if len(below) == 1:
        warnings.warn(below[0].below_surface_note(), UserWarning, stacklevel=2)
    elif below:
        names = ", ".join(s.label for s in below[:5]) + (" ..." if len(below) > 5 else "")
        warnings.warn(
            f"{len(below)} element sets have a perigee below the Earth's surface ({names}); "
            "SGP4 stops with a decay error when such a satellite gets there",
            UserWarning,
            stacklevel=2,
        )


def _teach_all(sets, file):
    """Full tables for a few sets, else one line per set; returns the underground ones."""
    import itertools

    held = list(itertools.islice(sets, FULL_TABLES_MAX + 1))
    if len(held) <= FULL_TABLES_MAX:
        _page(lambda out: _teach(out, held))
        return [s for s in held if s.below_surface_note()]
    with common.stdout_when_done() as spool:
        below = _summary(spool, itertools.chain(held, sets), file)
        if _on_terminal():
            spool.seek(0)
            _pager(spool.read())
            spool.seek(0)
            spool.truncate()
    return below


# ---------------------------------------------------------------------------------------------
# Teaching text


def _value_text(element_set, spec, raw):
    """The value of one field, as the table shows it (its unit is in the field's name)."""
    from adcs_cli.core import tle

    if spec.name == "checksum":
        line = element_set.line1 if spec.line == 1 else element_set.line2
        return f"{raw} (computed {tle.checksum(line)}, verified)"
    if spec.key is None:
        return raw.strip()
    value = getattr(element_set, spec.key)
    if spec.key == "satnum":
        return f"{value}" + (f" (Alpha-5 '{raw}')" if raw[0].isalpha() else "")
    if spec.key == "epoch_year":
        return f"{value} ('{raw}' -> {'19' if value < 2000 else '20'}xx)"
    if spec.key == "epoch_day":
        return f"{value:.8f}"
    if spec.key == "intl_designator":
        return value or "(blank)"
    if isinstance(value, float):
        return format(value, _FLOAT_FORMATS.get(spec.key, ".10g"))
    return f"{value}"


def _field_text(spec):
    """The field's name with its unit: ``inclination [deg]``."""
    from adcs_cli.cli.teaching import unbroken

    return f"{spec.name} [{unbroken(spec.unit)}]" if spec.unit else spec.name


# Small derivatives and B* read best in exponent form, as the TLE itself writes them.
_FLOAT_FORMATS = {
    "ndot_over_2_rev_per_day2": ".5e",
    "nddot_over_6_rev_per_day3": ".5e",
    "bstar_per_earth_radius": ".5e",
    "eccentricity": ".7f",
}


def _ruler():
    """Two lines of column numbers to hold a TLE line against."""
    tens = "".join(str(c // 10 % 10) if c % 10 == 0 else " " for c in range(1, 70))
    ones = "".join(str(c % 10) for c in range(1, 70))
    return tens, ones


def _field_table(element_set, line_number):
    from adcs_cli.cli.teaching import Column, table
    from adcs_cli.core import tle

    text = element_set.line1 if line_number == 1 else element_set.line2
    columns = (
        Column("cols"),
        Column("field [unit]", wrap=True, ratio=2),
        Column("raw"),
        Column("value", wrap=True, ratio=1),
        Column("meaning", wrap=True, ratio=5),
    )
    rows = [
        (
            spec.columns,
            _field_text(spec),
            f"'{raw}'",
            _value_text(element_set, spec, raw),
            spec.meaning,
        )
        for spec in tle.FIELDS
        if spec.line == line_number
        for raw in (spec.raw(text),)
    ]
    return table(f"Table {line_number}: the fields of TLE line {line_number}", columns, rows)


def _derived_table(element_set):
    from adcs_cli.cli.teaching import Column, table
    from adcs_cli.core import tle

    e = element_set
    year_start = f"{e.epoch_year}-01-01 00:00"
    rows = (
        (
            "epoch (UTC)",
            f"{year_start} + ({e.epoch_day:.8f} - 1) days",
            e.epoch.isoformat(sep=" ", timespec="microseconds"),
        ),
        ("period", "T = 1440 / n  (n: TLE mean motion)", f"{e.period_min:.4f} min"),
        (
            "mean motion (Kozai, the TLE's)",
            "n0 = n * 2 pi / 1440",
            f"{e.mean_motion_kozai_rad_min:.9f} rad/min",
        ),
        (
            "mean motion (Brouwer, un-Kozai'd)",
            "n0'' = n0 / (1 + delta0)  (J2 part removed, STR#3 sec. 6)",
            f"{e.mean_motion_brouwer_rad_min:.9f} rad/min",
        ),
        (
            "semi-major axis",
            f"a = (mu / n0''^2)^(1/3),  mu = {tle.MU_WGS72_KM3_S2} km^3/s^2",
            f"{e.semi_major_axis_km:.3f} km",
        ),
        (
            "perigee height",
            f"a (1 - e) - R,  R = {tle.EARTH_RADIUS_WGS72_KM} km",
            f"{e.perigee_alt_km:.3f} km",
        ),
        ("apogee height", "a (1 + e) - R", f"{e.apogee_alt_km:.3f} km"),
    )
    columns = (
        Column("quantity", wrap=True, ratio=3),
        Column("formula", wrap=True, ratio=5),
        Column("value"),
    )
    return table("Derived values (SGP4's WGS-72 constants)", columns, rows)


def _checksum_lines(element_set):
    from adcs_cli.cli.teaching import prose
    from adcs_cli.core import tle

    out = []
    for number, line in ((1, element_set.line1), (2, element_set.line2)):
        total = tle.digit_sum(line)
        out.append(
            prose(
                f"  line {number}: digits (+1 per minus) of columns 1-68 sum to {total}; "
                f"{total} mod 10 = {total % 10} = column 69, ok",
                hang=10,
            )
        )
    return out


LESSON = (
    "Why two-digit years: the format comes from 80-column punched cards. Years 57-99 are "
    "1957-1999 and 00-56 are 2000-2056, because no satellite existed before Sputnik (1957).",
    "B* is SGP4's drag term, B* = rho0 * Cd * A / (2 m) in 1/earth radii. It is fitted to "
    "tracking data, so it also soaks up other model errors and can even be negative.",
    "ndot/2 and nddot/6 were for the older SGP model: SGP4 ignores them.",
    lessons.TLE_IS_A_FIT,  # also in the viewer's tour
)


def _teach(out, sets):
    """The field tables, derived values and checksums of each set, then what to remember."""
    from rich.markup import escape

    from adcs_cli.cli.teaching import prose, rule, show

    tens, ones = _ruler()
    lines = []
    for element_set in sets:
        e = element_set
        title = common.user_text(e.name) if e.name else "(no name line: a 2-line set)"
        lines += [
            rule(f"[bold]{title}[/]  satellite {e.satnum}"),
            prose(f"From {common.user_text(e.source)}, input line {e.input_line}. Column ruler:"),
            *(f"  {common.user_text(row)}" for row in (tens, ones, e.line1, e.line2)),
            _field_table(e, 1),
            _field_table(e, 2),
            _derived_table(e),
            "Checksums verified:",
            *_checksum_lines(e),
        ]
        note = e.below_surface_note()
        if note:
            lines.append(prose(f"[bold]Below the surface:[/] {common.user_text(note)}."))
        lines.append("")
    lines.append(rule("What to remember"))
    lines += [prose(f"- {escape(sentence)}", hang=2) for sentence in LESSON]
    lines.append(
        prose(
            "- The semi-major axis comes from the Brouwer (un-Kozai'd) mean motion, as SGP4 "
            "computes it; heights are above the WGS-72 equatorial radius, not the ellipsoid.",
            hang=2,
        )
    )
    show(lines, out=out)


# One line per set: input line, catalog number, name, epoch, inclination, mean motion, perigee
# height; 79 columns.
_SUMMARY_ROW = "{:>7} {:>6} {:<22} {:<16} {:>6} {:>8} {:>8}"
_NAME_WIDTH = 22


def _summary(out, sets, file):
    """Write one line per set to ``out`` (a text file); returns the underground ones."""
    import shlex

    out.write(
        _SUMMARY_ROW.format("line", "satnum", "name", "epoch (UTC)", "incl", "n", "perigee")
        + "\n"
        + _SUMMARY_ROW.format("", "", "", "", "deg", "rev/day", "km")
        + "\n"
    )
    count, below = 0, []
    for e in sets:
        count += 1
        name = e.name or "(no name line)"
        if len(name) > _NAME_WIDTH:
            name = name[: _NAME_WIDTH - 3] + "..."
        row = _SUMMARY_ROW.format(
            e.input_line,
            e.satnum,
            name,
            e.epoch.strftime("%Y-%m-%d %H:%M"),
            f"{e.inclination_deg:.2f}",
            f"{e.mean_motion_rev_per_day:.4f}",
            f"{e.perigee_alt_km:.1f}",
        )
        out.write(row + "\n")
        if e.below_surface_note():
            below.append(e)
    command = "adcs tle parse" + ("" if file is None else " " + common.one_line(shlex.quote(file)))
    if len(command) > 55:  # keep the line within 80 columns
        command = "adcs tle parse FILE"
    from adcs_cli.cli.teaching import wrap

    sentence = (
        f"{count:,} element sets, one line each (their field tables would be about "
        f"{count * 60:,} lines)."
    )
    out.write(
        "\n" + "\n".join(wrap(sentence, width=80)) + "\n"
        f"The field tables of one set:\n  {command} --sat NAME_OR_NUMBER\n"
    )
    return below


def _on_terminal():
    return hasattr(sys.stdout, "isatty") and sys.stdout.isatty()


def _pager(text):
    """Show ``text`` in the reader's pager (less, keeping colours with -R)."""
    import os
    import pydoc

    os.environ.setdefault("LESS", "-R")
    pydoc.pager(text)


def _page(render):
    """Run ``render(console)``; on a terminal, page the output if it is taller than the screen."""
    out = common.console()
    if not out.is_terminal:
        render(out)
        return
    with out.capture() as captured:
        render(out)
    text = captured.get()
    if text.count("\n") > out.height:
        _pager(text)
    else:
        sys.stdout.write(text)
