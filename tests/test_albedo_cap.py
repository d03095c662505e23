"""The ground the albedo integral covers (core.albedo.sunlit_cap): the visible cap bounded by the
horizon, and its sunlit part bounded by the terminator, as the viewer draws them.

References, none of them the module's construction:

* the horizon as a tangent line of sight: a ground point R m is on it when the line from the
  satellite grazes the sphere, (R m - r) . m = 0;
* the terminator as the great circle m . s = 0 (parallel sunlight, the Lambert factor);
* the sunlit share of the cap by Monte Carlo: points drawn uniformly over the cap's area
  (uniform in cos(lambda) and in azimuth), counted where m . s > 0;
* symmetry: with the Sun on the sub-satellite point's horizon exactly half the cap is lit.

Tolerances: 1e-12 for the constraints (unit vectors built from one sine and cosine each; float64
rounding of a few operations), 4 sigma of the Monte Carlo count for the share.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adcs_cli.core import albedo
from adcs_cli.core.errors import AdcsInputError

R = albedo.EARTH_RADIUS_KM
ROUNDING = 1e-12  # unit-vector constraints (cosines), see the module docstring


def nadir_case(alt_km, zenith_deg, azimuth_deg=30.0):
    """A satellite over a random-looking point, the Sun at ``zenith_deg`` from its zenith."""
    p = np.array([0.3, -0.5, 0.81])
    p /= np.linalg.norm(p)
    east = np.cross([0.0, 0.0, 1.0], p)
    east /= np.linalg.norm(east)
    north = np.cross(p, east)
    z, a = np.deg2rad(zenith_deg), np.deg2rad(azimuth_deg)
    sun = np.cos(z) * p + np.sin(z) * (np.cos(a) * north + np.sin(a) * east)
    return (R + alt_km) * p, sun


def monte_carlo_share(r_km, sun, n=400_000, seed=5):
    """The sunlit share of the cap from points spread uniformly over its area."""
    rng = np.random.default_rng(seed)
    p = r_km / np.linalg.norm(r_km)
    cos_cap = R / np.linalg.norm(r_km)
    b1 = np.cross(p, [1.0, 0.0, 0.0])
    b1 /= np.linalg.norm(b1)
    b2 = np.cross(p, b1)
    cos_l = rng.uniform(cos_cap, 1.0, n)  # uniform in area: d(area) = d(cos lambda) d(phi)
    phi = rng.uniform(0.0, 2.0 * np.pi, n)
    sin_l = np.sqrt(1.0 - cos_l**2)
    m = cos_l[:, None] * p + sin_l[:, None] * (
        np.cos(phi)[:, None] * b1 + np.sin(phi)[:, None] * b2
    )
    lit = m @ sun > 0.0
    return lit.mean(), np.sqrt(lit.mean() * (1.0 - lit.mean()) / n)


def check_cap(r_km, sun):
    """Every constraint of the drawn geometry, for one epoch."""
    cap = albedo.sunlit_cap(r_km, sun)
    s = sun / np.linalg.norm(sun)
    p = r_km / np.linalg.norm(r_km)
    cos_cap = R / np.linalg.norm(r_km)
    assert cap.horizon_rad == pytest.approx(np.arccos(cos_cap), abs=1e-15)
    # The horizon: the line of sight from the satellite to R m grazes the sphere.
    ground = R * cap.horizon
    grazing = np.einsum("ij,ij->i", ground - r_km, cap.horizon) / R
    np.testing.assert_allclose(grazing, 0.0, atol=ROUNDING * 10)  # km / km: a few 1e-12
    np.testing.assert_allclose(np.linalg.norm(cap.horizon, axis=-1), 1.0, atol=ROUNDING)
    # The sunlit part: every point sunlit and inside the cap.
    lit = cap.lit.reshape(-1, 3)
    np.testing.assert_allclose(np.linalg.norm(lit, axis=-1), 1.0, atol=ROUNDING)
    if cap.lit_fraction == 0.0:  # no lit ground in view: one point, a surface of no area
        np.testing.assert_allclose(lit, lit[:1].repeat(len(lit), axis=0), atol=ROUNDING)
        assert not cap.terminator_in_view or np.max(cap.terminator @ p) <= cos_cap + 1e-9
        return cap
    assert (lit @ s >= -ROUNDING).all()
    assert (lit @ p >= cos_cap - ROUNDING).all()
    # Each azimuth's interval ends on the part's boundary: at nadir or on the terminator (its
    # start), and on the horizon or the terminator (its end).
    first, last = cap.lit[:, 0], cap.lit[:, -1]
    at_nadir = np.abs(first @ p - 1.0) < ROUNDING
    on_terminator = np.abs(first @ s) < 1e-9
    assert (at_nadir | on_terminator).all()
    on_horizon = np.abs(last @ p - cos_cap) < 1e-9
    assert (on_horizon | (np.abs(last @ s) < 1e-9)).all()
    # The terminator's arc: on the great circle m . s = 0, inside the cap, ends on the horizon.
    if cap.terminator_in_view:
        arc = cap.terminator
        np.testing.assert_allclose(arc @ s, 0.0, atol=ROUNDING)
        np.testing.assert_allclose(np.linalg.norm(arc, axis=-1), 1.0, atol=ROUNDING)
        assert (arc @ p >= cos_cap - ROUNDING).all()
        np.testing.assert_allclose(arc[[0, -1]] @ p, cos_cap, atol=1e-9)
    return cap


@pytest.mark.parametrize("alt_km", [400.0, 800.0])
@pytest.mark.parametrize("zenith_deg", [0.0, 40.0, 80.0, 89.0, 90.0, 95.0, 105.0, 130.0, 180.0])
def test_the_cap_is_bounded_by_the_horizon_and_the_terminator(alt_km, zenith_deg):
    r_km, sun = nadir_case(alt_km, zenith_deg)
    cap = check_cap(r_km, sun)
    share, sigma = monte_carlo_share(r_km, sun)
    assert cap.lit_fraction == pytest.approx(share, abs=4.0 * sigma + 1e-9)


@settings(max_examples=40, deadline=None)
@given(
    alt_km=st.floats(150.0, 40_000.0),
    zenith_deg=st.floats(0.0, 180.0),
    azimuth_deg=st.floats(0.0, 360.0),
    sun_scale=st.floats(1e-3, 1.5e8),
)
def test_the_constraints_hold_for_any_geometry(alt_km, zenith_deg, azimuth_deg, sun_scale):
    r_km, sun = nadir_case(alt_km, zenith_deg, azimuth_deg)
    check_cap(r_km, sun * sun_scale)  # any length of the Sun vector: a direction


def test_half_the_cap_is_lit_with_the_sun_on_the_horizon_and_none_or_all_beyond():
    for alt_km in (300.0, 1000.0, 20_000.0):
        edge = np.rad2deg(albedo.horizon_angle_rad(R + alt_km))
        shares = [
            float(albedo.sunlit_cap(*nadir_case(alt_km, z)).lit_fraction)
            for z in (90.0, 90.0 - edge - 0.5, 90.0 + edge + 0.5)
        ]
        assert shares[0] == pytest.approx(0.5, abs=1e-9)
        assert shares[1] == pytest.approx(1.0, abs=1e-9)  # the quadrature: 1e-7 at worst
        assert shares[2] == pytest.approx(0.0, abs=1e-9)
        # The terminator reaches the cap exactly while the Sun is within the cap's angle of
        # the sub-satellite point's horizon.
        inside = albedo.sunlit_cap(*nadir_case(alt_km, 90.0 + 0.99 * edge))
        outside = albedo.sunlit_cap(*nadir_case(alt_km, 90.0 - 1.01 * edge))
        assert inside.terminator_in_view and not outside.terminator_in_view


def test_the_horizon_angle_is_the_published_one():
    # Larson & Wertz (SMAD, sec. 5.2): sin(rho) = cos(lambda_0) = R / (R + H). At 500 km the
    # Earth's angular radius rho is 68.0 deg, so lambda_0 = 22.0 deg.
    lam0 = np.rad2deg(albedo.horizon_angle_rad(R + 500.0))
    assert lam0 == pytest.approx(90.0 - np.rad2deg(np.arcsin(R / (R + 500.0))), abs=1e-12)
    assert lam0 == pytest.approx(22.0, abs=0.05)


def test_vectorised_over_epochs_like_one_at_a_time():
    cases = [nadir_case(alt, z) for alt, z in ((400.0, 20.0), (700.0, 93.0), (500.0, 150.0))]
    r = np.array([c[0] for c in cases])
    sun = np.array([c[1] for c in cases])
    batch = albedo.sunlit_cap(r, sun)
    assert batch.lit.shape == (3, 72, 9, 3) and batch.terminator.shape == (3, 72, 3)
    for i, (r_i, sun_i) in enumerate(cases):
        one = albedo.sunlit_cap(r_i, sun_i)
        for a, b in zip(one, batch, strict=True):
            np.testing.assert_allclose(np.asarray(b)[i], a, atol=1e-15)


def test_bad_geometry_is_refused():
    with pytest.raises(AdcsInputError, match="inside the Earth"):
        albedo.sunlit_cap([0.0, 0.0, R - 1.0], [1.0, 0.0, 0.0])
    with pytest.raises(AdcsInputError, match="zero"):
        albedo.sunlit_cap([0.0, 0.0, R + 400.0], [0.0, 0.0, 0.0])
