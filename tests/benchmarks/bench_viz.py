"""Speed of the browser viewer (issue 4). Run by hand:

    .venv/bin/python tests/benchmarks/bench_viz.py

1. One time step's full update on the server (state from the core chain + every scene handle +
   readouts), as the time slider triggers it: median of STEPS steps, without a browser and with
   one headless Chromium connected. Target: median <= 5 ms, so that play runs at 30 fps or more.
   The reference in the same run is ``adcs_cli.core.determine.run_chain`` at one epoch (what
   ``adcs determine`` costs), to show how much the scene adds on top of the physics.
   Then Earth albedo on with its layer shown (the albedo integral in the chain, the sunlit cap
   recomputed and sent every step) against off, in alternating blocks of steps in one viewer,
   so that the other jobs on the machine load both alike.
2. Start-up: from launching ``adcs viz --port 0`` to the page showing the textured Earth in a
   browser that is already open. Target: <= 5 s.
"""

import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

STEPS = 200
UPDATE_BUDGET_MS = 5.0
STARTUP_BUDGET_S = 5.0


def _median_ms(fn, n):
    times = []
    for i in range(n):
        start = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times), 1e3 * float(np.percentile(times, 95))


def bench_update(browser=None):
    from adcs_cli.core import determine, tle
    from adcs_viz import state as st
    from adcs_viz.app import App

    sets = tle.parse_tle_text(tle.bundled_sample_text())
    app = App(sets, sets[0], host="127.0.0.1", port=0)
    page = None
    try:
        if browser is not None:
            page = browser.new_page(viewport={"width": 1024, "height": 768})
            page.goto(app.url, wait_until="domcontentloaded")
            page.get_by_text("Connected").first.wait_for(timeout=30_000)
            time.sleep(2.0)
        viewer = app.viewer
        start = viewer.time_slider.value

        def timed_step(i):
            viewer.time_slider.value = round(start + 0.1 * (i + 1), 1)

        if browser is None:
            update = _median_ms(timed_step, STEPS)
        else:
            # Paced like play at 30 fps; only the update itself is timed. The software-rendered
            # browser shares the 2 cores, so the wall time includes waiting for a core; the
            # thread's CPU time is the server's own work.
            times, cpu_times = [], []
            for i in range(STEPS):
                t0, c0 = time.perf_counter(), time.thread_time()
                timed_step(i)
                times.append(time.perf_counter() - t0)
                cpu_times.append(time.thread_time() - c0)
                time.sleep(1.0 / 30.0)
            update = (
                1e3 * statistics.median(times),
                1e3 * float(np.percentile(times, 95)),
                1e3 * statistics.median(cpu_times),
            )
        sat, settings = viewer.sat, viewer.settings
        A = determine.true_attitude()
        rng = np.random.default_rng(1)
        reference = _median_ms(
            lambda i: determine.run_chain(
                sat.propagator,
                np.array([sat.epoch_jd + i / 1440.0]),
                A_true_body_from_eci=A,
                rng=rng,
            ),
            STEPS,
        )
        state_only = _median_ms(
            lambda i: st.state_at(sat, settings, sat.epoch_jd + i / 1440.0), STEPS
        )
        return update, reference, state_only
    finally:
        if page is not None:
            page.close()
        app.stop()


def bench_albedo_layer(blocks=16, steps=25):
    """Median update (ms) with Earth albedo and its layer off, and on: alternating blocks."""
    from adcs_cli.core import tle
    from adcs_viz.app import App

    sets = tle.parse_tle_text(tle.bundled_sample_text())
    app = App(sets, sets[0], host="127.0.0.1", port=0)
    try:
        viewer = app.viewer
        start = viewer.time_slider.value
        times = {False: [], True: []}
        step = 0
        for block in range(blocks):
            on = block % 2 == 1
            viewer.albedo_on.value = on
            viewer.layer_boxes["albedo"].value = on
            for _ in range(steps):
                step += 1
                t0 = time.perf_counter()
                viewer.time_slider.value = round(start + 0.1 * step, 1)
                times[on].append(time.perf_counter() - t0)
        return tuple(1e3 * statistics.median(times[on]) for on in (False, True))
    finally:
        app.stop()


def _installed_env():
    """The environment of a user's process: bytecode cached, as ``pip install .`` leaves it.

    This machine sets PYTHONDONTWRITEBYTECODE, so every start would compile the viewer and
    its libraries again (seconds); the cache goes to a temporary PYTHONPYCACHEPREFIX instead,
    filled by one untimed start.
    """
    env = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = tempfile.mkdtemp(prefix="adcs-bench-pycache-")
    process, _ = _start_viewer(env)
    process.terminate()
    process.wait(timeout=10)
    return env


def _start_viewer(env):
    """``adcs viz --port 0`` in a process of its own: (process, URL), once it prints the URL."""
    process = subprocess.Popen(
        [sys.executable, "-m", "adcs_cli", "viz", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    for line in process.stdout:
        match = re.search(r"open (http://\S+) in a browser", line)
        if match:
            return process, match.group(1)
    raise RuntimeError("adcs viz printed no URL")


def bench_startup(browser):
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", ".."))
    from tests.test_viz_browser import _colour_counts, _pixels

    env = _installed_env()
    started = time.monotonic()
    process, url = _start_viewer(env)
    try:
        printed = time.monotonic() - started
        page = browser.new_page(viewport={"width": 1024, "height": 768})
        page.goto(url, wait_until="domcontentloaded")
        while _colour_counts(_pixels(page))["blue"] < 2000:
            time.sleep(0.05)
        shown = time.monotonic() - started
        page.close()
        return printed, shown
    finally:
        process.terminate()
        process.wait(timeout=10)


def _launch(p):
    from tests.test_viz_browser import CHROMIUM, FLAGS

    return p.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)


if __name__ == "__main__":
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", ".."))
    (update, upd95), (ref, ref95), (state, _) = bench_update()
    print(
        f"full update, no browser: median {update:.2f} ms (p95 {upd95:.2f}); "
        f"budget {UPDATE_BUDGET_MS} ms"
    )
    print(f"  reference determine.run_chain, 1 epoch: median {ref:.2f} ms (p95 {ref95:.2f})")
    print(
        f"  state only: {state:.2f} ms; update / run_chain = {update / ref:.2f}x; "
        f"update / budget = {update / UPDATE_BUDGET_MS:.2f}"
    )
    off, on = bench_albedo_layer()
    print(
        f"full update, Earth albedo and its layer off / on (alternating blocks): median "
        f"{off:.2f} / {on:.2f} ms; on / off = {on / off:.2f}x; on / budget = "
        f"{on / UPDATE_BUDGET_MS:.2f}"
    )
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        print("playwright missing: browser rows skipped")
        sys.exit(0)
    with sync_playwright() as p:
        browser = _launch(p)
        try:
            (update_b, upd95_b, cpu_b), _, _ = bench_update(browser)
            print(
                f"full update, 1 Chromium client at 30 fps: median {update_b:.2f} ms wall "
                f"(p95 {upd95_b:.2f}), {cpu_b:.2f} ms of the server thread's CPU; "
                f"wall / budget = {update_b / UPDATE_BUDGET_MS:.2f}, "
                f"CPU / budget = {cpu_b / UPDATE_BUDGET_MS:.2f}"
            )
            printed, shown = bench_startup(browser)
            print(
                f"start-up: URL printed after {printed:.2f} s, "
                f"Earth on the page after {shown:.2f} s; "
                f"shown / budget = {shown / STARTUP_BUDGET_S:.2f}"
            )
        finally:
            browser.close()
