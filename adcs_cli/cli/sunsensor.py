"""``adcs sunsensor``: the Sun vector in the body frame from six coarse sun sensors (eqs. 13-17)."""

import typer

from adcs_cli import lessons
from adcs_cli.cli.common import JSON_HELP, guarded

FACES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")


def register(app):
    """Add ``adcs sunsensor`` to the main app."""
    app.command("sunsensor")(sunsensor_command)


def parse_readings(text, *, option="readings"):
    """Six comma-separated finite, non-negative numbers PX,MX,PY,MY,PZ,MZ."""
    from adcs_cli.cli.common import parse_numbers
    from adcs_cli.core.sensors import SunSensorError

    values = parse_numbers(
        text, option=option, count=6, item="reading", labels=FACES,
        what="readings PX,MX,PY,MY,PZ,MZ (faces +X -X +Y -Y +Z -Z)",
    )  # fmt: skip
    for i, (face, value) in enumerate(zip(FACES, values, strict=True), start=1):
        if value < 0.0:
            raise SunSensorError(
                f"--{option}: reading {i} ({face}) is negative ({value:g}): "
                "a photocurrent cannot be"
            )
    return values


# The reading noise assumed when --noise-sigma is not given: 1 % of a full-Sun reading of 1,
# the default of adcs determine (sensors.DEFAULT_SUN_NOISE; the value is repeated here so that
# the help does not import numpy).
DEFAULT_NOISE_SIGMA = 0.01


def _parse_noise_sigma(text):
    """``--noise-sigma``: one finite number >= 0."""
    from adcs_cli.cli.common import parse_numbers
    from adcs_cli.core.sensors import SunSensorError

    value = parse_numbers(text, option="noise-sigma", count=1, what="sigma")[0]
    if value < 0.0:
        raise SunSensorError(f"--noise-sigma: a noise sigma cannot be negative, got {value:g}")
    return value


@guarded
def sunsensor_command(
    readings: str = typer.Option(
        ...,
        "--readings",
        metavar="PX,MX,PY,MY,PZ,MZ",
        help="The six face readings (+X,-X,+Y,-Y,+Z,-Z), any unit (current, counts): >= 0.",
    ),
    noise_sigma: str = typer.Option(
        str(DEFAULT_NOISE_SIGMA),
        "--noise-sigma",
        metavar="SIGMA",
        help="1-sigma reading noise, same unit as the readings (0.01: 1 % of a full-Sun 1).",
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """The Sun vector in the body frame from six coarse sun sensors (thesis eqs. 13-17).

    Each face reads I = I_max max(0, cos angle); opposite faces are differenced,
    s ~ (I+X - I-X, I+Y - I-Y, I+Z - I-Z), and normalised, so I_max cancels. The teaching
    text shows the lit faces and what the thesis assumes (at most three lit faces, no albedo).
    A face counts as lit above 3 sigma of the reading noise (--noise-sigma, default 0.01: the
    1 % of full scale of adcs determine, for readings in units of a full-Sun reading of 1;
    give it in your readings' unit, or 0 for ideal readings, where any light counts).

    Examples:
    adcs sunsensor --readings 0.5,0,0,0.3,0.81,0
    adcs sunsensor --readings 0.5,0,0,0.3,0.81,0 --json
    """
    import warnings

    import numpy as np

    from adcs_cli.core import onboard, sensors
    from adcs_cli.core.vectors import norm

    values = np.array(parse_readings(readings))
    if not np.isfinite(norm(values[0::2] - values[1::2])):
        raise sensors.SunSensorError(
            "--readings: too large: the length of the differences (eq. 16) would exceed float64 "
            "(1.8e308); scale the readings down, only their ratios matter"
        )
    sigma = _parse_noise_sigma(noise_sigma)
    estimate = sensors.sun_vector_from_readings(values, noise_sigma=sigma)
    dark_threshold = onboard.ECLIPSE_SIGMAS * sigma
    within_dark_noise = bool(sigma > 0 and norm(estimate.difference) <= dark_threshold)
    if within_dark_noise:
        warnings.warn(
            f"|d| is within the dark noise (at most {onboard.ECLIPSE_SIGMAS:g} sigma): in "
            "eclipse? the direction is noise",
            UserWarning,
            stacklevel=2,
        )
    lit_faces = [face for face, lit in zip(FACES, estimate.lit, strict=True) if lit]
    pairs_both_lit = [
        f"{FACES[2 * k]}/{FACES[2 * k + 1]}"
        for k in range(3)
        if estimate.lit[2 * k] and estimate.lit[2 * k + 1]
    ]
    if pairs_both_lit:
        warnings.warn(
            f"opposite faces {', '.join(pairs_both_lit)} are both lit: the thesis' model allows "
            "one lit face per axis (noise, Earth albedo or another light source?)",
            UserWarning,
            stacklevel=2,
        )
    result = {
        "unit_body": estimate.unit_body,
        "readings": {face: float(v) for face, v in zip(FACES, values, strict=True)},
        "difference": estimate.difference,
        "difference_norm": float(norm(estimate.difference)),
        "lit_faces": lit_faces,
        "opposite_faces_lit": bool(estimate.opposite_faces_lit),
        "pairs_both_lit": pairs_both_lit,
        "noise_sigma": sigma,
        "lit_threshold": sensors.LIT_FACE_SIGMAS * sigma,
        "dark_threshold": dark_threshold,
        "within_dark_noise": within_dark_noise,
    }
    if json_output:
        from adcs_cli.cli.common import print_json

        print_json(result)
        return
    _teach(result, sensors, onboard)


def _teach(result, sensors, onboard):
    from rich.markup import escape

    from adcs_cli.cli.teaching import prose, rule, show

    r = result["readings"]
    d = result["difference"]
    s = result["unit_body"]
    lit = result["lit_faces"]
    lines = [
        rule("[bold]Sun vector from six coarse sun sensors[/] (thesis eqs. 13-17)"),
        "Model: each face reads I = I_max max(0, n . s)   (cosine law, n = face normal)",
        "Opposite normals: one face of a pair is dark, so I+ - I- = I_max s_axis:",
        f"  d_x = I+X - I-X = {r['+X']:.6g} - {r['-X']:.6g} = {d[0]:.6g}",
        f"  d_y = I+Y - I-Y = {r['+Y']:.6g} - {r['-Y']:.6g} = {d[1]:.6g}",
        f"  d_z = I+Z - I-Z = {r['+Z']:.6g} - {r['-Z']:.6g} = {d[2]:.6g}",
        prose(
            f"  |d| = {result['difference_norm']:.6g}  (equals I_max when the model holds; "
            "less: penumbra or shadowed faces, more: albedo)",
            hang=4,
        ),
        f"  s = d / |d| = ({s[0]:.6f}, {s[1]:.6f}, {s[2]:.6f})  (body frame, unit)",
        prose(
            f"Lit faces: {', '.join(lit) or 'none'} ({len(lit)} of 6, each above "
            f"{sensors.LIT_FACE_SIGMAS:g} sigma of the noise, {result['lit_threshold']:.6g}; "
            "the model allows at most 3)."
        ),
    ]
    if result["within_dark_noise"]:
        lines.append(
            prose(
                f"[bold]|d| is within the dark noise[/] (at most {onboard.ECLIPSE_SIGMAS:g} "
                f"sigma, {result['dark_threshold']:.6g}): the satellite decides it is in "
                "eclipse, and this direction is noise."
            )
        )
    if result["pairs_both_lit"]:
        lines.append(
            prose(
                f"[bold]Opposite faces {', '.join(result['pairs_both_lit'])} are both lit:[/] "
                "the model does not hold (noise on a dark face, Earth albedo, or another light "
                "source)."
            )
        )
    lines += [
        rule("What to remember"),
        prose(f"- {escape(sensors.THREE_FACES_NOTE)}", hang=2),
        prose(f"- {escape(sensors.ALBEDO_NOTE)}", hang=2),
        prose(  # the tour says it too
            f"- {escape(lessons.NO_SUN_IN_ECLIPSE)} This command refuses six zeros and flags a "
            "|d| within the dark noise.",
            hang=2,
        ),
    ]
    show(lines)
