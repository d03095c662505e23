"""The scene graph on a live viser server (127.0.0.1, a free port), and the ``adcs viz`` command."""

import socket

import numpy as np
import pytest

from tests.conftest import assert_input_error

pytest.importorskip("viser")

from adcs_cli.core import tle  # noqa: E402
from adcs_viz import scene as sc  # noqa: E402
from adcs_viz import state as st  # noqa: E402
from adcs_viz.app import App, serve_forever  # noqa: E402
from adcs_viz.convert import node_wxyz, wxyz_from_q_xyzw  # noqa: E402

EXPECTED_HANDLES = (
    "eci",
    "ecef",
    "earth",
    "sunlight",
    "ambient",
    "j2000_axes",
    "ecef_axes",
    "sat",
    "body",
    "box",
    "body_true",
    "est",
    "body_est",
    "cone_0",
    "cone_1",
    "cone_2",
    "sun",
    "bfield",
    "b_label",
    "shadow",
    "cylinder",
    "orbit",
    "field_lines",
    "face_0",
    "face_5",
)


@pytest.fixture(scope="module")
def sets():
    return tle.parse_tle_text(tle.bundled_sample_text())


@pytest.fixture(scope="module")
def app(sets):
    app = App(sets, sets[0], host="127.0.0.1", port=0, texture=False)
    yield app
    app.stop()


def _matrix(wxyz):
    from viser.transforms import SO3

    return SO3(np.asarray(wxyz, dtype=float)).as_matrix()


def test_the_expected_handles_exist_and_the_server_is_local(app):
    for key in EXPECTED_HANDLES:
        assert key in app.viewer.scene.handles, key
    assert app.url.startswith("http://127.0.0.1:")
    assert app.port == app.server.get_port() != 0


def test_moving_the_time_slider_moves_the_handles(app):
    viewer, h = app.viewer, app.viewer.scene.handles
    before = {
        "sat": np.array(h["sat"].position),
        "ecef": np.array(h["ecef"].wxyz),
        "sun": np.array(h["sun"].points),
        "body": np.array(h["body"].wxyz),
    }
    viewer.time_slider.value = viewer.time_slider.value + 30.0
    s = viewer.state
    assert s.minutes_since_epoch == pytest.approx(viewer.time_slider.value, abs=1e-6)
    assert not np.allclose(before["sat"], h["sat"].position)
    assert not np.allclose(before["ecef"], h["ecef"].wxyz)
    assert not np.allclose(before["body"], h["body"].wxyz)
    # Where they moved to is the new state, in Earth radii.
    np.testing.assert_allclose(h["sat"].position, s.r_j2000_km / st.SCENE_UNIT_KM, rtol=1e-6)
    tip = _matrix(h["sun"].wxyz) @ np.asarray(h["sun"].points)[0, 1]  # the node turns the ray
    np.testing.assert_allclose(tip / np.linalg.norm(tip), s.sun_from_sat_j2000_unit, atol=1e-6)
    np.testing.assert_allclose(h["sunlight"].position, 10.0 * s.sun_j2000_unit, atol=1e-6)


def test_body_node_draws_the_rows_of_A_body_from_eci(app):
    viewer, h = app.viewer, app.viewer.scene.handles
    viewer.time_slider.value = round(
        viewer._minutes(st.day_side_jd(viewer.sat, viewer.sat.epoch_jd)), 1
    )
    s = viewer.state
    # viser maps local axis e_i to R e_i in the parent (J2000): that must be row i of A.
    for key, A in (("body", s.A_body_from_eci), ("est", s.A_body_from_eci_est)):
        R = _matrix(h[key].wxyz)
        for i in range(3):
            np.testing.assert_allclose(R @ np.eye(3)[i], A[i], atol=1e-6)
    np.testing.assert_allclose(_matrix(h["ecef"].wxyz), s.A_ecef_from_j2000.T, atol=1e-6)


def test_the_one_conversion_matches_viser_and_is_not_the_conjugate(app):
    from viser.transforms import SO3

    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        A = st.attitude.A_from_q(q)
        expected = SO3.from_matrix(A.T).wxyz  # the node rotation body -> parent
        got = wxyz_from_q_xyzw(q)
        assert min(np.abs(got - expected).max(), np.abs(got + expected).max()) < 1e-12
        np.testing.assert_allclose(_matrix(node_wxyz(A)), A.T, atol=1e-12)


def test_eclipse_turns_the_box_dark_and_hides_the_estimate(app):
    viewer, h = app.viewer, app.viewer.scene.handles
    jd = st.first_eclipse_jd(viewer.sat, viewer.sat.epoch_jd)
    viewer.time_slider.value = round(viewer._minutes(jd), 1)
    assert tuple(h["box"].color) == st.SAT_RGB["umbra"]
    assert h["est"].visible is False
    assert not any(h[f"face_{k}"].visible for k in range(6))


def test_a_bad_pasted_tle_shows_an_error_and_keeps_the_satellite(app, sets):
    viewer = app.viewer
    before = viewer.sat.element_set
    viewer.tle_text.value = sets[1].line1 + "\n" + sets[1].line2[:-1] + "0"  # wrong checksum
    viewer._on_pasted_tle()
    assert viewer.sat.element_set is before
    assert "error" in viewer.sat_md.content and "checksum" in viewer.sat_md.content.lower()
    viewer.tle_text.value = f"{sets[1].line1}\n{sets[1].line2}"
    viewer._on_pasted_tle()
    assert viewer.sat.element_set.satnum == sets[1].satnum
    assert viewer.sat_md.content.startswith("showing")
    viewer.sat_choice.value = viewer._name_of(sets[0])  # back to the ISS for the other tests
    assert viewer.sat.element_set.satnum == sets[0].satnum


def test_the_tour_steps_set_time_layers_and_view(app):
    viewer = app.viewer
    for index, step in enumerate(st_steps()):
        viewer.apply_tour_step(index, client=None)
        assert viewer.view.earth_fixed == step.earth_fixed
        for key, on in step.layers.items():
            assert viewer.view.on(key) == on
        # The command is in its own HTML element, where it wraps (no fenced block to scroll).
        assert "<code" in viewer.command_html.content and "adcs " in viewer.command_html.content
        assert "{" not in viewer.command_html.content  # placeholders filled
    viewer.apply_tour_step(4, client=None)
    assert bool(viewer.state.in_eclipse) and viewer.settings.shadow_model == "conical"
    viewer.apply_tour_step(0, client=None)


def st_steps():
    from adcs_viz.tour import STEPS

    return STEPS


def test_play_follows_the_wall_clock(app):
    viewer = app.viewer
    viewer.speed.value = "60x"
    viewer.play.value = True
    start_wall, start_min = viewer._play_anchor
    viewer.tick(start_wall + 2.0)  # 2 s of wall time at 60x: 2 minutes later
    assert viewer.time_slider.value == pytest.approx(start_min + 2.0, abs=1e-3)
    viewer.play.value = False
    viewer.tick(start_wall + 10.0)
    assert viewer.time_slider.value == pytest.approx(start_min + 2.0, abs=1e-3)


def test_a_taken_port_is_reported(sets):
    with socket.socket() as blocker:
        blocker.bind(("127.0.0.1", 0))
        blocker.listen()
        taken = blocker.getsockname()[1]
        app = App(sets, sets[0], host="127.0.0.1", port=taken, texture=False)
        try:
            assert app.port != taken
            assert f"port {taken} is in use" in app.port_note() and str(app.port) in app.port_note()
            lines = []

            def interrupted():
                raise KeyboardInterrupt

            app.loop = interrupted
            serve_forever(app, echo=lines.append)  # Ctrl-C: a clean stop
            assert lines[0].startswith(f"adcs viz: open http://127.0.0.1:{app.port}/")
            assert any("in use" in line for line in lines) and lines[-1] == "adcs viz: stopping"
            assert app.server is None
        finally:
            app.stop()


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--step", "9"], "--step"),
        (["--tle", "no/such/file.tle"], "no/such/file.tle"),
        (["--sat", "NOSUCHSAT"], "NOSUCHSAT"),
        (["--time", "yesterday"], "--time"),
        (["--port", "70000"], "--port"),
        # Once a silent hang: viser counted ports forever on a host it could not bind.
        (["--host", "256.1.1.1"], "--host 256.1.1.1"),
        (["--host", "192.0.2.1"], "--host 192.0.2.1"),  # TEST-NET-1 (RFC 5737): not ours
        (["--host", "no-such-host.invalid"], "--host no-such-host.invalid"),  # RFC 2606
    ],
)
def test_viz_bad_input_is_an_input_error(run_cli, args, fragment):
    assert_input_error(run_cli("viz", *args), fragment)


def test_app_refuses_a_host_it_cannot_bind(sets):
    from adcs_viz.app import HostError, check_host

    with pytest.raises(HostError, match="--host 256.1.1.1"):
        App(sets, sets[0], host="256.1.1.1", port=0, texture=False)
    check_host("127.0.0.1", 0)  # any free port
    with socket.socket() as busy:  # a port in use is fine: viser moves to the next one
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        check_host("127.0.0.1", busy.getsockname()[1])


def test_scene_geometry_helpers():
    vertices, faces = sc.unit_cone(16)
    assert vertices.shape == (18, 3) and faces.max() == 17
    for direction in ([0.0, 0.6, -0.8], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.48, -0.6, 0.64]):
        A = st.attitude.A_from_q(sc.q_xyzw_along(np.array(direction)))
        np.testing.assert_allclose(A @ A.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(A[2], direction, atol=1e-12)  # local z along the direction
    vertices, _, uv = sc.earth_geometry(n_lat=8, n_lon=16)
    # Greenwich on the equator (lon 0, lat 0) sits at ECEF +x, in the middle of the image.
    i = np.argmin(np.linalg.norm(vertices - [1.0, 0.0, 0.0], axis=1))
    np.testing.assert_allclose(uv[i], [0.5, 0.5])


def test_tour_steps_keep_to_the_time_asked_for(sets):
    """`adcs viz --time T --step N`: the tour's times count from T, not from the TLE epoch."""
    from adcs_cli.core.julian import jd_from_datetime

    asked_jd = jd_from_datetime(sets[0].epoch) + 100.0  # far outside the +-1 day window
    far = App(sets, sets[0], jd_utc=asked_jd, host="127.0.0.1", port=0, texture=False, step=5)
    try:
        viewer = far.viewer
        for index in range(7):
            viewer.apply_tour_step(index, client=None)
            assert abs(viewer.jd - asked_jd) <= 1.0, index  # inside the slider's window
            low, high = viewer.time_slider.min, viewer.time_slider.max
            assert low <= viewer.time_slider.value <= high
    finally:
        far.stop()
