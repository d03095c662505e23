"""The attitude through eclipse over a span: the world, the gyro, the SVD and the MEKF, in chunks.

One run of ``adcs filter`` (issue 12), built on the two sides of :mod:`.determine`:

1. **Truth** at the gyro rate (:class:`Truth`): inertially fixed, a constant tumble, nadir
   pointing (the world's :class:`.world.TruthAttitude`), or a torque-free rigid body
   (:func:`.kinematics.torque_free`); the body rate of each gyro interval is the one that joins
   consecutive true attitudes (:mod:`.kinematics`).
2. **Gyro** samples of those rates (:func:`.gyro.simulate_gyro`: Farrenkopf's model, the ADC).
3. **Vectors** at their own rate, on every ``vector_step``-th gyro sample: the world's sun sensors
   and magnetometer at the true attitude, then the satellite's side, which sees only the
   measurements: its reference vectors, its eclipse decision, the sigmas and the SVD solution
   (:func:`.determine.compose`, the chain of ``adcs determine``).
4. **The MEKF** (:mod:`.mekf`), started from the first trusted SVD solution, propagated with the
   gyro, updated with the Sun (when the satellite decides it is lit) and the field (always).

Each chunk of :data:`CHUNK_STEPS` gyro samples is computed and handed on (:func:`run` yields a
:class:`Epochs` per chunk), so the memory is bounded by the chunk, not by the span; the summary
(:class:`Totals`) is gathered as the chunks pass. The random numbers come from three generators
of the seed (gyro noise, turn-on bias, sensor noise), each drawn in time order, one block per
epoch, so the series is the same for any chunking. Rounding is not quite: the world's frame
rotation is interpolated on an hourly grid for long batches and evaluated exactly for short
ones (``frames.interpolated``, both within 1e-5 arcsec of each other), so a chunk that ends with
a few vector epochs gets its last bits from the other branch (tested: 1e-9 deg).

Time inside is seconds from the span's start, ``t_k = k / gyro_hz`` (gyro sample k = 1..N covers
``t_{k-1}`` to ``t_k``); vector epoch j is gyro sample ``j * vector_step`` (j = 0 is the start).
"""

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from adcs_cli.core import determine, kinematics, mekf, vectors
from adcs_cli.core import gyro as gyro_model
from adcs_cli.core import onboard as onboard_side
from adcs_cli.core import world as world_side
from adcs_cli.core.attitude import A_from_q, q_from_A
from adcs_cli.core.errors import AdcsInputError
from adcs_cli.core.julian import as_utc_jd

DEFAULT_GYRO_HZ = 10.0
DEFAULT_VECTOR_HZ = 1.0
DEFAULT_SPAN_S = 6 * 3600.0
# Bounded input: a week at 10 Hz is the longest run (6,048,000 propagations, about 2 minutes);
# a faster gyro gets a proportionally shorter span. 1 kHz is above any CubeSat gyro's output
# rate (the ADIS16405 samples at up to 819.2 Hz: data sheet, "internal sample rate").
MAX_GYRO_SAMPLES = 7 * 86400 * 10
MAX_GYRO_HZ = 1000.0
CHUNK_STEPS = mekf.CHUNK_STEPS
TRUTH_PROFILES = ("fixed", "tumble", "nadir", "rigid")
# The default tumble (and the rigid body's initial rate): the world's 1 deg/s about its axis
# along no body axis (world.DEFAULT_TUMBLE_AXIS), what a CubeSat keeps after detumbling.
DEFAULT_RATE_DEG_S = tuple(
    world_side.DEFAULT_TUMBLE_DEG_S * np.asarray(world_side.DEFAULT_TUMBLE_AXIS)
)
MAX_RATE_DEG_S = world_side.MAX_TUMBLE_DEG_S
# The rigid body's principal moments of inertia: a uniform 3U CubeSat, 4 kg in a box of
# 10 x 10 x 34 cm (CubeSat Design Specification rev. 14, Cal Poly 2022: 3U is 100 x 100 x
# 340.5 mm and at most 4.0 kg). A box's moments are m (b^2 + c^2) / 12 about each axis.
DEFAULT_INERTIA_KG_M2 = (
    4.0 * (0.1**2 + 0.34**2) / 12.0,
    4.0 * (0.1**2 + 0.34**2) / 12.0,
    4.0 * (0.1**2 + 0.1**2) / 12.0,
)
# The NEES of a 3-D error inside its 3-sigma ellipsoid: the chi-square(3) quantile of 0.9973
# (the probability of |x| < 3 sigma in one dimension), scipy.stats.chi2.ppf(0.9973, 3).
CHI2_3_INSIDE_3SIGMA = 14.156


class FilterRunError(AdcsInputError):
    """A span, a rate or a truth profile that this run cannot take.

    ``setting`` names what is wrong (``gyro_hz``, ``vector_hz``, ``span``, ``rate``,
    ``inertia``, ``truth``, ``range``, ``seed``), so that a caller can name its own option.
    """

    def __init__(self, message, *, setting=None):
        self.setting = setting
        super().__init__(message)


# --- settings -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Truth:
    """How the true attitude moves: ``fixed``, ``tumble``, ``nadir`` or ``rigid``.

    - ``fixed``: ``q0_xyzw`` (default: the world's 3-2-1 Euler angles) at every epoch.
    - ``tumble``: the constant body rate ``rate_body_deg_s`` from ``q0_xyzw`` at the TLE epoch
      (the world's tumble: :class:`.world.TruthAttitude`).
    - ``nadir``: the local-orbital frame of the true orbit (``attitude.A_nadir_from_state``).
    - ``rigid``: a torque-free rigid body with the principal moments ``inertia_kg_m2`` (body
      axes), starting at the span's start from ``q0_xyzw`` at the rate ``rate_body_deg_s``
      (Euler's equations, :func:`.kinematics.torque_free`).
    """

    mode: str = "nadir"
    rate_body_deg_s: tuple = DEFAULT_RATE_DEG_S
    inertia_kg_m2: tuple = DEFAULT_INERTIA_KG_M2
    q0_xyzw: tuple | None = None

    def __post_init__(self):
        if self.mode not in TRUTH_PROFILES:
            raise FilterRunError(
                f"unknown truth profile {self.mode!r}; expected one of {', '.join(TRUTH_PROFILES)}",
                setting="truth",
            )
        rate = np.asarray(self.rate_body_deg_s, dtype=float)
        if rate.shape != (3,) or not np.all(np.isfinite(rate)):
            raise FilterRunError(
                "the body rate must be three finite numbers in deg/s", setting="rate"
            )
        speed_deg_s = float(vectors.norm(rate))  # scaled: a rate of 1e154 deg/s does not overflow
        if speed_deg_s > MAX_RATE_DEG_S:
            raise FilterRunError(
                f"the body rate {speed_deg_s:g} deg/s is above {MAX_RATE_DEG_S:g} deg/s",
                setting="rate",
            )
        if self.mode == "tumble" and not np.any(rate):
            raise FilterRunError(
                "a tumble at a zero rate is the fixed profile: use fixed", setting="rate"
            )
        moments = np.asarray(self.inertia_kg_m2, dtype=float)
        if moments.shape != (3,) or not np.all(np.isfinite(moments)) or np.any(moments <= 0.0):
            raise FilterRunError(
                "the principal moments of inertia must be three numbers > 0", setting="inertia"
            )
        if np.any(2.0 * moments > moments.sum() * (1.0 + 1e-12)):  # I_i <= I_j + I_k
            raise FilterRunError(
                "the principal moments of inertia break the triangle inequality (I1 > I2 + I3)",
                setting="inertia",
            )

    @property
    def world_truth(self):
        """The world's :class:`.world.TruthAttitude` of this profile (``rigid``: None)."""
        if self.mode == "rigid":
            return None
        rate = np.asarray(self.rate_body_deg_s, dtype=float)
        if self.mode != "tumble":
            return world_side.TruthAttitude(mode=self.mode, q0_xyzw=self.q0_xyzw)
        return world_side.TruthAttitude(
            mode="tumble",
            q0_xyzw=self.q0_xyzw,
            rate_deg_s=float(np.linalg.norm(rate)),
            axis_body=tuple(rate.tolist()),
        )

    @property
    def q0(self):
        """The initial (or fixed) attitude, unit, q4 >= 0."""
        return world_side.TruthAttitude(q0_xyzw=self.q0_xyzw).q0

    @property
    def peak_rate_deg_s(self):
        """An upper bound of any body-axis rate component (deg/s), for the gyro's range.

        Tumble: the largest component. Nadir: the orbit rate, below 0.07 deg/s in LEO (0.1
        deg/s is used). Rigid: ``sqrt(2 T / I_min)``, the largest |omega| at the body's
        energy T (the rate's magnitude changes in a tumble, its energy does not).
        """
        rate = np.abs(np.asarray(self.rate_body_deg_s, dtype=float))
        if self.mode == "tumble":
            return float(rate.max())
        if self.mode == "nadir":
            return 0.1
        if self.mode == "rigid":
            J = np.asarray(self.inertia_kg_m2, dtype=float)
            return float(np.sqrt(np.sum(J * rate * rate) / J.min()))
        return 0.0


@dataclass(frozen=True)
class Config:
    """Everything one run takes: the rates, the gyro, the truth, the two sides, the seed."""

    gyro_hz: float = DEFAULT_GYRO_HZ
    vector_hz: float = DEFAULT_VECTOR_HZ
    gyro: gyro_model.GyroSpec = field(default_factory=gyro_model.GyroSpec)
    truth: Truth = field(default_factory=Truth)
    world: world_side.World = field(default_factory=world_side.World)
    onboard: onboard_side.Onboard = field(default_factory=onboard_side.Onboard)
    seed: int = 0

    def __post_init__(self):
        for name in ("gyro_hz", "vector_hz"):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and value > 0.0):
                raise FilterRunError(
                    f"{value:g} Hz is not a rate: it must be a positive number of Hz", setting=name
                )
        if self.gyro_hz > MAX_GYRO_HZ:
            raise FilterRunError(
                f"the gyro rate {self.gyro_hz:g} Hz is above {MAX_GYRO_HZ:g} Hz (bounded input)",
                setting="gyro_hz",
            )
        if self.vector_hz > self.gyro_hz:
            raise FilterRunError(
                f"the vector rate {self.vector_hz:g} Hz is above the gyro rate {self.gyro_hz:g} "
                "Hz: each vector epoch must fall on a gyro sample",
                setting="vector_hz",
            )
        ratio = self.gyro_hz / self.vector_hz
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise FilterRunError(
                f"the vector rate {self.vector_hz:g} Hz does not divide the gyro rate "
                f"{self.gyro_hz:g} Hz (their ratio is {ratio:.6g}): each vector epoch must fall on "
                "a gyro sample",
                setting="vector_hz",
            )
        if not (isinstance(self.seed, int | np.integer) and self.seed >= 0):
            raise FilterRunError(
                f"the seed must be an integer >= 0, got {self.seed!r}", setting="seed"
            )
        peak = self.truth.peak_rate_deg_s
        range_deg_s = float(np.rad2deg(self.gyro.range_rad_s))
        if peak >= range_deg_s:
            raise FilterRunError(
                f"the {self.truth.mode} turns at up to {peak:.1f} deg/s about a body axis, beyond "
                f"the gyro's range of +-{range_deg_s:.1f} deg/s",
                setting="range",
            )

    @property
    def vector_step(self):
        """Gyro samples per vector epoch."""
        return int(round(self.gyro_hz / self.vector_hz))

    @property
    def gyro_dt_s(self):
        return 1.0 / float(self.gyro_hz)

    @property
    def settings(self):
        """What the filter assumes: the gyro's own noise (ADC rounding included), its bias sigma."""
        return mekf.MekfSettings.from_gyro(self.gyro, self.gyro_dt_s)

    @property
    def world_with_truth(self):
        """The world of the run with this truth (rigid: the world's default, never asked)."""
        truth = self.truth.world_truth
        return self.world if truth is None else dataclasses.replace(self.world, truth=truth)


@dataclass(frozen=True)
class Span:
    """The run's epochs: ``gyro_samples`` after the start, a vector epoch every ``vector_step``."""

    start: object  # UtcJD (), the first epoch (vector epoch 0)
    gyro_hz: float
    gyro_samples: int
    vector_step: int

    @property
    def vector_epochs(self):
        return self.gyro_samples // self.vector_step + 1

    @property
    def duration_s(self):
        return self.gyro_samples / self.gyro_hz


def span(start_utc, duration_s, config):
    """The :class:`Span` of ``duration_s`` from ``start_utc`` (a UtcJD) at the config's rates.

    Bounded: at most :data:`MAX_GYRO_SAMPLES` gyro samples (a week at 10 Hz), at least one
    vector interval.
    """
    duration_s = float(duration_s)
    if not (np.isfinite(duration_s) and duration_s > 0.0):
        raise FilterRunError(
            f"the span must be a positive number of seconds, got {duration_s:g}", setting="span"
        )
    with np.errstate(over="ignore"):
        samples = np.floor(duration_s * config.gyro_hz + 1e-9)
    if samples > MAX_GYRO_SAMPLES:
        raise FilterRunError(
            f"the run has {samples:,.0f} gyro samples ({duration_s / 86400:.3g} days at "
            f"{config.gyro_hz:g} Hz), more than {MAX_GYRO_SAMPLES:,} (7 days at 10 Hz): shorten "
            "the span or lower the gyro rate",
            setting="span",
        )
    if samples < config.vector_step:
        raise FilterRunError(
            f"the span of {duration_s:g} s is shorter than one vector interval "
            f"({config.vector_step / config.gyro_hz:g} s)",
            setting="span",
        )
    start = as_utc_jd(start_utc).reshape(())
    return Span(start, float(config.gyro_hz), int(samples), config.vector_step)


# --- results --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Epochs:
    """The run at the M vector epochs of one chunk (NaN where a value does not exist)."""

    t_s: np.ndarray  # (M,) seconds from the span's start
    jd_utc: object  # UtcJD (M,)
    q_true_xyzw: np.ndarray  # (M, 4)
    q_est_xyzw: np.ndarray  # (M, 4) the filter's; NaN before it starts
    P_att_rad2: np.ndarray  # (M, 3, 3) the filter's attitude covariance, body frame (eq. 23)
    sigma_deg: np.ndarray  # (M,) sqrt(trace P): the 1-sigma (rms) of the filter's error angle
    error_deg: np.ndarray  # (M,) the filter's error angle against the truth
    nees: np.ndarray  # (M,) dtheta^T P^-1 dtheta of the filter
    nis_sun: np.ndarray  # (M,) NIS of the Sun update; NaN where none
    nis_mag: np.ndarray  # (M,) NIS of the field update
    sun_rejected: np.ndarray  # (M,) bool, gated out as an outlier
    mag_rejected: np.ndarray  # (M,) bool
    active: np.ndarray  # (M,) bool, the filter has started
    started: np.ndarray  # (M,) bool, (re)started from the SVD at this epoch
    diverged: np.ndarray  # (M,) bool, declared diverged, waiting for a trusted SVD
    usable: np.ndarray  # (M,) bool, active and not diverged
    bias_est_rad_s: np.ndarray  # (M, 3)
    bias_sigma_rad_s: np.ndarray  # (M, 3)
    bias_true_rad_s: np.ndarray  # (M, 3) the gyro's true bias at the epoch
    sigma_sun_rad: np.ndarray  # (M,) the Sun vector's sigma the satellite assumes; NaN if dark
    sigma_mag_rad: np.ndarray  # (M,) the field direction's sigma
    in_eclipse: np.ndarray  # (M,) bool, truly in the shadow (the world)
    onboard_dark: np.ndarray  # (M,) bool, the satellite's decision: no Sun vector
    svd_q_xyzw: np.ndarray  # (M, 4) the SVD-only estimate from the same measurements
    svd_error_deg: np.ndarray  # (M,) NaN where the satellite decided it was dark
    svd_sigma_max_deg: np.ndarray  # (M,)
    svd_trusted: np.ndarray  # (M,) bool
    outliers_rejected: int  # cumulative at the end of the chunk
    reinitialisations: int  # cumulative


def _angle_deg(dtheta_rad):
    return np.rad2deg(np.sqrt(np.sum(dtheta_rad * dtheta_rad, axis=-1)))


def error_sigma_deg(P_rad2):
    """The 1-sigma of the error angle (deg): ``sqrt(trace P)``, the rms of ``|dtheta|``.

    ``E |dtheta|^2 = trace P`` (``attitude.total_angle_sigma_rad``); NaN where P is NaN (the
    filter not started). ``|dtheta| <= 3 sqrt(trace P)`` holds in 99.9 % of a consistent
    filter's epochs.
    """
    from adcs_cli.core.attitude import total_angle_sigma_rad

    return np.rad2deg(total_angle_sigma_rad(P_rad2))


# --- the run --------------------------------------------------------------------------------


class _Streams:
    """The run's three generators, spawned from the seed: independent, each drawn in order."""

    def __init__(self, seed):
        gyro_seq, bias_seq, sensor_seq = np.random.SeedSequence(int(seed)).spawn(3)
        self.gyro = np.random.default_rng(gyro_seq)
        self.bias = np.random.default_rng(bias_seq)
        self.sensors = np.random.default_rng(sensor_seq)


class _RigidBody:
    """The torque-free truth, integrated chunk after chunk from the last (q, omega)."""

    def __init__(self, truth):
        self.J = np.diag(np.asarray(truth.inertia_kg_m2, dtype=float))
        self.q = truth.q0
        self.w = np.deg2rad(np.asarray(truth.rate_body_deg_s, dtype=float))

    def motion(self, t_s):
        motion = kinematics.torque_free(self.q, self.w, self.J, t_s)
        self.q, self.w = motion.q_xyzw[-1], motion.omega_epochs_body_rad_s[-1]
        return motion.q_xyzw, motion.omega_body_rad_s


def _true_orbit(w, propagator, jd):
    """The world's true position and velocity (j2000) at ``jd``, without its field.

    ``orbit.orbit_and_field`` with the world's along-track error, as :func:`.world.environment`
    takes it; the field at degree 1 is computed and dropped (nadir pointing needs r and v at
    the gyro rate, where the full field would cost most of the run).
    """
    from adcs_cli.core.orbit import orbit_and_field

    along = None
    if w.along_track_km_per_day > 0.0:
        along = w.along_track_km_per_day * world_side.tle_age_days(propagator, jd)
    return orbit_and_field(propagator, jd, degree=1, along_track_km=along, warn_stale=False)


def _truth(config, w, propagator, rigid, jd, t_s):
    """The true attitudes at the epochs ``jd`` (N + 1,) and the body rate of each step (N, 3)."""
    if rigid is not None:
        return rigid.motion(t_s)
    env = _true_orbit(w, propagator, jd) if w.truth.mode == "nadir" else None
    q = q_from_A(world_side.true_attitude(w, propagator, jd, env))
    if w.truth.mode == "fixed":
        return q, np.zeros((t_s.size - 1, 3))
    if w.truth.mode == "tumble":
        return q, np.broadcast_to(w.truth.omega_body_rad_s, (t_s.size - 1, 3))
    return q, kinematics.step_rates(q, t_s)


def _chain(w, o, propagator, jd, A_true, rng):
    """The world's sensors at the true attitudes and the satellite's view of them: a Chain."""
    env = world_side.environment(w, propagator, jd, warn_stale=False)
    draws = world_side.standard_normals(w, rng, jd.shape[0])
    refs = determine.onboard_references(w, o, propagator, jd, env)
    albedo = world_side.earth_albedo(w, env, A_true)
    return determine.compose(env, A_true, draws, w, o, refs, albedo)


def _vectors(chain, t_s):
    """The filter's measurements of a chain: the satellite's vectors, sigmas and SVD solution."""
    lit = chain.lit
    P_svd = np.full(lit.shape + (3, 3), np.nan)
    if chain.solution is not None:
        P_svd[lit] = chain.solution.covariance_rad2
    return mekf.vector_measurements(
        t_s,
        sun_body=chain.sun_body_unit,
        sun_ref=chain.onboard_sun_j2000_unit,
        sigma_sun_rad=chain.sigma_sun_rad,
        sun_valid=lit,
        mag_body=chain.mag_body_nT,
        mag_ref=chain.onboard_b_j2000_nT,
        sigma_mag_rad=chain.sigma_mag_rad,
        svd_q_xyzw=chain.q_est_xyzw[None],
        svd_P_rad2=P_svd[None],
        svd_trusted=chain.trusted[None],
    )


def run(propagator, run_span, config, *, chunk_steps=CHUNK_STEPS):
    """The whole run over ``run_span`` (:func:`span`), chunk by chunk: yields :class:`Epochs`.

    ``chunk_steps`` gyro samples per chunk (at least 1) bound the memory; the results do not
    depend on it beyond the last bits (module docstring).
    """
    step = int(chunk_steps)
    if step < 1:
        raise FilterRunError("a chunk must hold at least one gyro sample")
    w, o = config.world_with_truth, config.onboard
    streams = _Streams(config.seed)
    settings = config.settings
    rigid = _RigidBody(config.truth) if config.truth.mode == "rigid" else None
    bias = gyro_model.draw_initial_bias(config.gyro, streams.bias, 1)  # (1, 3), the turn-on bias
    state = mekf.initial_state(1, 0.0, settings)
    n, every = run_span.gyro_samples, run_span.vector_step
    for k0 in range(0, n, step):
        k1 = min(k0 + step, n)
        k = np.arange(k0, k1 + 1)  # the chunk's epochs; k0 ends the previous chunk
        t_s = k / run_span.gyro_hz
        jd = run_span.start.plus_seconds(t_s)
        q_true, omega_true = _truth(config, w, propagator, rigid, jd, t_s)
        gyro_model.check_within_range(omega_true, config.gyro)
        samples = gyro_model.simulate_gyro(
            omega_true, config.gyro_dt_s, config.gyro, streams.gyro, bias
        )
        # Vector epochs of this chunk: after k0, except that the first chunk has the start too.
        first = 0 if k0 == 0 else (k0 // every + 1) * every
        at = np.arange(first, k1 + 1, every) - k0  # their positions in k
        chain = _chain(w, o, propagator, jd[at], A_from_q(q_true[at]), streams.sensors)
        vectors = _vectors(chain, t_s[at])
        state, out = mekf.run_chunk(state, settings, t_s[1:], samples.omega_meas_rad_s, vectors)
        bias_at_k = np.concatenate([bias, samples.bias_rad_s[0]])  # the true bias at each k
        bias = samples.bias_rad_s[:, -1]
        yield _epochs(chain, out, q_true[at], bias_at_k[at], t_s[at])


def _epochs(chain, out, q_true, bias_true, t_s):
    """One chunk's :class:`Epochs` from the chain (world, SVD) and the filter's output."""
    q_est, P = out.q_xyzw[0], out.P_att_rad2[0]
    dtheta = mekf.attitude_error_rad(q_true, q_est)
    svd_sigma = chain.sigma_max_deg
    return Epochs(
        t_s=t_s,
        jd_utc=chain.jd_utc,
        q_true_xyzw=q_true,
        q_est_xyzw=q_est,
        P_att_rad2=P,
        sigma_deg=error_sigma_deg(P),
        error_deg=_angle_deg(dtheta),
        nees=mekf.nees(dtheta, P),
        nis_sun=out.nis_sun[0],
        nis_mag=out.nis_mag[0],
        sun_rejected=out.sun_rejected[0],
        mag_rejected=out.mag_rejected[0],
        active=out.active[0],
        started=out.started[0],
        diverged=out.diverged[0],
        usable=out.active[0] & ~out.diverged[0],
        bias_est_rad_s=out.bias_rad_s[0],
        bias_sigma_rad_s=out.bias_sigma_rad_s[0],
        bias_true_rad_s=bias_true,
        sigma_sun_rad=chain.sigma_sun_rad,
        sigma_mag_rad=chain.sigma_mag_rad,
        in_eclipse=np.asarray(chain.in_eclipse, dtype=bool),
        onboard_dark=~chain.lit,
        svd_q_xyzw=chain.q_est_xyzw,
        svd_error_deg=chain.error_deg,
        svd_sigma_max_deg=svd_sigma,
        svd_trusted=chain.trusted,
        outliers_rejected=int(out.outliers_rejected[0]),
        reinitialisations=int(out.reinitialisations[0]),
    )


def concatenate(chunks):
    """One :class:`Epochs` of a run's chunks, in order (for a short run: the viewer, tests)."""
    from adcs_cli.core.julian import UtcJD

    chunks = list(chunks)
    joined = {}
    for f in dataclasses.fields(Epochs):
        parts = [getattr(c, f.name) for c in chunks]
        if f.name in ("outliers_rejected", "reinitialisations"):
            joined[f.name] = parts[-1]
        elif f.name == "jd_utc":
            joined[f.name] = UtcJD.concatenate(parts)
        else:
            joined[f.name] = np.concatenate(parts)
    return Epochs(**joined)


# --- the summary ----------------------------------------------------------------------------


class _Stat:
    """Count, sum of squares and maximum of a stream of values (NaN ignored)."""

    def __init__(self):
        self.count, self.sum, self.sum_sq, self.max = 0, 0.0, 0.0, float("nan")

    def add(self, values):
        v = np.asarray(values, dtype=float)
        v = v[np.isfinite(v)]
        if v.size:
            self.count += int(v.size)
            self.sum += float(np.sum(v))
            self.sum_sq += float(np.sum(v * v))
            self.max = _fmax(self.max, v)

    @property
    def mean(self):
        return self.sum / self.count if self.count else float("nan")

    @property
    def rms(self):
        return float(np.sqrt(self.sum_sq / self.count)) if self.count else float("nan")


@dataclass(frozen=True)
class EclipseRun:
    """One stretch of vector epochs truly in the shadow, and how the filter fared through it."""

    start_s: float  # first epoch in the shadow, seconds from the span's start
    end_s: float  # last epoch in the shadow
    complete: bool  # both its entry and its exit lie inside the span
    error_max_deg: float  # the filter's largest error in it (usable epochs); NaN if none
    sigma_max_deg: float  # the largest 1-sigma of the filter's error angle in it

    def duration_s(self, vector_dt_s):
        """From the first epoch in the shadow to the first one after it."""
        return self.end_s - self.start_s + vector_dt_s


@dataclass(frozen=True)
class Summary:
    """The run's figures (NaN where there was nothing to measure, e.g. no eclipse)."""

    epochs: int  # vector epochs
    eclipse_epochs: int  # truly in the shadow
    dark_epochs: int  # decided dark by the satellite
    error_rms_deg: float  # the filter, sunlit epochs where it is usable
    error_max_deg: float
    error_rms_eclipse_deg: float  # the filter, epochs in eclipse where it is usable
    error_max_eclipse_deg: float
    svd_error_rms_deg: float  # SVD only, every epoch with a solution (all sunlit)
    svd_error_max_deg: float
    nees_mean: float  # the filter's attitude NEES over its usable epochs (3 if consistent)
    nees_epochs: int
    nis_mean: float  # over the accepted updates, Sun and field (2 if consistent)
    nis_mean_sun: float
    nis_mean_mag: float
    nis_updates: int
    inside_3sigma_fraction: float  # usable epochs with the error inside the 3-sigma ellipsoid
    inside_3sigma_eclipse_fraction: float
    usable_fraction_svd: float  # trusted SVD solutions over all epochs
    usable_fraction_filter: float  # the filter started and healthy, over all epochs
    first_estimate_s: float  # seconds from the start to the filter's first estimate
    sigma_sun_mean_deg: float  # the Sun vector's assumed sigma, mean over the lit epochs
    sigma_mag_mean_deg: float  # the field direction's assumed sigma, mean over all epochs
    bias_true_rad_s: tuple  # at the last epoch
    bias_est_rad_s: tuple
    bias_sigma_rad_s: tuple
    reinitialisations: int
    outliers_rejected: int
    eclipses: tuple  # of EclipseRun, in time order


def _fmax(value, values):
    """The larger of ``value`` and the finite ``values`` (NaN when neither has one)."""
    finite = values[np.isfinite(values)]
    return float(np.fmax(value, finite.max())) if finite.size else value


class _OpenRun:
    """A stretch in the shadow being gathered (:class:`EclipseRun` once it is closed)."""

    def __init__(self, start_s, *, entered):
        self.start_s, self.entered = start_s, entered
        self.end_s, self.error_max, self.sigma_max = start_s, float("nan"), float("nan")

    def extend(self, end_s, error_deg, sigma_deg):
        self.end_s = end_s
        self.error_max = _fmax(self.error_max, error_deg)
        self.sigma_max = _fmax(self.sigma_max, sigma_deg)

    def closed(self, *, exited):
        complete = bool(self.entered and exited)
        return EclipseRun(self.start_s, self.end_s, complete, self.error_max, self.sigma_max)


class Totals:
    """The summary gathered chunk by chunk (nothing per epoch is kept)."""

    def __init__(self):
        self.epochs = self.eclipse = self.dark = self.svd_usable = self.usable = 0
        self.sunlit_error, self.eclipse_error, self.svd_error = _Stat(), _Stat(), _Stat()
        self.nees, self.nis_sun, self.nis_mag = _Stat(), _Stat(), _Stat()
        self.sigma_sun, self.sigma_mag = _Stat(), _Stat()
        self.inside = self.inside_eclipse = 0
        self.first_estimate_s = float("nan")
        self.last = None
        self.eclipses, self._open = [], None  # finished stretches, and one going on

    def _add_eclipses(self, e, epochs_before):
        """Extend, close or open the stretches in the shadow with this chunk's epochs."""
        shadow = e.in_eclipse
        if self._open is not None and shadow.size and not shadow[0]:
            self.eclipses.append(self._open.closed(exited=True))  # it ended with the last chunk
            self._open = None
        edges = np.diff(np.concatenate([[0], shadow.astype(np.int8), [0]]))
        error = np.where(e.usable, e.error_deg, np.nan)
        for first, stop in zip(
            np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True
        ):
            if first > 0 or self._open is None:
                self._open = _OpenRun(float(e.t_s[first]), entered=epochs_before + first > 0)
            self._open.extend(float(e.t_s[stop - 1]), error[first:stop], e.sigma_deg[first:stop])
            if stop < shadow.size:  # the exit lies in this chunk
                self.eclipses.append(self._open.closed(exited=True))
                self._open = None

    def add(self, e):
        """Fold in one chunk's :class:`Epochs`."""
        self._add_eclipses(e, self.epochs)
        self.epochs += e.t_s.size
        self.eclipse += int(np.count_nonzero(e.in_eclipse))
        self.dark += int(np.count_nonzero(e.onboard_dark))
        self.svd_usable += int(np.count_nonzero(e.svd_trusted))
        self.usable += int(np.count_nonzero(e.usable))
        self.sunlit_error.add(e.error_deg[e.usable & ~e.in_eclipse])
        self.eclipse_error.add(e.error_deg[e.usable & e.in_eclipse])
        self.svd_error.add(e.svd_error_deg)
        self.nees.add(e.nees[e.usable])
        self.nis_sun.add(e.nis_sun[~e.sun_rejected])
        self.nis_mag.add(e.nis_mag[~e.mag_rejected])
        self.sigma_sun.add(np.rad2deg(e.sigma_sun_rad))
        self.sigma_mag.add(np.rad2deg(e.sigma_mag_rad))
        inside = e.nees <= CHI2_3_INSIDE_3SIGMA
        self.inside += int(np.count_nonzero(inside & e.usable))
        self.inside_eclipse += int(np.count_nonzero(inside & e.usable & e.in_eclipse))
        if np.isnan(self.first_estimate_s) and np.any(e.active):
            self.first_estimate_s = float(e.t_s[np.argmax(e.active)])
        self.last = e

    def summary(self):
        """The :class:`Summary` of every chunk added."""
        e = self.last
        usable_eclipse = self.eclipse_error.count
        nis = _Stat()
        nis.count = self.nis_sun.count + self.nis_mag.count
        nis.sum = self.nis_sun.sum + self.nis_mag.sum

        def fraction(count, total):
            return count / total if total else float("nan")

        return Summary(
            epochs=self.epochs,
            eclipse_epochs=self.eclipse,
            dark_epochs=self.dark,
            error_rms_deg=self.sunlit_error.rms,
            error_max_deg=self.sunlit_error.max,
            error_rms_eclipse_deg=self.eclipse_error.rms,
            error_max_eclipse_deg=self.eclipse_error.max,
            svd_error_rms_deg=self.svd_error.rms,
            svd_error_max_deg=self.svd_error.max,
            nees_mean=self.nees.mean,
            nees_epochs=self.nees.count,
            nis_mean=nis.mean,
            nis_mean_sun=self.nis_sun.mean,
            nis_mean_mag=self.nis_mag.mean,
            nis_updates=nis.count,
            inside_3sigma_fraction=fraction(self.inside, self.usable),
            inside_3sigma_eclipse_fraction=fraction(self.inside_eclipse, usable_eclipse),
            usable_fraction_svd=fraction(self.svd_usable, self.epochs),
            usable_fraction_filter=fraction(self.usable, self.epochs),
            first_estimate_s=self.first_estimate_s,
            sigma_sun_mean_deg=self.sigma_sun.mean,
            sigma_mag_mean_deg=self.sigma_mag.mean,
            bias_true_rad_s=tuple(e.bias_true_rad_s[-1].tolist()),
            bias_est_rad_s=tuple(e.bias_est_rad_s[-1].tolist()),
            bias_sigma_rad_s=tuple(e.bias_sigma_rad_s[-1].tolist()),
            reinitialisations=e.reinitialisations,
            outliers_rejected=e.outliers_rejected,
            eclipses=tuple(self.eclipses)
            + (() if self._open is None else (self._open.closed(exited=False),)),
        )


def summarise(chunks):
    """The :class:`Summary` of a run's chunks (an iterable of :class:`Epochs`)."""
    totals = Totals()
    for chunk in chunks:
        totals.add(chunk)
    return totals.summary()
