"""The viewer's controls, readouts, plot and tour panel, and the controller that ties them together.

:class:`Viewer` owns the shared state (satellite, time, settings, display choices). Every GUI
callback changes that state under one lock and re-renders; the animation loop of
:mod:`adcs_viz.app` calls :meth:`Viewer.tick` with the wall clock. Cameras are per browser: a
tour step moves the camera of the browser that clicked, so two people can look around on their
own while sharing the time and the settings. What depends on the camera but is drawn for all
(which labels the Earth hides, how large the satellite is drawn) follows the camera that moved
last.

Everything shown as markdown or HTML that comes from a file or a user (names, pasted text, error
messages, paths) goes through :func:`adcs_viz.markup.escape` first.
"""

import threading
import time as _time
import warnings

import numpy as np

from adcs_cli import lessons
from adcs_cli.core import propagate, sensors
from adcs_cli.core.errors import AdcsInputError
from adcs_cli.core.julian import datetime_from_jd
from adcs_cli.core.propagate import MINUTES_PER_DAY, STALE_AFTER_DAYS
from adcs_cli.core.timeutil import format_utc
from adcs_viz import camera as cam
from adcs_viz import state as st
from adcs_viz import tour
from adcs_viz.markup import Markup, escape
from adcs_viz.scene import DEFAULT_LAYERS, LAYERS, LEGEND_MARKDOWN, Scene, View, world_from_j2000

WINDOW_MIN = MINUTES_PER_DAY  # the slider spans +-1 day around its centre
SLIDER_STEP_MIN = 0.1  # 6 s: finer than the 1-minute resolution asked for
# Switching satellite keeps the time when it is this close to the new TLE's epoch; farther, the
# time moves to that epoch (an element set is only good for days: thesis 3.2.2).
KEEP_TIME_DAYS = 3.0
SPEEDS = {"1x": 1.0, "10x": 10.0, "60x": 60.0, "300x": 300.0, "1000x": 1000.0}
MODE_LABELS = {"inertial": "inertial (Euler)", "nadir": "nadir pointing", "spin": "spinning"}
VIEW_LABELS = ("inertial (J2000)", "Earth-fixed (ECEF)")
CONE_SCALES = {"x1": 1.0, "x3": 3.0, "x10": 10.0}
SAT_SIZES = {"auto": None, **{f"x{k}": k for k in cam.SAT_SCALES}}
NO_VALUE = "none (eclipse)"  # a readout with no value: no Sun vector, so no estimate


def _vec(v, fmt="{:.4f}"):
    return "(" + ", ".join(fmt.format(x) for x in np.asarray(v)) + ")"


def _csv(v, fmt="{:.6g}"):
    return ",".join(fmt.format(x) for x in np.asarray(v))


def _or_none(value, fmt):
    """``fmt`` of a number, or :data:`NO_VALUE` where there is none (NaN)."""
    values = np.atleast_1d(np.asarray(value, dtype=float))
    return NO_VALUE if np.isnan(values).any() else fmt.format(*values)


def plot_columns(*columns):
    """Plain lists, with None where a value is missing (NaN).

    uPlot draws a gap only at null: at NaN it joins the points on either side, a line across
    the eclipse. viser would cast lists back to float arrays (NaN again), hence
    :func:`set_plot_data`.
    """
    return tuple([float(v) if np.isfinite(v) else None for v in column] for column in columns)


def set_plot_data(plot, columns):
    """Send ``columns`` to a viser uPlot with JSON nulls in the gaps (see :func:`plot_columns`).

    viser's ``plot.data = ...`` casts every column to a float64 array; this queues the same
    update message (``_queue_update``, as the setter does) with the plain lists instead.
    """
    plot._queue_update("data", plot_columns(*columns))


class Viewer:
    """One viewer on one server: the scene, the GUI and their shared state."""

    def __init__(
        self,
        server,
        element_sets,
        element_set,
        *,
        jd_utc=None,
        step=None,
        texture=True,
        tle_path=None,
    ):
        self.server = server
        self.lock = threading.RLock()
        self.element_sets = list(element_sets)
        self.tle_path = tle_path
        self.sat = st.make_satellite(element_set)
        self.settings = st.Settings()
        self.view = View()
        # The tour's times count from the slider's centre: the time asked for, or the epoch.
        self.jd = self.center_jd = self.sat.epoch_jd if jd_utc is None else float(jd_utc)
        self.state = None
        self.window = None
        self.filter_track = None  # the filter's run over the window (state.filter_track)
        self._filter_key = None
        self.filter_now = None  # the filter at the current frame (state.FilterAt)
        self.plot_data = None  # the plot's columns as last sent (lists, None in the gaps)
        self.tour_index = 0 if step is None else int(step) - 1
        self.overview = False
        self.eclipse_note = Markup("")
        self.tour_log = []  # (step index, client id) of every tour click: the server saw it
        self.camera_position = None  # world position of the camera that moved last
        self.error = ""
        self._quiet = False  # set while a tour step changes many controls at once
        self._play_anchor = None
        self._stale_days = None
        server.gui.configure_theme(dark_mode=True, show_share_button=False, control_width="large")
        # Docked, the panel takes its own strip of the page and the scene is centred in the rest.
        server.gui.main_panel.dock_right()
        server.initial_camera.fov = np.deg2rad(cam.FOV_DEG)
        self.scene = Scene(server, texture=texture)
        self.scene.set_field_lines(self.jd)
        self._build_gui()
        server.on_client_connect(self._on_connect)
        with self.lock:
            # The page opens on a tour step's own scene (step 1 unless --step says otherwise).
            self.apply_tour_step(self.tour_index, client=None)

    # --- time window ----------------------------------------------------------------------

    def _minutes(self, jd):
        return (jd - self.sat.epoch_jd) * MINUTES_PER_DAY

    def _slider_range(self):
        centre = round(self._minutes(self.center_jd), 1)
        return centre - WINDOW_MIN, centre + WINDOW_MIN

    def _set_time(self, jd):
        """Move the slider (quietly) to ``jd``, inside its window."""
        low, high = self._slider_range()
        minutes = min(max(round(self._minutes(jd), 1), low), high)
        self.time_slider.value = minutes
        self.jd = self.sat.epoch_jd + minutes / MINUTES_PER_DAY

    # --- GUI ------------------------------------------------------------------------------

    def _build_gui(self):
        gui = self.server.gui
        with gui.add_folder("Guided tour"):
            self.tour_md = gui.add_markdown("")
            self.command_html = gui.add_html("")
            self.back_button = gui.add_button("Back")
            self.next_button = gui.add_button("Next")
            self.overview_button = gui.add_button("Overview: every layer")
        self.back_button.on_click(lambda event: self._on_tour(-1, event))
        self.next_button.on_click(lambda event: self._on_tour(+1, event))
        self.overview_button.on_click(lambda event: self._on_overview(event))
        with gui.add_folder("Legend"):
            gui.add_markdown(LEGEND_MARKDOWN)
        self._build_time(gui)
        self._build_satellite(gui)
        self._build_noise(gui)
        self._build_albedo(gui)
        self._build_display(gui)
        with gui.add_folder("Readouts"):
            self.readout_md = gui.add_markdown("")
        with gui.add_folder("Attitude error over one orbit"):
            self.plot = gui.add_uplot(
                data=tuple(np.zeros(2) for _ in range(6)),
                series=(
                    {"label": "minutes from TLE epoch"},
                    {
                        "label": "eclipse",
                        "stroke": "rgba(120,120,200,0.0)",
                        "fill": "rgba(110,110,190,0.35)",
                    },
                    {"label": "error (deg)", "stroke": "rgb(255,120,80)", "width": 2},
                    {"label": "1σ = sqrt(tr P) (deg)", "stroke": "rgb(120,200,255)", "width": 2},
                    {"label": "filter error (deg)", "stroke": "rgb(120,230,120)", "width": 2},
                    {
                        "label": "filter 3σ = 3 sqrt(tr P) (deg)",
                        "stroke": "rgb(190,150,255)",
                        "width": 2,
                        "dash": (6.0, 4.0),
                    },
                ),
                scales={"x": {"time": False}},
                aspect=1.4,
            )
            self.now_md = gui.add_markdown("")

    def _build_time(self, gui):
        low, high = self._slider_range()
        with gui.add_folder("Time"):
            self.time_slider = gui.add_slider(
                "min from epoch",
                min=low,
                max=high,
                step=SLIDER_STEP_MIN,
                initial_value=round(self._minutes(self.jd), 1),
            )
            self.play = gui.add_checkbox("Play", initial_value=False)
            self.speed = gui.add_dropdown("Speed", tuple(SPEEDS), initial_value="60x")
            self.time_md = gui.add_markdown("")
            self.stale_md = gui.add_markdown("")
        self.time_slider.on_update(lambda _: self._on_time())
        self.play.on_update(lambda _: self._on_play())
        self.speed.on_update(lambda _: self._on_play())

    def _build_satellite(self, gui):
        with gui.add_folder("Satellite"):
            self.sat_choice = gui.add_dropdown(
                "Satellite", self._set_names(), initial_value=self._name_of(self.sat.element_set)
            )
            self.tle_text = gui.add_text("Paste TLE", "", multiline=True)
            self.tle_button = gui.add_button("Use pasted TLE")
            self.sat_md = gui.add_markdown("")
            self.mode = gui.add_dropdown(
                "Attitude",
                tuple(MODE_LABELS.values()),
                initial_value=MODE_LABELS[self.settings.attitude_mode],
            )
            s = self.settings
            self.roll = gui.add_slider(
                "roll (deg)", min=-180, max=180, step=1, initial_value=s.roll_deg
            )
            self.pitch = gui.add_slider(
                "pitch (deg)", min=-90, max=90, step=1, initial_value=s.pitch_deg
            )
            self.yaw = gui.add_slider(
                "yaw (deg)", min=-180, max=180, step=1, initial_value=s.yaw_deg
            )
            self.spin = gui.add_slider(
                "spin (deg/s)", min=-10, max=10, step=0.1, initial_value=s.spin_rate_deg_s
            )
        self.sat_choice.on_update(lambda _: self._on_sat_choice())
        self.tle_button.on_click(lambda _: self._on_pasted_tle())
        for handle in (self.mode, self.roll, self.pitch, self.yaw, self.spin):
            handle.on_update(lambda _: self._on_settings())

    def _build_noise(self, gui):
        s = self.settings
        with gui.add_folder("Sensor noise"):
            self.sun_noise = gui.add_slider(
                "sun σ (of I_max)", min=0.0, max=0.1, step=0.005, initial_value=s.sun_noise
            )
            self.mag_noise = gui.add_slider(
                "mag σ (nT)", min=0.0, max=2000.0, step=50.0, initial_value=s.mag_noise_nT
            )
            self.seed = gui.add_number("seed", initial_value=s.seed, min=0, step=1)
            self.reseed = gui.add_button("Reseed")
        for handle in (self.sun_noise, self.mag_noise, self.seed):
            handle.on_update(lambda _: self._on_settings())
        self.reseed.on_click(lambda _: self._on_reseed())

    def _build_albedo(self, gui):
        """The world's Earth albedo: off by default (the thesis' ideal sensors), else its value."""
        with gui.add_folder("Earth albedo"):
            self.albedo_on = gui.add_checkbox("albedo on the sun sensors", initial_value=False)
            self.albedo_value = gui.add_slider(
                "albedo", min=0.0, max=1.0, step=0.01, initial_value=sensors.EARTH_ALBEDO
            )
            gui.add_markdown(lessons.ALBEDO_CONTROL_NOTE)
        for handle in (self.albedo_on, self.albedo_value):
            handle.on_update(lambda _: self._on_settings())

    def _albedo_setting(self):
        """The world's albedo the controls ask for: the slider's value when on, else 0."""
        return float(self.albedo_value.value) if self.albedo_on.value else 0.0

    def _build_display(self, gui):
        with gui.add_folder("Display"):
            self.view_choice = gui.add_dropdown("View", VIEW_LABELS, initial_value=VIEW_LABELS[0])
            self.shadow_choice = gui.add_dropdown(
                "Shadow", st.SHADOW_MODELS, initial_value="cylindrical"
            )
            self.cone_choice = gui.add_dropdown("Cones", tuple(CONE_SCALES), initial_value="x1")
            self.size_choice = gui.add_dropdown(
                "Satellite size", tuple(SAT_SIZES), initial_value="auto"
            )
            self.layer_boxes = {
                key: gui.add_checkbox(label, initial_value=DEFAULT_LAYERS[key])
                for key, label in LAYERS.items()
            }
        for handle in (
            self.view_choice,
            self.shadow_choice,
            self.cone_choice,
            *self.layer_boxes.values(),
        ):
            handle.on_update(lambda _: self._on_display())
        self.size_choice.on_update(lambda _: self._on_camera_moved())

    # --- callbacks ------------------------------------------------------------------------

    def _on_time(self):
        with self.lock:
            self.jd = self.sat.epoch_jd + self.time_slider.value / MINUTES_PER_DAY
            if self._play_anchor is not None and not self._in_tick:
                self._anchor_play()  # the user dragged the slider while playing
            if not self._quiet:
                self.render()

    _in_tick = False

    def _on_play(self):
        with self.lock:
            self._play_anchor = None
            if self.play.value:
                self._anchor_play()

    def _anchor_play(self):
        self._play_anchor = (_time.monotonic(), self.time_slider.value)

    def tick(self, now=None):
        """Advance the time if playing, from the wall clock (not from a frame count)."""
        with self.lock:
            if not self.play.value or self._play_anchor is None:
                return
            now = _time.monotonic() if now is None else now
            wall0, minutes0 = self._play_anchor
            minutes = minutes0 + SPEEDS[self.speed.value] * (now - wall0) / 60.0
            low, high = self._slider_range()
            if minutes > high:  # wrap around to the start of the window
                minutes = low
                self._play_anchor = (now, low)
            self._in_tick = True
            try:
                self.time_slider.value = round(minutes, 4)
            finally:
                self._in_tick = False

    def _on_settings(self):
        with self.lock:
            mode = {label: key for key, label in MODE_LABELS.items()}[self.mode.value]
            self.settings = self.settings.with_(
                attitude_mode=mode,
                roll_deg=float(self.roll.value),
                pitch_deg=float(self.pitch.value),
                yaw_deg=float(self.yaw.value),
                spin_rate_deg_s=float(self.spin.value),
                sun_noise=float(self.sun_noise.value),
                mag_noise_nT=float(self.mag_noise.value),
                seed=int(self.seed.value),
                shadow_model=self.shadow_choice.value,
                albedo=self._albedo_setting(),
            )
            if not self._quiet:
                self.render(refresh=True)

    def _on_reseed(self):
        with self.lock:
            self.seed.value = int(self.seed.value) + 1

    def _on_display(self):
        with self.lock:
            previous = self.view
            self.view = View(
                layers=tuple(sorted((k, bool(b.value)) for k, b in self.layer_boxes.items())),
                earth_fixed=self.view_choice.value == VIEW_LABELS[1],
                cone_scale=CONE_SCALES[self.cone_choice.value],
            )
            if self.settings.shadow_model != self.shadow_choice.value:
                self._on_settings()
            elif not self._quiet:
                self.render()
            if self.view.earth_fixed != previous.earth_fixed and not self._quiet:
                self._reaim_cameras(previous, self.view)

    # --- cameras --------------------------------------------------------------------------

    def _on_connect(self, client):
        client.camera.on_update(lambda camera: self._on_camera(camera))

    def _on_camera(self, camera):
        with self.lock:
            self.camera_position = np.array(camera.position, dtype=float)
            self._on_camera_moved()

    def _sat_world(self, s, view):
        return world_from_j2000(s, view) @ s.sat_position

    def _on_camera_moved(self):
        """Re-choose what depends on the camera: the satellite's size, the hidden labels."""
        with self.lock:
            s = self.state
            if s is None:
                return
            size = SAT_SIZES[self.size_choice.value]
            if size is None and self.camera_position is not None:
                distance = np.linalg.norm(self.camera_position - self._sat_world(s, self.view))
                size = cam.satellite_scale(distance)
            if size is not None and size != self.scene.sat_scale:
                self.scene.set_sat_scale(size)
                with self.server.atomic():
                    self._update_scene(s)  # the arrows and labels that scale per frame
            else:
                self.scene.update_labels(s, self.view, self.camera_position)

    def _clients(self, client):
        return [client] if client is not None else list(self.server.get_clients().values())

    def _reaim_cameras(self, old_view, new_view):
        """After a change of view, point every camera at the satellite, from the same side.

        The world turned by R = W_new W_old^T (W: J2000 to the world), so the camera's offset
        from what it looked at turns by R too, and is then measured from the satellite.
        """
        s = self.state
        R = world_from_j2000(s, new_view) @ world_from_j2000(s, old_view).T
        sat = self._sat_world(s, new_view)

        def reaim(camera):
            offset = R @ (np.asarray(camera.position) - np.asarray(camera.look_at))
            camera.position = tuple(sat + offset)  # position first, as viser's client expects
            camera.look_at = tuple(sat)
            return sat + offset

        for client in self._clients(None):
            with client.atomic():
                self.camera_position = reaim(client.camera)
        initial = reaim(self.server.initial_camera)
        if self.camera_position is None:
            self.camera_position = initial
        self._on_camera_moved()

    def _set_camera(self, step, s, *, client):
        """Point ``client``'s camera (all cameras if None, and new ones) as ``step`` says."""
        fov = np.deg2rad(cam.FOV_DEG)
        for c in self._clients(client):
            aspect = float(c.camera.aspect) or cam.VIEWPORT_PX[0] / cam.VIEWPORT_PX[1]
            height = cam.VIEWPORT_PX[1]
            camera, _ = tour.frame(step, s, viewport=(int(round(aspect * height)), height))
            with c.atomic():
                c.camera.fov = fov
                c.camera.position = camera.position
                c.camera.look_at = camera.look_at
            self.camera_position = np.array(camera.position)
        default, _ = tour.frame(step, s)
        initial = self.server.initial_camera
        initial.fov = fov
        initial.position = default.position
        initial.look_at = default.look_at
        if client is None:
            self.camera_position = np.array(default.position)
        self._on_camera_moved()

    # --- satellites -----------------------------------------------------------------------

    @staticmethod
    def _name_of(element_set):
        return f"{element_set.label} ({element_set.satnum})"

    def _set_names(self):
        return tuple(self._name_of(s) for s in self.element_sets)

    def _on_sat_choice(self):
        with self.lock:
            names = self._set_names()
            if self.sat_choice.value in names:
                chosen = self.element_sets[names.index(self.sat_choice.value)]
                if chosen is not self.sat.element_set:
                    self._switch_to(chosen)

    def _on_pasted_tle(self):
        from adcs_cli.core.tle import parse_tle_text

        with self.lock:
            try:
                sets = parse_tle_text(self.tle_text.value, source="pasted TLE")
                st.make_satellite(sets[0])  # SGP4 may refuse what the parser accepts
            except AdcsInputError as exc:
                self._show_sat_error(exc)
                return
            self.element_sets = list(sets) + [
                s for s in self.element_sets if s.satnum not in {x.satnum for x in sets}
            ]
            self.sat_choice.options = self._set_names()
            self._switch_to(sets[0])

    def _show_sat_error(self, exc):
        self.sat_md.content = (
            f"**error:** {escape(exc, max_chars=300)}  \n(still showing {escape(self.sat.name)})"
        )

    def _switch_to(self, element_set):
        """Show another satellite; far from its epoch, the time moves there (slider centred)."""
        previous = (self.sat, self.jd, self.center_jd)
        was_quiet, self._quiet = self._quiet, True
        try:
            self.sat = st.make_satellite(element_set)
            if abs(self.jd - self.sat.epoch_jd) > KEEP_TIME_DAYS:
                self.jd = self.center_jd = self.sat.epoch_jd
            low, high = self._slider_range()
            self.time_slider.min, self.time_slider.max = low, high
            self._set_time(self.jd)
            self.sat_choice.value = self._name_of(element_set)
            self.eclipse_note = Markup("")
            self.render(refresh=True)
        except AdcsInputError as exc:
            self.sat, self.jd, self.center_jd = previous
            self._show_sat_error(exc)
            self.render(refresh=True)
            return
        finally:
            self._quiet = was_quiet
        self.sat_md.content = (
            f"showing **{escape(self.sat.name)}**, epoch "
            f"{format_utc(self.sat.element_set.epoch)} UTC"
        )

    # --- rendering ------------------------------------------------------------------------

    def render(self, *, refresh=False):
        """Compute the state at the current time and move the scene, readouts and plot."""
        with self.lock:
            s = st.state_at(self.sat, self.settings, self.jd)
            half_orbit = 0.5 * self.sat.period_min / MINUTES_PER_DAY
            if (
                refresh
                or self.window is None
                or abs(self.jd - self._window_center) > 0.25 * half_orbit
            ):
                self._refresh_window()
            with self.server.atomic():
                self._update_scene(s)
                self.readout_md.content = self._readouts(s)
                self.time_md.content = f"{format_utc(datetime_from_jd(s.jd_utc))} UTC"
                self.stale_md.content = self._stale_warning(s)
                self.now_md.content = (
                    f"now: {float(s.minutes_since_epoch):.1f} min; shaded: eclipse "
                    f"({self.settings.shadow_model}); the SVD's gaps: no Sun vector. The filter "
                    f"(gyro {st.FILTER_GYRO_HZ:g} Hz, vectors {st.FILTER_VECTOR_HZ:g} Hz, its "
                    "own noise draws) goes on through the eclipse."
                )
                self._refresh_tour(s)
            self.state = s
            return s

    def _update_scene(self, s):
        self.filter_now = None if self.filter_track is None else st.filter_at(self.filter_track, s)
        self.scene.update(
            s,
            self.view,
            name=self.sat.name,
            camera_position=self.camera_position,
            filt=self.filter_now,
        )

    def _stale_warning(self, s):
        """The CLI's stale-TLE warning (the core's words), or '' within 14 days of the epoch."""
        days = abs(float(s.minutes_since_epoch)) / MINUTES_PER_DAY
        if days <= STALE_AFTER_DAYS:
            self._stale_days = None
            return ""
        if self._stale_days is None or abs(days - self._stale_days[0]) >= 0.05:
            trajectory = self.sat.propagator.teme(np.array([float(s.jd_utc)]))  # the memo
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                propagate.warn_if_stale(trajectory)
            text = str(caught[0].message) if caught else ""
            self._stale_days = (days, f"**warning:** {escape(text)}")
        return self._stale_days[1]

    def _refresh_window(self):
        self._window_center = self.jd
        self.window = w = st.orbit_window(self.sat, self.settings, self.jd)
        self.scene.set_orbit(w)
        error = np.asarray(w.error_deg, dtype=float)
        sigma = np.asarray(w.total_sigma_deg, dtype=float)
        key = st.filter_key(self.sat, self.settings, self.jd)
        if key != self._filter_key:  # the filter's run, once per window (not per frame)
            self.filter_track = st.filter_track(self.sat, self.settings, self.jd)
            self._filter_key = key
        filter_error, filter_3sigma = st.filter_on_window(self.filter_track, w)
        curves = np.concatenate([error, sigma, filter_error, filter_3sigma, [0.1]])
        top = float(np.nanmax(curves) * 1.1)
        shaded = w.in_eclipse | (w.illumination < 1.0)
        shade = np.where(shaded, top, np.nan)  # a filled block over the eclipse, nothing else
        columns = (w.minutes_since_epoch, shade, error, sigma, filter_error, filter_3sigma)
        self.plot_data = plot_columns(*columns)
        set_plot_data(self.plot, columns)

    def _readouts(self, s):
        eclipse = {
            "sunlit": "sunlit",
            "penumbra": f"penumbra ({s.illumination:.0%} of the Sun)",
            "umbra": "in eclipse (umbra)",
        }[str(s.shadow)]
        lines = [
            "| | |",
            "|---|---|",
            f"| UTC | {format_utc(datetime_from_jd(s.jd_utc))} |",
            f"| JD | {float(s.jd_utc):.6f} |",
            f"| Sun, J2000 (from sat) | {_vec(s.sun_from_sat_j2000_unit)} |",
            f"| Eclipse ({s.shadow_model}) | {eclipse} |",
            f"| B, J2000 | {_vec(s.b_j2000_nT, '{:.0f}')} nT, abs {s.b_total_nT:.0f} nT |",
            f"| q_true (xyzw) | {_vec(s.q_true_xyzw)} |",
            f"| q_est (xyzw) | {_or_none(s.q_est_xyzw, '({:.4f}, {:.4f}, {:.4f}, {:.4f})')} |",
            f"| error | {_or_none(s.error_deg, '{:.3f}°')} |",
            f"| σ about x, y, z | {_or_none(s.sigma_deg, '({:.3f}, {:.3f}, {:.3f})°')} |",
        ]
        f = self.filter_now
        if f is not None:
            lines.append(
                f"| filter (MEKF): error, 1σ | "
                f"{_or_none(f.error_deg, '{:.3f}°')}, {_or_none(f.total_sigma_deg, '{:.3f}°')} |"
            )
        trusted = f"{'yes' if s.trusted else 'no'} ({escape(s.trust_reason)})"
        lines.append(f"| trusted | {trusted if s.has_estimate else NO_VALUE} |")
        lines.append(
            f"| sensor σ: Sun, B | {_or_none(s.sigma_sun_deg, '{:.3f}°')}, "
            f"{_or_none(s.sigma_mag_deg, '{:.3f}°')} |"
        )
        lines += self._albedo_readouts(s)
        if self.error:
            lines.append(f"\n**error:** {escape(self.error)}")
        return "\n".join(lines)

    def _albedo_readouts(self, s):
        """Rows for Earth albedo: its vector, the tilt it gives the Sun, the faces' share."""
        cap = self.scene.albedo_cap
        ground = (
            [] if cap is None else [f"| ground in view sunlit | {float(cap.lit_fraction):.0%} |"]
        )
        if self.settings.albedo == 0.0:
            return ["| Earth albedo | off |", *ground]
        a = s.albedo_vector_j2000
        faces = ", ".join(
            f"{name} {value:.3f}"
            for name, value in zip(st.sensors.FACE_NAMES, s.albedo_readings, strict=True)
        )
        return [
            f"| Earth albedo | {self.settings.albedo:.2f} |",
            f"| albedo vector a, J2000 | {_vec(a)}, abs {np.linalg.norm(a):.4f} I_max |",
            f"| a in the body frame | {_vec(s.albedo_vector_body)} I_max |",
            f"| Sun tilt by albedo | {_or_none(s.albedo_tilt_deg, '{:.2f}°')} |",
            f"| albedo in the readings | {faces} |",
            *ground,
        ]

    # --- tour -----------------------------------------------------------------------------

    def _on_tour(self, delta, event):
        with self.lock:
            index = 0 if self.overview and delta < 0 else self.tour_index + delta
            index = min(max(index, 0), len(tour.STEPS) - 1)
            self.tour_log.append((index, getattr(event, "client_id", None)))
            self.apply_tour_step(index, client=getattr(event, "client", None))

    def tour_values(self, s):
        """Values for the tour's placeholders: the current numbers and the CLI's options."""
        es = self.sat.element_set
        sun_km = s.sun_j2000_unit * s.sun_distance_km
        lit = bool(s.has_estimate)
        return {
            "jd": f"{float(s.jd_utc):.6f}",
            "time": format_utc(datetime_from_jd(s.jd_utc)),
            "r_km": _csv(s.r_j2000_km, "{:.3f}"),
            "r_ecef_km": _csv(s.r_ecef_km, "{:.3f}"),
            "sun_km": _csv(sun_km, "{:.0f}"),
            "readings": _csv(s.sun_readings, "{:.4f}"),
            "period_min": f"{self.sat.period_min:.1f}",
            "b_nT": f"{float(s.b_total_nT):,.0f}".replace(",", " "),
            "error": f"here {float(s.error_deg):.2f}° off" if lit else f"{NO_VALUE} now",
            "tle_opt": f" {tour.shell_word(self.tle_path)}" if self.tle_path else "",
            "sat_opt": f" --sat {tour.shell_word(es.satnum)}",
            "sun_body": _csv(s.sun_body_measured_unit, "{:.6f}"),
            "sun_eci": _csv(s.sun_from_sat_j2000_unit, "{:.6f}"),
            "mag_body": _csv(s.mag_body_nT, "{:.1f}"),
            "mag_eci": _csv(s.b_j2000_nT, "{:.1f}"),
            "sigma_sun_deg": f"{float(s.sigma_sun_deg):.4f}",
            "sigma_mag_deg": f"{float(s.sigma_mag_deg):.4f}",
            "eclipse_note": self.eclipse_note,
            "albedo_note": self._albedo_note(s),
            "no_estimate": not lit,
        }

    def _albedo_note(self, s):
        """Step 3's words on albedo: how to switch it on, or what it adds now."""
        if self.settings.albedo == 0.0:
            return Markup(lessons.ALBEDO_OFF_NOTE)
        k = int(np.argmax(s.albedo_readings))
        tilt = s.albedo_tilt_deg
        return Markup(
            lessons.ALBEDO_ON_NOTE.format(
                albedo=f"{self.settings.albedo:.2f}",
                face=st.sensors.FACE_NAMES[k],
                reading=f"{float(s.albedo_readings[k]):.3f}",
                size=f"{float(np.linalg.norm(s.albedo_vector_j2000)):.3f}",
                tilt=(
                    lessons.ALBEDO_NO_DIRECT_SUN
                    if np.isnan(tilt)
                    else lessons.ALBEDO_TILT.format(tilt_deg=f"{float(tilt):.1f}")
                ),
            )
        )

    def _refresh_tour(self, s):
        """The tour panel for the current step and state: never stale."""
        last = len(tour.STEPS) - 1
        if self.overview:
            self.tour_md.content = tour.OVERVIEW_TEXT
            self.command_html.content = ""
        else:
            values = self.tour_values(s)
            self.tour_md.content = tour.markdown(self.tour_index, values)
            self.command_html.content = tour.command_html(self.tour_index, values)
        at_end = self.tour_index == last and not self.overview
        self.back_button.disabled = self.tour_index == 0 and not self.overview
        self.next_button.disabled = at_end
        self.next_button.label = "End of the tour" if at_end else "Next"

    def _find_eclipse(self, base, model):
        """The middle of an eclipse within a day, switching satellite if this one has none."""
        jd = st.first_eclipse_jd(self.sat, base, model=model, within_days=self._search_days())
        if jd is not None:
            return jd
        s = st.state_at(self.sat, self.settings, base)
        beta_deg, limit_deg = st.sun_beta_deg(s)
        name = self.sat.name
        note = lessons.NO_ECLIPSE_NOTE.format(
            name=escape(name),
            time=escape(format_utc(datetime_from_jd(base))),
            beta_deg=f"{beta_deg:.0f}",
            limit_deg=f"{limit_deg:.0f}",
        )
        other = self._satellite_with_eclipse(model)
        if other is None:
            self.eclipse_note = Markup(note + lessons.NO_OTHER_SATELLITE_NOTE)
            return None
        self._switch_to(other)
        jd = st.first_eclipse_jd(
            self.sat, self.center_jd, model=model, within_days=self._search_days()
        )
        self.eclipse_note = Markup(
            note + lessons.OTHER_SATELLITE_NOTE.format(other=escape(other.label), name=escape(name))
        )
        return jd

    def _search_days(self):
        # Within a day of the tour's start, and the whole eclipse inside the slider's window.
        return WINDOW_MIN / MINUTES_PER_DAY - 0.5 * self.sat.period_min / MINUTES_PER_DAY

    def _satellite_with_eclipse(self, model):
        """The first other loaded (or bundled) element set with an eclipse within a day."""
        from adcs_cli.core import tle

        candidates = self.element_sets + tle.parse_tle_text(tle.bundled_sample_text())
        seen = {self.sat.element_set.satnum}
        for element_set in candidates:
            if element_set.satnum in seen:
                continue
            seen.add(element_set.satnum)
            try:
                sat = st.make_satellite(element_set)
            except AdcsInputError:
                continue
            keep = abs(self.center_jd - sat.epoch_jd) <= KEEP_TIME_DAYS
            start = self.center_jd if keep else sat.epoch_jd
            days = WINDOW_MIN / MINUTES_PER_DAY - 0.5 * sat.period_min / MINUTES_PER_DAY
            if st.first_eclipse_jd(sat, start, model=model, within_days=days) is not None:
                return element_set
        return None

    def _apply_controls(self, layers, *, earth_fixed, cone_scale, shadow_model):
        """Set the display controls quietly (one render afterwards)."""
        self.play.value = False
        self._play_anchor = None
        self.shadow_choice.value = shadow_model
        self.view_choice.value = VIEW_LABELS[1] if earth_fixed else VIEW_LABELS[0]
        self.cone_choice.value = {v: k for k, v in CONE_SCALES.items()}[cone_scale]
        for key, box in self.layer_boxes.items():
            box.value = layers[key]
        self._on_settings()
        self._on_display()

    def apply_tour_step(self, index, *, client):
        """Set time, layers, view and settings of step ``index``; move ``client``'s camera."""
        step = tour.STEPS[index]
        self.tour_index = index
        self.overview = False
        self.eclipse_note = Markup("")
        self._quiet = True
        try:
            shadow_model = step.settings.get("shadow_model", "cylindrical")
            self._apply_controls(
                step.layers,
                earth_fixed=step.earth_fixed,
                cone_scale=step.cone_scale,
                shadow_model=shadow_model,
            )
            base = self.center_jd
            if step.time == "eclipse":
                jd = self._find_eclipse(base, shadow_model)
                base = self.center_jd  # the satellite, and so the centre, may have changed
            elif step.time == "day":
                jd = st.day_side_jd(self.sat, base)
            else:
                jd = base + float(step.time) / MINUTES_PER_DAY
            self._set_time(base if jd is None else jd)
        finally:
            self._quiet = False
        s = self.render(refresh=True)
        self._set_camera(step, s, client=client)

    def _on_overview(self, event):
        with self.lock:
            self.overview = True
            self._quiet = True
            try:
                self._apply_controls(
                    DEFAULT_LAYERS,
                    earth_fixed=False,
                    cone_scale=1.0,
                    shadow_model=self.settings.shadow_model,
                )
            finally:
                self._quiet = False
            s = self.render(refresh=True)
            self._set_camera(tour.OVERVIEW, s, client=getattr(event, "client", None))
