"""``adcs filter``: the attitude through eclipse, with a gyro and a multiplicative Kalman filter.

The run (:mod:`adcs_cli.core.filtering`): the world's truth and gyro, the satellite's sensors,
its SVD solution and its MEKF over a span, chunk by chunk. The teaching text shows the filter's
setup (state, covariance, noises and where each default comes from, the steps in words and
formulas from :data:`adcs_cli.lessons.FILTER_STEPS`), a sampled table over time with the
SVD-only error beside the filter's, the eclipses, and the summary. Only typer at the top.
"""

import typer

from adcs_cli.cli import common
from adcs_cli.cli.common import JSON_HELP, guarded
from adcs_cli.core.errors import AdcsInputError, shown

DEFAULT_SAT = "AAUSAT3"  # as adcs determine
DEFAULT_SPAN_H = 6.0
TITLE = "The attitude through eclipse: a gyro and a multiplicative Kalman filter"
TABLE_ROWS = 24
ECLIPSE_ROWS = 8
# Bounds of the gyro options (input is bounded): far beyond any MEMS or fibre-optic gyro.
MAX_ARW_DEG_SQRT_H = 100.0
MAX_RRW_DEG_H_SQRT_H = 1e5
MAX_BIAS_DEG_S = 100.0
MAX_LSB_DEG_S = 10.0
MAX_RANGE_DEG_S = 10000.0
MAX_INERTIA_KG_M2 = 1e6
# What each core setting is called on the command line (for the core's errors).
OPTION_OF_SETTING = {
    "gyro_hz": "--gyro-hz",
    "vector_hz": "--vector-hz",
    "span": "--from/--to",
    "rate": "--rate-deg-s",
    "inertia": "--inertia-kg-m2",
    "truth": "--truth",
    "range": "--range-deg-s",
    "seed": "--seed",
}
CSV_COLUMNS = (
    "time_utc",
    *(f"q_true_{c}" for c in "xyzw"),
    *(f"q_est_{c}" for c in "xyzw"),
    *(f"cov_{i}{j}" for i in "123" for j in "123"),
    "in_eclipse",
    "error_deg",
    "svd_error_deg",
    # beyond the contract's columns: what the table shows
    "onboard_dark",
    "usable",
    "sigma_deg",
    "nees",
    "nis_sun",
    "nis_mag",
    "svd_trusted",
)


def register(app):
    """Add ``adcs filter`` to the main app."""
    app.command("filter")(filter_command)


@guarded
def filter_command(
    tle: str = typer.Option(None, "--tle", help="TLE file ('-' for stdin); default: bundled."),
    sat: str = typer.Option(
        None, "--sat", help=f"Satellite name or number; default {DEFAULT_SAT} (bundled), or first."
    ),
    start: str = typer.Option(None, "--from", help="Start (UTC, ISO 8601); default: TLE epoch."),
    stop: str = typer.Option(None, "--to", help="End (UTC); default: six hours after --from."),
    gyro_hz: str = typer.Option("10", "--gyro-hz", metavar="HZ", help="Gyro sample rate, Hz."),
    vector_hz: str = typer.Option(
        "1", "--vector-hz", metavar="HZ", help="Sun and field rate, Hz (divides the gyro's)."
    ),
    arw: str = typer.Option(
        None, "--arw-deg-sqrt-h", metavar="ARW", help="Angle random walk, deg/sqrt(h) (2)."
    ),
    rrw: str = typer.Option(
        None, "--rrw-deg-h-sqrt-h", metavar="RRW", help="Rate random walk, deg/h/sqrt(h) (82.8)."
    ),
    bias: str = typer.Option(
        None, "--bias-deg-s", metavar="DEG_S", help="Turn-on bias, deg/s, 1-sigma per axis (3)."
    ),
    lsb: str = typer.Option(
        None, "--lsb-deg-s", metavar="DEG_S", help="ADC step of the gyro, deg/s (0.05; 0: none)."
    ),
    gyro_range: str = typer.Option(
        None,
        "--range-deg-s",
        metavar="DEG_S",
        help="Gyro range, +- deg/s (300); defaults: ADIS16405.",
    ),
    truth: str = typer.Option(
        "nadir", "--truth", help="True motion: fixed|tumble|nadir|rigid (torque-free)."
    ),
    rate: str = typer.Option(
        None, "--rate-deg-s", metavar="X,Y,Z", help="Body rate of tumble (or rigid's start), deg/s."
    ),
    inertia: str = typer.Option(
        None,
        "--inertia-kg-m2",
        metavar="I1,I2,I3",
        help="Moments of inertia of rigid, kg m^2 (3U).",
    ),
    seed: str = typer.Option("0", "--seed", metavar="N", help="Seed of all noise (>= 0)."),
    csv: str = typer.Option(
        None, "--csv", help="Write every vector epoch to this CSV file ('-': stdout)."
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """The attitude through eclipse: a gyro and a multiplicative Kalman filter (MEKF).

    In eclipse the SVD has no Sun vector and no answer. A gyro carries the attitude instead:
    the MEKF (Lefferts, Markley & Shuster 1982; Markley & Crassidis 2014, sec. 6.2) starts
    from the first trusted SVD solution, propagates with the gyro (Farrenkopf's model, the
    ADIS16405 by default) and updates with the Sun and the field. The run simulates the world
    (truth, gyro, sensors) and the satellite (its eclipse decision, its SVD, its filter) over
    a span, and compares the filter with the SVD alone: the error in sunlight and in eclipse,
    NEES and NIS, the usable fraction, the bias. AAUSAT3 (the default) has no eclipse near
    its TLE epoch; the ISS does.

    Examples: adcs filter --sat ISS --to 2008-09-20T14:00 --gyro-hz 1 ;
    adcs filter --sat ISS --gyro-hz 1 --json ;
    adcs filter --sat ISS --truth tumble --to 2008-09-20T14:00 --csv run.csv
    """
    from adcs_cli.cli.determine import _parse_seed

    seed = _parse_seed(seed)
    if csv == "-" and json_output:
        raise AdcsInputError("--csv - and --json both write to stdout: give --csv a file name")
    config = _config(gyro_hz, vector_hz, (arw, rrw, bias, lsb, gyro_range), truth, rate, inertia,
                     seed)  # fmt: skip
    run = _prepare(tle, sat, start, stop, config)
    results = _run(run, csv, json_output)
    if json_output:
        common.print_json(_record(run, results))
    elif csv != "-":
        _teach(run, results, csv)


# --- parsing ------------------------------------------------------------------------------


def _rate_hz(text, option):
    """A sample rate: a positive number of Hz (0 and negatives are no rate)."""
    from adcs_cli.core import filtering

    value = common.parse_float(text, option=option, high=filtering.MAX_GYRO_HZ, unit="Hz")
    if not value > 0.0:
        raise AdcsInputError(
            f"--{option}: {value:g} Hz is not a rate: give a positive number of Hz"
        )
    return value


def _gyro(texts):
    """The gyro of the options, the ADIS16405 where an option is not given."""
    import dataclasses

    import numpy as np

    from adcs_cli.core import gyro

    arw, rrw, bias, lsb, gyro_range = texts
    default = gyro.GyroSpec()
    spec = {}
    if arw is not None:
        value = common.parse_float(arw, option="arw-deg-sqrt-h", low=0.0, high=MAX_ARW_DEG_SQRT_H)
        spec["sigma_v_rad_sqrt_s"] = float(gyro.sigma_v_from_arw(value))
    if rrw is not None:
        value = common.parse_float(
            rrw, option="rrw-deg-h-sqrt-h", low=0.0, high=MAX_RRW_DEG_H_SQRT_H
        )
        spec["sigma_u_rad_s_sqrt_s"] = float(sigma_u_from_rrw(value))
    if bias is not None:
        value = common.parse_float(bias, option="bias-deg-s", low=0.0, high=MAX_BIAS_DEG_S)
        spec["initial_bias_sigma_rad_s"] = float(np.deg2rad(value))
    if lsb is not None:
        value = common.parse_float(lsb, option="lsb-deg-s", low=0.0, high=MAX_LSB_DEG_S)
        spec["lsb_rad_s"] = float(np.deg2rad(value))
    if gyro_range is not None:
        value = common.parse_float(gyro_range, option="range-deg-s", high=MAX_RANGE_DEG_S)
        if not value > 0.0:
            raise AdcsInputError(f"--range-deg-s: the range must be positive, got {value:g}")
        spec["range_rad_s"] = float(np.deg2rad(value))
    return dataclasses.replace(default, **spec), set(spec)


def sigma_u_from_rrw(rrw_deg_h_sqrt_h):
    """sigma_u in rad/s^(3/2) from a rate random walk in deg/h/sqrt(h) (= deg/h^1.5)."""
    import numpy as np

    return np.deg2rad(rrw_deg_h_sqrt_h) / 3600.0**1.5


def rrw_from_sigma_u(sigma_u_rad_s_sqrt_s):
    """The rate random walk in deg/h/sqrt(h) of sigma_u in rad/s^(3/2)."""
    import numpy as np

    return np.rad2deg(sigma_u_rad_s_sqrt_s) * 3600.0**1.5


def _truth(truth, rate, inertia):
    """``--truth``, ``--rate-deg-s`` and ``--inertia-kg-m2``: a :class:`filtering.Truth`."""
    from adcs_cli.core import filtering

    mode = str(truth).strip().lower()
    if mode not in filtering.TRUTH_PROFILES:
        raise AdcsInputError(
            f"--truth: {shown(truth)} is not a truth profile; expected one of "
            f"{', '.join(filtering.TRUTH_PROFILES)}"
        )
    options = {"mode": mode}
    if rate is not None:
        if mode not in ("tumble", "rigid"):
            raise AdcsInputError("--rate-deg-s needs --truth tumble or --truth rigid")
        options["rate_body_deg_s"] = tuple(common.parse_vector(rate, option="rate-deg-s",
                                                               nonzero=False))  # fmt: skip
    if inertia is not None:
        if mode != "rigid":
            raise AdcsInputError("--inertia-kg-m2 needs --truth rigid")
        moments = common.parse_numbers(inertia, option="inertia-kg-m2", count=3)
        for value in moments:
            if not 0.0 < value <= MAX_INERTIA_KG_M2:
                raise AdcsInputError(
                    f"--inertia-kg-m2: each moment must be above 0 and at most "
                    f"{MAX_INERTIA_KG_M2:g} kg m^2, got {value:g}"
                )
        options["inertia_kg_m2"] = tuple(moments)
    return filtering.Truth(**options)


def _config(gyro_hz, vector_hz, gyro_texts, truth, rate, inertia, seed):
    """The run's :class:`filtering.Config`, every option checked and named in its errors."""
    from adcs_cli.core import filtering

    g_hz = _rate_hz(gyro_hz, "gyro-hz")
    v_hz = _rate_hz(vector_hz, "vector-hz")
    spec, given = _gyro(gyro_texts)
    with _NamedOptions():
        profile = _truth(truth, rate, inertia)
        config = filtering.Config(gyro_hz=g_hz, vector_hz=v_hz, gyro=spec, truth=profile, seed=seed)
    return _Options(config, given, rate is not None, inertia is not None)


class _Options:
    """The config and which of its gyro settings the user gave (the rest are defaults)."""

    def __init__(self, config, gyro_given, rate_given, inertia_given):
        self.config = config
        self.gyro_given = gyro_given
        self.rate_given = rate_given
        self.inertia_given = inertia_given


class _NamedOptions:
    """Prefix the core's run errors with the option they concern."""

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        from adcs_cli.core.filtering import FilterRunError

        if isinstance(exc, FilterRunError) and exc.setting in OPTION_OF_SETTING:
            option = OPTION_OF_SETTING[exc.setting]
            if exc.setting == "range":
                option = "--rate-deg-s/--range-deg-s"
            raise AdcsInputError(f"{option}: {exc}") from None
        return False


# --- the run ------------------------------------------------------------------------------


class _Run:
    """What the run is: the satellite, its propagator, the span and the options."""

    def __init__(self, element_set, propagator, run_span, options):
        self.element_set = element_set
        self.propagator = propagator
        self.span = run_span
        self.options = options
        self.config = options.config


def _prepare(tle, sat, start, stop, options):
    """The TLE, the span from --from/--to, and their checks (before anything is computed)."""
    import numpy as np

    from adcs_cli.cli.igrf import check_igrf_span
    from adcs_cli.cli.tle import check_after_launch, check_propagated, load_one
    from adcs_cli.core import filtering
    from adcs_cli.core.julian import UtcJD
    from adcs_cli.core.propagate import Propagator

    element_set = load_one(tle, DEFAULT_SAT if (tle is None and sat is None) else sat)
    propagator = Propagator(element_set.line1, element_set.line2, name=element_set.name)
    t0 = None if start is None else common.parse_time(start, option="from")
    t1 = None if stop is None else common.parse_time(stop, option="to")
    first = propagator.epoch if t0 is None else UtcJD.from_datetime(t0)
    if t1 is None:
        duration_s = DEFAULT_SPAN_H * 3600.0
    else:
        duration_s = float(UtcJD.from_datetime(t1).seconds_since(first))
        if not duration_s > 0.0:
            raise AdcsInputError(
                "--to must be after --from (or after the TLE epoch without --from)"
            )
    with _NamedOptions():
        run_span = filtering.span(first, duration_s, options.config)
    for moment, option in ((t0, "from"), (t1, "to")):
        if moment is not None:
            check_igrf_span(moment, option=option)
    if t0 is not None:
        check_after_launch(element_set, t0, option="from")
    ends = first.plus_seconds(np.array([0.0, run_span.duration_s]))
    check_igrf_span(ends[1].to_datetime(), option="to")
    teme = propagator.teme(ends)  # SGP4's errors, and the stale-TLE warning once, first
    check_propagated(element_set, teme.r_km, teme.minutes_since_epoch)
    return _Run(element_set, propagator, run_span, options)


class _Results:
    """What the run leaves for the text and the JSON: the summary and the sampled rows."""

    def __init__(self, summary, rows, every, first_bias_true_rad_s):
        self.summary = summary
        self.rows = rows
        self.every = every
        self.first_bias_true_rad_s = first_bias_true_rad_s


def _run(run, csv, json_output):
    """Run the chunks: the CSV streamed (whole or nothing), the summary and table gathered."""
    import contextlib
    import math

    from adcs_cli.core import filtering

    m = run.span.vector_epochs
    every = max(1, math.ceil(m / TABLE_ROWS))
    totals, rows, index, first_bias = filtering.Totals(), [], 0, None
    unit = _time_unit(run)
    with contextlib.ExitStack() as outputs:
        out = None
        if csv is not None:
            out = outputs.enter_context(common.output_file(csv, option="csv"))
            out.write(",".join(CSV_COLUMNS) + "\n")
        chunks = filtering.run(run.propagator, run.span, run.config)
        for epochs in _with_progress(chunks, run.span):
            times = _iso_times(epochs.jd_utc, unit)
            if out is not None:
                out.write(_csv_rows(epochs, times))
            if first_bias is None:
                first_bias = epochs.bias_true_rad_s[0]
            for i in range((-index) % every, epochs.t_s.size, every):
                rows.append(_row(epochs, i, str(times[i]), totals.first_estimate_s))
            index += epochs.t_s.size
            totals.add(epochs)
    return _Results(totals.summary(), rows, every, first_bias)


def _with_progress(chunks, run_span):
    """The chunks, with a progress bar on a terminal once the run takes over a second."""
    import time

    from adcs_cli.cli.determine import _start_progress

    started, done, bar, task = time.perf_counter(), 0, None, None
    total = run_span.vector_epochs
    try:
        for epochs in chunks:
            yield epochs
            done += epochs.t_s.size
            if bar is None and time.perf_counter() - started > 1.0 and done < total:
                bar, task = _start_progress(total)
            if bar is not None:
                bar.update(task, completed=done)
    finally:
        if bar is not None:
            bar.stop()


def _time_unit(run):
    """Milliseconds, or microseconds when the start or the vector step has finer digits."""
    import numpy as np

    vector_dt_us = run.span.vector_step / run.span.gyro_hz * 1e6
    start_us = int(run.span.start.to_datetime64().astype(np.int64))
    fine = start_us % 1000 != 0 or abs(vector_dt_us / 1000 - round(vector_dt_us / 1000)) > 1e-6
    return "us" if fine else "ms"


def _iso_times(jd, unit):
    from adcs_cli.cli.determine import _iso_times as iso

    return iso(jd, unit)


def _csv_rows(e, times):
    """The CSV rows of one chunk; empty fields where a value is missing (before the start)."""
    import numpy as np

    from adcs_cli.cli.determine import csv_numbers

    def flag(values):
        return np.where(values, "1", "0")

    m = e.t_s.size
    columns = [
        times,
        csv_numbers(e.q_true_xyzw, "%.9f"),
        csv_numbers(e.q_est_xyzw, "%.9f"),
        csv_numbers(e.P_att_rad2.reshape(m, 9), "%.6e"),
        flag(e.in_eclipse),
        csv_numbers(np.column_stack([e.error_deg, e.svd_error_deg]), "%.6f"),
        flag(e.onboard_dark),
        flag(e.usable),
        csv_numbers(np.column_stack([e.sigma_deg, e.nees, e.nis_sun, e.nis_mag]), "%.6f"),
        flag(e.svd_trusted),
    ]
    rows = np.column_stack([c.reshape(m, -1) for c in columns])
    return "".join(",".join(r) + "\n" for r in rows.tolist())


def _row(e, i, time_utc, first_estimate_s):
    """One sampled row of the table: the epoch's values as plain Python numbers."""
    return {
        "time_utc": time_utc,
        "t_s": float(e.t_s[i]),
        "in_eclipse": bool(e.in_eclipse[i]),
        "onboard_dark": bool(e.onboard_dark[i]),
        "error_deg": float(e.error_deg[i]),
        "sigma3_deg": 3.0 * float(e.sigma_deg[i]),
        "nis_sun": float(e.nis_sun[i]),
        "nis_mag": float(e.nis_mag[i]),
        "svd_error_deg": float(e.svd_error_deg[i]),
        "svd_trusted": bool(e.svd_trusted[i]),
        "note": _note(e, i, first_estimate_s),
    }


def _note(e, i, first_estimate_s):
    """What happened to the filter at epoch i, in a word or two.

    ``first_estimate_s``: when the filter first started before this chunk (NaN: not yet).
    """
    import math

    if not e.active[i]:
        return "waiting"
    if e.started[i]:
        first = math.isnan(first_estimate_s) and i == int(e.active.argmax())
        return "started" if first else "restarted"
    if e.diverged[i]:
        return "diverged"
    if e.sun_rejected[i] or e.mag_rejected[i]:
        return "outlier"
    if e.in_eclipse[i] != e.onboard_dark[i]:
        return "decided " + ("dark" if e.onboard_dark[i] else "lit")
    return ""


# --- the record ---------------------------------------------------------------------------


def _deg_h(values_rad_s):
    import numpy as np

    return [float(v) for v in np.rad2deg(np.asarray(values_rad_s)) * 3600.0]


def _record(run, results):
    """The contract's keys (cli-contract.md) and the run's settings beside them."""
    import numpy as np

    from adcs_cli.core import gyro

    s, c, g = results.summary, run.config, run.config.gyro
    vector_dt = run.span.vector_step / run.span.gyro_hz
    ends = run.span.start.plus_seconds(np.array([0.0, run.span.duration_s]))
    times = _iso_times(ends, _time_unit(run))
    return {
        "satellite": run.element_set.name,
        "satnum": run.element_set.satnum,
        "from": str(times[0]),
        "to": str(times[1]),
        "duration_s": run.span.duration_s,
        "gyro_hz": c.gyro_hz,
        "vector_hz": c.vector_hz,
        "gyro_samples": run.span.gyro_samples,
        "vector_epochs": s.epochs,
        "eclipse_epochs": s.eclipse_epochs,
        "onboard_dark_epochs": s.dark_epochs,
        "truth": _truth_record(c.truth),
        "seed": c.seed,
        "gyro": {  # in the options' units, to 12 digits (the round trip through rad)
            "arw_deg_sqrt_h": _digits(np.rad2deg(g.sigma_v_rad_sqrt_s) * 60.0),
            "rrw_deg_h_sqrt_h": _digits(rrw_from_sigma_u(g.sigma_u_rad_s_sqrt_s)),
            "initial_bias_sigma_deg_s": _digits(np.rad2deg(g.initial_bias_sigma_rad_s)),
            "lsb_deg_s": _digits(np.rad2deg(g.lsb_rad_s)),
            "range_deg_s": _digits(np.rad2deg(g.range_rad_s)),
            "sigma_v_rad_sqrt_s": g.sigma_v_rad_sqrt_s,
            "sigma_u_rad_s_sqrt_s": g.sigma_u_rad_s_sqrt_s,
            "filter_sigma_v_rad_sqrt_s": gyro.effective_sigma_v(g, c.gyro_dt_s),
        },
        "error_rms_deg": s.error_rms_deg,
        "error_max_deg": s.error_max_deg,
        "error_rms_eclipse_deg": s.error_rms_eclipse_deg,
        "error_max_eclipse_deg": s.error_max_eclipse_deg,
        "svd_error_rms_deg": s.svd_error_rms_deg,
        "svd_error_max_deg": s.svd_error_max_deg,
        "nees_mean": s.nees_mean,
        "nis_mean": s.nis_mean,
        "nis_mean_sun": s.nis_mean_sun,
        "nis_mean_mag": s.nis_mean_mag,
        "inside_3sigma_fraction": s.inside_3sigma_fraction,
        "inside_3sigma_eclipse_fraction": s.inside_3sigma_eclipse_fraction,
        "usable_fraction_svd": s.usable_fraction_svd,
        "usable_fraction_filter": s.usable_fraction_filter,
        "first_estimate_s": s.first_estimate_s,
        "bias_true_deg_h": _deg_h(s.bias_true_rad_s),
        "bias_est_deg_h": _deg_h(s.bias_est_rad_s),
        "bias_sigma_deg_h": _deg_h(s.bias_sigma_rad_s),
        "reinitialisations": s.reinitialisations,
        "outliers_rejected": s.outliers_rejected,
        "eclipses": [_eclipse_record(run, e, vector_dt) for e in s.eclipses],
    }


def _digits(value):
    return float(f"{float(value):.12g}")


def _truth_record(truth):
    return {
        "mode": truth.mode,
        "rate_deg_s": list(truth.rate_body_deg_s) if truth.mode in ("tumble", "rigid") else None,
        "inertia_kg_m2": list(truth.inertia_kg_m2) if truth.mode == "rigid" else None,
    }


def _eclipse_record(run, eclipse, vector_dt):
    import numpy as np

    ends = run.span.start.plus_seconds(np.array([eclipse.start_s, eclipse.end_s + vector_dt]))
    times = _iso_times(ends, _time_unit(run))
    return {
        "start": str(times[0]),
        "end": str(times[1]),
        "duration_s": eclipse.duration_s(vector_dt),
        "complete": eclipse.complete,
        "error_max_deg": eclipse.error_max_deg,
        "sigma3_max_deg": 3.0 * eclipse.sigma_max_deg,
    }


# --- the teaching text --------------------------------------------------------------------


def _fmt(value, spec):
    import math

    return "-" if value is None or not math.isfinite(value) else format(value, spec)


def _truth_text(truth):
    rate = ", ".join(f"{r:g}" for r in truth.rate_body_deg_s)
    if truth.mode == "tumble":
        return f"tumbling at ({rate}) deg/s about body x, y, z"
    if truth.mode == "rigid":
        moments = ", ".join(f"{m:.4g}" for m in truth.inertia_kg_m2)
        return f"a torque-free rigid body (moments {moments} kg m^2), from ({rate}) deg/s"
    return {"fixed": "fixed in j2000", "nadir": "nadir-pointing"}[truth.mode]


def _teach(run, results, csv):
    """The setup, the table over time, the eclipses and the summary, as teaching text."""
    from rich.markup import escape

    from adcs_cli import lessons
    from adcs_cli.cli.teaching import prose, show

    s, c = results.summary, run.config
    name = common.user_text(run.element_set.name or f"satellite {run.element_set.satnum}")
    record = _record(run, results)
    items = [
        prose(f"[bold]{TITLE}[/bold]"),
        prose(
            f"{name} ({run.element_set.satnum}) from {record['from']} to {record['to']} UTC "
            f"({run.span.duration_s / 3600:.4g} h); truth {escape(_truth_text(c.truth))}; gyro "
            f"{c.gyro_hz:g} Hz, vectors {c.vector_hz:g} Hz ({_every_text(c.vector_step)}); "
            f"seed {c.seed}."
        ),
        "",
        prose(escape(lessons.ONE_VECTOR_IS_NOT_ENOUGH)),
        "",
        *_setup_items(run, s),
        "",
        *_table_items(run, results, csv),
        "",
        *_eclipse_items(run, s),
        "",
        *_summary_items(run, results),
    ]
    if csv:
        items.append(f"wrote {common.user_text(csv)}")  # a display line: a path never wraps
    show(items)


def _every_text(step):
    return "at every gyro sample" if step == 1 else f"a vector epoch every {step} gyro samples"


def _source(given, default_text, option):
    return f"{option} (yours)" if given else default_text


def _setup_rows(run, s):
    """(setting, value, where it comes from) of the filter's setup table."""
    import numpy as np

    from adcs_cli.core import gyro as gyro_model

    c, g, given = run.config, run.config.gyro, run.options.gyro_given
    sigma_v = g.sigma_v_rad_sqrt_s
    sigma_u = g.sigma_u_rad_s_sqrt_s
    effective = gyro_model.effective_sigma_v(g, c.gyro_dt_s)
    sheet = "ADIS16405 data sheet"
    return [
        ("gyro rate", f"{c.gyro_hz:g} Hz, dt = {c.gyro_dt_s:g} s", "--gyro-hz"),
        (
            "ARW sigma_v",
            f"{np.rad2deg(sigma_v) * 60:.3g} deg/sqrt(h) = {sigma_v:.3e} rad/sqrt(s)",
            _source(
                "sigma_v_rad_sqrt_s" in given, f"{sheet}: angle random walk", "--arw-deg-sqrt-h"
            ),
        ),  # fmt: skip
        (
            "RRW sigma_u",
            f"{rrw_from_sigma_u(sigma_u):.3g} deg/h/sqrt(h) = {sigma_u:.3e} rad/s^1.5",
            _source(
                "sigma_u_rad_s_sqrt_s" in given,
                f"{sheet}: bias stability {gyro_model.ADIS16405_BIAS_STABILITY_DEG_S:g} deg/s, "
                f"taken as reached at {gyro_model.BIAS_STABILITY_TIME_S:g} s (assumed): "
                "sigma_u = B sqrt(3 / tau)",
                "--rrw-deg-h-sqrt-h",
            ),
        ),
        (
            "turn-on bias",
            f"{np.rad2deg(g.initial_bias_sigma_rad_s):g} deg/s 1-sigma per axis",
            _source(
                "initial_bias_sigma_rad_s" in given, f"{sheet}: initial bias error", "--bias-deg-s"
            ),
        ),  # fmt: skip
        (
            "ADC step",
            f"{np.rad2deg(g.lsb_rad_s):g} deg/s",
            _source("lsb_rad_s" in given, f"{sheet}: 14 bits at +-300 deg/s", "--lsb-deg-s"),
        ),
        (
            "range",
            f"+-{np.rad2deg(g.range_rad_s):g} deg/s",
            _source("range_rad_s" in given, f"{sheet}: dynamic range", "--range-deg-s"),
        ),
        (
            "filter's ARW",
            f"{effective:.3e} rad/sqrt(s)",
            "sqrt(sigma_v^2 + lsb^2 dt / 12): the ADC's rounding added as white noise",
        ),
        (
            "Sun sigma",
            f"{_fmt(s.sigma_sun_mean_deg, '.3f')} deg (mean, lit epochs)",
            "reading noise 1 % of I_max over the measured |d| (onboard.py)",
        ),
        (
            "field sigma",
            f"{_fmt(s.sigma_mag_mean_deg, '.3f')} deg (mean)",
            "HMC5983 noise 200 nT per axis over |B| (sensors.py)",
        ),
    ]


def _setup_items(run, s):
    from rich.markup import escape

    from adcs_cli import lessons
    from adcs_cli.cli.teaching import prose

    settings = run.config.settings
    items = [
        prose(
            "[bold]The filter's setup[/bold] (the MEKF of Lefferts, Markley & Shuster 1982; "
            "Markley & Crassidis 2014, sec. 6.2)"
        ),
        "  state       q (A(q) = A_body_from_eci) and the gyro bias beta, rad/s",
        escape("  error state x = (dtheta, dbeta),  A_true = (I - [dtheta x]) A(q)"),
        "  covariance  P, 6x6 over x; its 3x3 attitude block is eq. (23)'s P",
    ]
    for setting, value, source in _setup_rows(run, s):
        items += [escape(f"  {setting:<14}{value}"), prose(escape(source), indent=16)]
    values = {
        "gate": f"{settings.gate_nis:.1f}",
        "bound": f"{settings.divergence_nis:.2f}",
        "patience": f"{settings.divergence_patience}",
        "rejections": f"{settings.max_rejections}",
        "bias_sigma": f"{settings.initial_bias_sigma_rad_s:.3g} rad/s",
    }
    for step in lessons.FILTER_STEPS:
        items += [
            "",
            prose(f"[bold]{step.name}[/bold] ({escape(step.source)}). {escape(step.words)}"),
        ]
        items += [escape("    " + formula.format(**values)) for formula in step.formulas]
    return items


def _shadow_text(row):
    return "yes" if row["in_eclipse"] else ""


def _table_items(run, results, csv):
    from rich.table import Table

    from adcs_cli.cli.teaching import prose

    m = run.span.vector_epochs
    shown = ""
    if results.every > 1:
        where = f"; all of them in {common.user_text(csv)}" if csv else ""
        shown = f" (one row in {results.every:,} shown{where})"
    table = Table(box=None, pad_edge=False, show_edge=False, padding=(0, 1, 0, 0))
    for title, justify in (
        ("time_utc", "left"),
        ("eclipse", "left"),
        ("error\ndeg", "right"),
        ("3-sigma\ndeg", "right"),
        ("NIS\nSun", "right"),
        ("NIS\nfield", "right"),
        ("SVD\ndeg", "right"),
        ("note", "left"),
    ):
        table.add_column(title, justify=justify, no_wrap=True)
    same_day = len({r["time_utc"][:10] for r in results.rows}) == 1
    for r in results.rows:
        when = r["time_utc"][11:19] if same_day else r["time_utc"][5:16].replace("T", " ")
        svd = _fmt(r["svd_error_deg"], ".3f") + ("" if r["svd_trusted"] else "?")
        table.add_row(
            when,
            _shadow_text(r),
            _fmt(r["error_deg"], ".3f"),
            _fmt(r["sigma3_deg"], ".3f"),
            _fmt(r["nis_sun"], ".2f"),
            _fmt(r["nis_mag"], ".2f"),
            "-" if svd == "-?" else svd,
            r["note"],
        )
    return [
        prose(
            f"[bold]Over time[/bold]: {m:,} vector epochs{shown}. error and 3-sigma are the "
            "filter's (3-sigma = 3 sqrt(trace P), which the error angle stays below in 99.9 % "
            "of the epochs of a consistent filter), NIS its innovations (2 on average), SVD the "
            "SVD alone at the same epoch."
        ),
        table,
        "SVD ? = not trusted (the trust rule of adcs determine); - = no value.",
    ]


def _eclipse_items(run, s):
    from adcs_cli.cli.teaching import prose, unbroken

    vector_dt = run.span.vector_step / run.span.gyro_hz
    if not s.eclipses:
        return [
            prose(
                "[bold]Eclipses[/bold]: none in this span, so the Sun is always in view and the "
                "filter never has to coast. Try --sat ISS, or find a span with one: "
                + unbroken("adcs eclipse --sat NAME --from T1 --to T2")
                + "."
            )
        ]
    items = [
        prose(
            f"[bold]Eclipses[/bold] in the span: {len(s.eclipses)} (the world's shadow; the "
            "filter has only the field there)."
        ),
        f"  {'entry (UTC)':<24}{'min':>7}{'error max':>11}{'3-sigma max':>13}  whole",
        f"  {'':<24}{'':>7}{'deg':>11}{'deg':>13}",
    ]
    for e in s.eclipses[:ECLIPSE_ROWS]:
        record = _eclipse_record(run, e, vector_dt)
        items.append(
            f"  {record['start'][:23]:<24}{e.duration_s(vector_dt) / 60:>7.1f}"
            f"{_fmt(e.error_max_deg, '.3f'):>11}{_fmt(3 * e.sigma_max_deg, '.3f'):>13}"
            f"  {'yes' if e.complete else 'no'}"
        )
    if len(s.eclipses) > ECLIPSE_ROWS:
        items.append(f"  ... and {len(s.eclipses) - ECLIPSE_ROWS} more (all of them in --json).")
    items.append("whole: its entry and exit both lie inside the span.")
    return items


def _percent(fraction):
    return _fmt(100 * fraction, ".1f") + " %" if fraction == fraction else "-"


def _summary_items(run, results):
    import math

    import numpy as np

    from adcs_cli.cli.teaching import prose

    s = results.summary
    lines = [
        f"{'':<22}{'filter, sunlit':>16}{'filter, eclipse':>17}{'SVD only':>11}",
        f"  {'error rms, deg':<20}{_fmt(s.error_rms_deg, '.3f'):>16}"
        f"{_fmt(s.error_rms_eclipse_deg, '.3f'):>17}{_fmt(s.svd_error_rms_deg, '.3f'):>11}",
        f"  {'error max, deg':<20}{_fmt(s.error_max_deg, '.3f'):>16}"
        f"{_fmt(s.error_max_eclipse_deg, '.3f'):>17}{_fmt(s.svd_error_max_deg, '.3f'):>11}",
        f"  {'usable epochs':<20}{_percent(s.usable_fraction_filter):>16}"
        f"{'':>17}{_percent(s.usable_fraction_svd):>11}",
    ]
    true_bias, est_bias = _deg_h(s.bias_true_rad_s), _deg_h(s.bias_est_rad_s)
    sigma_bias = _deg_h(s.bias_sigma_rad_s)

    def triple(values, spec="+.1f"):
        return "(" + ", ".join(_fmt(v, spec) for v in values) + ")"

    items = [
        prose(
            f"[bold]Summary[/bold] over {s.epochs:,} vector epochs, {s.eclipse_epochs:,} of "
            "them in eclipse. The error is the angle of A_true A_est^T; the SVD has no value in "
            "eclipse, and usable means trusted (SVD) or started and healthy (filter)."
        ),
        *lines,
    ]
    inside = _percent(s.inside_3sigma_fraction) + " of the epochs"
    if math.isfinite(s.inside_3sigma_eclipse_fraction):
        inside += f", {_percent(s.inside_3sigma_eclipse_fraction)} in eclipse"
    for line in (
        f"  NEES mean {_fmt(s.nees_mean, '.2f')} over {s.nees_epochs:,} epochs (3 if P "
        "describes the error)",
        f"  error inside the 3-sigma ellipsoid: {inside}",
        f"  NIS mean {_fmt(s.nis_mean, '.2f')} over {s.nis_updates:,} updates: Sun "
        f"{_fmt(s.nis_mean_sun, '.2f')}, field {_fmt(s.nis_mean_mag, '.2f')} (2 if consistent)",
        f"  gyro bias, deg/h  true     {triple(true_bias)}",
        f"                    filter   {triple(est_bias)}",
        f"                    1-sigma  {triple(sigma_bias, '.1f')}",
        f"  re-initialisations {s.reinitialisations}, outliers rejected "
        f"{s.outliers_rejected}, first estimate after {_fmt(s.first_estimate_s, ',.0f')} s",
    ):
        items.append(line)
    items += ["", prose(_meaning(run, results))]
    first_bias = results.first_bias_true_rad_s
    if first_bias is not None:
        turned_on = triple(np.rad2deg(first_bias), "+.3f")
        items.append(
            prose(f"The gyro's true turn-on bias here was {turned_on} deg/s (drawn with --seed).")
        )
    return items


def _meaning(run, results):
    """What the summary means, in a few sentences that follow the numbers."""
    import math

    s = results.summary
    words = []
    if math.isfinite(s.error_rms_deg) and math.isfinite(s.svd_error_rms_deg):
        words.append(
            f"Meaning: in sunlight the filter's error ({s.error_rms_deg:.2f} deg rms) is "
            f"{s.svd_error_rms_deg / s.error_rms_deg:.1f} times smaller than the SVD's alone "
            f"({s.svd_error_rms_deg:.2f} deg): through the gyro it averages many epochs."
        )
    if math.isfinite(s.error_max_eclipse_deg):
        words.append(
            f"In eclipse only the field is measured; the error about it grows, to "
            f"{s.error_max_eclipse_deg:.2f} deg at most here, and the filter's 3-sigma grows "
            "with it; after the exit the Sun brings both down within a few updates."
        )
    words.append(
        f"The filter has an attitude at {100 * s.usable_fraction_filter:.1f} % of the epochs, "
        f"the SVD alone at {100 * s.usable_fraction_svd:.1f} %."
    )
    if math.isnan(s.first_estimate_s):
        words.append(
            "The filter never started: no SVD solution in the span was trusted (in eclipse "
            "there is none). Give it a longer span, into the sunlight."
        )
    if math.isfinite(s.nees_mean) and s.nees_mean > 3.5:
        words.append(
            "The NEES is above 3: the filter is somewhat overconfident. The Sun vector's error "
            "is not white: the dark faces' noise is clipped at zero (a photocurrent is not "
            "negative), a small bias that moves slowly with the attitude. One SVD epoch does "
            "not see it; the filter, which averages many, does."
        )
    if s.reinitialisations:
        words.append(
            f"It diverged and restarted from the SVD {s.reinitialisations} time(s): the drift "
            "through an eclipse took it beyond what its linearisation holds (about 10 deg)."
        )
    words.append(
        "Try a better gyro (--rrw-deg-h-sqrt-h 10), a faster one (--gyro-hz 50), another "
        "--truth, or --csv FILE for every epoch."
    )
    return " ".join(words)
