"""Golden test vectors: every step of the chain, case by case, for the firmware's unit tests.

Each step (:data:`STEPS`) is a :class:`StepVectors`: its fields (inputs and outputs, each with
a unit, and for each output the reference it was checked against) and its cases: typical
values, edge cases (leap days, century years, the poles, near-parallel vectors, 180 deg
rotations, shadow edges, Alpha-5 numbers, negative exponents in TLE fields) and the thesis'
own examples. The outputs are the core's, in float64; the core is tested against independent
references (ERFA, astropy, sgp4, ppigrf, scipy), and each output names that test.

Every case also carries a tolerance for each floating-point output: what a float32 port that
follows the onboard recipe of :mod:`adcs_cli.core.float32_port` may differ by. The tolerances
come from the float32 analysis (:mod:`adcs_cli.core.float32_analysis`): the recipe's worst error
over the realistic input set times a margin of about 4 (another compiler, libm or order of
operations), rounded up and never above the step's need (:data:`TOLERANCES`, checked both ways
by the tests), or a float32 resolution of the value itself where that is larger. Integer,
boolean and text outputs must be equal.

Everything here is deterministic: fixed seeds, uniform draws only, no clock, cases in a fixed
order. The files are written by ``adcs vectors`` (:mod:`adcs_cli.cli.vectors`).

Time is carried as sgp4's ``jday`` gives it: ``jd_day`` (the JD at 0h UTC, JDN - 0.5, from
thesis eqs. (3)-(6)) and ``jd_fraction`` = (second + 60 minute + 3600 hour) / 86400; and as the
firmware holds it: ``day_j2000`` = JDN - 2451545 and ``seconds_of_day``.
"""

import datetime as _dt
import math
import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

SCHEMA_VERSION = 1
STEPS = (
    "julian",
    "sun",
    "parallax",
    "sunsensor",
    "eclipse",
    "tle",
    "sgp4",
    "igrf",
    "magnetometer",
    "svd",
    "a_to_q",
    "chain",
)
KINDS = ("int", "float", "bool", "str")
EPS32 = float(np.finfo(np.float32).eps)  # 2^-23, the spacing of floats just above 1


class Tolerance(NamedTuple):
    """A float32 tolerance, the analysis row it comes from, and why.

    ``row`` is the (step, variant) of :mod:`adcs_cli.core.float32_analysis` it derives from
    (None where the tolerance is a float32 resolution instead); ``to_row_unit`` converts the
    tolerance into that row's unit (a unit vector's component tolerance in rad -> deg).
    """

    value: float
    row: tuple | None
    to_row_unit: float
    why: str


DEG_PER_RAD = 180.0 / math.pi
# The tolerances for a float32 port (see the module docstring). The measured maxima quoted in
# the reasons are those of ``adcs float32`` (seed 32).
TOLERANCES = {
    "seconds": Tolerance(
        0.008,
        ("time", "onboard"),
        1.0,
        "float seconds of the day step by 7.8 ms near 86400 s (recipe: 3.9 ms max)",
    ),
    "sun_unit": Tolerance(
        5e-6,
        ("sun", "onboard"),
        DEG_PER_RAD,
        "recipe (integer day mod 360 first): 6.6e-5 deg max; per component of a unit vector",
    ),
    "sun_angle_deg": Tolerance(
        3e-4,
        ("sun", "onboard"),
        1.0,
        "recipe: 6.6e-5 deg max in the direction, 5e-5 deg in L; compare modulo 360 deg",
    ),
    "parallax_unit": Tolerance(
        1e-6, ("parallax", "onboard"), DEG_PER_RAD, "s - r in float: 5.2e-6 deg max"
    ),
    "parallax_deg": Tolerance(2e-5, ("parallax", "float32"), 1.0, "float32: 3.6e-6 deg max"),
    "sunsensor_unit": Tolerance(
        1e-6, ("sunsensor", "onboard"), DEG_PER_RAD, "float32: 5.7e-6 deg max"
    ),
    "d_km": Tolerance(
        0.01, ("eclipse cylindrical", "onboard"), 1.0, "float32: 1.6 m max in d = |r| sin theta"
    ),
    "illumination": Tolerance(
        2e-4,
        ("eclipse conical", "onboard"),
        1.0,
        "recipe (two circular segments): 4.7e-5 max; M&G's formula as printed fails in float",
    ),
    "r_km": Tolerance(
        0.1,
        ("sgp4", "onboard"),
        1.0,
        "recipe (SGP4's elements and secular terms in double): 0.037 km max within 3 days of "
        "the epoch; SGP4 all in float misses by 0.6 km and fails here on purpose",
    ),
    "v_km_s": Tolerance(1e-4, ("sgp4 velocity", "onboard"), 1.0, "recipe: 3.8e-5 km/s max"),
    "gmst_rad": Tolerance(
        1e-5,
        ("frames gmst", "onboard"),
        DEG_PER_RAD,
        "recipe (degrees, whole days reduced first): 1.1e-4 deg max; eq. 3-47 in float: 0.6 deg",
    ),
    "rotation": Tolerance(
        5e-7,
        ("frames teme->j2000", "onboard"),
        DEG_PER_RAD,
        "precession-nutation in float: 4e-6 deg max; per matrix element",
    ),
    "b_nT": Tolerance(0.2, ("igrf", "onboard"), 1.0, "degree 13 in float: 0.03 nT max"),
    "mag_nT": Tolerance(0.05, ("magnetometer", "onboard"), 1.0, "A b in float: 0.006 nT max"),
    "q": Tolerance(
        1e-6,
        ("a_to_q", "onboard"),
        DEG_PER_RAD,
        "Shepperd's branch in float: 1.2e-5 deg max; per component, up to the sign of q",
    ),
    "chain_q": Tolerance(
        1e-4,
        ("chain", "onboard"),
        DEG_PER_RAD,
        "the whole chain by the recipe: 0.0013 deg max; per component, up to the sign",
    ),
}


def spacing32(value):
    """The spacing of float32 numbers at ``value`` (its resolution in one ``float``)."""
    return float(np.spacing(np.float32(abs(value))))


@dataclass(frozen=True)
class Field:
    """One input or output of a step: a C identifier, its kind and shape, unit and meaning.

    Outputs also say what they were checked against (``reference``) and why a float32 port
    may differ by the case's tolerance (``tolerance``; for floats only).
    """

    name: str
    kind: str
    unit: str
    doc: str
    shape: tuple = ()
    output: bool = False
    reference: str = ""
    tolerance: str = ""

    @property
    def has_tolerance(self):
        return self.output and self.kind == "float"


@dataclass(frozen=True)
class Case:
    """One test case: its values (inputs and outputs), tolerances and the reason for them."""

    name: str
    comment: str
    values: dict
    tolerances: dict
    tolerance_reason: str


@dataclass(frozen=True)
class StepVectors:
    """The golden vectors of one step."""

    name: str
    title: str
    source: str
    fields: tuple
    cases: tuple

    @property
    def inputs(self):
        return tuple(f for f in self.fields if not f.output)

    @property
    def outputs(self):
        return tuple(f for f in self.fields if f.output)

    @property
    def command(self):
        """The command that writes this step's files."""
        return f"adcs vectors --steps {self.name}"


def _inp(name, kind, unit, doc, shape=()):
    return Field(name, kind, unit, doc, shape)


def _out(name, kind, unit, doc, shape=(), *, reference, tolerance=""):
    return Field(name, kind, unit, doc, shape, True, reference, tolerance)


def _plain(value):
    """numpy values -> Python ones; NaN -> None (a missing value, never a fake zero)."""
    if isinstance(value, np.ndarray | np.generic):
        value = value.tolist()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, bool | int | float | str) or value is None:
        return value
    raise TypeError(f"cannot store {value!r}")


def _build(step, title, source, fields, rows):
    """Check each row against the fields and freeze it into a :class:`Case`."""
    names = [f.name for f in fields]
    cases = []
    for name, comment, values, tolerances, reason in rows:
        values = {k: _plain(values[k]) for k in names}
        tol_names = [f.name for f in fields if f.has_tolerance]
        if sorted(tolerances) != sorted(tol_names):
            raise ValueError(f"{step}/{name}: tolerances for {sorted(tolerances)} != {tol_names}")
        tolerances = {k: float(tolerances[k]) for k in tol_names}
        cases.append(Case(name, comment, values, tolerances, reason))
    return StepVectors(step, title, source, tuple(fields), tuple(cases))


# --- time helpers -------------------------------------------------------------------------------


class Instant(NamedTuple):
    """A UTC instant in every form the vectors use."""

    year: int
    month: int
    day: int
    hour: int
    minute: int
    second: float
    jd_day: float  # JDN - 0.5: the JD at 0h UTC (sgp4's jday "jd")
    jd_fraction: float  # (second + 60 minute + 3600 hour) / 86400 (sgp4's jday "fr")
    day_j2000: int  # JDN - 2451545
    seconds_of_day: float

    @property
    def utc(self):
        """The two-part Julian date the core takes (:class:`~adcs_cli.core.julian.UtcJD`)."""
        from adcs_cli.core.julian import UtcJD

        return UtcJD(self.jd_day, self.jd_fraction)

    @property
    def jd(self):
        """The single float64 JD (for display: the core takes :attr:`utc`)."""
        return self.jd_day + self.jd_fraction

    @property
    def text(self):
        s = int(self.second)
        micro = round((self.second - s) * 1e6)
        moment = _dt.datetime(self.year, self.month, self.day, self.hour, self.minute, s, micro)
        return moment.isoformat(timespec="microseconds" if micro else "seconds")


def instant(year, month, day, hour=0, minute=0, second=0.0):
    """An :class:`Instant` from a calendar date and time (thesis eqs. (3)-(6) for the day)."""
    from adcs_cli.core.julian import julian_day_number

    jdn = int(julian_day_number(year, month, day))
    seconds = second + minute * 60.0 + hour * 3600.0  # sgp4's jday order of the sum
    return Instant(
        year,
        month,
        day,
        hour,
        minute,
        float(second),
        jdn - 0.5,
        seconds / 86400.0,
        jdn - 2451545,
        seconds,
    )


def instant_from_split(day_j2000, microseconds):
    """An :class:`Instant` from a day number and the microseconds of that day (exact)."""
    moment = _dt.datetime(2000, 1, 1) + _dt.timedelta(days=int(day_j2000))
    moment += _dt.timedelta(microseconds=int(microseconds))
    second = moment.second + moment.microsecond * 1e-6
    return instant(moment.year, moment.month, moment.day, moment.hour, moment.minute, second)


TIME_FIELDS = (
    _inp("jd_day", "float", "d", "JD at 0h UTC of the day (JDN - 0.5), as sgp4's jday gives"),
    _inp("jd_fraction", "float", "d", "fraction of the day since 0h UTC, as sgp4's jday gives"),
    _inp("day_j2000", "int", "d", "JDN - 2451545: the onboard day count (int32)"),
    _inp("seconds_of_day", "float", "s", "seconds since 0h UTC: the onboard clock (float)"),
)


def _time_values(t):
    return {
        "jd_day": t.jd_day,
        "jd_fraction": t.jd_fraction,
        "day_j2000": t.day_j2000,
        "seconds_of_day": t.seconds_of_day,
    }


# --- julian -------------------------------------------------------------------------------------


def julian_vectors():
    """Thesis eqs. (3)-(7) and the two-part forms of the date."""
    from adcs_cli.core import julian

    ref_jd = (
        "ERFA dtf2d (pyerfa) to 1e-8 d: tests/test_julian.py::test_many_random_instants_match_erfa"
        "; thesis example: tests/test_julian.py::test_thesis_example"
    )
    ref_jday = "sgp4.api.jday, equal: tests/test_vectors.py::test_julian_vectors_against_jday"
    tol = TOLERANCES["seconds"]
    fields = (
        _inp("year", "int", "", "Gregorian year"),
        _inp("month", "int", "", "month 1-12"),
        _inp("day", "int", "", "day of the month"),
        _inp("hour", "int", "h", "hour of the UTC day"),
        _inp("minute", "int", "min", "minute"),
        _inp("second", "float", "s", "second, with its fraction"),
        _out("jdn", "int", "d", "Julian day number, eq. (6)", reference=ref_jd),
        _out(
            "jd_day",
            "float",
            "d",
            "JDN - 0.5, the JD at 0h UTC",
            reference=ref_jday,
            tolerance="an integer plus one half: exact in a float (below 2^23)",
        ),
        _out(
            "jd_fraction",
            "float",
            "d",
            "(second + 60 minute + 3600 hour) / 86400",
            reference=ref_jday,
            tolerance=f"{tol.why}, divided by 86400",
        ),
        _out(
            "jd",
            "float",
            "d",
            "the JD in one number, eq. (7) (float64 convenience)",
            reference=ref_jd,
            tolerance="one float step of the JD: 0.25 d near 2.46e6 (never hold a JD in one "
            "float: use jd_day + jd_fraction, or day_j2000 + seconds_of_day)",
        ),
        _out("day_j2000", "int", "d", "JDN - 2451545, the onboard day count", reference=ref_jd),
        _out(
            "seconds_of_day",
            "float",
            "s",
            "seconds since 0h UTC",
            reference=ref_jday,
            tolerance=tol.why,
        ),
        _out(
            "jd2000",
            "float",
            "d",
            "JD - 2451545.0, the n of eq. (8)",
            reference=ref_jd,
            tolerance="one float step of the day count: 42 s (2000-2022), 84 s (2022-2044): "
            "hold day_j2000 and seconds_of_day instead",
        ),
    )
    dates = (
        ("thesis_example", "the thesis' example, JD 2458191.139583", (2018, 3, 13, 15, 21, 0.0)),
        ("j2000_noon", "J2000.0 on the UTC scale: JD 2451545.0", (2000, 1, 1, 12, 0, 0.0)),
        ("j2000_midnight", "midnight: the JD ends in .5", (2000, 1, 1, 0, 0, 0.0)),
        (
            "leap_day_2000",
            "29 February of a century year divisible by 400",
            (2000, 2, 29, 6, 0, 0.0),
        ),
        (
            "leap_day_2024",
            "29 February, half a second before midnight",
            (2024, 2, 29, 23, 59, 59.5),
        ),
        (
            "century_1900_feb28",
            "1900 is not a leap year (divisible by 100, not 400)",
            (1900, 2, 28, 12, 0, 0.0),
        ),
        (
            "century_1900_mar01",
            "the day after 1900-02-28: its JDN is one more",
            (1900, 3, 1, 12, 0, 0.0),
        ),
        ("century_2100_mar01", "2100 is not a leap year either", (2100, 3, 1, 0, 0, 0.0)),
        ("year_end_1999", "the last millisecond of 1999", (1999, 12, 31, 23, 59, 59.999)),
        ("january_2018", "January: eq. (3)'s a = 1", (2018, 1, 31, 18, 0, 0.0)),
        (
            "february_2018",
            "February: a = 1, month 11 of the March-based year",
            (2018, 2, 28, 6, 30, 0.0),
        ),
        ("march_2018", "March: a = 0, month 0 of the March-based year", (2018, 3, 1, 0, 0, 0.0)),
        (
            "iss_tle_epoch",
            "the ISS element set's epoch, day 264.51782528 of 2008",
            (2008, 9, 20, 12, 25, 40.104192),
        ),
        (
            "sputnik_1957",
            "Sputnik 1's launch: the first year a TLE epoch can have",
            (1957, 10, 4, 19, 28, 34.0),
        ),
        (
            "tle_last_2056",
            "the last second a TLE epoch year can reach (00-56 -> 2000-2056)",
            (2056, 12, 31, 23, 59, 59.0),
        ),
        ("analysis_end_2035", "the end of the float32 analysis span", (2034, 12, 31, 23, 59, 59.0)),
        ("unix_epoch", "1970-01-01 00:00 UTC", (1970, 1, 1, 0, 0, 0.0)),
        ("unix_int32_limit", "2^31 - 1 s after the Unix epoch (2038)", (2038, 1, 19, 3, 14, 7.0)),
        ("gregorian_start", "the first day of the Gregorian calendar", (1582, 10, 15, 0, 0, 0.0)),
    )
    rows = []
    for name, comment, (y, mo, d, h, mi, s) in dates:
        t = instant(y, mo, d, h, mi, s)
        jd = float(julian.julian_date(y, mo, d, h, mi, s))
        values = {
            "year": y,
            "month": mo,
            "day": d,
            "hour": h,
            "minute": mi,
            "second": s,
            "jdn": t.day_j2000 + 2451545,
            "jd_day": t.jd_day,
            "jd_fraction": t.jd_fraction,
            "jd": jd,
            "day_j2000": t.day_j2000,
            "seconds_of_day": t.seconds_of_day,
            "jd2000": float(julian.jd2000(jd)),
        }
        tolerances = {
            "jd_day": 0.0,
            "jd_fraction": tol.value / 86400.0,
            "jd": spacing32(jd),
            "seconds_of_day": tol.value,
            "jd2000": spacing32(values["jd2000"]),
        }
        reason = (
            f"{tol.why}; jd and jd2000 allow one float step ({spacing32(jd):g} d and "
            f"{spacing32(values['jd2000']) * 86400:.0f} s): never hold them in one float"
        )
        rows.append((name, f"{t.text} UTC: {comment}", values, tolerances, reason))
    return _build("julian", "Julian date", "thesis eqs. (3)-(7)", fields, rows)


# --- sun ----------------------------------------------------------------------------------------


def sun_vectors():
    """The almanac Sun, thesis eqs. (8)-(11), in mod and j2000."""
    from adcs_cli.core import frames, sun

    ref_formula = (
        "eqs. (8)-(11) as printed (tests/test_sun.py::test_equations_8_to_11_at_j2000); the "
        "formula is within 0.0105 deg of astropy's get_sun over 1990-2040 "
        "(tests/test_sun.py::test_direction_against_astropy)"
    )
    ref_precession = (
        "IAU-1976 precession, equal to ERFA pmat76 to 1e-15 "
        "(tests/test_frames.py::test_precession_matrix_equals_erfa_pmat76)"
    )
    unit, angle = TOLERANCES["sun_unit"], TOLERANCES["sun_angle_deg"]
    fields = TIME_FIELDS + (
        _out(
            "days_since_j2000",
            "float",
            "d",
            "n = JD - 2451545.0, eq. (8)",
            reference=ref_formula,
            tolerance="one float step of n (42-84 s): the recipe never forms n in one float "
            "for the angles",
        ),
        _out(
            "mean_longitude_deg",
            "float",
            "deg",
            "L, reduced to [0, 360)",
            reference=ref_formula,
            tolerance=angle.why,
        ),
        _out(
            "mean_anomaly_deg",
            "float",
            "deg",
            "g, reduced to [0, 360)",
            reference=ref_formula,
            tolerance=angle.why,
        ),
        _out(
            "ecliptic_longitude_deg",
            "float",
            "deg",
            "lambda, eq. (9), reduced to [0, 360)",
            reference=ref_formula,
            tolerance=angle.why,
        ),
        _out(
            "obliquity_deg",
            "float",
            "deg",
            "eps, eq. (10)",
            reference=ref_formula,
            tolerance="8 float steps of 23.4 deg",
        ),
        _out(
            "distance_au",
            "float",
            "AU",
            "R, eq. (11)",
            reference=ref_formula,
            tolerance="8 float steps of 1 AU",
        ),
        _out(
            "unit_mod",
            "float",
            "",
            "Earth-to-Sun unit vector, mean of date, eq. (11)",
            (3,),
            reference=ref_formula,
            tolerance=unit.why,
        ),
        _out(
            "precession_rad",
            "float",
            "rad",
            "IAU-1976 zeta, z, theta from J2000 to the date",
            (3,),
            reference=ref_precession,
            tolerance="8 float steps of 0.005 rad",
        ),
        _out(
            "unit_j2000",
            "float",
            "",
            "the same in j2000: P^T unit_mod",
            (3,),
            reference=ref_precession,
            tolerance=unit.why,
        ),
    )
    # The instant L crosses 360 deg in 2020 (L = 280.460 + 0.9856474 n).
    n_wrap = (360.0 * 20 + 360.0 - 280.460) / 0.9856474
    wrap_day = int(math.floor(n_wrap + 0.5))
    wrap = instant_from_split(wrap_day, round((n_wrap - wrap_day + 0.5) * 86400.0) * 10**6)
    times = (
        ("thesis_example", "the thesis' example time (chapter 02)", instant(2018, 3, 13, 15, 21)),
        ("j2000", "J2000.0: n = 0, L = 280.460 deg", instant(2000, 1, 1, 12)),
        ("perihelion_2024", "near perihelion: R = 0.983 AU", instant(2024, 1, 3, 0, 39)),
        ("leap_day_2024", "29 February 2024, noon", instant(2024, 2, 29, 12)),
        (
            "march_equinox_2024",
            "near the March equinox: lambda ~ 0 deg",
            instant(2024, 3, 20, 3, 6),
        ),
        (
            "june_solstice_2024",
            "near the June solstice: the Sun 23.4 deg north",
            instant(2024, 6, 20, 20, 51),
        ),
        ("aphelion_2024", "near aphelion: R = 1.017 AU", instant(2024, 7, 5, 5, 6)),
        ("september_equinox_2024", "near the September equinox", instant(2024, 9, 22, 12, 44)),
        ("december_solstice_2024", "near the December solstice", instant(2024, 12, 21, 9, 20)),
        ("mean_longitude_wrap", "the day L passes 360 deg in 2020 (reduction)", wrap),
        ("start_2020", "the start of the float32 analysis span", instant(2020, 1, 1)),
        ("end_2035", "its end", instant(2034, 12, 31, 23, 59, 59)),
        (
            "iss_tle_epoch",
            "the ISS element set's epoch (2008)",
            instant(2008, 9, 20, 12, 25, 40.104192),
        ),
        ("span_1950", "the start of the formula's span (AA: 1950-2050)", instant(1950, 1, 1)),
        ("span_2050", "its end: n = 18262 d, L = 1.8e4 deg", instant(2050, 1, 1)),
    )
    rows = []
    for name, comment, t in times:
        s_mod = sun.sun_position(t.utc, frame="mod")
        s_j2000 = sun.sun_position(t.utc, frame="j2000")
        values = dict(_time_values(t))
        values.update(
            days_since_j2000=s_mod.days_since_j2000,
            mean_longitude_deg=s_mod.mean_longitude_deg,
            mean_anomaly_deg=s_mod.mean_anomaly_deg,
            ecliptic_longitude_deg=s_mod.ecliptic_longitude_deg,
            obliquity_deg=s_mod.obliquity_deg,
            distance_au=s_mod.distance_au,
            unit_mod=s_mod.unit,
            precession_rad=list(frames.precession_angles_rad(t.utc)),
            unit_j2000=s_j2000.unit,
        )
        tolerances = {
            "days_since_j2000": spacing32(float(s_mod.days_since_j2000)),
            "mean_longitude_deg": angle.value,
            "mean_anomaly_deg": angle.value,
            "ecliptic_longitude_deg": angle.value,
            "obliquity_deg": 8 * spacing32(23.44),
            "distance_au": 8 * spacing32(1.0),
            "unit_mod": unit.value,
            "precession_rad": 8 * spacing32(0.005),
            "unit_j2000": unit.value,
        }
        reason = f"{unit.why}; angles: {angle.value:g} deg"
        rows.append((name, f"{t.text} UTC: {comment}", values, tolerances, reason))
    return _build(
        "sun", "The almanac Sun", "thesis eqs. (8)-(11); IAU-1976 precession", fields, rows
    )


# --- parallax -----------------------------------------------------------------------------------


def parallax_vectors():
    """Thesis eq. (12): the Sun seen from the satellite."""
    from adcs_cli.core import propagate, sun

    ref = (
        "eq. (12): tests/test_sun.py::test_parallax_is_at_most_asin_r_over_distance and "
        "::test_parallax_perpendicular_and_along_the_sun_line"
    )
    unit, angle = TOLERANCES["parallax_unit"], TOLERANCES["parallax_deg"]
    fields = (
        _inp("sun_j2000_km", "float", "km", "Earth-to-Sun vector (j2000), eqs. (8)-(11)", (3,)),
        _inp("r_sat_km", "float", "km", "satellite position, same frame", (3,)),
        _out(
            "unit",
            "float",
            "",
            "satellite-to-Sun unit vector",
            (3,),
            reference=ref,
            tolerance=unit.why,
        ),
        _out(
            "distance_km",
            "float",
            "km",
            "satellite-to-Sun distance",
            reference=ref,
            tolerance="two float steps of 1.5e8 km (16 km each)",
        ),
        _out(
            "parallax_deg",
            "float",
            "deg",
            "angle between the Earth's and the satellite's view of the Sun",
            reference=ref,
            tolerance=angle.why,
        ),
    )
    thesis_sun = sun.sun_position(instant(2018, 3, 13, 15, 21).utc)  # j2000
    s_hat = thesis_sun.unit
    across = np.cross(s_hat, [0.0, 0.0, 1.0])
    across /= np.linalg.norm(across)
    iss = propagate.Propagator(*_bundled_lines("ISS"))
    epoch = iss.epoch_jd_utc
    r_iss = iss.state(epoch, frame="j2000", warn_stale=False).r_km
    geometries = (
        ("thesis_example", "chapter 02: 6778 km along y, 97 deg from the Sun", [0, 6778.0, 0]),
        ("sunward_leo", "7000 km toward the Sun: parallax 0", 7000.0 * s_hat),
        ("antisun_leo", "7000 km away from the Sun: parallax 0", -7000.0 * s_hat),
        ("across_leo", "7000 km across the Sun line: near the 0.0027 deg maximum", 7000 * across),
        ("across_geo", "the geostationary radius across the Sun line: 0.016 deg", 42164 * across),
        ("across_moon", "the Moon's distance across the Sun line: 0.147 deg", 384400 * across),
    )
    geometries = [(*g, thesis_sun) for g in geometries]
    geometries.append(
        ("iss_tle_epoch", "the ISS at its 2008 epoch", r_iss, sun.sun_position(epoch))
    )
    rows = []
    for name, comment, r, the_sun in geometries:
        r = np.asarray(r, dtype=float)
        seen = sun.sun_from_satellite(the_sun, r)
        values = {
            "sun_j2000_km": the_sun.position_km,
            "r_sat_km": r,
            "unit": seen.unit,
            "distance_km": seen.distance_km,
            "parallax_deg": seen.parallax_deg,
        }
        tolerances = {
            "unit": unit.value,
            "distance_km": 2 * spacing32(float(seen.distance_km)),
            "parallax_deg": angle.value,
        }
        rows.append((name, comment, values, tolerances, f"{unit.why}; {angle.why}"))
    return _build("parallax", "The Sun from the satellite", "thesis eq. (12)", fields, rows)


def _bundled_lines(prefix):
    """Lines 1 and 2 of the bundled element set whose name starts with ``prefix``."""
    from adcs_cli.core import tle

    sets = tle.parse_tle_text(tle.bundled_sample_text())
    es = next(s for s in sets if s.name.startswith(prefix))
    return es.line1, es.line2


# --- sun sensors --------------------------------------------------------------------------------


def sunsensor_vectors():
    """Thesis eqs. (13)-(17): the Sun vector from six face readings."""
    from adcs_cli.core import sensors

    ref = (
        "eqs. (13)-(17): tests/test_sensors.py::"
        "test_noise_free_reconstruction_is_exact_with_at_most_three_lit_faces"
    )
    unit = TOLERANCES["sunsensor_unit"]
    fields = (
        _inp(
            "readings", "float", "", "faces +X -X +Y -Y +Z -Z, any unit (full scale 1 here)", (6,)
        ),
        _out(
            "difference",
            "float",
            "",
            "(I+X - I-X, I+Y - I-Y, I+Z - I-Z)",
            (3,),
            reference=ref,
            tolerance="two float steps of the largest reading",
        ),
        _out(
            "unit_body",
            "float",
            "",
            "d / |d|: the Sun in the body frame",
            (3,),
            reference=ref,
            tolerance=unit.why,
        ),
        _out(
            "opposite_faces_lit",
            "bool",
            "",
            "some pair has both faces lit (model broken)",
            reference=ref,
        ),
    )
    rng = np.random.default_rng(13)
    noisy_sun = np.array([0.3, -0.5, 0.81])
    noisy = sensors.sun_sensor_readings(noisy_sun, noise_sigma=0.01, rng=rng)
    readings = (
        ("chapter_03", "chapter 03's example: three faces lit", (0.5, 0, 0, 0.3, 0.81, 0)),
        ("one_face", "the Sun along +Z: one face lit", (0, 0, 0, 0, 1, 0)),
        ("minus_x", "the Sun along -X", (0, 1, 0, 0, 0, 0)),
        (
            "diagonal",
            "the Sun along (1, 1, 1)/sqrt(3): three equal faces",
            (0.57735, 0, 0.57735, 0, 0.57735, 0),
        ),
        ("two_faces", "two faces lit, the third edge-on", (0, 0.6, 0, 0.8, 0, 0)),
        ("grazing", "a face at grazing incidence (0.001)", (0.999999, 0, 0.001, 0, 0, 0)),
        (
            "albedo_opposite_lit",
            "chapter 03: albedo lights the opposite -Z face",
            (1, 0, 0, 0, 0, 0.26),
        ),
        (
            "penumbra_dim",
            "deep penumbra: readings of 1e-3 of full scale",
            (5e-4, 0, 0, 3e-4, 8.1e-4, 0),
        ),
        ("noisy", "1 % noise on (0.3, -0.5, 0.81), seeded", noisy),
    )
    rows = []
    for name, comment, r in readings:
        r = np.asarray(r, dtype=float)
        estimate = sensors.sun_vector_from_readings(r)
        values = {
            "readings": r,
            "difference": estimate.difference,
            "unit_body": estimate.unit_body,
            "opposite_faces_lit": bool(estimate.opposite_faces_lit),
        }
        tolerances = {"difference": 2 * spacing32(float(r.max())), "unit_body": unit.value}
        rows.append((name, comment, values, tolerances, unit.why))
    return _build("sunsensor", "Sun vector from six sensors", "thesis eqs. (13)-(17)", fields, rows)


# --- eclipse ------------------------------------------------------------------------------------


def eclipse_vectors():
    """Thesis eqs. (18)-(20) (cylinder) and Montenbruck & Gill sec. 3.4.2 (cone)."""
    from adcs_cli.core import eclipse, propagate, sun

    ref_cyl = (
        "eqs. (18)-(20): tests/test_eclipse.py::test_cylinder_boundary; ISS intervals against "
        "astropy: ::test_iss_day_against_astropy"
    )
    ref_con = (
        "M&G's disc overlap against a grid count: tests/test_eclipse.py::"
        "test_disc_overlap_against_a_grid_count; ISS intervals: ::test_iss_day_against_astropy"
    )
    d_tol, lit_tol = TOLERANCES["d_km"], TOLERANCES["illumination"]
    angle_tol = 2e-5
    fields = (
        _inp("r_km", "float", "km", "satellite position (j2000)", (3,)),
        _inp("sun_km", "float", "km", "Earth-to-Sun vector (j2000)", (3,)),
        _out(
            "theta_deg",
            "float",
            "deg",
            "angle between r and -sun, eq. (20)",
            reference=ref_cyl,
            tolerance="d's 1.6 m at 7000 km is 1.3e-5 deg: 1e-4 deg",
        ),
        _out(
            "d_km",
            "float",
            "km",
            "|r| sin theta: distance from the shadow axis",
            reference=ref_cyl,
            tolerance=d_tol.why,
        ),
        _out("in_eclipse_cylindrical", "bool", "", "theta < 90 deg and d < R_E", reference=ref_cyl),
        _out(
            "sun_radius_deg",
            "float",
            "deg",
            "a: the Sun's apparent radius",
            reference=ref_con,
            tolerance="asin and atan2 in float: 1e-7 rad",
        ),
        _out(
            "earth_radius_deg",
            "float",
            "deg",
            "b: the Earth's apparent radius",
            reference=ref_con,
            tolerance="asin and atan2 in float: 1e-7 rad",
        ),
        _out(
            "separation_deg",
            "float",
            "deg",
            "c: angle between the two discs' centres",
            reference=ref_con,
            tolerance="asin and atan2 in float: 1e-7 rad",
        ),
        _out(
            "illumination",
            "float",
            "",
            "visible fraction of the Sun's disc",
            reference=ref_con,
            tolerance=lit_tol.why,
        ),
        _out("shadow", "str", "", "sunlit, penumbra or umbra", reference=ref_con),
        _out("in_eclipse_conical", "bool", "", "any part of the Sun hidden", reference=ref_con),
    )
    from adcs_cli.core.sun import AU_KM

    sun_x = np.array([AU_KM, 0.0, 0.0])  # the Sun along +x: the shadow lies along -x
    R = eclipse.EARTH_RADIUS_KM
    margin_deg = 0.001  # far beyond float32's 6e-6 deg, so each flag is the same in float

    def on_circle(target):
        """A point 6778 km out in the x-y plane where separation - target(a, b) = 0."""
        lo, hi = 90.0, 180.0
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            r = 6778.0 * np.array([np.cos(np.radians(mid)), np.sin(np.radians(mid)), 0.0])
            con = eclipse.conical(r, sun_x)
            if con.separation_deg > target(con.sun_radius_deg, con.earth_radius_deg):
                lo = mid
            else:
                hi = mid
        return r

    iss = propagate.Propagator(*_bundled_lines("ISS"))

    def iss_at(text):
        t = instant(*text)
        return iss.state(t.utc, frame="j2000", warn_stale=False).r_km, sun.sun_position(
            t.utc
        ).position_km

    geometries = (
        ("umbra_on_axis", "7000 km behind the Earth on the shadow axis", (-7000.0, 0, 0), sun_x),
        ("subsolar", "7000 km toward the Sun", (7000.0, 0, 0), sun_x),
        ("terminator", "on the terminator: theta = 90 deg", (0, 7000.0, 0), sun_x),
        (
            "sunlit_inside_radius",
            "sunlit side, d < R_E: the hemisphere test",
            (6000.0, 3000.0, 0),
            sun_x,
        ),
        ("cylinder_inside_edge", "50 m inside the cylinder", (-3000.0, R - 0.05, 0), sun_x),
        ("cylinder_outside_edge", "50 m outside the cylinder", (-3000.0, R + 0.05, 0), sun_x),
        (
            "penumbra_outer_outside",
            "c = a + b + 0.001 deg: just sunlit",
            on_circle(lambda a, b: a + b + margin_deg),
            sun_x,
        ),
        (
            "penumbra_outer_inside",
            "c = a + b - 0.001 deg: the first sliver hidden",
            on_circle(lambda a, b: a + b - margin_deg),
            sun_x,
        ),
        (
            "penumbra_middle",
            "c = b: the Sun's centre on the Earth's limb (half hidden)",
            on_circle(lambda a, b: b),
            sun_x,
        ),
        (
            "penumbra_inner_inside",
            "c = b - a + 0.001 deg: the last sliver visible",
            on_circle(lambda a, b: b - a + margin_deg),
            sun_x,
        ),
        (
            "umbra_inner_edge",
            "c = b - a - 0.001 deg: just in the umbra",
            on_circle(lambda a, b: b - a - margin_deg),
            sun_x,
        ),
        ("geo_behind", "the geostationary radius behind the Earth", (-42164.0, 0, 0), sun_x),
        (
            "iss_penumbra",
            "the ISS at 2008-09-20T12:16:35 (chapter 06)",
            *iss_at((2008, 9, 20, 12, 16, 35.0)),
        ),
        (
            "iss_umbra",
            "the ISS at 2008-09-20T12:40 (chapter 06)",
            *iss_at((2008, 9, 20, 12, 40, 0.0)),
        ),
        (
            "iss_sunlit",
            "the ISS at 2008-09-20T13:00 (chapter 06)",
            *iss_at((2008, 9, 20, 13, 0, 0.0)),
        ),
    )
    rows = []
    for name, comment, r, s in geometries:
        r, s = np.asarray(r, dtype=float), np.asarray(s, dtype=float)
        cyl, con = eclipse.cylindrical(r, s), eclipse.conical(r, s)
        values = {
            "r_km": r,
            "sun_km": s,
            "theta_deg": cyl.theta_deg,
            "d_km": cyl.d_km,
            "in_eclipse_cylindrical": bool(cyl.in_eclipse),
            "sun_radius_deg": con.sun_radius_deg,
            "earth_radius_deg": con.earth_radius_deg,
            "separation_deg": con.separation_deg,
            "illumination": con.illumination,
            "shadow": str(con.shadow),
            "in_eclipse_conical": bool(con.in_eclipse),
        }
        tolerances = {
            "theta_deg": 1e-4,
            "d_km": d_tol.value,
            "sun_radius_deg": angle_tol,
            "earth_radius_deg": angle_tol,
            "separation_deg": angle_tol,
            "illumination": lit_tol.value,
        }
        reason = f"{d_tol.why}; {lit_tol.why}; the edge cases are 50 m or 0.001 deg from an edge"
        rows.append((name, comment, values, tolerances, reason))
    return _build(
        "eclipse",
        "Eclipse: cylinder and cone",
        "thesis eqs. (18)-(20); Montenbruck & Gill (2000) sec. 3.4.2",
        fields,
        rows,
    )


# --- tle ----------------------------------------------------------------------------------------


def _with_columns(line, first_col, text):
    """A TLE line with ``text`` written from column ``first_col`` (1-based), checksum redone."""
    from adcs_cli.core import tle

    head = line[: first_col - 1] + text + line[first_col - 1 + len(text) : 68]
    return head + str(tle.checksum(head + "0"))


NOT_STORED = ("name", "epoch", "perigee_alt_km", "apogee_alt_km")


def tle_vectors():
    """Every field of thesis tables 1-2, the checksums and the epoch as a two-part JD."""
    from adcs_cli.core import tle

    ref_fields = "sgp4's twoline2rv, equal: tests/test_tle.py::test_every_field_equals_sgp4"
    ref_sum = "tests/test_tle.py::test_checksum_equals_sgp4 (sgp4's compute_checksum)"
    ref_alpha5 = "tests/test_tle.py::test_alpha5_round_trip_and_equals_sgp4"
    ref_epoch = (
        "sgp4's jdsatepoch, jdsatepochF: tests/test_vectors.py::test_tle_vectors_against_sgp4"
    )
    ref_derived = "tests/test_tle.py::test_derived_values_equal_sgp4_initialisation"
    parse = "a float parser (strtof) rounds the decimal text: two float steps of the value"

    def num(name, unit, doc, reference=ref_fields):
        return _out(name, "float", unit, doc, reference=reference, tolerance=parse)

    fields = (
        _inp("line1", "str", "", "TLE line 1 (69 characters)"),
        _inp("line2", "str", "", "TLE line 2"),
        _out("satnum", "int", "", "catalog number (Alpha-5 decoded)", reference=ref_alpha5),
        _out("classification", "str", "", "U, C or S", reference=ref_fields),
        _out("intl_designator", "str", "", "launch year, number, piece", reference=ref_fields),
        _out(
            "epoch_year",
            "int",
            "",
            "four digits: 57-99 -> 19xx, 00-56 -> 20xx",
            reference=ref_fields,
        ),
        _out(
            "epoch_day",
            "float",
            "d",
            "day of the year, 1.0 = 1 January 00:00",
            reference=ref_fields,
            tolerance="one float step: 3e-5 d = 2.6 s at day 264 (fails the 0.1 s need: parse "
            "epoch_day_int and epoch_day_fraction apart)",
        ),
        _out("epoch_day_int", "int", "d", "its integer part", reference=ref_fields),
        _out(
            "epoch_day_fraction",
            "float",
            "d",
            "its fraction (8 decimals: 0.86 ms)",
            reference=ref_fields,
            tolerance=parse,
        ),
        _out(
            "epoch_jd_day",
            "float",
            "d",
            "the epoch's JD at 0h (sgp4's jdsatepoch)",
            reference=ref_epoch,
            tolerance="an integer plus one half: exact in a float",
        ),
        _out(
            "epoch_jd_fraction",
            "float",
            "d",
            "the epoch's fraction of the day (sgp4's jdsatepochF)",
            reference=ref_epoch,
            tolerance=parse,
        ),
        num("ndot_over_2_rev_per_day2", "rev/d^2", "first derivative of the mean motion / 2"),
        num("nddot_over_6_rev_per_day3", "rev/d^3", "second derivative / 6 (implied decimal)"),
        num("bstar_per_earth_radius", "1/ER", "B* drag term (implied decimal)"),
        _out("ephemeris_type", "int", "", "0 for SGP4 element sets", reference=ref_fields),
        _out("element_set_number", "int", "", "element set count", reference=ref_fields),
        num("inclination_deg", "deg", "inclination"),
        num("raan_deg", "deg", "right ascension of the ascending node"),
        num("eccentricity", "", "eccentricity (implied decimal)"),
        num("arg_perigee_deg", "deg", "argument of perigee"),
        num("mean_anomaly_deg", "deg", "mean anomaly"),
        num(
            "mean_motion_rev_per_day",
            "rev/d",
            "mean motion (Kozai); keep it in double for "
            "SGP4 (adcs float32: a float costs 0.1 km in 3 days)",
        ),
        _out("rev_number", "int", "rev", "revolution number at the epoch", reference=ref_fields),
        _out("checksum_line1", "int", "", "digits + 1 per minus sign, mod 10", reference=ref_sum),
        _out("checksum_line2", "int", "", "the same for line 2", reference=ref_sum),
        _out(
            "period_min",
            "float",
            "min",
            "1440 / mean motion",
            reference=ref_derived,
            tolerance="four float steps",
        ),
        _out(
            "semi_major_axis_km",
            "float",
            "km",
            "from the Brouwer mean motion, WGS-72 (SGP4's a)",
            reference=ref_derived,
            tolerance="eight float steps (Brouwer's conversion: a few powers in float)",
        ),
    )
    iss1, iss2 = _bundled_lines("ISS")
    est1, est2 = _bundled_lines("ESTCUBE")
    aau1, aau2 = _bundled_lines("AAUSAT3")
    a51, a52 = _bundled_lines("SATKIT")
    sets = [
        (
            es.name.lower().replace(" ", "_").replace("(", "").replace(")", ""),
            f"bundled: {es.name}" + (" (the thesis' example)" if es.satnum == 25544 else ""),
            es.line1,
            es.line2,
        )
        for es in tle.parse_tle_text(tle.bundled_sample_text())
    ] + [
        ("epoch_year_57", "epoch year 57 means 1957", _with_columns(iss1, 19, "57"), iss2),
        ("epoch_year_56", "epoch year 56 means 2056", _with_columns(iss1, 19, "56"), iss2),
        (
            "epoch_day_1",
            "day 001.00000000: 1 January 00:00",
            _with_columns(aau1, 21, "001.00000000"),
            aau2,
        ),
        (
            "leap_day_366",
            "day 366.5 of the leap year 2024: 31 December, noon",
            _with_columns(est1, 21, "366.50000000"),
            est2,
        ),
        (
            "alpha5_z9999",
            "Alpha-5 Z9999 = 339999, the largest",
            _with_columns(a51, 3, "Z9999"),
            _with_columns(a52, 3, "Z9999"),
        ),
        (
            "signed_exponents",
            "explicit '+' mantissa and a negative nddot: '+12345-3', '-12345-6'",
            _with_columns(_with_columns(iss1, 54, "+12345-3"), 45, "-12345-6"),
            iss2,
        ),
        (
            "circular",
            "eccentricity 0000000 (a circular orbit)",
            aau1,
            _with_columns(aau2, 27, "0000000"),
        ),
    ]
    rows = []
    for name, comment, line1, line2 in sets:
        (es,) = tle.parse_tle_text(f"{line1}\n{line2}\n")
        t = instant(
            es.epoch.year,
            es.epoch.month,
            es.epoch.day,
            es.epoch.hour,
            es.epoch.minute,
            es.epoch.second + es.epoch.microsecond * 1e-6,
        )
        # The fields of `adcs tle parse --json`, less those that are not numbers of the set.
        values = {key: getattr(es, key) for key in tle.CONTRACT_KEYS if key not in NOT_STORED}
        day_int = int(math.floor(es.epoch_day))
        values.update(
            line1=line1,
            line2=line2,
            epoch_day_int=day_int,
            epoch_day_fraction=float(line1[23:32]) if line1[23] == "." else es.epoch_day - day_int,
            epoch_jd_day=t.jd_day,
            epoch_jd_fraction=t.jd_fraction,
            checksum_line1=tle.checksum(line1),
            checksum_line2=tle.checksum(line2),
        )
        floats = [f.name for f in fields if f.has_tolerance]
        tolerances = {k: 2 * spacing32(float(values[k])) for k in floats}
        tolerances.update(
            epoch_day=spacing32(es.epoch_day),
            epoch_jd_day=0.0,
            period_min=4 * spacing32(es.period_min),
            semi_major_axis_km=8 * spacing32(es.semi_major_axis_km),
        )
        reason = f"{parse}; epoch_day: one float step ({spacing32(es.epoch_day) * 86400:.1f} s)"
        rows.append((name, comment, values, tolerances, reason))
    return _build(
        "tle", "Two-line element sets", "thesis tables 1-2; CelesTrak's format", fields, rows
    )


# --- sgp4 and the frames ------------------------------------------------------------------------


def sgp4_vectors():
    """SGP4 in TEME at two-part times, and the frames mod, j2000 and ecef."""
    from adcs_cli.core import frames, propagate

    ref_teme = (
        "sgp4 (Vallado's code), to the last digit: tests/test_propagate.py::"
        "test_teme_equals_sgp4_exactly; Vallado's verification set: ::test_tcppver_golden_teme"
    )
    ref_j2000 = (
        "astropy GCRS within 0.01 km: tests/test_propagate.py::test_j2000_against_astropy_gcrs"
    )
    ref_mod = (
        'the IAU-1976/1980 chain built from ERFA within 0.05": tests/test_frames.py::'
        "test_teme_to_j2000_chain_against_erfa_built_chain"
    )
    ref_ecef = (
        "astropy ITRS (with UT1 - UTC added back) within 0.02 km: tests/test_propagate.py::"
        "test_ecef_against_astropy_itrs_and_ut1"
    )
    ref_gmst = "ERFA gmst82 to 1e-8 rad: tests/test_frames.py::test_gmst82_equals_erfa"
    r_tol, v_tol = TOLERANCES["r_km"], TOLERANCES["v_km_s"]
    g_tol, a_tol = TOLERANCES["gmst_rad"], TOLERANCES["rotation"]

    def vec(name, unit, doc, reference, tol):
        return _out(name, "float", unit, doc, (3,), reference=reference, tolerance=tol.why)

    fields = (
        _inp("line1", "str", "", "TLE line 1"),
        _inp("line2", "str", "", "TLE line 2"),
        *TIME_FIELDS,
        _out(
            "minutes_since_epoch",
            "float",
            "min",
            "SGP4's tsince",
            reference=ref_teme,
            tolerance="float seconds of the day (3.9 ms) in a double tsince: 1e-4 min",
        ),
        vec("r_teme_km", "km", "position, TEME", ref_teme, r_tol),
        vec("v_teme_km_s", "km/s", "velocity, TEME", ref_teme, v_tol),
        _out(
            "gmst_rad",
            "float",
            "rad",
            "GMST 1982 (UT1 = UTC)",
            reference=ref_gmst,
            tolerance=g_tol.why,
        ),
        _out(
            "A_j2000_from_teme",
            "float",
            "",
            "rotation TEME -> J2000 (v_j2000 = A v_teme)",
            (3, 3),
            reference=ref_mod,
            tolerance=a_tol.why,
        ),
        vec("r_mod_km", "km", "position, mean of date", ref_mod, r_tol),
        vec("r_j2000_km", "km", "position, J2000", ref_j2000, r_tol),
        vec("v_j2000_km_s", "km/s", "velocity, J2000", ref_j2000, v_tol),
        vec("r_ecef_km", "km", "position, Earth-fixed", ref_ecef, r_tol),
        vec("v_ecef_km_s", "km/s", "velocity seen in the Earth-fixed frame", ref_ecef, v_tol),
    )
    runs = (
        ("ISS", 0.0, "iss_epoch", "the ISS at its epoch (the thesis' element set)"),
        ("ISS", 60.0, "iss_plus_1h", "an hour later"),
        ("ISS", -(25.0 + 40.104192 / 60.0), "iss_chapter_05", "2008-09-20T12:00, chapter 05"),
        ("ISS", 1440.0, "iss_plus_1d", "a day later"),
        ("ISS", -1440.0, "iss_minus_1d", "a day before the epoch"),
        ("ISS", 4320.0, "iss_plus_3d", "3 days later: the tolerances' limit"),
        ("AAUSAT3", 0.0, "aausat3_epoch", "AAUSAT3 at its epoch (2015)"),
        ("AAUSAT3", 720.0, "aausat3_plus_12h", "12 h later"),
        ("ESTCUBE", 0.0, "estcube_epoch", "ESTCube-1 at its epoch (2024)"),
        ("ESTCUBE", 2160.0, "estcube_plus_36h", "36 h later"),
        ("SWISSCUBE", 0.0, "swisscube_epoch", "SwissCube at its epoch"),
        ("VANGUARD", 0.0, "vanguard_epoch", "Vanguard 1 at its epoch: e = 0.186"),
        ("VANGUARD", 360.0, "vanguard_plus_6h", "6 h later, near apogee and perigee"),
        ("SATKIT", 0.0, "alpha5_epoch", "the Alpha-5 set (A0000 = 100000) at its epoch"),
        ("SATKIT", -720.0, "alpha5_minus_12h", "12 h before its epoch"),
    )
    rows = []
    for prefix, offset_min, name, comment in runs:
        line1, line2 = _bundled_lines(prefix)
        propagator = propagate.Propagator(line1, line2)
        t = _after_epoch(propagator, offset_min)
        teme = propagator.teme(t.jd_day, jd_fraction=t.jd_fraction, warn_stale=False)
        states = {f: propagate.to_frame(teme, f) for f in ("mod", "j2000", "ecef")}
        values = dict(_time_values(t))
        values.update(
            line1=line1,
            line2=line2,
            minutes_since_epoch=teme.minutes_since_epoch,
            r_teme_km=teme.r_km,
            v_teme_km_s=teme.v_km_s,
            gmst_rad=frames.gmst82_rad(t.utc),
            A_j2000_from_teme=frames.A_j2000_from_teme(t.utc),
            r_mod_km=states["mod"].r_km,
            r_j2000_km=states["j2000"].r_km,
            v_j2000_km_s=states["j2000"].v_km_s,
            r_ecef_km=states["ecef"].r_km,
            v_ecef_km_s=states["ecef"].v_km_s,
        )
        tolerances = {
            "minutes_since_epoch": 1e-4,
            "gmst_rad": g_tol.value,
            "A_j2000_from_teme": a_tol.value,
            **{k: r_tol.value for k in ("r_teme_km", "r_mod_km", "r_j2000_km", "r_ecef_km")},
            **{k: v_tol.value for k in ("v_teme_km_s", "v_j2000_km_s", "v_ecef_km_s")},
        }
        reason = f"{r_tol.why}; {g_tol.why}"
        rows.append((name, f"{t.text} UTC: {comment}", values, tolerances, reason))
    return _build(
        "sgp4",
        "SGP4 and the frames",
        "Hoots & Roehrich 1980; Vallado et al. 2006 (TEME); Vallado 2013 sec. 3.7",
        fields,
        rows,
    )


def _after_epoch(propagator, offset_min):
    """The :class:`Instant` ``offset_min`` minutes after a TLE's epoch, to the microsecond."""
    epoch_day = int(round(propagator.satrec.jdsatepoch + 0.5)) - 2451545
    epoch_us = round(propagator.satrec.jdsatepochF * 86400e6)
    total_us = epoch_us + round(offset_min * 60e6)
    return instant_from_split(epoch_day + total_us // 86_400_000_000, total_us % 86_400_000_000)


# --- igrf ---------------------------------------------------------------------------------------


def igrf_vectors():
    """IGRF-14 at several degrees, the poles included (Alken et al. 2021, eq. 1)."""
    from adcs_cli.core import geodesy, igrf

    ref_field = (
        "ppigrf (independent IGRF-14 code) to 0.1 nT: tests/test_igrf.py::"
        "test_geodetic_field_against_ppigrf and ::test_geocentric_field_against_ppigrf; "
        "truncated degrees: ::test_truncated_degree_against_ppigrf; poles: "
        "::test_pole_against_ppigrf_just_off_the_pole; published check values to 0.03 nT: "
        "::test_published_check_values_geodetic"
    )
    ref_year = "astropy's decimal year: tests/test_igrf.py::test_decimal_year_against_astropy"
    ref_geo = "ERFA gd2gc/gc2gd: tests/test_igrf.py::test_geodetic_from_ecef_against_erfa"
    b = TOLERANCES["b_nT"]

    def field3(name, doc):
        return _out(name, "float", "nT", doc, (3,), reference=ref_field, tolerance=b.why)

    fields = TIME_FIELDS + (
        _inp("lat_deg", "float", "deg", "geodetic latitude (WGS84)"),
        _inp("lon_deg", "float", "deg", "east longitude"),
        _inp("alt_km", "float", "km", "height above the WGS84 ellipsoid"),
        _inp("degree", "int", "", "truncation degree N (1-13)"),
        _out(
            "decimal_year",
            "float",
            "yr",
            "the model's time: year + fraction of that year",
            reference=ref_year,
            tolerance="two float steps of 2030 (1 h each): 0.01 nT",
        ),
        _out(
            "r_ecef_km",
            "float",
            "km",
            "the point in ECEF, NIMA TR8350.2 eq. 4-14",
            (3,),
            reference=ref_geo,
            tolerance="four float steps of 7000 km (0.5 m each)",
        ),
        _out(
            "r_km",
            "float",
            "km",
            "geocentric radius",
            reference=ref_geo,
            tolerance="four float steps",
        ),
        _out(
            "colat_deg",
            "float",
            "deg",
            "geocentric colatitude",
            reference=ref_geo,
            tolerance="atan2 in float: 2e-5 deg",
        ),
        field3("b_rtp_nT", "B_r (up), B_theta (south), B_phi (east), geocentric"),
        field3("b_ned_nT", "north, east, down (geodetic)"),
        field3("b_ecef_nT", "the field in ECEF"),
        _out("total_nT", "float", "nT", "F = |B|", reference=ref_field, tolerance=b.why),
        _out("horizontal_nT", "float", "nT", "H", reference=ref_field, tolerance=b.why),
        _out(
            "declination_deg",
            "float",
            "deg",
            "D = atan2(east, north)",
            reference=ref_field,
            tolerance=f"{b.value} nT across H: degrees({b.value} / H); at a pole H ~ 0 and D is "
            "that of the meridian asked for",
        ),
        _out(
            "inclination_deg",
            "float",
            "deg",
            "I = atan2(down, H)",
            reference=ref_field,
            tolerance=f"degrees({b.value} / F)",
        ),
    )
    thesis = instant(2018, 3, 13, 15, 21)
    points = (
        (
            "tallinn_thesis",
            "chapter 07: Tallinn at 500 km, the thesis' date",
            thesis,
            59.4,
            24.7,
            500.0,
            13,
        ),
        ("equator_greenwich", "the equator at 0 deg E, 500 km", thesis, 0.0, 0.0, 500.0, 13),
        (
            "north_pole",
            "the geographic north pole, 500 km, meridian 0",
            instant(2024, 1, 1),
            90.0,
            0.0,
            500.0,
            13,
        ),
        (
            "north_pole_lon_90",
            "the same point, meridian 90 E: NED turns, ECEF does not",
            instant(2024, 1, 1),
            90.0,
            90.0,
            500.0,
            13,
        ),
        ("south_pole", "the south pole, 500 km", instant(2024, 1, 1), -90.0, 0.0, 500.0, 13),
        (
            "near_north_pole",
            "0.001 deg from the pole, 400 km",
            instant(2024, 1, 1),
            89.999,
            45.0,
            400.0,
            13,
        ),
        (
            "surface_2020",
            "on the ellipsoid, at the epoch 2020.0 exactly",
            instant(2020, 1, 1),
            45.0,
            -75.0,
            0.0,
            13,
        ),
        (
            "epoch_2025",
            "1000 km up at 2025.0: the interval 2025-2030 starts",
            instant(2025, 1, 1),
            -33.9,
            18.4,
            1000.0,
            13,
        ),
        (
            "span_end_2029",
            "the last day of the model's span (2030.0)",
            instant(2029, 12, 31, 12),
            60.0,
            -160.0,
            600.0,
            13,
        ),
        ("dateline", "the equator at 180 deg", instant(2024, 7, 1), 0.0, 180.0, 500.0, 13),
        (
            "south_atlantic",
            "over the South Atlantic Anomaly (weak field)",
            instant(2024, 7, 1),
            -26.0,
            -45.0,
            500.0,
            13,
        ),
        (
            "iss_2008",
            "where the thesis' ISS epoch is (2008)",
            instant(2008, 9, 20, 12, 25, 40.104192),
            51.6,
            -100.0,
            350.0,
            13,
        ),
        *(
            (f"tallinn_degree_{n}", f"Tallinn at degree {n}", thesis, 59.4, 24.7, 500.0, n)
            for n in (1, 2, 4, 8, 10, 12)
        ),
        (
            "north_pole_degree_8",
            "the north pole at degree 8",
            instant(2024, 1, 1),
            90.0,
            0.0,
            500.0,
            8,
        ),
    )
    rows = []
    for name, comment, t, lat, lon, alt, degree in points:
        year = float(igrf.decimal_year_from_jd(t.utc))
        r_ecef = geodesy.ecef_from_geodetic(lat_deg=lat, lon_deg=lon, alt_km=alt)
        sph = geodesy.spherical_from_ecef(r_ecef)
        r_km, colat = sph.r_km, sph.colat_rad
        rtp = igrf.field_geocentric(
            r_km=r_km, colat_rad=colat, lon_rad=np.radians(lon), decimal_year=year, degree=degree
        )
        ned = igrf.field_ned(lat_deg=lat, lon_deg=lon, alt_km=alt, decimal_year=year, degree=degree)
        elements = igrf.field_elements(ned)
        values = dict(_time_values(t))
        values.update(
            lat_deg=lat,
            lon_deg=lon,
            alt_km=alt,
            degree=degree,
            decimal_year=year,
            r_ecef_km=r_ecef,
            r_km=r_km,
            colat_deg=np.degrees(colat),
            b_rtp_nT=list(rtp),
            b_ned_nT=ned,
            b_ecef_nT=igrf.field_ecef(r_ecef, decimal_year=year, degree=degree),
            total_nT=elements.total_nT,
            horizontal_nT=elements.horizontal_nT,
            declination_deg=elements.declination_deg,
            inclination_deg=elements.inclination_deg,
        )
        horizontal = max(float(elements.horizontal_nT), 1e-300)
        tolerances = {
            "decimal_year": 2 * spacing32(year),
            "r_ecef_km": 4 * spacing32(7000.0),
            "r_km": 4 * spacing32(7000.0),
            "colat_deg": 2e-5,
            "b_rtp_nT": b.value,
            "b_ned_nT": b.value,
            "b_ecef_nT": b.value,
            "total_nT": b.value,
            "horizontal_nT": b.value,
            "declination_deg": min(180.0, math.degrees(b.value / horizontal)),
            "inclination_deg": math.degrees(b.value / float(elements.total_nT)),
        }
        rows.append((name, f"{t.text} UTC: {comment}", values, tolerances, b.why))
    return _build(
        "igrf", "IGRF-14", "Alken et al. 2021, eq. 1 (IGRF-14: Alken et al. 2025)", fields, rows
    )


# --- magnetometer -------------------------------------------------------------------------------


def magnetometer_vectors():
    """b_body = A b_eci + bias, clipped and quantised as the HMC5983 at gain 1090 LSb/G."""
    from adcs_cli.core import attitude, sensors

    ref = (
        "tests/test_sensors.py::test_noise_free_magnetometer_is_the_rotated_field_plus_bias and "
        "::test_magnetometer_output_is_quantised_and_saturates"
    )
    mag = TOLERANCES["mag_nT"]
    lsb = sensors.HMC5983_LSB_NT
    fields = (
        _inp("A_body_from_eci", "float", "", "attitude matrix (v_body = A v_eci)", (3, 3)),
        _inp("b_eci_nT", "float", "nT", "the model field (j2000)", (3,)),
        _inp("bias_body_nT", "float", "nT", "hard-iron bias, body frame", (3,)),
        _out("b_body_nT", "float", "nT", "A b_eci + bias", (3,), reference=ref, tolerance=mag.why),
        _out(
            "counts",
            "int",
            "LSb",
            "round(clip(b_body, +-130000 nT) / 91.74 nT)",
            (3,),
            reference=ref,
        ),
        _out(
            "b_measured_nT",
            "float",
            "nT",
            "counts x 91.74 nT (1e5/1090)",
            (3,),
            reference=ref,
            tolerance="two float steps of 1.3e5 nT",
        ),
    )
    tallinn_j2000 = np.array([-14112.9, -27831.9, -28113.7])  # chapter 07's b_j2000 (nT)
    rng = np.random.default_rng(14)
    from adcs_cli.core.float32_analysis import random_quaternions

    q = random_quaternions(rng, 2)
    euler = attitude.A_from_euler_deg(roll_deg=10.0, pitch_deg=-20.0, yaw_deg=30.0)
    about_z = attitude.A_from_q([0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)])
    cases = (
        ("identity", "body = j2000: b_body is b_eci", np.eye(3), tallinn_j2000, (0, 0, 0)),
        ("about_z_90", "the body turned 90 deg about z", about_z, tallinn_j2000, (0, 0, 0)),
        (
            "about_x_180",
            "180 deg about x: y and z change sign",
            np.diag([1.0, -1.0, -1.0]),
            tallinn_j2000,
            (0, 0, 0),
        ),
        (
            "default_truth",
            "adcs determine's default truth (10, -20, 30 deg)",
            euler,
            tallinn_j2000,
            (0, 0, 0),
        ),
        (
            "random_1",
            "a random attitude (seeded)",
            attitude.A_from_q(q[0]),
            tallinn_j2000,
            (0, 0, 0),
        ),
        (
            "random_2_bias",
            "another, with a hard-iron bias",
            attitude.A_from_q(q[1]),
            tallinn_j2000,
            (500.0, -300.0, 120.0),
        ),
        (
            "saturated",
            "a field beyond +-1.3 G: clipped",
            np.eye(3),
            (150000.0, -140000.0, 20000.0),
            (0, 0, 0),
        ),
        (
            "weak_field",
            "a field below one step: counts 0",
            np.eye(3),
            (40.0, -40.0, 10.0),
            (0, 0, 0),
        ),
    )
    rows = []
    for name, comment, A, b_eci, bias in cases:
        A, b_eci, bias = (np.asarray(v, dtype=float) for v in (A, b_eci, bias))
        b_body = A @ b_eci + bias
        measured = sensors.magnetometer_reading(A, b_eci, noise_sigma_nT=0.0, bias_body_nT=bias)
        ratio = np.clip(b_body, -sensors.HMC5983_RANGE_NT, sensors.HMC5983_RANGE_NT) / lsb
        if np.any(np.abs(np.abs(ratio - np.floor(ratio)) - 0.5) < 0.02):  # 2 nT from a tie
            raise ValueError(f"magnetometer case {name} is too close to a rounding tie")
        values = {
            "A_body_from_eci": A,
            "b_eci_nT": b_eci,
            "bias_body_nT": bias,
            "b_body_nT": b_body,
            "counts": np.round(ratio).astype(int),
            "b_measured_nT": measured,
        }
        tolerances = {"b_body_nT": mag.value, "b_measured_nT": 2 * spacing32(1.3e5)}
        reason = f"{mag.why}; every component is 2 nT or more from a rounding tie"
        rows.append((name, comment, values, tolerances, reason))
    return _build(
        "magnetometer", "Magnetometer", "HMC5983 datasheet (gain 1090 LSb/G)", fields, rows
    )


# --- svd ----------------------------------------------------------------------------------------


def _unit3(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _pair(angle_deg, first=(0.3, -0.5, 0.81), turn=(0.0, 0.0, 1.0)):
    """Two unit vectors ``angle_deg`` apart: ``first`` and it turned toward ``turn``."""
    r1 = _unit3(first)
    w = _unit3(np.cross(np.cross(r1, turn), r1))
    a = math.radians(angle_deg)
    return r1, math.cos(a) * r1 + math.sin(a) * w


def svd_vectors():
    """Thesis eqs. (21)-(23): Markley's SVD, its covariance and the trust rule."""
    from adcs_cli.core import attitude, sensors, wahba

    ref_att = (
        "scipy's Rotation.align_vectors: tests/test_wahba.py::"
        "test_cross_check_with_scipy_align_vectors; exact recovery: "
        "::test_exact_recovery_from_noise_free_vectors"
    )
    ref_p = "a Monte Carlo NEES of 3: tests/test_wahba.py::test_monte_carlo_nees_mean_is_three"
    ref_trust = (
        "tests/test_wahba.py::test_near_parallel_is_untrusted_and_sigma_grows_as_the_angle_closes"
        " and ::test_max_sigma_threshold_is_settable"
    )
    ref_rule = (
        "tests/test_wahba.py::test_thesis_rule_passes_a_useless_solution_because_elements_cancel"
    )
    law = (
        "the eps / sin^2(angle) law of adcs float32 (the SVD's small singular values carry "
        "eps s1): 8 eps / sin^2(angle) rad, at least 1e-6"
    )
    fields = (
        _inp("sun_body", "float", "", "Sun, body frame (any length)", (3,)),
        _inp("sun_eci", "float", "", "Sun, j2000", (3,)),
        _inp("mag_body", "float", "", "field, body frame (any length)", (3,)),
        _inp("mag_eci", "float", "", "field, j2000", (3,)),
        _inp("sigma_sun_rad", "float", "rad", "1-sigma of the Sun vector"),
        _inp("sigma_mag_rad", "float", "rad", "1-sigma of the field vector"),
        _out(
            "profile_matrix",
            "float",
            "1/rad^2",
            "B = sum a_i b_i r_i^T, eq. (21)",
            (3, 3),
            reference=ref_att,
            tolerance="8 float steps of the largest element",
        ),
        _out(
            "singular_values",
            "float",
            "1/rad^2",
            "S11 >= S22 >= S33 of B, eq. (22)",
            (3,),
            reference=ref_att,
            tolerance="8 eps S11 (a backward-stable SVD)",
        ),
        _out(
            "A_body_from_eci",
            "float",
            "",
            "A = U diag(1, 1, d) V^T, eq. (22)",
            (3, 3),
            reference=ref_att,
            tolerance=law,
        ),
        _out(
            "q_xyzw",
            "float",
            "",
            "its quaternion, q4 >= 0 (compare up to sign)",
            (4,),
            reference=ref_att,
            tolerance=law,
        ),
        _out(
            "covariance_rad2",
            "float",
            "rad^2",
            "P, eq. (23), body frame",
            (3, 3),
            reference=ref_p,
            tolerance=f"relative to max |P|: {law}",
        ),
        _out(
            "sigma_deg",
            "float",
            "deg",
            "sqrt(diag P): 1-sigma about body x, y, z",
            (3,),
            reference=ref_p,
            tolerance="the same, relative to sigma_max_deg",
        ),
        _out(
            "sigma_max_deg",
            "float",
            "deg",
            "sqrt of P's largest eigenvalue",
            reference=ref_trust,
            tolerance="the same, relative",
        ),
        _out(
            "loss",
            "float",
            "",
            "Wahba's loss sum a_i - tr(A B^T)",
            reference=ref_att,
            tolerance="8 eps sum(a_i): the trace form cancels in float",
        ),
        _out(
            "observation_angle_deg",
            "float",
            "deg",
            "angle between the body vectors",
            reference=ref_trust,
            tolerance="atan2 of float cross and dot products: 1e-4 deg",
        ),
        _out(
            "unobservable", "bool", "", "B of rank one (parallel observations)", reference=ref_trust
        ),
        _out(
            "trusted",
            "bool",
            "",
            "observable, >= 5 deg from parallel, sigma_max <= 5 deg",
            reference=ref_trust,
        ),
        _out(
            "trust_reason",
            "str",
            "",
            "ok, unobservable, near-parallel or sigma-above-threshold",
            reference=ref_trust,
        ),
        _out(
            "thesis_rule_sum_rad2",
            "float",
            "rad^2",
            "the thesis' rule: the sum of all of P",
            reference=ref_rule,
            tolerance="9 times P's tolerance",
        ),
        _out(
            "thesis_rule_ok",
            "bool",
            "",
            "that sum < 0.1 rad^2 (a flawed rule, kept to show it)",
            reference=ref_rule,
        ),
    )
    chain_sigmas = (sensors.sun_sensor_sigma_rad(noise_sigma=0.01), 200.0 / 25000.0)
    truth = attitude.A_from_euler_deg(roll_deg=10.0, pitch_deg=-20.0, yaw_deg=30.0)
    axis111 = _unit3((1.0, 1.0, 1.0))
    half_turn = attitude.A_from_q(np.append(axis111, 0.0))

    def noise_free(angle_deg, A=truth, sigmas=chain_sigmas, **pair):
        r1, r2 = _pair(angle_deg, **pair)
        return A @ r1, r1, A @ r2, r2, *sigmas

    deg = math.radians
    cases = (
        (
            "chapter_09",
            "chapter 09's example (CLI sigmas 1 and 0.5 deg)",
            ((0, -1, 0), (1, 0, 0), (0.6, 0, 0.8), (0, 0.6, 0.8), deg(1.0), deg(0.5)),
        ),
        (
            "chapter_09_inconsistent",
            "chapter 09's second example: an inconsistent pair (loss > 0)",
            ((0, -1, 0), (1, 0, 0), (0.6, 0.1, 0.8), (0, 0.6, 0.8), deg(1.0), deg(0.5)),
        ),
        ("perpendicular", "noise-free, 90 deg apart, the chain's sigmas", noise_free(90.0)),
        ("separation_45", "noise-free, 45 deg apart", noise_free(45.0)),
        (
            "separation_10",
            "noise-free, 10 deg apart: trusted (sigma_max 4.6 deg)",
            noise_free(10.0),
        ),
        ("separation_5_1", "beyond the 5 deg guard, but sigma_max 9 deg", noise_free(5.1)),
        ("separation_4_9", "just inside it: near-parallel", noise_free(4.9)),
        ("separation_1", "near-parallel, 1 deg", noise_free(1.0)),
        ("separation_0_1", "near-parallel, 0.1 deg: float32 keeps 2 % of sigma", noise_free(0.1)),
        ("antiparallel", "179.9 deg apart: as degenerate as parallel", noise_free(179.9)),
        ("truth_identity", "the body frame is j2000", noise_free(90.0, A=np.eye(3))),
        (
            "truth_180",
            "the truth is 180 deg about (1, 1, 1)/sqrt(3)",
            noise_free(60.0, A=half_turn),
        ),
        (
            "sigma_4_9_deg",
            "perpendicular, both sigmas 4.9 deg: sigma_max 4.9, trusted",
            noise_free(90.0, sigmas=(deg(4.9), deg(4.9))),
        ),
        (
            "sigma_5_1_deg",
            "both 5.1 deg: sigma_max 5.1, untrusted",
            noise_free(90.0, sigmas=(deg(5.1), deg(5.1))),
        ),
        (
            "thesis_rule_fooled",
            "1 deg apart along (1, -1, 0): the sum of P cancels",
            noise_free(1.0, A=np.eye(3), first=(1.0, -1.0, 0.0), turn=(0.0, 0.0, 1.0)),
        ),
    )
    rows = []
    for name, comment, (sb, se, mb, me, ss, sm) in cases:
        sb, se, mb, me = (np.asarray(v, dtype=float) for v in (sb, se, mb, me))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            sol = wahba.solve_sun_mag(
                sun_body=sb, sun_eci=se, mag_body=mb, mag_eci=me, sigma_sun_rad=ss, sigma_mag_rad=sm
            )
        angle = float(sol.observation_angle_deg)
        sin2 = math.sin(math.radians(min(angle, 180.0 - angle))) ** 2
        rel = min(2.0, max(8 * EPS32 / sin2, 1e-6)) if sin2 > 0 else 2.0
        p_max = float(np.max(np.abs(sol.covariance_rad2)))
        weights = 1.0 / ss**2 + 1.0 / sm**2
        values = {
            "sun_body": sb,
            "sun_eci": se,
            "mag_body": mb,
            "mag_eci": me,
            "sigma_sun_rad": ss,
            "sigma_mag_rad": sm,
            "profile_matrix": sol.B,
            "singular_values": sol.singular_values,
            "A_body_from_eci": sol.A_body_from_eci,
            "q_xyzw": sol.q_xyzw,
            "covariance_rad2": sol.covariance_rad2,
            "sigma_deg": sol.sigma_deg,
            "sigma_max_deg": sol.sigma_max_deg,
            "loss": sol.loss,
            "observation_angle_deg": angle,
            "unobservable": bool(sol.unobservable),
            "trusted": bool(sol.trusted),
            "trust_reason": str(sol.trust_reason),
            "thesis_rule_sum_rad2": sol.thesis_rule_sum_rad2,
            "thesis_rule_ok": bool(sol.thesis_rule_ok),
        }
        tolerances = {
            "profile_matrix": 8 * spacing32(float(np.max(np.abs(sol.B)))),
            "singular_values": 8 * EPS32 * float(sol.singular_values[0]),
            "A_body_from_eci": rel,
            "q_xyzw": rel,
            "covariance_rad2": rel * p_max,
            "sigma_deg": rel * float(sol.sigma_max_deg),
            "sigma_max_deg": rel * float(sol.sigma_max_deg),
            "loss": 8 * EPS32 * weights,
            "observation_angle_deg": 1e-4,
            "thesis_rule_sum_rad2": 9 * rel * p_max,
        }
        reason = f"{law}: here {rel:.2g} (the pair is {angle:g} deg apart)"
        rows.append((name, comment, values, tolerances, reason))
    return _build(
        "svd", "Wahba's problem by SVD", "thesis eqs. (21)-(23); Markley 1988", fields, rows
    )


# --- a_to_q -------------------------------------------------------------------------------------


def a_to_q_vectors():
    """The thesis' A_to_q with Shepperd's branch, 180 deg rotations included."""
    from adcs_cli.core import attitude

    ref = (
        "tests/test_attitude.py::test_q_to_A_to_q_round_trip, ::test_round_trip_near_180_degrees,"
        " ::test_each_branch_is_taken_and_correct, "
        "::test_thesis_listing_erratum_at_180_degrees_about_111"
    )
    q_tol = TOLERANCES["q"]
    fields = (
        _inp("A_body_from_eci", "float", "", "an attitude matrix (orthonormal, det +1)", (3, 3)),
        _out(
            "q_xyzw",
            "float",
            "",
            "its quaternion, scalar last, q4 >= 0",
            (4,),
            reference=ref,
            tolerance=q_tol.why,
        ),
        _out(
            "angle_deg",
            "float",
            "deg",
            "rotation angle 2 atan2(|q_vec|, q4)",
            reference=ref,
            tolerance="1e-4 deg (from q's float rounding)",
        ),
    )

    def about(axis, angle_deg):
        half = math.radians(angle_deg) / 2
        return attitude.A_from_q(np.append(_unit3(axis) * math.sin(half), math.cos(half)))

    from adcs_cli.core.float32_analysis import random_quaternions

    rng = np.random.default_rng(15)
    random_q = random_quaternions(rng, 3)
    cases = (
        ("identity", "no rotation", np.eye(3)),
        ("x_90", "90 deg about x", about((1, 0, 0), 90)),
        ("y_90", "90 deg about y", about((0, 1, 0), 90)),
        ("z_90", "90 deg about z", about((0, 0, 1), 90)),
        ("x_180", "180 deg about x: q4 = 0, branch q1", about((1, 0, 0), 180)),
        ("y_180", "180 deg about y: branch q2", about((0, 1, 0), 180)),
        ("z_180", "180 deg about z: branch q3", about((0, 0, 1), 180)),
        (
            "diagonal_180",
            "180 deg about (1, 1, 1)/sqrt(3): the thesis listing divides by 0",
            about((1, 1, 1), 180),
        ),
        (
            "oblique_179_999",
            "179.999 deg about (1, 2, 3): the listing loses digits",
            about((1, 2, 3), 179.999),
        ),
        ("tiny", "1e-6 rad about z", about((0, 0, 1), math.degrees(1e-6))),
        ("cyclic_120", "120 deg about (1, 1, 1): a permutation of the axes", about((1, 1, 1), 120)),
        ("xy_90", "90 deg about (1, 1, 0)", about((1, 1, 0), 90)),
        *(
            (f"random_{i + 1}", "a random attitude (seeded)", attitude.A_from_q(random_q[i]))
            for i in range(3)
        ),
    )
    rows = []
    for name, comment, A in cases:
        q = attitude.q_from_A(A)
        angle = math.degrees(2.0 * math.atan2(float(np.linalg.norm(q[:3])), float(q[3])))
        values = {"A_body_from_eci": A, "q_xyzw": q, "angle_deg": angle}
        rows.append((name, comment, values, {"q_xyzw": q_tol.value, "angle_deg": 1e-4}, q_tol.why))
    return _build(
        "a_to_q",
        "Quaternion from the attitude matrix",
        "the thesis' A_to_q; Shepperd 1978",
        fields,
        rows,
    )


# --- the whole chain ----------------------------------------------------------------------------


class _NoNoise:
    """A generator that draws zeros: the chain's sensors without noise (still quantised)."""

    def normal(self, loc, scale, size):
        return np.zeros(size)


def chain_vectors():
    """The thesis' Figure 12 at a few epochs: noise-free sensors, default sigmas, conical model."""
    from adcs_cli.core import attitude, determine, propagate

    ref = (
        "the core's chain: tests/test_determine.py::test_noise_free_chain_recovers_the_true_"
        "attitude and ::test_field_in_j2000_matches_ppigrf_rotated_by_erfa"
    )
    r_tol, sun_tol, q_tol = TOLERANCES["r_km"], TOLERANCES["sun_unit"], TOLERANCES["chain_q"]
    b_why = "SGP4's 0.04 km in a field gradient of ~20 nT/km, plus IGRF in float: 2 nT"
    fields = (
        _inp("line1", "str", "", "TLE line 1"),
        _inp("line2", "str", "", "TLE line 2"),
        *TIME_FIELDS,
        _inp("q_true_xyzw", "float", "", "the true attitude (the simulation's)", (4,)),
        _inp("sun_readings", "float", "", "the six faces, +X -X +Y -Y +Z -Z (noise-free)", (6,)),
        _inp("mag_body_nT", "float", "nT", "the magnetometer (noise-free, quantised)", (3,)),
        _inp("sigma_sun_rad", "float", "rad", "Sun sigma (grows as 1/illumination; null in umbra)"),
        _inp("sigma_mag_rad", "float", "rad", "field sigma"),
        _out(
            "r_j2000_km",
            "float",
            "km",
            "SGP4, rotated to j2000",
            (3,),
            reference=ref,
            tolerance=r_tol.why,
        ),
        _out(
            "r_ecef_km",
            "float",
            "km",
            "SGP4, rotated to ecef",
            (3,),
            reference=ref,
            tolerance=r_tol.why,
        ),
        _out(
            "sun_j2000_unit",
            "float",
            "",
            "satellite-to-Sun direction, j2000",
            (3,),
            reference=ref,
            tolerance=sun_tol.why,
        ),
        _out(
            "illumination",
            "float",
            "",
            "visible fraction of the Sun (conical model)",
            reference=ref,
            tolerance=TOLERANCES["illumination"].why,
        ),
        _out(
            "b_ecef_nT",
            "float",
            "nT",
            "IGRF-14 at the satellite, ecef",
            (3,),
            reference=ref,
            tolerance=b_why,
        ),
        _out(
            "b_j2000_nT", "float", "nT", "the same in j2000", (3,), reference=ref, tolerance=b_why
        ),
        _out(
            "sun_body_unit",
            "float",
            "",
            "eqs. (13)-(17) from the readings (null in umbra)",
            (3,),
            reference=ref,
            tolerance=TOLERANCES["sunsensor_unit"].why,
        ),
        _out(
            "q_est_xyzw",
            "float",
            "",
            "the SVD estimate (null in umbra; compare up to sign)",
            (4,),
            reference=ref,
            tolerance=q_tol.why,
        ),
        _out(
            "error_deg",
            "float",
            "deg",
            "angle between estimate and truth",
            reference=ref,
            tolerance="q's tolerance as an angle: 0.006 deg",
        ),
        _out(
            "sigma_max_deg",
            "float",
            "deg",
            "eq. (23), worst direction",
            reference=ref,
            tolerance="1e-4 relative (trusted geometry)",
        ),
        _out("trusted", "bool", "", "the trust rule's verdict", reference=ref),
        _out("trust_reason", "str", "", "ok, ..., or eclipse", reference=ref),
    )
    rng = np.random.default_rng(16)
    from adcs_cli.core.float32_analysis import random_quaternions

    random_q = random_quaternions(rng, 2)
    default_q = attitude.q_from_A(determine.true_attitude())
    epochs = (
        (
            "iss_sunlit",
            "the ISS at 2008-09-20T12:00 (chapter 05's time), default truth",
            "ISS",
            instant(2008, 9, 20, 12),
            default_q,
        ),
        (
            "iss_penumbra",
            "the ISS in the penumbra at 12:16:35 (chapter 06)",
            "ISS",
            instant(2008, 9, 20, 12, 16, 35),
            default_q,
        ),
        (
            "iss_umbra",
            "the ISS in the umbra at 12:40: no Sun, no solution",
            "ISS",
            instant(2008, 9, 20, 12, 40),
            default_q,
        ),
        (
            "aausat3_chapter_10",
            "AAUSAT3 at 2015-03-02T13:00 (chapter 10)",
            "AAUSAT3",
            instant(2015, 3, 2, 13),
            default_q,
        ),
        (
            "estcube_2024",
            "ESTCube-1, 2024-07-12T06:00, a random truth",
            "ESTCUBE",
            instant(2024, 7, 12, 6),
            random_q[0],
        ),
        (
            "alpha5_2024",
            "the Alpha-5 set, 2024-11-18T16:00, another random truth",
            "SATKIT",
            instant(2024, 11, 18, 16),
            random_q[1],
        ),
    )
    rows = []
    for name, comment, prefix, t, q_true in epochs:
        line1, line2 = _bundled_lines(prefix)
        propagator = propagate.Propagator(line1, line2)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # old TLEs are far from "now": fine
            chain = determine.run_chain(
                propagator,
                t.utc.reshape(1),
                A_true_body_from_eci=attitude.A_from_q(q_true),
                rng=_NoNoise(),
                eclipse_model="conical",
            )
        values = dict(_time_values(t))
        values.update(
            line1=line1,
            line2=line2,
            q_true_xyzw=q_true,
            sun_readings=chain.sun_readings[0],
            mag_body_nT=chain.mag_body_nT[0],
            sigma_sun_rad=chain.sigma_sun_rad[0],
            sigma_mag_rad=chain.sigma_mag_rad[0],
            r_j2000_km=chain.r_j2000_km[0],
            r_ecef_km=chain.r_ecef_km[0],
            sun_j2000_unit=chain.sun_j2000_unit[0],
            illumination=chain.illumination[0],
            b_ecef_nT=chain.b_ecef_nT[0],
            b_j2000_nT=chain.b_j2000_nT[0],
            sun_body_unit=chain.sun_body_unit[0],
            q_est_xyzw=chain.q_est_xyzw[0],
            error_deg=chain.error_deg[0],
            sigma_max_deg=chain.sigma_max_deg[0],
            trusted=bool(chain.trusted[0]),
            trust_reason=str(chain.trust_reason[0]),
        )
        sigma_max = float(chain.sigma_max_deg[0]) if chain.lit[0] else 0.0
        tolerances = {
            "r_j2000_km": r_tol.value,
            "r_ecef_km": r_tol.value,
            "sun_j2000_unit": sun_tol.value,
            "illumination": TOLERANCES["illumination"].value,
            "b_ecef_nT": 2.0,
            "b_j2000_nT": 2.0,
            "sun_body_unit": TOLERANCES["sunsensor_unit"].value,
            "q_est_xyzw": q_tol.value,
            "error_deg": 0.006,
            "sigma_max_deg": 1e-4 * sigma_max,
        }
        reason = f"the onboard recipe end to end: {q_tol.why}; {r_tol.why}"
        rows.append((name, f"{t.text} UTC: {comment}", values, tolerances, reason))
    return _build(
        "chain", "The whole chain (Figure 12)", "thesis sec. 3.6 and Figure 12", fields, rows
    )


BUILDERS = {
    "julian": julian_vectors,
    "sun": sun_vectors,
    "parallax": parallax_vectors,
    "sunsensor": sunsensor_vectors,
    "eclipse": eclipse_vectors,
    "tle": tle_vectors,
    "sgp4": sgp4_vectors,
    "igrf": igrf_vectors,
    "magnetometer": magnetometer_vectors,
    "svd": svd_vectors,
    "a_to_q": a_to_q_vectors,
    "chain": chain_vectors,
}


class UnknownStepError(ValueError):
    """A step name that is not one of :data:`STEPS` (the CLI turns it into an input error)."""


def step_vectors(names=STEPS):
    """The :class:`StepVectors` of ``names`` (in the order of :data:`STEPS`)."""
    unknown = [n for n in names if n not in BUILDERS]
    if unknown:
        raise UnknownStepError(f"unknown step {unknown[0]!r}; expected one of {', '.join(STEPS)}")
    return [BUILDERS[name]() for name in STEPS if name in names]
