"""``adcs albedo``: what the sunlit Earth adds to the six sun sensors, and how far it tilts s.

Two forms: the nadir geometry (``--alt-km`` and ``--sun-zenith-deg``, the Sun's zenith angle at
the sub-satellite point) or a full geometry (``--r-eci-km``, ``--sun-eci-km`` and an attitude).
Only typer at the top; numpy and the core inside the command.
"""

import typer

from adcs_cli.cli import common
from adcs_cli.cli.common import JSON_HELP, guarded
from adcs_cli.core.errors import AdcsInputError

FACES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")


class AlbedoOptionError(AdcsInputError):
    """Options of ``adcs albedo`` that are missing or clash."""


def register(app):
    """Add ``adcs albedo`` to the main app."""
    app.command("albedo")(albedo_command)


def _form(*, alt_km, sun_zenith_deg, r_eci_km, sun_eci_km, q_xyzw, euler_deg):
    """Which form was asked for: 'nadir' or 'geometry'."""
    nadir = {"--alt-km": alt_km, "--sun-zenith-deg": sun_zenith_deg}
    geometry = {"--r-eci-km": r_eci_km, "--sun-eci-km": sun_eci_km}
    attitude = {"--q-xyzw": q_xyzw, "--euler-deg": euler_deg}
    given = {
        name for group in (nadir, geometry, attitude) for name, v in group.items() if v is not None
    }
    full = sorted(given - set(nadir))
    if given & set(nadir) and full:
        raise AlbedoOptionError(
            f"{', '.join(full)} cannot be used with --alt-km/--sun-zenith-deg: give the nadir "
            "geometry or the full one, not both"
        )
    if set(attitude) <= given:
        raise AlbedoOptionError("give the attitude once: --q-xyzw or --euler-deg, not both")
    for group, what in ((nadir, "nadir geometry"), (geometry, "full geometry")):
        missing = [name for name in group if name not in given]
        if given & set(group) and missing:
            raise AlbedoOptionError(
                f"{missing[0]} is missing: the {what} needs {' and '.join(group)}"
            )
    if given & set(nadir):
        return "nadir"
    if given & set(geometry):
        return "geometry"
    if given & set(attitude):
        raise AlbedoOptionError("an attitude needs a geometry: add --r-eci-km and --sun-eci-km")
    raise AlbedoOptionError(
        "nothing to compute: give --alt-km H --sun-zenith-deg Z, or --r-eci-km X,Y,Z "
        "--sun-eci-km X,Y,Z [--q-xyzw Q | --euler-deg R,P,Y]"
    )


def _attitude(q_xyzw, euler_deg):
    """``A_body_from_eci`` from --q-xyzw or --euler-deg, or None for the default nadir frame."""
    from adcs_cli.core.attitude import A_from_euler_deg, A_from_q
    from adcs_cli.core.errors import VectorError

    if q_xyzw is not None:
        q = common.parse_numbers(q_xyzw, option="q-xyzw", count=4, what="numbers x,y,z,w")
        if not any(q):
            raise VectorError("--q-xyzw: the zero quaternion is not a rotation")
        return A_from_q(q)
    if euler_deg is not None:
        roll, pitch, yaw = common.parse_vector(euler_deg, option="euler-deg", nonzero=False)
        return A_from_euler_deg(roll_deg=roll, pitch_deg=pitch, yaw_deg=yaw)
    return None


@guarded
def albedo_command(
    alt_km: float = typer.Option(
        None, "--alt-km", help="Altitude above the (spherical) Earth, km."
    ),
    sun_zenith_deg: float = typer.Option(
        None,
        "--sun-zenith-deg",
        help="The Sun's zenith angle at the sub-satellite point, 0 to 180 deg.",
    ),
    albedo: float = typer.Option(
        None, "--albedo", help="The Earth's (uniform, Lambertian) albedo, 0 to 1 (default 0.30)."
    ),
    r_eci_km: str | None = typer.Option(
        None, "--r-eci-km", metavar="X,Y,Z", help="Satellite position, km (inertial)."
    ),
    sun_eci_km: str | None = typer.Option(
        None,
        "--sun-eci-km",
        metavar="X,Y,Z",
        help="Earth-to-Sun vector, same frame (any length: only its direction is used).",
    ),
    q_xyzw: str | None = typer.Option(
        None, "--q-xyzw", metavar="X,Y,Z,W", help="Attitude quaternion (A_body_from_eci)."
    ),
    euler_deg: str | None = typer.Option(
        None, "--euler-deg", metavar="R,P,Y", help="Attitude, 3-2-1 Euler angles, deg."
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """Earth albedo on the six sun sensors, and the tilt it gives the eqs. 13-17 Sun vector.

    The Earth is a Lambertian sphere of uniform albedo (0.30 by default). Each face reads
    (a/pi) x the integral of (m.s) max(0, n.u) dOmega over the sunlit ground in view, in units
    of its full-Sun reading I_max. Differencing opposite faces (eqs. 13-17) adds one albedo
    vector to d = s + a, whatever the attitude. With --alt-km/--sun-zenith-deg the body frame
    is the nadir frame (+Z to nadir, +X toward the Sun's azimuth); with --r-eci-km/--sun-eci-km
    it is given by --q-xyzw or --euler-deg (default: that nadir frame).

    Examples:
    adcs albedo --alt-km 500 --sun-zenith-deg 40
    adcs albedo --alt-km 500 --sun-zenith-deg 90 --json
    adcs albedo --r-eci-km 6878,0,0 --sun-eci-km 1,1,0 --euler-deg 10,-20,30
    """
    import numpy as np

    from adcs_cli.core import albedo as core

    form = _form(
        alt_km=alt_km,
        sun_zenith_deg=sun_zenith_deg,
        r_eci_km=r_eci_km,
        sun_eci_km=sun_eci_km,
        q_xyzw=q_xyzw,
        euler_deg=euler_deg,
    )
    albedo_value = _checked(
        "albedo", core.check_albedo, core.EARTH_ALBEDO if albedo is None else albedo
    )
    if form == "nadir":
        _checked("alt-km", core.check_alt_km, alt_km)
        _checked("sun-zenith-deg", core.check_sun_zenith_deg, sun_zenith_deg)
        r, sun, A = core.nadir_geometry(alt_km=alt_km, sun_zenith_deg=sun_zenith_deg)
        attitude_name = "nadir frame"
    else:
        r = common.parse_vector(r_eci_km, option="r-eci-km")
        sun = common.parse_vector(sun_eci_km, option="sun-eci-km")
        _check_position(r, core)
        A = _attitude(q_xyzw, euler_deg)
        attitude_name = "given" if A is not None else "nadir frame"
        A = core.A_nadir_sun_from_eci(r, sun) if A is None else A
    record = _record(core, np, r=r, sun=sun, A=A, albedo=albedo_value)
    record.update(form=form, attitude=attitude_name)
    if json_output:
        common.print_json(record)
        return
    _teach(record, core)


def _checked(option, check, value):
    """``check(value)``, its error message prefixed with the option it came from."""
    try:
        return check(value)
    except AdcsInputError as exc:
        raise type(exc)(f"--{option}: {exc}") from None


def _check_position(r, core):
    from adcs_cli.core.vectors import norm

    radius = float(norm(r))
    if radius <= core.EARTH_RADIUS_KM:
        raise core.AlbedoInputError(
            f"--r-eci-km: |r| = {radius:.3f} km is inside the Earth (R = {core.EARTH_RADIUS_KM} "
            "km); give the geocentric position in km"
        )
    if radius - core.EARTH_RADIUS_KM > core.MAX_ALTITUDE_KM:
        raise core.AlbedoInputError(
            f"--r-eci-km: the altitude {radius - core.EARTH_RADIUS_KM:,.0f} km is above "
            f"{core.MAX_ALTITUDE_KM:,.0f} km (is it in metres?)"
        )


def _record(core, np, *, r, sun, A, albedo):
    """Every value the text shows, and the contract keys, for one geometry."""
    from adcs_cli.core.sensors import FACE_NORMALS_BODY
    from adcs_cli.core.vectors import angle_deg, norm, unit

    radius = float(norm(r))
    alt_km = radius - core.EARTH_RADIUS_KM
    zenith_deg = float(angle_deg(r, sun))
    faces = core.face_albedo(r, sun, A, albedo=albedo)
    sun_body = A @ unit(sun)
    lit = bool(core.sunlit(alt_km=alt_km, sun_zenith_deg=zenith_deg))
    # The face that looks most nearly at the Earth's centre.
    nadir_body = A @ (-r / radius)
    k = int(np.argmax(FACE_NORMALS_BODY @ nadir_body))
    difference = sun_body + faces.vector_body if lit else None
    worst = core.worst_tilt(alt_km=alt_km, albedo=albedo)
    return {
        "albedo_nadir_face": float(faces.readings[k]),
        "albedo_vector_body": faces.vector_body,
        "sun_tilt_deg": float(core.sun_tilt_deg(sun_body, faces.vector_body)) if lit else None,
        "albedo": albedo,
        "alt_km": alt_km,
        "sun_zenith_deg": zenith_deg,
        "sunlit": lit,
        "nadir_face": FACES[k],
        "nadir_face_off_nadir_deg": float(angle_deg(FACE_NORMALS_BODY[k], nadir_body)),
        "readings": {face: float(v) for face, v in zip(FACES, faces.readings, strict=True)},
        "albedo_vector_eci": faces.vector_eci,
        "sun_body_unit": sun_body,
        "difference_body": difference,
        "sun_estimate_body": None if difference is None else unit(difference),
        "r_eci_km": r,
        "sun_eci_unit": unit(sun),
        "A_body_from_eci": A,
        "earth_angular_radius_deg": float(np.rad2deg(np.arcsin(core.EARTH_RADIUS_KM / radius))),
        "horizon_arc_deg": float(np.rad2deg(np.arccos(core.EARTH_RADIUS_KM / radius))),
        "view_factor": float(core.view_factor(alt_km)),
        "worst_tilt": {
            "sun_zenith_deg": worst.sun_zenith_deg,
            "sun_tilt_deg": worst.sun_tilt_deg,
            "albedo_nadir_face": worst.nadir_face,
        },
    }


# ---------------------------------------------------------------------------------------------
# Teaching text


def _vec(v, digits=6):
    return "(" + ", ".join(f"{x:+.{digits}f}" for x in v) + ")"


def _teach(record, core):
    from rich.markup import escape

    from adcs_cli.cli.teaching import prose, rule, show, unbroken
    from adcs_cli.core.sensors import ALBEDO_NOTE

    a, h, z = record["albedo"], record["alt_km"], record["sun_zenith_deg"]
    lines = [
        rule(f"[bold]Earth albedo on the six sun sensors[/] (Lambertian Earth, albedo {a:.2f})"),
        *_geometry_lines(record),
        prose(
            f"The Earth from {h:,.0f} km: a disc {record['earth_angular_radius_deg']:.1f} deg in "
            f"radius, its horizon {record['horizon_arc_deg']:.1f} deg of arc from the "
            "sub-satellite point. A face looking straight down sees it with view factor "
            f"(R/(R+h))^2 = {record['view_factor']:.4f} (all lit head-on: "
            f"{a * record['view_factor']:.4f} I_max).",
            hang=2,
        ),
        prose(
            "Model: each face reads "
            f"{unbroken('I_alb = (a/pi) * integral of (m.s) max(0, n.u) dOmega')} over the "
            "sunlit ground in view (m: the ground's normal, u: the direction to it, n: the "
            "face's normal; Lambert's law, Bhanderi & Bak 2005), in units of I_max:",
            hang=2,
        ),
        "  " + "  ".join(f"{face} {value:.5f}" for face, value in record["readings"].items()),
        f"  nadir face ({record['nadir_face']}): {record['albedo_nadir_face']:.5f} I_max",
    ]
    if not record["sunlit"]:
        lines.append(
            prose(
                f"In the Earth's shadow (Z = {z:.2f} deg > 90 + {record['horizon_arc_deg']:.1f} "
                "deg): no direct Sun and no lit ground in view; eqs. (13)-(17) have nothing to "
                "work with: no Sun vector."
            )
        )
    else:
        v, d, s_est = (
            record["albedo_vector_body"],
            record["difference_body"],
            record["sun_estimate_body"],
        )
        lines += [
            prose(
                "Eqs. (13)-(17) difference opposite faces: "
                f"{unbroken('max(0, x) - max(0, -x) = x')}, so the albedo adds one vector to d, "
                "whatever the attitude:"
            ),
            prose(f"  a = (I+X - I-X, I+Y - I-Y, I+Z - I-Z) = {_vec(v)}", hang=6),
            f"  d = s + a = {_vec(d)}   |d| = {sum(x * x for x in d) ** 0.5:.6f}",
            f"  s_est = d / |d| = {_vec(s_est)}",
            prose(
                f"Tilt of the Sun vector: angle(s, s + a) = {record['sun_tilt_deg']:.3f} deg"
                + (", toward the lit Earth." if record["sun_tilt_deg"] >= 5e-4 else ".")
            ),
            prose(
                "Only the part of a across s tilts: with the Sun at the zenith a is opposite to "
                "s (no tilt), near 90 deg the ground in view is in twilight (a is small)."
            ),
        ]
    worst = record["worst_tilt"]
    lines += [
        prose(
            f"Worst case at {h:,.0f} km: {worst['sun_tilt_deg']:.2f} deg, with the Sun "
            f"{worst['sun_zenith_deg']:.1f} deg from the zenith\n"
            f"(the nadir face then reads {worst['albedo_nadir_face']:.3f} I_max).",
            hang=2,
        ),
        rule("What to remember"),
        prose(f"- {escape(ALBEDO_NOTE)}", hang=2),
        prose(
            "- Neglected: clouds and surfaces (a uniform albedo; real values run from 0.05 over "
            "the sea to 0.8 over snow and cloud tops), the Earth's flattening, the atmosphere's "
            "bright limb, and the satellite's shadow on its own faces.",
            hang=2,
        ),
    ]
    show(lines, markup=False)


def _geometry_lines(record):
    from adcs_cli.cli.teaching import prose

    s = record["sun_body_unit"]
    z = record["sun_zenith_deg"]
    if record["form"] == "nadir":
        return [
            prose(
                f"Geometry: altitude {record['alt_km']:,.1f} km, the Sun {z:.2f} deg from the "
                "zenith at the sub-satellite point. Body = nadir frame: +Z to nadir, +X toward "
                "the Sun's azimuth (the Sun in the body x-z plane, on the +X side), +Y = Z x X.",
                hang=2,
            ),
            f"  true Sun s = (sin Z, 0, -cos Z) = {_vec(s)}",
        ]
    r = record["r_eci_km"]
    return [
        prose(
            f"Geometry: r = ({r[0]:,.3f}, {r[1]:,.3f}, {r[2]:,.3f}) km, altitude "
            f"{record['alt_km']:,.1f} km; Sun direction {_vec(record['sun_eci_unit'])} "
            f"(sunlight taken parallel), {z:.2f} deg from the zenith at the sub-satellite point.",
            hang=2,
        ),
        prose(
            f"Attitude: {record['attitude']} (A_body_from_eci); true Sun in the body frame",
            hang=2,
        ),
        f"  s = A s_eci = {_vec(s)}",
    ]
