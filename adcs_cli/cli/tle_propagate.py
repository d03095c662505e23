"""``adcs tle propagate``: SGP4 at one time, and the state in teme, mod, j2000 or ecef.

Only typer and the standard library at the top: numpy, sgp4 and the core are imported inside
the command (start-up time).
"""

import typer

from adcs_cli.cli import common
from adcs_cli.cli.common import JSON_HELP, guarded

FRAME_CHOICES = ("teme", "mod", "j2000", "ecef")


def register(tle_app):
    """Add ``propagate`` to the ``adcs tle`` sub-app."""
    tle_app.command("propagate")(propagate_command)


@guarded
def propagate_command(
    file: str = typer.Argument(
        None,
        metavar="[FILE|-]",
        help="TLE file (2- or 3-line sets); '-' reads stdin; none: the bundled sample.",
        show_default=False,
    ),
    time: str = typer.Option(
        ..., "--time", help="ISO 8601 UTC time, e.g. 2008-09-20T12:00, or 'now'."
    ),
    frame: str = typer.Option(
        "j2000",
        "--frame",
        metavar="teme|mod|j2000|ecef",
        help="teme: SGP4's own; mod: mean of date; j2000: the thesis' ECI; ecef: Earth-fixed.",
    ),
    sat: str | None = typer.Option(
        None, "--sat", metavar="NAME_OR_NUMBER", help="Which set of the file (default: first)."
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """Propagate a TLE with SGP4 to one time and give r, v in the asked frame.

    SGP4 (WGS-72, as TLEs are fitted) gives TEME; the chain then applies the equation of the
    equinoxes (-> true of date), IAU-1980 nutation (-> mean of date), IAU-1976 precession
    (-> J2000), or GMST 1982 (-> Earth-fixed, with UT1 = UTC). The teaching text shows every
    step with the size of its rotation.

    Examples: adcs tle propagate --time 2008-09-20T12:00 ; adcs tle propagate --sat 25544
    --time 2008-09-20T12:00 --frame ecef --json
    """
    from adcs_cli.cli.tle import check_after_launch, check_propagated, load_one

    frame = common.parse_frame(frame, allowed=FRAME_CHOICES)
    moment = common.parse_time(time, option="time")
    element_set = load_one(file, sat)
    check_after_launch(element_set, moment)

    from adcs_cli.core import geodesy
    from adcs_cli.core.julian import UtcJD
    from adcs_cli.core.propagate import Propagator, to_frame
    from adcs_cli.core.timeutil import format_utc

    propagator = Propagator(element_set.line1, element_set.line2, name=element_set.name)
    jd = UtcJD.from_datetime(moment)  # (day, fraction): the split sgp4 itself takes
    teme = propagator.teme(jd)
    check_propagated(element_set, teme.r_km, teme.minutes_since_epoch)
    result = to_frame(teme, frame)
    ecef = to_frame(teme, "ecef")
    where = geodesy.geodetic_from_ecef(ecef.r_km)
    record = {
        "frame": frame,
        "minutes_since_epoch": float(result.minutes_since_epoch),
        "r_km": result.r_km,
        "v_km_s": result.v_km_s,
        "satellite": element_set.name,
        "satnum": element_set.satnum,
        "tle_epoch": format_utc(element_set.epoch),
        "time_utc": format_utc(moment),
        "jd": float(jd.jd),
        "jd_day": float(jd.day),
        "jd_fraction": float(jd.fraction),
        "lat_deg": float(where.lat_deg),
        "lon_deg": float(where.lon_deg),
        "alt_km": float(where.alt_km),
    }
    if json_output:
        common.print_json(record)
        return
    _teach(record, teme=teme, jd=jd)


# ---------------------------------------------------------------------------------------------
# Teaching text


def _vec(v, digits=3):
    return "(" + ", ".join(f"{x:+,.{digits}f}" for x in v) + ")"


def _chain(teme, jd):
    """Each step of TEME -> TOD -> MOD -> J2000 and TEME -> ECEF, with its angles."""
    import numpy as np

    from adcs_cli.core import frames
    from adcs_cli.core.attitude import rotation_vector_from_A
    from adcs_cli.core.propagate import ecef_from_teme

    def size_arcsec(A):
        return float(np.linalg.norm(rotation_vector_from_A(A))) / frames.ARCSEC_RAD

    A_tod_from_teme = frames.A_tod_from_teme(jd)
    A_mod_from_tod = frames.A_tod_from_mod(jd).T
    A_j2000_from_mod = frames.A_mod_from_j2000(jd).T
    r_tod, v_tod = A_tod_from_teme @ teme.r_km, A_tod_from_teme @ teme.v_km_s
    r_mod, v_mod = A_mod_from_tod @ r_tod, A_mod_from_tod @ v_tod
    r_j2000, v_j2000 = A_j2000_from_mod @ r_mod, A_j2000_from_mod @ v_mod
    r_ecef, v_ecef = ecef_from_teme(teme.r_km, teme.v_km_s, jd_utc=jd)
    dpsi, deps = frames.nutation_angles_rad(jd)
    zeta, z, theta = frames.precession_angles_rad(jd)
    return {
        "eqeq_arcsec": float(frames.equation_of_equinoxes_rad(jd)) / frames.ARCSEC_RAD,
        "dpsi_arcsec": float(dpsi) / frames.ARCSEC_RAD,
        "deps_arcsec": float(deps) / frames.ARCSEC_RAD,
        "eps_mean_deg": float(np.degrees(frames.mean_obliquity_rad(jd))),
        "zeta_arcsec": float(zeta) / frames.ARCSEC_RAD,
        "z_arcsec": float(z) / frames.ARCSEC_RAD,
        "theta_arcsec": float(theta) / frames.ARCSEC_RAD,
        "gmst_deg": float(np.degrees(frames.gmst82_rad(jd))),
        "size_tod_arcsec": size_arcsec(A_tod_from_teme),
        "size_mod_arcsec": size_arcsec(A_mod_from_tod),
        "size_j2000_arcsec": size_arcsec(A_j2000_from_mod),
        "states": {
            "teme": (teme.r_km, teme.v_km_s),
            "tod": (r_tod, v_tod),
            "mod": (r_mod, v_mod),
            "j2000": (r_j2000, v_j2000),
            "ecef": (r_ecef, v_ecef),
        },
    }


def _teach(record, *, teme, jd):
    import numpy as np

    from adcs_cli.cli.teaching import prose, show
    from adcs_cli.core.frames import EARTH_ROTATION_RAD_S

    chain = _chain(teme, jd)
    states = chain["states"]
    radius_km = float(np.linalg.norm(teme.r_km))

    def moved_m(a, b):
        return float(np.linalg.norm(states[a][0] - states[b][0])) * 1e3

    def state(name):
        r, v = states[name]
        mark = "   [bold]<- asked[/bold]" if name == record["frame"] else ""
        return [f"   r_{name} = {_vec(r)} km{mark}", f"   v_{name} = {_vec(v, 6)} km/s"]

    title = common.user_text(record["satellite"] or f"satellite {record['satnum']}")
    days = record["minutes_since_epoch"] / 1440.0
    lines = [
        prose(f"[bold]SGP4 for {title} ({record['satnum']}) at {record['time_utc']} UTC[/bold]"),
        f"TLE epoch {record['tle_epoch']} UTC",
        f"t - epoch = {record['minutes_since_epoch']:.4f} min ({days:+.3f} days)",
        prose(
            f"time for SGP4, in two parts: jd {record['jd_day']:.1f} (0h UTC) + fr "
            f"{record['jd_fraction']:.12f} d\n"
            "(one float JD would resolve only 40 us, 0.3 m along the orbit)"
        ),
        prose(
            "SGP4 with WGS-72 constants (the ones TLEs are fitted with) gives TEME, the true "
            "equator and mean equinox of date:"
        ),
        *state("teme"),
        "",
        "1. TEME -> TOD: R3(-Eq_eq), the equation of the equinoxes",
        "   (Vallado et al. 2006, eq. 1)",
        f'   Eq_eq = dpsi cos(eps_mean) = {chain["eqeq_arcsec"]:+.4f}"',
        f'   rotation {chain["size_tod_arcsec"]:.4f}", moves r by {moved_m("tod", "teme"):.1f} m',
        *state("tod"),
        "2. TOD -> MOD: undo the IAU-1980 nutation (Vallado 2013, eq. 3-86),",
        "   N^T = [R1(-eps) R3(-dpsi) R1(eps_mean)]^T, eps = eps_mean + deps",
        f'   dpsi = {chain["dpsi_arcsec"]:+.4f}", deps = {chain["deps_arcsec"]:+.4f}", '
        f"eps_mean = {chain['eps_mean_deg']:.6f} deg",
        f'   rotation {chain["size_mod_arcsec"]:.4f}", moves r by {moved_m("mod", "tod"):.1f} m',
        *state("mod"),
        "3. MOD -> J2000: undo the IAU-1976 precession (Lieske 1977;",
        "   Vallado 2013, eq. 3-89), P^T = [R3(-z) R2(theta) R3(-zeta)]^T",
        f'   zeta = {chain["zeta_arcsec"]:+.3f}", z = {chain["z_arcsec"]:+.3f}", '
        f'theta = {chain["theta_arcsec"]:+.3f}"',
        f'   rotation {chain["size_j2000_arcsec"]:.2f}", '
        f"moves r by {moved_m('j2000', 'mod') / 1e3:.2f} km",
        *state("j2000"),
        "4. TEME -> ECEF: R3(GMST 1982) (Vallado et al. 2006, eq. 2);",
        "   v_ecef = R3 v_teme - omega x r_ecef (the Earth-fixed velocity)",
        f"   GMST = {chain['gmst_deg']:.6f} deg, omega = {EARTH_ROTATION_RAD_S:.9e} rad/s",
        *state("ecef"),
        "",
        prose(
            f"Over the WGS-84 ellipsoid: lat {record['lat_deg']:+.4f} deg, "
            f"lon {record['lon_deg']:+.4f} deg, altitude {record['alt_km']:.3f} km."
        ),
        "",
        prose(
            "UT1 = UTC is assumed for GMST: |UT1 - UTC| < 0.9 s turns the Earth by up to "
            f'13.5", i.e. {radius_km * 0.9 * EARTH_ROTATION_RAD_S:.2f} km at this radius, in '
            "ecef only; polar motion (< 15 m) is neglected too. Pitfall: TEME is not J2000; "
            f"precession alone is {chain['size_j2000_arcsec'] / 3600:.3f} deg here. A TLE is "
            "good to about 1 km near its epoch and decays by 1-3 km a day (thesis 3.2.2)."
        ),
    ]
    show(lines)
