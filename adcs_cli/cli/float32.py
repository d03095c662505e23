"""``adcs float32``: what single precision costs at each step, and an onboard recipe that holds.

The measurements are :func:`adcs_cli.core.float32_analysis.analyse`; this module renders them
as tables (80 columns) or as one JSON object.
"""

import typer

from adcs_cli.cli.common import JSON_HELP, guarded
from adcs_cli.core.errors import AdcsInputError

MAX_SEED = 2**32 - 1
# Where the spacing of floats bites, for the heading: (what, value, unit).
SPACINGS = (
    ("a JD in 2018", 2458191.14, "2458191.14 d", "d"),
    ("days since J2000, 2024", 9000.0, "9000 d", "d"),
    ("seconds of the day", 86399.0, "86399 s", "s"),
    ("the almanac's L by 2035", 12000.0, "12000 deg", "deg"),
    ("GMST 1982 in seconds by 2030", 9.5e8, "9.5e8 s", "s"),
    ("SGP4's mean anomaly after 3 days", 300.0, "300 rad", "rad"),
)


def register(app):
    """Add ``adcs float32`` to the main app."""
    app.command("float32")(float32_command)


def spacing(value):
    """The spacing of float32 numbers at ``value``."""
    import numpy as np

    return float(np.spacing(np.float32(value)))


@guarded
def float32_command(
    seed: int = typer.Option(32, "--seed", help="Seed of the input set (0 to 2^32 - 1)."),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """What single precision (the Cortex-M4F's float) costs at each step, and a recipe that holds.

    Every step of the chain runs in float32 over a realistic input set (dates 2020-2035, the
    bundled TLEs up to 3 days from their epochs, LEO points with the poles, random
    attitudes; fixed seed) against the float64 reference: first ported straight, then by the
    onboard recipe (split time, angles reduced on the integer day, SGP4's secular terms in
    double). Each row: max and rms error in the step's unit, the step's need, the verdict, the
    fix. Then the near-parallel SVD, the onboard IGRF degree, the memory of the tables and the
    floating-point operations per step (counted by hand, not measured).

    Examples: adcs float32 ; adcs float32 --json
    """
    from adcs_cli.core import float32_analysis as fa

    if not 0 <= seed <= MAX_SEED:
        raise AdcsInputError(f"--seed: {seed} is outside 0 to {MAX_SEED}")
    analysis = fa.analyse(seed)
    if json_output:
        from adcs_cli.cli.common import print_json

        print_json(_json(analysis))
        return
    from adcs_cli.cli.teaching import show

    show(_text(analysis), markup=False)


def _json(analysis):
    from adcs_cli.core import float32_analysis as fa

    return {
        "seed": analysis.seed,
        "rows": [row.as_dict() for row in analysis.rows],
        "needs": {k: {"value": n.value, "unit": n.unit, "why": n.why} for k, n in fa.NEEDS.items()},
        "float32_failing": sorted(
            {r.step for r in analysis.rows if r.variant == "float32" and not r.ok}
        ),
        "onboard_all_ok": all(r.ok for r in analysis.rows if r.variant == "onboard"),
        "trust_flips": analysis.trust_flips,
        "near_parallel": [
            {
                "angle_deg": p.angle_deg,
                "attitude_error_max_deg": float(p.attitude_deg.max()),
                "sigma_error_svd_max_percent": float(p.sigma_svd_percent.max()),
                "sigma_error_closed_form_max_percent": float(p.sigma_closed_percent.max()),
            }
            for p in analysis.near_parallel
        ],
        "igrf_degrees": [row._asdict() for row in analysis.igrf_degrees],
        "memory": analysis.memory,
        "flops": analysis.flops,
        "flops_note": "estimated by counting the operations of the port, not measured",
    }


# Formulas in the core's explanations that a line must not break.
FORMULAS = (
    "b^2 acos((c - x)/b) - c y",
    "a^2 f(alpha) + b^2 f(beta)",
    "eps s1",
    "s2 + s3 ~ s1 sin^2(angle)",
    "4 q_k^2",
)


def _wrap(text, indent="  "):
    """A paragraph of the teaching text (wrapped at the terminal's width when shown)."""
    from adcs_cli.cli.teaching import prose, unbroken_in

    return [prose(unbroken_in(text, FORMULAS), indent=indent)]


def _num(value):
    """A compact number: two significant digits."""
    return f"{value:.2g}"


def _text(analysis):
    from adcs_cli.core import float32_analysis as fa

    lines = _wrap(
        "Single precision on the Cortex-M4F: a float has a 24-bit significand, so a number x "
        "is held to half its spacing 2^(floor(log2 |x|) - 23), a relative 6e-8:",
        indent="",
    )
    for what, value, text, unit in SPACINGS:
        lines.append(f"  {what:<34}{text:>14}   spacing {_num(spacing(value))} {unit}")
    lines += [
        "",
        *_wrap(
            f"Each step in float32 against the float64 reference (seed {analysis.seed}): "
            "'float32' is the straight port, 'onboard' the recipe. Errors in the step's unit:",
            indent="",
        ),
        "",
        f"{'':<9}{'form':<39}{'max':>8} {'rms':>8} unit",
    ]
    steps = []
    for row in analysis.rows:
        if row.step not in steps:
            steps.append(row.step)
    for step in steps:
        rows = [r for r in analysis.rows if r.step == step]
        first = rows[0]
        lines.append(f"{step}: need {first.need:g} {first.unit}")
        lines += _wrap(first.need_why)
        for r in rows:
            verdict = "ok" if r.ok else "FAIL"
            lines.append(
                f"{r.variant:<9}{r.form:<39}{_num(r.error_max):>8} {_num(r.error_rms):>8} "
                f"{r.unit:<9}{verdict}"
            )
        for fix in dict.fromkeys(r.fix for r in rows if r.fix):
            lines += _wrap(f"fix: {fix}")
        if step in fa.EXPLANATIONS:
            lines += _wrap(fa.EXPLANATIONS[step])
        lines.append("")
    failing = sorted({r.step for r in analysis.rows if r.variant == "float32" and not r.ok})
    holds = all(r.ok for r in analysis.rows if r.variant == "onboard")
    lines += _wrap(
        f"Straight float32 fails {len(failing)} steps ({', '.join(failing)}). The onboard "
        + ("recipe holds every step within its need." if holds else "recipe FAILS somewhere."),
        indent="",
    )
    lines += ["", *_near_parallel(analysis), "", *_degrees(analysis), "", *_memory(analysis)]
    lines += ["", *_flops(analysis)]
    return lines


def _near_parallel(analysis):
    lines = [
        "The SVD of near-parallel pairs in float32 (noise-free, max over 500 pairs each):",
        f"{'angle deg':>10}{'attitude deg':>14}{'sigma, eq. 23':>15}{'sigma, closed form':>20}",
    ]
    for p in analysis.near_parallel:
        lines.append(
            f"{p.angle_deg:>10g}{_num(p.attitude_deg.max()):>14}"
            f"{_num(p.sigma_svd_percent.max()) + ' %':>15}"
            f"{_num(p.sigma_closed_percent.max()) + ' %':>20}"
        )
    lines += _wrap(
        f"The trust rule rejects pairs below 5 deg (and any sigma above 5 deg): "
        f"{analysis.trust_flips} of the realistic pairs change their verdict in float32.",
        indent="",
    )
    return lines


def _degrees(analysis):
    lines = [
        "The onboard IGRF degree at LEO (truncation: against degree 13, in float64):",
        f"{'degree':>6}{'values':>8}{'flash B':>9}{'flops':>7}{'float32 nT':>12}"
        f"{'truncation nT':>15}{'deg':>8}",
    ]
    for d in analysis.igrf_degrees:
        lines.append(
            f"{d.degree:>6}{d.coefficients:>8}{d.flash_bytes:>9}{d.flops:>7}"
            f"{_num(d.float32_error_nT):>12}{d.truncation_nT:>15.1f}{d.truncation_deg:>8.3f}"
        )
    lines += _wrap(
        "Flash: the coefficients of one 5-year interval and their rate, and the recursion's "
        "factors, in float. Degree 13 costs 2.9 KB of the 512 KB flash and about 2900 flops: "
        "it fits, so the onboard model need not be truncated. Chapter 11 weighs what a lower "
        "degree costs in attitude.",
        indent="",
    )
    return lines


def _memory(analysis):
    lines = [
        "Memory of the tables and state of each step (the C port):",
        f"  {'':<40}{'values':>7}{'bytes':>8}",
    ]
    for m in analysis.memory:
        lines.append(f"  {m['item']:<40}{m['values']:>7}{m['bytes']:>8}  {m['where']}")
    return lines


def _flops(analysis):
    from adcs_cli.cli.teaching import prose

    lines = [
        prose("Floating-point operations per call, counted in the port (estimates, not measured):"),
        f"  {'':<20}{'flops':>6}{'sqrt, trig':>12}",
    ]
    for f in analysis.flops:
        lines.append(f"  {f['step']:<20}{f['flops']:>6}{f['calls']:>12}")
    return lines
