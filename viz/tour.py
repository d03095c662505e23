"""The guided tour: seven steps in the order of the thesis (and of the CLI and the tutorials).

What each step says is data in :mod:`adcs_cli.lessons` (written once: the CLI prints the lessons
it shares with the tour). Here is how each step sets the scene: the time, the layers, a setting
such as the shadow model, and a camera that shows what the text describes.

A step's camera is chosen, not fixed: from a preferred direction (the Sun's side, the orbit
normal, the body's diagonal...) it turns away by as little as needed until every point the text
talks about is in the picture and not behind the Earth (:func:`frame`). So a step works for any
satellite at any time.
"""

import shlex
from dataclasses import dataclass, field

import numpy as np

from adcs_cli import lessons
from adcs_viz import camera as cam
from adcs_viz.markup import code_html, escape

ALL_OFF = {
    "j2000_axes": False,
    "ecef_axes": False,
    "orbit": False,
    "body_true": False,
    "body_est": False,
    "cones": False,
    "body_filter": False,
    "filter_cones": False,
    "sun": False,
    "bfield": False,
    "field_lines": False,
    "shadow": False,
    "sensors": False,
    "albedo": False,
}


def _layers(*on):
    layers = dict(ALL_OFF)
    layers.update({key: True for key in on})
    return layers


@dataclass(frozen=True)
class TourStep:
    """How one step sets the scene; its words are ``lessons.TOUR[index]``.

    ``time`` is minutes from the tour's start (the slider's centre), ``"eclipse"`` for the
    middle of the first eclipse within a day, or ``"day"`` for the next pass over the subsolar
    point (satellite sunlit, between the Sun and the Earth). ``framing`` names the camera rule
    of :data:`FRAMINGS`, ``distance`` its distance in Earth radii.
    """

    words: lessons.TourText
    time: object
    layers: dict
    framing: str
    distance: float
    earth_fixed: bool = False
    settings: dict = field(default_factory=dict)
    cone_scale: float = 1.0


STEPS = (
    TourStep(lessons.TOUR[0], 0.0, _layers("j2000_axes", "ecef_axes"), "axes", 5.4),
    TourStep(lessons.TOUR[1], "day", _layers("j2000_axes", "sun", "orbit"), "terminator", 4.6),
    TourStep(lessons.TOUR[2], "day", _layers("sensors", "body_true", "sun"), "faces", 0.14),
    TourStep(lessons.TOUR[3], "day", _layers("orbit", "j2000_axes"), "orbit-normal", 4.4),
    TourStep(
        lessons.TOUR[4],
        "eclipse",
        _layers("shadow", "orbit", "sun"),
        "shadow-side",
        4.0,
        settings={"shadow_model": "conical"},
    ),
    TourStep(
        lessons.TOUR[5],
        "day",
        _layers("ecef_axes", "bfield", "field_lines", "orbit"),
        "field",
        2.6,
        earth_fixed=True,
    ),
    TourStep(
        lessons.TOUR[6],
        "day",
        _layers("body_true", "body_est", "cones", "sun", "bfield"),
        "body",
        0.17,
        cone_scale=3.0,
    ),
)

# The "Overview" button: every layer on, the day side and the terminator.
OVERVIEW = TourStep(
    lessons.TourText("Overview", "", "", ""), None, {}, "terminator", 4.6, cone_scale=1.0
)
OVERVIEW_TEXT = (
    "**Overview**: every layer at once (the Display folder switches them). Back and Next "
    "continue the tour."
)


def markdown(index, values):
    """The tour panel's markdown for step ``index``, with the current ``values`` filled in.

    Every value is escaped (:func:`adcs_viz.markup.escape`): names and paths come from files.
    """
    words = STEPS[index].words
    text = words.text.format(**{k: escape(v) for k, v in values.items()})
    return (
        f"**{index + 1}. {words.title}** ({words.equations}) &nbsp; {index + 1}/{len(STEPS)}"
        f"\n\n{text}\n\nSame numbers on the command line:"
    )


def command_html(index, values):
    """The step's command with the current values, for the panel's HTML element (wrapped)."""
    words = STEPS[index].words
    if values.get("no_estimate") and words.no_command:
        return code_html(words.no_command)
    return code_html(words.command.format(**values))


def shell_word(text):
    """``text`` quoted for a POSIX shell, so that a pasted command does what it shows."""
    return shlex.quote(str(text))


# --- cameras ------------------------------------------------------------------------------------


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _perpendicular(v, hint):
    """A unit vector perpendicular to unit ``v``, as close to ``hint`` as possible."""
    p = np.asarray(hint, dtype=float) - np.dot(hint, v) * np.asarray(v)
    if np.linalg.norm(p) < 1e-6:
        p = np.cross(v, [1.0, 0.0, 0.0] if abs(v[0]) < 0.9 else [0.0, 1.0, 0.0])
    return _unit(p)


@dataclass(frozen=True)
class Geometry:
    """The state's vectors in the world the camera sees (J2000, or ECEF in the Earth-fixed view).

    ``sun`` is the Earth-to-Sun unit vector, ``sun_from_sat`` the satellite-to-Sun one; the
    body axes are rows, as in ``A_body_from_eci``.
    """

    sat: np.ndarray
    radial: np.ndarray
    along: np.ndarray
    normal: np.ndarray
    sun: np.ndarray
    sun_from_sat: np.ndarray
    b_tip: np.ndarray
    body_axes: np.ndarray
    est_axes: np.ndarray
    sun_body: np.ndarray


def geometry(s, *, earth_fixed):
    """The :class:`Geometry` of a scalar state ``s``."""
    from adcs_viz.scene import B_ARROW_PER_NT
    from adcs_viz.state import SCENE_UNIT_KM

    A = s.A_ecef_from_j2000 if earth_fixed else np.eye(3)
    radial = _unit(A @ s.r_j2000_km)
    normal = _unit(A @ np.cross(s.r_j2000_km, s.v_j2000_km_s))
    est = s.A_body_from_eci_est if bool(s.has_estimate) else s.A_body_from_eci
    return Geometry(
        sat=A @ (s.r_j2000_km / SCENE_UNIT_KM),
        radial=radial,
        along=np.cross(normal, radial),
        normal=normal,
        sun=_unit(A @ s.sun_j2000_unit),
        sun_from_sat=_unit(A @ s.sun_from_sat_j2000_unit),
        b_tip=A @ (B_ARROW_PER_NT * s.b_j2000_nT),
        body_axes=s.A_body_from_eci @ A.T,
        est_axes=est @ A.T,
        sun_body=np.asarray(s.sun_body_unit, dtype=float),
    )


@dataclass(frozen=True)
class Shot:
    """What a framing asks for: the point looked at, the preferred direction from it to the
    camera, and the points that must be seen (``targets(scale)``: in the picture, not behind
    the Earth; ``against_space``: not in front of the Earth's disc either). The satellite is
    always one of them."""

    look_at: np.ndarray
    preferred: np.ndarray
    targets: object  # callable: satellite scale -> (N, 3) points
    against_space: tuple = ()
    in_frame: tuple = ()  # points to keep in the picture, seen or behind the Earth


def _axes_shot(g):
    """Step 1: the three J2000 axes and the satellite, from the octant between them."""
    from adcs_viz.scene import J2000_LABEL_AT

    diagonal = _unit([1.0, 1.0, 0.8])
    return Shot(
        np.zeros(3),
        _unit(diagonal + 0.8 * g.sun),
        lambda k: np.vstack([J2000_LABEL_AT, g.sat]),
    )


def _terminator_shot(g):
    """The lit half and the night half side by side: the camera 80° from the Sun, looking at
    the middle of the Sun ray (drawn at the scale of a camera this far)."""
    from adcs_viz.scene import SUN_ARROW_LENGTH, sun_ray_scale

    side = _perpendicular(g.sun, g.sat - np.dot(g.sat, g.sun) * g.sun + [0.0, 0.0, 0.3])
    preferred = _unit(np.cos(np.deg2rad(80.0)) * g.sun + np.sin(np.deg2rad(80.0)) * side)
    middle = 0.5 * sun_ray_scale(cam.SAT_SCALES[-1]) * SUN_ARROW_LENGTH
    return Shot(
        g.sat + middle * g.sun_from_sat,
        _unit(preferred + [0.0, 0.0, 0.25]),
        lambda k: np.vstack([g.sat, g.sat + sun_ray_scale(k) * SUN_ARROW_LENGTH * g.sun_from_sat]),
    )


def _faces_shot(g):
    """Step 3: close to the satellite, on its sunny side, so that the lit faces face us."""
    from adcs_viz.scene import BODY_AXIS_LENGTH

    octant = np.sign(g.sun_body) + 1e-3  # the lit faces' octant, in body axes
    towards_lit = _unit(octant @ g.body_axes)  # ... in the world
    away_from_sun = _perpendicular(g.sun_from_sat, towards_lit - g.sun_from_sat)
    preferred = _unit(0.55 * g.sun_from_sat + 0.85 * away_from_sun + 0.3 * towards_lit)
    return Shot(
        g.sat,
        preferred,
        lambda k: g.sat + k * 1.2 * BODY_AXIS_LENGTH * g.body_axes,
    )


def _orbit_normal_shot(g):
    """Step 4: the orbit plane from above, the satellite on its track."""
    ring = np.stack([np.cos(a) * g.radial + np.sin(a) * g.along for a in np.linspace(0, 6.3, 12)])
    radius = float(np.linalg.norm(g.sat))
    # From the side of the plane away from the Sun: the white sunlit arc and the blue shadow
    # arc both stand out against the night side and the sky.
    away = -g.normal if np.dot(g.normal, g.sun) > 0 else g.normal
    return Shot(
        np.zeros(3),
        away,
        lambda k: g.sat[None, :],
        in_frame=tuple(radius * ring),
    )


def _shadow_side_shot(g):
    """Step 5: the shadow from the side, the dark satellite against the sky in it."""
    across = _perpendicular(g.sun, g.normal)
    look_at = 0.5 * g.sat - 0.4 * g.sun
    return Shot(
        look_at,
        _unit(across + 0.35 * g.along - 0.2 * g.sun),
        lambda k: g.sat[None, :],
        against_space=(g.sat,),
    )


def _field_shot(g):
    """Step 6: the satellite, its field arrow and the field lines around, from outside."""
    preferred = _unit(1.2 * g.radial + 1.0 * g.along + 0.8 * g.normal)
    return Shot(
        g.sat,
        preferred,
        lambda k: np.vstack([g.sat, g.sat + k * g.b_tip]),
    )


def _outward_diagonal(g):
    """Of the body's eight diagonals (±1, ±1, ±1), the one that points most away from the Earth:
    seen along it, the three axes are equally foreshortened, and the Earth is behind."""
    corners = np.array([[a, b, c] for a in (1, -1) for b in (1, -1) for c in (1, -1)], float)
    directions = corners @ g.body_axes / np.sqrt(3.0)
    return directions[np.argmax(directions @ g.radial)]


def _body_shot(g):
    """Step 7: along a body diagonal, so that all three axes and their estimates show."""
    from adcs_viz.scene import EST_AXIS_LENGTH

    diagonal = _outward_diagonal(g)
    return Shot(
        g.sat,
        diagonal,
        lambda k: g.sat + k * EST_AXIS_LENGTH * np.vstack([g.body_axes, g.est_axes]),
    )


FRAMINGS = {
    "axes": _axes_shot,
    "terminator": _terminator_shot,
    "faces": _faces_shot,
    "orbit-normal": _orbit_normal_shot,
    "shadow-side": _shadow_side_shot,
    "field": _field_shot,
    "body": _body_shot,
}
MARGIN_PX = 40  # targets stay this far inside the picture's edges
# Earth radii from the centre: a close-up camera stays well above the satellite's altitude, so
# that it looks at the satellite with the Earth behind it, never skimming (or in) the Earth.
MIN_CAMERA_RADIUS = 1.12


def _candidate_directions(preferred):
    """``preferred`` first, then directions turned from it by 8°, 16° ... 88°, all around."""
    p = _unit(preferred)
    u = _perpendicular(p, [0.0, 0.0, 1.0])
    w = np.cross(p, u)
    yield p
    for tilt in np.deg2rad(np.arange(8.0, 89.0, 8.0)):
        for turn in np.deg2rad(np.arange(0.0, 360.0, 30.0)):
            yield np.cos(tilt) * p + np.sin(tilt) * (np.cos(turn) * u + np.sin(turn) * w)


def _in_picture(camera, points):
    pixels, depth = cam.project(camera, points)
    return (
        (depth > 0)
        & (pixels[:, 0] > MARGIN_PX)
        & (pixels[:, 0] < camera.width_px - MARGIN_PX)
        & (pixels[:, 1] > MARGIN_PX)
        & (pixels[:, 1] < camera.height_px - MARGIN_PX)
    )


def seen(camera, shot, scale, sat):
    """Which of the things ``shot`` asks for ``camera`` shows (satellite drawn at ``scale``)."""
    points = np.vstack([sat, np.atleast_2d(shot.targets(scale))])
    ok = _in_picture(camera, points) & ~cam.hidden_by_earth(camera.position, points)
    if shot.in_frame:
        ok = np.append(ok, _in_picture(camera, np.array(shot.in_frame)))
    if shot.against_space:
        ok = np.append(ok, ~cam.in_front_of_earth(camera, np.array(shot.against_space)))
    return ok


def frame(step, s, *, viewport=cam.VIEWPORT_PX):
    """The :class:`~adcs_viz.camera.Camera` of ``step`` at the state ``s``, and its sat scale.

    The first direction of :func:`_candidate_directions` (outside the Earth) from which the
    camera sees every target; if none does, the first that sees the most.
    """
    g = geometry(s, earth_fixed=step.earth_fixed)
    shot = FRAMINGS[step.framing](g)
    width, height = viewport
    best, best_count = None, -1
    for direction in _candidate_directions(shot.preferred):
        position = shot.look_at + step.distance * direction
        if np.linalg.norm(position) < MIN_CAMERA_RADIUS:
            continue
        camera = cam.Camera(tuple(position), tuple(shot.look_at), width_px=width, height_px=height)
        scale = cam.satellite_scale(np.linalg.norm(position - g.sat))
        ok = seen(camera, shot, scale, g.sat)
        if ok.all():
            return camera, scale
        if ok.sum() > best_count:
            best, best_count = (camera, scale), int(ok.sum())
    return best
