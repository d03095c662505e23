"""CLI contract of `adcs albedo`: the JSON keys and types, both forms, the text, bad input.

The numbers themselves are checked against independent references in tests/test_albedo.py;
here the command must report the core's values, and the two forms must agree.
"""

import numpy as np
import pytest

from adcs_cli.core import albedo
from adcs_cli.core.attitude import A_from_q
from tests.conftest import assert_input_error, help_examples

R = albedo.EARTH_RADIUS_KM


def is_vector(value):
    return isinstance(value, list) and len(value) == 3 and all(isinstance(x, float) for x in value)


def test_json_contract_keys_and_types(run_cli):
    result = run_cli("albedo", "--alt-km", "500", "--sun-zenith-deg", "40", "--json")
    assert result.exit_code == 0, result.stderr
    data = result.json()  # exactly one JSON object
    assert isinstance(data["albedo_nadir_face"], float)
    assert is_vector(data["albedo_vector_body"])
    assert isinstance(data["sun_tilt_deg"], float)
    core = albedo.nadir_albedo(alt_km=500.0, sun_zenith_deg=40.0)
    assert data["albedo_nadir_face"] == pytest.approx(float(core.nadir_face), abs=1e-15)
    np.testing.assert_allclose(data["albedo_vector_body"], core.vector_body, atol=1e-15)
    assert data["sun_tilt_deg"] == pytest.approx(float(core.sun_tilt_deg), abs=1e-12)
    assert data["albedo"] == 0.3 and data["nadir_face"] == "+Z" and data["sunlit"] is True
    worst = albedo.worst_tilt(alt_km=500.0)
    assert data["worst_tilt"]["sun_tilt_deg"] == pytest.approx(worst.sun_tilt_deg, abs=1e-12)


def test_albedo_option_scales_the_readings(run_cli):
    low = run_cli("albedo", "--alt-km", "500", "--sun-zenith-deg", "40", "--json").json()
    high = run_cli(
        "albedo", "--alt-km", "500", "--sun-zenith-deg", "40", "--albedo", "0.6", "--json"
    ).json()
    assert high["albedo_nadir_face"] == pytest.approx(2.0 * low["albedo_nadir_face"], rel=1e-12)


def test_in_the_shadow_the_tilt_is_null_not_zero(run_cli):
    data = run_cli("albedo", "--alt-km", "400", "--sun-zenith-deg", "120", "--json").json()
    assert data["sunlit"] is False
    assert data["sun_tilt_deg"] is None and data["sun_estimate_body"] is None
    assert data["albedo_nadir_face"] == 0.0


def test_full_geometry_in_the_nadir_frame_equals_the_nadir_form(run_cli):
    """r above the x axis, the Sun 40 deg from the zenith; no attitude: the nadir frame."""
    z = np.deg2rad(40.0)
    r = f"{R + 500.0!r},0,0"
    sun = f"{float(np.cos(z))!r},{float(np.sin(z))!r},0"
    full = run_cli("albedo", "--r-eci-km", r, "--sun-eci-km", sun, "--json").json()
    nadir = run_cli("albedo", "--alt-km", "500", "--sun-zenith-deg", "40", "--json").json()
    assert full["attitude"] == "nadir frame" and full["form"] == "geometry"
    assert full["sun_zenith_deg"] == pytest.approx(40.0, abs=1e-12)
    for key in ("albedo_nadir_face", "sun_tilt_deg"):
        assert full[key] == pytest.approx(nadir[key], abs=1e-9)
    np.testing.assert_allclose(full["albedo_vector_body"], nadir["albedo_vector_body"], atol=1e-9)


def test_full_geometry_with_an_attitude(run_cli):
    q = [0.1, -0.3, 0.2, 0.9]
    args = ["albedo", "--r-eci-km", "3000,-4500,4200", "--sun-eci-km", "0.5,-0.3,0.8"]
    data = run_cli(*args, "--q-xyzw", ",".join(map(str, q)), "--json").json()
    A = A_from_q(q)
    core = albedo.face_albedo([3000.0, -4500.0, 4200.0], [0.5, -0.3, 0.8], A)
    np.testing.assert_allclose(data["albedo_vector_body"], core.vector_body, atol=1e-15)
    np.testing.assert_allclose(data["A_body_from_eci"], A, atol=1e-15)
    # The tilt is the same at any attitude (the six-face cube): compare with Euler angles.
    other = run_cli(*args, "--euler-deg", "10,-20,30", "--json").json()
    assert other["sun_tilt_deg"] == pytest.approx(data["sun_tilt_deg"], abs=1e-6)
    assert other["albedo_nadir_face"] != pytest.approx(data["albedo_nadir_face"], abs=1e-3)


def test_teaching_text_shows_the_formula_the_steps_and_the_worst_case(run_cli):
    result = run_cli("albedo", "--alt-km", "500", "--sun-zenith-deg", "40")
    assert result.exit_code == 0, result.stderr
    text = result.stdout
    for fragment in (
        "Lambertian Earth, albedo 0.30",
        "(R/(R+h))^2 = 0.8599",
        "(a/pi) * integral of (m.s) max(0, n.u) dOmega",
        "nadir face (+Z): 0.19649 I_max",
        "d = s + a",
        "eqs. (13)-(17)",
        "angle(s, s + a) = 8.891 deg",
        "Worst case at 500 km: 8.89 deg, with the Sun 40.6 deg from the zenith",
        "tilts nothing",
    ):
        assert fragment.lower() in text.lower(), fragment
    assert max(len(line) for line in text.splitlines() if "─" not in line) <= 80


def test_teaching_text_in_the_shadow_and_for_a_full_geometry(run_cli):
    shadow = run_cli("albedo", "--alt-km", "400", "--sun-zenith-deg", "150").stdout
    assert "In the Earth's shadow" in shadow and "no Sun vector" in shadow
    full = run_cli("albedo", "--r-eci-km", "6878,0,0", "--sun-eci-km", "1,1,0").stdout
    full = " ".join(full.split())  # the paragraphs wrap at the terminal's width
    assert "45.00 deg from the zenith" in full and "Attitude: nadir frame" in full


def test_help_ends_with_examples(run_cli):
    result = run_cli("albedo", "--help")
    assert result.exit_code == 0
    assert help_examples(result.stdout)[0].startswith("adcs albedo --alt-km 500")


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["--alt-km", "500", "--sun-zenith-deg", "40", "--albedo", "1.2"], ["--albedo", "0 and 1"]),
        (["--alt-km", "500", "--sun-zenith-deg", "40", "--albedo", "-0.1"], ["--albedo"]),
        (["--alt-km", "-10", "--sun-zenith-deg", "40"], ["--alt-km", "altitude"]),
        (["--alt-km", "0", "--sun-zenith-deg", "40"], ["--alt-km"]),
        (["--alt-km", "500", "--sun-zenith-deg", "181"], ["--sun-zenith-deg", "0 and 180"]),
        (["--alt-km", "500", "--sun-zenith-deg", "-1"], ["--sun-zenith-deg"]),
        (["--alt-km", "nan", "--sun-zenith-deg", "10"], ["--alt-km"]),
        (["--alt-km", "500"], ["--sun-zenith-deg", "missing"]),
        (["--r-eci-km", "0,0,0", "--sun-eci-km", "1,0,0"], ["--r-eci-km", "zero"]),
        (["--r-eci-km", "7000,0,0", "--sun-eci-km", "0,0,0"], ["--sun-eci-km", "zero"]),
        (["--r-eci-km", "6000,0,0", "--sun-eci-km", "1,0,0"], ["--r-eci-km", "inside the Earth"]),
        (["--r-eci-km", "7e6,0,0", "--sun-eci-km", "1,0,0"], ["--r-eci-km", "metres"]),
        (["--r-eci-km", "7000,0", "--sun-eci-km", "1,0,0"], ["--r-eci-km", "three"]),
        (["--r-eci-km", "7000,0,0"], ["--sun-eci-km", "missing"]),
        (
            ["--r-eci-km", "7000,0,0", "--sun-eci-km", "1,0,0", "--q-xyzw", "0,0,0,0"],
            ["--q-xyzw", "zero quaternion"],
        ),
        (
            ["--r-eci-km", "7000,0,0", "--sun-eci-km", "1,0,0", "--q-xyzw", "0,0,0,1"]
            + ["--euler-deg", "1,2,3"],
            ["not both"],
        ),
        (["--alt-km", "500", "--sun-zenith-deg", "4", "--r-eci-km", "7000,0,0"], ["not both"]),
        (["--euler-deg", "1,2,3"], ["needs a geometry"]),
        ([], ["nothing to compute"]),
    ],
)
def test_bad_input_gives_one_error_line(run_cli, args, fragments):
    assert_input_error(run_cli("albedo", *args), *fragments)
    assert_input_error(run_cli("albedo", *args, "--json"), *fragments)
