"""``adcs vectors``: the golden test vectors, their files, and whether they can be trusted.

- The files are the same bytes on every run, in every format combination.
- The JSON loads and carries what the spec asks (schema, command, version, references), and the
  C headers hold exactly the JSON's values (parsed back from the C text).
- The vectors reproduce from the core: every case's outputs are recomputed here from its inputs
  and compared; the time and TLE steps also against sgp4 and ERFA directly.
- The tolerances are real: the float32 recipe port (core/float32_port.py) meets every case's
  tolerance, the straight float32 port fails the steps it should, and each tolerance lies
  between the float32 analysis' measured error and the step's need.
- Bad input: an unknown step, an unwritable folder, a wrong format: one error line, exit 2,
  and no file left behind, even when writing fails half-way.
"""

import json
import re
import types
import warnings

import erfa
import numpy as np
import pytest
from typer.testing import CliRunner

from adcs_cli.cli import vectors as cli_vectors
from adcs_cli.cli.app import app
from adcs_cli.core import (
    attitude,
    determine,
    eclipse,
    frames,
    geodesy,
    golden,
    igrf,
    julian,
    propagate,
    sensors,
    sun,
    tle,
    wahba,
)
from adcs_cli.core import float32_analysis as fa
from adcs_cli.core import float32_port as port
from adcs_cli.core.julian import UtcJD
from adcs_cli.core.vectors import angle_deg
from tests.conftest import assert_input_error

F32, F64 = np.float32, np.float64


def _write(folder, *args):
    result = CliRunner().invoke(app, ["vectors", "--out", str(folder), *args])
    assert result.exit_code == 0, result.stdout + result.stderr
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    return _write(tmp_path_factory.mktemp("vectors"))


@pytest.fixture(scope="module")
def documents(written):
    return {
        name[: -len(".json")]: json.loads(data)
        for name, data in written.items()
        if name.endswith(".json")
    }


def _cases(documents, step):
    for case in documents[step]["cases"]:
        yield {**case["inputs"], **case["outputs"]}, case


# --- files, formats, determinism ----------------------------------------------------------------


def test_one_json_and_one_header_per_step(written):
    assert set(written) == {f"{s}.json" for s in golden.STEPS} | {
        f"adcs_vectors_{s}.h" for s in golden.STEPS
    }


def test_the_same_bytes_on_every_run_and_in_every_format(written, tmp_path):
    assert _write(tmp_path / "again") == written
    json_only = _write(tmp_path / "json", "--format", "json")
    c_only = _write(tmp_path / "c", "--format", "c", "--steps", "sgp4,julian")
    assert json_only == {k: v for k, v in written.items() if k.endswith(".json")}
    assert c_only == {k: written[k] for k in ("adcs_vectors_julian.h", "adcs_vectors_sgp4.h")}


def test_json_documents_carry_schema_command_version_and_references(documents):
    from adcs_cli import __version__

    for step, doc in documents.items():
        assert doc["schema"] == "adcs-golden-vectors" and doc["schema_version"] == 1
        assert doc["generated_by"] == f"adcs vectors --steps {step}"
        assert doc["package_version"] == __version__
        outputs = [f for f in doc["fields"] if f["role"] == "output"]
        assert outputs and all(f["reference"] for f in outputs), step
        assert all(re.search(r"tests/test_\w+\.py::\w+", f["reference"]) for f in outputs), (
            step
        )  # each reference names the test that checks it
        floats = {f["name"] for f in outputs if f["type"] == "float"}
        for case in doc["cases"]:
            assert set(case["tolerances"]) == floats, (step, case["name"])
            assert all(t >= 0 for t in case["tolerances"].values())
            assert case["tolerance_reason"] and case["comment"]


def test_every_test_named_as_a_reference_exists(documents):
    """A reference that names a test must name one that is there (renames break it)."""
    from pathlib import Path

    root = Path(__file__).parent.parent
    for doc in documents.values():
        for field in doc["fields"]:
            text = field.get("reference", "")
            for path, names in re.findall(
                r"(tests/test_\w+\.py)((?:::\w+(?:,? and |, |;? )?)+)", text
            ):
                source = (root / path).read_text()
                for name in re.findall(r"::(\w+)", names):
                    assert f"def {name}(" in source, (path, name)
            for name in re.findall(r"(?<!\w)::(\w+)", text):  # "::test_x" after a path
                assert any(
                    f"def {name}(" in p.read_text() for p in (root / "tests").glob("test_*.py")
                ), name


def test_case_counts_and_the_cases_the_spec_asks_for(documents):
    names = {step: {c["name"] for c in doc["cases"]} for step, doc in documents.items()}
    assert all(len(n) >= 6 for n in names.values()), {k: len(v) for k, v in names.items()}
    assert {"thesis_example", "leap_day_2000", "century_1900_mar01"} <= names["julian"]
    assert {"north_pole", "south_pole", "tallinn_thesis", "tallinn_degree_1"} <= names["igrf"]
    assert {"separation_0_1", "separation_4_9", "sigma_5_1_deg"} <= names["svd"]
    assert {"x_180", "diagonal_180", "oblique_179_999"} <= names["a_to_q"]
    assert {"cylinder_inside_edge", "penumbra_outer_inside", "umbra_inner_edge"} <= names["eclipse"]
    assert {"iss_zarya", "alpha5_z9999", "signed_exponents", "epoch_year_57"} <= names["tle"]


def test_thesis_values(documents):
    julian_case = next(c for c in documents["julian"]["cases"] if c["name"] == "thesis_example")
    assert abs(julian_case["outputs"]["jd"] - 2458191.139583) < 0.5e-6
    iss = next(c for c in documents["tle"]["cases"] if c["name"] == "iss_zarya")
    assert iss["outputs"]["epoch_day"] == 264.51782528
    assert iss["outputs"]["bstar_per_earth_radius"] == -0.11606e-4  # '-11606-4'


# --- the C headers hold the JSON's values -------------------------------------------------------

_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|NAN|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?')


def _header_cases(text):
    """Per case, the list of (field, tokens) parsed back from the initialiser lines."""
    body = text[text.index("_cases[] = {") :]
    cases = []
    for block in re.findall(r"\n    \{\n(.*?)\n    \},", body, flags=re.S):
        fields = []
        for line in block.splitlines():
            value, field = re.fullmatch(r"\s+(.*?),? /\* (\w+) \*/", line).groups()
            fields.append((field, _TOKEN.findall(value)))
        cases.append(fields)
    return cases


def _token_value(token, kind):
    if token == "NAN":
        return None
    if token.startswith('"'):
        return json.loads(token)  # the C escapes used are JSON's too (\" and \\)
    if kind == "bool":
        return token == "1"
    return int(token) if kind == "int" else float(token)


def _flat(value):
    return [x for v in value for x in _flat(v)] if isinstance(value, list) else [value]


def test_headers_hold_exactly_the_json_values(written, documents):
    for step, doc in documents.items():
        header = _header_cases(written[f"adcs_vectors_{step}.h"].decode("ascii"))
        kinds = {f["name"]: f["type"] for f in doc["fields"]}
        assert len(header) == len(doc["cases"]), step
        for fields, case in zip(header, doc["cases"], strict=True):
            values = {**case["inputs"], **case["outputs"]}
            expected = [("name", [case["name"]])]
            expected += [(f["name"], _flat(values[f["name"]])) for f in doc["fields"]]
            expected += [(f"tol_{k}", [v]) for k, v in case["tolerances"].items()]
            expected += [("tolerance_reason", [case["tolerance_reason"]])]
            parsed = [
                (
                    name,
                    [
                        _token_value(
                            t, kinds.get(name, "float" if name.startswith("tol_") else "str")
                        )
                        for t in tokens
                    ],
                )
                for name, tokens in fields
            ]
            assert parsed == expected, (step, case["name"])


def test_headers_are_c99_with_guards_and_static_const_arrays(written):
    for step in golden.STEPS:
        text = written[f"adcs_vectors_{step}.h"].decode("ascii")
        guard = f"ADCS_VECTORS_{step.upper()}_H"
        assert f"#ifndef {guard}\n#define {guard}" in text and text.endswith(
            f"#endif /* {guard} */\n"
        )
        assert f"static const adcs_{step}_case adcs_{step}_cases[] = {{" in text
        assert "//" not in text.replace("://", "")  # C99 allows // comments; these use /* */


# --- the vectors reproduce from the core --------------------------------------------------------


def _close(ours, expected, scale=1.0):
    """float64 equality to rounding: the same core code run again on the stored inputs."""
    ours, expected = np.asarray(ours, dtype=float), np.asarray(expected, dtype=float)
    np.testing.assert_allclose(ours, expected, rtol=1e-13, atol=1e-13 * scale)


def test_julian_vectors_against_jday(documents):
    """The two-part time equals sgp4's jday (valid 1900-2100), and ERFA to 1e-8 d."""
    from sgp4.api import jday

    for v, _ in _cases(documents, "julian"):
        args = (v["year"], v["month"], v["day"], v["hour"], v["minute"], v["second"])
        assert int(julian.julian_day_number(*args[:3])) == v["jdn"]
        _close(julian.julian_date(*args), v["jd"], scale=1e7)
        if 1900 < v["year"] < 2100:
            assert jday(*args) == (v["jd_day"], v["jd_fraction"])
        d1, d2 = erfa.dtf2d("", *args)
        assert abs((v["jd_day"] - d1) + (v["jd_fraction"] - d2)) < 1e-8
        assert (
            v["seconds_of_day"] == v["jd_fraction"] * 86400.0
            or abs(v["seconds_of_day"] / 86400.0 - v["jd_fraction"]) < 1e-16
        )


def test_sun_parallax_sunsensor_eclipse_reproduce(documents):
    for v, _ in _cases(documents, "sun"):
        jd = UtcJD(v["jd_day"], v["jd_fraction"])
        s_mod, s_j2000 = sun.sun_position(jd, frame="mod"), sun.sun_position(jd)
        _close(s_mod.unit, v["unit_mod"])
        _close(s_j2000.unit, v["unit_j2000"])
        _close(s_mod.ecliptic_longitude_deg, v["ecliptic_longitude_deg"], scale=360)
        _close(frames.precession_angles_rad(jd), v["precession_rad"])
        assert v["day_j2000"] == round(v["jd_day"] + 0.5) - 2451545
    for v, _ in _cases(documents, "parallax"):
        to_sun = np.subtract(v["sun_j2000_km"], v["r_sat_km"])
        _close(to_sun / np.linalg.norm(to_sun), v["unit"])
        _close(angle_deg(v["sun_j2000_km"], to_sun), v["parallax_deg"])
    for v, _ in _cases(documents, "sunsensor"):
        estimate = sensors.sun_vector_from_readings(v["readings"])
        _close(estimate.unit_body, v["unit_body"])
        assert bool(estimate.opposite_faces_lit) == v["opposite_faces_lit"]
    for v, _ in _cases(documents, "eclipse"):
        cyl, con = (
            eclipse.cylindrical(v["r_km"], v["sun_km"]),
            eclipse.conical(v["r_km"], v["sun_km"]),
        )
        _close(cyl.d_km, v["d_km"], scale=1e4)
        _close(con.illumination, v["illumination"])
        assert (bool(cyl.in_eclipse), str(con.shadow)) == (v["in_eclipse_cylindrical"], v["shadow"])


def test_tle_vectors_against_sgp4(documents):
    from sgp4.api import Satrec

    for v, _ in _cases(documents, "tle"):
        (es,) = tle.parse_tle_text(f"{v['line1']}\n{v['line2']}\n")
        satrec = Satrec.twoline2rv(v["line1"], v["line2"])
        assert es.satnum == v["satnum"] == satrec.satnum
        assert (
            (tle.checksum(v["line1"]), tle.checksum(v["line2"]))
            == (int(v["line1"][68]), int(v["line2"][68]))
            == (v["checksum_line1"], v["checksum_line2"])
        )
        assert v["epoch_jd_day"] == satrec.jdsatepoch
        assert abs(v["epoch_jd_fraction"] - satrec.jdsatepochF) < 1e-9  # 86 us: 8 decimals
        assert v["epoch_day_int"] + v["epoch_day_fraction"] == pytest.approx(
            v["epoch_day"], abs=1e-12
        )
        assert v["inclination_deg"] == es.inclination_deg
        _close(es.semi_major_axis_km, v["semi_major_axis_km"], scale=1e4)


def test_sgp4_vectors_reproduce(documents):
    for v, _ in _cases(documents, "sgp4"):
        propagator = propagate.Propagator(v["line1"], v["line2"])
        teme = propagator.teme(v["jd_day"], jd_fraction=v["jd_fraction"], warn_stale=False)
        np.testing.assert_array_equal(teme.r_km, v["r_teme_km"])  # sgp4 itself: bit for bit
        for frame in ("mod", "j2000", "ecef"):
            _close(propagate.to_frame(teme, frame).r_km, v[f"r_{frame}_km"], scale=1e4)
        jd = UtcJD(v["jd_day"], v["jd_fraction"])
        _close(frames.gmst82_rad(jd), v["gmst_rad"])
        assert abs(v["minutes_since_epoch"] - teme.minutes_since_epoch) < 1e-9


def test_igrf_and_magnetometer_vectors_reproduce(documents):
    for v, _ in _cases(documents, "igrf"):
        year = igrf.decimal_year_from_jd(UtcJD(v["jd_day"], v["jd_fraction"]))
        _close(year, v["decimal_year"], scale=2030)
        position = dict(lat_deg=v["lat_deg"], lon_deg=v["lon_deg"], alt_km=v["alt_km"])
        ned = igrf.field_ned(**position, decimal_year=year, degree=v["degree"])
        _close(ned, v["b_ned_nT"], scale=1e5)
        r = geodesy.ecef_from_geodetic(**position)
        _close(igrf.field_ecef(r, decimal_year=year, degree=v["degree"]), v["b_ecef_nT"], scale=1e5)
    for v, _ in _cases(documents, "magnetometer"):
        reading = sensors.magnetometer_reading(
            v["A_body_from_eci"], v["b_eci_nT"], noise_sigma_nT=0.0, bias_body_nT=v["bias_body_nT"]
        )
        _close(reading, v["b_measured_nT"], scale=1e5)
        np.testing.assert_array_equal(
            np.round(reading / sensors.HMC5983_LSB_NT).astype(int), v["counts"]
        )


def test_svd_a_to_q_and_chain_vectors_reproduce(documents):
    for v, _ in _cases(documents, "svd"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            sol = wahba.solve_sun_mag(
                sun_body=v["sun_body"],
                sun_eci=v["sun_eci"],
                mag_body=v["mag_body"],
                mag_eci=v["mag_eci"],
                sigma_sun_rad=v["sigma_sun_rad"],
                sigma_mag_rad=v["sigma_mag_rad"],
            )
        _close(sol.q_xyzw, v["q_xyzw"])
        _close(
            sol.covariance_rad2, v["covariance_rad2"], scale=np.max(np.abs(v["covariance_rad2"]))
        )
        assert (bool(sol.trusted), str(sol.trust_reason)) == (v["trusted"], v["trust_reason"])
    for v, _ in _cases(documents, "a_to_q"):
        _close(attitude.q_from_A(v["A_body_from_eci"]), v["q_xyzw"])
    for v, _ in _cases(documents, "chain"):
        chain = _core_chain(v)
        _close(chain.r_j2000_km[0], v["r_j2000_km"], scale=1e4)
        _close(chain.mag_body_nT[0], v["mag_body_nT"], scale=1e5)
        _close(chain.sun_readings[0], v["sun_readings"])
        if v["q_est_xyzw"] == [None] * 4:  # no Sun in the umbra: null, never a fake zero
            assert not chain.lit[0] and v["trust_reason"] == "eclipse"
        else:
            _close(chain.q_est_xyzw[0], v["q_est_xyzw"])


def _core_chain(v):
    propagator = propagate.Propagator(v["line1"], v["line2"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return determine.run_chain(
            propagator,
            UtcJD(v["jd_day"], v["jd_fraction"]).reshape(1),
            A_true_body_from_eci=attitude.A_from_q(v["q_true_xyzw"]),
            rng=golden._NoNoise(),
            eclipse_model="conical",
        )


# --- the tolerances: a float32 recipe port meets them, a straight port does not -----------------


def _within(ours, expected, tolerance, *, angle=False, sign_free=False):
    ours, expected = np.asarray(ours, dtype=F64), np.asarray(expected, dtype=F64)
    error = np.abs(ours - expected)
    if angle:
        error = np.minimum(error % 360.0, 360.0 - error % 360.0)
    if sign_free:
        error = np.minimum(error.max(), np.abs(ours + expected).max())
    return bool(np.all(error <= tolerance))


def _split(v):
    return port.SplitTime(np.int32(v["day_j2000"]), F32(v["seconds_of_day"]))


def _recipe_julian(v):
    t = port.split_time(
        v["year"], v["month"], v["day"], v["hour"], v["minute"], v["second"], dtype=F32
    )
    single = (v["year"], v["month"], v["day"], v["hour"], v["minute"], v["second"])
    return {
        "jd_day": F32(int(t.day) + 2451545) - F32(0.5),
        "jd_fraction": t.seconds / F32(86400.0),
        "seconds_of_day": t.seconds,
        "jd": port.julian_date_single(*single, dtype=F32),
        "jd2000": port.days_since_j2000_single(t, dtype=F32),
    }


def _port_sun(v, onboard=True):
    s = port.sun_almanac(_split(v), dtype=F32, onboard=onboard)
    return {
        "days_since_j2000": port.days_since_j2000_single(_split(v), dtype=F32),
        "mean_longitude_deg": s.mean_longitude_deg,
        "mean_anomaly_deg": s.mean_anomaly_deg,
        "ecliptic_longitude_deg": s.ecliptic_longitude_deg,
        "obliquity_deg": s.obliquity_deg,
        "distance_au": s.distance_au,
        "unit_mod": s.unit_mod,
        "precession_rad": port.precession_rad(
            port.days_since_j2000_single(_split(v), dtype=F32), dtype=F32
        ),
        "unit_j2000": s.unit_j2000,
    }


def _recipe_parallax(v):
    unit, parallax = port.sun_from_satellite(v["sun_j2000_km"], v["r_sat_km"], dtype=F32)
    to_sun = np.asarray(v["sun_j2000_km"], F32) - np.asarray(v["r_sat_km"], F32)
    return {
        "unit": unit,
        "distance_km": np.sqrt(to_sun @ to_sun),
        "parallax_deg": np.degrees(parallax),
    }


def _recipe_sunsensor(v):
    r = np.asarray(v["readings"], dtype=F32)
    return {"difference": r[0::2] - r[1::2], "unit_body": port.sun_from_readings(r, dtype=F32)}


def _port_eclipse(v, onboard=True):
    s = port.shadow(v["r_km"], v["sun_km"], dtype=F32, onboard=onboard)
    return {
        "theta_deg": np.degrees(s.theta_rad),
        "d_km": s.d_km,
        "illumination": s.illumination,
        "sun_radius_deg": np.degrees(s.sun_radius_rad),
        "earth_radius_deg": np.degrees(s.earth_radius_rad),
        "separation_deg": np.degrees(s.separation_rad),
        "in_eclipse_cylindrical": bool(s.in_cylinder),
        "in_eclipse_conical": bool(s.illumination < 1),
        "shadow": str(eclipse.shadow_name(s.illumination)),
    }


def _recipe_tle(v):
    # Each decimal field as strtof gives it (correctly rounded), the derived ones computed in float.
    out = {name: F32(value) for name, value in v.items() if isinstance(value, float)}
    out["period_min"] = F32(1440.0) / F32(v["mean_motion_rev_per_day"])
    (es,) = tle.parse_tle_text(f"{v['line1']}\n{v['line2']}\n")
    k = port.sgp4_init(port.elements_from_set(es, dtype=F32), dtype=F32)
    ao = (F32(tle.KE_WGS72_PER_MIN) / k["no"]) ** (F32(2.0) / F32(3.0))
    out["semi_major_axis_km"] = ao * F32(tle.EARTH_RADIUS_WGS72_KM)
    return out


def _port_sgp4(v, onboard=True):
    (es,) = tle.parse_tle_text(f"{v['line1']}\n{v['line2']}\n")
    propagator = propagate.Propagator(v["line1"], v["line2"])
    epoch_day = round(propagator.satrec.jdsatepoch + 0.5) - 2451545
    epoch_seconds = propagator.satrec.jdsatepochF * 86400.0
    t = _split(v)
    if onboard:
        k = port.sgp4_init(port.elements_from_set(es, dtype=F64), dtype=F64)
        t_min = (v["day_j2000"] - epoch_day) * 1440.0 + (float(t.seconds) - epoch_seconds) / 60.0
        r, vel = port.sgp4_teme(k, np.array(t_min), dtype=F32, secular_dtype=F64)
        gmst = port.gmst_rad_onboard(t, dtype=F32)
    else:
        k = port.sgp4_init(port.elements_from_set(es, dtype=F32), dtype=F32)
        t_min = F32(v["day_j2000"] - epoch_day) * F32(1440.0) + (
            t.seconds - F32(epoch_seconds)
        ) / F32(60.0)
        r, vel = port.sgp4_teme(k, np.array(t_min), dtype=F32)
        gmst = port.gmst_rad(t, dtype=F32)
    n = port.days_since_j2000_single(t, dtype=F32)
    A = port.A_j2000_from_teme(n, dtype=F32)
    r_j2000 = A @ r
    zeta, z, theta = port.precession_rad(n, dtype=F32)
    P = port._rot(2, -z, F32) @ port._rot(1, theta, F32) @ port._rot(2, -zeta, F32)
    r_ecef = port.ecef_from_teme(r, gmst, dtype=F32)
    omega = F32(frames.EARTH_ROTATION_RAD_S)
    v_ecef = port.ecef_from_teme(vel, gmst, dtype=F32) - np.cross([0, 0, omega], r_ecef).astype(F32)
    return {
        "minutes_since_epoch": t_min,
        "r_teme_km": r,
        "v_teme_km_s": vel,
        "gmst_rad": gmst,
        "A_j2000_from_teme": A,
        "r_mod_km": P @ r_j2000,
        "r_j2000_km": r_j2000,
        "v_j2000_km_s": A @ vel,
        "r_ecef_km": r_ecef,
        "v_ecef_km_s": v_ecef,
    }


def _recipe_igrf(v):
    model = igrf.load_model()
    year = F32(v["decimal_year"])
    index = int(np.searchsorted(model.epochs_yr, v["decimal_year"], "right") - 1)
    index = min(index, len(model.epochs_yr) - 2)
    tables = port.igrf_tables(index, degree=v["degree"], dtype=F32)
    weight = (year - F32(model.epochs_yr[index])) / F32(5.0)
    rtp = port.igrf_rtp(
        tables,
        r_km=F32(v["r_km"]),
        colat_rad=np.radians(F32(v["colat_deg"])),
        lon_rad=np.radians(F32(v["lon_deg"])),
        weight=weight,
        dtype=F32,
    )
    return {
        "b_rtp_nT": np.array(rtp),
        "b_ecef_nT": port.igrf_ecef(tables, v["r_ecef_km"], weight=weight, dtype=F32),
    }


def _recipe_magnetometer(v):
    A, b, bias = (
        np.asarray(v[k], dtype=F32) for k in ("A_body_from_eci", "b_eci_nT", "bias_body_nT")
    )
    body = A @ b + bias
    rng = F32(sensors.HMC5983_RANGE_NT)
    counts = np.round(np.clip(body, -rng, rng) / F32(sensors.HMC5983_LSB_NT)).astype(int)
    return {
        "b_body_nT": body,
        "counts": counts,
        "b_measured_nT": counts * F32(sensors.HMC5983_LSB_NT),
    }


def _recipe_svd(v):
    b = np.stack([v["sun_body"], v["mag_body"]])
    r = np.stack([v["sun_eci"], v["mag_eci"]])
    s = port.svd_solve(b, r, np.array([v["sigma_sun_rad"], v["sigma_mag_rad"]]), dtype=F32)
    return {
        "A_body_from_eci": s.A_body_from_eci,
        "q_xyzw": s.q_xyzw,
        "singular_values": s.singular_values,
        "covariance_rad2": s.covariance_rad2,
        "sigma_max_deg": s.sigma_max_deg,
        "observation_angle_deg": s.observation_angle_deg,
        "trusted": bool(s.trusted),
    }


def _recipe_a_to_q(v):
    return {"q_xyzw": attitude.q_from_A(np.asarray(v["A_body_from_eci"], dtype=F32))}


def _recipe_chain(v):
    propagator = propagate.Propagator(v["line1"], v["line2"])
    now = fa.Instants(
        np.array([v["day_j2000"]]),
        np.array([v["seconds_of_day"]]),
        np.array([v["jd_day"] + v["jd_fraction"] - 2451545.0]),
    )
    epoch_day = round(propagator.satrec.jdsatepoch + 0.5) - 2451545
    epoch = fa.Instants(
        np.array(epoch_day), np.array(propagator.satrec.jdsatepochF * 86400.0), None
    )
    lit = v["q_est_xyzw"] != [None] * 4
    nan = float("nan")
    reference = types.SimpleNamespace(
        sun_readings=np.array([v["sun_readings"]]),
        mag_body_nT=np.array([v["mag_body_nT"]]),
        sigma_sun_rad=np.array([v["sigma_sun_rad"] if lit else nan]),
        sigma_mag_rad=np.array([v["sigma_mag_rad"]]),
        lit=np.array([lit]),
    )
    (es,) = tle.parse_tle_text(f"{v['line1']}\n{v['line2']}\n")
    q = fa.onboard_chain(es, now, epoch, reference, onboard=True)[0]
    return {"q_est_xyzw": q} if lit else {}


RECIPES = {
    "julian": _recipe_julian,
    "sun": _port_sun,
    "parallax": _recipe_parallax,
    "sunsensor": _recipe_sunsensor,
    "eclipse": _port_eclipse,
    "tle": _recipe_tle,
    "sgp4": _port_sgp4,
    "igrf": _recipe_igrf,
    "magnetometer": _recipe_magnetometer,
    "svd": _recipe_svd,
    "a_to_q": _recipe_a_to_q,
    "chain": _recipe_chain,
}
ANGLES = {"mean_longitude_deg", "mean_anomaly_deg", "ecliptic_longitude_deg"}
SIGN_FREE = {"q_xyzw", "q_est_xyzw"}


def _misses(documents, step, port_fn):
    """The (case, field) pairs where ``port_fn`` misses the case's tolerance."""
    misses = []
    for v, case in _cases(documents, step):
        for name, ours in port_fn(v).items():
            expected = v[name]
            if name in case["tolerances"]:
                ok = _within(
                    ours,
                    expected,
                    case["tolerances"][name],
                    angle=name in ANGLES,
                    sign_free=name in SIGN_FREE,
                )
            else:  # integers, flags, strings: equal
                ok = np.array_equal(np.asarray(ours), np.asarray(expected))
            if not ok:
                misses.append((case["name"], name))
    return misses


@pytest.mark.parametrize("step", golden.STEPS)
def test_the_float32_recipe_meets_every_tolerance(documents, step):
    assert _misses(documents, step, RECIPES[step]) == []


@pytest.mark.parametrize(
    ("step", "straight"),
    [
        ("sun", lambda v: _port_sun(v, onboard=False)),
        ("sgp4", lambda v: _port_sgp4(v, onboard=False)),
        ("eclipse", lambda v: _port_eclipse(v, onboard=False)),
    ],
)
def test_the_straight_float32_port_fails_these_vectors(documents, step, straight):
    """The tolerances are tight enough to catch the naive port: the vectors can fail."""
    misses = _misses(documents, step, straight)
    assert len(misses) >= 2, misses


@pytest.fixture(scope="module")
def analysis():
    return fa.analyse()


@pytest.mark.parametrize("key", [k for k, t in golden.TOLERANCES.items() if t.row])
def test_tolerances_cover_the_float32_analysis(analysis, key):
    """Each tolerance is at least twice what the analysis measured and at most the step's need."""
    tolerance = golden.TOLERANCES[key]
    step, variant = tolerance.row
    rows = [r for r in analysis.rows if (r.step, r.variant) == (step, variant)]
    assert rows, tolerance.row
    in_row_unit = tolerance.value * tolerance.to_row_unit
    assert max(r.error_max for r in rows) * 2 <= in_row_unit <= rows[0].need, key


# --- bad input ----------------------------------------------------------------------------------


def test_unknown_step_is_an_input_error_and_writes_nothing(run_cli, tmp_path):
    out = tmp_path / "v"
    assert_input_error(
        run_cli("vectors", "--out", out, "--steps", "julian,orbit"), "--steps", "orbit"
    )
    assert not out.exists()


@pytest.mark.parametrize("fmt", ["xml", "", "jsonc"])
def test_bad_format_is_an_input_error(run_cli, tmp_path, fmt):
    assert_input_error(run_cli("vectors", "--out", tmp_path / "v", "--format", fmt), "--format")
    assert not (tmp_path / "v").exists()


def test_a_folder_that_cannot_be_made_or_written(run_cli, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    assert_input_error(run_cli("vectors", "--out", blocker), "--out", "not a folder")
    assert_input_error(run_cli("vectors", "--out", blocker / "sub"), "--out", "cannot create")
    assert blocker.read_text() == "not a folder"


def test_a_write_failing_half_way_leaves_no_file(run_cli, tmp_path, monkeypatch):
    """The disk fills up at the fifth file: nothing at all is left, not even temporaries."""
    calls = []
    real_open = open

    def failing_open(path, *args, **kwargs):
        calls.append(path)
        if len(calls) == 5:
            raise OSError(28, "No space left on device")
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr(cli_vectors, "open", failing_open, raising=False)
    out = tmp_path / "v"
    assert_input_error(run_cli("vectors", "--out", out), "--out", "No space left on device")
    assert out.is_dir() and list(out.iterdir()) == []


def test_existing_files_are_replaced_whole(run_cli, tmp_path):
    out = tmp_path / "v"
    out.mkdir()
    (out / "julian.json").write_text("stale")
    result = run_cli("vectors", "--out", out, "--steps", "julian", "--format", "json", "--json")
    assert result.exit_code == 0, result.stderr
    assert json.loads((out / "julian.json").read_text())["step"] == "julian"
    assert result.json()["files"] == ["julian.json"] and result.json()["cases"] >= 6
