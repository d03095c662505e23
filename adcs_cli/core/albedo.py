"""Earth albedo on the six coarse sun sensors: what the sunlit Earth adds to each face.

Model. The Earth is a sphere of radius R (the WGS84 equatorial radius, as the eclipse model's)
that reflects sunlight as a Lambertian surface of uniform albedo ``a`` (default 0.30, the mean
Bond albedo of Stephens et al., "The albedo of Earth", Rev. Geophys. 53, 141-163, 2015). The
Sun is infinitely far away, so a surface element of outward normal ``m`` receives
``E_sun (m . s)`` where ``m . s > 0`` and sends the radiance ``L = a E_sun (m . s) / pi`` in
every direction (Lambert's law). A face of outward normal ``n`` at the satellite, with the
cosine response of :mod:`~adcs_cli.core.sensors`, then reads, in units of its full-Sun reading
``I_max = E_sun``,

    I_albedo = (a / pi) * integral over the lit visible cap of (m . s) max(0, n . u) dOmega

with ``u`` the unit vector from the satellite to the surface element and ``dOmega`` its solid
angle (the model of Bhanderi & Bak, "Modeling Earth albedo for satellites in Earth orbit",
AIAA GNC 2005, there as a sum over the cells of a measured reflectivity map).

The albedo vector. Eqs. (13)-(17) difference opposite faces. Since ``max(0, x) - max(0, -x) = x``
the differenced albedo readings are exactly the components of one vector,

    a_vec = (a / pi) * integral of (m . s) u dOmega   (body frame),

so the reconstructed ``d = s + a_vec``: the albedo adds a fixed inertial vector that turns with
the body like any other. It does not depend on the attitude (only its body components do).

Numerics. Surface elements are labelled by the central angle ``lambda`` from the sub-satellite
point and the azimuth ``phi`` around it. On each ring of constant ``lambda`` both ``m . s`` and
``n . u`` are first-order trigonometric polynomials in ``phi`` (the distance to the satellite
depends on ``lambda`` alone), so the product of their positive parts is integrated over ``phi``
in closed form: each positive part is an arc of the ring, and the product is integrated over
the (at most two) arcs where both are positive. What remains is a one-dimensional integral
over the rings, done in the nadir angle ``eta`` at which the satellite sees each ring
(``dOmega = sin(eta) d(eta) d(phi)``, smooth near nadir even at low altitude). It is split at
the rings where the terminator or a face's horizon starts to cut the ring (there the integrand
has a (eta - eta_k)^(3/2) corner) and done by Gauss-Legendre on each piece after the
substitution ``eta = a + (b - a)(1 - cos(pi t))/2``, which smooths those corners and the
square-root behaviour at the limb. With :data:`DEFAULT_NODES` nodes per piece the readings are
within 1e-7 I_max of the converged integral and agree with an independent ray-traced grid to
5e-7 I_max (tests/test_albedo.py). One day at 10 s (8,640 epochs) takes about a second
(tests/benchmarks/bench_albedo.py).

Everything is vectorised over epochs: positions ``(..., 3)``, attitudes ``(..., 3, 3)`` or one.
Neglected: the Earth's flattening (0.3 %), the atmosphere's limb brightening, clouds and
surfaces (a uniform albedo; Bhanderi & Bak use TOMS reflectivity maps), the Sun's parallax
(sunlight taken parallel), and the satellite's own shadow on its faces.
"""

import functools
from typing import NamedTuple

import numpy as np

from adcs_cli.core.errors import AdcsInputError, VectorError
from adcs_cli.core.geodesy import WGS84_A_KM
from adcs_cli.core.sensors import EARTH_ALBEDO, FACE_NAMES
from adcs_cli.core.vectors import angle_deg, norm

EARTH_RADIUS_KM = WGS84_A_KM  # the sphere of the cylindrical eclipse model (core.eclipse)
# Gauss-Legendre nodes per piece of the integral over the rings (at most four pieces per face).
DEFAULT_NODES = 12
# Epochs per chunk of the vectorised integral: bounds the memory to about 60 MB.
CHUNK_EPOCHS = 1024
# The highest altitude the commands accept: beyond GEO the Earth is a point and a view factor of
# 1e-3 is all that is left; the formulas themselves hold at any distance.
MAX_ALTITUDE_KM = 100_000.0
NADIR_FACE = "+Z"  # the face that looks at the Earth in the nadir frame of nadir_geometry()


class AlbedoInputError(AdcsInputError):
    """An albedo outside [0, 1], a position inside the Earth, a zenith angle outside [0, 180]."""


class FaceAlbedo(NamedTuple):
    """The albedo seen by the six faces at N epochs (units of a face's full-Sun reading I_max)."""

    readings: np.ndarray  # (..., 6) faces in FACE_NAMES order
    vector_body: np.ndarray  # (..., 3) what eqs. (13)-(17) add to d: I_+ - I_- per axis
    vector_eci: np.ndarray  # (..., 3) the same vector in the inertial frame (attitude-free)


class NadirAlbedo(NamedTuple):
    """The albedo in the nadir frame of :func:`nadir_geometry` (body +Z to nadir)."""

    alt_km: np.ndarray
    sun_zenith_deg: np.ndarray
    albedo: float
    sun_body_unit: np.ndarray  # (..., 3) the true Sun, (sin Z, 0, -cos Z)
    readings: np.ndarray  # (..., 6) albedo readings of the six faces
    vector_body: np.ndarray  # (..., 3) the albedo vector
    nadir_face: np.ndarray  # (...,) the reading of the +Z (nadir) face
    view_factor: np.ndarray  # (...,) (R / (R + h))^2, the nadir face's view factor of the Earth
    sunlit: np.ndarray  # (...,) bool: outside the Earth's (cylindrical) shadow
    sun_tilt_deg: np.ndarray  # (...,) angle between s and s + a_vec; NaN in the shadow


class WorstTilt(NamedTuple):
    """The largest Sun-vector tilt over the Sun's zenith angle, at one altitude."""

    sun_zenith_deg: float
    sun_tilt_deg: float
    nadir_face: float  # the nadir face's albedo reading there, units of I_max


# ---------------------------------------------------------------------------------------------
# Input checks


def check_albedo(albedo):
    """A finite albedo in [0, 1] (0: a black Earth; 1: a perfect white Lambertian one)."""
    value = float(albedo)
    if not (np.isfinite(value) and 0.0 <= value <= 1.0):
        raise AlbedoInputError(f"the albedo must be between 0 and 1, got {albedo!r}")
    return value


def check_alt_km(alt_km):
    """Altitudes in (0, MAX_ALTITUDE_KM] km, as a float array."""
    alt = np.asarray(alt_km, dtype=float)
    if not np.all(np.isfinite(alt)) or np.any(alt <= 0.0) or np.any(alt > MAX_ALTITUDE_KM):
        raise AlbedoInputError(
            f"the altitude must be above 0 km and at most {MAX_ALTITUDE_KM:,.0f} km, got {alt_km!r}"
        )
    return alt


def check_sun_zenith_deg(sun_zenith_deg):
    """Zenith angles in [0, 180] deg, as a float array."""
    zenith = np.asarray(sun_zenith_deg, dtype=float)
    if not np.all(np.isfinite(zenith)) or np.any(zenith < 0.0) or np.any(zenith > 180.0):
        raise AlbedoInputError(
            f"the Sun's zenith angle must be between 0 and 180 deg, got {sun_zenith_deg!r}"
        )
    return zenith


def check_nadir_inputs(*, alt_km, sun_zenith_deg):
    """:func:`check_alt_km` and :func:`check_sun_zenith_deg` together."""
    return check_alt_km(alt_km), check_sun_zenith_deg(sun_zenith_deg)


def _check_geometry(r_eci_km, sun_eci):
    r = np.asarray(r_eci_km, dtype=float)
    sun = np.asarray(sun_eci, dtype=float)
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(sun))):
        raise VectorError("the position and the Sun vector must be finite")
    if np.any(norm(sun) == 0.0):
        raise VectorError("the Sun vector is zero: it has no direction")
    r_norm = norm(r)
    if np.any(r_norm <= EARTH_RADIUS_KM):
        raise AlbedoInputError(
            f"the position is inside the Earth (|r| = {np.min(r_norm):.3f} km <= R = "
            f"{EARTH_RADIUS_KM} km): give the geocentric position in km"
        )
    return r, sun / norm(sun)[..., None]


# ---------------------------------------------------------------------------------------------
# The integral over one ring (closed form in phi)


def _arc(c0, c1, c2):
    """Where ``c0 + c1 cos(phi) + c2 sin(phi) > 0``: (start, length) of that arc of the circle.

    The function is ``c0 + A cos(phi - alpha)``; positive within ``+-w`` of ``alpha`` with
    ``cos w = -c0 / A`` (w = pi: everywhere, w = 0: nowhere).
    """
    amplitude = np.hypot(c1, c2)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(amplitude > 0.0, -c0 / amplitude, np.where(c0 > 0.0, -2.0, 2.0))
    half_width = np.arccos(np.clip(ratio, -1.0, 1.0))
    return np.arctan2(c2, c1) - half_width, 2.0 * half_width


def _product_coefficients(p, q):
    """Fourier coefficients of ``(p0 + p1 cos + p2 sin)(q0 + q1 cos + q2 sin)``.

    The product is ``k0 + k1 cos(phi) + k2 sin(phi) + k3 cos(2 phi) + k4 sin(2 phi)``.
    """
    p0, p1, p2 = p
    q0, q1, q2 = q
    return (
        p0 * q0 + 0.5 * (p1 * q1 + p2 * q2),
        p0 * q1 + q0 * p1,
        p0 * q2 + q0 * p2,
        0.5 * (p1 * q1 - p2 * q2),
        0.5 * (p1 * q2 + p2 * q1),
    )


def _integral_between(k, lo, hi):
    """``integral from lo to hi`` of the trigonometric polynomial with coefficients ``k``.

    Written with the midpoint m and half-width h (sin b - sin a = 2 cos(m) sin(h), ...), which
    needs four sines and cosines instead of eight and loses no digits on short arcs.
    """
    k0, k1, k2, k3, k4 = k
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    sin_m, cos_m, sin_h, cos_h = np.sin(mid), np.cos(mid), np.sin(half), np.cos(half)
    sin_2h = 2.0 * sin_h * cos_h
    return (
        2.0 * k0 * half
        + 2.0 * sin_h * (k1 * cos_m + k2 * sin_m)
        + sin_2h * (k3 * (cos_m * cos_m - sin_m * sin_m) + k4 * 2.0 * sin_m * cos_m)
    )


def _ring_integrals(p, q):
    """Over a ring, ``integral of max(0, P) max(0, Q) dphi`` and ``integral of max(0, P) Q dphi``.

    P's arc is [s_P, s_P + L_P]. Measured from s_P, Q's arc (length L_Q) starts at
    delta in [0, 2 pi), and its copy one turn earlier at delta - 2 pi; the two pieces of the
    intersection are those overlaps (both lengths are at most 2 pi, so no other copy can meet).
    """
    start_p, length_p = _arc(*p)
    start_q, length_q = _arc(*q)
    delta = np.mod(start_q - start_p, 2.0 * np.pi)
    k = _product_coefficients(p, q)
    clipped = 0.0
    for lo, hi in (
        (
            np.maximum(0.0, delta - 2.0 * np.pi),
            np.minimum(length_p, delta - 2.0 * np.pi + length_q),
        ),
        (delta, np.minimum(length_p, delta + length_q)),
    ):
        hi = np.maximum(hi, lo)  # an empty overlap contributes nothing
        clipped = clipped + _integral_between(k, start_p + lo, start_p + hi)
    return clipped, _integral_between(k, start_p, start_p + length_p)


# ---------------------------------------------------------------------------------------------
# The integral over the visible cap


@functools.lru_cache(maxsize=8)
def _gauss_nodes(nodes):
    """Gauss-Legendre nodes and weights on [0, 1] (cached: computing them costs 0.3 ms)."""
    x, w = np.polynomial.legendre.leggauss(int(nodes))
    t, weights = 0.5 * (x + 1.0), 0.5 * w
    t.setflags(write=False)
    weights.setflags(write=False)
    return t, weights


def _ring_frame(r, sun):
    """Zenith ``p`` (unit position), ``e1`` horizontal toward the Sun's azimuth, ``e2 = p x e1``."""
    p = r / norm(r)[..., None]
    horizontal = sun - np.sum(sun * p, axis=-1, keepdims=True) * p
    # With the Sun at the zenith or nadir any horizontal axis will do: y x p (x when p is z).
    fallback = np.cross(np.where(np.abs(p[..., 1:2]) < 0.9, [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]), p)
    small = norm(horizontal) < 1e-12
    horizontal = np.where(small[..., None], fallback, horizontal)
    # A second projection: with the Sun near the zenith the first leaves a part along p of
    # 1e-16 / |horizontal| (Gram-Schmidt "twice is enough", Giraud et al., Numer. Math. 101, 2005).
    horizontal = horizontal - np.sum(horizontal * p, axis=-1, keepdims=True) * p
    e1 = horizontal / norm(horizontal)[..., None]
    return p, e1, np.cross(p, e1)


def _cap_integrals(r, sun, normals_eci, *, nodes, lit_everywhere=False):
    """The cap integrals of K normals n at N epochs: ``(clipped, unclipped)``, each (N, K).

    ``clipped = (1/pi) integral of max(0, m . s) max(0, n . u) dOmega`` (a face's albedo reading
    per unit albedo) and ``unclipped = (1/pi) integral of max(0, m . s) (n . u) dOmega`` (the
    albedo vector's component along n). ``r`` (N, 3), ``sun`` (N, 3) unit, ``normals_eci``
    (N, K, 3). ``lit_everywhere`` replaces max(0, m . s) by 1: the view factors.
    """
    R = EARTH_RADIUS_KM
    p_hat, e1, e2 = _ring_frame(r, sun)
    f_p, f_1, f_2 = (np.einsum("nkj,nj->nk", normals_eci, e) for e in (p_hat, e1, e2))
    # Per-epoch scalars broadcast against the K normals, shape (N, K).
    s_p, s_1, s_2, r_k = (
        np.broadcast_to(x[:, None], f_p.shape)
        for x in (np.sum(sun * p_hat, -1), np.sum(sun * e1, -1), np.sum(sun * e2, -1), norm(r))
    )
    cap = horizon_angle_rad(r_k)  # lambda_0: the horizon seen from the satellite
    # Rings where the face's horizon plane (and the terminator) starts or stops cutting the ring.
    tilt = np.arccos(np.clip(np.abs(f_p), 0.0, 1.0))
    spread = np.arccos(np.clip(r_k * np.abs(f_p) / R, -1.0, 1.0))
    breaks = [tilt - spread, tilt + spread]
    if lit_everywhere:
        s_p, s_1, s_2 = np.ones_like(s_p), np.zeros_like(s_1), np.zeros_like(s_2)
    else:
        breaks.append(np.abs(0.5 * np.pi - np.arccos(np.clip(s_p, -1.0, 1.0))))
    # The integral runs over the nadir angle eta seen from the satellite (dOmega = sin(eta)
    # d(eta) d(phi)), which keeps the integrand smooth near nadir at low altitude; each ring's
    # central angle follows from the geometry (below).
    edges_lam = np.stack([np.zeros_like(cap), *(np.clip(b, 0.0, cap) for b in breaks), cap], -1)
    edges = np.sort(_nadir_angle(edges_lam, r_k[..., None]), axis=-1)
    t, w = _gauss_nodes(nodes)
    lo, hi = edges[..., :-1, None], edges[..., 1:, None]  # (N, K, pieces, 1)
    eta = lo + (hi - lo) * 0.5 * (1.0 - np.cos(np.pi * t))
    deta = (hi - lo) * 0.5 * np.pi * np.sin(np.pi * t) * w
    expand = (Ellipsis, None, None)
    r_e = r_k[expand]
    # The ground point sees the satellite at theta from its zenith, sin(theta) = (r/R) sin(eta),
    # and lambda = theta - eta. Without asin: near the limb asin(1 - x) loses half the digits.
    sin_eta, cos_eta = np.sin(eta), np.cos(eta)
    sin_t = r_e * sin_eta / R
    cos_t = np.sqrt(np.maximum((R - r_e * sin_eta) * (R + r_e * sin_eta), 0.0)) / R
    cos_l, sin_l = cos_t * cos_eta + sin_t * sin_eta, sin_t * cos_eta - cos_t * sin_eta
    if lit_everywhere:
        p = (np.ones_like(cos_l), np.zeros_like(cos_l), np.zeros_like(cos_l))
    else:
        p = (s_p[expand] * cos_l, s_1[expand] * sin_l, s_2[expand] * sin_l)
    q = (f_p[expand] * (R * cos_l - r_e), R * sin_l * f_1[expand], R * sin_l * f_2[expand])
    # n . u = Q / d, with d the distance from the satellite to the ring.
    weight = sin_eta / np.sqrt(R * R + r_e * r_e - 2.0 * R * r_e * cos_l) * deta / np.pi
    clipped, unclipped = _ring_integrals(p, q)
    return np.sum(clipped * weight, axis=(-2, -1)), np.sum(unclipped * weight, axis=(-2, -1))


def horizon_angle_rad(distance_km):
    """The central angle ``lambda_0 = acos(R / r)`` from the sub-satellite point to the horizon.

    ``distance_km``: the satellite's distance from the Earth's centre, ``r = |r|`` (any shape).
    The line of sight to a ground point ``R m`` at that angle grazes the sphere,
    ``(R m - r) . m = 0``: the visible cap is every point within ``lambda_0`` of the
    sub-satellite point (Larson & Wertz, "Space Mission Analysis and Design", 3rd ed., 1999,
    sec. 5.2, eq. (5-16): ``sin(rho) = cos(lambda_0) = R / r``, with ``rho`` the Earth's angular
    radius seen from the satellite).
    """
    return np.arccos(EARTH_RADIUS_KM / np.asarray(distance_km, dtype=float))


def _nadir_angle(lam, r_km):
    """The angle from nadir, seen from the satellite at ``r_km``, of the ring at ``lam``."""
    R = EARTH_RADIUS_KM
    return np.arctan2(R * np.sin(lam), r_km - R * np.cos(lam))


def _chunked(function, *arrays, chunk=CHUNK_EPOCHS):
    """``function`` over the first axis of ``arrays`` in chunks (bounded memory), concatenated."""
    n = arrays[0].shape[0]
    parts = [function(*(a[i : i + chunk] for a in arrays)) for i in range(0, max(n, 1), chunk)]
    return tuple(np.concatenate(p, axis=0) for p in zip(*parts, strict=True))


def _flat_geometry(r_eci_km, sun_eci, A_body_from_eci):
    """Checked inputs broadcast to one epoch axis: r (N, 3), unit sun (N, 3), A (N, 3, 3)."""
    r, sun = _check_geometry(r_eci_km, sun_eci)
    A = np.asarray(A_body_from_eci, dtype=float)
    shape = np.broadcast_shapes(r.shape[:-1], sun.shape[:-1], A.shape[:-2])
    flat = [
        np.broadcast_to(x, shape + x.shape[-k:]).reshape((-1,) + x.shape[-k:])
        for x, k in ((r, 1), (sun, 1), (A, 2))
    ]
    return shape, *flat


def face_albedo(
    r_eci_km,
    sun_eci,
    A_body_from_eci,
    *,
    albedo=EARTH_ALBEDO,
    face_normals_body=None,
    nodes=DEFAULT_NODES,
):
    """Albedo readings of the faces and the albedo vector, units of I_max: a :class:`FaceAlbedo`.

    ``r_eci_km`` (..., 3) geocentric position, ``sun_eci`` (..., 3) the direction to the Sun (any
    length; the Earth-to-Sun vector in km will do), ``A_body_from_eci`` (3, 3) or (..., 3, 3).
    ``face_normals_body`` (6, 3) or (..., 6, 3): the faces' outward normals, by default the ideal
    cube's :data:`~adcs_cli.core.sensors.FACE_NORMALS_BODY` (misaligned ones come from
    :mod:`~adcs_cli.core.sensor_errors`); the vector is always that of the ideal differenced cube.
    In the Earth's (cylindrical) shadow no lit ground is in view and everything is zero.
    """
    albedo = check_albedo(albedo)
    shape, r, sun, A = _flat_geometry(r_eci_km, sun_eci, A_body_from_eci)
    axes_eci = A  # row i of A_body_from_eci is body axis i written in ECI

    def per_chunk(r, sun, axes_eci):
        plus, along = _cap_integrals(r, sun, axes_eci, nodes=nodes)
        # The -axis face sees max(0, -n . u) = max(0, n . u) - n . u: no second integral.
        return np.stack([plus, plus - along], axis=-1).reshape(-1, 6), along

    readings, vector_body = _chunked(per_chunk, r, sun, axes_eci)
    if face_normals_body is not None:
        normals = np.asarray(face_normals_body, dtype=float)
        normals = np.broadcast_to(normals, shape + normals.shape[-2:]).reshape(-1, 6, 3)
        normals_eci = np.einsum("nji,nkj->nki", A, normals)
        readings = _chunked(
            lambda r, sun, n: _cap_integrals(r, sun, n, nodes=nodes)[:1], r, sun, normals_eci
        )[0]
    vector_eci = np.einsum("nji,nj->ni", A, vector_body)
    return FaceAlbedo(
        (albedo * readings).reshape(shape + (6,)),
        (albedo * vector_body).reshape(shape + (3,)),
        (albedo * vector_eci).reshape(shape + (3,)),
    )


def earth_view_factors(r_eci_km, normals_eci):
    """View factor of the Earth from plates of outward normals ``normals_eci`` (..., K, 3).

    ``F = (1/pi) integral over the Earth's disc of max(0, n . u) dOmega``: the share of a
    Lambertian plate's field of view that the Earth fills, weighted by the cosine. A plate
    facing nadir has ``F = (R / (R + h))^2`` (:func:`view_factor`). This is the albedo reading
    per unit albedo with the whole visible cap lit at normal incidence.
    """
    normals = np.asarray(normals_eci, dtype=float)
    r = np.asarray(r_eci_km, dtype=float)
    shape = np.broadcast_shapes(r.shape[:-1], normals.shape[:-2])
    r, _ = _check_geometry(np.broadcast_to(r, shape + (3,)).reshape(-1, 3), [0.0, 0.0, 1.0])
    k = normals.shape[-2]
    normals = np.broadcast_to(normals, shape + (k, 3)).reshape(-1, k, 3)
    factors = _chunked(
        lambda r, n: _cap_integrals(r, r, n, nodes=DEFAULT_NODES, lit_everywhere=True)[:1],
        r,
        normals,
    )[0]
    return factors.reshape(shape + (k,))


def view_factor(alt_km):
    """View factor of the Earth from a face looking straight down: ``(R / (R + h))^2``.

    The share of a cosine-weighted hemisphere that the Earth's disc fills (a differential plate
    facing a sphere, in Howell's "A Catalog of Radiation Heat Transfer Configuration Factors"):
    the nadir face's albedo reading per unit albedo if all the ground in view were lit head-on.
    """
    return (EARTH_RADIUS_KM / (EARTH_RADIUS_KM + np.asarray(alt_km, dtype=float))) ** 2


def sun_tilt_deg(sun_body_unit, albedo_vector_body):
    """The angle between the true Sun ``s`` and the eqs. (13)-(17) estimate ``s + a_vec``, deg."""
    s = np.asarray(sun_body_unit, dtype=float)
    return angle_deg(s, s + np.asarray(albedo_vector_body, dtype=float))


# ---------------------------------------------------------------------------------------------
# The ground that the integral covers: the visible cap and its sunlit part (for drawing)


class SunlitCap(NamedTuple):
    """The visible cap and its sunlit part at N epochs, as unit vectors from the Earth's centre.

    The points are directions ``m`` (a ground point is ``R m``) in the frame of the inputs.
    ``J`` points around the horizon and along the terminator, ``J`` strands of ``K + 1`` points
    across the sunlit part.
    """

    horizon_rad: np.ndarray  # (...,) lambda_0, the cap's angular radius at the Earth's centre
    horizon: np.ndarray  # (..., J, 3) the horizon circle: the visible cap's edge
    lit: np.ndarray  # (..., J, K + 1, 3) strands across the sunlit part, inner edge to horizon
    terminator: np.ndarray  # (..., J, 3) the terminator's arc inside the cap (m . s = 0)
    terminator_in_view: np.ndarray  # (...,) bool: the terminator crosses the cap
    lit_fraction: np.ndarray  # (...,) the sunlit share of the cap's area


def sunlit_cap(r_eci_km, sun_eci, *, azimuths=72, rings=8):
    """The ground the albedo integral covers: the visible cap and its sunlit part (SunlitCap).

    ``r_eci_km`` (..., 3) geocentric position, ``sun_eci`` (..., 3) the direction to the Sun
    (parallel light, as in :func:`face_albedo`). In the frame of the integral (zenith ``p``,
    ``e1`` toward the Sun's azimuth, ``e2 = p x e1``; the Sun ``s = s_p p + s_h e1``), the
    ground point at central angle ``lambda`` and azimuth ``phi`` is ``m = cos(lambda) p +
    sin(lambda) (cos(phi) e1 + sin(phi) e2)``:

    - the visible cap is ``lambda <= lambda_0`` (:func:`horizon_angle_rad`), its edge the
      horizon circle;
    - the sunlit part is ``m . s > 0``, the Lambert factor ``max(0, m . s)`` of the integral;
    - the terminator ``m . s = 0`` is the great circle ``cos(theta) u + sin(theta) (s x u)``,
      ``u`` the unit part of ``p`` perpendicular to ``s``; its points in the cap are those with
      ``m . p = sqrt(1 - s_p^2) cos(theta) >= cos(lambda_0)``. When it crosses the cap it meets
      the horizon at the azimuths ``+-phi_h``, ``cos(phi_h) = -s_p cot(lambda_0) / s_h``, and
      the sunlit part is bounded by the horizon's arc ``|phi| <= phi_h`` and the terminator's
      arc between the same two corners.

    The sunlit part is the intersection of two caps (``lambda_0 < 90 deg`` and a hemisphere),
    so it is convex, and :attr:`SunlitCap.lit` covers it with strands (great-circle arcs)
    between its two boundary arcs, both run from one corner to the other: all of them inside,
    none crossing another. With the whole cap lit, the strands run from nadir to the horizon;
    with none of it, they are one point (the horizon toward the Sun). ``lit_fraction`` does not
    depend on the sampling (:func:`_lit_share`).
    """
    r, sun = _check_geometry(r_eci_km, sun_eci)
    p, e1, e2 = _ring_frame(r, sun)
    cap = horizon_angle_rad(norm(r))[..., None]  # (..., 1)
    s_p = np.sum(sun * p, axis=-1, keepdims=True)
    # >= 0: e1 points to the Sun's azimuth (or is any horizontal axis, the Sun at the zenith)
    s_h = np.maximum(np.sum(sun * e1, axis=-1, keepdims=True), 0.0)
    # phi_h = acos(X / Y), written without a division: 0 with no lit horizon (X >= Y), pi with
    # all of it (X <= -Y).
    x, y = -s_p * np.cos(cap), s_h * np.sin(cap)
    phi_h = np.arctan2(np.sqrt(np.maximum(y * y - x * x, 0.0)), x)  # (..., 1)
    n, u = int(azimuths), np.linspace(0.0, 1.0, int(rings) + 1)[:, None]
    terminator, in_view = _terminator_in_cap(p, e1, sun, s_p, cap, n)
    crossed = in_view[..., None, None]
    # The strands' outer ends: the lit horizon from corner to corner, or all round. Their inner
    # ends: the terminator between the same corners, or nadir.
    phi = np.where(
        crossed[..., 0],
        phi_h * np.linspace(-1.0, 1.0, n),
        np.linspace(-np.pi, np.pi, n, endpoint=False),
    )
    outer = _on_horizon(p, e1, e2, cap, phi)  # (..., J, 3)
    inner = np.where(crossed, terminator, p[..., None, :])
    # No lit ground in view: every point at the horizon's point toward the Sun.
    dark = (~in_view & (s_p[..., 0] <= 0.0))[..., None, None]
    toward_sun = (np.cos(cap) * p + np.sin(cap) * e1)[..., None, :]
    inner, outer = np.where(dark, toward_sun, inner), np.where(dark, toward_sun, outer)
    # Each strand is the great-circle arc between its ends (normalised chords lie on it; their
    # lengths are between cos(lambda_0) and 1, so the plain square root is exact).
    chord = (1.0 - u) * inner[..., None, :] + u * outer[..., None, :]  # (..., J, K + 1, 3)
    lit = chord / np.sqrt(np.einsum("...i,...i->...", chord, chord))[..., None]
    horizon = _on_horizon(p, e1, e2, cap, np.linspace(0.0, 2.0 * np.pi, n, endpoint=False))
    share = _lit_share(s_p[..., 0], s_h[..., 0], cap[..., 0])
    return SunlitCap(cap[..., 0], horizon, lit, terminator, in_view, share)


def _on_horizon(p, e1, e2, cap, phi):
    """Points of the horizon circle at the azimuths ``phi`` (..., J): (..., J, 3)."""
    across = np.cos(phi)[..., None] * e1[..., None, :] + np.sin(phi)[..., None] * e2[..., None, :]
    return np.cos(cap)[..., None] * p[..., None, :] + np.sin(cap)[..., None] * across


def _lit_share(s_p, s_h, cap, nodes=DEFAULT_NODES):
    """The sunlit share of the cap's area: the lit arc of each ring (:func:`_arc`), integrated
    over the rings ``integral of sin(lambda) L(lambda) / (2 pi) d(lambda) / (1 - cos(lambda_0))``.

    Split where the terminator starts to cut the rings, ``lambda = |asin(s_p)|``, with the
    substitution of :func:`_cap_integrals` for its square-root corner: 1e-7 of the cap.
    """
    onset = np.minimum(np.abs(np.arcsin(np.clip(s_p, -1.0, 1.0))), cap)
    edges = np.stack([np.zeros_like(cap), onset, cap], axis=-1)[..., None]
    lo, hi = edges[..., :-1, :], edges[..., 1:, :]  # (..., 2 pieces, 1)
    t, w = _gauss_nodes(nodes)
    lam = lo + (hi - lo) * 0.5 * (1.0 - np.cos(np.pi * t))
    dlam = (hi - lo) * 0.5 * np.pi * np.sin(np.pi * t) * w
    expand = (Ellipsis, None, None)
    _, length = _arc(s_p[expand] * np.cos(lam), s_h[expand] * np.sin(lam), np.zeros_like(lam))
    area = np.sum(np.sin(lam) * length / (2.0 * np.pi) * dlam, axis=(-2, -1))
    return area / (1.0 - np.cos(cap))


def _terminator_in_cap(p, e1, sun, s_p, cap, samples):
    """The terminator's arc inside the cap (see :func:`sunlit_cap`): (..., M, 3) and in view.

    The arc runs from the corner at ``-phi_h`` to the one at ``+phi_h``: ``s x u = -e2``, so
    ``theta`` runs from ``+w`` to ``-w``.
    """
    perpendicular = p - s_p * sun
    size = norm(perpendicular)[..., None]  # sqrt(1 - s_p^2): cos of the arc's nearest approach
    # With the Sun at the zenith or nadir the terminator is the whole great circle 90 deg away,
    # outside any cap; e1 (horizontal) is one of its points.
    u = np.where(size > 1e-12, perpendicular / np.maximum(size, 1e-300), e1)
    v = np.cross(sun, u)
    ratio = np.cos(cap) / np.maximum(size, 1e-300)
    half_width = np.arccos(np.clip(ratio, -1.0, 1.0))  # 0 when it does not reach the cap
    theta = half_width * np.linspace(1.0, -1.0, samples)  # (..., M)
    arc = np.cos(theta)[..., None] * u[..., None, :] + np.sin(theta)[..., None] * v[..., None, :]
    return arc, ratio[..., 0] < 1.0


# ---------------------------------------------------------------------------------------------
# The nadir geometry: altitude and the Sun's zenith angle at the sub-satellite point


def A_nadir_sun_from_eci(r_eci_km, sun_eci):
    """The nadir frame of the albedo examples: ``A_body_from_eci`` from a position and the Sun.

    Rows (the body axes in ECI): +Z = -r/|r| (nadir), +X the horizontal direction toward the
    Sun's azimuth (the Sun in the body x-z plane, on the +X side; along-track when the Sun is in
    the orbit plane ahead), +Y = Z x X. With the Sun at the zenith or nadir +X is any horizontal
    axis. Shapes (..., 3) -> (..., 3, 3).
    """
    r, sun = _check_geometry(r_eci_km, sun_eci)
    p_hat, e1, e2 = _ring_frame(r, sun)
    return np.stack([e1, -e2, -p_hat], axis=-2)


def nadir_geometry(*, alt_km, sun_zenith_deg):
    """A position, Sun direction and attitude for a satellite looking down (arrays over epochs).

    The satellite is above the ECI +z axis at ``alt_km``, the Sun in the ECI x-z plane, and the
    body frame is :func:`A_nadir_sun_from_eci`'s nadir frame (``A = diag(1, -1, -1)`` here), so
    the Sun's zenith angle Z at the sub-satellite point puts it at ``(sin Z, 0, -cos Z)`` in the
    body frame. Returns ``(r_eci_km, sun_eci_unit, A_body_from_eci)``.
    """
    alt, zenith = check_nadir_inputs(alt_km=alt_km, sun_zenith_deg=sun_zenith_deg)
    alt, zenith = np.broadcast_arrays(alt, zenith)
    z_rad = np.deg2rad(zenith)
    zero = np.zeros_like(alt)
    r = np.stack([zero, zero, EARTH_RADIUS_KM + alt], axis=-1)
    sun = np.stack([np.sin(z_rad), zero, np.cos(z_rad)], axis=-1)
    return r, sun, np.diag([1.0, -1.0, -1.0])


def sunlit(*, alt_km, sun_zenith_deg):
    """Outside the cylindrical shadow: Z below ``90 deg + acos(R / (R + h))``.

    That is also where the last of the lit ground drops below the satellite's horizon, so the
    albedo vanishes exactly where the direct Sun does (for a spherical Earth and parallel light).
    """
    alt = np.asarray(alt_km, dtype=float)
    horizon_deg = np.rad2deg(np.arccos(EARTH_RADIUS_KM / (EARTH_RADIUS_KM + alt)))
    return np.asarray(sun_zenith_deg, dtype=float) < 90.0 + horizon_deg


def nadir_albedo(*, alt_km, sun_zenith_deg, albedo=EARTH_ALBEDO, nodes=DEFAULT_NODES):
    """The albedo of :func:`nadir_geometry`: readings, vector, nadir face and tilt (NadirAlbedo)."""
    albedo = check_albedo(albedo)
    r, sun, A = nadir_geometry(alt_km=alt_km, sun_zenith_deg=sun_zenith_deg)
    alt = norm(r) - EARTH_RADIUS_KM
    zenith = np.rad2deg(np.arctan2(sun[..., 0], sun[..., 2]))
    faces = face_albedo(r, sun, A, albedo=albedo, nodes=nodes)
    sun_body = np.einsum("ij,...j->...i", A, sun)
    lit = sunlit(alt_km=alt, sun_zenith_deg=zenith)
    tilt = np.where(lit, sun_tilt_deg(sun_body, faces.vector_body), np.nan)
    return NadirAlbedo(
        alt_km=alt,
        sun_zenith_deg=zenith,
        albedo=albedo,
        sun_body_unit=sun_body,
        readings=faces.readings,
        vector_body=faces.vector_body,
        nadir_face=faces.readings[..., FACE_NAMES.index(NADIR_FACE)],
        view_factor=view_factor(alt),
        sunlit=lit,
        sun_tilt_deg=tilt,
    )


def worst_tilt(*, alt_km, albedo=EARTH_ALBEDO, grid_deg=0.5, tolerance_deg=1e-4):
    """The Sun zenith angle of the largest tilt at one altitude, and that tilt: a WorstTilt.

    The tilt does not depend on the Sun's azimuth or on the attitude (the albedo vector is
    attitude-free and ``s`` turns with it), so the zenith angle is the only free parameter.
    A grid over the sunlit range (``grid_deg`` apart) brackets the maximum; golden-section
    search then narrows it to ``tolerance_deg``. The tilt is smooth in Z except at the shadow
    edge, where it is zero, so the bracket cannot hold a second, higher peak.
    """
    alt, _ = check_nadir_inputs(alt_km=alt_km, sun_zenith_deg=0.0)
    alt = float(alt)
    edge_deg = 90.0 + float(np.rad2deg(np.arccos(EARTH_RADIUS_KM / (EARTH_RADIUS_KM + alt))))
    grid = np.linspace(0.0, edge_deg, int(np.ceil(edge_deg / grid_deg)) + 1)[:-1]

    def tilt(zenith_deg):
        return nadir_albedo(alt_km=alt, sun_zenith_deg=zenith_deg, albedo=albedo).sun_tilt_deg

    values = tilt(grid)
    k = int(np.nanargmax(values))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    golden = (np.sqrt(5.0) - 1.0) / 2.0
    while hi - lo > tolerance_deg:
        a, b = hi - golden * (hi - lo), lo + golden * (hi - lo)
        ta, tb = tilt(np.array([a, b]))
        lo, hi = (lo, b) if ta >= tb else (a, hi)
    best = 0.5 * (lo + hi)
    at_best = nadir_albedo(alt_km=alt, sun_zenith_deg=best, albedo=albedo)
    return WorstTilt(best, float(at_best.sun_tilt_deg), float(at_best.nadir_face))
