"""``adcs determine``: the whole chain of the thesis' Figure 12, at one time or over a span."""

import typer

from adcs_cli.cli import common
from adcs_cli.cli.common import JSON_HELP, guarded
from adcs_cli.core.errors import AdcsInputError, VectorError

# The CubeSat whose ADCS the thesis' SVD method comes from; at its TLE epoch it is sunlit, so
# the default run shows a full solution (the ISS, first in the file, is in eclipse at its epoch).
DEFAULT_SAT = "AAUSAT3"
MAX_SERIES_EPOCHS = 1_000_000
TABLE_ROWS = 24


def register(app):
    """Add ``adcs determine`` to the main app."""
    app.command("determine")(determine_command)


@guarded
def determine_command(
    tle: str = typer.Option(None, "--tle", help="TLE file ('-' for stdin); default: bundled."),
    sat: str = typer.Option(
        None, "--sat", help=f"Satellite name or number; default {DEFAULT_SAT} (bundled), or first."
    ),
    time: str = typer.Option(None, "--time", help="UTC time (ISO 8601); default: the TLE epoch."),
    true_q_xyzw: str = typer.Option(
        None, "--true-q-xyzw", help="True attitude quaternion x,y,z,w (A_body_from_eci)."
    ),
    true_euler_deg: str = typer.Option(
        None, "--true-euler-deg", help="True attitude, 3-2-1 Euler angles roll,pitch,yaw in deg."
    ),
    truth: str = typer.Option(
        "fixed", "--truth", help="True attitude over time: fixed|nadir|tumble (from the above)."
    ),
    tumble_deg_s: str = typer.Option(
        None, "--tumble-deg-s", metavar="DEG_S", help="Rate of --truth tumble, deg/s (1)."
    ),
    noise: str = typer.Option(
        "1.0",
        "--noise",
        metavar="SCALE",
        help="Scale of all sensor noise (0: ideal sensors, no noise, no ADC step).",
    ),
    noise_sun: str = typer.Option(
        None,
        "--noise-sun",
        metavar="FRACTION",
        help="Sun-sensor noise, 1-sigma, fraction of full scale (0.01).",
    ),
    noise_mag_nt: str = typer.Option(
        None,
        "--noise-mag-nt",
        metavar="NT",
        help="Magnetometer noise per axis, 1-sigma, nT (HMC5983: 200).",
    ),
    seed: str = typer.Option(
        "0", "--seed", metavar="N", help="Seed of the noise generator (an integer >= 0)."
    ),
    model: str = typer.Option(
        "cylindrical", "--model", help="Eclipse model: cylindrical|conical (conical: penumbra)."
    ),
    max_sigma_deg: str = typer.Option(
        None,
        "--max-sigma-deg",
        metavar="DEG",
        help="Trust only if the largest 1-sigma is below this (5).",
    ),
    start: str = typer.Option(None, "--from", help="Start of a time series (UTC)."),
    stop: str = typer.Option(None, "--to", help="End of a time series (UTC)."),
    step_s: str = typer.Option(
        "60", "--step", metavar="SECONDS", help="Step of the time series, seconds."
    ),
    csv: str = typer.Option(
        None, "--csv", help="Write the time series to this CSV file ('-': stdout)."
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """The whole chain (thesis Figure 12): TLE and time to attitude, error and trust.

    JD, Sun (j2000), SGP4 position (j2000), eclipse, IGRF field (ecef -> j2000), a true
    attitude, simulated sun sensors and magnetometer, the body vectors, and the SVD solution
    with its error against the truth. With --from/--to/--step: a time series (table or --csv).
    The truth is fixed in inertial space, nadir-pointing or tumbling (--truth). The simulated
    world runs the satellite's own models, so the error is the sensor noise alone: adcs budget
    adds what the satellite does not model (albedo, sensor faults, a truncated field model).

    Examples: adcs determine ; adcs determine --time 2015-03-02T13:00 --seed 3 --json ;
    adcs determine --from 2015-03-02T12:00 --to 2015-03-02T14:00 --csv run.csv
    """
    from adcs_cli.cli.tle import load_one

    seed = _parse_seed(seed)
    options = _chain_options(
        true_q_xyzw, true_euler_deg, noise, noise_sun, noise_mag_nt, model, max_sigma_deg
    )
    attitude_given = true_q_xyzw is not None or true_euler_deg is not None
    A_true = options.pop("A_true_body_from_eci")
    options["world"] = _world_truth(truth, tumble_deg_s, A_true, attitude_given)
    series = start is not None or stop is not None
    if series and time is not None:
        raise AdcsInputError("give either --time or --from/--to, not both")
    if csv is not None and not series:
        raise AdcsInputError("--csv needs a time series: add --from and --to")
    step_s = common.parse_float(step_s, option="step", high=MAX_STEP_S, unit="s")
    if not step_s > 0:
        raise AdcsInputError(f"--step must be a positive number of seconds, got {step_s:g}")
    moment = None if time is None else common.parse_time(time)
    element_set = load_one(tle, DEFAULT_SAT if (tle is None and sat is None) else sat)
    if series:
        _series(element_set, start, stop, step_s, csv, seed, options, json_output)
    else:
        _one_time(element_set, moment, seed, options, json_output)


# Bounds of the options (input is bounded): the series step up to 30 days (a small one is
# bounded by MAX_SERIES_EPOCHS); noise up to 100 % of a sun sensor's full scale, 1e6 nT (20
# times the Earth's field) on the magnetometer, and a scale of 1000; Euler angles within one
# turn either way.
MAX_STEP_S = 30 * 86400.0
MAX_NOISE_SUN = 1.0
MAX_NOISE_MAG_NT = 1e6
MAX_NOISE_SCALE = 1000.0
MAX_EULER_DEG = 360.0


def _parse_seed(text):
    """numpy's generators take seeds >= 0 only; say so as an input error, not a traceback."""
    return common.parse_int(text, option="seed", low=0, high=2**64 - 1, why="an integer >= 0")


def _chain_options(true_q, true_euler, noise, noise_sun, noise_mag_nt, model, max_sigma_deg):
    """Parse the options shared by both modes into keyword arguments of ``run_chain``."""
    import numpy as np

    from adcs_cli.cli.eclipse import parse_model
    from adcs_cli.core import determine, wahba

    model = parse_model(model)
    q = None
    if true_q is not None:
        q = common.parse_numbers(true_q, option="true-q-xyzw", count=4, what="numbers x,y,z,w")
    if q is not None and not any(q):
        raise VectorError("--true-q-xyzw: the zero quaternion is not a rotation")
    if q is not None:
        # Only the direction of q matters (it is normalised): scaled by its largest component
        # first, so that 1e308-sized components do not overflow on the way.
        q = np.asarray(q) / np.max(np.abs(q))
    euler = None
    if true_euler is not None:
        euler = common.parse_vector(true_euler, option="true-euler-deg", nonzero=False)
        if np.max(np.abs(euler)) > MAX_EULER_DEG:
            raise AdcsInputError(
                f"--true-euler-deg: angles from -{MAX_EULER_DEG:g} to {MAX_EULER_DEG:g} deg, got "
                f"{', '.join(f'{a:g}' for a in euler)}"
            )
    if true_q is not None and true_euler is not None:
        raise AdcsInputError("give --true-q-xyzw or --true-euler-deg, not both")
    kwargs = {}
    if noise_sun is not None:
        kwargs["sun_fraction"] = common.parse_float(
            noise_sun, option="noise-sun", low=0.0, high=MAX_NOISE_SUN, why="a fraction of I_max"
        )
    if noise_mag_nt is not None:
        kwargs["mag_nT"] = common.parse_float(
            noise_mag_nt, option="noise-mag-nt", low=0.0, high=MAX_NOISE_MAG_NT, unit="nT"
        )
    noise = common.parse_float(noise, option="noise", low=0.0, high=MAX_NOISE_SCALE)
    if max_sigma_deg is not None:
        max_sigma_deg = common.parse_float(
            max_sigma_deg, option="max-sigma-deg", low=0.0, high=180.0, unit="deg"
        )
        if not max_sigma_deg > 0:
            raise AdcsInputError(f"--max-sigma-deg must be positive, got {max_sigma_deg:g}")
    try:
        noise_model = determine.Noise(scale=noise, **kwargs)
    except AdcsInputError as exc:
        raise AdcsInputError(f"--noise: {exc}") from None
    return {
        "A_true_body_from_eci": determine.true_attitude(q_xyzw=q, euler_deg=euler),
        "noise": noise_model,
        "eclipse_model": model,
        "max_sigma_deg": wahba.DEFAULT_MAX_SIGMA_DEG if max_sigma_deg is None else max_sigma_deg,
    }


def _world_truth(truth, tumble_deg_s, A_true, attitude_given):
    """``--truth`` and ``--tumble-deg-s``: the world with that true attitude profile.

    The attitude of --true-q-xyzw / --true-euler-deg (or the default) is the fixed attitude, or
    the tumble's attitude at the TLE epoch; nadir pointing follows the orbit and takes neither.
    """
    from adcs_cli.core import world
    from adcs_cli.core.attitude import q_from_A

    mode = str(truth).strip().lower()
    if mode not in world.TRUTH_MODES:
        raise AdcsInputError(
            f"--truth: {truth!r} is not a true attitude; expected one of "
            f"{', '.join(world.TRUTH_MODES)}"
        )
    if tumble_deg_s is not None and mode != "tumble":
        raise AdcsInputError("--tumble-deg-s needs --truth tumble")
    if attitude_given and mode == "nadir":
        raise AdcsInputError(
            "--truth nadir follows the orbit: leave out --true-q-xyzw and --true-euler-deg"
        )
    rate = world.DEFAULT_TUMBLE_DEG_S
    if tumble_deg_s is not None:
        rate = common.parse_numbers(tumble_deg_s, option="tumble-deg-s", count=1, what="rate")[0]
        if not 0.0 <= rate <= world.MAX_TUMBLE_DEG_S:
            raise AdcsInputError(
                f"--tumble-deg-s: a rate from 0 to {world.MAX_TUMBLE_DEG_S:g} deg/s, got {rate:g}"
            )
    q0 = tuple(q_from_A(A_true))
    return world.World(truth=world.TruthAttitude(mode=mode, q0_xyzw=q0, rate_deg_s=rate))


# --- one time -----------------------------------------------------------------------------


def _one_time(element_set, moment, seed, options, json_output):
    import numpy as np

    from adcs_cli.cli.igrf import check_igrf_span
    from adcs_cli.cli.tle import check_after_launch, check_propagated
    from adcs_cli.core import determine
    from adcs_cli.core.julian import UtcJD
    from adcs_cli.core.propagate import Propagator

    propagator = Propagator(element_set.line1, element_set.line2, name=element_set.name)
    if moment is not None:
        check_after_launch(element_set, moment)
    check_igrf_span(element_set.epoch if moment is None else moment)
    t = propagator.epoch if moment is None else UtcJD.from_datetime(moment)
    chain = determine.run_chain(
        propagator, t.reshape(1), rng=np.random.default_rng(seed), **options
    )
    minutes = chain.jd_utc.seconds_since(propagator.epoch) / 60.0
    check_propagated(element_set, chain.r_j2000_km, minutes)
    # The time used, like the series: to the millisecond, or to the microsecond when it has
    # one (the AAUSAT3 epoch is 12:09:17.248032).
    record = _record(chain, element_set, str(_iso_times(chain.jd_utc)[0]), seed)
    if json_output:
        common.print_json(record)
    else:
        _teach(record, chain, moment is None)


def _record(chain, element_set, time_utc, seed):
    """The contract's keys (and a few more) for epoch 0 of ``chain``.

    NaN numbers become null in print_json; the estimate's vectors are null as a whole where
    there is no solution, so a script tests one value, not four components.
    """
    import numpy as np

    i = 0
    solution_exists = bool(chain.lit[i])

    def estimate(values):
        return values[i] if solution_exists else None

    return {
        "time_utc": time_utc,
        "jd": float(chain.jd_utc[i].jd),
        "jd_day": float(chain.jd_utc[i].day),
        "jd_fraction": float(chain.jd_utc[i].fraction),
        "satellite": element_set.name,
        "satnum": element_set.satnum,
        "frame": "j2000",
        "r_eci_km": chain.r_j2000_km[i],
        "sun_eci_unit": chain.sun_j2000_unit[i],
        "in_eclipse": bool(chain.in_eclipse[i]),
        "eclipse_model": chain.eclipse_model,
        "illumination": chain.illumination[i],
        "b_eci_nT": chain.b_j2000_nT[i],
        "b_ecef_nT": chain.b_ecef_nT[i],
        "sun_readings": chain.sun_readings[i],
        "sun_body_unit": estimate(chain.sun_body_unit),
        "mag_body_nT": chain.mag_body_nT[i],
        "q_true_xyzw": chain.q_true_xyzw[i],
        "q_est_xyzw": estimate(chain.q_est_xyzw),
        "error_deg": chain.error_deg[i],
        "sigma_deg": estimate(chain.sigma_deg),
        "sigma_max_deg": chain.sigma_max_deg[i],
        "trusted": bool(chain.trusted[i]),
        "trust_reason": str(chain.trust_reason[i]),
        "solution": solution_exists,
        "truth": chain.world.truth.mode,
        "sun_difference_norm": float(np.linalg.norm(chain.sun_difference[i])),
        "dark_threshold": chain.onboard.eclipse_threshold,
        "onboard_eclipse": not solution_exists,
        "eclipse_decision_wrong": bool(chain.eclipse_decision_wrong[i]),
        "seed": seed,
    }


def _fmt(v, spec="+.6f"):
    return "(" + ", ".join(format(float(x), spec) for x in v) + ")"


def _block(lines, number, title, rows):
    """One block of Figure 12: its title, then its inputs and outputs, one per line."""
    from adcs_cli.cli.teaching import prose

    lines.append(prose(f"[bold]{number}. {title}[/bold]", hang=3))
    lines.extend(prose(f"     {label:<4} {text}", hang=10) for label, text in rows)


def _truth_text(world):
    """How the true attitude moves, in words."""
    truth = world.truth
    if truth.mode == "tumble":
        return f"tumbling at {truth.rate_deg_s:g} deg/s"
    return {"fixed": "fixed in j2000", "nadir": "nadir-pointing"}[truth.mode]


def _shadow_text(rec):
    """Block 4's result: sunlit, the penumbra with its visible fraction, or the umbra."""
    if not rec["in_eclipse"]:
        return "sunlit"
    if rec["illumination"] > 0.0:
        return f"PENUMBRA: {rec['illumination']:.1%} of the Sun's disc visible"
    return "IN ECLIPSE"


def _teach(rec, chain, default_time):
    """The blocks of Figure 12 with their inputs and outputs (thesis sec. 3.6)."""
    import numpy as np

    from adcs_cli.cli.teaching import prose, show, unbroken
    from adcs_cli.core.sensors import FACE_NAMES

    when = " (the TLE epoch, as no --time was given)" if default_time else ""
    b = np.asarray(rec["b_eci_nT"])
    readings = " ".join(
        f"{n} {v:.3f}" for n, v in zip(FACE_NAMES, rec["sun_readings"], strict=True)
    )
    lines = [
        prose("[bold]The attitude determination chain of the thesis' Figure 12[/bold]"),
        prose(
            f"{common.user_text(rec['satellite'])} ({rec['satnum']}) at {rec['time_utc']} UTC{when}"
        ),
        "",
    ]
    _block(lines, 1, "Julian date (eqs. 3-7)", [("in", "UTC time"), ("out", f"JD {rec['jd']:.6f}")])
    _block(lines, 2, "Sun vector (eqs. 8-11, precessed to j2000)", [
        ("in", "JD"), ("out", f"satellite-to-Sun unit {_fmt(rec['sun_eci_unit'])}"),
    ])  # fmt: skip
    _block(lines, 3, "SGP4 and frames (TEME -> j2000)", [
        ("in", "TLE, JD"), ("out", f"r_j2000 {_fmt(rec['r_eci_km'], '+.3f')} km"),
    ])  # fmt: skip
    _block(lines, 4, f"Eclipse ({rec['eclipse_model']} model)", [
        ("in", "r, Sun"), ("out", _shadow_text(rec)),
    ])  # fmt: skip
    _block(lines, 5, "IGRF-14 (at r_ecef, rotated to j2000)", [
        ("in", "r_ecef, JD"),
        ("out", f"b_j2000 {_fmt(b, '+,.1f')} nT, |B| {np.linalg.norm(b):,.1f} nT"),
    ])  # fmt: skip
    _block(lines, 6, f"True attitude (the simulation's truth, {_truth_text(chain.world)})", [
        ("out", f"q_true_xyzw {_fmt(rec['q_true_xyzw'])}"),
    ])  # fmt: skip
    _block(lines, 7, "Sensors, simulated with noise", [
        ("in", "true attitude, Sun, field"),
        ("out", f"sun sensors  {readings}"),
        ("", f"magnetometer {_fmt(rec['mag_body_nT'], '+,.1f')} nT"),
    ])  # fmt: skip
    if not rec["solution"]:
        _block(lines, 8, "Body vectors", [
            ("out", f"|d| = {rec['sun_difference_norm']:.3f} I_max, at or below the dark "
                    f"threshold {rec['dark_threshold']:.3f}"),
            ("", "(5 sigma of the reading noise): decided dark, no Sun vector"),
        ])  # fmt: skip
        _block(lines, 9, "SVD (eqs. 21-23)", [("out", "no solution")])
        lines += [
            "",
            prose(
                "[bold]In eclipse.[/bold] The sun sensors read only their dark noise, so only "
                "the magnetic field is measured. One vector cannot fix the attitude: any "
                "rotation about B fits it equally well (the rotation about B is unobservable). "
                "A Kalman filter, propagating the attitude with a gyro from the last sunlit "
                "solution, is what carries the attitude through eclipse (thesis: future work; "
                "here `adcs filter`, chapter 12). "
                "Try a later --time, or see when the eclipse ends with "
                "`adcs eclipse --tle FILE --from T1 --to T2`."
            ),
        ]
        show(lines)
        return
    sigma = rec["sigma_deg"]
    _block(lines, 8, "Body vectors", [
        ("out", f"Sun from eqs. 13-17 {_fmt(rec['sun_body_unit'])}"),
        ("", f"field {_fmt(rec['mag_body_nT'], '+,.1f')} nT"),
    ])  # fmt: skip
    _block(lines, 9, "SVD solution of Wahba's problem (eqs. 21-23)", [
        ("in", f"sun sigma {np.degrees(chain.sigma_sun_rad[0]):.3f} deg, field sigma "
               f"{np.degrees(chain.sigma_mag_rad[0]):.3f} deg (weights 1/sigma^2)"),
        ("out", f"q_est_xyzw {_fmt(rec['q_est_xyzw'])}"),
        ("", f"1-sigma about body x, y, z {_fmt(sigma, '.3f')} deg"),
        ("", f"1-sigma in the worst direction {rec['sigma_max_deg']:.3f} deg (the trust rule's)"),
    ])  # fmt: skip
    lines += [
        "",
        prose(
            f"[bold]error against the truth: {rec['error_deg']:.3f} deg[/bold]; trusted: "
            f"{'yes' if rec['trusted'] else 'NO'} ({rec['trust_reason']})"
        ),
        "",
        prose(
            f"Meaning: the estimate is off by {rec['error_deg']:.2f} deg, and the covariance "
            f"predicts about {np.sqrt(np.sum(np.square(sigma))):.2f} deg (the root sum square "
            "of the three sigmas). The covariance knows the simulated sensor noise only: the "
            "errors the satellite does not model (albedo, sensor faults) come on top, see "
            f"{unbroken('adcs budget')}. Try another --seed, {unbroken('--noise 0')} for the "
            "noise-free chain (error near 0), or --from/--to for a series."
        ),
    ]
    if rec["in_eclipse"]:
        lines += [
            "",
            prose(
                f"In the penumbra the sun sensors read {rec['illumination']:.1%} of full "
                "sunlight: the same noise on a weaker signal, so the Sun vector's sigma grows "
                "by the inverse of that fraction and its weight in the SVD drops."
            ),
        ]
    show(lines)


# --- time series --------------------------------------------------------------------------

CSV_HEADER = (
    "time_utc,jd,in_eclipse,trusted,error_deg,sigma_x_deg,sigma_y_deg,sigma_z_deg,"
    "sigma_max_deg,nees,q_est_x,q_est_y,q_est_z,q_est_w"
)


def _series(element_set, start, stop, step_s, csv, seed, options, json_output):
    """The chain at every step from --from to --to, chunk by chunk.

    Nothing grows with the output: each chunk's CSV rows and JSON epochs are written as it is
    computed (to a temporary file, renamed at the end, or held for stdout), and only the
    columns the summary needs (26 bytes an epoch) and the table's sampled rows are kept.
    """
    import contextlib

    import numpy as np

    from adcs_cli.cli.igrf import check_igrf_span
    from adcs_cli.cli.tle import check_after_launch, check_propagated
    from adcs_cli.core import determine
    from adcs_cli.core.julian import UtcJD
    from adcs_cli.core.propagate import Propagator

    if start is None or stop is None:
        raise AdcsInputError("a time series needs both --from and --to")
    if csv == "-" and json_output:
        raise AdcsInputError("--csv - and --json both write to stdout: give --csv a file name")
    t0, t1 = common.parse_time(start, option="from"), common.parse_time(stop, option="to")
    if not t1 > t0:
        raise AdcsInputError("--to must be after --from")
    check_after_launch(element_set, t0, option="from")
    check_igrf_span(t0, option="from")
    check_igrf_span(t1, option="to")
    # The span from the datetimes, exact to the microsecond (a JD difference is not). The count
    # stays a float until checked: a tiny --step makes it overflow to infinity.
    with np.errstate(over="ignore"):
        count = np.floor(np.float64((t1 - t0).total_seconds()) / np.float64(step_s) + 1e-9) + 1
    if not (np.isfinite(count) and count <= MAX_SERIES_EPOCHS):
        size = f"{count:,.0f}" if np.isfinite(count) else "too many"
        raise AdcsInputError(
            f"the series has {size} epochs, more than {MAX_SERIES_EPOCHS:,}: use a larger --step"
        )
    n = int(count)
    # t0 + k step, in seconds from the two-part start: exact to the microsecond at every epoch.
    jd = UtcJD.from_datetime(t0).plus_seconds(np.arange(n) * step_s)
    propagator = Propagator(element_set.line1, element_set.line2, name=element_set.name)
    # The span's ends first: an SGP4 error or a runaway position there is an error before
    # anything is written, and the stale-TLE warning is given once, for the whole span (each
    # chunk would repeat it).
    ends = propagator.teme(jd[[0, -1]])
    check_propagated(element_set, ends.r_km, ends.minutes_since_epoch)
    sink = _SeriesSink(n, time_unit=_time_unit(jd))
    with contextlib.ExitStack() as outputs:
        if csv is not None:
            sink.csv = outputs.enter_context(common.output_file(csv, option="csv"))
            sink.csv.write(CSV_HEADER + "\n")
        if json_output:
            sink.json = outputs.enter_context(common.stdout_when_done())
            sink.json.write(
                f'{{"satellite": {common.json_text(element_set.name)}, "satnum": '
                f'{element_set.satnum}, "csv": {common.json_text(csv)}, "epochs": ['
            )
        chunks = determine.run_series(propagator, jd, rng=np.random.default_rng(seed), **options)
        columns = _run_series_with_progress(chunks, n, on_chunk=sink.write)
        summary = determine.summarize(
            columns["error_deg"],
            columns["sigma_max_deg"],
            columns["in_eclipse"],
            columns["trusted"],
            columns["nees"],
            columns["decision_wrong"],
        )
        if json_output:
            sink.json.write(f'], "summary": {common.json_text(_summary_dict(summary))}}}\n')
    if not json_output and csv != "-":
        _teach_series(element_set, sink.rows, n, summary, csv, step_s)


def _run_series_with_progress(chunks, n, on_chunk=None):
    """Run the chunks, handing each to ``on_chunk(chain, nees)``; a progress bar appears on a
    terminal once it takes over a second. Returns the columns the summary needs."""
    import time

    import numpy as np

    from adcs_cli.core import determine

    keys = ("in_eclipse", "trusted", "error_deg", "sigma_max_deg", "nees", "decision_wrong")
    parts = {k: [] for k in keys}
    started, done, progress, task = time.perf_counter(), 0, None, None
    try:
        for chain in chunks:
            nees = determine.nees(chain)
            parts["in_eclipse"].append(chain.in_eclipse)
            parts["trusted"].append(chain.trusted)
            parts["error_deg"].append(chain.error_deg)
            parts["sigma_max_deg"].append(chain.sigma_max_deg)
            parts["nees"].append(nees)
            parts["decision_wrong"].append(chain.eclipse_decision_wrong)
            if on_chunk is not None:
                on_chunk(chain, nees)
            done += chain.jd_utc.size
            if progress is None and time.perf_counter() - started > 1.0 and done < n:
                progress, task = _start_progress(n)
            if progress is not None:
                progress.update(task, completed=done)
    finally:
        if progress is not None:
            progress.stop()
    return {k: np.concatenate(v) for k, v in parts.items()}


def _start_progress(n):
    """A progress bar on stderr, only if stderr is a terminal (a pipe would get its newline)."""
    if not common.stderr_is_terminal():
        return None, None
    from rich.console import Console
    from rich.progress import Progress

    progress = Progress(console=Console(stderr=True), transient=True)
    progress.start()
    return progress, progress.add_task("attitude chain", total=n)


class _SeriesSink:
    """Where each chunk of a series goes: CSV rows, JSON epochs, the table's sampled rows."""

    def __init__(self, n, *, time_unit):
        import math

        self.time_unit = time_unit
        self.every = max(1, math.ceil(n / TABLE_ROWS))
        self.rows = []  # (time_utc, in_eclipse, error_deg, sigma_max_deg, trusted)
        self.csv = None
        self.json = None
        self.first_index = 0

    def write(self, chain, nees):
        times = _iso_times(chain.jd_utc, self.time_unit)
        if self.csv is not None:
            self.csv.write(_csv_rows(chain, nees, times))
        if self.json is not None:
            self.json.write((", " if self.first_index else "") + _json_epochs(chain, times))
        size = chain.jd_utc.size
        for i in range((-self.first_index) % self.every, size, self.every):
            self.rows.append(
                (
                    str(times[i]),
                    bool(chain.in_eclipse[i]),
                    float(chain.error_deg[i]),
                    float(chain.sigma_max_deg[i]),
                    bool(chain.trusted[i]),
                )
            )
        self.first_index += size


def _time_unit(jd):
    """ "ms", or "us" when a time has finer digits (an input such as 12:00:00.123456, a TLE
    epoch, a --step of 0.0005 s): decided once for a whole series, so every row has the same
    precision and no time loses its digits."""
    import numpy as np

    whole_ms = np.all(jd.to_datetime64().astype(np.int64) % 1000 == 0)
    return "ms" if whole_ms else "us"


def _iso_times(jd, unit=None):
    """ISO UTC text of many two-part dates at once (no Python loop), to ``unit``."""
    import numpy as np

    unit = _time_unit(jd) if unit is None else unit
    return np.datetime_as_string(jd.to_datetime64(), unit=unit)


def _csv_rows(chain, nees, times):
    """The CSV rows of one chunk (with their line ends); empty fields where a value is missing."""
    import numpy as np

    numbers = np.column_stack(
        [chain.error_deg, chain.sigma_deg, chain.sigma_max_deg, nees, chain.q_est_xyzw]
    )
    text_numbers = csv_numbers(numbers)
    rows = np.column_stack(
        [
            times,
            np.char.mod("%.8f", chain.jd_utc.jd),
            np.where(chain.in_eclipse, "1", "0"),
            np.where(chain.trusted, "1", "0"),
            text_numbers,
        ]
    )
    return "".join(",".join(r) + "\n" for r in rows.tolist())


def csv_numbers(numbers, spec="%.6f"):
    """Numbers as CSV text, an empty field where a value is missing (NaN)."""
    import numpy as np

    text = np.char.mod(spec, numbers)
    text[~np.isfinite(numbers)] = ""
    return text


def _json_epochs(chain, times):
    """The epochs of one chunk as JSON objects, comma-separated (no brackets)."""
    import numpy as np

    def number(x):
        return None if not np.isfinite(x) else float(x)

    return ", ".join(
        common.json_text(
            {
                "time_utc": t,
                "in_eclipse": bool(e),
                "trusted": bool(tr),
                "error_deg": number(err),
                "sigma_max_deg": number(s),
            }
        )
        for t, e, tr, err, s in zip(
            times.tolist(),
            chain.in_eclipse,
            chain.trusted,
            chain.error_deg,
            chain.sigma_max_deg,
            strict=True,
        )
    )


def _summary_dict(summary):
    import dataclasses

    return dataclasses.asdict(summary)


def _teach_series(element_set, rows, n, summary, csv, step_s):
    import math

    from adcs_cli.cli.teaching import prose, show

    every = max(1, math.ceil(n / TABLE_ROWS))
    name = common.user_text(element_set.name or f"satellite {element_set.satnum}")
    shown_note = ""
    if every > 1:
        where = f"; all of them in {common.user_text(csv)}" if csv else ""
        shown_note = f" (one row in {every:,} shown{where})"
    lines = [
        prose(
            f"[bold]Attitude chain over time[/bold] for {name} ({element_set.satnum}): "
            f"{n:,} epochs every {step_s:g} s{shown_note}"
        ),
        "",
        f"{'time_utc':<24} {'eclipse':>7} {'error_deg':>10} {'sigma_max':>10} {'trusted':>8}",
    ]
    for time_utc, in_eclipse, err, sigma_max, trusted in rows:
        lines.append(
            f"{time_utc:<24} {'yes' if in_eclipse else '':>7} "
            f"{'-' if math.isnan(err) else f'{err:.3f}':>10} "
            f"{'-' if math.isnan(sigma_max) else f'{sigma_max:.3f}':>10} "
            f"{'yes' if trusted else 'no':>8}"
        )
    s = summary
    lines += [
        "",
        f"epochs {s.epochs:,}: in eclipse {s.eclipse_epochs:,}, trusted {s.trusted_epochs:,}",
    ]
    if s.epochs > s.eclipse_epochs and math.isfinite(s.error_mean_deg):
        lines += [
            prose(
                f"error (sunlit): mean {s.error_mean_deg:.3f}, rms {s.error_rms_deg:.3f}, "
                f"95 % {s.error_p95_deg:.3f}, max {s.error_max_deg:.3f} deg; median largest "
                f"1-sigma {s.sigma_max_median_deg:.3f} deg"
            ),
            prose(
                f"NEES mean {s.nees_mean:.2f} (3 means the covariance of eq. 23 matches the "
                "simulated sensor noise)"
            ),
        ]
    else:
        lines.append(
            prose(
                "error, 1-sigma and NEES: none, no epoch of the series had a solution (all in "
                "eclipse): try a longer span"
            )
        )
    lines.append(f"onboard eclipse decisions wrong: {s.eclipse_decision_errors:,} of {s.epochs:,}")
    if csv:
        # A path is one token: never wrapped (a long one overflows the line instead).
        lines.append(f"wrote {common.user_text(csv)}")
    show(lines)
