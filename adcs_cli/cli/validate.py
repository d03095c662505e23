"""``adcs validate sun``: the thesis' Figure 13 reproduced, and what it really measured.

The thesis (ch. 4, Figure 13) compared its Sun vector with MATLAB's planetEphemeris, a J2000
ephemeris, on every day of a year and found 0.23-0.3 deg. This command redoes that comparison
against astropy/ERFA (:mod:`adcs_cli.cli.validate_reference`) with three curves. The reference is
the geometric Sun by default, as planetEphemeris returns it (no light time, no aberration);
``--reference apparent`` takes the Sun as seen, which is what the almanac formula gives (its
lambda includes the -20.5" of aberration), so that the comparison measures the formula alone.

1. ``thesis_listing``: the MATLAB listing as printed (eq. (9) with 1.95 for 1.915; of-date
   coordinates) against the ephemeris in ``j2000``, i.e. the thesis' own comparison. It gives
   0.24-0.30 deg in 2019, the figure's range. Against the ephemeris in ``mod`` the same listing
   is off by at most 0.035 deg: the 0.23-0.3 deg is the frame mismatch, not the formula.
2. ``mod``: the corrected formula (eqs. (8)-(11)) in mean-of-date against the ephemeris in
   mean-of-date. Against the apparent Sun: below 0.006 deg in 2019, inside the Almanac's stated
   0.01 deg; against the geometric Sun the 20.5" (0.0057 deg) of aberration comes on top: up to
   0.0102 deg, 0.0059 deg on average.
3. ``j2000``: the corrected formula precessed to J2000 (IAU 1976) against the ephemeris in
   J2000: the same as curve 2 to 1e-4 deg, which shows the precession step is right.

Why curve 1 is about 0.27 deg: the equinox precesses by 50.29"/yr (IAU 1976 general precession
in longitude, Lieske et al. 1977), and by 2019 that adds up to 19-20 yr x 50.29" = 0.265-0.279
deg between the of-date and the J2000 axes. The listing's 1.95 adds 0.035 deg x sin g on top
(g the mean anomaly), so the curve swings between about 0.24 and 0.30 deg over the year.

Only typer is imported at the top; numpy, the core, astropy and matplotlib are imported when
the command runs (astropy and matplotlib are the optional extra ``.[validate]``).
"""

import typer

from adcs_cli.cli.common import JSON_HELP, guarded, user_text

# ERFA's epv00, inside astropy's get_sun, is valid from 1900 to 2100 (it warns outside); the
# last day of 2100 would be outside, so the span stops at 2099.
YEAR_MIN, YEAR_MAX = 1900, 2099
# The Astronomical Almanac states the formula's 0.01 deg for 1950-2050 only.
ALMANAC_YEARS = (1950, 2050)
# The range the thesis reports in its Figure 13, deg.
THESIS_RANGE_DEG = (0.23, 0.3)
# IAU 1976 general precession in longitude, 5029.0966"/century (Lieske et al. 1977, A&A 58, 1).
PRECESSION_ARCSEC_PER_YEAR = 50.290966
# The listing's typo in eq. (9): 1.95 - 1.915 deg, the amplitude of its error in longitude.
TYPO_DEG = 1.95 - 1.915
# --reference: the Sun as it is (planetEphemeris, the thesis' reference) or as it is seen.
REFERENCES = ("geometric", "apparent")

# key: (number, short label for the table, label for --json, frame of the ephemeris)
CURVES = {
    "thesis_listing": (
        "1",
        "thesis listing (1.95)",
        "thesis listing as printed (1.95), of date",
        "j2000",
    ),
    "mod": ("2", "corrected, of date", "corrected formula, mean of date", "mod"),
    "j2000": ("3", "corrected, precessed", "corrected formula precessed to J2000", "j2000"),
}

validate_app = typer.Typer(
    help="Reproduce the thesis' validation against a high-precision ephemeris.\n\n"
    "Examples: adcs validate sun ; adcs validate sun --reference apparent ; "
    "adcs validate sun --year 2019 --plot figure13.png",
    no_args_is_help=True,
)


def register(app):
    """Add ``adcs validate`` (with ``sun``) to the main app."""
    app.add_typer(validate_app, name="validate")


@validate_app.command("sun")
@guarded
def sun_command(
    year: str = typer.Option("2019", "--year", help=f"UTC year, {YEAR_MIN} to {YEAR_MAX}."),
    reference: str = typer.Option(
        "geometric",
        "--reference",
        metavar="geometric|apparent",
        help="The ephemeris Sun: geometric (where it is; MATLAB's planetEphemeris, for Figure "
        '13) or apparent (where it is seen, 20.5" of aberration behind; like the almanac).',
    ),
    plot: str | None = typer.Option(
        None, "--plot", metavar="FILE.png", help="Also draw the three curves into a PNG file."
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """The thesis' Figure 13: almanac Sun vs astropy/ERFA on every day of a year (00:00 UTC).

    Three curves of the angle between the almanac Sun and astropy/ERFA's epv00 Sun (no
    download): 1 the thesis listing as printed (1.95, of date) against the ephemeris in J2000,
    as the thesis compared it; 2 the corrected formula in mean-of-date against the ephemeris in
    mean-of-date; 3 the corrected formula precessed to J2000 against the ephemeris in J2000.
    The reference is the geometric Sun (no light time, no aberration), as MATLAB's
    planetEphemeris returns it, unless --reference apparent: the Sun as seen, 20.5" behind
    (aberration), which is what the almanac's lambda is. Curve 1 is 0.24-0.30 deg, almost all
    of it precession since J2000; curves 2 and 3 stay below 0.006 deg against the apparent Sun
    and below 0.011 deg against the geometric one. Needs pip install ".\\[validate]"
    (astropy; matplotlib for --plot).

    JSON keys: year, days, time_of_day_utc, reference, reference_kind (geometric or apparent),
    curves (thesis_listing, mod, j2000, each with almanac, ephemeris_frame, min_deg, max_deg,
    mean_deg), breakdown (precession_deg: the almanac's mod-to-j2000 angle;
    thesis_listing_vs_mod: the listing against the ephemeris in mod, each with min_deg,
    max_deg, mean_deg), aberration_arcsec (the angle between the apparent and the geometric
    Sun: min_arcsec, max_arcsec, mean_arcsec), plot (path or null).

    Examples: adcs validate sun ; adcs validate sun --reference apparent --json ;
    adcs validate sun --year 2019 --plot figure13.png --json
    """
    year_number = parse_year(year)
    reference_kind = parse_reference(reference)
    plot_path = parse_plot_path(plot) if plot is not None else None
    from adcs_cli.cli import validate_reference

    validate_reference.require("astropy", *(["matplotlib"] if plot_path else []))
    if not ALMANAC_YEARS[0] <= year_number <= ALMANAC_YEARS[1]:
        import warnings

        warnings.warn(
            f"--year {year_number} is outside {ALMANAC_YEARS[0]}-{ALMANAC_YEARS[1]}, the span "
            "for which the Astronomical Almanac states the formula's 0.01 deg",
            stacklevel=2,
        )
    comparison = compare_year(year_number, reference=reference_kind)
    if plot_path is not None:
        write_plot(comparison, plot_path)
    if json_output:
        from adcs_cli.cli.common import print_json

        print_json(json_summary(comparison, plot_path))
    else:
        teach(comparison, plot_path)


# ---------------------------------------------------------------------------------------------
# Input


def parse_year(text):
    """``--year``: a whole number from YEAR_MIN to YEAR_MAX."""
    from adcs_cli.core.errors import AdcsInputError

    try:
        year = int(str(text).strip())
    except ValueError:
        raise AdcsInputError(f"--year: {text!r} is not a whole number (e.g. 2019)") from None
    if not YEAR_MIN <= year <= YEAR_MAX:
        raise AdcsInputError(
            f"--year: {year} is outside {YEAR_MIN}-{YEAR_MAX}, the span of the reference "
            "ephemeris (ERFA epv00, inside astropy's get_sun)"
        )
    return year


def parse_reference(text):
    """``--reference``: geometric or apparent."""
    from adcs_cli.core.errors import AdcsInputError

    kind = str(text).strip().lower()
    if kind not in REFERENCES:
        raise AdcsInputError(
            f"--reference: {text!r} is not one of {', '.join(REFERENCES)} (geometric: the Sun "
            "as MATLAB's planetEphemeris gives it; apparent: as it is seen)"
        )
    return kind


def parse_plot_path(text):
    """``--plot``: a ``.png`` path in a folder that exists (checked before any work)."""
    import pathlib

    from adcs_cli.core.errors import AdcsInputError

    path = pathlib.Path(text)
    if path.suffix.lower() != ".png":
        raise AdcsInputError(f"--plot: {text!r} must end in .png (the plot is a PNG image)")
    if path.is_dir():
        raise AdcsInputError(f"--plot: {text!r} is a folder, not a file name")
    folder = path.parent
    if not folder.is_dir():
        raise AdcsInputError(f"--plot: folder '{folder}' does not exist")
    return path


# ---------------------------------------------------------------------------------------------
# Computation


def compare_year(year, *, reference="geometric"):
    """Every day of ``year`` at 00:00 UTC: the three curves and the two parts of curve 1, deg.

    The curves are against the ``reference`` Sun (geometric or apparent). Also returned: the
    aberration (the angle between the two kinds of Sun) and curve 2 against the apparent Sun
    (the formula alone), for the teaching text.
    """
    import numpy as np

    from adcs_cli.cli.validate_reference import reference_suns
    from adcs_cli.core import sun
    from adcs_cli.core.julian import julian_date
    from adcs_cli.core.vectors import angle_deg

    first_jd = float(julian_date(year, 1, 1))
    days = int(round(float(julian_date(year + 1, 1, 1)) - first_jd))
    jd_utc = first_jd + np.arange(days, dtype=float)
    suns = reference_suns(jd_utc)
    reference_kind, reference = reference, suns[reference]
    listing_mod = sun.sun_thesis_listing(jd_utc).unit
    almanac_mod = sun.sun_position(jd_utc, frame="mod").unit
    almanac_j2000 = sun.sun_position(jd_utc, frame="j2000").unit
    curves_deg = {
        # The thesis' comparison: an of-date vector against a J2000 ephemeris.
        "thesis_listing": angle_deg(listing_mod, reference.unit_j2000),
        "mod": angle_deg(almanac_mod, reference.unit_mod),
        "j2000": angle_deg(almanac_j2000, reference.unit_j2000),
    }
    breakdown_deg = {
        "precession_deg": angle_deg(almanac_mod, almanac_j2000),
        "thesis_listing_vs_mod": angle_deg(listing_mod, reference.unit_mod),
    }
    return {
        "year": year,
        "reference": reference_kind,
        "day_of_year": np.arange(1, days + 1),
        "curves_deg": curves_deg,
        "breakdown_deg": breakdown_deg,
        "aberration_deg": angle_deg(suns["apparent"].unit_gcrs, suns["geometric"].unit_gcrs),
        "formula_vs_apparent_deg": angle_deg(almanac_mod, suns["apparent"].unit_mod),
    }


def _stats(angles_deg):
    return {
        "min_deg": float(angles_deg.min()),
        "max_deg": float(angles_deg.max()),
        "mean_deg": float(angles_deg.mean()),
    }


def json_summary(comparison, plot_path):
    """The ``--json`` object (keys listed in the command's help)."""
    from adcs_cli.cli.validate_reference import REFERENCE_KINDS

    curves = {}
    for key, (_, _, almanac, frame) in CURVES.items():
        curves[key] = {
            "almanac": almanac,
            "ephemeris_frame": frame,
            **_stats(comparison["curves_deg"][key]),
        }
    return {
        "year": comparison["year"],
        "days": len(comparison["day_of_year"]),
        "time_of_day_utc": "00:00:00",
        "reference": REFERENCE_KINDS[comparison["reference"]],
        "reference_kind": comparison["reference"],
        "curves": curves,
        "breakdown": {k: _stats(v) for k, v in comparison["breakdown_deg"].items()},
        "aberration_arcsec": {
            key.replace("_deg", "_arcsec"): value * 3600.0
            for key, value in _stats(comparison["aberration_deg"]).items()
        },
        "plot": None if plot_path is None else str(plot_path),
    }


# ---------------------------------------------------------------------------------------------
# Output


def write_plot(comparison, path):
    """Draw the curves into ``path`` (PNG, Agg), written to a temporary file and then renamed.

    Two panels with their own linear scales, because curve 1 (about 0.27 deg) would flatten
    curves 2 and 3 (below 0.006 deg) on a shared axis. The rename means that an error while
    drawing or writing never leaves half a file under the user's name.
    """
    import os

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from adcs_cli.core.errors import AdcsInputError

    day = comparison["day_of_year"]
    curves = comparison["curves_deg"]
    year = comparison["year"]
    figure = Figure(figsize=(9.0, 6.5), layout="constrained")
    FigureCanvasAgg(figure)  # the Agg renderer, without pyplot's global state
    top, bottom = figure.subplots(2, 1, sharex=True)
    top.axhspan(*THESIS_RANGE_DEG, color="0.9", label="range reported in the thesis' Figure 13")
    top.plot(day, curves["thesis_listing"], color="C3", label="1: thesis listing (1.95, of date)")
    top.plot(
        day,
        comparison["breakdown_deg"]["precession_deg"],
        color="0.4",
        linestyle="--",
        label="precession since J2000 (mod to j2000)",
    )
    top.set_ylabel("angle to ephemeris in J2000 (deg)")
    top.set_title(
        f"Almanac Sun vs the {comparison['reference']} Sun of astropy/ERFA, {year}, "
        "daily at 00:00 UTC"
    )
    top.legend(loc="upper right", fontsize="small")
    bottom.plot(day, curves["mod"], color="C0", label="2: corrected formula vs ephemeris in mod")
    bottom.plot(
        day,
        curves["j2000"],
        color="C2",
        linestyle=":",
        label="3: corrected formula precessed vs ephemeris in j2000",
    )
    if comparison["reference"] == "geometric":
        bottom.plot(
            day,
            comparison["aberration_deg"],
            color="0.6",
            linestyle="-.",
            label="aberration: apparent vs geometric Sun",
        )
    bottom.axhline(0.01, color="0.4", linestyle="--", label="Almanac's stated accuracy 0.01 deg")
    bottom.set_ylim(0.0, 0.012)
    bottom.set_ylabel("angle in the matching frame (deg)")
    bottom.set_xlabel(f"day of {year}")
    bottom.legend(loc="upper right", fontsize="small")
    # A hidden name beside the target, so that the final rename stays on one file system.
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(temporary, "xb") as stream:
            figure.savefig(stream, format="png", dpi=110)
        os.replace(temporary, path)
    except OSError as exc:
        raise AdcsInputError(f"--plot: cannot write '{path}': {exc.strerror}") from None
    finally:
        temporary.unlink(missing_ok=True)


def teach(comparison, plot_path):
    """The teaching text: the formulas, the table of the three curves, and why curve 1 is big."""
    from rich.table import Table

    from adcs_cli.cli.teaching import prose, show
    from adcs_cli.cli.validate_reference import REFERENCE_KINDS

    year = comparison["year"]
    curves = comparison["curves_deg"]
    days = len(comparison["day_of_year"])
    kind = comparison["reference"]
    aberration = _stats(comparison["aberration_deg"] * 3600.0)
    formula_alone = _stats(comparison["formula_vs_apparent_deg"])
    precession = _stats(comparison["breakdown_deg"]["precession_deg"])
    listing_mod = _stats(comparison["breakdown_deg"]["thesis_listing_vs_mod"])
    curve1 = _stats(curves["thesis_listing"])
    years_since_j2000 = abs(year + 0.5 - 2000.0)  # mid-year; before 2000 the sign flips
    expected_deg = PRECESSION_ARCSEC_PER_YEAR * years_since_j2000 / 3600.0

    table = Table(title=f"Angle between the almanac Sun and the ephemeris, {days} days of {year}")
    table.add_column("curve", no_wrap=True)
    table.add_column("almanac Sun")
    table.add_column("ephemeris", no_wrap=True)
    for name in ("min, deg", "max, deg", "mean, deg"):
        table.add_column(name, justify="right", no_wrap=True)
    for key, (number, almanac, _, frame) in CURVES.items():
        stats = _stats(curves[key])
        table.add_row(
            number,
            almanac,
            frame,
            f"{stats['min_deg']:.4f}",
            f"{stats['max_deg']:.4f}",
            f"{stats['mean_deg']:.4f}",
        )

    lines = [
        prose(
            f"[bold]The thesis' Figure 13 reproduced for {year}[/bold]: the almanac Sun "
            f"(thesis eqs. 8-11) against the {kind} Sun of astropy/ERFA epv00 (geocentric) "
            "on every day at 00:00 UTC"
        ),
        prose("reference: " + REFERENCE_KINDS[kind], hang=2),
        "",
        "eq. (9)   lambda = L + 1.915 sin g + 0.020 sin 2g   (the listing has 1.95)",
        "eq. (11)  s_mod = (cos lambda, cos eps sin lambda, sin eps sin lambda)",
        "          s_j2000 = P^T s_mod   (IAU 1976 precession, Vallado eq. 3-89)",
        prose(
            "reference frames: mod = PrecessedGeocentric(equinox=date), "
            "j2000 = PrecessedGeocentric(equinox=J2000)",
            hang=18,
        ),
        "",
        table,
        "",
        prose(
            f"[bold]Why curve 1 is about {curve1['mean_deg']:.2f} deg[/bold]: the thesis "
            "compared an of-date vector with a J2000 ephemeris, so it measured mostly "
            "precession."
        ),
        prose(
            f'  precession between J2000.0 and mid-{year}: 50.29"/yr x {years_since_j2000:.1f} '
            f"yr = {expected_deg:.3f} deg; measured between our mod and j2000 Sun: "
            f"{precession['min_deg']:.3f}-{precession['max_deg']:.3f} deg",
            hang=4,
        ),
        prose(
            f"  the 1.95 typo adds {TYPO_DEG:.3f} deg x sin g (g the mean anomaly); the listing "
            f"vs the ephemeris in mod (same frame): {listing_mod['min_deg']:.4f}-"
            f"{listing_mod['max_deg']:.4f} deg",
            hang=4,
        ),
        prose(
            f"  together: {curve1['min_deg']:.3f}-{curve1['max_deg']:.3f} deg (the thesis found "
            f"{THESIS_RANGE_DEG[0]}-{THESIS_RANGE_DEG[1]} deg with MATLAB's planetEphemeris).",
            hang=4,
        ),
        prose(
            "[bold]Geometric or apparent[/bold]: MATLAB's planetEphemeris gives the geometric "
            "Sun, where the Sun is; the Sun is seen where it was 499 s earlier, from an Earth "
            "moving at 29.8 km/s across the light's path: the apparent Sun trails by the "
            f'aberration, v/c = 20.5" (here {aberration["min_deg"]:.1f}-'
            f"{aberration['max_deg']:.1f}\", as the Earth's speed changes). The almanac's "
            'lambda is apparent (its L includes the -20.5").'
        ),
        prose(
            "In the matching frame (curves 2 and 3) the corrected formula is off by at most "
            f"{max(curves['mod'].max(), curves['j2000'].max()):.4f} deg against the {kind} Sun"
            + (
                f"; against the apparent Sun (the formula alone, --reference apparent) by at "
                f"most {formula_alone['max_deg']:.4f} deg, within the Almanac's 0.01 deg: the "
                "rest is the aberration, which the geometric reference leaves out."
                if kind == "geometric"
                else ", within the Almanac's 0.01 deg."
            )
        ),
        prose(
            "What remains is the formula's truncation: the monthly wiggle, for one, is the "
            "Earth's swing about the Earth-Moon barycentre (6.4\" = 0.0018 deg)."
        ),
        prose(
            "Pitfall: never compare vectors in different frames; precession grows by 0.014 deg "
            "a year, so an of-date Sun used as J2000 gets worse every year."
        ),
    ]
    if plot_path is not None:
        lines.append(f"plot written to {user_text(str(plot_path))}")
    show(lines)
