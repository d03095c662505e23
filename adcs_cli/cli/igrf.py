"""``adcs igrf``: the IGRF-14 magnetic field at a time and place, synthesised in this project."""

import typer

from adcs_cli.cli import common
from adcs_cli.cli.common import JSON_HELP, guarded
from adcs_cli.core.errors import AdcsInputError


def register(app):
    """Add ``adcs igrf`` to the main app."""
    app.command("igrf")(igrf_command)


def _location(lat, lon, alt_km, r_ecef_km):
    """Exactly one of the two location forms, complete; returns ('geodetic'|'ecef', values)."""
    geodetic = (lat, lon, alt_km)
    given = [v is not None for v in geodetic]
    if r_ecef_km is not None and any(given):
        raise AdcsInputError("give either --lat/--lon/--alt-km or --r-ecef-km, not both")
    if r_ecef_km is not None:
        return "ecef", common.parse_position_km(r_ecef_km, option="r-ecef-km")
    if not all(given):
        if not any(given):
            raise AdcsInputError("give a location: --lat DEG --lon DEG --alt-km H or --r-ecef-km")
        missing = [n for n, g in zip(("--lat", "--lon", "--alt-km"), given, strict=True) if not g]
        raise AdcsInputError(f"geodetic location incomplete: {', '.join(missing)} missing")
    # The latitude's range (and the height's floor) are the core's checks; the longitude is
    # bounded at one turn either way, the height as every position (common.MAX_POSITION_KM).
    return "geodetic", (
        common.parse_float(lat, option="lat", name="latitude"),
        common.parse_float(lon, option="lon", low=-360.0, high=360.0, unit="deg", name="longitude"),
        common.parse_float(
            alt_km, option="alt-km", high=common.MAX_POSITION_KM, unit="km", name="altitude"
        ),
    )


def _outside_digits(year, *, before):
    """The decimal year to 9 decimals (0.03 s), rounded away from the span so that it never
    prints as the span's own end: 1899-12-31T23:59:59 is 1899.999999968, not 1900.0000."""
    import math

    scaled = year * 1e9
    return f"{(math.floor(scaled) if before else math.ceil(scaled)) / 1e9:.9f}"


def check_igrf_span(moment, *, option="time"):
    """Refuse a time outside the model's span, naming the time and its decimal year with
    enough digits to be seen outside."""
    from adcs_cli.core import igrf
    from adcs_cli.core.julian import UtcJD
    from adcs_cli.core.timeutil import format_utc

    model = igrf.load_model()
    year = float(igrf.decimal_year_from_jd(UtcJD.from_datetime(moment)))
    try:
        return igrf.epoch_interval(year, model=model)
    except igrf.ModelSpanError:
        digits = _outside_digits(year, before=year < model.first_year)
        raise igrf.ModelSpanError(
            f"--{option} {format_utc(moment)}: time {digits} (decimal year) is outside the "
            f"{model.name} model's span {model.first_year:.1f}-{model.last_year:.1f}"
        ) from None


def _compute(moment, form, location, degree):
    """Everything the command shows, as a dict of plain numbers (computed before printing)."""
    import numpy as np

    from adcs_cli.core import frames, geodesy, igrf
    from adcs_cli.core.julian import UtcJD
    from adcs_cli.core.timeutil import format_utc

    model = igrf.load_model()
    degree = igrf.check_degree(degree, model=model)
    jd = UtcJD.from_datetime(moment)
    year = float(igrf.decimal_year_from_jd(jd))
    interval = check_igrf_span(moment)

    if form == "ecef":
        r_ecef = location
        if np.linalg.norm(r_ecef) < geodesy.WGS84_B_KM + igrf.MIN_ALT_KM:
            raise geodesy.CoordinateError(
                f"--r-ecef-km: |r| = {np.linalg.norm(r_ecef):.3f} km is inside the Earth, more "
                f"than {-igrf.MIN_ALT_KM:g} km below the surface (is the position in km?)"
            )
        point = geodesy.geodetic_from_ecef(r_ecef)
        lat, lon, alt = float(point.lat_deg), float(point.lon_deg), float(point.alt_km)
    else:
        lat, lon, alt = location
        geodesy.check_geodetic(lat_deg=lat, lon_deg=lon, alt_km=alt, min_alt_km=igrf.MIN_ALT_KM)
        r_ecef = geodesy.ecef_from_geodetic(lat_deg=lat, lon_deg=lon, alt_km=alt)

    def ned(n):
        return igrf.field_ned(lat_deg=lat, lon_deg=lon, alt_km=alt, decimal_year=year, degree=n)

    b_ned = ned(degree)
    b_ecef = igrf.field_ecef(r_ecef, decimal_year=year, degree=degree)
    sph = geodesy.spherical_from_ecef(r_ecef)
    rtp = igrf.field_geocentric(
        r_km=sph.r_km, colat_rad=sph.colat_rad, lon_rad=np.radians(lon), decimal_year=year,
        degree=degree,
    )  # fmt: skip
    elements = igrf.field_elements(b_ned)
    full, dipole_field = ned(model.degree_max), ned(1)
    d = igrf.dipole(year, model=model)
    g_before, h_before = igrf.coefficients_at(float(interval.epoch_before_yr), model=model)
    g_after, h_after = igrf.coefficients_at(float(interval.epoch_after_yr), model=model)
    g_now, h_now = igrf.coefficients_at(year, model=model)
    k10, k11 = model.index(1, 0), model.index(1, 1)

    def triple(g, h):
        return [float(g[k10]), float(g[k11]), float(h[k11])]

    geocentric_lat = 90.0 - float(np.degrees(sph.colat_rad))
    return {
        "model": model.name,
        "degree": degree,
        "degree_max": model.degree_max,
        "time_utc": format_utc(moment),
        "jd": float(jd.jd),
        "jd_day": float(jd.day),
        "jd_fraction": float(jd.fraction),
        "decimal_year": year,
        "lat_deg": lat,
        "lon_deg": lon,
        "alt_km": alt,
        "r_ecef_km": r_ecef,
        "b_ned_nT": b_ned,
        "b_ecef_nT": b_ecef,
        # The same field in the inertial frame at this time (GMST 1982, UT1 = UTC).
        "b_j2000_nT": frames.apply(frames.A_j2000_from_ecef(jd), b_ecef),
        "b_rtp_nT": [float(rtp.b_r_nT), float(rtp.b_theta_nT), float(rtp.b_phi_nT)],
        "total_nT": float(elements.total_nT),
        "horizontal_nT": float(elements.horizontal_nT),
        "declination_deg": float(elements.declination_deg),
        "inclination_deg": float(elements.inclination_deg),
        "geocentric": {
            "r_km": float(sph.r_km),
            "lat_deg": geocentric_lat,
            "delta_deg": lat - geocentric_lat,
        },
        "interpolation": {
            "epoch_before": float(interval.epoch_before_yr),
            "epoch_after": float(interval.epoch_after_yr),
            "weight": float(interval.weight),
            "g10_g11_h11_before_nT": triple(g_before, h_before),
            "g10_g11_h11_after_nT": triple(g_after, h_after),
            "g10_g11_h11_nT": triple(g_now, h_now),
            "predicted": bool(interval.epoch_after_yr > model.epochs_yr[-2]),
        },
        "dipole": {
            "b0_nT": float(d.b0_nT),
            "tilt_deg": float(d.tilt_deg),
            "moment_A_m2": float(d.moment_A_m2),
            "north_pole_lat_deg": float(d.north_pole_lat_deg),
            "north_pole_geodetic_lat_deg": float(d.north_pole_geodetic_lat_deg),
            "north_pole_lon_deg": float(d.north_pole_lon_deg),
        },
        "dipole_vs_full": _difference(dipole_field, full),
        "truncated_vs_full": _difference(b_ned, full),
    }


def _difference(b, reference):
    """Angle (deg) and magnitude difference (nT) of a field vector against a reference."""
    import numpy as np

    from adcs_cli.core.vectors import angle_deg

    return {
        "angle_deg": float(angle_deg(b, reference)),
        "magnitude_diff_nT": float(np.linalg.norm(b) - np.linalg.norm(reference)),
        "vector_diff_nT": float(np.linalg.norm(np.asarray(b) - reference)),
    }


@guarded
def igrf_command(
    time: str = typer.Option(..., "--time", help="ISO 8601 UTC time, e.g. 2018-03-13T15:21."),
    lat: str | None = typer.Option(
        None, "--lat", metavar="DEG", help="Geodetic (WGS84) latitude, deg."
    ),
    lon: str | None = typer.Option(None, "--lon", metavar="DEG", help="East longitude, deg."),
    alt_km: str | None = typer.Option(
        None, "--alt-km", metavar="KM", help="Height above the WGS84 ellipsoid, km (>= -1)."
    ),
    r_ecef_km: str | None = typer.Option(
        None, "--r-ecef-km", metavar="X,Y,Z", help="Earth-fixed position in km, instead of lat/lon."
    ),
    degree: str | None = typer.Option(
        None, "--degree", metavar="N", help="Truncate the model at degree N (1..13; 1 = dipole)."
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """The geomagnetic field from the IGRF-14 coefficients (spherical-harmonic synthesis).

    The teaching text shows the potential and Schmidt functions, the coefficients interpolated
    between the 5-year models, the geodetic -> geocentric rotation, B in NED and ECEF, the
    declination and inclination, and how far the dipole alone is from the full field.

    Examples: adcs igrf --time 2018-03-13T15:21 --lat 59.4 --lon 24.7 --alt-km 500 ;
    adcs igrf --time 2024-01-01 --r-ecef-km 6778,0,0 --degree 1 --json
    """
    moment = common.parse_time(time)
    form, location = _location(lat, lon, alt_km, r_ecef_km)
    if degree is not None:
        degree = common.parse_int(degree, option="degree")
    record = _compute(moment, form, location, degree)
    if json_output:
        common.print_json(record)
        return
    _teach(record, form)


def _vec(v, fmt="{:+,.1f}"):
    return "(" + ", ".join(fmt.format(float(x)) for x in v) + ")"


def _teach(rec, form):
    """The teaching text, top to bottom in the order of the computation."""
    from adcs_cli.cli.teaching import prose, show

    ip, geo, dip = rec["interpolation"], rec["geocentric"], rec["dipole"]
    dvf, tvf = rec["dipole_vs_full"], rec["truncated_vs_full"]
    before, after, now = (
        ip["g10_g11_h11_before_nT"],
        ip["g10_g11_h11_after_nT"],
        ip["g10_g11_h11_nT"],
    )
    where = (
        f"r_ecef = {_vec(rec['r_ecef_km'], '{:.3f}')} km -> geodetic (Bowring 1976)"
        if form == "ecef"
        else "geodetic (WGS84) input"
    )
    label = 12  # the width of the left column of labels
    lines = [
        prose(
            f"[bold]{rec['model']} magnetic field at {rec['time_utc']} UTC[/bold] "
            "(Alken et al. 2021, Earth Planets Space 73:49, eq. 1)"
        ),
        "",
        "potential   V = a sum_n (a/r)^(n+1) sum_m (g_n^m(t) cos(m phi)",
        "                  + h_n^m(t) sin(m phi)) P_n^m(cos theta),   B = -grad V",
        prose(
            "a = 6371.2 km (IGRF reference radius), P_n^m Schmidt semi-normalised Legendre "
            "functions by recursion (Langel 1987; P/sin(theta) recursed too, so the poles are "
            "safe)",
            indent=label,
        ),
        "",
        prose(
            f"time        {rec['time_utc']} UTC = JD {rec['jd']:.6f} = "
            f"{rec['decimal_year']:.6f} (decimal year: year + elapsed fraction of that year)",
            hang=label,
        ),
        prose(
            f"place       lat {rec['lat_deg']:.6f} deg, lon {rec['lon_deg']:.6f} deg, "
            f"h {rec['alt_km']:.3f} km ({where})",
            hang=label,
        ),
        f"degree      N = {rec['degree']}"
        + (
            " (the full model)"
            if rec["degree"] == rec["degree_max"]
            else f" (truncated; the full model is {rec['degree_max']})"
        ),
        "",
        f"[bold]coefficients[/bold]  g(t) = (1 - w) g({ip['epoch_before']:.0f}) + "
        f"w g({ip['epoch_after']:.0f}),  w = {ip['weight']:.6f}",
        f"            g10, g11, h11 at {ip['epoch_before']:.0f}: {_vec(before, '{:.2f}')} nT",
        prose(
            f"g10, g11, h11 at {ip['epoch_after']:.0f}: {_vec(after, '{:.2f}')} nT"
            + (
                f" ({ip['epoch_before']:.0f} + "
                f"{ip['epoch_after'] - ip['epoch_before']:.0f} years of predicted secular "
                "variation)"
                if ip["predicted"]
                else ""
            ),
            indent=label,
            hang=label + 2,
        ),
        f"            interpolated:       {_vec(now, '{:.2f}')} nT",
        "",
        prose(
            f"[bold]geodetic -> geocentric[/bold]  r = {geo['r_km']:.3f} km, geocentric "
            f"latitude {geo['lat_deg']:.6f} deg; delta = geodetic - geocentric = "
            f"{geo['delta_deg']:.6f} deg",
            hang=label,
        ),
        prose(
            "the field is synthesised in (r, theta, phi) and then rotated by delta about the "
            "east axis into north-east-down of the ellipsoid",
            indent=label,
        ),
        prose(
            f"B_r, B_theta, B_phi = {_vec(rec['b_rtp_nT'])} nT (up, south, east)",
            indent=label,
            hang=label + 2,
        ),
        "            north = -B_theta cos(delta) - B_r sin(delta)",
        "            east  = B_phi",
        "            down  = B_theta sin(delta) - B_r cos(delta)",
        "",
        f"[bold]result[/bold]      b_ned  = {_vec(rec['b_ned_nT'])} nT (north, east, down)",
        f"            b_ecef = {_vec(rec['b_ecef_nT'])} nT",
        prose(
            f"b_j2000 = {_vec(rec['b_j2000_nT'])} nT (ecef turned by GMST, etc.)",
            indent=label,
            hang=label + 2,
        ),
        f"            F = {rec['total_nT']:,.1f} nT,  H = {rec['horizontal_nT']:,.1f} nT",
        prose(
            f"declination D = atan2(east, north) = {rec['declination_deg']:+.3f} deg "
            f"(compass needle {'east' if rec['declination_deg'] >= 0 else 'west'} of true "
            "north)",
            indent=label,
            hang=label + 2,
        ),
        prose(
            f"inclination I = atan2(down, H) = {rec['inclination_deg']:+.3f} deg "
            "(positive: field points into the Earth)",
            indent=label,
            hang=label + 2,
        ),
        "",
        prose(
            f"[bold]dipole alone[/bold] (degree 1) against the full model at this point: "
            f"{dvf['angle_deg']:.2f} deg apart, |B| differs by "
            f"{dvf['magnitude_diff_nT']:+,.0f} nT (|dB| = {dvf['vector_diff_nT']:,.0f} nT)",
            hang=label,
        ),
    ]
    if rec["degree"] < rec["degree_max"]:
        lines.append(
            prose(
                f"degree {rec['degree']} against the full model: "
                f"{tvf['angle_deg']:.3f} deg, |B| {tvf['magnitude_diff_nT']:+,.1f} nT",
                indent=label,
                hang=label + 2,
            )
        )
    pole_lon = dip["north_pole_lon_deg"]
    lines += [
        prose(
            "dipole for the date: B0 = sqrt(g10^2 + g11^2 + h11^2) = "
            f"{dip['b0_nT']:,.1f} nT, tilt = acos(-g10/B0) = {dip['tilt_deg']:.3f} deg",
            indent=label,
            hang=label + 2,
        ),
        prose(
            f"moment = 4 pi a^3 B0 / mu0 = {dip['moment_A_m2']:.4e} A m^2; north geomagnetic "
            f"pole at {dip['north_pole_lat_deg']:.2f} N geocentric "
            f"({dip['north_pole_geodetic_lat_deg']:.2f} N geodetic), "
            f"{abs(pole_lon):.2f} {'E' if pole_lon >= 0 else 'W'}",
            indent=label,
            hang=label + 2,
        ),
        "",
        prose(
            "Meaning: this is the main (core) field only. At LEO the crust adds up to tens of "
            "nT and the magnetosphere and ionosphere tens to hundreds (thousands in storms), so "
            "a magnetometer and the IGRF disagree by a few tenths of a degree in direction."
        ),
        prose(
            "Pitfall: this vector is in NED/ECEF; an attitude solution needs it in j2000, so "
            "rotate it with the Earth's rotation at the same time."
        ),
    ]
    show(lines)
