"""The viewer in a real browser: Debian's Chromium, headless, driven by Playwright.

Under CI (``CI=true``) a missing browser or Playwright is a failure, not a skip: these tests are
the only check that the page really draws the scene.
"""

import os
import shutil
import time

import numpy as np
import pytest

pytestmark = pytest.mark.browser

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
VIEWPORT = {"width": 1280, "height": 800}
# Leave out the GUI panel (right) and viser's "software WebGL" toast (top left).
SCENE_BOX = (slice(160, 800), slice(0, 880))


def _require_browser():
    missing = []
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        missing.append("the playwright package")
    if not os.path.exists(CHROMIUM):
        missing.append(f"Chromium at {CHROMIUM}")
    if missing:
        message = "browser tests need " + " and ".join(missing)
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(message)
        pytest.skip(message)


@pytest.fixture(scope="module")
def running():
    _require_browser()
    from playwright.sync_api import sync_playwright

    from adcs_cli.core import tle
    from adcs_viz import state as st
    from adcs_viz.app import App

    sets = tle.parse_tle_text(tle.bundled_sample_text())
    sat = st.make_satellite(sets[0])
    # A sunlit moment, so the Sun arrow is drawn in front of the day side.
    app = App(sets, sets[0], jd_utc=st.day_side_jd(sat, sat.epoch_jd), host="127.0.0.1", port=0)
    app.start_background()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        try:
            yield app, browser
        finally:
            browser.close()
            app.stop()


def _open(browser, app):
    page = browser.new_page(viewport=VIEWPORT)
    page.goto(app.url, wait_until="domcontentloaded")
    page.wait_for_selector("canvas[data-engine]", timeout=30_000)
    page.get_by_text("Connected").first.wait_for(timeout=30_000)
    return page


def _pixels(page):
    from io import BytesIO

    from PIL import Image

    image = np.asarray(Image.open(BytesIO(page.screenshot())).convert("RGB")).astype(int)
    return image[SCENE_BOX]


def _colour_counts(rgb):
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return {
        # Blue Marble oceans: blue clearly above red.
        "blue": int(np.sum((b > 60) & (b > r + 25))),
        # Vegetation: green above both red and blue.
        "green": int(np.sum((g > 45) & (g > r + 5) & (g > b + 5))),
        # The Sun ray: an unlit line of (255, 200, 0), which the client's colour management
        # draws as about (231, 205, 71). The lit sun-sensor faces come out darker (r < 210) and
        # deserts have more blue.
        "sun": int(np.sum((r > 215) & (g > 0.85 * r) & (g < 0.92 * r) & (b > 40) & (b < 100))),
    }


def _wait_for_scene(page, *, timeout_s=40.0):
    """Poll screenshots until the Earth is drawn and the picture has stopped changing."""
    deadline = time.monotonic() + timeout_s
    previous = None
    while time.monotonic() < deadline:
        counts = _colour_counts(_pixels(page))
        if counts["blue"] > 2000 and counts == previous:
            return counts
        previous = counts
        time.sleep(0.5)
    return previous


def _wait_until(condition, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.1)
    return condition()


def test_page_shows_earth_and_sun_arrow_and_tour_clicks_reach_the_server(running):
    app, browser = running
    page = _open(browser, app)
    counts = _wait_for_scene(page)
    assert counts["blue"] > 2000, counts  # the textured globe: oceans
    assert counts["green"] > 200, counts  # ... and land

    clicks = len(app.viewer.tour_log)
    page.get_by_role("button", name="Next").dispatch_event("click")
    assert _wait_until(lambda: len(app.viewer.tour_log) == clicks + 1)
    index, client_id = app.viewer.tour_log[-1]
    assert index == 1 and client_id in app.server.get_clients()
    assert _wait_until(lambda: page.get_by_text("2. The Sun vector").count() > 0)

    # Step 3 looks at the satellite from close by: the Sun arrow is long there.
    app.viewer.apply_tour_step(2, client=app.server.get_clients()[client_id])
    time.sleep(1.5)
    shown = _wait_for_scene(page, timeout_s=15.0)
    assert shown["sun"] > 1000, shown
    # Control: without the Sun layer the yellow goes away, so it was the arrow.
    app.viewer.layer_boxes["sun"].value = False
    time.sleep(1.5)
    hidden = _colour_counts(_pixels(page))
    app.viewer.layer_boxes["sun"].value = True
    assert hidden["sun"] < 0.3 * shown["sun"], (hidden, shown)
    page.close()


def test_two_browsers_at_once(running):
    app, browser = running
    old = set(app.server.get_clients())
    first, second = _open(browser, app), _open(browser, app)
    assert _wait_until(lambda: len(set(app.server.get_clients()) - old) >= 2)
    ours = sorted(set(app.server.get_clients()) - old)
    before = {cid: np.array(app.server.get_clients()[cid].camera.position) for cid in ours}
    clicks = len(app.viewer.tour_log)
    second.get_by_role("button", name="Next").dispatch_event("click")
    assert _wait_until(lambda: len(app.viewer.tour_log) == clicks + 1)
    _, clicker = app.viewer.tour_log[-1]
    assert clicker in ours

    def moved(cid):
        position = app.server.get_clients()[cid].camera.position
        return not np.allclose(position, before[cid], atol=1e-3)

    # The clicker's camera moves (wait for the round trip: seconds on a loaded machine), and
    # only it: the other browser keeps its own view.
    assert _wait_until(lambda: moved(clicker)), (clicker, before[clicker])
    time.sleep(0.5)
    for cid in ours:
        assert moved(cid) == (cid == clicker), (cid, clicker, before[cid])
    assert first.get_by_text("Connected").first.is_visible()
    first.close()
    second.close()


# --- issue 9: what a newcomer sees ------------------------------------------------------------


def _client_of(app, page_clients_before):
    ids = set(app.server.get_clients()) - page_clients_before
    assert _wait_until(lambda: bool(set(app.server.get_clients()) - page_clients_before))
    ids = set(app.server.get_clients()) - page_clients_before
    return app.server.get_clients()[sorted(ids)[-1]]


def _open_with_client(browser, app):
    before = set(app.server.get_clients())
    page = _open(browser, app)
    return page, _client_of(app, before)


def test_the_scene_is_centred_beside_the_panel_and_the_legend_is_open(running):
    app, browser = running
    page = _open(browser, app)
    canvas = page.locator("canvas[data-engine]").bounding_box()
    panel = page.get_by_text("Guided tour").first.bounding_box()
    # The docked panel has its own strip: the canvas, and so the scene's centre, end before it.
    assert canvas["x"] + canvas["width"] <= panel["x"] + 1, (canvas, panel)
    legend = page.get_by_text("true body x y z").first
    assert legend.is_visible()
    box = legend.bounding_box()
    assert box["y"] + box["height"] <= VIEWPORT["height"]  # seen without scrolling
    page.close()


def test_commands_wrap_and_next_stops_at_the_end(running):
    app, browser = running
    page, client = _open_with_client(browser, app)
    app.viewer.apply_tour_step(6, client=client)  # the longest command: adcs svd ...
    command = page.locator("code", has_text="adcs svd").first
    command.wait_for(timeout=10_000)
    scroll, width, right = command.evaluate(
        "el => [el.scrollWidth, el.clientWidth, el.getBoundingClientRect().right]"
    )
    assert scroll <= width + 1 and right <= VIEWPORT["width"], (scroll, width, right)
    assert command.bounding_box()["height"] > 40  # on several lines, all in view
    end = page.get_by_role("button", name="End of the tour")
    assert _wait_until(lambda: end.count() == 1) and end.is_disabled()
    app.viewer.apply_tour_step(0, client=client)
    page.close()


def _plot_pixels(page):
    from io import BytesIO

    from PIL import Image

    canvas = page.locator(".uplot canvas").first
    canvas.scroll_into_view_if_needed()
    return np.asarray(Image.open(BytesIO(canvas.screenshot())).convert("RGB")).astype(int)


def test_the_plot_leaves_a_gap_over_the_eclipse(running):
    app, browser = running
    page = _open(browser, app)
    page.locator(".uplot canvas").first.wait_for(timeout=10_000)
    time.sleep(1.0)
    rgb = _plot_pixels(page)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    error_line = (r > 200) & (g > 80) & (g < 170) & (b < 130)  # rgb(255,120,80)
    shade = (b > r + 25) & (b > g + 25) & (b < 140) & (r > 45)  # the eclipse fill
    shaded_columns = np.flatnonzero(shade.sum(axis=0) > 0.3 * rgb.shape[0] * 0.3)
    assert shaded_columns.size > 10, "no eclipse shading in the plot"
    inner = shaded_columns[3:-3]  # leave out the run's edges, where the line ends
    assert error_line[:, inner].sum() < 5, error_line[:, inner].sum()
    assert error_line.sum() > 50  # ... while the error is drawn where the Sun is seen
    page.close()


def test_the_earth_fixed_view_reaims_this_browsers_camera(running):
    app, browser = running
    page, client = _open_with_client(browser, app)
    viewer = app.viewer
    viewer.view_choice.value = "Earth-fixed (ECEF)"
    s = viewer.state
    sat_ecef = s.A_ecef_from_j2000 @ s.sat_position
    assert _wait_until(lambda: np.allclose(client.camera.look_at, sat_ecef, atol=1e-3))
    viewer.view_choice.value = "inertial (J2000)"
    page.close()


def _box_blue(rgb):
    # The umbra box: blue with red and green alike (about (50, 47, 130) lit), unlike the oceans
    # (more green than red, and darker red).
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return int(np.sum((b > 70) & (b > 2 * r) & (b > 2 * g) & (r > 25) & (abs(r - g) < 12)))


def test_step_5_shows_the_dark_box_in_the_shadow(running):
    app, browser = running
    page, client = _open_with_client(browser, app)
    viewer = app.viewer
    viewer.apply_tour_step(4, client=client)
    assert bool(viewer.state.in_eclipse)
    time.sleep(2.0)
    _wait_for_scene(page, timeout_s=15.0)
    shown = _box_blue(_pixels(page))
    viewer.scene.handles["box"].visible = False  # control: the blue was the box
    time.sleep(1.5)
    hidden = _box_blue(_pixels(page))
    viewer.scene.handles["box"].visible = True
    assert shown - hidden > 150 and hidden < 0.5 * shown, (shown, hidden)
    viewer.apply_tour_step(0, client=client)
    page.close()


# --- issue 8: script injection through a TLE name --------------------------------------------

PAYLOADS = (
    '<iframe srcdoc="<script>parent.__xss=document.domain</script>">',
    '<img src=x onerror="window.__xss=1">',
    "[x](javascript:window.__xss=1)",
)


def _no_script_ran(page):
    time.sleep(1.0)
    return page.evaluate("() => typeof window.__xss") == "undefined"


def test_a_tle_name_never_runs_script_from_the_dropdown(running):
    import dataclasses

    app, browser = running
    viewer = app.viewer
    iss = viewer.sat.element_set
    # Built directly, so the test holds whatever names the parser comes to accept.
    evil = [
        dataclasses.replace(iss, name=payload, satnum=90001 + k)
        for k, payload in enumerate(PAYLOADS)
    ]
    with viewer.lock:
        viewer.element_sets.extend(evil)
        viewer.sat_choice.options = viewer._set_names()
    page = _open(browser, app)
    try:
        for element_set in evil:
            page.get_by_label("Satellite", exact=True).click()
            page.get_by_role("option", name=viewer._name_of(element_set)).click()
            assert _wait_until(lambda es=element_set: viewer.sat.element_set is es)
            assert _no_script_ran(page), element_set.name
            # The name is shown as text, whole.
            assert page.get_by_text(f"showing {element_set.name}").count() == 1
    finally:
        viewer.sat_choice.value = viewer._name_of(iss)
        page.close()


def test_a_pasted_tle_never_runs_script(running):
    app, browser = running
    viewer = app.viewer
    iss = viewer.sat.element_set
    page = _open(browser, app)
    try:
        for payload in PAYLOADS:
            box = page.locator("textarea").first  # the "Paste TLE" box
            box.fill(f"{payload}\n{iss.line1}\n{iss.line2}")
            assert _wait_until(lambda p=payload: viewer.tle_text.value.startswith(p))
            page.get_by_role("button", name="Use pasted TLE").dispatch_event("click")
            assert _wait_until(
                lambda p=payload: (
                    p in viewer.sat_md.content.replace("", "")
                    or viewer.sat.name == p
                    or "error" in viewer.sat_md.content
                )
            )
            assert _no_script_ran(page), payload
            if viewer.sat.name == payload:
                assert page.get_by_text(f"showing {payload}").count() == 1
            else:  # refused: the error says why, as text
                assert page.get_by_text("error:").count() >= 1
    finally:
        viewer.sat_choice.value = viewer._name_of(iss)
        page.close()


# --- issue 12: the filter's axes and its plot lines ---------------------------------------------


def _filter_colours(rgb):
    """Pixels of the filter's dotted axes as drawn: orange x (255, 120, 0) comes out about
    (220, 120, 40) and lime y (190, 255, 0) about (200, 210, 60) (unlit lines, shifted by the
    client's colour management), unlike anything else in the close-up."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    orange = (r > 170) & (g > 0.35 * r) & (g < 0.7 * r) & (b < 0.35 * r)
    lime = (g > 150) & (r > 0.75 * g) & (r < 1.05 * g) & (b < 0.45 * g)
    return int(np.sum(orange | lime))


def test_the_filters_axes_are_drawn(running):
    app, browser = running
    page, client = _open_with_client(browser, app)
    viewer = app.viewer
    viewer.apply_tour_step(6, client=client)  # a close-up of the body, in sunlight
    for key in ("body_filter", "filter_cones"):
        viewer.layer_boxes[key].value = True
    assert viewer.filter_now is not None and viewer.filter_now.shown
    time.sleep(2.0)
    _wait_for_scene(page, timeout_s=15.0)
    shown = _filter_colours(_pixels(page))
    viewer.scene.handles["filt"].visible = False  # control: those pixels were the filter's
    time.sleep(1.5)
    hidden = _filter_colours(_pixels(page))
    viewer.apply_tour_step(0, client=client)
    assert shown - hidden > 100 and hidden < 0.5 * shown, (shown, hidden)
    page.close()


def test_the_plot_draws_the_filter_across_the_eclipse(running):
    app, browser = running
    page = _open(browser, app)
    page.locator(".uplot canvas").first.wait_for(timeout=10_000)
    time.sleep(1.0)
    rgb = _plot_pixels(page)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    filter_line = (g > 180) & (r > 80) & (r < 170) & (b > 80) & (b < 170)  # rgb(120,230,120)
    shade = (b > r + 25) & (b > g + 25) & (b < 140) & (r > 45)  # the eclipse fill
    shaded_columns = np.flatnonzero(shade.sum(axis=0) > 0.3 * rgb.shape[0] * 0.3)
    assert shaded_columns.size > 10, "no eclipse shading in the plot"
    inner = shaded_columns[3:-3]
    # Where the SVD's line has its gap, the filter's goes on (in most shaded columns).
    across = np.mean(filter_line[:, inner].any(axis=0))
    assert across > 0.8, across
    page.close()


# --- issue 11: the Earth albedo layer -----------------------------------------------------------


def _cap_cyan(rgb):
    # The sunlit cap's fill, (0, 220, 255) at 60 % over the lit globe: green and blue well above
    # red (about (40, 125, 130) to (40, 150, 225) on screen). The Blue Marble's oceans have
    # little green, its land and deserts more red; the estimate's pale blue axes and the cap's
    # pale edge have red above 0.6 of green.
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return int(np.sum((g > 90) & (b > 90) & (r < 0.6 * g) & (b > 0.85 * g) & (g > r + 50)))


def test_the_albedo_cap_shows_on_the_globe(running):
    from adcs_viz import state as st

    app, browser = running
    page, client = _open_with_client(browser, app)
    viewer = app.viewer
    try:
        viewer.time_slider.value = round(viewer._minutes(st.day_side_jd(viewer.sat, viewer.jd)), 1)
        viewer.albedo_on.value = True
        viewer._on_overview(None)  # every layer, the albedo's too, at the overview's distance
        assert viewer.view.on("albedo") and viewer.scene.albedo_cap.lit_fraction > 0.5
        time.sleep(2.0)
        _wait_for_scene(page, timeout_s=20.0)
        shown = _cap_cyan(_pixels(page))
        viewer.layer_boxes["albedo"].value = False  # control: the cyan was the cap
        time.sleep(1.5)
        hidden = _cap_cyan(_pixels(page))
        assert shown > 1500 and hidden < 0.1 * shown, (shown, hidden)
    finally:
        viewer.albedo_on.value = False
        viewer.apply_tour_step(0, client=client)
        page.close()
