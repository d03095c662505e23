"""The viewer's filter layer (issue 12, sec. 5): the state against the core, the scene graph.

The filter is ``adcs_cli.core.filtering``'s run over the orbit window (the same truth, noise
sizes, shadow and seed as the scene): its truth must be the scene's, its numbers the core's,
its axes drawn at its estimate with cones of its 1-sigma, which grow through an eclipse and
shrink at the exit. The browser check is in tests/test_viz_browser.py.
"""

import numpy as np
import pytest

pytest.importorskip("viser")

from adcs_cli.core import filtering, tle, world  # noqa: E402
from adcs_cli.core.attitude import A_from_q, angle_between_attitudes_deg  # noqa: E402
from adcs_viz import scene as sc  # noqa: E402
from adcs_viz import state as st  # noqa: E402
from adcs_viz.app import App  # noqa: E402
from adcs_viz.convert import wxyz_from_q_xyzw  # noqa: E402

# The same core functions on the same epochs: agreement to rounding (see test_viz_state.py),
# except the spin, whose angle of ~1000 deg comes from a float JD in the scene (40 us, 1e-4
# deg at 2 deg/s) and from the two-part epoch in the filter's world.
ROUNDING_DEG = 1e-7
SPIN_DEG = 1e-3


@pytest.fixture(scope="module")
def sets():
    return tle.parse_tle_text(tle.bundled_sample_text())


@pytest.fixture(scope="module")
def iss(sets):
    return st.make_satellite(tle.select_set(sets, "25544"))


@pytest.fixture(scope="module")
def eclipse_jd(iss):
    return st.first_eclipse_jd(iss, iss.epoch_jd + 0.05)


@pytest.fixture(scope="module")
def track(iss, eclipse_jd):
    return st.filter_track(iss, st.Settings(), eclipse_jd)


# --- the state against the core --------------------------------------------------------------


@pytest.mark.parametrize("mode", st.ATTITUDE_MODES)
def test_the_filters_truth_is_the_scenes(iss, mode):
    settings = st.Settings(attitude_mode=mode)
    config = st.filter_config(settings)
    jd = iss.epoch.plus_seconds(np.array([600.0, 3000.0, 5000.0]))
    A_filter = world.true_attitude(config.world_with_truth, iss.propagator, jd)
    window = st.compute(iss, settings, jd)
    tolerance = SPIN_DEG if mode == "spin" else ROUNDING_DEG
    assert np.max(angle_between_attitudes_deg(A_filter, window.A_body_from_eci)) < tolerance


def test_the_track_is_the_cores_run(iss, eclipse_jd, track):
    config = st.filter_config(st.Settings())
    run_span = st.filter_span(iss, config, eclipse_jd)
    e = filtering.concatenate(filtering.run(iss.propagator, run_span, config))
    np.testing.assert_array_equal(track.error_deg, e.error_deg)
    np.testing.assert_array_equal(track.q_est_xyzw, e.q_est_xyzw)
    np.testing.assert_array_equal(track.usable, e.usable)
    P = e.P_att_rad2[e.active]
    variance = np.diagonal(P, axis1=-2, axis2=-1)
    cone = np.sqrt(variance.sum(axis=-1, keepdims=True) - variance)  # the two other axes
    np.testing.assert_allclose(track.axis_sigma_deg[e.active], np.rad2deg(cone), rtol=1e-12)
    # The run covers the window (one period centred on the time) after a warm-up.
    centre = (eclipse_jd - iss.epoch_jd) * 1440.0
    half = 0.5 * iss.period_min
    assert track.minutes_since_epoch[0] <= centre - half - st.FILTER_WARMUP_ORBITS * 2 * half
    assert track.minutes_since_epoch[-1] >= centre + half


def test_the_same_window_gives_the_same_run(iss, eclipse_jd):
    settings = st.Settings()
    near = eclipse_jd + 30.0 / 86400.0  # half a minute later: the same grid step
    assert st.filter_key(iss, settings, eclipse_jd) == st.filter_key(iss, settings, near)
    assert st.filter_key(iss, settings, eclipse_jd) != st.filter_key(
        iss, settings.with_(seed=2), eclipse_jd
    )


def test_the_drawn_estimate_carries_the_nearest_epochs_error(iss, eclipse_jd, track):
    for offset_s in (-600.0, 0.0, 0.4, 17.3):
        s = st.state_at(iss, st.Settings(), eclipse_jd + offset_s / 86400.0)
        filt = st.filter_at(track, s)
        assert filt.shown
        drawn = angle_between_attitudes_deg(A_from_q(filt.q_est_xyzw), s.A_body_from_eci)
        assert drawn == pytest.approx(filt.error_deg, abs=ROUNDING_DEG)
        i = track.nearest(float(s.minutes_since_epoch))
        assert abs(track.minutes_since_epoch[i] - s.minutes_since_epoch) <= 0.5 / 60.0 + 1e-9
        assert filt.error_deg == track.error_deg[i]


def test_the_cones_grow_through_the_eclipse_and_shrink_at_its_exit(iss, eclipse_jd, track):
    dark = track.in_eclipse & track.usable
    centre_min = (eclipse_jd - iss.epoch_jd) * 1440.0
    inside = np.flatnonzero(dark & (np.abs(track.minutes_since_epoch - centre_min) < 40.0))
    entry, exit_ = inside[0], inside[-1]
    widest = track.axis_sigma_deg.max(axis=1)
    assert widest[exit_] > 5.0 * widest[entry]  # the gyro's drift, unchecked by the Sun
    # From the middle on it stays far above its entry value: the field's updates hold two axes,
    # and as the field turns in the body they shave what grew about it, never all of it.
    total = track.total_sigma_deg[entry : exit_ + 1]
    assert total[total.size // 2 :].min() > 5.0 * total[0]
    assert widest[exit_ + 30] < 0.3 * widest[exit_]  # 30 s of sunlit updates later


def test_the_plot_values_follow_the_track(iss, eclipse_jd, track):
    window = st.orbit_window(iss, st.Settings(), eclipse_jd)
    error, sigma3 = st.filter_on_window(track, window)
    i = track.nearest(window.minutes_since_epoch)
    np.testing.assert_array_equal(error, track.error_deg[i])
    np.testing.assert_allclose(sigma3, 3.0 * track.total_sigma_deg[i])
    assert np.all(np.isfinite(error[window.in_eclipse]))  # through the eclipse: no gap


# --- the scene graph ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def app(sets):
    app = App(sets, sets[0], host="127.0.0.1", port=0, texture=False)
    yield app
    app.stop()


def _matrix(wxyz):
    from viser.transforms import SO3

    return SO3(np.asarray(wxyz, dtype=float)).as_matrix()


def _go(viewer, jd):
    """The filter's layers on (the page opens on tour step 1, without them), then the time."""
    for key in ("body_filter", "filter_cones"):
        viewer.layer_boxes[key].value = True
    viewer.time_slider.value = round(viewer._minutes(jd), 1)
    return viewer.state


def test_in_eclipse_the_filter_is_drawn_where_the_svd_is_not(app):
    viewer, h = app.viewer, app.viewer.scene.handles
    for key in ("filt", "body_filter", "fcone_0", "fcone_1", "fcone_2", "filt_label_0"):
        assert key in h, key
    jd = st.first_eclipse_jd(viewer.sat, viewer.sat.epoch_jd + 0.05)
    s = _go(viewer, jd)
    assert bool(s.in_eclipse) and h["est"].visible is False
    filt = viewer.filter_now
    assert filt.shown and h["filt"].visible is True
    # viser maps local axis e_i to R e_i in J2000: row i of the filter's A_body_from_eci.
    R, A = _matrix(h["filt"].wxyz), A_from_q(filt.q_est_xyzw)
    for i in range(3):
        np.testing.assert_allclose(R @ np.eye(3)[i], A[i], atol=1e-6)
    np.testing.assert_allclose(h["filt"].wxyz, wxyz_from_q_xyzw(filt.q_est_xyzw), atol=1e-12)
    length = viewer.scene.sat_scale * sc.FILTER_AXIS_LENGTH
    for i in range(3):
        radius = length * np.tan(np.deg2rad(filt.axis_sigma_deg[i] * viewer.view.cone_scale))
        np.testing.assert_allclose(h[f"fcone_{i}"].scale, (radius, radius, length), rtol=1e-6)
    assert "filter (MEKF): error, 1σ" in viewer.readout_md.content


def test_the_filters_cones_are_wider_at_the_eclipse_exit_than_at_its_entry(app):
    from adcs_cli.core import eclipse

    viewer, h = app.viewer, app.viewer.scene.handles
    sat = viewer.sat
    start = sat.epoch.plus_seconds(0.05 * 86400.0)
    found = eclipse.first_whole_eclipse(
        sat.propagator, jd_start=start, jd_stop=start.plus_seconds(86400.0)
    )
    entry = float(found.start_jd_utc.plus_seconds(60.0).jd)
    late = float(found.end_jd_utc.plus_seconds(-60.0).jd)
    after = float(found.end_jd_utc.plus_seconds(300.0).jd)
    widths = {}
    for name, jd in (("entry", entry), ("late", late), ("after", after)):
        _go(viewer, jd)
        widths[name] = max(h[f"fcone_{i}"].scale[0] for i in range(3))
    assert widths["late"] > 3.0 * widths["entry"]
    assert widths["after"] < 0.5 * widths["late"]


def test_the_filter_layers_switch_and_the_tour_steps_leave_them_off(app):
    viewer, h = app.viewer, app.viewer.scene.handles
    viewer.apply_tour_step(6, client=None)  # the SVD step: the filter is not its subject
    assert h["filt"].visible is False
    assert not any(h[f"filt_label_{i}"].visible for i in range(3))
    viewer._on_overview(None)
    assert h["filt"].visible is True  # every layer
    viewer.layer_boxes["filter_cones"].value = False
    assert h["filt"].visible is True and h["fcone_0"].visible is False
    viewer.layer_boxes["body_filter"].value = False
    assert h["filt"].visible is False
    viewer.apply_tour_step(0, client=None)


def test_the_filters_axes_are_dotted_longest_and_unlike_the_others():
    points, colors = sc.dashed_axes(
        sc.FILTER_AXIS_LENGTH, sc.FILTER_DOTS, duty=sc.FILTER_DUTY, rgb=sc.FILTER_AXIS_RGB
    )
    for axis in range(3):
        along = points[np.abs(points[..., axis]).max(axis=1) > 0][..., axis]
        covered = float(np.sum(np.abs(along[:, 1] - along[:, 0])))
        assert 0.25 * along.max() < covered < 0.45 * along.max()  # dots: more gap than line
        assert along.max() > 1.2 * sc.EST_AXIS_LENGTH
    from tests.test_viz_tour import _delta_e  # CIE76, as the estimate's own colour test

    for i in range(3):
        for other in (sc.TRUE_AXIS_RGB[i], sc.EST_AXIS_RGB[i]):
            assert _delta_e(sc.FILTER_AXIS_RGB[i], other) > 30.0, (i, other)
