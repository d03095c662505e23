"""The satellite's side of the chain: what the flight software computes from its measurements.

The onboard side sees two things only (architecture.md, "Measurements only"):

1. the **measurements** (:class:`~adcs_cli.core.world.Measurements`): its clock's time tags, the
   six sun-sensor readings and the magnetometer vector;
2. its **own models** (:class:`Onboard`): the thesis' almanac Sun (eqs. (8)-(11)), IGRF-14
   truncated to a chosen degree (1 to 13), SGP4 of the TLE as it is, and its clock, which may
   be off by ``clock_offset_s``.

It never sees the truth: not the true illumination, not the true eclipse state, not the true
attitude. :func:`estimate` takes only the measurements, the configuration and the references
its own models give; nothing else reaches it.

The decisions it must make from the readings, as flight code does:

- **Eclipse.** The differenced readings of eqs. (13)-(17), ``d = (I+X - I-X, ...)``, have
  ``|d| = I_max`` in full sunlight and only the dark noise in the umbra: six rectified normals
  of sigma ``s``, whose differences give ``|d|`` a median of 1.2 s; |d| > 3.1 s in 1 % and
  > 5 s in 6e-6 of the dark epochs (a Monte Carlo of 4e6, tests/test_world.py). The satellite
  decides *dark* when ``|d| <= eclipse_sigmas * s`` (5 by default): a false "sunlit" about once
  in 170,000 dark epochs, and a true penumbra below 5 % of the disc is called dark (there the
  Sun vector would be as bad as 20 times its full-Sun sigma).
- **Lit faces.** A face counts as lit when it reads more than ``lit_face_sigmas * s`` (3): the
  dark face of a pair then shows as lit in 0.13 % of the epochs instead of half of them.
- **The Sun's weight.** The Sun vector's sigma is the component noise over the signal. The
  signal is measured, ``|d|``, not known: the satellite takes the full Sun (``I_max = 1``)
  while ``|d|`` is within ``full_sun_sigmas`` (6) component sigmas of it or above it (albedo
  can lengthen d), and ``|d|`` itself when it is lower (the penumbra, or albedo shortening d).
  Six, not three: the clipped noise of the dark faces biases |d| low by about half a sigma,
  and at 4 sigma 6 in 10,000 sunlit epochs fell below (measured over a day of random
  attitudes); at 6 none do, and a penumbra above 93 % of the disc is taken as full, its weight
  7 % too high at most. In full sunlight this gives exactly the sigma of the known
  illumination, as before; in the penumbra the weight follows what the faces read.

The magnetometer's sigma comes from the onboard model field's magnitude and the assumed noise
(:func:`.sensors.magnetometer_sigma_rad`). The noise sizes the satellite assumes
(``sun_noise_sigma``, ``mag_noise_nT``) are its data sheet's; they need not equal the world's.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from adcs_cli.core import sensors, wahba
from adcs_cli.core.errors import AdcsInputError
from adcs_cli.core.julian import as_utc_jd
from adcs_cli.core.orbit import orbit_and_field
from adcs_cli.core.sun import sun_from_satellite, sun_position

# The onboard decisions, in units of the assumed reading noise (module docstring).
ECLIPSE_SIGMAS = 5.0
LIT_FACE_SIGMAS = sensors.LIT_FACE_SIGMAS
FULL_SUN_SIGMAS = 6.0
MAX_CLOCK_OFFSET_S = 86400.0  # a day: bounded input (a real clock is off by seconds)


class OnboardInputError(AdcsInputError):
    """An onboard setting out of its range (a degree outside 1-13, a negative sigma, ...)."""


@dataclass(frozen=True)
class Onboard:
    """The satellite's models and decision rules; the defaults are the thesis' chain."""

    igrf_degree: int = 13  # IGRF-14 truncated to this degree (1 to 13)
    clock_offset_s: float = 0.0  # onboard clock minus true UTC, seconds
    sun_noise_sigma: float = sensors.DEFAULT_SUN_NOISE  # assumed reading noise, units of I_max
    mag_noise_nT: float = sensors.HMC5983_NOISE_NT  # assumed magnetometer noise per axis
    mag_lsb_nT: float | None = sensors.HMC5983_LSB_NT  # assumed ADC step (None: none)
    eclipse_sigmas: float = ECLIPSE_SIGMAS
    lit_face_sigmas: float = LIT_FACE_SIGMAS
    full_sun_sigmas: float = FULL_SUN_SIGMAS
    max_sigma_deg: float = wahba.DEFAULT_MAX_SIGMA_DEG
    min_angle_deg: float = wahba.DEFAULT_MIN_ANGLE_DEG

    def __post_init__(self):
        if not (isinstance(self.igrf_degree, int | np.integer) and 1 <= self.igrf_degree <= 13):
            raise OnboardInputError(
                f"the onboard IGRF degree must be an integer from 1 to 13, got {self.igrf_degree!r}"
            )
        offset = float(self.clock_offset_s)
        if not (np.isfinite(offset) and abs(offset) <= MAX_CLOCK_OFFSET_S):
            raise OnboardInputError(
                f"the onboard clock offset must be within +-{MAX_CLOCK_OFFSET_S:g} s, got "
                f"{self.clock_offset_s!r}"
            )
        for name in ("sun_noise_sigma", "mag_noise_nT", "eclipse_sigmas", "lit_face_sigmas",
                     "full_sun_sigmas"):  # fmt: skip
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise OnboardInputError(
                    f"onboard {name} must be a finite number >= 0, got {value!r}"
                )

    @property
    def eclipse_threshold(self):
        """The |d| (units of I_max) at or below which the satellite decides it is dark."""
        return self.eclipse_sigmas * self.sun_noise_sigma


class References(NamedTuple):
    """The onboard models' reference vectors at the onboard clock's times (``j2000``)."""

    time_tag: object  # UtcJD (N,), the onboard clock's times the models were evaluated at
    r_j2000_km: np.ndarray  # (N, 3) SGP4 of the TLE
    r_ecef_km: np.ndarray  # (N, 3)
    sun_j2000_unit: np.ndarray  # (N, 3) satellite to the almanac Sun
    sun_distance_km: np.ndarray  # (N,)
    b_ecef_nT: np.ndarray  # (N, 3) IGRF-14 to the onboard degree
    b_j2000_nT: np.ndarray  # (N, 3)


def clock(jd_true_utc, onboard):
    """The onboard clock's reading at the true UTC dates: ``t + clock_offset_s``."""
    jd = as_utc_jd(jd_true_utc).atleast_1d()
    return jd if onboard.clock_offset_s == 0.0 else jd.plus_seconds(onboard.clock_offset_s)


def references(onboard, propagator, time_tag, *, warn_stale=True, orbit=None):
    """The Sun and the field in ``j2000`` from the onboard models, at the onboard times.

    The TLE as it is (no knowledge of its along-track error), the almanac Sun seen from the
    TLE's position (eq. (12)), IGRF-14 to ``onboard.igrf_degree``. Vectorised over epochs.
    ``orbit``: an :class:`~adcs_cli.core.orbit.Orbit` already computed with these very inputs
    (see :func:`adcs_cli.core.determine.onboard_references`), used instead of computing it again.
    """
    t = as_utc_jd(time_tag).atleast_1d()
    if orbit is None:
        orbit = orbit_and_field(propagator, t, degree=onboard.igrf_degree, warn_stale=warn_stale)
    from_sat = sun_from_satellite(sun_position(t, frame="j2000"), orbit.r_j2000_km)
    return References(
        time_tag=t,
        r_j2000_km=orbit.r_j2000_km,
        r_ecef_km=orbit.r_ecef_km,
        sun_j2000_unit=from_sat.unit,
        sun_distance_km=from_sat.distance_km,
        b_ecef_nT=orbit.b_ecef_nT,
        b_j2000_nT=orbit.b_j2000_nT,
    )


class SunDecision(NamedTuple):
    """The onboard reading of the sun sensors at N epochs (no truth in it)."""

    difference: np.ndarray  # (N, 3) d of eqs. (13)-(17), units of I_max
    difference_norm: np.ndarray  # (N,) |d|
    dark: np.ndarray  # (N,) bool: the onboard eclipse decision
    illumination_estimate: np.ndarray  # (N,) the light the faces measure: 1, |d|, NaN if dark
    sigma_sun_rad: np.ndarray  # (N,) Sun-vector 1-sigma from what is measured; NaN if dark


def decide_sun(sun_readings, onboard):
    """The onboard eclipse decision, the measured illumination and the Sun's sigma (module doc)."""
    readings = np.asarray(sun_readings, dtype=float)
    difference = readings[..., 0::2] - readings[..., 1::2]
    norm = np.linalg.norm(difference, axis=-1)
    dark = norm <= onboard.eclipse_threshold
    component_sigma = sensors.difference_sigma(onboard.sun_noise_sigma)
    full_sun = norm >= 1.0 - onboard.full_sun_sigmas * component_sigma
    light = np.where(dark, np.nan, np.where(full_sun, 1.0, norm))
    sigma = np.full(norm.shape, np.nan)
    sigma[~dark] = floor_sigma(
        sensors.sun_sensor_sigma_rad(noise_sigma=onboard.sun_noise_sigma, i_max=light[~dark])
    )
    return SunDecision(difference, norm, dark, light, sigma)


def floor_sigma(sigma_rad):
    """Noise-free runs still need positive Wahba weights: floor sigma at 1e-6 rad (0.2").

    The floor is far below any real sensor, yet keeps the two weights within a factor of about
    1e12 of each other, where the SVD still tells a full-rank B from a rank-one one.
    """
    return np.maximum(sigma_rad, 1e-6)


class Estimate(NamedTuple):
    """The onboard attitude at N epochs; NaN (and untrusted, reason ``eclipse``) where dark."""

    sun: SunDecision
    lit_faces: np.ndarray  # (N, 6) bool, above lit_face_sigmas of the noise
    opposite_faces_lit: np.ndarray  # (N,) bool
    sun_body_unit: np.ndarray  # (N, 3) eqs. (13)-(17); NaN where dark
    sigma_mag_rad: np.ndarray  # (N,)
    q_xyzw: np.ndarray  # (N, 4)
    A_body_from_eci: np.ndarray  # (N, 3, 3)
    sigma_deg: np.ndarray  # (N, 3) 1-sigma about body x, y, z
    sigma_max_deg: np.ndarray  # (N,)
    trusted: np.ndarray  # (N,) bool
    trust_reason: np.ndarray  # (N,) str
    solution: object  # wahba.WahbaSolution of the epochs that are not dark, or None


def estimate(measurements, onboard, refs):
    """The onboard chain: readings and models to an attitude, a covariance and a verdict.

    ``measurements``: :class:`~adcs_cli.core.world.Measurements`; ``onboard``: :class:`Onboard`;
    ``refs``: :class:`References` from :func:`references` at ``measurements.time_tag``. Those
    three are all it takes (module docstring). Where the satellite decides it is dark there is
    no Sun vector and no solution (one vector cannot fix an attitude).
    """
    readings = sensors.validate_readings(measurements.sun_readings)
    mag_body = np.asarray(measurements.mag_body_nT, dtype=float)
    n = readings.shape[0]
    seen_now = _observed(readings, onboard, refs)
    sun, sun_body, sigma_mag = seen_now.sun, seen_now.sun_body_unit, seen_now.sigma_mag_rad
    lit_faces = readings > onboard.lit_face_sigmas * onboard.sun_noise_sigma
    q = np.full((n, 4), np.nan)
    A = np.full((n, 3, 3), np.nan)
    sigma_deg = np.full((n, 3), np.nan)
    sigma_max = np.full(n, np.nan)
    trusted = np.zeros(n, dtype=bool)
    reason = np.full(n, "eclipse", dtype=object)
    solution = None
    seen = ~sun.dark
    if np.any(seen):
        solution = wahba.solve_sun_mag(
            sun_body=sun_body[seen],
            sun_eci=refs.sun_j2000_unit[seen],
            mag_body=mag_body[seen],
            mag_eci=refs.b_j2000_nT[seen],
            sigma_sun_rad=sun.sigma_sun_rad[seen],
            sigma_mag_rad=sigma_mag[seen],
            max_sigma_deg=onboard.max_sigma_deg,
            min_angle_deg=onboard.min_angle_deg,
        )
        q[seen] = solution.q_xyzw
        A[seen] = solution.A_body_from_eci
        sigma_deg[seen] = solution.sigma_deg
        sigma_max[seen] = solution.sigma_max_deg
        trusted[seen] = solution.trusted
        reason[seen] = solution.trust_reason
    return Estimate(
        sun=sun,
        lit_faces=lit_faces,
        opposite_faces_lit=np.any(lit_faces[:, 0::2] & lit_faces[:, 1::2], axis=-1),
        sun_body_unit=sun_body,
        sigma_mag_rad=sigma_mag,
        q_xyzw=q,
        A_body_from_eci=A,
        sigma_deg=sigma_deg,
        sigma_max_deg=sigma_max,
        trusted=trusted,
        trust_reason=reason,
        solution=solution,
    )


class Observation(NamedTuple):
    """What the satellite knows at N epochs before any attitude: a filter's inputs."""

    refs: References  # the Sun and the field in j2000 from its own models
    sun: SunDecision  # its eclipse decision, the measured light and the Sun's sigma
    sun_body_unit: np.ndarray  # (N, 3) the measured Sun vector; NaN where decided dark
    sigma_mag_rad: np.ndarray  # (N,) the field direction's sigma


def observe(measurements, onboard, propagator, *, warn_stale=False):
    """The onboard reference vectors and the eclipse decision at the measurements' time tags.

    For a Kalman filter: the body vectors (the Sun from eqs. (13)-(17), the magnetometer as
    measured), their references in ``j2000`` from the onboard models and their sigmas, from
    the measurements and the TLE only. Vectorised over epochs, chunkable.
    """
    refs = references(onboard, propagator, measurements.time_tag, warn_stale=warn_stale)
    return _observed(sensors.validate_readings(measurements.sun_readings), onboard, refs)


def _observed(readings, onboard, refs):
    """The eclipse decision, the Sun vector where not dark, and the two sigmas."""
    sun = decide_sun(readings, onboard)
    sun_body = np.full(sun.difference.shape, np.nan)
    seen = ~sun.dark
    sun_body[seen] = sun.difference[seen] / sun.difference_norm[seen, None]
    sigma_mag = floor_sigma(
        sensors.magnetometer_sigma_rad(
            refs.b_j2000_nT, noise_sigma_nT=onboard.mag_noise_nT, lsb_nT=onboard.mag_lsb_nT
        )
    )
    return Observation(refs, sun, sun_body, sigma_mag)
