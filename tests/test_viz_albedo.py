"""The viewer's Earth albedo (issue 11, viewer): the world's albedo switched from the GUI, the
albedo vector and the readings drawn, and the sunlit ground the satellite sees.

The state is checked against the core's world (the same settings give the same numbers) and
against an independent ray-traced integral (tests/test_albedo.py); the scene on a live viser
server (127.0.0.1, a free port). The browser's picture is in test_viz_browser.py.
"""

import html

import numpy as np
import pytest

from adcs_cli import lessons
from adcs_cli.core import albedo, determine, sensor_errors, sensors, tle, world
from adcs_cli.core.errors import AdcsInputError
from adcs_viz import state as st
from tests.test_albedo import ray_traced_readings

# The world's 8-node integral is within 1e-6 I_max of the converged one (core.world); the ray
# grid is within 2.5e-7 I_max (tests/test_albedo.py): 2e-6 I_max holds both, 1e-4 deg of Sun.
ALBEDO_TOL = 2e-6
NOISE_FREE = {"sun_noise": 0.0, "mag_noise_nT": 0.0}
FLOAT32 = 1e-6  # viser sends vertices and points as float32: 6e-8 relative, plus rounding


@pytest.fixture(scope="module")
def iss():
    sets = tle.parse_tle_text(tle.bundled_sample_text())
    return st.make_satellite(tle.select_set(sets, "25544"))


def _angle_deg(u, v):
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(u, v)), np.dot(u, v)))


def _core_world(iss, jd, albedo_value):
    """The same moment from the core's world alone: nadir truth, noise-free sensors."""
    w = world.World(
        sun_sensor=sensor_errors.SunSensorErrors(noise_sigma=0.0),
        magnetometer=sensor_errors.MagnetometerErrors(noise_sigma_nT=0.0),
        albedo=albedo_value,
        truth=world.TruthAttitude(mode="nadir"),
    )
    return world.simulate(w, iss.propagator, np.array([jd]), rng=None, warn_stale=False)


# --- the state against the core --------------------------------------------------------------


def test_the_drawn_albedo_and_readings_are_the_worlds(iss):
    jd = st.day_side_jd(iss, iss.epoch_jd)
    s = st.state_at(iss, st.Settings(albedo=0.3, **NOISE_FREE), jd)
    sim = _core_world(iss, jd, 0.3)
    np.testing.assert_allclose(s.albedo_vector_j2000, sim.albedo.vector_eci[0], atol=1e-15)
    np.testing.assert_allclose(s.albedo_readings, sim.albedo.readings[0], atol=1e-15)
    np.testing.assert_allclose(s.sun_readings, sim.measurements.sun_readings[0], atol=1e-15)
    np.testing.assert_allclose(s.A_body_from_eci, sim.A_true_body_from_eci[0], atol=1e-15)
    assert np.linalg.norm(s.albedo_vector_j2000) > 0.05  # a day-side pass: a real signal


def test_the_albedo_matches_a_ray_traced_integral(iss):
    jd = st.day_side_jd(iss, iss.epoch_jd) + 12.0 / 1440.0  # the Sun lower: a larger tilt
    s = st.state_at(iss, st.Settings(albedo=0.3, **NOISE_FREE), jd)
    sun_earth = s.sun_j2000_unit  # parallel light, as the world takes it
    normals_eci = sensors.FACE_NORMALS_BODY @ s.A_body_from_eci
    traced = ray_traced_readings(s.r_j2000_km, sun_earth, normals_eci, albedo_value=0.3)
    np.testing.assert_allclose(s.albedo_readings, traced, atol=ALBEDO_TOL)
    # The vector eqs. (13)-(17) add: the differences of opposite faces' albedo readings.
    np.testing.assert_allclose(s.albedo_vector_body, traced[0::2] - traced[1::2], atol=ALBEDO_TOL)
    np.testing.assert_allclose(s.albedo_vector_body, s.A_body_from_eci @ s.albedo_vector_j2000)
    # The readings shown: the direct Sun's cosines plus the albedo (noise-free here).
    direct = np.maximum(sensors.FACE_NORMALS_BODY @ s.sun_body_unit, 0.0)
    np.testing.assert_allclose(s.sun_readings, direct + s.albedo_readings, atol=1e-12)
    # The tilt shown: between the true Sun and what the faces measure, s + a.
    d = s.sun_body_unit + s.albedo_vector_body
    assert s.albedo_tilt_deg == pytest.approx(_angle_deg(s.sun_body_unit, d), abs=1e-9)
    assert s.albedo_tilt_deg > 1.0
    measured = s.sun_body_measured_unit
    assert _angle_deg(measured, d) < 1e-9  # the chain's own Sun vector is that direction


def test_albedo_off_is_the_default_and_leaves_the_scene_as_it_was(iss):
    jd = st.day_side_jd(iss, iss.epoch_jd)
    assert st.Settings().albedo == 0.0
    s = st.state_at(iss, st.Settings(), jd)
    assert not s.albedo_readings.any() and not s.albedo_vector_j2000.any()
    assert s.albedo_tilt_deg == 0.0
    # The same numbers as the chain without any world given (what main drew before).
    noise = determine.Noise(sun_fraction=st.Settings().sun_noise, mag_nT=st.Settings().mag_noise_nT)
    chain = determine.run_chain(
        iss.propagator,
        np.array([jd]),
        A_true_body_from_eci=s.A_body_from_eci,
        rng=st.SlotNoise(1, st.noise_slots(iss, np.array([jd]))),
        noise=noise,
    )
    np.testing.assert_array_equal(s.sun_readings, chain.sun_readings[0])
    np.testing.assert_array_equal(s.q_est_xyzw, chain.q_est_xyzw[0])
    # With albedo on, the readings differ by the albedo readings exactly (noise-free).
    off = st.state_at(iss, st.Settings(**NOISE_FREE), jd)
    on = st.state_at(iss, st.Settings(albedo=0.3, **NOISE_FREE), jd)
    np.testing.assert_allclose(on.sun_readings - on.albedo_readings, off.sun_readings, atol=1e-15)


def test_the_orbit_window_carries_the_albedo_like_one_epoch(iss):
    settings = st.Settings(albedo=0.3)
    jd = iss.epoch_jd + np.array([0.02, 0.05, 0.06])
    batch = st.compute(iss, settings, jd)
    for i in range(3):
        one = st.state_at(iss, settings, jd[i])
        np.testing.assert_allclose(batch.albedo_vector_j2000[i], one.albedo_vector_j2000)
        np.testing.assert_allclose(batch.albedo_readings[i], one.albedo_readings)
    # In the (cylindrical) umbra no lit ground is in view and no tilt is defined.
    dark = st.state_at(iss, settings, st.first_eclipse_jd(iss, iss.epoch_jd))
    assert not dark.albedo_vector_j2000.any() and np.isnan(dark.albedo_tilt_deg)


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan")])
def test_an_albedo_outside_zero_to_one_is_refused(value):
    with pytest.raises(AdcsInputError, match="albedo"):
        st.Settings(albedo=value)


def test_the_cap_drawn_is_the_cores_at_the_state(iss):
    s = st.state_at(iss, st.Settings(), st.day_side_jd(iss, iss.epoch_jd))
    cap = st.sunlit_cap(s)
    core = albedo.sunlit_cap(s.r_j2000_km, s.sun_j2000_unit, azimuths=72, rings=8)
    for a, b in zip(cap, core, strict=True):
        np.testing.assert_array_equal(a, b)


# --- the scene on a live server --------------------------------------------------------------

pytest.importorskip("viser")

from adcs_viz import scene as sc  # noqa: E402
from adcs_viz.app import App  # noqa: E402
from adcs_viz.gui import NO_VALUE  # noqa: E402

ALBEDO_HANDLES = (
    "albedo",
    "albedo_lit",
    "albedo_horizon",
    "albedo_terminator",
    "albedo_vec",
    "albedo_ray",
    "albedo_head",
    "albedo_measured",
    "albedo_label",
)


@pytest.fixture(scope="module")
def app():
    sets = tle.parse_tle_text(tle.bundled_sample_text())
    app = App(sets, sets[0], host="127.0.0.1", port=0, texture=False)
    yield app
    app.stop()


@pytest.fixture
def viewer(app):
    v = app.viewer
    yield v
    v.albedo_on.value = False
    v.albedo_value.value = sensors.EARTH_ALBEDO
    v.apply_tour_step(0, client=None)


def _go(viewer, jd):
    viewer.time_slider.value = round(viewer._minutes(jd), 1)
    return viewer.state


def _over_the_terminator(viewer):
    """A time when the sub-satellite point crosses the terminator (the cap half lit)."""
    sat = viewer.sat
    w = st.compute(sat, viewer.settings, sat.epoch_jd + np.linspace(0.0, 0.08, 800))
    up = w.r_j2000_km / np.linalg.norm(w.r_j2000_km, axis=1)[:, None]
    s_p = np.sum(up * w.sun_j2000_unit, axis=1)
    k = int(np.flatnonzero((s_p[:-1] > 0.0) & (s_p[1:] <= 0.0))[0])
    return float(w.jd_utc[k])


def test_the_layers_handles_exist_and_follow_the_checkbox(viewer):
    h = viewer.scene.handles
    for key in ALBEDO_HANDLES:
        assert key in h, key
    assert "albedo" in sc.LAYERS and sc.DEFAULT_LAYERS["albedo"]  # in the overview
    assert not viewer.view.on("albedo")  # tour step 1: off
    assert h["albedo"].visible is False and h["albedo_vec"].visible is False
    viewer.layer_boxes["albedo"].value = True
    assert viewer.view.on("albedo") and h["albedo"].visible is True
    assert h["albedo_vec"].visible is False  # albedo is off: there is no vector to draw
    viewer.albedo_on.value = True
    assert viewer.settings.albedo == sensors.EARTH_ALBEDO == 0.30
    _go(viewer, st.day_side_jd(viewer.sat, viewer.sat.epoch_jd))
    assert h["albedo_vec"].visible is True
    viewer.layer_boxes["albedo"].value = False
    assert h["albedo"].visible is False and h["albedo_vec"].visible is False
    assert viewer.scene.albedo_cap is None  # nothing computed for a hidden layer


def test_the_gui_switches_the_worlds_albedo(viewer, iss):
    jd = st.day_side_jd(viewer.sat, viewer.sat.epoch_jd)
    viewer.albedo_value.value = 0.5
    assert viewer.settings.albedo == 0.0  # the value alone does not switch it on
    viewer.albedo_on.value = True
    assert viewer.settings.albedo == 0.5
    s = _go(viewer, jd)
    expected = st.state_at(viewer.sat, st.Settings(albedo=0.5), s.jd_utc)
    np.testing.assert_array_equal(s.albedo_vector_j2000, expected.albedo_vector_j2000)
    np.testing.assert_array_equal(s.sun_readings, expected.sun_readings)
    viewer.albedo_on.value = False
    assert viewer.settings.albedo == 0.0 and not viewer.state.albedo_vector_j2000.any()


def test_the_arrow_is_the_albedo_vector_added_at_the_sun_rays_tip(viewer):
    viewer.albedo_on.value = True
    viewer.layer_boxes["albedo"].value = True
    viewer.layer_boxes["sensors"].value = True
    s = _go(viewer, st.day_side_jd(viewer.sat, viewer.sat.epoch_jd) + 12.0 / 1440.0)
    h, k = viewer.scene.handles, viewer.scene.sat_scale
    scale = sc.sun_ray_scale(k)
    assert h["albedo_ray"].scale == h["albedo_head"].scale == h["albedo_measured"].scale == scale
    tail = np.asarray(h["albedo_ray"].points)[0, 0]
    tip = np.asarray(h["albedo_head"].points)[0, 1]
    # The Sun ray's tip (1 I_max long), and the albedo vector from there on the same scale.
    np.testing.assert_allclose(tail, sc.SUN_ARROW_LENGTH * s.sun_from_sat_j2000_unit, atol=FLOAT32)
    np.testing.assert_allclose(
        tip - tail, sc.SUN_ARROW_LENGTH * s.albedo_vector_j2000, atol=FLOAT32
    )
    # The dashed line runs from the satellite toward s + a: the Sun the faces measure.
    dashes = np.asarray(h["albedo_measured"].points).reshape(-1, 3)
    np.testing.assert_allclose(dashes[0], 0.0, atol=FLOAT32)
    assert _angle_deg(dashes[-1], s.sun_from_sat_j2000_unit + s.albedo_vector_j2000) < 1e-4
    size = np.linalg.norm(s.albedo_vector_j2000)
    label = h["albedo_label"].text
    assert f"albedo {size:.3f} I_max" in label and f"{float(s.albedo_tilt_deg):.1f}°" in label
    np.testing.assert_allclose(h["albedo_label"].position, scale * tip, atol=FLOAT32)
    # The lit faces' labels say how much of their reading is albedo.
    lit = [f for f in range(6) if s.sun_readings[f] > 0 and s.albedo_readings[f] >= 0.0005]
    assert lit
    for f in lit:
        assert f"(albedo {s.albedo_readings[f]:.3f})" in h[f"face_label_{f}"].text


def _drawn_cap(h):
    vertices = np.asarray(h["albedo_lit"].vertices, dtype=float) / sc.CAP_RADIUS
    horizon = np.asarray(h["albedo_horizon"].points, dtype=float) / sc.CAP_LINE_RADIUS
    terminator = np.asarray(h["albedo_terminator"].points, dtype=float) / sc.CAP_LINE_RADIUS
    return vertices, horizon.reshape(-1, 3), terminator.reshape(-1, 3)


def test_the_drawn_cap_is_bounded_by_the_horizon_and_the_terminator(viewer):
    viewer.layer_boxes["albedo"].value = True
    s = _go(viewer, _over_the_terminator(viewer))
    h = viewer.scene.handles
    cap = viewer.scene.albedo_cap
    assert 0.4 < cap.lit_fraction < 0.6 and cap.terminator_in_view
    assert h["albedo_terminator"].visible
    p = s.r_j2000_km / np.linalg.norm(s.r_j2000_km)
    sun = s.sun_j2000_unit
    cos_cap = albedo.EARTH_RADIUS_KM / np.linalg.norm(s.r_j2000_km)
    vertices, horizon, terminator = _drawn_cap(h)
    # The horizon: the line of sight from the satellite grazes the Earth there.
    ground_km = albedo.EARTH_RADIUS_KM * horizon
    grazing = np.einsum("ij,ij->i", ground_km - s.r_j2000_km, horizon)
    np.testing.assert_allclose(grazing / albedo.EARTH_RADIUS_KM, 0.0, atol=10 * FLOAT32)
    # The terminator: the Sun on the local horizon, inside the cap.
    np.testing.assert_allclose(terminator @ sun, 0.0, atol=10 * FLOAT32)
    assert (terminator @ p >= cos_cap - 10 * FLOAT32).all()
    # The sunlit patch: every vertex sunlit and in view; its outer edge on the horizon or the
    # terminator.
    assert (vertices @ sun >= -10 * FLOAT32).all()
    assert (vertices @ p >= cos_cap - 10 * FLOAT32).all()
    rays = vertices.reshape(st.CAP_AZIMUTHS, st.CAP_RINGS + 1, 3)
    edge = np.concatenate([rays[:, 0], rays[:, -1]])
    on_horizon = np.abs(edge @ p - cos_cap) < 10 * FLOAT32
    on_terminator = np.abs(edge @ sun) < 10 * FLOAT32
    at_nadir = np.abs(edge @ p - 1.0) < 10 * FLOAT32
    assert (on_horizon | on_terminator | at_nadir).all()
    # The patch's area: the lit share of the cap's area (an inscribed polygon: a little less).
    faces = sc.cap_faces(st.CAP_AZIMUTHS, st.CAP_RINGS + 1)
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    normals = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(normals, axis=1).sum()
    expected = cap.lit_fraction * 2.0 * np.pi * (1.0 - cos_cap)
    assert 0.99 * expected < area <= expected * (1 + 1e-6)
    # Every face turns outward (lit from the Sun's side by the scene's lamp).
    big = np.linalg.norm(normals, axis=1) > 1e-12
    assert (np.einsum("ij,ij->i", normals[big], a[big]) > 0).all()


def test_a_whole_cap_in_sunlight_and_none_in_the_umbra(viewer):
    viewer.layer_boxes["albedo"].value = True
    viewer.albedo_on.value = True
    _go(viewer, st.day_side_jd(viewer.sat, viewer.sat.epoch_jd))
    cap = viewer.scene.albedo_cap
    if cap.lit_fraction == pytest.approx(1.0, abs=1e-9):
        assert viewer.scene.handles["albedo_terminator"].visible is False
    _go(viewer, st.first_eclipse_jd(viewer.sat, viewer.jd))
    h = viewer.scene.handles
    assert bool(viewer.state.in_eclipse)
    assert viewer.scene.albedo_cap.lit_fraction == 0.0
    assert h["albedo"].visible is True and h["albedo_vec"].visible is False  # a = 0 there
    text = viewer.readout_md.content
    assert "nan" not in text.lower() and f"| Sun tilt by albedo | {NO_VALUE} |" in text
    assert "| ground in view sunlit | 0% |" in text


def test_the_readouts_show_the_albedo_vector_and_the_tilt(viewer):
    _go(viewer, st.day_side_jd(viewer.sat, viewer.sat.epoch_jd))
    assert "| Earth albedo | off |" in viewer.readout_md.content
    viewer.albedo_on.value = True
    s, text = viewer.state, viewer.readout_md.content
    assert "| Earth albedo | 0.30 |" in text
    a = s.albedo_vector_j2000
    assert f"abs {np.linalg.norm(a):.4f} I_max" in text and f"({a[0]:.4f}, " in text
    assert f"| Sun tilt by albedo | {float(s.albedo_tilt_deg):.2f}° |" in text
    assert f"+Z {s.albedo_readings[4]:.3f}" in text


def test_tour_step_3_shows_readings_with_albedo_and_points_at_the_layer(viewer):
    viewer.apply_tour_step(2, client=None)
    assert lessons.ALBEDO_OFF_NOTE.strip()[:40] in viewer.tour_md.content
    without = viewer.state.sun_readings
    viewer.albedo_on.value = True
    s = viewer.state
    assert s.jd_utc == pytest.approx(viewer.jd)
    command = viewer.command_html.content
    readings = ",".join(f"{x:.4f}" for x in s.sun_readings)
    assert f"--readings {readings}" in html.unescape(command)
    assert not np.allclose(s.sun_readings, without)  # the command's readings include albedo
    text = html.unescape(viewer.tour_md.content)
    assert "is on (0.30)" in text and f"{float(s.albedo_tilt_deg):.1f}°" in text
