"""``adcs eclipse``: is the satellite in the Earth's shadow (thesis eqs. 18-20, or conical)?

Three forms: from a TLE at one time (``--time``), the eclipse intervals of a TLE between two
times (``--from``/``--to``), or from two vectors (``--r-eci-km`` and ``--sun-eci-km``).
Only typer and the standard library at the top; numpy, sgp4 and the core inside the command.
"""

import typer

from adcs_cli.cli import common
from adcs_cli.cli.common import JSON_HELP, guarded
from adcs_cli.core.errors import AdcsInputError

MODEL_CHOICES = ("cylindrical", "conical")
# The longest --from/--to window: 30 days at a 30 s grid is 86,400 samples (well under a second),
# and a TLE is stale after 14 days anyway.
MAX_SPAN_DAYS = 30.0
AU_KM = 149597870.7  # IAU 2012 Resolution B2
# The Earth-Sun distance stays within 0.983-1.017 AU; outside 0.95-1.05 AU --sun-eci-km is not
# the Sun's position in km (a unit vector, or metres), which the conical model needs.
SUN_DISTANCE_RANGE_AU = (0.95, 1.05)
# The search grid's floor: 1/100 of the period is 49 s at the fastest mean motion the TLE
# parser accepts (17.5 rev/day), so only a satellite that is not one gets near this.
MIN_GRID_STEP_S = 10.0


class EclipseOptionError(AdcsInputError):
    """Options of ``adcs eclipse`` that are missing, clash, or make no sense together."""


def register(app):
    """Add ``adcs eclipse`` to the main app."""
    app.command("eclipse")(eclipse_command)


def parse_model(text):
    """``--model``: cylindrical or conical (case-insensitive)."""
    model = str(text).strip().lower()
    if model not in MODEL_CHOICES:
        raise EclipseOptionError(
            f"--model: {text!r} is not a model; expected one of {', '.join(MODEL_CHOICES)}"
        )
    return model


def _check_combination(*, tle, sat, time, start, stop, r_eci_km, sun_eci_km):
    """Which of the three forms was asked for: 'vectors', 'time' or 'intervals'."""
    vectors = r_eci_km is not None or sun_eci_km is not None
    from_tle = tle is not None or sat is not None
    if vectors:
        if r_eci_km is None or sun_eci_km is None:
            missing = "--sun-eci-km" if r_eci_km is not None else "--r-eci-km"
            raise EclipseOptionError(f"{missing} is missing: give both --r-eci-km and --sun-eci-km")
        clash = [
            name
            for name, value in (
                ("--tle", tle),
                ("--sat", sat),
                ("--time", time),
                ("--from", start),
                ("--to", stop),
            )
            if value is not None
        ]
        if clash:
            raise EclipseOptionError(
                f"{', '.join(clash)} cannot be used with --r-eci-km/--sun-eci-km "
                "(the vectors already fix the geometry)"
            )
        return "vectors"
    if time is not None and (start is not None or stop is not None):
        raise EclipseOptionError("--time cannot be used with --from/--to: give one or the other")
    if time is not None:
        return "time"
    if start is not None or stop is not None:
        if start is None or stop is None:
            missing = "--to" if start is not None else "--from"
            raise EclipseOptionError(f"{missing} is missing: give both --from and --to")
        return "intervals"
    hint = " (with --tle/--sat)" if from_tle else ""
    raise EclipseOptionError(
        f"nothing to compute: give --time TIME{hint}, or --from TIME --to TIME, "
        "or --r-eci-km X,Y,Z --sun-eci-km X,Y,Z"
    )


@guarded
def eclipse_command(
    tle: str | None = typer.Option(
        None,
        "--tle",
        metavar="FILE",
        help="TLE file ('-' reads stdin); default: the bundled sample.",
    ),
    sat: str | None = typer.Option(
        None, "--sat", metavar="NAME_OR_NUMBER", help="Which set of the file (default: first)."
    ),
    time: str | None = typer.Option(None, "--time", help="One ISO 8601 UTC time, or 'now'."),
    start: str | None = typer.Option(
        None, "--from", help="Start of the interval search (ISO 8601 UTC)."
    ),
    stop: str | None = typer.Option(
        None, "--to", help=f"End of the search, at most {MAX_SPAN_DAYS:g} days after --from."
    ),
    r_eci_km: str | None = typer.Option(
        None, "--r-eci-km", metavar="X,Y,Z", help="Satellite position, km (inertial)."
    ),
    sun_eci_km: str | None = typer.Option(
        None,
        "--sun-eci-km",
        metavar="X,Y,Z",
        help="Earth-to-Sun vector, km, same frame (the conical model needs its length).",
    ),
    model: str = typer.Option(
        "cylindrical",
        "--model",
        metavar="cylindrical|conical",
        help="cylindrical: thesis eqs. 18-20; conical: umbra, penumbra, illumination.",
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """Earth shadow: the thesis' cylinder (eqs. 18-20) or the conical umbra and penumbra.

    With --time: the state from the TLE (SGP4 -> j2000) and the almanac Sun at that time.
    With --from/--to: every eclipse between the two times, entry and exit located by bisection
    to 1 ms. With --r-eci-km/--sun-eci-km: the test on two given vectors.

    Examples: adcs eclipse --time 2008-09-20T13:00 --model conical ; adcs eclipse --from
    2008-09-20T12:00 --to 2008-09-21T00:00 --json
    """
    model = parse_model(model)
    form = _check_combination(
        tle=tle,
        sat=sat,
        time=time,
        start=start,
        stop=stop,
        r_eci_km=r_eci_km,
        sun_eci_km=sun_eci_km,
    )
    if form == "vectors":
        record = _from_vectors(r_eci_km, sun_eci_km, model=model)
    elif form == "time":
        record = _at_time(tle, sat, time, model=model)
    else:
        record = _intervals(tle, sat, start, stop, model=model)
    if json_output:
        common.print_json(record)
        return
    if form == "intervals":
        _teach_intervals(record)
    else:
        _teach_state(record)


# ---------------------------------------------------------------------------------------------
# The three forms: each returns the JSON record (the teaching text is drawn from it)


def _shadow_record(r_km, sun_km, *, model):
    """The contract keys for one geometry, plus the intermediate values the text shows."""
    from adcs_cli.core import eclipse
    from adcs_cli.core.vectors import norm, unit

    cylinder = eclipse.cylindrical(r_km, sun_km)
    listing = eclipse.cylindrical_thesis_listing(r_km, sun_km)
    record = {
        "model": model,
        "in_eclipse": bool(cylinder.in_eclipse),
        "theta_deg": float(cylinder.theta_deg),
        "d_km": float(cylinder.d_km),
        "frame": "j2000",
        "r_eci_km": r_km,
        "sun_eci_unit": unit(sun_km),
        "sun_distance_km": float(norm(sun_km)),
        "earth_radius_km": eclipse.EARTH_RADIUS_KM,
        "thesis_listing": {
            "theta_rad": float(listing.theta_rad),
            "d_km": float(listing.d_km),
            "in_eclipse": bool(listing.in_eclipse),
        },
    }
    if model == "conical":
        cone = eclipse.conical(r_km, sun_km)
        record.update(
            in_eclipse=bool(cone.in_eclipse),
            shadow=str(cone.shadow),
            illumination=float(cone.illumination),
            sun_radius_deg=float(cone.sun_radius_deg),
            earth_radius_deg=float(cone.earth_radius_deg),
            separation_deg=float(cone.separation_deg),
            cylindrical_in_eclipse=bool(cylinder.in_eclipse),
        )
    return record


def _from_vectors(r_text, sun_text, *, model):
    from adcs_cli.core import eclipse
    from adcs_cli.core.errors import VectorError
    from adcs_cli.core.vectors import norm, unit

    r_km = common.parse_position_km(r_text, option="r-eci-km")
    sun_km = common.parse_vector(sun_text, option="sun-eci-km")
    r_norm = float(norm(r_km))
    if r_norm <= eclipse.EARTH_RADIUS_KM:
        raise VectorError(
            f"--r-eci-km: |r| = {r_norm:.3f} km is inside the Earth (R_E = "
            f"{eclipse.EARTH_RADIUS_KM} km); give the geocentric position in km"
        )
    low, high = SUN_DISTANCE_RANGE_AU
    sun_au = float(norm(sun_km)) / AU_KM
    if model == "conical" and not low <= sun_au <= high:
        raise VectorError(
            f"--sun-eci-km: |s| = {float(norm(sun_km)):.6g} km is not the Earth-Sun distance "
            f"(about {AU_KM:.4g} km); the conical model needs the Sun's position in km, e.g. "
            "unit x distance_km of 'adcs sun --json'"
        )
    # The cylinder uses the Sun's direction only: scaled to 1 AU, any length the user gives
    # (1 for a unit vector, 1e308 km) gives the same test without overflow on the way.
    geometry_sun_km = sun_km if model == "conical" else unit(sun_km) * AU_KM
    record = _shadow_record(r_km, geometry_sun_km, model=model)
    record["sun_distance_km"] = float(norm(sun_km))
    record["frame"] = None  # the frame the user's two vectors share: unknown, and irrelevant
    return record


def _load(tle, sat, moment, option):
    """The element set and its propagator, for a time after the satellite's launch."""
    from adcs_cli.cli.tle import check_after_launch, load_one
    from adcs_cli.core.propagate import Propagator

    element_set = load_one(tle, sat)
    check_after_launch(element_set, moment, option=option)
    propagator = Propagator(element_set.line1, element_set.line2, name=element_set.name)
    return element_set, propagator


def _at_time(tle, sat, time, *, model):
    from adcs_cli.cli.tle import check_propagated
    from adcs_cli.core import eclipse, julian
    from adcs_cli.core.sun import sun_position
    from adcs_cli.core.timeutil import format_utc

    moment = common.parse_time(time, option="time")
    element_set, propagator = _load(tle, sat, moment, "time")
    jd = julian.UtcJD.from_datetime(moment)
    state = propagator.state(jd, frame="j2000")
    check_propagated(element_set, state.r_km, state.minutes_since_epoch)
    sun_km = sun_position(jd, frame="j2000").position_km
    record = _shadow_record(state.r_km, sun_km, model=model)
    if model == "conical":
        crossing = eclipse.penumbra_crossing(state.r_km, state.v_km_s, sun_km)
        duration_s = float(crossing.duration_s)
        record.update(
            penumbra_crossing_s=None if duration_s != duration_s else duration_s,  # NaN: none
            beta_deg=float(crossing.beta_deg),
        )
    record.update(
        time_utc=format_utc(moment),
        jd=float(jd.jd),
        jd_day=float(jd.day),
        jd_fraction=float(jd.fraction),
        satellite=element_set.name,
        satnum=element_set.satnum,
    )
    return record


def _iso(jd):
    """ISO 8601 UTC of a two-part date, rounded to the millisecond (the edges are found to 1 ms)."""
    import datetime as _dt

    moment = jd.to_datetime()
    moment += _dt.timedelta(microseconds=round(moment.microsecond, -3) - moment.microsecond)
    return moment.isoformat(timespec="milliseconds")  # (isoformat alone would truncate)


def _interval_records(intervals):
    return [
        {
            "start": _iso(i.start_jd_utc),
            "end": _iso(i.end_jd_utc),
            "duration_s": round(i.duration_s, 3),
            "starts_before": i.starts_before,
            "ends_after": i.ends_after,
        }
        for i in intervals
    ]


def _intervals(tle, sat, start, stop, *, model):
    from adcs_cli.core import eclipse, julian
    from adcs_cli.core.timeutil import format_utc

    moment_start = common.parse_time(start, option="from")
    moment_stop = common.parse_time(stop, option="to")
    if moment_stop <= moment_start:
        raise EclipseOptionError(
            f"--from {format_utc(moment_start)} is not before --to {format_utc(moment_stop)}"
        )
    span_days = (moment_stop - moment_start).total_seconds() / 86400.0
    if span_days > MAX_SPAN_DAYS:
        raise EclipseOptionError(
            f"--from/--to span {span_days:.2f} days, more than the limit of {MAX_SPAN_DAYS:g} "
            "days (a TLE is stale after about 14 days); split the search"
        )
    element_set, propagator = _load(tle, sat, moment_start, "from")
    jd_start = julian.UtcJD.from_datetime(moment_start)
    jd_stop = julian.UtcJD.from_datetime(moment_stop)
    _check_window(element_set, propagator, jd_start, jd_stop)
    found = eclipse.eclipse_intervals(propagator, jd_start=jd_start, jd_stop=jd_stop, model=model)
    record = {
        "model": model,
        "intervals": _interval_records(found),
        "from": format_utc(moment_start),
        "to": format_utc(moment_stop),
        "satellite": element_set.name,
        "satnum": element_set.satnum,
        "count": len(found),
        "total_eclipse_s": round(sum(i.duration_s for i in found), 3),
        "grid_step_s": eclipse.grid_step_s(propagator.period_min),
        "tolerance_s": eclipse.TOLERANCE_S,
        "period_min": propagator.period_min,
    }
    if model == "conical":
        # The same window again: the stale-TLE warning was given by the first search.
        umbra = eclipse.eclipse_intervals(
            propagator,
            jd_start=jd_start,
            jd_stop=jd_stop,
            model=model,
            umbra=True,
            warn_stale=False,
        )
        record["umbra_intervals"] = _interval_records(umbra)
        record["penumbra_entry_s"] = _entry_crossings_s(found, umbra)
    return record


def _check_window(element_set, propagator, jd_start, jd_stop):
    """The search grid has a floor under its step, and the window's ends are real positions."""
    from adcs_cli.cli.tle import check_propagated
    from adcs_cli.core import eclipse, julian

    step_s = eclipse.grid_step_s(propagator.period_min)
    if step_s < MIN_GRID_STEP_S:
        raise EclipseOptionError(
            f"{element_set.label}: a period of {propagator.period_min:.3f} min would need a "
            f"search step of {step_s:.3g} s, below the floor of {MIN_GRID_STEP_S:g} s"
        )
    ends = propagator.teme(
        julian.UtcJD.concatenate([jd_start.atleast_1d(), jd_stop.atleast_1d()]), warn_stale=False
    )
    check_propagated(element_set, ends.r_km, ends.minutes_since_epoch)


def _entry_crossings_s(shadows, umbras):
    """Seconds from each penumbra entry to the umbra entry inside it (entries in the window)."""
    crossings = []
    for umbra in umbras:
        outer = next(
            i
            for i in shadows
            if i.start_jd_utc.seconds_since(umbra.start_jd_utc) <= 0.0
            and umbra.start_jd_utc.seconds_since(i.end_jd_utc) <= 0.0
        )
        if not (umbra.starts_before or outer.starts_before):
            entry_s = umbra.start_jd_utc.seconds_since(outer.start_jd_utc)
            crossings.append(round(float(entry_s), 3))
    return crossings


# ---------------------------------------------------------------------------------------------
# Teaching text


def _vec(v, digits=3):
    return "(" + ", ".join(f"{x:+,.{digits}f}" for x in v) + ")"


def _teach_state(record):
    import math

    from adcs_cli.cli.teaching import prose, show, unbroken

    r_norm = math.sqrt(sum(x * x for x in record["r_eci_km"]))
    where = ""
    if "time_utc" in record:
        name = common.user_text(record["satellite"] or f"satellite {record['satnum']}")
        where = f" for {name} at {record['time_utc']} UTC"
    listing = record["thesis_listing"]
    verdict = (
        "IN ECLIPSE" if record.get("cylindrical_in_eclipse", record["in_eclipse"]) else "sunlit"
    )
    lines = [
        prose(f"[bold]Earth shadow{where}[/bold]"),
        prose(
            f"r = {_vec(record['r_eci_km'])} km, |r| = {r_norm:,.3f} km "
            f"({record['frame'] or 'eci'})"
        ),
        prose(
            f"s = {_vec(record['sun_eci_unit'], 6)} (Earth to Sun, "
            f"{record['sun_distance_km']:,.0f} km)"
        ),
        "",
        prose(
            "[bold]Cylindrical model, thesis eqs. (18)-(20)[/bold] (the Sun infinitely far away):"
        ),
        f"  theta = angle(r, -R_Es) = {record['theta_deg']:.4f} deg   "
        "(-R_Es: Sun to Earth, eq. 20)",
        f"  d = |r| sin(theta) = {record['d_km']:,.3f} km   (distance from the shadow axis)",
        f"  test: theta < 90 deg and d < R_E = {record['earth_radius_km']} km  ->  {verdict}",
        prose(
            "  Errata of the listing: it compares acos() in radians with 90 and d in km with "
            "R_E in metres, so both tests always pass and every position is 'in eclipse' "
            f"(here theta = {listing['theta_rad']:.4f} rad from +Seci, "
            f"in_eclipse = {listing['in_eclipse']}); it also takes +Seci where eq. (20) has "
            "-R_Es."
        ),
    ]
    if record["model"] == "conical":
        lines += [
            "",
            prose(
                "[bold]Conical model[/bold] (Montenbruck & Gill 2000, sec. 3.4.2), seen from "
                "the satellite:"
            ),
            f"  a = asin(R_sun / |s - r|) = {record['sun_radius_deg']:.5f} deg  "
            "(apparent radius of the Sun)",
            f"  b = asin(R_E / |r|) = {record['earth_radius_deg']:.4f} deg  "
            "(apparent radius of the Earth)",
            f"  c = angle(-r, s - r) = {record['separation_deg']:.4f} deg  "
            "(separation of the centres)",
            prose(
                "  sunlit if c >= a + b; umbra if c <= b - a; otherwise penumbra with "
                f"illumination {unbroken('1 - A / (pi a^2)')}, A the overlap area of the two "
                "discs"
            ),
            f"  c - b = {record['separation_deg'] - record['earth_radius_deg']:+.5f} deg -> "
            f"[bold]{record['shadow']}[/bold], illumination {record['illumination']:.4f}",
            prose(
                "  The cylinder's edge is the middle of the penumbra (the Sun's centre on the "
                "Earth's limb)."
            ),
            *_crossing_lines(record),
        ]
    show(lines)


def _crossing_lines(record):
    """How long the penumbra lasts: computed for a TLE's orbit, else the range at the ISS."""
    from adcs_cli.cli.teaching import prose

    if "beta_deg" not in record:
        return [
            prose(
                "  Crossing the penumbra takes 2a/omega = 8 s at the ISS with the Sun in the "
                "orbit plane, 12-13 s at a beta angle of 45 deg (give --time with a TLE to "
                "compute it for an orbit)."
            )
        ]
    head = "  Penumbra crossing on this orbit: 2a sin b / (omega sqrt(cos^2 beta - cos^2 b))"
    if record["penumbra_crossing_s"] is None:
        return [
            head,
            prose(
                f"  with beta = {record['beta_deg']:.1f} deg: none, this orbit does not enter "
                "the shadow.",
                hang=4,
            ),
        ]
    return [
        head,
        prose(
            f"  = {record['penumbra_crossing_s']:.1f} s (beta = {record['beta_deg']:.1f} deg, "
            "the Sun's angle above the orbit plane).",
            hang=4,
        ),
    ]


def _teach_intervals(record):
    from adcs_cli.cli.teaching import prose, show

    name = common.user_text(record["satellite"] or f"satellite {record['satnum']}")
    lines = [
        prose(f"[bold]Eclipses of {name}, {record['model']} model[/bold]"),
        f"from {record['from']} to {record['to']} UTC",
        prose(
            "SGP4 -> j2000 positions and the almanac Sun (eqs. 8-11), sampled every "
            f"{record['grid_step_s']:.1f} s (the smaller of 30 s and 1/100 of the "
            f"{record['period_min']:.2f} min period); each change of state is bisected to "
            f"{record['tolerance_s'] * 1e3:g} ms."
        ),
        "",
    ]
    if record["model"] == "conical":
        lines.append("In shadow = any part of the Sun hidden (penumbra or umbra).")
    if not record["intervals"]:
        lines.append("No eclipse in this window.")
    for k, interval in enumerate(record["intervals"], start=1):
        cut = " (cut by the window)" if interval["starts_before"] or interval["ends_after"] else ""
        lines.append(
            f"  {k:2d}. {interval['start']} -> {interval['end']}  "
            f"{interval['duration_s'] / 60:7.3f} min{cut}"
        )
    lines += [
        "",
        f"{record['count']} intervals, {record['total_eclipse_s'] / 60:.2f} min in shadow.",
    ]
    if record["model"] == "conical" and record["umbra_intervals"]:
        first = record["umbra_intervals"][0]
        lines.append(
            prose(
                f"Umbra: {len(record['umbra_intervals'])} intervals, the first "
                f"{first['start']} -> {first['end']}; the difference is the penumbra."
            )
        )
        entry_s = record["penumbra_entry_s"]
        if entry_s:
            lines.append(
                prose(
                    f"Crossing the penumbra on entry took {min(entry_s):.2f} to "
                    f"{max(entry_s):.2f} s."
                )
            )
    lines.append(
        prose(
            "Neglected: the Earth's flattening (entry up to about 8 s later and exit earlier at "
            "LEO, more at high beta) and the atmosphere, which dims the Sun seconds before the "
            "geometric entry. An eclipse shorter than one grid step (only when the orbit grazes "
            "the shadow) can be missed."
        )
    )
    show(lines)
