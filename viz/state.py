"""Everything the viewer draws at one time, computed from ``adcs_cli.core`` (no viser here).

The chain is the thesis' Figure 12, computed by ``adcs_cli.core.determine.run_chain`` (the same
numbers as ``adcs determine``):

1. time -> Julian date (eqs. 3-7); J2000 <-> ECEF by precession, nutation and GMST;
2. TLE -> SGP4 -> position and velocity in J2000;
3. almanac Sun (eqs. 8-11), seen from the satellite (eq. 12); eclipse (cylindrical or conical);
4. IGRF-14 field at the satellite, in ECEF, rotated to J2000;
5. a *true* attitude (inertial Euler angles, nadir pointing or spinning) gives the body-frame
   Sun and field; the six sun sensors (eqs. 13-17) and the magnetometer measure them with noise,
   and with Earth albedo on, the sun sensors also read the light of the sunlit ground in view
   (the world's albedo setting, :mod:`adcs_cli.core.albedo`);
6. the SVD solution of Wahba's problem (eqs. 21-23) gives the estimate and its covariance.

Every function is vectorised over epochs (batch axes first), so the same code gives one frame of
the animation and the whole orbit of the plot.

Time. The viewer's clock is one float JD (its slider moves in tenths of a minute, far above the
40 us a float JD resolves). Each function here turns it into a two-part
:class:`~adcs_cli.core.julian.UtcJD` at its entry (``as_utc_jd``), and the chain runs on that;
the times handed back to the GUI (``VizState.jd_utc``, ``first_eclipse_jd``) are floats again.

Noise. The scene must show the *same* estimate every time the slider comes back to a moment, and
the plot must agree with the readouts. So the noise is not drawn afresh per frame: each
:data:`NOISE_SLOT_S` of simulated time owns a fixed row of a table of standard normal numbers
made from the seed (:class:`SlotNoise`), which the core's sensor models draw from as they would
from a ``numpy.random.Generator``.
"""

import functools
import warnings
from dataclasses import dataclass, fields, replace

import numpy as np

from adcs_cli.core import albedo as albedo_model
from adcs_cli.core import attitude, determine, eclipse, frames, igrf, propagate, sensors, world
from adcs_cli.core.geodesy import WGS84_A_KM
from adcs_cli.core.julian import SECONDS_PER_DAY, as_utc_jd

SCENE_UNIT_KM = WGS84_A_KM  # one scene unit is one Earth radius (WGS-84 equatorial)

ATTITUDE_MODES = ("inertial", "nadir", "spin")
SHADOW_MODELS = ("cylindrical", "conical")
SHADOW_STATES = ("sunlit", "penumbra", "umbra")

NOISE_SLOT_S = 10.0  # each 10 s of simulated time keeps one noise draw
NOISE_SLOTS = 2 * 8640  # two days of slots, then the table repeats
NOISE_COLUMNS = 16  # normals per slot: 6 sun-sensor faces + 3 magnetometer axes + spare

# Satellite colours (RGB): the eclipse test checks these against the core's eclipse state.
SAT_RGB = {
    "sunlit": (235, 235, 225),
    "penumbra": (235, 140, 40),
    "umbra": (90, 90, 240),  # blue, lit by the Sun lamp only on one side: dark on screen
}


@dataclass(frozen=True)
class Settings:
    """What the user chose in the GUI (everything but the time and the satellite).

    Noise is in the sensors' own units: the sun-sensor reading noise as a fraction of the full
    normal-incidence reading ``I_max``, the magnetometer noise in nT (HMC5983 default 200 nT).
    ``albedo`` is the simulated world's Earth albedo (``World.albedo``, as ``adcs determine``
    and ``adcs budget`` set it): 0, the default, is no albedo.
    """

    attitude_mode: str = "nadir"
    roll_deg: float = 20.0
    pitch_deg: float = -10.0
    yaw_deg: float = 30.0
    spin_rate_deg_s: float = 2.0
    sun_noise: float = determine.DEFAULT_SUN_NOISE
    mag_noise_nT: float = sensors.HMC5983_NOISE_NT
    seed: int = 1
    shadow_model: str = "cylindrical"
    albedo: float = 0.0

    def __post_init__(self):
        if self.attitude_mode not in ATTITUDE_MODES:
            raise ValueError(f"attitude mode {self.attitude_mode!r} not in {ATTITUDE_MODES}")
        if self.shadow_model not in SHADOW_MODELS:
            raise ValueError(f"shadow model {self.shadow_model!r} not in {SHADOW_MODELS}")
        albedo_model.check_albedo(self.albedo)

    def with_(self, **changes):
        """A copy with some fields changed (the settings are immutable)."""
        return replace(self, **changes)


@dataclass(frozen=True)
class Satellite:
    """One element set, ready for SGP4."""

    element_set: object  # adcs_cli.core.tle.ElementSet
    propagator: object  # adcs_cli.core.propagate.Propagator
    epoch_jd: float  # UTC, one float for the GUI's clock (``epoch`` keeps the two parts)

    @property
    def epoch(self):
        """The TLE epoch as a two-part UTC date (:class:`UtcJD`)."""
        return self.propagator.epoch

    @property
    def name(self):
        """Name for the GUI: the TLE's name line, or the catalog number."""
        return self.element_set.label

    @property
    def period_min(self):
        """Orbital period from the TLE mean motion, minutes."""
        return self.element_set.period_min


class LastCallPropagator(propagate.Propagator):
    """A :class:`~adcs_cli.core.propagate.Propagator` that keeps its last SGP4 result.

    The viewer's only cache. Each frame needs the position and velocity first (the nadir-pointing
    truth depends on them), then ``determine.run_chain`` propagates the same epochs again: with
    this one-entry memo SGP4 runs once per frame. It never warns about a stale TLE, which would
    repeat on every frame; ``adcs viz`` warns once at start.
    """

    _last = None  # (key, Trajectory with read-only arrays)

    def teme(self, jd_utc, *, jd_fraction=0.0, strict=True, warn_stale=True):
        """As :meth:`Propagator.teme`, from the memo when the epochs are the last ones."""
        t = as_utc_jd(jd_utc, jd_fraction)
        key = (t.shape, t.day.tobytes(), t.fraction.tobytes(), strict)
        last = self._last
        if last is not None and last[0] == key:
            return last[1]
        trajectory = super().teme(t, strict=strict, warn_stale=False)
        for array in (trajectory.r_km, trajectory.v_km_s):
            array.setflags(write=False)  # shared by the callers of one frame
        self._last = (key, trajectory)
        return trajectory


def make_satellite(element_set):
    """Prepare an element set for propagation (SGP4 initialisation runs once here)."""
    propagator = LastCallPropagator(element_set.line1, element_set.line2, name=element_set.name)
    return Satellite(element_set, propagator, float(propagator.epoch_jd_utc))


# --- noise ---------------------------------------------------------------------------------


@functools.lru_cache(maxsize=4)
def _noise_table(seed):
    table = np.random.default_rng(seed).standard_normal((NOISE_SLOTS, NOISE_COLUMNS))
    table.setflags(write=False)
    return table


class SlotNoise:
    """Fixed standard-normal draws per slot of simulated time, used in place of a Generator.

    ``normal(loc, scale, size)`` returns, for epochs whose batch shape is ``size[:-1]``, the
    next ``size[-1]`` columns of each epoch's row, so two calls (sun sensors, then magnetometer)
    get different, independent numbers. Same seed and same time: same noise.
    """

    def __init__(self, seed, slots):
        self._table = _noise_table(int(seed))
        self._slots = np.asarray(slots) % NOISE_SLOTS
        self._column = 0

    def normal(self, loc=0.0, scale=1.0, size=None):
        """Standard normals of shape ``size`` = batch shape + (k,), scaled and shifted."""
        k = size[-1]
        if tuple(size[:-1]) != self._slots.shape or self._column + k > NOISE_COLUMNS:
            raise ValueError(f"SlotNoise cannot give shape {size} for slots {self._slots.shape}")
        draw = self._table[self._slots, self._column : self._column + k]
        self._column += k
        return loc + scale * draw


def noise_slots(sat, jd_utc):
    """Index of each epoch's noise slot (whole ``NOISE_SLOT_S`` since the TLE epoch)."""
    seconds = as_utc_jd(jd_utc).seconds_since(sat.epoch)
    return np.floor(seconds / NOISE_SLOT_S).astype(np.int64)


# --- the state -----------------------------------------------------------------------------


@dataclass(frozen=True)
class VizState:
    """The scene at one epoch or a batch of epochs (batch axes first). Units in the names.

    Inertial frame = J2000 (the thesis' ECI). ``A_body_from_eci_est`` and everything derived
    from the estimate are NaN where there is no estimate (all sun sensors dark in eclipse).
    ``jd_utc`` is the float JD of the GUI's clock (display); the chain ran on two-part dates.
    """

    jd_utc: np.ndarray
    minutes_since_epoch: np.ndarray
    A_ecef_from_j2000: np.ndarray  # (..., 3, 3)
    r_j2000_km: np.ndarray
    v_j2000_km_s: np.ndarray
    r_ecef_km: np.ndarray
    sun_j2000_unit: np.ndarray  # Earth to Sun
    sun_distance_km: np.ndarray
    sun_from_sat_j2000_unit: np.ndarray  # satellite to Sun (eq. 12)
    shadow_model: str
    in_eclipse: np.ndarray  # bool
    shadow: np.ndarray  # "sunlit", "penumbra" or "umbra"
    illumination: np.ndarray  # 0 (umbra) to 1 (sunlit)
    b_ecef_nT: np.ndarray
    b_j2000_nT: np.ndarray
    A_body_from_eci: np.ndarray  # true attitude
    q_true_xyzw: np.ndarray
    sun_body_unit: np.ndarray  # true Sun direction in the body frame
    sun_readings: np.ndarray  # (..., 6) faces +X -X +Y -Y +Z -Z, units of I_max
    mag_body_nT: np.ndarray  # measured field in the body frame (noise, quantisation)
    sigma_sun_deg: np.ndarray  # Wahba weights' sigmas (from the noise settings)
    sigma_mag_deg: np.ndarray
    has_estimate: np.ndarray  # bool: a Sun vector was measured
    sun_body_measured_unit: np.ndarray  # eqs. 13-17 (NaN when dark)
    A_body_from_eci_est: np.ndarray
    q_est_xyzw: np.ndarray
    error_deg: np.ndarray  # angle of A_est A_true^T
    sigma_deg: np.ndarray  # (..., 3) 1-sigma rotation error about body x, y, z (eq. 23)
    axis_sigma_deg: np.ndarray  # (..., 3) 1-sigma pointing error of body x, y, z
    total_sigma_deg: np.ndarray  # sqrt(trace P): 1-sigma of the error angle
    trusted: np.ndarray
    trust_reason: np.ndarray
    # Earth albedo (zero when it is off): what the sunlit ground adds to the readings above.
    albedo_readings: np.ndarray  # (..., 6) each face's share of sun_readings, units of I_max
    albedo_vector_j2000: np.ndarray  # (..., 3) what albedo adds to d (eqs. 13-17), I_max
    albedo_vector_body: np.ndarray  # (..., 3) the same in the true body frame
    albedo_tilt_deg: np.ndarray  # angle between the true Sun and d; NaN without direct Sun

    @property
    def sat_position(self):
        """Satellite position in scene units (Earth radii), J2000."""
        return self.r_j2000_km / SCENE_UNIT_KM

    @property
    def body_axes_eci(self):
        """True body x, y, z axes in J2000: the rows of ``A_body_from_eci``, shape (..., 3, 3)."""
        return self.A_body_from_eci

    @property
    def b_total_nT(self):
        """Field strength at the satellite, nT."""
        return np.linalg.norm(self.b_j2000_nT, axis=-1)


def sat_rgb(shadow):
    """Colour of the satellite box for a shadow state (scalar)."""
    return SAT_RGB[str(shadow)]


def true_attitude(settings, jd_utc, r_j2000_km, v_j2000_km_s, *, epoch_jd):
    """``A_body_from_eci`` of the chosen attitude mode, shape (..., 3, 3).

    - inertial: 3-2-1 Euler angles from J2000 (``attitude.A_from_euler_deg``);
    - nadir: the local orbital frame of ``attitude.A_nadir_from_state`` (body +z to the Earth's
      centre, +y against the orbit normal, +x along-track);
    - spin: the Euler attitude turning about body z at the set rate since the TLE epoch
      (``attitude.A_spinning``).
    """
    jd = as_utc_jd(jd_utc)
    if settings.attitude_mode == "nadir":
        return attitude.A_nadir_from_state(r_j2000_km, v_j2000_km_s)
    euler = attitude.A_from_euler_deg(
        roll_deg=settings.roll_deg, pitch_deg=settings.pitch_deg, yaw_deg=settings.yaw_deg
    )
    if settings.attitude_mode == "spin":
        return attitude.A_spinning(
            euler,
            axis=2,
            rate_deg_s=settings.spin_rate_deg_s,
            elapsed_s=jd.seconds_since(epoch_jd),
        )
    return np.broadcast_to(euler, jd.shape + (3, 3)).copy()


def _inertial_state(sat, jd):
    """Position and velocity in J2000, and the J2000 -> ECEF rotation, at epochs ``jd``.

    ``Propagator.state(frame="j2000")`` would do the first part; the TEME -> J2000 matrix is taken
    here once instead (``frames.A_j2000_from_teme``: exact for a frame, interpolated by the core
    for the orbit window), because the Earth's rotation in the scene needs it too. SGP4's result
    comes back from the memo when ``run_chain`` asks for the same epochs.
    """
    teme = sat.propagator.teme(jd)
    A_j2000_from_teme = frames.A_j2000_from_teme(jd)
    r_j2000_km = frames.apply(A_j2000_from_teme, teme.r_km)
    v_j2000_km_s = frames.apply(A_j2000_from_teme, teme.v_km_s)
    A_ecef_from_j2000 = frames.A_ecef_from_teme(jd) @ np.swapaxes(A_j2000_from_teme, -1, -2)
    return r_j2000_km, v_j2000_km_s, A_ecef_from_j2000


@functools.lru_cache(maxsize=8)
def world_of(albedo):
    """The simulated world of the viewer: the core's default World with ``albedo``.

    The sensor noise and the shadow model are set on top by ``determine.run_chain``'s shortcuts,
    as for ``adcs determine``. Cached: a World is immutable, and the same for every frame.
    """
    return world.World(albedo=float(albedo))


def albedo_tilt_deg(sun_unit, albedo_vector, illumination):
    """The angle between the true Sun ``s`` and ``d = illumination s + a`` (eqs. 13-17), deg.

    :func:`adcs_cli.core.albedo.sun_tilt_deg` of ``s`` and ``a / illumination`` (the same
    direction as d); NaN where no direct sunlight reaches the satellite (``illumination = 0``).
    """
    illumination = np.asarray(illumination, dtype=float)
    tilt = np.full(illumination.shape, np.nan)
    lit = illumination > 0.0
    if np.any(lit):
        a = np.asarray(albedo_vector)[lit] / illumination[lit][:, None]
        tilt[lit] = albedo_model.sun_tilt_deg(np.asarray(sun_unit)[lit], a)
    return tilt


def _uncertainty_deg(chain):
    """Cone half-angle of each estimated body axis, and the error angle's 1-sigma (deg)."""
    n = chain.jd_utc.shape[0]
    axis, total = np.full((n, 3), np.nan), np.full(n, np.nan)
    if chain.solution is not None:
        P = chain.solution.covariance_rad2
        axis[chain.lit] = np.rad2deg(attitude.axis_pointing_sigma_rad(P))
        total[chain.lit] = np.rad2deg(attitude.total_angle_sigma_rad(P))
    return axis, total


def compute(sat, settings, jd_utc):
    """The whole chain at the UTC dates ``jd_utc`` (shape (N,), UtcJD or float JD): a VizState.

    Blocks 1-9 are ``adcs_cli.core.determine.run_chain`` (the same numbers as ``adcs
    determine``); this adds what only the scene needs: the true attitude mode (from the
    velocity), the J2000 -> ECEF rotation, the Earth-to-Sun vector, the shadow's name and the
    axis uncertainties, all from the core.
    """
    jd = as_utc_jd(jd_utc).atleast_1d()
    r, v, A_ecef_from_j2000 = _inertial_state(sat, jd)
    A_true = true_attitude(settings, jd, r, v, epoch_jd=sat.epoch)
    noise = determine.Noise(sun_fraction=settings.sun_noise, mag_nT=settings.mag_noise_nT)
    with warnings.catch_warnings():
        # Parallel-vector warnings would repeat every frame; the case comes back flagged in
        # trust_reason (and the stale-TLE warning is given once, by `adcs viz`).
        warnings.simplefilter("ignore", UserWarning)
        chain = determine.run_chain(
            sat.propagator,
            jd,
            A_true_body_from_eci=A_true,
            rng=SlotNoise(settings.seed, noise_slots(sat, jd)),
            world=world_of(settings.albedo),
            noise=noise,
            eclipse_model=settings.shadow_model,
        )
    axis_sigma, total_sigma = _uncertainty_deg(chain)
    # The Earth-to-Sun vector: the chain's satellite-to-Sun vector plus the satellite's position.
    sun_earth_km = chain.sun_j2000_unit * chain.sun_distance_km[:, None] + chain.r_j2000_km
    sun_distance_km = np.linalg.norm(sun_earth_km, axis=-1)
    albedo_j2000 = chain.albedo_vector_j2000
    return VizState(
        jd_utc=jd.jd,
        minutes_since_epoch=jd.seconds_since(sat.epoch) / 60.0,
        A_ecef_from_j2000=A_ecef_from_j2000,
        r_j2000_km=chain.r_j2000_km,
        v_j2000_km_s=v,
        r_ecef_km=chain.r_ecef_km,
        sun_j2000_unit=sun_earth_km / sun_distance_km[:, None],
        sun_distance_km=sun_distance_km,
        sun_from_sat_j2000_unit=chain.sun_j2000_unit,
        shadow_model=settings.shadow_model,
        in_eclipse=chain.in_eclipse,
        shadow=eclipse.shadow_name(chain.illumination),
        illumination=chain.illumination,
        b_ecef_nT=chain.b_ecef_nT,
        b_j2000_nT=chain.b_j2000_nT,
        A_body_from_eci=chain.A_true_body_from_eci,
        q_true_xyzw=chain.q_true_xyzw,
        sun_body_unit=frames.apply(chain.A_true_body_from_eci, chain.sun_j2000_unit),
        sun_readings=chain.sun_readings,
        mag_body_nT=chain.mag_body_nT,
        sigma_sun_deg=np.broadcast_to(np.rad2deg(chain.sigma_sun_rad), jd.shape).copy(),
        sigma_mag_deg=np.rad2deg(chain.sigma_mag_rad),
        has_estimate=chain.lit,
        sun_body_measured_unit=chain.sun_body_unit,
        A_body_from_eci_est=chain.A_est_body_from_eci,
        q_est_xyzw=chain.q_est_xyzw,
        error_deg=chain.error_deg,
        sigma_deg=chain.sigma_deg,
        axis_sigma_deg=axis_sigma,
        total_sigma_deg=total_sigma,
        trusted=chain.trusted,
        trust_reason=np.asarray(chain.trust_reason).astype(str),
        albedo_readings=chain.albedo_readings,
        albedo_vector_j2000=albedo_j2000,
        albedo_vector_body=frames.apply(chain.A_true_body_from_eci, albedo_j2000),
        albedo_tilt_deg=albedo_tilt_deg(chain.sun_j2000_unit, albedo_j2000, chain.illumination),
    )


def state_at(sat, settings, jd_utc):
    """:func:`compute` at one epoch: every field without the batch axis."""
    batch = compute(sat, settings, as_utc_jd(jd_utc).reshape(1))
    values = {}
    for f in fields(VizState):
        value = getattr(batch, f.name)
        values[f.name] = value[0] if isinstance(value, np.ndarray) else value
    return VizState(**values)


# --- one orbit around a time: the plot, the track and the eclipse spans -------------------

ORBIT_SAMPLES = 241


def orbit_window(sat, settings, jd_center, *, samples=ORBIT_SAMPLES):
    """The state over one orbital period centred on ``jd_center`` (the track and the plot)."""
    half_s = 0.5 * sat.period_min * 60.0
    jd = as_utc_jd(jd_center).plus_seconds(np.linspace(-half_s, half_s, samples))
    return compute(sat, settings, jd)


def first_eclipse_jd(sat, jd_start, *, model="cylindrical", within_days=1.0):
    """Middle of the first whole eclipse that ends within ``within_days`` of ``jd_start``.

    A float JD, or None if there is none: some orbits stay in sunlight for weeks (a
    Sun-synchronous orbit near the terminator, see :func:`sun_beta_deg`).
    """
    start = as_utc_jd(jd_start)
    found = eclipse.first_whole_eclipse(
        sat.propagator,
        jd_start=start,
        jd_stop=start.plus_seconds(within_days * SECONDS_PER_DAY),
        model=model,
    )
    if found is None:
        return None
    return float(found.start_jd_utc.plus_seconds(0.5 * found.duration_s).jd)


def sun_beta_deg(s):
    """The Sun's angle above the orbit plane (beta, deg) and the largest beta with eclipses.

    For a circular orbit of radius r the Earth's shadow reaches the orbit only while
    |beta| < asin(R_E / r), the Earth's angular radius seen from the satellite (e.g. Vallado
    2013, sec. 5.3). ``s`` is a scalar :class:`VizState`; both angles come from
    ``eclipse.penumbra_crossing``'s geometry (the same orbit normal and Sun).
    """
    normal = np.cross(s.r_j2000_km, s.v_j2000_km_s)
    sin_beta = np.dot(normal, s.sun_j2000_unit) / np.linalg.norm(normal)
    limit = np.arcsin(eclipse.EARTH_RADIUS_KM / np.linalg.norm(s.r_j2000_km))
    return float(np.degrees(np.arcsin(abs(sin_beta)))), float(np.degrees(limit))


def day_side_jd(sat, jd_start):
    """The orbit's noon after ``jd_start`` (``eclipse.orbit_noon_jd``), or ``jd_start``: a float JD.

    There the satellite is sunlit and between the Sun and the Earth, so a camera on the Sun's
    side sees it in front of the lit globe.
    """
    start = as_utc_jd(jd_start)
    noon = eclipse.orbit_noon_jd(sat.propagator, jd_start=start)
    return float((start if noon is None else noon).jd)


# --- the ground that Earth albedo comes from ------------------------------------------------

CAP_AZIMUTHS = 72  # 5 deg apart: the drawn edge within 0.1 % of a cap radius of the true one
CAP_RINGS = 8  # segments along each strand across the sunlit part (it is curved, not flat)


def sunlit_cap(s):
    """The visible cap and its sunlit part at a scalar state ``s``: unit vectors in J2000.

    :func:`adcs_cli.core.albedo.sunlit_cap` at the satellite's position with the Earth-to-Sun
    direction: the ground over which the world's albedo integral runs (parallel sunlight, as
    ``core.world.earth_albedo`` takes it). The cap depends on the geometry only, not on the
    albedo's value.
    """
    return albedo_model.sunlit_cap(
        s.r_j2000_km, s.sun_j2000_unit, azimuths=CAP_AZIMUTHS, rings=CAP_RINGS
    )


# --- static geometry in scene units ---------------------------------------------------------


def dipole_field_lines(jd_utc, *, l_shells=(1.5, 2.0, 3.0), n_longitudes=6, samples=64):
    """A few field lines of the IGRF's centred dipole, ECEF, in Earth radii: list of (M, 3).

    A dipole line is r = L cos^2(lambda_m) in the magnetic latitude lambda_m (e.g. Kivelson &
    Russell, "Introduction to Space Physics", 1995, sec. 6.2), drawn above the surface only
    (|lambda_m| < arccos(1/sqrt(L))), then turned from the magnetic frame (z along the dipole
    axis, through the geomagnetic north pole of ``igrf.dipole``) into ECEF.
    """
    pole = igrf.dipole(igrf.decimal_year_from_jd(jd_utc))
    colat = np.deg2rad(90.0 - float(pole.north_pole_lat_deg))
    lon = np.deg2rad(float(pole.north_pole_lon_deg))
    # Rows: the magnetic frame's axes in ECEF (z = dipole axis), so v_ecef = M^T v_mag.
    A_mag_from_ecef = frames.rot2(colat) @ frames.rot3(lon)
    lines = []
    for shell in l_shells:
        limit = np.arccos(1.0 / np.sqrt(shell))
        lat = np.linspace(-limit, limit, samples)
        radius = shell * np.cos(lat) ** 2
        for mag_lon in np.linspace(0.0, 2.0 * np.pi, n_longitudes, endpoint=False):
            points_mag = np.stack(
                [
                    radius * np.cos(lat) * np.cos(mag_lon),
                    radius * np.cos(lat) * np.sin(mag_lon),
                    radius * np.sin(lat),
                ],
                axis=-1,
            )
            lines.append(points_mag @ A_mag_from_ecef)
    return lines


# --- the filter through eclipse (issue 12): its own run over the orbit window -----------------
#
# The MEKF needs a gyro at its own rate and one independent noise draw per vector epoch; the
# scene's slot noise repeats each draw for NOISE_SLOT_S, which a filter would average as if the
# draws were independent. So the filter layer is a run of ``adcs_cli.core.filtering`` of its
# own (the same truth, orbit, noise sizes, shadow and seed as the scene), computed once per
# orbit window, not per frame: ``adcs filter --gyro-hz 1`` over the same span gives the same
# numbers. It starts FILTER_WARMUP_ORBITS before the window (from a time on a grid of
# FILTER_GRID_ORBITS since the TLE epoch, and it ends on that grid after the window, so a window
# gives the same run wherever it was asked for within a grid step), so that its estimate has
# settled when the window begins.

FILTER_GYRO_HZ = 1.0
FILTER_VECTOR_HZ = 1.0
FILTER_WARMUP_ORBITS = 0.5
FILTER_GRID_ORBITS = 0.25


def filter_truth(settings):
    """The scene's true attitude as a :class:`filtering.Truth` (the same motion, tested).

    inertial: fixed at the Euler attitude; nadir: nadir; spin about body z: the world's tumble
    at (0, 0, rate) from the Euler attitude at the TLE epoch (``attitude.A_spinning``'s motion).
    """
    from adcs_cli.core import filtering

    euler = attitude.A_from_euler_deg(
        roll_deg=settings.roll_deg, pitch_deg=settings.pitch_deg, yaw_deg=settings.yaw_deg
    )
    q0 = tuple(attitude.q_from_A(euler).tolist())
    if settings.attitude_mode == "nadir":
        return filtering.Truth(mode="nadir")
    if settings.attitude_mode == "spin" and settings.spin_rate_deg_s != 0.0:
        rate = (0.0, 0.0, float(settings.spin_rate_deg_s))
        return filtering.Truth(mode="tumble", rate_body_deg_s=rate, q0_xyzw=q0)
    return filtering.Truth(mode="fixed", q0_xyzw=q0)


def filter_config(settings):
    """The filter run's :class:`filtering.Config` for the scene's settings."""
    from adcs_cli.core import filtering

    noise = determine.Noise(sun_fraction=settings.sun_noise, mag_nT=settings.mag_noise_nT)
    world, onboard = determine.sides(noise=noise, eclipse_model=settings.shadow_model)
    return filtering.Config(
        gyro_hz=FILTER_GYRO_HZ,
        vector_hz=FILTER_VECTOR_HZ,
        truth=filter_truth(settings),
        world=world,
        onboard=onboard,
        seed=int(settings.seed),
    )


def filter_span(sat, config, jd_center):
    """The run's span: from a grid time at least FILTER_WARMUP_ORBITS before the window's start
    (a window is one period centred on ``jd_center``) to the first grid time after its end."""
    from adcs_cli.core import filtering

    period_s = sat.period_min * 60.0
    grid_s = FILTER_GRID_ORBITS * period_s
    window_start_s = float(as_utc_jd(jd_center).seconds_since(sat.epoch)) - 0.5 * period_s
    start_s = np.floor((window_start_s - FILTER_WARMUP_ORBITS * period_s) / grid_s) * grid_s
    # The window's last sample, and one vector step more for the nearest epoch of it.
    end_s = np.ceil((window_start_s + period_s) / grid_s) * grid_s + 1.0 / config.vector_hz
    return filtering.span(sat.epoch.plus_seconds(start_s), end_s - start_s, config)


@dataclass(frozen=True)
class FilterTrack:
    """The filter run at its vector epochs (M,), from the run's start to the window's end."""

    minutes_since_epoch: np.ndarray  # (M,) from the TLE epoch
    q_true_xyzw: np.ndarray  # (M, 4)
    q_est_xyzw: np.ndarray  # (M, 4) NaN before the filter starts
    axis_sigma_deg: np.ndarray  # (M, 3) 1-sigma pointing error of each estimated body axis
    total_sigma_deg: np.ndarray  # (M,) sqrt(trace P): the error angle's 1-sigma
    error_deg: np.ndarray  # (M,)
    usable: np.ndarray  # (M,) bool: started and healthy
    in_eclipse: np.ndarray  # (M,) bool

    def nearest(self, minutes):
        """Index of the vector epoch nearest to ``minutes`` (array or scalar) from the epoch."""
        m = self.minutes_since_epoch
        i = np.clip(np.searchsorted(m, minutes), 1, m.size - 1)
        return np.where(np.abs(m[i - 1] - minutes) <= np.abs(m[i] - minutes), i - 1, i)


def filter_key(sat, settings, jd_center):
    """What a filter track depends on: equal keys, equal tracks (the viewer keeps the last)."""
    config = filter_config(settings)
    run_span = filter_span(sat, config, jd_center)
    start = run_span.start
    lines = (sat.element_set.line1, sat.element_set.line2)
    return (lines, repr(config), float(start.day), float(start.fraction), run_span.gyro_samples)


def filter_track(sat, settings, jd_center):
    """Run the filter for the orbit window centred on ``jd_center``: a :class:`FilterTrack`."""
    from adcs_cli.core import filtering

    config = filter_config(settings)
    run_span = filter_span(sat, config, jd_center)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the stale TLE: `adcs viz` warned once
        e = filtering.concatenate(filtering.run(sat.propagator, run_span, config))
    started = e.active
    P = e.P_att_rad2
    axis, total = np.full((e.t_s.size, 3), np.nan), np.full(e.t_s.size, np.nan)
    axis[started] = np.rad2deg(attitude.axis_pointing_sigma_rad(P[started]))
    total[started] = np.rad2deg(attitude.total_angle_sigma_rad(P[started]))
    return FilterTrack(
        minutes_since_epoch=e.jd_utc.seconds_since(sat.epoch) / 60.0,
        q_true_xyzw=e.q_true_xyzw,
        q_est_xyzw=e.q_est_xyzw,
        axis_sigma_deg=axis,
        total_sigma_deg=total,
        error_deg=e.error_deg,
        usable=e.usable,
        in_eclipse=e.in_eclipse,
    )


@dataclass(frozen=True)
class FilterAt:
    """The filter as the scene draws it at one frame (scalar values)."""

    shown: bool  # the filter has an estimate here (started and healthy)
    q_est_xyzw: np.ndarray  # (4,)
    axis_sigma_deg: np.ndarray  # (3,)
    total_sigma_deg: float
    error_deg: float


def filter_at(track, s):
    """The filter at the scalar state ``s``: its nearest epoch's error, on the frame's truth.

    A frame falls between the run's 1 s epochs; the estimate drawn is the truth at the frame
    turned by the nearest epoch's error (``q_est = dq* (x) q_true``, ``dq = q_true (x) q_est*``
    there), so the filter's axes turn with the body between its epochs instead of lagging by up
    to half a second (5 deg at the viewer's fastest spin).
    """
    from adcs_cli.core.kinematics import quaternion_conjugate, quaternion_product

    i = int(track.nearest(float(s.minutes_since_epoch)))
    if not (track.usable[i] and abs(track.minutes_since_epoch[i] - s.minutes_since_epoch) < 0.1):
        return FilterAt(False, np.full(4, np.nan), np.full(3, np.nan), np.nan, np.nan)
    error_q = quaternion_product(track.q_true_xyzw[i], quaternion_conjugate(track.q_est_xyzw[i]))
    q_est = quaternion_product(quaternion_conjugate(error_q), s.q_true_xyzw)
    q_est = q_est * (1.0 if q_est[3] >= 0.0 else -1.0) / np.linalg.norm(q_est)
    return FilterAt(
        True,
        q_est,
        track.axis_sigma_deg[i],
        float(track.total_sigma_deg[i]),
        float(track.error_deg[i]),
    )


def filter_on_window(track, window):
    """The filter's error and 3-sigma (3 sqrt(tr P), deg) at the window's samples; NaN where it
    has no estimate (the plot's gaps)."""
    i = track.nearest(window.minutes_since_epoch)
    near = np.abs(track.minutes_since_epoch[i] - window.minutes_since_epoch) < 0.1
    ok = near & track.usable[i]
    return (
        np.where(ok, track.error_deg[i], np.nan),
        np.where(ok, 3.0 * track.total_sigma_deg[i], np.nan),
    )
