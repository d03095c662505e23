"""``adcs rotate``: one vector's components from one frame to another (teme, mod, j2000, ecef, ned).

Only typer at the top: numpy and the core are imported inside the command (start-up time).
The rotation and its steps come from :mod:`adcs_cli.core.frame_chain`.
"""

import typer

from adcs_cli.cli import common
from adcs_cli.cli.common import JSON_HELP, guarded

FRAME_CHOICES = ("teme", "mod", "j2000", "ecef", "ned")
FRAME_HELP = "teme | mod | j2000 | ecef | ned (ned needs --lat and --lon)."
# Components beyond this are refused: a vector of any unit fits, and no sum of three can overflow.
MAX_COMPONENT = 1e15
ONE_ARCSEC_DEG = 1.0 / 3600.0


def register(app):
    """Add ``adcs rotate`` to the main app."""
    app.command("rotate")(rotate_command)


def _complete_frame(incomplete: str):
    """Shell completion of --from / --to (with --install-completion)."""
    return [name for name in FRAME_CHOICES if name.startswith(incomplete.lower())]


def parse_rotate_frame(text, *, option):
    """``--from`` / ``--to``: one of :data:`FRAME_CHOICES`, case-insensitive."""
    from adcs_cli.core.errors import FrameError

    frame = str(text).strip().lower()
    if frame == "eci":
        raise FrameError(f"--{option}: 'eci' is ambiguous here; the thesis' ECI is j2000")
    if frame not in FRAME_CHOICES:
        raise FrameError(
            f"--{option}: {text!r} is not a frame; expected one of {', '.join(FRAME_CHOICES)}"
        )
    return frame


def parse_degrees(text, *, option, limit):
    """A finite angle in degrees with ``|angle| <= limit``, else an error naming the option."""
    import math

    from adcs_cli.core.geodesy import CoordinateError

    try:
        value = float(text)
    except ValueError:
        raise CoordinateError(f"--{option}: {text!r} is not a number of degrees") from None
    if not (math.isfinite(value) and abs(value) <= limit):
        raise CoordinateError(f"--{option}: {text!r} is outside -{limit:g}..{limit:g} deg")
    return value


def _parse_point(lat, lon, *, from_frame, to_frame):
    """(lat_deg, lon_deg) where ned is involved, else (None, None); refuses a useless point."""
    from adcs_cli.core.errors import AdcsInputError
    from adcs_cli.core.frame_chain import needs_point

    if not needs_point(from_frame, to_frame):
        if lat is not None or lon is not None:
            raise AdcsInputError(
                "--lat/--lon: only a rotation to or from ned uses a point; leave them out"
            )
        return None, None
    if lat is None or lon is None:
        raise AdcsInputError(
            "ned is the local north-east-down frame at a point: give --lat and --lon "
            "(geodetic, WGS84, deg)"
        )
    return (
        parse_degrees(lat, option="lat", limit=90.0),
        parse_degrees(lon, option="lon", limit=360.0),
    )


@guarded
def rotate_command(
    from_frame: str = typer.Option(
        ...,
        "--from",
        metavar="FRAME",
        help="Frame the vector is given in: " + FRAME_HELP,
        autocompletion=_complete_frame,
    ),
    to_frame: str = typer.Option(
        ...,
        "--to",
        metavar="FRAME",
        help="Frame to write it in: " + FRAME_HELP,
        autocompletion=_complete_frame,
    ),
    vector: str = typer.Option(
        ..., "--vector", metavar="X,Y,Z", help="The vector's components in --from (any unit)."
    ),
    time: str | None = typer.Option(
        None,
        "--time",
        help="ISO 8601 UTC time, e.g. 2018-03-13T15:21, or 'now' (not needed ecef <-> ned).",
    ),
    lat: str | None = typer.Option(
        None, "--lat", metavar="DEG", help="Geodetic (WGS84) latitude of the ned point, deg."
    ),
    lon: str | None = typer.Option(
        None, "--lon", metavar="DEG", help="East longitude of the ned point, deg."
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """Rotate a vector's components between teme, mod, j2000, ecef and ned (passive).

    The vector stays put; only the axes it is written in change: v_to = A_to_from v_from. The
    teaching text names each model of the chain between the two frames with its angles
    (equation of the equinoxes, IAU-1980 nutation, IAU-1976 precession, GMST, the local
    north-east-down axes at --lat/--lon) and prints the matrix.

    Examples:
    adcs rotate --from teme --to j2000 --time 2018-03-13T15:21 --vector 1,0,0
    adcs rotate --from ned --to ecef --lat 59.4 --lon 24.7 --vector 0,0,1 --json
    """
    from adcs_cli.core.errors import AdcsInputError
    from adcs_cli.core.frame_chain import needs_time

    from_frame = parse_rotate_frame(from_frame, option="from")
    to_frame = parse_rotate_frame(to_frame, option="to")
    v_from = common.parse_vector(vector, option="vector", nonzero=False)
    if max(abs(x) for x in v_from) > MAX_COMPONENT:
        raise AdcsInputError(f"--vector: components up to {MAX_COMPONENT:g} are accepted")
    lat_deg, lon_deg = _parse_point(lat, lon, from_frame=from_frame, to_frame=to_frame)
    if time is None and needs_time(from_frame, to_frame):
        raise AdcsInputError(
            f"--time: the rotation between {from_frame} and {to_frame} depends on the time "
            "(the Earth turns, the equator and equinox move); give one, e.g. --time 2018-03-13"
        )
    moment = common.parse_time(time, option="time") if time is not None else None
    record, steps = _compute(from_frame, to_frame, v_from, moment, lat_deg, lon_deg)
    if json_output:
        common.print_json(record)
        return
    _teach(record, steps)


def _angle_deg(A):
    """Principal angle of a rotation matrix, in degrees."""
    import numpy as np

    from adcs_cli.core.attitude import rotation_vector_from_A

    return float(np.degrees(np.linalg.norm(rotation_vector_from_A(A))))


def _compute(from_frame, to_frame, v_from, moment, lat_deg, lon_deg):
    """The JSON record (contract keys first) and the chain's steps for the teaching text."""
    from adcs_cli.core import frame_chain, frames, julian
    from adcs_cli.core.timeutil import format_utc

    jd = julian.UtcJD.from_datetime(moment) if moment is not None else None
    where = {"jd_utc": jd, "lat_deg": lat_deg, "lon_deg": lon_deg}
    A = frame_chain.A_between(to_frame=to_frame, from_frame=from_frame, **where)
    steps = frame_chain.links(from_frame=from_frame, to_frame=to_frame, **where)
    record = {
        "from_frame": from_frame,
        "to_frame": to_frame,
        "vector": frames.apply(A, v_from),
        "matrix": A,
        "vector_in": v_from,
        "time_utc": format_utc(moment) if moment is not None else None,
        "jd": None if jd is None else jd.jd,
        "lat_deg": lat_deg,
        "lon_deg": lon_deg,
        "angle_deg": _angle_deg(A),
        "chain": [
            {
                "from_frame": s.from_frame,
                "to_frame": s.to_frame,
                "model": s.model,
                "matrix_symbol": s.symbol,
                "angle_deg": _angle_deg(s.A),
                "angles_deg": _angles_deg(s, lat_deg, lon_deg),
            }
            for s in steps
        ],
    }
    return record, steps


def _degrees(angle_rad):
    import math

    return math.degrees(float(angle_rad))


def _angles_deg(step, lat_deg, lon_deg):
    """The step's angles in degrees (the point as given, not through radians and back)."""
    angles = {name: _degrees(value) for name, value in step.angles_rad.items()}
    if "lat" in angles:
        angles.update(lat=lat_deg, lon=lon_deg)
    return angles


# ---------------------------------------------------------------------------------------------
# Teaching text (80 columns)


def _size(angle_deg):
    """An angle in the unit that shows it: arcseconds up to a minute of arc, then degrees."""
    if angle_deg < 1.0 / 60.0:
        return f'{angle_deg * 3600.0:.4f}"'
    if angle_deg < 1.0:
        return f'{angle_deg:.6f} deg ({angle_deg * 3600.0:.2f}")'
    return f"{angle_deg:.6f} deg"


def _angle_line(step):
    """The model's angles at this time or point, in arcsec (small) or degrees."""
    deg = {name: _degrees(value) for name, value in step.angles_rad.items()}
    if step.model == "local north-east-down":
        return f"lat = {deg['lat']:+.6f} deg, lon = {deg['lon']:+.6f} deg (geodetic, WGS84)"
    if "GMST" in deg:
        return f"GMST = {deg['GMST'] % 360.0:.6f} deg"
    if "eps_mean" in deg:
        return (
            f'dpsi = {deg["dpsi"] * 3600:+.4f}", deps = {deg["deps"] * 3600:+.4f}", '
            f"eps_mean = {deg['eps_mean']:.6f} deg"
        )
    return ", ".join(f'{name} = {value * 3600:+.4f}"' for name, value in deg.items())


def _matrix_lines(name, A):
    rows = ["[" + " ".join(f"{x:+.10f}" for x in row) + "]" for row in A]
    pad = " " * (len(name) + 3)
    return [f"{name} = {rows[0]}", *(pad + row for row in rows[1:])]


def _vec(v):
    return "(" + ", ".join(f"{x:+.9g}" for x in v) + ")"


def _teach(rec, steps):
    import numpy as np

    from adcs_cli.cli.teaching import prose, show, unbroken
    from adcs_cli.core.frames import EARTH_ROTATION_RAD_S

    a, b = rec["from_frame"], rec["to_frame"]
    A = np.asarray(rec["matrix"])
    name = f"A_{b}_from_{a}"
    when = f" at {rec['time_utc']} UTC" if rec["time_utc"] else ""
    lines = [
        prose(f"Rotate a vector from {a} to {b}{when}"),
        "",
        prose(
            "The vector stays where it is; only the axes it is written in change. This is a "
            "passive rotation of the components (any unit: km, km/s, nT, a unit vector):"
        ),
        f"  v_{b} = {name} v_{a}",
    ]
    if rec["jd"] is not None:
        lines.append(prose(f"JD {rec['jd']:.6f} (UTC; UT1 = UTC and TT = UTC are assumed)"))
    lines.append("")
    if steps:
        lines.append("The chain of models between the two frames, in the order applied:")
    for k, step in enumerate(steps, start=1):
        lines += [
            prose(
                f"{k}. {step.from_frame} -> {step.to_frame}: {step.model}, matrix {step.symbol}",
                hang=3,
            ),
            prose(f"   {step.definition}", hang=5),
            prose(f"   {_angle_line(step)}", hang=5),
            f"   the axes turn by {_size(_angle_deg(step.A))}",
            prose(f"   source: {step.source}", hang=5),
        ]
    product = " ".join(s.symbol for s in reversed(steps))
    deviation = float(np.max(np.abs(A @ A.T - np.eye(3))))
    matrix = _matrix_lines(name, A)
    if not steps:
        lines += ["The two frames are the same: A is the identity.", *matrix]
    else:
        lines += [
            "",
            f"{name} = {product}",
            "(read right to left: step 1 acts first)",
            (" " * len(name) + " =" + matrix[0][len(name) + 2 :]),
            *matrix[1:],
            prose(f"A A^T = I to {deviation:.0e}, det A = {np.linalg.det(A):+.12f}: a rotation."),
            prose(f"The way back, {b} -> {a}, is its transpose A^T."),
        ]
    lines += [
        "",
        f"v_{a} = {_vec(rec['vector_in'])}",
        f"v_{b} = A v_{a} = {_vec(rec['vector'])}",
        prose(
            f"|v| = {np.linalg.norm(rec['vector_in']):.9g} in both: a rotation keeps lengths "
            "and angles."
        ),
    ]
    earth_fixed = {"ecef", "ned"} & {a, b}
    if steps:
        offset = float(np.linalg.norm(np.subtract(rec["vector"], rec["vector_in"])))
        lines += [
            "",
            prose(f"In all the axes turn by {_size(rec['angle_deg'])}."),
            prose(f"Taking one for the other is off by |v_{b} - v_{a}| = {offset:.6g} (its unit)."),
        ]
        if not earth_fixed:
            lines.append(
                prose(
                    "For a position 7000 km from the Earth's centre that is up to "
                    f"{np.radians(rec['angle_deg']) * 7000.0:.3f} km."
                )
            )
    if earth_fixed and rec["jd"] is not None and not {a, b} <= {"ecef", "ned"}:
        lines.append(
            prose(
                "Only the components rotate. A velocity into or out of ecef also changes by the "
                f"Earth's turning, {unbroken('v_ecef = A v_teme - omega x r_ecef')} "
                f"(omega = {EARTH_ROTATION_RAD_S:.4e} rad/s), which "
                f"{unbroken('adcs tle propagate --frame ecef')} applies. UT1 = UTC puts GMST off "
                "by up to 13.5\" (0.9 s of the Earth's rotation)."
            )
        )
    if "ned" in (a, b):
        lines.append(
            prose(
                "ned depends on the geodetic latitude and the longitude only (down is the "
                f"ellipsoid's inward normal), not on the height; {unbroken('north x east = down')}."
            )
        )
    if steps:
        lines.append(
            prose(
                f"Pitfall: A^T goes the other way ({b} -> {a}); applying it instead of A misses "
                "by twice the angle."
            )
        )
    show(lines, markup=False)
