"""``adcs budget``: the error budget of the attitude chain, source by source.

The chain runs over a span with a tumbling truth: once with every error source off (the sensor
noise alone), once with each source alone at its realistic value, once with all together
(:mod:`adcs_cli.core.budget`). The table ranks the sources; ``--igrf-degrees`` adds the onboard
IGRF degree study. Only typer at the top; numpy, the core, astropy and matplotlib inside.
"""

import re

import typer

from adcs_cli.cli import common
from adcs_cli.cli.common import JSON_HELP, guarded
from adcs_cli.core.errors import AdcsInputError

DEFAULT_SAT = "AAUSAT3"  # as adcs determine
MAX_DEGREES = 13
_DURATION = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*([smhd]?)\s*$")
_SECONDS = {"": 1.0, "s": 1.0, "m": 60.0, "h": 3600.0, "d": 86400.0}
EXTRA_INSTALL = 'pip install ".[validate]"'
NEES_TEXT = (
    "NEES: the mean of dtheta^T P^-1 dtheta, with P the covariance of eq. (23). It is 3 while P "
    "describes the error; P knows the sensor noise only, so a source that adds an error P does "
    "not know of (a bias, albedo, a wrong response curve) pushes it above 3."
)


# A module-level option (ruff B008): typer reads the list option from the default.
SET_OPTION = typer.Option(
    None, "--set", metavar="NAME=VALUE", help="Change a source's value (repeatable)."
)


def register(app):
    """Add ``adcs budget`` to the main app."""
    app.command("budget")(budget_command)


@guarded
def budget_command(
    tle: str = typer.Option(None, "--tle", help="TLE file ('-' for stdin); default: bundled."),
    sat: str = typer.Option(
        None, "--sat", help=f"Satellite name or number; default {DEFAULT_SAT} (bundled), or first."
    ),
    start: str = typer.Option(None, "--from", help="Start (UTC, ISO 8601); default: TLE epoch."),
    span: str = typer.Option(
        "1d", "--span", metavar="DURATION", help="Length: 1d, 6h, 90m, 600s (at most 30 days)."
    ),
    step_s: str = typer.Option("10", "--step", metavar="SECONDS", help="Step, seconds."),
    truth: str = typer.Option(
        "tumble", "--truth", help="True attitude: tumble|fixed|nadir (default tumble)."
    ),
    tumble_deg_s: str = typer.Option(
        None, "--tumble-deg-s", metavar="DEG_S", help="Rate of the tumble, deg/s (1)."
    ),
    model: str = typer.Option(
        "conical", "--model", help="The world's shadow: conical|cylindrical (default conical)."
    ),
    seed: int = typer.Option(0, "--seed", help="Seed of the noise and the sensor faults (>= 0)."),
    settings: list[str] = SET_OPTION,
    only: str = typer.Option(None, "--only", metavar="NAME", help="Run this source only."),
    igrf_degrees: str = typer.Option(
        None, "--igrf-degrees", metavar="N,N,...", help="Also study these onboard IGRF degrees."
    ),
    csv: str = typer.Option(None, "--csv", help="Per-epoch errors of every run ('-': stdout)."),
    plot: str = typer.Option(None, "--plot", metavar="FILE.png", help="Error distributions."),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """The error budget: what limits the attitude accuracy, source by source.

    The chain (thesis Figure 12) over a span, with a tumbling truth: once with every error
    source off (the sensor noise alone), once with each source alone at its realistic value
    (sensor faults, Earth albedo, the orbit's error, the true Sun, the onboard IGRF degree and
    clock), once with all together. Per row: the attitude error (rms, 95 %, max), the mean
    NEES, the fraction trusted and the fraction of wrong eclipse decisions; the ranking, and
    each value's source. The world's Sun is ERFA's epv00 in the sun_ephemeris row when the
    [validate] extra (astropy) is installed. --set NAME=VALUE takes a row's name (or
    sun_noise, mag_noise: the noise every row has); --csv - writes only the CSV to stdout.

    Examples: adcs budget --span 6h --step 60 ;
    adcs budget --span 6h --step 60 --only albedo --set albedo=0.4 --json ;
    adcs budget --only igrf_degree --span 6h --step 60 --igrf-degrees 4,8,13
    """
    import numpy as np

    from adcs_cli.cli.determine import _world_truth
    from adcs_cli.cli.eclipse import parse_model
    from adcs_cli.cli.tle import load_one
    from adcs_cli.core import budget, onboard
    from adcs_cli.core.julian import UtcJD
    from adcs_cli.core.propagate import Propagator

    if seed < 0:
        raise AdcsInputError(f"--seed must be an integer >= 0, got {seed}")
    if csv == "-" and json_output:
        raise AdcsInputError("--csv - and --json both write to stdout: give --csv a file name")
    values = _parse_settings(settings or [])
    if only is not None:
        only = budget.source_named(only.strip()).name
    degrees = _parse_degrees(igrf_degrees) if igrf_degrees is not None else None
    span_s = _parse_duration(span)
    step = _parse_number(step_s, option="step")
    if plot is not None:
        _require_matplotlib()
        _check_output_path(plot, option="plot")
    if csv not in (None, "-"):
        _check_output_path(csv, option="csv")
    element_set = load_one(tle, DEFAULT_SAT if (tle is None and sat is None) else sat)
    propagator = Propagator(element_set.line1, element_set.line2, name=element_set.name)
    t0 = (
        propagator.epoch
        if start is None
        else UtcJD.from_datetime(common.parse_time(start, option="from"))
    )
    try:
        jd = budget.epochs(t0, span_s=span_s, step_s=step)
    except budget.BudgetInputError as exc:
        raise AdcsInputError(f"--span/--step: {exc}") from None
    base_world = _world_truth(truth, tumble_deg_s, _default_attitude(), attitude_given=False)
    base_world = _with_model(base_world, parse_model(model))
    base_world, base_onboard = budget.configure(
        {k: v for k, v in values.items() if k in budget.BASELINE}, base_world=base_world
    )
    erfa_sun, unavailable = _erfa_sun()
    rows, skipped = budget.plan(values=values, only=only, available=unavailable)
    propagator.teme(jd[np.array([0, -1])])  # the stale-TLE warning once, and SGP4's errors first
    result = _run_with_progress(
        lambda progress: budget.run(
            propagator, jd, rows, seed=seed, base_world=base_world, base_onboard=base_onboard,
            erfa_sun=erfa_sun, skipped=skipped, progress=progress,
        )
    )  # fmt: skip
    degree_rows = None
    if degrees is not None:
        degree_rows = budget.degree_table(
            propagator, jd, degrees, base_world=base_world, base_onboard=onboard.Onboard()
        )
    record = _record(result, element_set, step, seed, degree_rows, values)
    if plot is not None:
        _plot(plot, result, element_set)
    if csv is not None:
        _write_csv(csv, result)
        if csv == "-":
            return
    if json_output:
        common.print_json(record | {"csv": csv, "plot": plot})
    else:
        _teach(record, result, csv, plot)


# --- parsing ------------------------------------------------------------------------------


def _parse_number(text, *, option):
    """One finite number of ``--OPTION``."""
    return common.parse_numbers(text, option=option, count=1, what="number")[0]


def _parse_duration(text):
    """``--span``: a number with an optional unit s, m, h or d (seconds without one)."""
    match = _DURATION.match(str(text))
    if not match:
        raise AdcsInputError(f"--span: {text!r} is not a duration; write it as 1d, 6h, 90m or 600s")
    return float(match.group(1)) * _SECONDS[match.group(2)]


def _parse_settings(items):
    """``--set NAME=VALUE`` (repeatable): {name: checked value}; the last of a name wins."""
    from adcs_cli.core import budget

    values = {}
    for item in items:
        name, equals, text = str(item).partition("=")
        name, text = name.strip(), text.strip()
        if not equals or not name or not text:
            raise AdcsInputError(f"--set: expected NAME=VALUE, got {item!r}")
        try:
            if name == "sun_ephemeris":
                value = text
            else:
                value = common.parse_numbers(text, option=f"set {name}", count=1, what="value")[0]
            values[name] = budget.check_setting(name, value)
        except AdcsInputError as exc:
            message = str(exc).removeprefix(f"--set {name}: ")
            raise AdcsInputError(f"--set {name}={text}: {message}") from None
    return values


def _parse_degrees(text):
    """``--igrf-degrees``: distinct integers from 1 to 13, comma-separated."""
    parts = [p.strip() for p in str(text).split(",")]
    if not 1 <= len(parts) <= MAX_DEGREES:
        raise AdcsInputError(f"--igrf-degrees: give 1 to {MAX_DEGREES} degrees, got {len(parts)}")
    degrees = []
    for part in parts:
        if not re.fullmatch(r"[0-9]{1,2}", part) or not 1 <= int(part) <= 13:
            raise AdcsInputError(
                f"--igrf-degrees: {part!r} is not a degree; IGRF-14 has degrees 1 to 13"
            )
        if int(part) not in degrees:
            degrees.append(int(part))
    return sorted(degrees)


def _check_output_path(path, *, option):
    """A file we can write later: its folder exists and it is not a folder itself."""
    import pathlib

    target = pathlib.Path(path)
    if target.is_dir():
        raise AdcsInputError(f"--{option}: {path} is a directory")
    if not target.parent.exists():
        raise AdcsInputError(f"--{option}: the folder {target.parent} does not exist")


def _default_attitude():
    from adcs_cli.core.determine import true_attitude

    return true_attitude()


def _with_model(world_config, model):
    import dataclasses

    return dataclasses.replace(world_config, eclipse_model=model)


# --- the optional extra -------------------------------------------------------------------


def _erfa_sun():
    """The world's Sun from ERFA when astropy is installed: (function, {}), else (None, why).

    astropy's ``get_sun`` (ERFA epv00 with light time and annual aberration: the apparent
    geocentric Sun, like the almanac's) precessed to the mean equator and equinox of J2000,
    in km. The satellite's own aberration (7.5 km/s, 5") is left out on both sides.
    """
    import importlib.util

    if importlib.util.find_spec("astropy") is None:
        return None, {"sun_ephemeris": f"needs the optional package astropy: {EXTRA_INSTALL}"}

    def sun_j2000_km(jd_utc):
        from astropy.coordinates import PrecessedGeocentric, get_sun
        from astropy.time import Time
        from astropy.utils import iers

        from adcs_cli.cli.validate_reference import _utc_warnings_explained

        with iers.conf.set_temp("auto_download", False), _utc_warnings_explained():
            t = Time(jd_utc.day, jd_utc.fraction, format="jd", scale="utc")
            sun = get_sun(t).transform_to(
                PrecessedGeocentric(equinox=Time("J2000", scale="tt"), obstime=t)
            )
            return sun.cartesian.xyz.to_value("km").T

    return sun_j2000_km, {}


def _require_matplotlib():
    import importlib.util

    from adcs_cli.cli.validate_reference import MissingExtraError

    if importlib.util.find_spec("matplotlib") is None:
        raise MissingExtraError(f"--plot needs the optional package matplotlib: {EXTRA_INSTALL}")


# --- running ------------------------------------------------------------------------------


def _run_with_progress(run):
    """``run(progress)``, with a progress bar on stderr once it takes over a second."""
    import time

    from adcs_cli.cli.determine import _start_progress

    started = time.perf_counter()
    state = {"bar": None, "task": None}

    def progress(done, total):
        if state["bar"] is None and time.perf_counter() - started > 1.0 and done < total:
            state["bar"], state["task"] = _start_progress(total)
        if state["bar"] is not None:
            state["bar"].update(state["task"], completed=done)

    try:
        return run(progress)
    finally:
        if state["bar"] is not None:
            state["bar"].stop()


# --- the record ---------------------------------------------------------------------------


def _setting_text(source, value):
    if source == "none":
        return "-"
    if source == "all":
        return "together"
    from adcs_cli.core import budget

    unit = budget.source_named(source).unit
    unit = "" if unit in ("fraction", "I_max") else unit  # plain numbers: fractions of I_max
    shown = value if isinstance(value, str) else f"{value:.4g}"
    return f"{shown} {unit}".strip()


def _row_record(row):
    from adcs_cli.core import budget

    known = row.source not in ("none", "all")
    value = row.settings.get(row.source) if known else (row.settings or None)
    source = budget.source_named(row.source) if known else None
    honest = bool(row.nees_mean <= budget.NEES_HONEST_LIMIT) if row.solved_epochs else None
    return {
        "source": row.source,
        "side": source.side if source else None,
        "setting": _setting_text(row.source, value),
        "value": value,
        "unit": source.unit if source else None,
        "what": source.what if source else None,
        "value_source": source.source if source else None,
        "error_rms_deg": row.error_rms_deg,
        "error_p95_deg": row.error_p95_deg,
        "error_max_deg": row.error_max_deg,
        "nees_mean": row.nees_mean,
        "covariance_describes_error": honest,
        "trusted_fraction": row.trusted_fraction,
        "eclipse_decision_error_fraction": row.eclipse_decision_error_fraction,
        "solved_fraction": row.solved_epochs / row.epochs if row.epochs else None,
        "added_rms_deg": row.added_rms_deg,
    }


def _record(result, element_set, step_s, seed, degree_rows, values):
    from adcs_cli.cli.determine import _iso_times
    from adcs_cli.core import budget

    jd = result.jd_utc
    times = _iso_times(jd[[0, -1]])
    truth = result.world.truth
    ephemeris = "sun_ephemeris" not in result.skipped and any(
        r.settings.get("sun_ephemeris") == "erfa" for r in result.rows
    )
    return {
        "satellite": element_set.name,
        "satnum": element_set.satnum,
        "rows": [_row_record(r) for r in result.rows],
        "ranking": [r.source for r in result.rows[1:-1]],
        "dominant": result.dominant,
        "span": {
            "from": str(times[0]),
            "to": str(times[1]),
            "duration_s": round(float(jd[-1].seconds_since(jd[0])), 6),
            "epochs": int(jd.size),
        },
        "step_s": step_s,
        "seed": seed,
        "truth": {
            "mode": truth.mode,
            "rate_deg_s": truth.rate_deg_s if truth.mode == "tumble" else None,
        },  # fmt: skip
        "eclipse_model": result.world.eclipse_model,
        "world_sun": "almanac, and ERFA epv00 (apparent) in the sun_ephemeris and all rows"
        if ephemeris
        else "almanac",  # fmt: skip
        "baseline": {
            "sun_noise": result.world.sun_sensor.noise_sigma,
            "mag_noise_nT": result.world.magnetometer.noise_sigma_nT,
        },
        "nees_limit": budget.NEES_HONEST_LIMIT,
        "skipped": [{"source": k, "reason": v} for k, v in result.skipped.items()],
        "settings": values,
        "igrf_degrees": None if degree_rows is None else [d._asdict() for d in degree_rows],
    }


# --- outputs ------------------------------------------------------------------------------


def _write_csv(path, result):
    """Every run's per-epoch errors, one line per run and epoch, written run by run through
    the same writer as ``adcs determine --csv`` (whole or not at all; ``-`` is stdout)."""
    import numpy as np

    from adcs_cli.cli.determine import _iso_times, csv_numbers

    times = _iso_times(result.jd_utc)
    with common.output_file(path, option="csv") as out:
        out.write("source,time_utc,error_deg,nees,trusted,onboard_dark,eclipse_decision_wrong\n")
        for row in result.rows:
            c = result.columns[row.source]
            block = np.column_stack(
                [
                    np.full(times.shape, row.source),
                    times,
                    csv_numbers(np.column_stack([c["error_deg"], c["nees"]])),
                    np.where(c["trusted"], "1", "0"),
                    np.where(c["lit"], "0", "1"),
                    np.where(c["wrong"], "1", "0"),
                ]
            )
            out.write("".join(",".join(r) + "\n" for r in block.tolist()))


def _plot(path, result, element_set):
    """The error distribution of each row: its cumulative fraction against the error (log)."""
    import os
    import pathlib
    import tempfile

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    figure, axes = plt.subplots(figsize=(9, 5.5))
    for row in result.rows:
        e = np.sort(result.columns[row.source]["error_deg"])
        e = e[np.isfinite(e)]
        if not e.size:
            continue
        style = {"none": ("k", 2.2), "all": ("r", 2.2)}.get(row.source, (None, 1.2))
        label = f"{row.source} (rms {row.error_rms_deg:.2f} deg)"
        fraction = np.arange(1, e.size + 1) / e.size
        axes.plot(np.maximum(e, 1e-4), fraction, color=style[0], linewidth=style[1], label=label)
    axes.set_xscale("log")
    axes.set_xlabel("attitude error, deg")
    axes.set_ylabel("fraction of the solved epochs")
    axes.axhline(0.95, color="0.6", linewidth=0.8, linestyle="--")
    axes.set_title(f"Error budget, {element_set.name}: each source alone, then all")
    axes.legend(fontsize=7, loc="lower right")
    axes.grid(True, which="both", alpha=0.3)
    target = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".png")
    os.close(fd)
    try:
        figure.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
        os.replace(tmp, target)
    except OSError as exc:
        raise AdcsInputError(f"--plot: cannot write {path}: {exc.strerror}") from None
    finally:
        plt.close(figure)
        if os.path.exists(tmp):
            os.unlink(tmp)


def _fmt(value, spec):
    import math

    return "-" if value is None or not math.isfinite(value) else format(value, spec)


def _teach(rec, result, csv, plot):
    from rich.markup import escape

    from adcs_cli.cli.teaching import prose, show, unbroken
    from adcs_cli.core import budget

    span = rec["span"]
    truth = rec["truth"]
    moving = (
        f"tumbling at {truth['rate_deg_s']:g} deg/s" if truth["mode"] == "tumble"
        else {"fixed": "fixed in j2000", "nadir": "nadir-pointing"}[truth["mode"]]
    )  # fmt: skip
    lines = [
        prose(
            f"[bold]Error budget[/bold] for {escape(str(rec['satellite']))} ({rec['satnum']}): "
            f"{span['epochs']:,} epochs every {rec['step_s']:g} s from {span['from']} UTC "
            f"({span['duration_s'] / 3600:g} h), truth {moving}, {rec['eclipse_model']} "
            f"shadow, seed {rec['seed']}"
        ),
        "",
        prose(
            "World (truth): IGRF-14 to degree 13, the almanac Sun, SGP4 of the TLE, sensor "
            f"noise {rec['baseline']['sun_noise']:g} I_max and "
            f"{rec['baseline']['mag_noise_nT']:g} nT; each row adds its source. Onboard: the "
            "thesis' models (almanac Sun, IGRF-14, the TLE as it is), deciding eclipse and "
            "weights from the readings."
        ),
        prose(
            f"error = angle of {unbroken('A_true A_est^T')}; adds = sqrt(rms^2 - rms_none^2), "
            "what the source adds to the noise alone (independent errors add in squares)."
        ),
        "",
        f"{'source':<17}{'setting':>10}{'rms':>7}{'p95':>7}{'max':>7}{'NEES':>8}"
        f"{'trusted':>8}{'ecl.wrong':>10}{'adds':>6}",
        f"{'':<17}{'':>10}{'deg':>7}{'deg':>7}{'deg':>7}{'':>8}{'':>8}{'':>10}{'deg':>6}",
    ]
    for row in rec["rows"]:
        name = "none (noise)" if row["source"] == "none" else row["source"]
        lines.append(
            f"{name:<17}{row['setting'][:10]:>10}{_fmt(row['error_rms_deg'], '.3f'):>7}"
            f"{_fmt(row['error_p95_deg'], '.3f'):>7}{_fmt(row['error_max_deg'], '.2f'):>7}"
            f"{_fmt(row['nees_mean'], '.2f'):>8}{_fmt(row['trusted_fraction'], '.3f'):>8}"
            f"{_fmt(row['eclipse_decision_error_fraction'], '.5f'):>10}"
            f"{_fmt(row['added_rms_deg'], '.2f'):>6}"
        )
    lines.append("")
    if not rec["rows"][0]["solved_fraction"]:
        lines.append(
            prose(
                "No epoch had a solution: the satellite decided it was dark at every one (in "
                "the Earth's shadow). Choose a longer --span or another --from."
            )
        )
    if rec["dominant"]:
        top = rec["rows"][1]
        none = rec["rows"][0]
        lines.append(
            prose(
                f"[bold]Dominant: {top['source']}[/bold] ({escape(top['what'])}, "
                f"{top['setting']}): {top['error_rms_deg']:.2f} deg rms, against "
                f"{none['error_rms_deg']:.2f} deg for the sensor noise alone."
            )
        )
        lines.append(prose(f"Ranking (rms, largest first): {', '.join(rec['ranking'])}."))
    dishonest = [
        f"{r['source']} ({r['nees_mean']:.1f})"
        for r in rec["rows"][1:]
        if r["covariance_describes_error"] is False
    ]
    lines += ["", prose(NEES_TEXT)]
    if dishonest:
        lines.append(
            prose(
                f"Above {budget.NEES_HONEST_LIMIT:g} here: {', '.join(dishonest)}. There the "
                "covariance of eq. (23) stops describing the real error, and a filter or a "
                "trust rule that believes it is overconfident. Calibrate the source, or add it "
                "to the sigmas."
            )
        )
    else:
        lines.append(prose("Every row stays near 3: the covariance describes the error here."))
    wrong = [r for r in rec["rows"] if r["eclipse_decision_error_fraction"]]
    lines.append(
        prose(
            "Eclipse decisions (|d| at most 5 sigma of the reading noise = dark): "
            + (
                "wrong in "
                + ", ".join(
                    f"{r['source']} {r['eclipse_decision_error_fraction']:.2%}" for r in wrong
                )
                if wrong
                else "never wrong here"
            )
            + "."
        )
    )
    for skipped in rec["skipped"]:
        lines.append(prose(f"Not run: {skipped['source']}: {escape(skipped['reason'])}", hang=2))
    lines += ["", "[bold]Where the values come from[/bold]"]
    for row in rec["rows"][1:-1]:
        origin = row["value_source"]
        lines.append(
            prose(
                f"  {row['source']} = {row['setting']} ({row['side']}): {escape(row['what'])}. "
                f"{escape(origin[:1].upper() + origin[1:])}.",
                hang=4,
            )
        )
    if rec["igrf_degrees"] is not None:
        lines += ["", *_degree_lines(rec["igrf_degrees"])]
    if csv:
        lines.append(f"wrote {escape(csv)}")
    if plot:
        lines.append(f"wrote {escape(plot)}")
    show(lines)


def _degree_lines(degrees):
    from adcs_cli.cli.teaching import prose

    lines = [
        prose(
            "[bold]The onboard IGRF degree[/bold] (against the world's degree 13, along the "
            "orbit; attitude error of the truncation alone, noise-free sensors; memory of the "
            "float32 port, as adcs float32):"
        ),
        f"{'degree':>6}{'field rms':>11}{'field max':>11}{'att. rms':>10}{'att. max':>10}"
        f"{'coeff. B':>10}{'flash B':>9}{'RAM B':>7}",
        f"{'':>6}{'nT':>11}{'nT':>11}{'deg':>10}{'deg':>10}",
    ]
    for d in degrees:
        lines.append(
            f"{d['degree']:>6}{d['field_error_rms_nT']:>11.1f}{d['field_error_max_nT']:>11.1f}"
            f"{d['error_rms_deg']:>10.3f}{d['error_max_deg']:>10.3f}"
            f"{d['coefficient_bytes']:>10}{d['flash_bytes']:>9}{d['ram_bytes']:>7}"
        )
    lines.append(
        prose(
            "Every degree fits the STM32F303 many times over (512 KB flash, 64 KB RAM): choose "
            "the degree by accuracy, where its attitude error is small beside the noise row's."
        )
    )
    return lines
