"""The 3D scene: builds the handles on a viser server once, then moves them for each state.

Scene tree (unit: one Earth radius; z = north, viser's "up"):

    /ambient                   weak ambient light (night side not pitch black)
    /eci                       J2000 frame (turned only in the Earth-fixed view)
    /eci/sunlight              directional light at 10 sun_hat: the day/night terminator
    /eci/axes, /eci/labels/*   J2000 axes, X toward the vernal equinox
    /eci/ecef                  ECEF frame, turned by A_ecef_from_j2000 (GMST + precession)
    /eci/ecef/earth            Blue Marble sphere; /eci/ecef/axes ECEF axes; field lines
    /eci/orbit                 one orbital period from SGP4, dark where it is in shadow
    /eci/shadow                Earth's shadow (cylinder, or umbra and penumbra cones)
    /eci/sat                   satellite position
    /eci/sat/body              true attitude: box, RGB axes, lit sun-sensor faces
    /eci/sat/est               SVD estimate: pale dashed axes and 1-sigma uncertainty cones
    /eci/sat/filt              filter (MEKF) estimate: dotted warm axes and 1-sigma cones
    /eci/sat/sun, /eci/sat/b   Sun direction and magnetic field vectors
    /eci/sat/albedo            Earth albedo: the vector the sunlit ground adds to the Sun reading
    /eci/albedo                the ground the satellite sees: horizon circle, sunlit part filled

The satellite box and the vectors are drawn hundreds of kilometres long so that they can be seen
at all; positions and directions are true, sizes are not. Seen from far away they are drawn
larger still (:func:`adcs_viz.camera.satellite_scale`, "not to scale, x N" on the satellite's
label). viser's scale of a node does not reach its children, so :meth:`Scene.set_sat_scale`
scales each node under ``/eci/sat`` itself.

Labels are few and kept apart: a label whose anchor the Earth hides from the camera is hidden
(:func:`adcs_viz.camera.hidden_by_earth`; labels are drawn over everything otherwise), and the
satellite's small labels (body axes, faces) are shown only in close-ups (scale x1).
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adcs_cli.core import eclipse
from adcs_viz import camera as cam
from adcs_viz import state as st
from adcs_viz.convert import node_wxyz, wxyz_from_q_xyzw

# Shipped with the package (provenance in viz/data/README.md).
EARTH_IMAGE = Path(__file__).parent / "data" / "earth_bluemarble_2048x1024.jpg"

# Sizes in Earth radii (see the module docstring: not to scale).
# At x1 the body axes and the estimate's stay above the Earth at 350 km (0.055 Earth radii),
# so a nadir-pointing z axis is not drawn into the globe.
SAT_BOX = 0.011  # 70 km
BODY_AXIS_LENGTH = 0.034
EST_AXIS_LENGTH = 1.55 * BODY_AXIS_LENGTH  # longer than the truth: both show when they agree
EST_DASHES = 8  # dashes per estimated axis
# The filter's estimate: longer still and dotted, so that truth, SVD and filter all show when
# they agree (issue 12).
FILTER_AXIS_LENGTH = 1.3 * EST_AXIS_LENGTH
FILTER_DOTS = 16
FILTER_DUTY = 0.35  # the dotted line's share of drawn length
SUN_ARROW_LENGTH = 0.15
B_ARROW_PER_NT = 0.025 / 10000.0  # 0.025 Earth radii per 10 000 nT
J2000_AXIS_LENGTH = 1.9
ECEF_AXIS_LENGTH = 1.45
SHADOW_LENGTH = 8.0

SUN_RGB = (255, 200, 0)
B_RGB = (230, 60, 230)
TRUE_AXIS_RGB = ((230, 30, 30), (30, 200, 30), (40, 90, 255))
EST_AXIS_RGB = ((255, 160, 160), (170, 255, 170), (150, 210, 255))
FILTER_AXIS_RGB = ((255, 120, 0), (190, 255, 0), (0, 255, 220))  # saturated x, y, z: the filter
ECEF_AXIS_RGB = ((200, 200, 200),) * 3  # light grey, labelled: unlike J2000 red/green/blue
# The track is white where sunlit and blue (darker, and visible on the black sky) in the umbra;
# the dipole field lines are pink, of B's magenta family, and nothing like the track.
ORBIT_RGB = {"sunlit": (235, 235, 235), "penumbra": (235, 140, 40), "umbra": (0, 60, 255)}
FIELD_LINE_RGB = (220, 100, 220)
SHADOW_RGB = (110, 110, 170)
FACE_LIT_RGB = np.array([255.0, 230.0, 40.0])
# Earth albedo: cyan, unlike anything else in the scene and unlike the Blue Marble's oceans
# (dark blue, little green) and land (green, brown). The fill is lit by the Sun lamp, so it is
# brightest where the ground is lit head-on, as the albedo's m . s is.
ALBEDO_RGB = (140, 255, 200)  # the arrow: mint, so that it shows over the fill
MEASURED_SUN_RGB = (255, 240, 170)  # the measured Sun s + a: a paler Sun colour, dashed
CAP_FILL_RGB = (0, 220, 255)
CAP_EDGE_RGB = (150, 240, 255)
CAP_RADIUS = 1.004  # the sunlit patch 25 km above the ground (the globe's facets dip 4 km)
CAP_LINE_RADIUS = 1.006

LAYERS = {
    "j2000_axes": "J2000 axes",
    "ecef_axes": "ECEF axes",
    "orbit": "Orbit track",
    "body_true": "True body axes",
    "body_est": "Estimated body axes",
    "cones": "Uncertainty cones",
    "body_filter": "Filter (MEKF) axes",
    "filter_cones": "Filter 1σ cones",
    "sun": "Sun vector",
    "bfield": "B vector",
    "field_lines": "Dipole field lines",
    "shadow": "Earth's shadow",
    "sensors": "Sun-sensor faces",
    "albedo": "Earth albedo",
}
DEFAULT_LAYERS = {key: key != "field_lines" for key in LAYERS}


def _swatch(*colours):
    return "".join(f'<span style="color:rgb{tuple(c)}">■</span>' for c in colours)


LEGEND_MARKDOWN = "\n".join(
    [
        f"- {_swatch(*TRUE_AXIS_RGB)} true body x y z: thick, solid",
        f"- {_swatch(*EST_AXIS_RGB)} SVD estimate x̂ ŷ ẑ: thin, **dashed**, longer; 1σ cones",
        f"- {_swatch(*FILTER_AXIS_RGB)} filter (MEKF) x̃ ỹ z̃: **dotted**, longest; its 1σ cones "
        "grow through eclipse and shrink at the exit",
        f"- {_swatch(SUN_RGB)} Sun direction, {_swatch(B_RGB)} magnetic field B, "
        f"{_swatch(FIELD_LINE_RGB)} dipole field lines",
        f"- {_swatch(*TRUE_AXIS_RGB)} J2000 axes (long), {_swatch(ECEF_AXIS_RGB[0])} ECEF axes",
        f"- orbit: {_swatch(*ORBIT_RGB.values())} sunlit, penumbra, umbra; "
        f"box: {_swatch(*st.SAT_RGB.values())}",
        f"- {_swatch(ALBEDO_RGB)} Earth albedo a, added at the Sun ray's tip (the ray is "
        f"1 I_max), {_swatch(MEASURED_SUN_RGB)} dashed: the measured Sun s + a; "
        f"{_swatch(CAP_EDGE_RGB, CAP_FILL_RGB)} the ground in view, inside its horizon circle, "
        "filled where it is sunlit",
        "- 1 unit = 1 Earth radius (6378 km). The satellite and its arrows are not to scale; "
        '"x N" on its label: drawn N times larger still, seen from far away.',
    ]
)


@dataclass(frozen=True)
class View:
    """Display choices: layer visibility, inertial or Earth-fixed view, cone exaggeration."""

    layers: tuple = tuple(sorted(DEFAULT_LAYERS.items()))
    earth_fixed: bool = False
    cone_scale: float = 1.0

    def on(self, key):
        """Is the layer ``key`` shown?"""
        return dict(self.layers)[key]

    def with_layers(self, **changes):
        """A copy with some layers switched."""
        layers = dict(self.layers)
        layers.update(changes)
        return View(tuple(sorted(layers.items())), self.earth_fixed, self.cone_scale)


# --- geometry ------------------------------------------------------------------------------


def earth_geometry(*, n_lat=64, n_lon=128):
    """The Earth as a lat/lon sphere in ECEF (radius 1): ``(vertices, faces, uv)``.

    Vertices ``(cos lat cos lon, cos lat sin lon, sin lat)`` with the seam column duplicated so
    the texture wraps; uv = ((lon + 180)/360, (lat + 90)/180), v = 0 at the south (OpenGL),
    which matches the equirectangular image (lon -180 at the left edge).
    """
    lat = np.linspace(-np.pi / 2, np.pi / 2, n_lat + 1)
    lon = np.linspace(-np.pi, np.pi, n_lon + 1)
    lon_grid, lat_grid = np.meshgrid(lon, lat)
    vertices = np.stack(
        [
            np.cos(lat_grid) * np.cos(lon_grid),
            np.cos(lat_grid) * np.sin(lon_grid),
            np.sin(lat_grid),
        ],
        axis=-1,
    ).reshape(-1, 3)
    uv = np.stack([(lon_grid + np.pi) / (2 * np.pi), (lat_grid + np.pi / 2) / np.pi], -1)
    i, j = np.meshgrid(np.arange(n_lat), np.arange(n_lon), indexing="ij")
    a = (i * (n_lon + 1) + j).ravel()
    b, c, d = a + 1, a + n_lon + 1, a + n_lon + 2
    faces = np.concatenate([np.stack([a, b, d], -1), np.stack([a, d, c], -1)])
    return vertices, faces, uv.reshape(-1, 2)


def earth_glb(**resolution):
    """The textured Earth (:func:`earth_geometry`, the Blue Marble JPEG embedded) as GLB bytes."""
    from adcs_viz import glb

    return glb.textured_mesh(*earth_geometry(**resolution), EARTH_IMAGE.read_bytes())


def unit_cone(segments=32):
    """A cone with its apex at the origin and a base of radius 1 at z = 1 (vertices, faces)."""
    angle = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    rim = np.stack([np.cos(angle), np.sin(angle), np.ones_like(angle)], -1)
    vertices = np.concatenate([[[0.0, 0.0, 0.0]], rim, [[0.0, 0.0, 1.0]]])
    k = np.arange(segments)
    side = np.stack([np.zeros_like(k), 1 + k, 1 + (k + 1) % segments], -1)
    cap = np.stack([np.full_like(k, segments + 1), 1 + (k + 1) % segments, 1 + k], -1)
    return vertices, np.concatenate([side, cap])


def frustum(radius_start, radius_end, length, segments=48):
    """An open tube along local +z from radius_start (z = 0) to radius_end (z = length)."""
    angle = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack([np.cos(angle), np.sin(angle)], -1)
    near = np.concatenate([ring * radius_start, np.zeros((segments, 1))], -1)
    far = np.concatenate([ring * radius_end, np.full((segments, 1), length)], -1)
    k = np.arange(segments)
    n = (k + 1) % segments
    faces = np.concatenate(
        [np.stack([k, n, segments + n], -1), np.stack([k, segments + n, segments + k], -1)]
    )
    return np.concatenate([near, far]), faces


def q_xyzw_along(direction):
    """``q_xyzw`` of a frame whose local +z is the unit vector ``direction`` (J2000).

    The shortest turn from J2000's z: by the angle phi between z and d about the axis z x d,
    q = (e sin(phi/2), cos(phi/2)) = (z x d, 1 + z . d) / norm, since z x d = e sin(phi) and
    1 + cos(phi) = 2 cos^2(phi/2) (the axis-angle quaternion, Markley & Crassidis 2014, sec. 2.9.3).
    The frame's x and y are then whatever that turn makes them: only for shapes symmetric about
    their z axis (the shadow). Undefined for d = -z, where any axis perpendicular to z does:
    x is taken.
    """
    d = np.asarray(direction, dtype=float)
    q = np.array([-d[1], d[0], 0.0, 1.0 + d[2]])  # (z x d, 1 + z . d)
    size = np.linalg.norm(q)
    return q / size if size > 1e-12 else np.array([1.0, 0.0, 0.0, 0.0])


# Rows: the local axes of the cone for body axis i, written in the body frame (local z = axis i).
CONE_FRAMES = (
    np.array([[0.0, 1, 0], [0, 0, 1], [1, 0, 0]]),
    np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]]),
    np.eye(3),
)
AXIS_POINTS = np.array([[[0, 0, 0], e] for e in np.eye(3)]) * BODY_AXIS_LENGTH

# Labels and where they sit in their parent's coordinates (satellite labels: before scaling).
J2000_LABELS = ("X J2000 (vernal equinox ♈)", "Y J2000", "Z J2000 (mean pole of J2000)")
J2000_LABEL_AT = np.eye(3) * (J2000_AXIS_LENGTH + 0.05)
ECEF_LABELS = ("X ECEF (Greenwich)", "Y ECEF (90° E)", "Z ECEF (north)")
ECEF_LABEL_AT = np.eye(3) * (ECEF_AXIS_LENGTH + 0.04)
# The name sits this far above (or below) the box, as the camera sees it: farther in close-ups,
# where the face labels surround the box.
SAT_LABEL_DISTANCE = 0.9 * SAT_BOX
SAT_LABEL_DISTANCE_CLOSE = 2.4 * SAT_BOX
TRUE_LABEL_AT = np.eye(3) * (BODY_AXIS_LENGTH + 0.003)
EST_LABEL_AT = np.eye(3) * (EST_AXIS_LENGTH + 0.003)
FILTER_LABEL_AT = np.eye(3) * (FILTER_AXIS_LENGTH + 0.003)
FACE_THICKNESS = SAT_BOX * 0.04
FACE_AT = st.sensors.FACE_NORMALS_BODY * (SAT_BOX / 2 + FACE_THICKNESS)
FACE_LABEL_OFFSET = st.sensors.FACE_NORMALS_BODY * 0.6 * SAT_BOX


def dashed_axes(length, dashes, *, duty=0.6, rgb=EST_AXIS_RGB):
    """Line segments (3 dashes, 2, 3) along body x, y, z, and their colours: an estimate.

    ``duty`` is the dash's share of each period (0.6: 60 % dash, 40 % gap).
    """
    starts = np.arange(dashes) / dashes
    ends = starts + duty / dashes
    along = length * np.stack([starts, ends], axis=-1)  # (dashes, 2)
    points = (along[None, :, :, None] * np.eye(3)[:, None, None, :]).reshape(-1, 2, 3)
    colors = np.repeat(np.array(rgb, dtype=np.uint8), dashes, axis=0)
    return points, np.repeat(colors[:, None, :], 2, axis=1)


ALBEDO_HEAD_LENGTH = 0.008


MEASURED_DASHES = 16


def albedo_arrow_points(s):
    """The albedo arrow's tail and tip at x1, from the satellite (J2000, Earth radii).

    The tail is the Sun ray's tip ``L s``, the tip ``L (s + a)``, with ``L`` the ray's length
    for 1 I_max: the dashed line to it is the direction eqs. (13)-(17) measure.
    """
    s_tip = SUN_ARROW_LENGTH * s.sun_from_sat_j2000_unit
    return s_tip, s_tip + SUN_ARROW_LENGTH * s.albedo_vector_j2000


def dashes_between(start, end, dashes):
    """Line segments (dashes, 2, 3) of a dashed line from ``start`` to ``end`` (60 % dash)."""
    f = np.arange(dashes) / dashes
    along = np.stack([f, f + 0.6 / dashes], axis=-1)[..., None]  # (dashes, 2, 1)
    return start + along * (np.asarray(end) - start)


def albedo_label(size, tilt_deg):
    """The albedo arrow's label: its size in I_max and the tilt it gives the Sun vector."""
    tilt = "no direct Sun" if np.isnan(tilt_deg) else f"Sun tilted {float(tilt_deg):.1f}°"
    return f"albedo {size:.3f} I_max, {tilt}"


def face_label(k, reading, albedo_reading):
    """A lit face's label: its reading, and the part of it that is albedo (when there is)."""
    text = f"{st.sensors.FACE_NAMES[k]} {reading:.3f}"
    return text + f" (albedo {albedo_reading:.3f})" if albedo_reading >= 0.0005 else text


def cap_faces(rays, points):
    """Triangles of a surface through ``rays`` x ``points`` vertices (ray-major), rays joined
    in a ring: the strands of :func:`adcs_cli.core.albedo.sunlit_cap`, in increasing azimuth
    along the horizon, each from its inner end to the horizon. Counter-clockwise seen from
    outside, so that the Sun lamp lights the side that faces it (checked in the tests).
    """
    j, k = np.meshgrid(np.arange(rays), np.arange(points - 1), indexing="ij")
    a = j * points + k
    b = ((j + 1) % rays) * points + k
    faces = np.concatenate([np.stack([a, b + 1, b], -1), np.stack([a, a + 1, b + 1], -1)])
    return faces.reshape(-1, 3).astype(np.uint32)


def closed_segments(ring):
    """Line segments (J, 2, 3) joining the points of a closed ring (J, 3) in order."""
    return np.stack([ring, np.roll(ring, -1, axis=0)], axis=1)


def orbit_segments(window):
    """Line segments (N-1, 2, 3) of the orbit window and their colours by shadow state."""
    points = window.r_j2000_km / st.SCENE_UNIT_KM
    segments = np.stack([points[:-1], points[1:]], axis=1)
    shadow = np.asarray(window.shadow)[:-1]
    colors = np.array([ORBIT_RGB[str(s)] for s in shadow], dtype=np.uint8)
    return segments, np.repeat(colors[:, None, :], 2, axis=1)


# --- the scene -----------------------------------------------------------------------------


class Scene:
    """All scene handles of one server, and :meth:`update` to move them to a state."""

    def __init__(self, server, *, texture=True):
        self.server = server
        self.scene = server.scene
        self.handles = {}
        self.sat_scale = 1
        self._configure_lighting()
        self._build_frames(texture)
        self._build_satellite()
        self._build_shadow()
        self._build_albedo()
        self.albedo_cap = None  # the SunlitCap drawn last (None while the layer is off)
        self.field_lines = None
        self.orbit = None
        self.filter_q_xyzw = None  # the filter's estimate as drawn, when it is

    # building ---------------------------------------------------------------------------

    def _add(self, key, handle):
        self.handles[key] = handle
        return handle

    def _configure_lighting(self):
        self.scene.configure_default_lights(enabled=False)
        self.scene.configure_environment_map(hdri=None)
        self.scene.set_up_direction("+z")
        # Weak: the night side stays visible, and the terminator sharp.
        self._add("ambient", self.scene.add_light_ambient("/ambient", intensity=0.3))

    def _build_frames(self, texture):
        add = self.scene
        self._add("eci", add.add_frame("/eci", show_axes=False))
        self._add("sunlight", add.add_light_directional("/eci/sunlight", intensity=3.0))
        self._add(
            "j2000_axes",
            add.add_frame("/eci/axes", axes_length=J2000_AXIS_LENGTH, axes_radius=0.012),
        )
        for i, text in enumerate(J2000_LABELS):
            self._add(
                f"j2000_label_{i}",
                add.add_label(f"/eci/axes/label_{i}", text, position=tuple(J2000_LABEL_AT[i])),
            )
        self._add("ecef", add.add_frame("/eci/ecef", show_axes=False))
        if texture:
            self._add("earth", add.add_glb("/eci/ecef/earth", earth_glb()))
        else:
            self._add(
                "earth",
                add.add_icosphere(
                    "/eci/ecef/earth", radius=1.0, color=(40, 90, 200), subdivisions=5
                ),
            )
        ecef_points = np.array([[[0, 0, 0], e] for e in np.eye(3)]) * ECEF_AXIS_LENGTH
        self._add(
            "ecef_axes",
            add.add_arrows(
                "/eci/ecef/axes",
                ecef_points,
                np.array(ECEF_AXIS_RGB, dtype=np.uint8),
                shaft_radius=0.008,
                head_radius=0.025,
                head_length=0.06,
            ),
        )
        for i, text in enumerate(ECEF_LABELS):
            self._add(
                f"ecef_label_{i}",
                add.add_label(
                    f"/eci/ecef/axes/label_{i}",
                    text,
                    position=tuple(ECEF_LABEL_AT[i]),
                    anchor="bottom-left",
                ),
            )

    def _build_satellite(self):
        add = self.scene
        self._add("sat", add.add_frame("/eci/sat", show_axes=False))
        self._add(
            "sat_label",
            add.add_label("/eci/sat/name", "", anchor="bottom-center"),
        )
        self._add("body", add.add_frame("/eci/sat/body", show_axes=False))
        self._add(
            "box",
            add.add_box("/eci/sat/body/box", color=st.SAT_RGB["sunlit"], dimensions=(SAT_BOX,) * 3),
        )
        self._add(
            "body_true",
            add.add_arrows(
                "/eci/sat/body/axes",
                AXIS_POINTS,
                np.array(TRUE_AXIS_RGB, dtype=np.uint8),
                shaft_radius=0.0012,
                head_radius=0.003,
                head_length=0.0075,
            ),
        )
        for i, text in enumerate(("x", "y", "z")):
            self._add(
                f"true_label_{i}",
                add.add_label(
                    f"/eci/sat/body/axes/label_{i}", text, position=tuple(TRUE_LABEL_AT[i])
                ),
            )
        self._build_faces()
        self._build_estimate()
        self._build_filter()
        # The Sun ray is an unlit line, so it keeps its colour whatever the lighting (an arrow
        # pointing at the light source is lit only at grazing angles and comes out dark). It is
        # drawn along its node's local +z, and the node is turned toward the Sun each frame: one
        # orientation to send instead of the line, the arrow head and the label.
        tip = np.array([0.0, 0.0, SUN_ARROW_LENGTH])
        self._add(
            "sun",
            add.add_line_segments(
                "/eci/sat/sun",
                np.array([[np.zeros(3), tip]]),
                SUN_RGB,
                thickness=5.0,
                thickness_units="screen",
            ),
        )
        self._add(
            "sun_head",
            add.add_arrows(
                "/eci/sat/sun/head",
                np.array([[tip - [0.0, 0.0, 0.015], tip]]),
                SUN_RGB,
                shaft_radius=0.001,
                head_radius=0.006,
                head_length=0.015,
            ),
        )
        self._add(
            "sun_label",
            add.add_label("/eci/sat/sun/label", "Sun", position=tuple(tip), anchor="bottom-left"),
        )
        self._add(
            "bfield",
            add.add_arrows(
                "/eci/sat/b",
                np.zeros((1, 2, 3)),
                B_RGB,
                shaft_radius=0.0012,
                head_radius=0.0035,
                head_length=0.01,
            ),
        )
        self._add("b_label", add.add_label("/eci/sat/b/label", "B", anchor="bottom-left"))

    def _build_estimate(self):
        self._build_estimated_axes(
            "est", ("x̂", "ŷ", "ẑ"), dashed_axes(EST_AXIS_LENGTH, EST_DASHES), EST_LABEL_AT,
            labels="est_label", cones="cone", rgb=EST_AXIS_RGB, thickness=5.0,
            opacity=0.25,  # faint: the dashed axis inside must show
        )  # fmt: skip

    def _build_filter(self):
        """The filter's estimate: dotted axes and 1-sigma cones, as the SVD's (issue 12)."""
        dots = dashed_axes(FILTER_AXIS_LENGTH, FILTER_DOTS, duty=FILTER_DUTY, rgb=FILTER_AXIS_RGB)
        self._build_estimated_axes(
            "filt", ("x̃", "ỹ", "z̃"), dots, FILTER_LABEL_AT, labels="filt_label", cones="fcone",
            rgb=FILTER_AXIS_RGB, thickness=6.0, opacity=0.2, axes_key="body_filter",
        )  # fmt: skip
        self.handles["filt"].visible = False  # until the filter has an estimate

    def _build_estimated_axes(self, node, names, lines, label_at, *, labels, cones, rgb,
                              thickness, opacity, axes_key=None):  # fmt: skip
        """An estimate's frame ``/eci/sat/NODE``: its axes (``lines``: points and colours), their
        labels and a 1-sigma cone about each (scaled per frame by :meth:`_scale_cones`)."""
        add = self.scene
        self._add(node, add.add_frame(f"/eci/sat/{node}", show_axes=False))
        points, colors = lines
        self._add(
            axes_key or f"body_{node}",
            add.add_line_segments(
                f"/eci/sat/{node}/axes", points, colors, thickness=thickness,
                thickness_units="screen",
            ),
        )  # fmt: skip
        for i, text in enumerate(names):
            self._add(
                f"{labels}_{i}",
                add.add_label(f"/eci/sat/{node}/axes/label_{i}", text, position=tuple(label_at[i])),
            )
        vertices, faces = unit_cone()
        for i in range(3):
            self._add(
                f"{cones}_{i}",
                add.add_mesh_simple(
                    f"/eci/sat/{node}/cone_{i}",
                    vertices,
                    faces,
                    color=rgb[i],
                    opacity=opacity,
                    side="double",
                    wxyz=node_wxyz(CONE_FRAMES[i]),
                ),
            )

    def _build_faces(self):
        for k, name in enumerate(st.sensors.FACE_NAMES):
            normal = st.sensors.FACE_NORMALS_BODY[k]
            dims = np.where(np.abs(normal) > 0, FACE_THICKNESS, SAT_BOX * 0.8)
            self._add(
                f"face_{k}",
                self.scene.add_box(
                    f"/eci/sat/body/face_{k}",
                    color=tuple(FACE_LIT_RGB.astype(int)),
                    dimensions=tuple(dims),
                    position=tuple(FACE_AT[k]),
                    visible=False,
                ),
            )
            self._add(
                f"face_label_{k}",
                self.scene.add_label(
                    f"/eci/sat/body/face_{k}/label",
                    name,
                    position=tuple(FACE_LABEL_OFFSET[k]),
                    font_screen_scale=0.8,
                    anchor="center-center",
                ),
            )

    def _build_shadow(self):
        add = self.scene
        self._add("shadow", add.add_frame("/eci/shadow", show_axes=False))
        self._add(
            "cylinder",
            add.add_cylinder(
                "/eci/shadow/cylinder",
                radius=1.0,
                height=SHADOW_LENGTH,
                color=SHADOW_RGB,
                opacity=0.3,
                radial_segments=64,
                position=(0.0, 0.0, SHADOW_LENGTH / 2),
                side="double",
                cast_shadow=False,
                receive_shadow=False,
            ),
        )
        self._shadow_model_built = None

    def _build_albedo(self):
        """The albedo layer: its vector at the satellite, the ground in view on the globe.

        The vector is drawn where eqs. (13)-(17) add it, at the tip of the Sun ray (``s``, 1 I_max
        long), on the ray's scale; a dashed line from the satellite ends at ``s + a``, the Sun as
        the faces measure it, so the angle between the two lines is the tilt. Drawn from the
        satellite on that scale, the vector would hide inside the box; on a larger one it would
        reach into the globe, since it points at the ground. The cap's mesh keeps its faces; each
        frame moves its vertices (:func:`cap_faces`).
        """
        add = self.scene
        self._add("albedo_vec", add.add_frame("/eci/sat/albedo", show_axes=False, visible=False))
        self._add_lines("albedo_ray", "/eci/sat/albedo/ray", 1, ALBEDO_RGB, 5.0)
        self._add(
            "albedo_head",
            add.add_arrows(
                "/eci/sat/albedo/head",
                np.zeros((1, 2, 3)),
                ALBEDO_RGB,
                shaft_radius=0.0006,
                head_radius=0.004,
                head_length=ALBEDO_HEAD_LENGTH,
            ),
        )
        self._add_lines(
            "albedo_measured", "/eci/sat/albedo/measured", MEASURED_DASHES, MEASURED_SUN_RGB, 2.5
        )
        self._add(
            "albedo_label",
            add.add_label("/eci/sat/albedo/label", "", anchor="top-left"),
        )
        self._add("albedo", add.add_frame("/eci/albedo", show_axes=False, visible=False))
        rays, points = st.CAP_AZIMUTHS, st.CAP_RINGS + 1
        self._add(
            "albedo_lit",
            add.add_mesh_simple(
                "/eci/albedo/lit",
                np.zeros((rays * points, 3)),
                cap_faces(rays, points),
                color=CAP_FILL_RGB,
                opacity=0.6,
                side="double",
                cast_shadow=False,
                receive_shadow=False,
            ),
        )
        self._add_lines("albedo_horizon", "/eci/albedo/horizon", rays, CAP_EDGE_RGB, 2.0)
        self._add_lines("albedo_terminator", "/eci/albedo/terminator", 1, CAP_FILL_RGB, 3.0)

    def _add_lines(self, key, name, count, rgb, thickness_px):
        """``count`` line segments of one colour, ``thickness_px`` screen pixels, moved later."""
        lines = self.scene.add_line_segments(
            name, np.zeros((count, 2, 3)), rgb, thickness=thickness_px, thickness_units="screen"
        )
        return self._add(key, lines)

    def _build_cones_for(self, sun_distance_km):
        x_km = SHADOW_LENGTH * st.SCENE_UNIT_KM
        umbra, penumbra = eclipse.shadow_cone_radii(
            np.array([0.0, x_km]), sun_distance_km=sun_distance_km
        )
        scale = 1.0 / st.SCENE_UNIT_KM
        for key, radii, rgb, opacity in (
            ("umbra", umbra, (60, 60, 120), 0.35),
            ("penumbra", penumbra, (200, 130, 60), 0.15),
        ):
            vertices, faces = frustum(radii[0] * scale, radii[1] * scale, SHADOW_LENGTH)
            self._add(
                key,
                self.scene.add_mesh_simple(
                    f"/eci/shadow/{key}", vertices, faces, color=rgb, opacity=opacity, side="double"
                ),
            )

    def set_field_lines(self, jd_utc):
        """Draw the dipole field lines of the model's date (ECEF, so they turn with the Earth)."""
        lines = st.dipole_field_lines(jd_utc)
        segments = np.concatenate([np.stack([line[:-1], line[1:]], axis=1) for line in lines])
        self.field_lines = self._add(
            "field_lines",
            self.scene.add_line_segments(
                "/eci/ecef/field_lines", segments, FIELD_LINE_RGB, thickness=0.006
            ),
        )

    def set_orbit(self, window):
        """Draw the orbit track of an :func:`adcs_viz.state.orbit_window`."""
        segments, colors = orbit_segments(window)
        self.orbit = self._add(
            "orbit",
            self.scene.add_line_segments(
                "/eci/orbit", segments, colors, thickness=2.5, thickness_units="screen"
            ),
        )

    def set_sat_scale(self, k):
        """Draw the satellite and its arrows ``k`` times larger (node scales do not nest)."""
        if k == self.sat_scale:
            return
        self.sat_scale = k
        h = self.handles
        for key in ("box", "body_true", "body_est", "body_filter", "bfield"):
            h[key].scale = float(k)
        for key in ("sun", "sun_head"):
            h[key].scale = float(sun_ray_scale(k))
        for i in range(3):
            h[f"true_label_{i}"].position = tuple(k * TRUE_LABEL_AT[i])
            h[f"est_label_{i}"].position = tuple(k * EST_LABEL_AT[i])
            h[f"filt_label_{i}"].position = tuple(k * FILTER_LABEL_AT[i])
        for f in range(6):
            h[f"face_{f}"].scale = float(k)
            h[f"face_{f}"].position = tuple(k * FACE_AT[f])
            h[f"face_label_{f}"].position = tuple(k * FACE_LABEL_OFFSET[f])
        h["sun_label"].position = (0.0, 0.0, sun_ray_scale(k) * SUN_ARROW_LENGTH)

    # updating ---------------------------------------------------------------------------

    def update(self, s, view, *, name="", camera_position=None, filt=None):
        """Move every handle to the state ``s`` (scalar :class:`adcs_viz.state.VizState`).

        ``camera_position`` (world coordinates) decides which labels the Earth hides; ``filt``
        (:class:`adcs_viz.state.FilterAt`, or None) is the filter's estimate at this frame.
        """
        h = self.handles
        k = self.sat_scale
        A_ecef = s.A_ecef_from_j2000
        h["eci"].wxyz = node_wxyz(A_ecef.T) if view.earth_fixed else (1.0, 0.0, 0.0, 0.0)
        h["ecef"].wxyz = node_wxyz(A_ecef)
        h["sunlight"].position = tuple(10.0 * s.sun_j2000_unit)
        self._update_shadow(s, view)
        position = s.sat_position
        h["sat"].position = tuple(position)
        h["sat_label"].text = name if k == 1 else f"{name} · not to scale, x{k}"
        h["body"].wxyz = wxyz_from_q_xyzw(s.q_true_xyzw)
        h["box"].color = st.sat_rgb(s.shadow)
        h["body_true"].visible = view.on("body_true")
        self._update_faces(s, view)
        self._update_estimate(s, view)
        self._update_filter(filt, view)
        self._update_albedo(s, view)
        h["sun"].wxyz = wxyz_from_q_xyzw(q_xyzw_along(s.sun_from_sat_j2000_unit))
        h["sun"].visible = view.on("sun")
        b_tip = B_ARROW_PER_NT * s.b_j2000_nT
        h["bfield"].points = np.array([[np.zeros(3), b_tip]])
        h["bfield"].visible = view.on("bfield")
        h["b_label"].position = tuple(k * b_tip)
        h["b_label"].text = f"B {s.b_total_nT:,.0f} nT".replace(",", " ")
        h["j2000_axes"].visible = view.on("j2000_axes")
        h["ecef_axes"].visible = view.on("ecef_axes")
        if self.orbit is not None:
            self.orbit.visible = view.on("orbit")
        if self.field_lines is not None:
            self.field_lines.visible = view.on("field_lines")
        self.update_labels(s, view, camera_position)

    def update_labels(self, s, view, camera_position):
        """Hide the labels the Earth hides from the camera, and the small ones at a distance."""
        keys, anchors = label_anchors(s, self.sat_scale, self.filter_q_xyzw)
        W = world_from_j2000(s, view)
        world = anchors @ W.T
        if camera_position is None:
            hidden = np.zeros(len(keys), dtype=bool)
            up = W.T @ [0.0, 0.0, 1.0]
        else:
            hidden = cam.hidden_by_earth(camera_position, world)
            camera = cam.Camera(tuple(camera_position), tuple(W @ s.sat_position))
            up = W.T @ camera.axes()[1]  # the screen's up, in J2000
        self._place_name(s, view, up)
        small = np.array([key.startswith(SMALL_LABELS) for key in keys])
        shown = ~hidden & (~small if self.sat_scale > 1 else True)
        for key, on in zip(keys, shown.tolist(), strict=True):
            self.handles[key].visible = on
        if self.filter_q_xyzw is None:  # not drawn: its labels neither
            for i in range(3):
                self.handles[f"filt_label_{i}"].visible = False

    def _place_name(self, s, view, up):
        """The satellite's name just above or below the box on the screen, on the side away from
        the Sun ray and the B arrow, whose labels sit at their tips and extend upwards."""
        ups = [0.0]
        if view.on("sun"):
            ups.append(float(np.dot(s.sun_from_sat_j2000_unit, up)))
        if view.on("bfield"):
            ups.append(float(np.dot(s.b_j2000_nT, up)) / max(float(s.b_total_nT), 1e-9))
        below = max(ups) + 0.3 > -min(ups) if len(ups) > 1 else False
        label = self.handles["sat_label"]
        label.anchor = "top-center" if below else "bottom-center"
        sign = -1.0 if below else 1.0
        k = self.sat_scale
        distance = SAT_LABEL_DISTANCE_CLOSE if k == 1 else k * SAT_LABEL_DISTANCE
        label.position = tuple(sign * distance * up)

    def _update_shadow(self, s, view):
        h = self.handles
        h["shadow"].wxyz = wxyz_from_q_xyzw(q_xyzw_along(-s.sun_j2000_unit))
        h["shadow"].visible = view.on("shadow")
        conical = s.shadow_model == "conical"
        if conical and self._shadow_model_built is None:
            self._build_cones_for(float(s.sun_distance_km))
            self._shadow_model_built = "conical"
        h["cylinder"].visible = not conical
        for key in ("umbra", "penumbra"):
            if key in h:
                h[key].visible = conical

    def _update_faces(self, s, view):
        readings = s.sun_readings
        for k in range(6):
            lit = bool(readings[k] > 0.0) and view.on("sensors")
            face, label = self.handles[f"face_{k}"], self.handles[f"face_label_{k}"]
            face.visible = lit
            if lit:
                # Brightness follows the reading, so the faces show the cosine law.
                face.color = tuple(
                    int(c) for c in FACE_LIT_RGB * (0.35 + 0.65 * min(readings[k], 1.0))
                )
                label.text = face_label(k, readings[k], s.albedo_readings[k])

    def _update_albedo(self, s, view):
        """The albedo vector at the satellite, and the ground in view (when the layer is on)."""
        h = self.handles
        on = view.on("albedo")
        h["albedo"].visible = on
        size = float(np.linalg.norm(s.albedo_vector_j2000))
        h["albedo_vec"].visible = on and size > 0.0
        if not on:
            self.albedo_cap = None
            return
        cap = self.albedo_cap = st.sunlit_cap(s)
        h["albedo_lit"].vertices = CAP_RADIUS * cap.lit.reshape(-1, 3)
        h["albedo_horizon"].points = CAP_LINE_RADIUS * closed_segments(cap.horizon)
        h["albedo_terminator"].visible = bool(cap.terminator_in_view)
        if cap.terminator_in_view:
            arc = cap.terminator
            h["albedo_terminator"].points = CAP_LINE_RADIUS * np.stack([arc[:-1], arc[1:]], 1)
        if size == 0.0:
            return
        # Drawn at x1 and scaled like the Sun ray (a node's scale does not reach its children).
        s_tip, d_tip = albedo_arrow_points(s)
        head = min(ALBEDO_HEAD_LENGTH, 0.5 * SUN_ARROW_LENGTH * size)
        neck = d_tip - head * s.albedo_vector_j2000 / size
        scale = float(sun_ray_scale(self.sat_scale))
        h["albedo_ray"].points = np.array([[s_tip, neck]])
        h["albedo_head"].points = np.array([[neck, d_tip]])
        h["albedo_head"].head_length = head
        h["albedo_measured"].points = dashes_between(np.zeros(3), d_tip, MEASURED_DASHES)
        for key in ("albedo_ray", "albedo_head", "albedo_measured"):
            h[key].scale = scale
        h["albedo_label"].position = tuple(scale * d_tip)
        h["albedo_label"].text = albedo_label(size, s.albedo_tilt_deg)

    def _update_estimate(self, s, view):
        h = self.handles
        shown = bool(s.has_estimate) and view.on("body_est")
        h["est"].visible = shown
        if not s.has_estimate:
            return
        h["est"].wxyz = wxyz_from_q_xyzw(s.q_est_xyzw)
        self._scale_cones("cone", s.axis_sigma_deg, EST_AXIS_LENGTH, view, "cones")

    def _scale_cones(self, cones, axis_sigma_deg, axis_length, view, layer):
        """Each axis's cone: half-angle its 1-sigma times the view's exaggeration (60 deg at most),
        as long as the axis."""
        length = self.sat_scale * axis_length
        for i in range(3):
            cone = self.handles[f"{cones}_{i}"]
            cone.visible = view.on(layer)
            half_angle = np.deg2rad(min(float(axis_sigma_deg[i]) * view.cone_scale, 60.0))
            radius = length * np.tan(half_angle)
            cone.scale = (radius, radius, length)

    def _update_filter(self, filt, view):
        """The filter's axes at its estimate, and cones of its 1-sigma (hidden without one)."""
        h = self.handles
        shown = filt is not None and bool(filt.shown) and view.on("body_filter")
        h["filt"].visible = shown
        self.filter_q_xyzw = np.asarray(filt.q_est_xyzw) if shown else None
        if not shown:
            return
        h["filt"].wxyz = wxyz_from_q_xyzw(filt.q_est_xyzw)
        self._scale_cones("fcone", filt.axis_sigma_deg, FILTER_AXIS_LENGTH, view, "filter_cones")


# --- where the labels are ---------------------------------------------------------------------

SMALL_LABELS = ("true_label", "est_label", "filt_label", "face_label")  # close-ups (x1) only


def sun_ray_scale(sat_scale):
    """The Sun ray grows less than the satellite: a direction, which at x16 would leave the view."""
    return min(sat_scale, 8)


def world_from_j2000(s, view):
    """The rotation from J2000 to the scene's world: the identity, or J2000 -> ECEF."""
    return s.A_ecef_from_j2000 if view.earth_fixed else np.eye(3)


def label_anchors(s, sat_scale, filter_q_xyzw=None):
    """Every label's key and its anchor point in J2000 (Earth radii), for a scalar state ``s``.

    Mirrors the scene tree: the J2000 labels are fixed, the ECEF ones turn with the Earth, the
    satellite's labels sit at the satellite, scaled by ``sat_scale`` and turned with the body.
    ``filter_q_xyzw``: the filter's estimate where it is drawn (its labels), else None.
    """
    sat = s.sat_position
    A_body = s.A_body_from_eci
    k = float(sat_scale)
    keys = [f"j2000_label_{i}" for i in range(3)] + [f"ecef_label_{i}" for i in range(3)]
    points = [*J2000_LABEL_AT, *(ECEF_LABEL_AT @ s.A_ecef_from_j2000)]
    keys += ["sat_label", "sun_label", "b_label", "albedo_label"]
    points += [
        sat,  # the name goes with the satellite: shown when the satellite is
        sat + sun_ray_scale(k) * SUN_ARROW_LENGTH * s.sun_from_sat_j2000_unit,
        sat + k * B_ARROW_PER_NT * s.b_j2000_nT,
        sat + sun_ray_scale(k) * albedo_arrow_points(s)[1],
    ]
    keys += [f"true_label_{i}" for i in range(3)]
    points += list(sat + k * TRUE_LABEL_AT @ A_body)
    if bool(s.has_estimate):
        keys += [f"est_label_{i}" for i in range(3)]
        points += list(sat + k * EST_LABEL_AT @ s.A_body_from_eci_est)
    if filter_q_xyzw is not None:
        from adcs_cli.core.attitude import A_from_q

        keys += [f"filt_label_{i}" for i in range(3)]
        points += list(sat + k * FILTER_LABEL_AT @ A_from_q(filter_q_xyzw))
    keys += [f"face_label_{f}" for f in range(6)]
    points += list(sat + k * (FACE_AT + FACE_LABEL_OFFSET) @ A_body)
    return keys, np.array(points)
