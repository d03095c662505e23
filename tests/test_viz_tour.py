"""What a newcomer sees (issue 9, viewer): each tour step shows what its text describes, labels
behind the Earth are hidden, switching satellite moves the time, the tour stays current.

Scene-graph tests on a live viser server (127.0.0.1, a free port) and the tour's camera rule;
what only a browser can show is in test_viz_browser.py.
"""

import html
import re

import numpy as np
import pytest

pytest.importorskip("viser")

from adcs_cli import lessons  # noqa: E402
from adcs_cli.core import tle  # noqa: E402
from adcs_cli.core.julian import jd_from_datetime  # noqa: E402
from adcs_viz import camera as cam  # noqa: E402
from adcs_viz import scene as sc  # noqa: E402
from adcs_viz import state as st  # noqa: E402
from adcs_viz import tour  # noqa: E402
from adcs_viz.app import App  # noqa: E402
from adcs_viz.gui import NO_VALUE, VIEW_LABELS  # noqa: E402
from adcs_viz.markup import escape  # noqa: E402

MIN_BOX_PX = 12  # the satellite's box at least this many pixels across in every step
LABEL_CHAR_PX, LABEL_HEIGHT_PX = 6.6, 16  # viser's screen-space labels (measured: 11 chars 72 px)


@pytest.fixture(scope="module")
def sets():
    return tle.parse_tle_text(tle.bundled_sample_text())


@pytest.fixture
def make_app(sets):
    apps = []

    def make(key=None, **kwargs):
        element_set = sets[0] if key is None else tle.select_set(sets, key)
        app = App(sets, element_set, host="127.0.0.1", port=0, texture=False, **kwargs)
        apps.append(app)
        return app.viewer

    yield make
    for app in apps:
        app.stop()


def _read(content):
    """What the browser shows of a markdown or HTML content: tags dropped, references decoded."""
    return html.unescape(re.sub(r"<[^>]+>", "", content))


def _camera(viewer):
    initial = viewer.server.initial_camera
    return cam.Camera(tuple(initial.position), tuple(initial.look_at))


def _world(viewer, points_j2000):
    return np.asarray(points_j2000) @ sc.world_from_j2000(viewer.state, viewer.view).T


# --- the tour opens on step 1, ends at 7, and stays current ---------------------------------------


def test_the_page_opens_on_step_1s_own_scene(make_app):
    viewer = make_app()
    assert viewer.tour_md.content.startswith("**1. Time and the inertial axes**")
    for key, on in tour.STEPS[0].layers.items():
        assert viewer.view.on(key) == on, key  # step 1's layers, not every layer
    expected, _ = tour.frame(tour.STEPS[0], viewer.state)
    np.testing.assert_allclose(viewer.server.initial_camera.position, expected.position)


def test_back_and_next_stop_at_the_ends(make_app):
    viewer = make_app()
    assert viewer.back_button.disabled and not viewer.next_button.disabled
    viewer.apply_tour_step(6, client=None)
    assert viewer.next_button.disabled and viewer.next_button.label == "End of the tour"
    assert not viewer.back_button.disabled
    viewer._on_tour(+1, None)  # a click that arrives anyway changes nothing
    assert viewer.tour_index == 6


def test_the_tour_text_follows_the_time_the_satellite_and_the_mode(make_app, sets):
    viewer = make_app()
    before = viewer.tour_md.content
    viewer.time_slider.value = viewer.time_slider.value + 30.0
    assert viewer.tour_md.content != before
    assert f"JD {viewer.jd:.6f}" in _read(viewer.tour_md.content)
    viewer.apply_tour_step(6, client=None)
    command = viewer.command_html.content
    viewer.mode.value = "inertial (Euler)"  # another attitude: other body vectors
    assert viewer.command_html.content != command
    viewer.apply_tour_step(3, client=None)
    assert "--sat 25544" in _read(viewer.command_html.content)
    viewer.sat_choice.value = viewer._name_of(tle.select_set(sets, "SWISSCUBE"))
    assert "--sat 35932" in _read(viewer.command_html.content)
    assert "(99.0 min)" in _read(viewer.tour_md.content)  # SwissCube's period, not the ISS's


def test_the_eclipse_step_finds_an_eclipse(make_app):
    viewer = make_app(step=5)
    assert bool(viewer.state.in_eclipse) and str(viewer.sat.element_set.satnum) == "25544"
    assert "no eclipse" not in viewer.tour_md.content


def test_the_help_example_aausat3_step_5_shows_an_eclipse(make_app):
    """`adcs viz --sat AAUSAT3 --step 5`: AAUSAT3 is in sunlight for months after its epoch."""
    viewer = make_app("AAUSAT3", step=5)
    text = viewer.tour_md.content
    assert "AAUSAT3 has no eclipse within a day" in text
    assert bool(viewer.state.in_eclipse)  # ... so the step shows one of another satellite
    shown = viewer.sat.name
    assert shown != "AAUSAT3" and f"shows **{escape(shown)}**" in text
    beta, limit = (int(x) for x in re.findall(r"(\d+)°", _read(text).split("no eclipse")[1])[:2])
    assert beta > limit  # the reason given: the Sun is too high above the orbit plane


def test_the_eclipse_step_says_so_when_no_satellite_has_one(make_app, monkeypatch):
    from adcs_viz import gui

    monkeypatch.setattr(gui.Viewer, "_satellite_with_eclipse", lambda self, model: None)
    viewer = make_app("AAUSAT3", step=5)
    assert "no eclipse within a day" in viewer.tour_md.content
    assert lessons.NO_OTHER_SATELLITE_NOTE.strip().split(":")[0] in viewer.tour_md.content
    assert viewer.sat.name == "AAUSAT3"


# --- switching satellite, the stale warning ----------------------------------------------------


def test_switching_to_a_far_satellite_moves_the_time_to_its_epoch(make_app, sets):
    viewer = make_app()  # the ISS, 2008
    aausat = tle.select_set(sets, "AAUSAT3")  # 2015
    viewer.sat_choice.value = viewer._name_of(aausat)
    assert viewer.jd == pytest.approx(jd_from_datetime(aausat.epoch), abs=1e-6)
    low, high = viewer.time_slider.min, viewer.time_slider.max
    assert viewer.time_slider.value == pytest.approx(0.5 * (low + high), abs=0.1)  # centred
    assert viewer.stale_md.content == ""


def test_switching_to_a_near_satellite_keeps_the_time(make_app, sets):
    viewer = make_app()
    iss = sets[0]
    near = tle.parse_tle_text(
        "NEAR\n"
        "1 25544U 98067A   08265.51782528 -.00002182  00000-0 -11606-4 0  2928\n"
        "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537"
    )[0]
    assert abs(jd_from_datetime(near.epoch) - jd_from_datetime(iss.epoch) - 1.0) < 1e-9
    viewer.time_slider.value = 100.0
    jd = viewer.jd
    viewer.tle_text.value = f"NEAR\n{near.line1}\n{near.line2}"
    viewer._on_pasted_tle()
    assert viewer.sat.name == "NEAR" and viewer.jd == pytest.approx(jd, abs=1e-9)


def test_a_pasted_far_tle_moves_the_time_too(make_app, sets):
    viewer = make_app()
    estcube = tle.select_set(sets, "ESTCUBE")
    viewer.tle_text.value = f"{estcube.line1}\n{estcube.line2}"
    viewer._on_pasted_tle()
    assert viewer.jd == pytest.approx(jd_from_datetime(estcube.epoch), abs=1e-6)


def test_the_gui_warns_like_the_cli_beyond_14_days(make_app, sets):
    epoch = jd_from_datetime(sets[0].epoch)
    viewer = make_app(jd_utc=epoch + 30.0)
    assert viewer.stale_md.content.startswith("**warning:**")
    assert "30.0 days from the TLE epoch" in _read(viewer.stale_md.content)
    near = make_app(jd_utc=epoch + 10.0)
    assert near.stale_md.content == ""


# --- readouts, plot, views -------------------------------------------------------------------


def test_readouts_in_eclipse_say_none_not_nan(make_app):
    viewer = make_app()
    viewer.time_slider.value = round(viewer._minutes(st.first_eclipse_jd(viewer.sat, viewer.jd)), 1)
    assert bool(viewer.state.in_eclipse)
    text = viewer.readout_md.content
    assert "nan" not in text.lower()
    assert text.count(NO_VALUE) >= 4  # q_est, error, sigmas, trusted, the Sun's sensor sigma


def test_the_plot_has_gaps_not_nan_in_eclipse(make_app):
    viewer = make_app()
    x, shade, error, sigma, filter_error, filter_3sigma = viewer.plot_data
    dark = np.array([v is None for v in error])
    assert dark.any() and not dark.all()
    assert all(v is None for v, d in zip(sigma, dark, strict=True) if d)
    # The shading covers the eclipse only, with nothing (not zero) elsewhere.
    assert all((v is None) != d for v, d in zip(shade, dark, strict=True))
    assert not any(isinstance(v, float) and np.isnan(v) for v in error + sigma + shade + x)
    # The filter (issue 12) has values through the eclipse, where the SVD has its gap.
    through = [e is not None and s is not None for e, s in zip(filter_error, filter_3sigma,
                                                                 strict=True)]  # fmt: skip
    assert sum(t for t, d in zip(through, dark, strict=True) if d) > 0.9 * dark.sum()
    values = filter_error + filter_3sigma
    assert not any(isinstance(v, float) and np.isnan(v) for v in values)


def test_the_earth_fixed_view_reaims_the_camera_at_the_satellite(make_app):
    viewer = make_app()
    viewer.view_choice.value = VIEW_LABELS[1]
    sat_ecef = viewer.state.A_ecef_from_j2000 @ viewer.state.sat_position
    np.testing.assert_allclose(viewer.server.initial_camera.look_at, sat_ecef, atol=1e-9)
    viewer.view_choice.value = VIEW_LABELS[0]
    np.testing.assert_allclose(
        viewer.server.initial_camera.look_at, viewer.state.sat_position, atol=1e-9
    )


# --- hidden labels, legibility ---------------------------------------------------------------


def test_hidden_by_earth_geometry():
    far = np.array([5.0, 0.0, 0.0])
    points = np.array([[-2.0, 0.0, 0.0], [2.0, 0.0, 0.0], [-2.0, 1.5, 0.0], [0.0, 0.0, 1.5]])
    np.testing.assert_array_equal(cam.hidden_by_earth(far, points), [True, False, False, False])


def test_labels_behind_the_earth_are_hidden(make_app):
    viewer = make_app()
    viewer.apply_tour_step(1, client=None)
    h, sat = viewer.scene.handles, viewer.state.sat_position
    sat_hat = sat / np.linalg.norm(sat)
    viewer.camera_position = -4.0 * sat_hat  # the satellite behind the Earth
    viewer._on_camera_moved()
    assert h["sat_label"].visible is False and h["sun_label"].visible is False
    viewer.camera_position = 4.0 * sat_hat
    viewer._on_camera_moved()
    assert h["sat_label"].visible is True and h["sun_label"].visible is True
    # The J2000 labels: the one on the far side of the Earth goes, the others stay.
    viewer.camera_position = np.array([-5.0, 0.0, 0.0])
    viewer._on_camera_moved()
    assert [h[f"j2000_label_{i}"].visible for i in range(3)] == [False, True, True]


@pytest.mark.parametrize("key", ["ISS", "ESTCUBE", "SWISSCUBE", "VANGUARD", "A0000"])
def test_step_1_shows_all_three_j2000_axes(make_app, key):
    viewer = make_app(key)
    camera = _camera(viewer)
    tips = _world(viewer, sc.J2000_LABEL_AT)
    assert not cam.hidden_by_earth(camera.position, tips).any()
    pixels, depth = cam.project(camera, tips)
    assert (depth > 0).all() and (pixels > 0).all()
    assert (pixels[:, 0] < camera.width_px).all() and (pixels[:, 1] < camera.height_px).all()
    assert all(viewer.scene.handles[f"j2000_label_{i}"].visible for i in range(3))


def _label_boxes(viewer, camera):
    """Screen rectangles (x0, y0, x1, y1) of the visible labels, from their anchors."""
    keys, anchors = sc.label_anchors(viewer.state, viewer.scene.sat_scale)
    points = dict(zip(keys, _world(viewer, anchors), strict=True))
    sat_label = viewer.scene.handles["sat_label"]
    points["sat_label"] = _world(viewer, viewer.state.sat_position + sat_label.position)
    boxes = {}
    for key, point in points.items():
        handle = viewer.scene.handles[key]
        if not handle.visible or not _shown(viewer, key):
            continue
        (x, y) = cam.project(camera, point[None, :])[0][0]
        w, hgt = LABEL_CHAR_PX * len(handle.text), LABEL_HEIGHT_PX
        x0 = {"top-left": x, "bottom-left": x, "center-center": x - w / 2}.get(
            handle.anchor, x - w / 2
        )
        y0 = {"bottom-left": y - hgt, "bottom-center": y - hgt, "center-center": y - hgt / 2}.get(
            handle.anchor, y
        )
        boxes[key] = (x0, y0, x0 + w, y0 + hgt)
    return boxes


def _shown(viewer, key):
    """Are the label's parents shown (a hidden parent hides its labels)?"""
    kind = key.rsplit("_", 1)[0]
    parents = {
        "j2000_label": ["j2000_axes"],
        "ecef_label": ["ecef_axes"],
        "sun_label": ["sun"],
        "b_label": ["bfield"],
        "true_label": ["body_true"],
        "est_label": ["est", "body_est"],
        "face_label": [key.replace("_label", "")],
    }.get(kind if key.startswith(("j2000", "ecef", "true", "est", "face")) else key, [])
    return all(viewer.scene.handles[p].visible for p in parents)


def _overlaps(boxes):
    items = sorted(boxes.items())
    return [
        (a, b)
        for i, (a, p) in enumerate(items)
        for b, q in items[i + 1 :]
        if p[0] < q[2] and q[0] < p[2] and p[1] < q[3] and q[1] < p[3]
    ]


@pytest.mark.parametrize("index", range(7))
def test_every_step_shows_the_satellite_big_enough_and_its_labels_apart(make_app, index):
    viewer = make_app()
    viewer.apply_tour_step(index, client=None)
    camera = _camera(viewer)
    s, k = viewer.state, viewer.scene.sat_scale
    sat = _world(viewer, s.sat_position)
    assert not cam.hidden_by_earth(camera.position, sat[None, :])[0]
    distance = np.linalg.norm(np.asarray(camera.position) - sat)
    focal_px = 0.5 * camera.height_px / np.tan(np.deg2rad(camera.fov_deg) / 2)
    assert sc.SAT_BOX * k / distance * focal_px >= MIN_BOX_PX
    label = viewer.scene.handles["sat_label"].text
    assert label.endswith(f"not to scale, x{k}") if k > 1 else "not to scale" not in label
    assert _overlaps(_label_boxes(viewer, camera)) == []


def test_step_5_shows_the_dark_box_against_the_sky(make_app):
    viewer = make_app(step=5)
    camera, s = _camera(viewer), viewer.state
    assert tuple(viewer.scene.handles["box"].color) in (st.SAT_RGB["umbra"], st.SAT_RGB["penumbra"])
    sat = _world(viewer, s.sat_position)
    assert not cam.in_front_of_earth(camera, sat[None, :])[0]


def test_step_6_shows_the_b_arrow_and_its_label(make_app):
    viewer = make_app(step=6)
    camera, s, k = _camera(viewer), viewer.state, viewer.scene.sat_scale
    tip = _world(viewer, s.sat_position + k * sc.B_ARROW_PER_NT * s.b_j2000_nT)
    assert not cam.hidden_by_earth(camera.position, tip[None, :])[0]
    (x, y) = cam.project(camera, tip[None, :])[0][0]
    assert 0 < x < camera.width_px and 0 < y < camera.height_px
    assert viewer.scene.handles["b_label"].visible and viewer.view.on("bfield")


def test_step_3_shows_the_lit_faces_facing_the_camera(make_app):
    viewer = make_app(step=3)
    camera, s = _camera(viewer), viewer.state
    lit = [f for f in range(6) if s.sun_readings[f] > 0]
    assert lit and all(viewer.scene.handles[f"face_{f}"].visible for f in lit)
    to_camera = np.asarray(camera.position) - s.sat_position
    normals = st.sensors.FACE_NORMALS_BODY[lit] @ s.A_body_from_eci  # in J2000
    assert (normals @ to_camera > 0).any()  # at least one lit face is turned to us
    assert all(viewer.scene.handles[f"face_label_{f}"].visible for f in lit)


# --- true and estimated axes, colours --------------------------------------------------------


def _lab(rgb):
    """CIE L*a*b* (D65) of an sRGB colour (IEC 61966-2-1; CIE 15:2004)."""
    c = np.asarray(rgb, dtype=float) / 255.0
    c = np.where(c > 0.04045, ((c + 0.055) / 1.055) ** 2.4, c / 12.92)
    M = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
    xyz = M @ c / np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def _delta_e(a, b):
    return float(np.linalg.norm(_lab(a) - _lab(b)))


# CIE76 colour difference: about 2 is just noticeable, 50 reads as a different colour.
NOT_ALIKE = 50.0


def test_orbit_and_field_lines_are_not_alike(make_app):
    viewer = make_app()
    for rgb in sc.ORBIT_RGB.values():
        assert _delta_e(rgb, sc.FIELD_LINE_RGB) > NOT_ALIKE, rgb
    colors = np.asarray(viewer.scene.field_lines.colors).reshape(-1, 3)
    assert _delta_e(colors[0], sc.FIELD_LINE_RGB) < 1.0  # the lines are drawn in that colour


def test_the_estimate_is_dashed_and_longer_than_the_truth(make_app):
    viewer = make_app(step=7)
    est = viewer.scene.handles["body_est"]
    points = np.asarray(est.points)
    for axis in range(3):
        along = points[np.abs(points[..., axis]).max(axis=1) > 0][..., axis]
        covered = float(np.sum(np.abs(along[:, 1] - along[:, 0])))
        assert 0.4 * along.max() < covered < 0.8 * along.max()  # dashes with gaps between
        assert along.max() > 1.15 * sc.BODY_AXIS_LENGTH  # sticks out beyond the true axis
    colors = np.asarray(est.colors).reshape(3, -1, 3)[:, 0]
    for true_rgb, est_rgb in zip(sc.TRUE_AXIS_RGB, colors, strict=True):
        assert _delta_e(true_rgb, est_rgb) > 30.0


def test_the_overview_button_shows_every_layer_and_back_returns_to_step_1(make_app):
    from adcs_viz.scene import DEFAULT_LAYERS

    viewer = make_app(step=4)
    viewer._on_overview(None)
    assert all(viewer.view.on(key) == on for key, on in DEFAULT_LAYERS.items())
    assert viewer.tour_md.content == tour.OVERVIEW_TEXT and viewer.command_html.content == ""
    viewer._on_tour(-1, None)
    assert viewer.tour_index == 0 and viewer.tour_md.content.startswith("**1. ")
