"""``adcs sun``: the Sun's direction and distance at a UTC time (thesis eqs. 8-12)."""

import typer

from adcs_cli.cli import common
from adcs_cli.cli.common import JSON_HELP, TIME_OPTION_HELP, guarded, one_time
from adcs_cli.core.errors import AdcsInputError

# The years the almanac formula is stated for (Astronomical Almanac sec. C5: 0.01 deg there).
# Outside them its error grows; measured against astropy (mean equator of date): 0.1 deg at the
# years 1000 and 3000, 0.4 deg at 5000, 2 deg at 9999.
FORMULA_YEARS = (1950, 2050)


def register(app):
    """Add ``adcs sun`` to the main app."""
    app.command("sun")(sun_command)


@guarded
def sun_command(
    time: str | None = typer.Argument(
        None, metavar="TIME", help="ISO 8601 UTC time, e.g. 2018-03-13T15:21, or 'now'."
    ),
    time_option: str | None = typer.Option(None, "--time", help=TIME_OPTION_HELP),
    frame: str = typer.Option(
        "j2000",
        "--frame",
        metavar="mod|j2000",
        help="mod: mean equator and equinox of date (what the formula gives); j2000: the "
        "thesis' ECI (precessed back to J2000.0).",
    ),
    r_sat_km: str | None = typer.Option(
        None,
        "--r-sat-km",
        metavar="X,Y,Z",
        help="Satellite position in km, in the same frame as --frame: the output is then the "
        "satellite-to-Sun direction, with the parallax (eq. 12).",
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """The Sun's unit vector and distance from the Astronomical Almanac formula (eqs. 8-11).

    The teaching text shows n, L, g, lambda, eps and the distance with units, and what the
    frame does: the formula gives mean-of-date coordinates, and the thesis' 0.23-0.3 deg
    against MATLAB's planetEphemeris (J2000) is nearly all precession plus the listing's 1.95.

    Examples: adcs sun 2018-03-13T15:21 ; adcs sun 2018-03-13 --frame mod --r-sat-km
    6778,0,0 --json
    """
    import warnings

    from adcs_cli.core import geodesy, julian, sun
    from adcs_cli.core.timeutil import format_utc
    from adcs_cli.core.vectors import angle_deg

    time = one_time(time, time_option)
    if time is None:
        raise AdcsInputError("give a time: adcs sun TIME (e.g. adcs sun 2018-03-13T15:21)")
    moment = common.parse_time(time, label="TIME")
    frame = common.parse_frame(frame, allowed=("mod", "j2000"))
    first, last = FORMULA_YEARS
    if not first <= moment.year <= last:
        warnings.warn(
            f"TIME {format_utc(moment)}: the almanac formula is stated for {first}-{last} "
            "(0.01 deg there); its error grows outside: about 0.1 deg at the years 1000 and "
            "3000, 2 deg at 9999",
            stacklevel=1,
        )
    r_sat = None
    if r_sat_km is not None:
        r_sat = common.parse_vector(r_sat_km, option="r-sat-km", nonzero=False)
        r_norm_km = common.check_position_km(r_sat, what="--r-sat-km")
        if r_norm_km < geodesy.WGS84_A_KM:
            warnings.warn(
                f"--r-sat-km: |r| = {r_norm_km:.6g} km is below the Earth's surface: is the "
                "position in km, and geocentric?",
                stacklevel=1,
            )

    jd = julian.UtcJD.from_datetime(moment)
    mod = sun.sun_position(jd, frame="mod")
    j2000 = sun.sun_position(jd, frame="j2000")
    result = mod if frame == "mod" else j2000
    listing = sun.sun_thesis_listing(jd)
    from_sat = sun.sun_from_satellite(result, r_sat) if r_sat is not None else None

    record = {
        "time_utc": format_utc(moment),
        "jd": float(jd.jd),
        "jd_day": float(jd.day),
        "jd_fraction": float(jd.fraction),
        "frame": frame,
        "unit": (from_sat.unit if from_sat else result.unit),
        "distance_km": float(from_sat.distance_km if from_sat else result.distance_km),
        "mean_longitude_deg": float(result.mean_longitude_deg),
        "mean_anomaly_deg": float(result.mean_anomaly_deg),
        "ecliptic_longitude_deg": float(result.ecliptic_longitude_deg),
        "obliquity_deg": float(result.obliquity_deg),
    }
    if from_sat:
        record["parallax_deg"] = float(from_sat.parallax_deg)
        record["earth_to_sun_unit"] = result.unit
    if json_output:
        common.print_json(record)
        return

    findings = {
        "precession_deg": float(angle_deg(mod.unit, j2000.unit)),
        "listing_1_95_deg": float(angle_deg(listing.unit, mod.unit)),
        "listing_vs_j2000_deg": float(angle_deg(listing.unit, j2000.unit)),
        "listing_distance_error_km": float(listing.distance_km - mod.distance_km),
    }
    _teach(record, result, findings, r_sat=r_sat)


def _vec(v):
    """A 3-vector as text with six decimals."""
    return "(" + ", ".join(f"{x:+.6f}" for x in v) + ")"


def _teach(record, result, findings, *, r_sat):
    """The teaching text: eqs. 8-11 filled in, the frame, the parallax and the finding."""
    from adcs_cli.cli.teaching import prose, show, unbroken

    n = float(result.days_since_j2000)
    frame = record["frame"]
    mean_longitude = f"L = 280.460 + 0.9856474 n = {record['mean_longitude_deg']:.4f} deg"
    mean_anomaly = f"g = 357.528 + 0.9856003 n = {record['mean_anomaly_deg']:.4f} deg"
    lines = [
        prose(
            f"[bold]The Sun at {record['time_utc']} UTC[/bold] (thesis eqs. 8-11: the "
            "Astronomical Almanac's low-precision formula, AA section C5; Vallado 2013 "
            "algorithm 29)"
        ),
        "",
        f"JD = {record['jd']:.6f} d (adcs julian)",
        f"eq. (8)   n = JD - 2451545.0 = {n:.6f} d since J2000.0",
        prose(f"{unbroken(mean_longitude)} (mean longitude, reduced to 0-360)", indent=10),
        prose(f"{unbroken(mean_anomaly)} (mean anomaly)", indent=10),
        "eq. (9)   lambda = L + 1.915 sin g + 0.020 sin 2g",
        f"                 = {record['ecliptic_longitude_deg']:.4f} deg (ecliptic longitude)",
        f"eq. (10)  eps = 23.439 - 0.0000004 n = {record['obliquity_deg']:.6f} deg (obliquity)",
        "eq. (11)  s_mod = (cos lambda, cos eps sin lambda, sin eps sin lambda)",
        "distance  R = 1.00014 - 0.01671 cos g - 0.00014 cos 2g",
        prose(
            f"= {float(result.distance_au):.6f} AU = {float(result.distance_km):,.0f} km "
            "(1 AU = 149,597,870.7 km, IAU 2012 B2)",
            indent=12,
            hang=14,
        ),
        "",
    ]
    if frame == "mod":
        lines.append(f"s_mod = {_vec(result.unit)}: mean equator and equinox of date")
    else:
        lines.append(
            prose(
                f"s_j2000 = P^T s_mod = {_vec(result.unit)}: P is the IAU-1976 precession "
                "(Lieske 1977) from J2000.0 to the date, so P^T takes s back to J2000"
            )
        )
    if r_sat is not None:
        lines += [
            "",
            prose(
                f"eq. (12)  satellite at r = {_vec(r_sat)} km, taken in the {frame} frame "
                f"({unbroken('--r-sat-km')} must be in the same frame as --frame)",
                hang=10,
            ),
            "          s_sat = (R s - r) / |R s - r|",
            prose(
                f"= {_vec(record['unit'])}, {record['distance_km']:,.0f} km to the Sun",
                indent=16,
                hang=18,
            ),
            prose(
                f"parallax = angle(s, s_sat) = {record['parallax_deg']:.6f} deg "
                f"(at most {unbroken('asin(|r| / R)')}: 0.0027 deg in LEO)",
                indent=10,
                hang=12,
            ),
        ]
    lines += [
        "",
        prose(
            "[bold]Finding of this project[/bold]: the thesis compared its Sun vector with "
            "MATLAB's planetEphemeris (J2000) and found 0.23-0.3 deg. The formula gives "
            "mean-of-date coordinates; for this date:"
        ),
        f"  angle between s_mod and s_j2000 (precession) = {findings['precession_deg']:.4f} deg",
        prose(
            "  the listing's 1.95 instead of 1.915 in eq. (9) moves the Sun by "
            f"{findings['listing_1_95_deg']:.4f} deg",
            hang=4,
        ),
        prose(
            f"  listing (1.95, of date) vs s_j2000 = {findings['listing_vs_j2000_deg']:.4f} deg, "
            "what such a comparison sees, give or take aberration (20.5\", in the almanac's "
            "lambda but not in an ephemeris) and the formula's own 0.01 deg",
            hang=4,
        ),
        prose(
            "  the listing's cos of g in degrees (instead of radians) puts the distance off by "
            f"{findings['listing_distance_error_km']:+,.0f} km",
            hang=4,
        ),
        prose(
            "Pitfall: a Sun vector in j2000 and a magnetic field in another frame give a wrong "
            "attitude; every vector of one solution must be in the same frame."
        ),
    ]
    show(lines)
