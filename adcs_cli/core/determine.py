"""The whole chain of the thesis' Figure 12: from a TLE and a time to an attitude estimate.

Blocks, in the order of the thesis' list in sec. 3.6 (each one is its own module):

1. Julian date of the time (thesis eqs. (3)-(7), :mod:`~adcs_cli.core.julian`);
2. the Sun in ``j2000`` (eqs. (8)-(11), :mod:`~adcs_cli.core.sun`);
3. the satellite position in ``j2000`` from SGP4 (:mod:`~adcs_cli.core.propagate`);
4. eclipse (eqs. (18)-(20) or the conical model, :mod:`~adcs_cli.core.eclipse`);
5. the position in ``ecef``, IGRF-14 there, and the field rotated to ``j2000``
   (:mod:`~adcs_cli.core.igrf`, :mod:`~adcs_cli.core.frames`);
6. a true attitude (by default the fixed 3-2-1 Euler angles :data:`DEFAULT_TRUE_EULER_DEG`);
7. simulated sensors: six coarse sun sensors and a magnetometer (:mod:`~adcs_cli.core.sensors`);
8. the body vectors: the Sun from the six readings (eqs. (13)-(17)), the measured field;
9. the SVD solution of Wahba's problem (eqs. (21)-(23), :mod:`~adcs_cli.core.wahba`), its
   error against the truth, and whether it can be trusted.

Two sides. Blocks 2-7 run twice, once for each side of the simulation: the **world**
(:mod:`~adcs_cli.core.world`: the truth, which the sensors measure) and the **satellite**
(:mod:`~adcs_cli.core.onboard`: its own models, which give the reference vectors of block 9).
:func:`run_chain` is their composition: the world's state and measurements, the onboard clock's
time tags, the onboard references, and the onboard estimate from the measurements alone; then
the comparison with the truth (the error, the NEES, whether the eclipse decision was right).
With the default :class:`~adcs_cli.core.world.World` and :class:`~adcs_cli.core.onboard.Onboard`
both sides run the same models and only the sensor noise separates them.

In the umbra the sun sensors read only their dark noise. The satellite decides from the readings
that it is dark (:func:`.onboard.decide_sun`); one vector (the field) cannot fix the attitude,
since any rotation about it fits the measurement equally well. There is then no solution here
(a Kalman filter with a gyro carries the attitude through eclipse), and the result says so with
NaN. In the conical model's penumbra the faces read the visible fraction of the Sun's disc
(Montenbruck & Gill, "Satellite Orbits", sec. 3.4.2), so the chain still solves, with a Sun
sigma (and Wahba weight) that follows the measured signal |d|; the cylindrical model has no
penumbra.

The reference Sun vector is the satellite-to-Sun direction (the parallax of eq. (12) is at most
0.003 deg at LEO, so the Earth-to-Sun direction would do as well). Noise comes from a seeded
``np.random.Generator`` owned by the caller; everything is vectorised over epochs.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np

from adcs_cli.core import onboard as onboard_side
from adcs_cli.core import sensors
from adcs_cli.core import world as world_side
from adcs_cli.core.attitude import A_from_euler_deg, angle_between_attitudes_deg, q_from_A
from adcs_cli.core.errors import AdcsInputError
from adcs_cli.core.julian import UtcJD, as_utc_jd
from adcs_cli.core.orbit import Orbit

DEFAULT_TRUE_EULER_DEG = world_side.DEFAULT_TRUE_EULER_DEG
DEFAULT_SUN_NOISE = sensors.DEFAULT_SUN_NOISE
# Epochs per chunk of a long time series: bounds memory (about 10 kB per epoch in flight).
CHUNK_EPOCHS = 8192


@dataclass(frozen=True)
class Noise:
    """Sensor noise (1-sigma) of the simulation; ``scale`` multiplies both (0 = noise-free).

    The same noise on both sides: the world's sensors have it and the satellite assumes it.
    """

    sun_fraction: float = DEFAULT_SUN_NOISE
    mag_nT: float = sensors.HMC5983_NOISE_NT
    scale: float = 1.0

    def __post_init__(self):
        for name in ("sun_fraction", "mag_nT", "scale"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise AdcsInputError(f"noise {name} must be a finite number >= 0, got {value!r}")

    @property
    def sun_sigma(self):
        """1-sigma noise of one sun-sensor reading, in units of I_max."""
        return self.sun_fraction * self.scale

    @property
    def mag_sigma_nT(self):
        """1-sigma noise of each magnetometer axis, nT."""
        return self.mag_nT * self.scale

    @property
    def mag_lsb_nT(self):
        """The ADC step of the magnetometer; ``scale = 0`` means ideal sensors, not rounded."""
        return sensors.HMC5983_LSB_NT if self.scale > 0 else None


@dataclass(frozen=True)
class Chain:
    """Every block's output at N epochs (batch axis first); NaN where a block has no value.

    Inertial vectors are in ``j2000``. The geometry (position, Sun, shadow, field) and the
    attitude named ``true`` are the world's; the ``onboard_`` vectors are the satellite's
    references, and the estimate is the satellite's. ``lit`` is the satellite's decision that
    it sees the Sun (not the true illumination). ``solution`` is the Wahba solution of the
    ``lit`` epochs only, or ``None`` when the satellite decided it was dark at every epoch.
    """

    jd_utc: UtcJD  # (N,) two-part true UTC dates
    r_j2000_km: np.ndarray  # (N, 3) true position
    r_ecef_km: np.ndarray  # (N, 3)
    sun_j2000_unit: np.ndarray  # (N, 3) satellite to Sun (the world's Sun)
    sun_distance_km: np.ndarray  # (N,)
    in_eclipse: np.ndarray  # (N,) bool, truly in the shadow of the model (conical: penumbra too)
    illumination: np.ndarray  # (N,) true visible fraction of the Sun's disc (cylindrical: 0/1)
    eclipse_model: str
    b_ecef_nT: np.ndarray  # (N, 3) true field, IGRF-14 to degree 13
    b_j2000_nT: np.ndarray  # (N, 3)
    A_true_body_from_eci: np.ndarray  # (N, 3, 3)
    sun_readings: np.ndarray  # (N, 6) faces +X -X +Y -Y +Z -Z, units of I_max; dark noise
    sun_body_unit: np.ndarray  # (N, 3) eqs. (13)-(17); NaN without a solution
    mag_body_nT: np.ndarray  # (N, 3)
    sigma_sun_rad: np.ndarray  # (N,) Sun-vector 1-sigma from the measured |d|; NaN where dark
    sigma_mag_rad: np.ndarray  # (N,)
    lit: np.ndarray  # (N,) bool: the satellite decided it sees the Sun, so a solution exists
    q_true_xyzw: np.ndarray  # (N, 4)
    q_est_xyzw: np.ndarray  # (N, 4), NaN in eclipse
    A_est_body_from_eci: np.ndarray  # (N, 3, 3), NaN in eclipse
    error_deg: np.ndarray  # (N,), NaN in eclipse
    sigma_deg: np.ndarray  # (N, 3) 1-sigma about body x, y, z; NaN in eclipse
    sigma_max_deg: np.ndarray  # (N,) 1-sigma in the worst direction (trust rule); NaN in eclipse
    trusted: np.ndarray  # (N,) bool, False in eclipse
    trust_reason: np.ndarray  # (N,) str, "eclipse" where dark
    solution: object  # wahba.WahbaSolution of the lit epochs, or None
    # The two sides apart (issue 11): the onboard references and decisions, the albedo.
    time_tag: UtcJD = None  # (N,) the onboard clock's times
    onboard_r_j2000_km: np.ndarray = None  # (N, 3) SGP4 of the TLE, at the onboard time
    onboard_sun_j2000_unit: np.ndarray = None  # (N, 3) the almanac Sun from there
    onboard_b_j2000_nT: np.ndarray = None  # (N, 3) IGRF to the onboard degree
    sun_difference: np.ndarray = None  # (N, 3) d of eqs. (13)-(17), units of I_max
    illumination_estimate: np.ndarray = None  # (N,) what the faces measure (onboard.decide_sun)
    eclipse_decision_wrong: np.ndarray = None  # (N,) bool: lit != (true illumination > 0)
    lit_faces: np.ndarray = None  # (N, 6) bool, faces above 3 sigma of the noise
    opposite_faces_lit: np.ndarray = None  # (N,) bool
    albedo_readings: np.ndarray = None  # (N, 6) each face's albedo reading (0 without albedo)
    albedo_vector_j2000: np.ndarray = None  # (N, 3) what albedo adds to d, inertial (0 without)
    world: object = None  # the World of this run
    onboard: object = None  # the Onboard of this run


def true_attitude(*, q_xyzw=None, euler_deg=None):
    """The true ``A_body_from_eci``: from a quaternion, 3-2-1 Euler angles (deg), or the default."""
    from adcs_cli.core.attitude import A_from_q

    if q_xyzw is not None and euler_deg is not None:
        raise AdcsInputError("give the true attitude as a quaternion or as Euler angles, not both")
    if q_xyzw is not None:
        return A_from_q(q_xyzw)
    roll, pitch, yaw = DEFAULT_TRUE_EULER_DEG if euler_deg is None else euler_deg
    return A_from_euler_deg(roll_deg=roll, pitch_deg=pitch, yaw_deg=yaw)


def sides(
    world=None,
    onboard=None,
    *,
    noise=None,
    eclipse_model=None,
    max_sigma_deg=None,
    min_angle_deg=None,
):
    """The (World, Onboard) of a run: the given ones (or the defaults) with the shortcuts applied.

    ``noise`` (:class:`Noise`) sets the world's sensor noise and ADC step *and* what the
    satellite assumes of them; ``eclipse_model`` the world's shadow; the trust thresholds the
    onboard's rule. ``None`` leaves a setting as it is.
    """
    world = world_side.World() if world is None else world
    onboard = onboard_side.Onboard() if onboard is None else onboard
    if noise is not None:
        world = dataclasses.replace(
            world,
            sun_sensor=dataclasses.replace(world.sun_sensor, noise_sigma=noise.sun_sigma),
            magnetometer=dataclasses.replace(
                world.magnetometer, noise_sigma_nT=noise.mag_sigma_nT, lsb_nT=noise.mag_lsb_nT
            ),
        )
        onboard = dataclasses.replace(
            onboard,
            sun_noise_sigma=noise.sun_sigma,
            mag_noise_nT=noise.mag_sigma_nT,
            mag_lsb_nT=noise.mag_lsb_nT,
        )
    if eclipse_model is not None:
        world = dataclasses.replace(world, eclipse_model=eclipse_model)
    for name, value in (("max_sigma_deg", max_sigma_deg), ("min_angle_deg", min_angle_deg)):
        if value is not None:
            onboard = dataclasses.replace(onboard, **{name: value})
    return world, onboard


def run_chain(
    propagator,
    jd_utc,
    *,
    rng,
    world=None,
    onboard=None,
    A_true_body_from_eci=None,
    noise=None,
    eclipse_model=None,
    max_sigma_deg=None,
    min_angle_deg=None,
):
    """The Figure 12 chain at the true UTC dates ``jd_utc`` (shape (N,)): a :class:`Chain`.

    ``jd_utc``: a two-part :class:`~adcs_cli.core.julian.UtcJD` (a float JD is converted).
    ``world`` and ``onboard`` configure the two sides (defaults: the thesis' models on both,
    the fixed default attitude); the keyword shortcuts of :func:`sides` adjust them.
    ``A_true_body_from_eci`` (3, 3) or (N, 3, 3), when given, replaces the world's truth
    profile. ``rng`` is a seeded ``np.random.Generator`` (or anything with its
    ``normal(loc, scale, size)``), drawn once: an (N, 9) block.
    """
    world, onboard = sides(
        world,
        onboard,
        noise=noise,
        eclipse_model=eclipse_model,
        max_sigma_deg=max_sigma_deg,
        min_angle_deg=min_angle_deg,
    )
    jd = as_utc_jd(jd_utc).atleast_1d()
    env = world_side.environment(world, propagator, jd)
    if A_true_body_from_eci is None:
        A_true = world_side.true_attitude(world, propagator, jd, env)
    else:
        A_true = np.asarray(A_true_body_from_eci, dtype=float)
        A_true = np.broadcast_to(A_true, jd.shape + (3, 3))
    draws = world_side.standard_normals(world, rng, jd.shape[0])
    refs = onboard_references(world, onboard, propagator, jd, env)
    albedo = world_side.earth_albedo(world, env, A_true)
    return compose(env, A_true, draws, world, onboard, refs, albedo)


def onboard_references(world, onboard, propagator, jd_utc, env):
    """The satellite's references at its clock's times (:func:`.onboard.references`).

    Where the two sides ask for the same orbit and field (no clock offset, no along-track
    error, the full IGRF on board: the default), the world's ``env`` already holds them,
    computed from the same inputs by the same function; they are reused, not computed twice.
    """
    same = (
        onboard.clock_offset_s == 0.0
        and world.along_track_km_per_day == 0.0
        and onboard.igrf_degree == world_side.FULL_IGRF_DEGREE
    )
    orbit = None
    if same:
        orbit = Orbit(
            env.r_j2000_km, env.v_j2000_km_s, env.r_ecef_km, env.b_ecef_nT, env.b_j2000_nT
        )
    t = onboard_side.clock(jd_utc, onboard)
    return onboard_side.references(onboard, propagator, t, warn_stale=False, orbit=orbit)


def compose(env, A_true_body_from_eci, draws, world, onboard, refs, albedo=None):
    """One run of the chain from its parts: the world's sensors, then the satellite's estimate.

    The parts that do not depend on the sensors (``env``, the truth, ``refs``, ``albedo``) can
    be shared between runs that differ only in the sensors or the decision rules, as
    ``adcs budget`` does. Only :class:`~adcs_cli.core.world.Measurements` cross from the world
    to the satellite.
    """
    A_true = A_true_body_from_eci
    readings, mag_body = world_side.sensor_readings(world, env, A_true, draws, albedo)
    measurements = world_side.Measurements(refs.time_tag, readings, mag_body)
    est = onboard_side.estimate(measurements, onboard, refs)
    lit = ~est.sun.dark
    error_deg = np.full(lit.shape, np.nan)
    if np.any(lit):
        error_deg[lit] = angle_between_attitudes_deg(est.A_body_from_eci[lit], A_true[lit])
    n = lit.shape[0]
    return Chain(
        jd_utc=env.jd_utc,
        r_j2000_km=env.r_j2000_km,
        r_ecef_km=env.r_ecef_km,
        sun_j2000_unit=env.sun_j2000_unit,
        sun_distance_km=env.sun_distance_km,
        in_eclipse=env.in_eclipse,
        illumination=env.illumination,
        eclipse_model=world.eclipse_model,
        b_ecef_nT=env.b_ecef_nT,
        b_j2000_nT=env.b_j2000_nT,
        A_true_body_from_eci=A_true,
        sun_readings=readings,
        sun_body_unit=est.sun_body_unit,
        mag_body_nT=mag_body,
        sigma_sun_rad=est.sun.sigma_sun_rad,
        sigma_mag_rad=est.sigma_mag_rad,
        lit=lit,
        q_true_xyzw=q_from_A(A_true),
        q_est_xyzw=est.q_xyzw,
        A_est_body_from_eci=est.A_body_from_eci,
        error_deg=error_deg,
        sigma_deg=est.sigma_deg,
        sigma_max_deg=est.sigma_max_deg,
        trusted=est.trusted,
        trust_reason=est.trust_reason,
        solution=est.solution,
        time_tag=refs.time_tag,
        onboard_r_j2000_km=refs.r_j2000_km,
        onboard_sun_j2000_unit=refs.sun_j2000_unit,
        onboard_b_j2000_nT=refs.b_j2000_nT,
        sun_difference=est.sun.difference,
        illumination_estimate=est.sun.illumination_estimate,
        eclipse_decision_wrong=lit != (env.illumination > 0.0),
        lit_faces=est.lit_faces,
        opposite_faces_lit=est.opposite_faces_lit,
        albedo_readings=np.zeros((n, 6)) if albedo is None else albedo.readings,
        albedo_vector_j2000=np.zeros((n, 3)) if albedo is None else albedo.vector_eci,
        world=world,
        onboard=onboard,
    )


def run_series(propagator, jd_utc, *, chunk_epochs=CHUNK_EPOCHS, **options):
    """:func:`run_chain` over a long time series, chunk by chunk: yields one :class:`Chain` each.

    Chunks bound the memory (a week at 10 s is 60,480 epochs) and let the caller show progress.
    The same ``rng`` is drawn from in order, one row of draws per epoch, so a seed gives the
    same series for any chunk size. ``jd_utc``: a 1-D :class:`UtcJD` (e.g. t0 plus seconds).
    """
    jd = as_utc_jd(jd_utc)
    for start in range(0, jd.size, chunk_epochs):
        yield run_chain(propagator, jd[start : start + chunk_epochs], **options)


@dataclass(frozen=True)
class SeriesSummary:
    """Statistics of a time series of solutions (sunlit epochs only for the errors)."""

    epochs: int
    eclipse_epochs: int
    trusted_epochs: int
    error_mean_deg: float
    error_rms_deg: float
    error_p95_deg: float
    error_max_deg: float
    sigma_max_median_deg: float
    nees_mean: float
    eclipse_decision_errors: int | None = None  # epochs where the satellite misjudged the shadow


def summarize(errors_deg, sigma_max_deg, in_eclipse, trusted, nees, decision_wrong=None):
    """Summary statistics over epochs; NaN statistics when no epoch was sunlit.

    ``decision_wrong`` (optional, (N,) bool): where the onboard eclipse decision was wrong.
    """
    lit = np.isfinite(errors_deg)
    e = errors_deg[lit]

    def stat(fn, values):
        return float(fn(values)) if values.size else float("nan")

    return SeriesSummary(
        epochs=int(errors_deg.size),
        eclipse_epochs=int(np.count_nonzero(in_eclipse)),
        trusted_epochs=int(np.count_nonzero(trusted)),
        error_mean_deg=stat(np.mean, e),
        error_rms_deg=stat(lambda v: np.sqrt(np.mean(v**2)), e),
        error_p95_deg=stat(lambda v: np.percentile(v, 95), e),
        error_max_deg=stat(np.max, e),
        sigma_max_median_deg=stat(np.median, sigma_max_deg[lit]),
        nees_mean=stat(np.mean, nees[lit]),
        eclipse_decision_errors=(
            None if decision_wrong is None else int(np.count_nonzero(decision_wrong))
        ),
    )


def nees(chain):
    """Normalised estimation error squared per epoch: dtheta^T P^-1 dtheta (about 3 on average).

    ``dtheta`` is the small rotation (rad, body frame) from the estimate to the truth,
    ``A_true = (I - [dtheta x]) A_est``; NaN in eclipse. A mean near 3 says the covariance of
    eq. (23) describes the errors of the simulation, i.e. the sensor noise it was told of. An
    error the covariance does not know of (albedo, a magnetometer bias, a truncated field
    model) raises the mean above 3: that is where eq. (23) stops describing the real error.
    """
    from adcs_cli.core.attitude import rotation_vector_from_A

    out = np.full(chain.jd_utc.shape, np.nan)
    if chain.solution is None:
        return out
    lit = chain.lit
    delta = chain.A_true_body_from_eci[lit] @ np.swapaxes(chain.A_est_body_from_eci[lit], -1, -2)
    dtheta = rotation_vector_from_A(delta)
    P = chain.solution.covariance_rad2
    out[lit] = np.einsum("...i,...i->...", dtheta, np.linalg.solve(P, dtheta[..., None])[..., 0])
    return out
