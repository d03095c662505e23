"""``adcs julian``: the Julian date of a UTC time (thesis eqs. 3-7), and the inverse.

Only typer and the standard library are imported at the top, and rich only for the teaching
text: this command is the start-up benchmark (``adcs julian 2018-03-13T15:21 --json`` should
cost at most 1.3x ``python -c "import numpy, typer"``).
"""

import math

import typer

from adcs_cli.cli import common
from adcs_cli.cli.common import JSON_HELP, TIME_OPTION_HELP, guarded, one_time
from adcs_cli.cli.teaching import prose, show
from adcs_cli.core.errors import AdcsInputError, TimeFormatError, shown
from adcs_cli.lessons import WHY_NOON  # also in the viewer's tour

# The proleptic Gregorian years 1 to 9999 that Python's datetime can hold, as Julian dates.
JD_MIN = 1721425.5  # 0001-01-01T00:00
# 10000-01-01T00:00 less half a millisecond: the inverse rounds to the millisecond, and a JD
# closer to the limit would round into the year 10000, which Python's datetime cannot hold.
JD_MAX = 5373484.5 - 0.0005 / 86400.0


def register(app):
    """Add ``adcs julian`` to the main app."""
    app.command("julian")(julian_command)


def parse_jd(text):
    """Parse ``--jd``: a finite number inside the years 1 to 9999."""
    if not common.is_number_text(text):  # float() would take '2_458_191.5' and other scripts
        raise TimeFormatError(
            f"--jd: {shown(text)} is not a number (ASCII digits, e.g. 2458191.139583)"
        )
    jd = float(text)
    if not math.isfinite(jd) or not JD_MIN <= jd < JD_MAX:
        raise TimeFormatError(
            f"--jd: {shown(text)} is outside the years 1 to 9999 (JD {JD_MIN} to 5373484.5)"
        )
    return jd


@guarded
def julian_command(
    time: str | None = typer.Argument(
        None, metavar="[TIME]", help="ISO 8601 UTC time, e.g. 2018-03-13T15:21, or 'now'."
    ),
    jd: str | None = typer.Option(
        None, "--jd", metavar="JD", help="Convert this Julian date (UTC) back to a calendar date."
    ),
    time_option: str | None = typer.Option(None, "--time", help=TIME_OPTION_HELP),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """The Julian date of a UTC time (thesis eqs. 3-7), or with --jd the inverse.

    Give either TIME or --jd. The teaching text fills eqs. 3-7 with your date (a, y, m, the
    day number JDN, the fraction of the day), gives JD2000 = JD - 2451545.0 and explains why
    the Julian day starts at noon.

    Examples: adcs julian 2018-03-13T15:21 ; adcs julian --jd 2458191.139583 --json
    """
    time = one_time(time, time_option)
    if (time is None) == (jd is None):
        raise AdcsInputError(
            "give either TIME (e.g. adcs julian 2018-03-13T15:21) or --jd JD "
            + ("(both were given)" if time is not None else "(neither was given)")
        )
    if time is not None:
        _forward(common.parse_time(time, label="TIME"), json_output=json_output)
    else:
        _inverse(parse_jd(jd), json_output=json_output)


def _forward(moment, *, json_output):
    """Calendar date -> JD, printed as JSON or as eqs. 3-7 filled in."""
    from adcs_cli.core import julian
    from adcs_cli.core.timeutil import format_utc

    second = moment.second + moment.microsecond * 1e-6
    jdn = int(julian.julian_day_number(moment.year, moment.month, moment.day))
    jd = float(
        julian.julian_date(
            moment.year, moment.month, moment.day, moment.hour, moment.minute, second
        )
    )
    days = float(julian.jd2000(jd))
    time_utc = format_utc(moment)
    # The two parts the chain carries: the JD at 0h UTC (JDN - 0.5) and the day's fraction.
    parts = julian.UtcJD.from_datetime(moment)
    if json_output:
        common.print_json(
            {
                "time_utc": time_utc,
                "jdn": jdn,
                "jd": jd,
                "jd2000": days,
                "jd_day": float(parts.day),
                "jd_fraction": float(parts.fraction),
            }
        )
        return
    a = (14 - moment.month) // 12
    y = moment.year + 4800 - a
    m = moment.month + 12 * a - 3
    terms = (moment.day, (153 * m + 2) // 5, 365 * y, y // 4, -(y // 100), y // 400, -32045)
    day_fraction = (moment.hour - 12) / 24 + moment.minute / 1440 + second / 86400
    sums = " + ".join(str(t) for t in terms).replace("+ -", "- ")
    lines = [
        prose(
            f"[bold]Julian date of {time_utc} UTC[/bold] (thesis eqs. 3-7, the integer "
            "algorithm of Fliegel & Van Flandern 1968; // is floor division)"
        ),
        "",
        f"eq. (3)  a = (14 - month) // 12 = (14 - {moment.month}) // 12 = {a}",
        prose(
            "(a = 1 in January and February: months 10 and 11 of a year that starts in March)",
            indent=9,
            hang=10,
        ),
        f"eq. (4)  y = year + 4800 - a = {moment.year} + 4800 - {a} = {y}",
        f"eq. (5)  m = month + 12 a - 3 = {moment.month} + {12 * a} - 3 = {m}   (March = 0)",
        "eq. (6)  JDN = day + (153 m + 2) // 5 + 365 y + y // 4 - y // 100",
        "                   + y // 400 - 32045",
        f"             = {sums}",
        f"             = {jdn}",
        "eq. (7)  JD = JDN + (hour - 12)/24 + minute/1440 + second/86400",
        f"            = {jdn} + ({moment.hour} - 12)/24 + {moment.minute}/1440 + {second:g}/86400",
        f"            = {jdn} + ({day_fraction:.9f} d) = [bold]{jd:.6f}[/bold] d",
        "",
        f"fraction of the Julian day since noon: {jd - math.floor(jd):.9f} d",
        prose(
            f"JD2000 = JD - 2451545.0 = {days:.6f} d since J2000.0 (2000-01-01 12:00), "
            "the n of the Sun's eq. (8)"
        ),
        prose(
            f"in two parts, as the chain keeps it: day {float(parts.day):.1f} (0h UTC, "
            f"JDN - 0.5) plus the fraction {float(parts.fraction):.12f} d since 0h"
        ),
        "",
        prose(WHY_NOON),
        prose(
            "Pitfall: a float64 JD near 2.46e6 d resolves about 40 microseconds (0.3 m along a "
            "LEO orbit), so the chain never adds the two parts: SGP4, GMST and the Sun take the "
            "day and its fraction apart, as sgp4's (jd, fr) and ERFA do."
        ),
    ]
    show(lines)


def _inverse(jd, *, json_output):
    """JD -> calendar date, printed as JSON or as the steps of the inverse algorithm."""
    from adcs_cli.core import julian
    from adcs_cli.core.timeutil import format_utc

    moment = julian.datetime_from_jd(jd)
    time_utc = format_utc(moment)
    days = float(julian.jd2000(jd))
    if json_output:
        parts = julian.UtcJD.from_jd(jd)  # the float split exactly, as the chain would take it
        common.print_json(
            {
                "jd": jd,
                "time_utc": time_utc,
                "jd2000": days,
                "jd_day": float(parts.day),
                "jd_fraction": float(parts.fraction),
            }
        )
        return
    whole = math.floor(jd + 0.5)
    fraction = jd + 0.5 - whole
    lines = [
        prose(
            f"[bold]Calendar date of JD {jd:.6f}[/bold] (the inverse of eqs. 3-7: Richards' "
            "algorithm, Explanatory Supplement to the Astronomical Almanac 2012, sec. 15.11.3)"
        ),
        "",
        prose(f"JD + 0.5 = {jd + 0.5:.6f}: the civil day starts 0.5 d before the Julian day"),
        f"  day number {whole} -> Gregorian date {moment:%Y-%m-%d}",
        f"  fraction {fraction:.9f} d x 24 h = {fraction * 24:.6f} h since midnight",
        prose(
            f"time = [bold]{time_utc}[/bold] UTC (rounded to the millisecond: a float64 JD "
            "resolves about 40 microseconds)"
        ),
        f"JD2000 = JD - 2451545.0 = {days:.6f} d",
        "",
        prose(WHY_NOON),
    ]
    show(lines)
