"""``adcs attitude``: one attitude in every representation (ours, scipy's, viser's, the thesis').

Only typer at the top: numpy, the core and the viewer's one q_xyzw -> wxyz conversion are
imported inside the command (start-up time). scipy is never needed: the conversions are in
:mod:`adcs_cli.core.attitude` and are tested against scipy.
"""

import typer

from adcs_cli.cli import common
from adcs_cli.cli.common import JSON_HELP, guarded

# option -> (count of numbers, metavar, help)
INPUTS = {
    "q-xyzw": (4, "X,Y,Z,W", "Our quaternion of A_body_from_eci, scalar last."),
    "matrix": (9, "A11,...,A33", "A_body_from_eci, 9 numbers row by row (';' may end a row)."),
    "euler-deg": (3, "R,P,Y", "3-2-1 Euler angles roll,pitch,yaw in deg."),
    "rotation-vector-rad": (3, "X,Y,Z", "Rotation vector phi e of the frame, rad."),
    "scipy-quat-xyzw": (4, "X,Y,Z,W", "scipy's quaternion of A (the conjugate of ours)."),
    "wxyz-viser": (4, "W,X,Y,Z", "viser wxyz of the body node under the ECI node."),
}
DEFAULT_MATRIX_TOL = 1e-5  # a matrix printed to 6 significant digits passes (errors ~1e-6)
MAX_MATRIX_TOL = 0.1
# A quaternion this far from unit length is normalised with a warning (it may be a typo).
QUATERNION_NORM_WARNING = 1e-3
MAX_EULER_DEG = 360.0  # every rotation has angles inside one turn; more is likely a unit slip
TWO_PI = 6.283185307179586


def register(app):
    """Add ``adcs attitude`` to the main app."""
    app.command("attitude")(attitude_command)


@guarded
def attitude_command(
    q_xyzw: str | None = typer.Option(
        None, "--q-xyzw", metavar="X,Y,Z,W", help=INPUTS["q-xyzw"][2]
    ),
    matrix: str | None = typer.Option(
        None, "--matrix", metavar="A11,...,A33", help=INPUTS["matrix"][2]
    ),
    euler_deg: str | None = typer.Option(
        None, "--euler-deg", metavar="R,P,Y", help=INPUTS["euler-deg"][2]
    ),
    rotation_vector_rad: str | None = typer.Option(
        None, "--rotation-vector-rad", metavar="X,Y,Z", help=INPUTS["rotation-vector-rad"][2]
    ),
    scipy_quat_xyzw: str | None = typer.Option(
        None, "--scipy-quat-xyzw", metavar="X,Y,Z,W", help=INPUTS["scipy-quat-xyzw"][2]
    ),
    wxyz_viser: str | None = typer.Option(
        None, "--wxyz-viser", metavar="W,X,Y,Z", help=INPUTS["wxyz-viser"][2]
    ),
    tol: str | None = typer.Option(
        None,
        "--tol",
        metavar="TOL",
        help=f"--matrix: largest |A A^T - I| accepted, then made exact [{DEFAULT_MATRIX_TOL:g}].",
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """Convert an attitude between A_body_from_eci, quaternions, Euler angles, rotation vector.

    Give one of the inputs; the output has all of them: A_body_from_eci (v_body = A v_eci),
    q_xyzw (ours, scalar last, q4 >= 0), viser's wxyz, scipy's quaternion (the conjugate: scipy
    is active, we are passive), 3-2-1 Euler angles, the rotation vector, and what the thesis'
    A_to_q listing returns for the same matrix, with a warning where it is worse than
    Shepperd's rule.

    Examples:
    adcs attitude --euler-deg 10,20,30
    adcs attitude --q-xyzw 0,0,0.38268343,0.92387953 --json
    """
    given = {
        "q-xyzw": q_xyzw,
        "matrix": matrix,
        "euler-deg": euler_deg,
        "rotation-vector-rad": rotation_vector_rad,
        "scipy-quat-xyzw": scipy_quat_xyzw,
        "wxyz-viser": wxyz_viser,
    }
    given = {option: text for option, text in given.items() if text is not None}
    if len(given) != 1:
        from adcs_cli.core.errors import AdcsInputError

        options = ", ".join(f"--{o}" for o in INPUTS)
        which = "none was" if not given else ", ".join(f"--{o}" for o in given) + " were"
        raise AdcsInputError(f"give exactly one of {options} ({which} given)")
    ((option, text),) = given.items()
    if option != "matrix" and tol is not None:
        from adcs_cli.core.errors import AdcsInputError

        raise AdcsInputError("--tol applies to --matrix only")
    tol = DEFAULT_MATRIX_TOL if tol is None else _parse_tol(tol)
    A, notes = _attitude_matrix(option, text, tol)
    record = _record(option, A)
    record["input_notes"] = notes
    if json_output:
        common.print_json(record)
        return
    _teach(record, option, _numbers(option, text))


def _parse_tol(text):
    """--tol: a number in (0, MAX_MATRIX_TOL]."""
    import math

    from adcs_cli.core.errors import AdcsInputError

    try:
        tol = float(text)
    except ValueError:
        tol = math.nan
    if not (math.isfinite(tol) and 0.0 < tol <= MAX_MATRIX_TOL):
        raise AdcsInputError(f"--tol: expected a number in (0, {MAX_MATRIX_TOL:g}], got {text!r}")
    return tol


def _numbers(option, text):
    import numpy as np

    count = INPUTS[option][0]
    if option == "matrix":
        text = text.replace(";", ",")
    return np.array(common.parse_numbers(text, option=option, count=count))


def _unit_quaternion(option, values):
    """The quaternion normalised; far from unit length, a warning (or an error beyond 1000x)."""
    import warnings

    import numpy as np

    from adcs_cli.core.errors import VectorError

    norm = float(np.linalg.norm(values))
    if not 1e-3 <= norm <= 1e3:
        raise VectorError(
            f"--{option}: |q| = {norm:.3g}: a rotation quaternion has norm 1 (give four numbers "
            "near unit length)"
        )
    notes = []
    if abs(norm - 1.0) > QUATERNION_NORM_WARNING:
        warnings.warn(f"--{option}: |q| = {norm:.6g}, normalised to 1", UserWarning, stacklevel=2)
    if norm != 1.0:
        notes.append(f"normalised from |q| = {norm:.9f}")
    return values / norm, notes


def _attitude_matrix(option, text, tol):
    """``A_body_from_eci`` from the one input, and notes on what was done to it."""

    import numpy as np

    from adcs_cli.core import attitude as att
    from adcs_cli.core.errors import VectorError

    values = _numbers(option, text)
    if option == "matrix":
        try:
            A, deviation = att.nearest_rotation(values.reshape(3, 3), tolerance=tol)
        except att.RotationMatrixError as exc:
            raise att.RotationMatrixError(f"--matrix: {exc}") from None
        change = float(np.max(np.abs(A - values.reshape(3, 3))))
        note = f"max |A A^T - I| = {deviation:.1e}, made exactly orthonormal (by {change:.1e})"
        return A, [note]
    if option == "euler-deg":
        if np.max(np.abs(values)) > MAX_EULER_DEG:
            raise VectorError(
                f"--euler-deg: angles from -{MAX_EULER_DEG:g} to {MAX_EULER_DEG:g} deg "
                f"(degrees, not radians), got {text!r}"
            )
        roll, pitch, yaw = values
        return att.A_from_euler_deg(roll_deg=roll, pitch_deg=pitch, yaw_deg=yaw), []
    if option == "rotation-vector-rad":
        angle = float(np.linalg.norm(values))
        if angle > TWO_PI:
            raise VectorError(
                f"--rotation-vector-rad: |phi| = {angle:.6g} rad is more than a turn (2 pi); "
                "it is in radians, not degrees"
            )
        return att.A_from_rotation_vector(values), []
    if option == "wxyz-viser":
        from adcs_viz.convert import q_xyzw_from_wxyz

        values = q_xyzw_from_wxyz(values)
    q, notes = _unit_quaternion(option, values)
    if option == "scipy-quat-xyzw":
        q = att.q_xyzw_from_scipy_quat_xyzw(q)
    return att.A_from_q(q), notes


def _record(option, A):
    """The JSON object: the contract keys first, then the extras."""
    import math
    import warnings

    from adcs_cli.core import attitude as att
    from adcs_viz.convert import wxyz_from_q_xyzw

    forms = att.attitude_forms(A)
    listing = att.compare_thesis_listing(A)
    angle = float(forms.angle_rad)
    axis = forms.rotation_vector_rad / angle if angle > 0.0 else None
    record = {
        "A_body_from_eci": forms.A_body_from_eci,
        "q_xyzw": forms.q_xyzw,
        "q_wxyz_viser": wxyz_from_q_xyzw(forms.q_xyzw),
        "scipy_quat_xyzw": forms.scipy_quat_xyzw,
        "euler_321_deg": forms.euler_321_deg,
        "rotation_vector_rad": forms.rotation_vector_rad,
        "input": option,
        "rotation_angle_deg": math.degrees(angle),
        "rotation_axis": axis,
        "gimbal_lock": bool(forms.gimbal_locked),
        "thesis_listing_branch": int(listing.listing_index),
        "thesis_listing_q_xyzw": listing.q_listing_xyzw,
        "thesis_listing_divisor": float(listing.listing_divisor),
        "shepperd_branch": int(listing.shepperd_index),
        "shepperd_divisor": float(listing.shepperd_divisor),
        "thesis_listing_digits_lost": float(listing.digits_lost),
        "thesis_listing_error_rad": float(listing.error_rad),
        "thesis_listing_differs": bool(listing.differs),
    }
    if listing.differs:
        warnings.warn(_listing_warning(record), UserWarning, stacklevel=2)
    return record


def _listing_warning(rec):
    k, s = rec["thesis_listing_branch"], rec["shepperd_branch"]
    head = f"the thesis' A_to_q listing takes branch {k} and divides by "
    if not all(map(_finite, rec["thesis_listing_q_xyzw"])):
        return head + f"0 (NaN); Shepperd's branch {s} divides by {rec['shepperd_divisor']:.3g}"
    return head + (
        f"{rec['thesis_listing_divisor']:.2g} (Shepperd: branch {s}, by "
        f"{rec['shepperd_divisor']:.3g}): {rec['thesis_listing_digits_lost']:.1f} digits lost"
    )


def _finite(x):
    import math

    return math.isfinite(x)


# ---------------------------------------------------------------------------------------------
# Teaching text (80 columns)

BRANCH_DIVIDES = {1: "4 q4", 2: "4 q1", 3: "4 q2", 4: "4 q3"}
LISTING_TERMS = {1: "q(4)", 2: "a(1,1)", 3: "a(2,2)", 4: "a(3,3)"}
SHEPPERD_TERMS = {1: "tr A", 2: "a(1,1)", 3: "a(2,2)", 4: "a(3,3)"}


def _vec(v, fmt="{:+.9f}"):
    # + 0.0 turns a negative zero into zero, so that it prints as +0.
    return "(" + ", ".join("nan" if not _finite(x) else fmt.format(x + 0.0) for x in v) + ")"


def _matrix_lines(name, A):
    rows = ["[" + " ".join(f"{x:+.9f}" for x in row) + "]" for row in A]
    pad = " " * (len(name) + 3)
    return [f"{name} = {rows[0]}", *(pad + row for row in rows[1:])]


def _input_lines(option, values):
    """The input as parsed (not the raw text, which may hold tabs or newlines), 80 columns."""
    if option == "matrix":
        rows = (",".join(f"{x:.10g}" for x in row) for row in values.reshape(3, 3))
        return ["input --matrix, row by row:", *(f"  {row}" for row in rows)]
    return [f"input --{option} " + ",".join(f"{x:.10g}" for x in values)]


def _teach(rec, option, values):
    import numpy as np

    from adcs_cli.cli.teaching import prose, show, unbroken

    A = np.asarray(rec["A_body_from_eci"])
    q = rec["q_xyzw"]
    roll, pitch, yaw = rec["euler_321_deg"]
    lines = [
        "One attitude, every representation",
        *_input_lines(option, values),
        *(f"  ({note})" for note in rec["input_notes"]),
        "",
        prose(
            "A_body_from_eci writes inertial components in the body frame: "
            f"{unbroken('v_body = A v_eci')} (the thesis' R^bi, eqs. 1-2). It is passive: it "
            "turns the axes, not the vector."
        ),
        *_matrix_lines("A_body_from_eci", A),
        "",
        prose("q_xyzw, ours (thesis A_to_q): vector part first, scalar last, q4 >= 0,"),
        "  A(q) = (q4^2 - |q|^2) I + 2 q q^T - 2 q4 [q x]",
        f"  q_xyzw = {_vec(q)}",
        "",
        prose(f"Rotation vector: the frame turns by phi = {rec['rotation_angle_deg']:.9f} deg"),
    ]
    if rec["rotation_axis"] is None:
        lines.append("  (no rotation: the axis is undefined)")
    else:
        lines.append(
            prose(
                f"  about e = {_vec(rec['rotation_axis'], '{:+.6f}')}; components turn by -phi",
                hang=4,
            )
        )
    lines += [
        f"  rotation_vector_rad = phi e = {_vec(rec['rotation_vector_rad'])}",
        "",
        prose(
            f"3-2-1 Euler angles: {unbroken('A = R1(roll) R2(pitch) R3(yaw)')} (yaw about z first)"
        ),
        prose(f"  roll = {roll:+.6f} deg, pitch = {pitch:+.6f} deg, yaw = {yaw:+.6f} deg"),
    ]
    if rec["gimbal_lock"]:
        lines.append(
            prose(
                "  Gimbal lock: at pitch = +-90 deg roll and yaw turn about the same axis, so "
                "only their difference (or sum) is defined; roll is set to 0, yaw has it all."
            )
        )
    elif abs(abs(pitch) - 90.0) < 1.0:
        lines.append(
            prose("  Near gimbal lock (pitch within 1 deg of +-90): roll and yaw are ill-defined.")
        )
    lines += [
        "",
        "viser (the body node under the ECI node), scalar first:",
        "  q_wxyz_viser = (q4, q1, q2, q3)",
        f"               = {_vec(rec['q_wxyz_viser'])}",
        prose(
            "  viser's rotation R(wxyz) maps body coordinates into ECI, which is A^T: the same "
            "four numbers reordered, no conjugate."
        ),
        "",
        "scipy.spatial.transform.Rotation (active rotations, scalar last):",
        "  scipy_quat_xyzw = Rotation.from_matrix(A).as_quat()",
        f"                  = {_vec(rec['scipy_quat_xyzw'])}",
        prose(
            "  = (-q1, -q2, -q3, q4), the conjugate: scipy's matrix of a quaternion has "
            f"{unbroken('+2 w [v x]')} where ours has {unbroken('-2 q4 [q x]')}. "
            "Rotation.from_matrix(A).apply(v_eci) is v_body; the body's orientation in scipy "
            "is Rotation.from_quat(q_xyzw) (= A^T).",
            hang=4,
        ),
        "",
        *_listing_lines(rec, A),
    ]
    show(lines, markup=False)


def _listing_lines(rec, A):
    import numpy as np

    from adcs_cli.cli.teaching import prose, unbroken

    k, s = rec["thesis_listing_branch"], rec["shepperd_branch"]
    q4 = 0.5 * np.sqrt(max(1.0 + np.trace(A), 0.0))
    lines = [
        prose(
            "The thesis' A_to_q listing: "
            f"{unbroken('branch = max([q(4), a(1,1), a(2,2), a(3,3)]),')}"
        ),
        f"  q(4) = 0.5 sqrt(1 + tr A) = {q4:.6f}, tr A = {np.trace(A):+.6f},",
        f"  a(1,1), a(2,2), a(3,3) = {A[0, 0]:+.6f}, {A[1, 1]:+.6f}, {A[2, 2]:+.6f}",
        prose(
            f"  listing:  branch {k} ({LISTING_TERMS[k]} largest), divides by "
            f"{BRANCH_DIVIDES[k]} = {rec['thesis_listing_divisor']:.6g}",
            hang=12,
        ),
        prose(
            f"  Shepperd: branch {s} ({SHEPPERD_TERMS[s]} largest of tr A, a(1,1), a(2,2), "
            f"a(3,3)), divides by {BRANCH_DIVIDES[s]} = {rec['shepperd_divisor']:.6g} "
            "(never below 2)",
            hang=12,
        ),
        f"  listing's q_xyzw = {_vec(rec['thesis_listing_q_xyzw'])}",
    ]
    if not rec["thesis_listing_differs"]:
        lines.append(
            prose(
                "  the same as q_xyzw to rounding"
                + ("" if k == s else " (another branch, with a divisor large enough)")
            )
        )
    elif not all(map(_finite, rec["thesis_listing_q_xyzw"])):
        lines.append(prose("  the listing divides by zero: it has no answer for this matrix."))
    else:
        lines.append(
            prose(
                f"  it differs from q_xyzw by {rec['thesis_listing_error_rad']:.1e} rad: "
                f"{rec['thesis_listing_digits_lost']:.1f} digits lost to the small divisor, "
                "which in float32 on a microcontroller is that many of only 7."
            )
        )
    lines.append(
        prose(
            "  The listing compares q4 (0 to 1) with a(i,i) (-1 to 1); Shepperd compares tr A "
            "with a(i,i), i.e. picks the largest |q_k| (errata chapter, point 8)."
        )
    )
    return lines
