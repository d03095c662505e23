"""``adcs svd``: attitude from the Sun and magnetic field vectors, Markley's SVD (eqs. 21-23)."""

import typer

from adcs_cli.cli.common import JSON_HELP, guarded

DEFAULT_SIGMA_SUN_DEG = (
    1.0  # coarse sun sensors: about 1 deg at best (sensors.sun_sensor_sigma_rad)
)
DEFAULT_SIGMA_MAG_DEG = 0.5  # HMC5983: 200 nT noise in a 25 000 nT field is 0.46 deg


def register(app):
    """Add ``adcs svd`` to the main app."""
    app.command("svd")(svd_command)


# A sigma is an angle from 1e-6 deg (0.004", far below any real sensor) to 90 deg (no
# information left about the direction). Beyond these the weights 1/sigma^2 leave float64: at
# 1e-160 deg the SVD does not converge, and at 1e300 deg everything looks unobservable.
SIGMA_RANGE_DEG = (1e-6, 90.0)


def _parse_sigma_deg(text, option):
    """A sigma in degrees inside :data:`SIGMA_RANGE_DEG`, else an input error naming the option."""
    from adcs_cli.cli.common import parse_float

    low, high = SIGMA_RANGE_DEG
    return parse_float(
        text, option=option, low=low, high=high, unit="deg", why="a sigma is a positive angle"
    )


def _parse_threshold_deg(text, option, upper):
    from adcs_cli.cli.common import parse_float

    return parse_float(text, option=option, low=0.0, high=upper, unit="deg")


@guarded
def svd_command(
    sun_body: str = typer.Option(..., "--sun-body", metavar="X,Y,Z", help="Sun, body frame."),
    sun_eci: str = typer.Option(..., "--sun-eci", metavar="X,Y,Z", help="Sun, j2000 frame."),
    mag_body: str = typer.Option(
        ..., "--mag-body", metavar="X,Y,Z", help="Magnetic field, body frame (any unit)."
    ),
    mag_eci: str = typer.Option(
        ..., "--mag-eci", metavar="X,Y,Z", help="Magnetic field, j2000 frame (any unit)."
    ),
    sigma_sun_deg: str = typer.Option(
        str(DEFAULT_SIGMA_SUN_DEG),
        "--sigma-sun-deg",
        metavar="DEG",
        help="1-sigma error of the Sun vector, deg (1e-6 to 90).",
    ),
    sigma_mag_deg: str = typer.Option(
        str(DEFAULT_SIGMA_MAG_DEG),
        "--sigma-mag-deg",
        metavar="DEG",
        help="1-sigma error of the field vector, deg (1e-6 to 90).",
    ),
    method: str = typer.Option(
        "svd", "--method", help="Solver for q and A: svd, triad or davenport."
    ),
    max_sigma_deg: str = typer.Option(
        "5",
        "--max-sigma-deg",
        metavar="DEG",
        help="Trusted only if the largest 1-sigma is at most this, deg.",
    ),
    min_angle_deg: str = typer.Option(
        "5",
        "--min-angle-deg",
        metavar="DEG",
        help="Trusted only if the vectors are this far from parallel.",
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """Attitude from the Sun and magnetic field vectors: Wahba's problem by SVD (eqs. 21-23).

    B = sum a_i b_i r_i^T with a_i = 1/sigma_i^2; U S V^T = svd(B); d = det U det V;
    A = U diag(1, 1, d) V^T; covariance P = U diag(1/(s2+s3), 1/(s3+s1), 1/(s1+s2)) U^T.
    The vectors are normalised first, so their units do not matter. --method triad|davenport
    gives q and A from a comparison solver; P and the trust verdict always come from the SVD.

    Examples:
    adcs svd --sun-body 0,-1,0 --sun-eci 1,0,0 --mag-body 3,0,4 --mag-eci 0,3,4
    adcs svd --sun-body 0,-1,0 --sun-eci 1,0,0 --mag-body 6,1,8 --mag-eci 0,6,8
    """
    import numpy as np

    from adcs_cli.cli.common import parse_vector
    from adcs_cli.core import wahba

    if method not in wahba.METHODS:
        raise wahba.MethodError(
            f"--method: unknown method {method!r}: choose one of {', '.join(wahba.METHODS)}"
        )
    vectors = {
        "sun-body": parse_vector(sun_body, option="sun-body"),
        "sun-eci": parse_vector(sun_eci, option="sun-eci"),
        "mag-body": parse_vector(mag_body, option="mag-body"),
        "mag-eci": parse_vector(mag_eci, option="mag-eci"),
    }
    sigma_deg = np.array(
        [
            _parse_sigma_deg(sigma_sun_deg, "sigma-sun-deg"),
            _parse_sigma_deg(sigma_mag_deg, "sigma-mag-deg"),
        ]
    )
    thresholds = {
        "max_sigma_deg": _parse_threshold_deg(max_sigma_deg, "max-sigma-deg", 180.0),
        "min_angle_deg": _parse_threshold_deg(min_angle_deg, "min-angle-deg", 90.0),
    }
    b_body = np.stack([vectors["sun-body"], vectors["mag-body"]])
    r_eci = np.stack([vectors["sun-eci"], vectors["mag-eci"]])
    sigma_rad = np.deg2rad(sigma_deg)
    names = ("sun", "magnetic field")
    solution = wahba.solve_wahba(b_body, r_eci, sigma_rad, method=method, names=names, **thresholds)
    distances = wahba.method_distances_deg(b_body, r_eci, sigma_rad, names=names, **thresholds)
    result = _result(solution, distances, thresholds)
    if json_output:
        from adcs_cli.cli.common import print_json

        print_json(result)
        return
    _teach(result, solution, b_body, r_eci, sigma_deg)


def _result(solution, distances, thresholds):
    """The JSON object: the contract keys first, then the extras."""
    s = solution
    return {
        "q_xyzw": s.q_xyzw,
        "A_body_from_eci": s.A_body_from_eci,
        "singular_values": s.singular_values,
        "covariance_rad2": s.covariance_rad2,
        "sigma_deg": s.sigma_deg,
        "loss": float(s.loss),
        "trusted": bool(s.trusted),
        "method": s.method,
        "trust_reason": str(s.trust_reason),
        "sigma_max_deg": float(s.sigma_max_deg),
        "d": float(s.d),
        "observation_angle_deg": float(s.observation_angle_deg),
        **thresholds,
        "thesis_rule_sum_rad2": float(s.thesis_rule_sum_rad2),
        "thesis_rule_ok": bool(s.thesis_rule_ok),
        "distance_from_svd_deg": {m: float(v) for m, v in distances.items()},
    }


def _matrix_lines(name, M, fmt="{:12.6g}"):
    rows = [" ".join(fmt.format(x) for x in row) for row in M]
    pad = " " * (len(name) + 3)
    return "\n".join(
        (f"{name} = [" if i == 0 else pad + "[") + row + "]" for i, row in enumerate(rows)
    )


def _reason_text(result):
    reason = result["trust_reason"]
    worst = result["sigma_max_deg"]
    angle = result["observation_angle_deg"]
    separation = min(angle, 180.0 - angle)
    if reason == "unobservable":
        return "NOT trusted: the vectors are parallel, rotation about them is unobservable"
    if reason == "near-parallel":
        return (
            f"NOT trusted: the vectors are only {separation:.3g} deg from parallel "
            f"(minimum {result['min_angle_deg']:g} deg)"
        )
    if reason == "sigma-above-threshold":
        return f"NOT trusted: largest 1-sigma {worst:.3g} deg > {result['max_sigma_deg']:g} deg"
    return (
        f"trusted: largest 1-sigma {worst:.3g} deg <= {result['max_sigma_deg']:g} deg and the "
        f"vectors are {separation:.3g} deg from parallel (>= {result['min_angle_deg']:g} deg)"
    )


def _teach(result, solution, b_body, r_eci, sigma_deg):
    import numpy as np

    from adcs_cli.cli.teaching import prose, rule, show, unbroken
    from adcs_cli.core import wahba

    s = solution
    sun_b, mag_b = wahba.unit_vectors(np.asarray(b_body))
    sun_r, mag_r = wahba.unit_vectors(np.asarray(r_eci))
    weights = wahba.weights_from_sigma(np.deg2rad(sigma_deg))
    fmt3 = "({:.6f}, {:.6f}, {:.6f})"
    angle_eci = wahba.observation_angle_deg(np.stack([sun_r, mag_r]))
    lines = [
        rule("[bold]Attitude by Markley's SVD method[/] (thesis eqs. 21-23)"),
        "Inputs, normalised to unit vectors (b: body frame, r: j2000):",
        # Each pair stays on one line where the terminal is wide enough.
        prose(f"  b_sun = {fmt3.format(*sun_b)}   r_sun = {fmt3.format(*sun_r)}"),
        prose(f"  b_mag = {fmt3.format(*mag_b)}   r_mag = {fmt3.format(*mag_r)}"),
        prose(
            f"  sigma_sun = {sigma_deg[0]:g} deg -> a_sun = 1/sigma^2 = {weights[0]:.6g} rad^-2;  "
            f"sigma_mag = {sigma_deg[1]:g} deg -> a_mag = {weights[1]:.6g} rad^-2"
        ),
        prose(
            f"  angle sun-field: {result['observation_angle_deg']:.4f} deg in the body frame, "
            f"{angle_eci:.4f} deg in j2000 (equal if both sensors and models are right)",
            hang=4,
        ),
        prose(
            "eq. (21): attitude profile matrix "
            f"{unbroken('B = a_sun b_sun r_sun^T + a_mag b_mag r_mag^T')} [rad^-2]",
            hang=10,
        ),
        _matrix_lines("  B", s.B),
        "eq. (22): B = U S V^T (SVD), d = det(U) det(V), A = U diag(1, 1, d) V^T",
        _matrix_lines("  U", s.U, "{:10.6f}"),
        f"  S = diag({', '.join(f'{x:.6g}' for x in s.singular_values)}) rad^-2",
        _matrix_lines("  V", s.V, "{:10.6f}"),
        f"  d = {s.d:+.0f}  (makes det A = +1 even if det(U V^T) = -1)",
        f"Solution ({result['method']}): v_body = A_body_from_eci @ v_eci",
    ]
    if bool(np.all(np.isfinite(s.A_body_from_eci))):
        q = s.q_xyzw
        lines += [
            _matrix_lines("  A_body_from_eci", s.A_body_from_eci, "{:10.6f}"),
            prose(
                f"  q_xyzw = ({q[0]:.8f}, {q[1]:.8f}, {q[2]:.8f}, {q[3]:.8f})  "
                f"{unbroken('(scalar last, q4 >= 0)')}",
                hang=4,
            ),
        ]
    else:
        lines.append(
            prose(
                f"  none: {result['method']} builds its frame from the cross product of the two "
                "vectors, which is zero when they are parallel (the SVD still gives an attitude, "
                "untrusted)",
                hang=4,
            )
        )
    sig = s.sigma_deg
    loss = f"{result['loss']:.6g}" if np.isfinite(result["loss"]) else "none (no attitude)"
    thesis = "passes" if result["thesis_rule_ok"] else "fails"
    lines += [
        prose(
            "eq. (23): "
            f"{unbroken('P = U diag(1/(s2+s3), 1/(s3+s1), 1/(s1+s2)) U^T,')} "
            f"{unbroken('s3 = d S33')} [rad^2, body]",
            hang=10,
        ),
        _matrix_lines("  P", s.covariance_rad2),
        prose(
            f"  1-sigma about body x, y, z = sqrt(diag P) = {sig[0]:.4g}, {sig[1]:.4g}, "
            f"{sig[2]:.4g} deg",
            hang=4,
        ),
        prose(
            "  1-sigma in the worst direction = sqrt(max eigenvalue of P) = "
            f"{s.sigma_max_deg:.4g} deg",
            hang=4,
        ),
        prose(
            f"  loss {unbroken(f'L = 1/2 sum a_i |b_i - A r_i|^2 = {loss}')}  (with "
            "a_i = 1/sigma^2, 2L is chi-square with 1 degree of freedom for two vectors: "
            "L ~ 0.5 on average; L >> 1 means a sensor or the model is off)",
            hang=4,
        ),
        prose(f"Trust rule: {_reason_text(result)}."),
        prose(
            "Thesis/AAUSAT3 rule: sum of all elements of P = "
            f"{result['thesis_rule_sum_rad2']:.4g} rad^2; accept if < 0.1 -> {thesis}. It is "
            "weak: the off-diagonal elements can be negative and cancel the diagonal, the sum "
            "changes when the body axes are rotated (it is not a property of the error), and "
            f"it bounds one direction only: the sum is {unbroken('1^T P 1 = 3 u^T P u')} with "
            "u = (1,1,1)/sqrt(3), so < 0.1 means a sigma below sqrt(0.1/3) rad = 10.5 deg "
            "about u, whatever the sigmas about the other directions."
        ),
        "Comparison solvers, same input (angle from the SVD attitude):",
    ]
    for method, angle in result["distance_from_svd_deg"].items():
        text = "undefined (parallel vectors)" if not np.isfinite(angle) else f"{angle:.3e} deg"
        lines.append(f"  {method:9s} {text}")
    if result["trust_reason"] == "unobservable":
        lines.append(
            prose(
                "With parallel vectors every solver picks an arbitrary rotation about their "
                "common direction, so these distances mean nothing."
            )
        )
    else:
        lines.append(
            prose(
                "Davenport's q-method minimises the same loss, so it agrees to rounding; TRIAD "
                "matches the more accurate vector exactly and uses the other only for the "
                "rotation about it, so with noisy data it differs by a fraction of the sigmas. "
                "Its covariance is that of the SVD, except about the normal of the two vectors: "
                "there it is larger by 1 + sigma_1^2/sigma_2^2 (sigma_1 the more accurate), up "
                "to twice."
            )
        )
    show(lines, markup=False)
