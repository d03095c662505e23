"""viz/glb.py: the textured Earth as GLB bytes, read back by an independent reader (trimesh)
and checked against the rules of the glTF 2.0 specification (sec. 4.4 and 3.6)."""

import io
import json
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adcs_viz import glb
from adcs_viz import scene as sc

# float32 positions and texture coordinates: a unit sphere's values are held to 6e-8.
FLOAT32_TOL = 1.2e-7


def _chunks(data):
    magic, version, length = struct.unpack("<4sII", data[:12])
    assert (magic, version, length) == (b"glTF", 2, len(data))
    chunks, at = [], 12
    while at < len(data):
        size, kind = struct.unpack("<II", data[at : at + 8])
        assert size % 4 == 0  # sec. 4.4.3: every chunk is padded to 4 bytes
        chunks.append((kind, data[at + 8 : at + 8 + size]))
        at += 8 + size
    assert at == len(data)
    return chunks


def _read_with_trimesh(data):
    trimesh = pytest.importorskip("trimesh")
    loaded = trimesh.load(io.BytesIO(data), file_type="glb", process=False)
    (mesh,) = loaded.geometry.values()
    return mesh


def test_the_earth_reads_back_as_written():
    vertices, faces, uv = sc.earth_geometry(n_lat=16, n_lon=32)
    mesh = _read_with_trimesh(sc.earth_glb(n_lat=16, n_lon=32))
    np.testing.assert_allclose(mesh.vertices, vertices, atol=FLOAT32_TOL)
    np.testing.assert_array_equal(mesh.faces, faces)
    # trimesh turns glTF's top-left texture origin back into OpenGL's (v = 0 at the bottom).
    np.testing.assert_allclose(mesh.visual.uv, uv, atol=FLOAT32_TOL)
    assert mesh.visual.material.baseColorTexture.size == (2048, 1024)


def test_the_layout_follows_the_specification():
    data = sc.earth_glb(n_lat=8, n_lon=16)
    (kind_json, text), (kind_bin, blob) = _chunks(data)
    assert (kind_json, kind_bin) == (glb.CHUNK_JSON, glb.CHUNK_BIN)
    document = json.loads(text)
    assert document["asset"]["version"] == "2.0"
    assert document["buffers"] == [{"byteLength": len(blob)}]
    for view in document["bufferViews"]:
        assert view["byteOffset"] % 4 == 0
        assert view["byteOffset"] + view["byteLength"] <= len(blob)
    position = document["accessors"][1]
    assert position["min"] == [-1.0, -1.0, -1.0] and position["max"] == [1.0, 1.0, 1.0]
    image = document["bufferViews"][document["images"][0]["bufferView"]]
    embedded = blob[image["byteOffset"] : image["byteOffset"] + image["byteLength"]]
    assert embedded == sc.EARTH_IMAGE.read_bytes()  # the JPEG as it is, not re-encoded


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(3, 40),
    seed=st.integers(0, 2**32 - 1),
)
def test_any_mesh_round_trips(n, seed):
    rng = np.random.default_rng(seed)
    vertices = rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-3, 3)
    faces = rng.integers(0, n, size=(2 * n, 3))
    uv = rng.uniform(0.0, 1.0, size=(n, 2))
    data = glb.textured_mesh(vertices, faces, uv, sc.EARTH_IMAGE.read_bytes())
    mesh = _read_with_trimesh(data)
    scale = np.max(np.abs(vertices))
    np.testing.assert_allclose(mesh.vertices, vertices, atol=6e-8 * scale)
    np.testing.assert_array_equal(mesh.faces, faces)
    np.testing.assert_allclose(mesh.visual.uv, uv, atol=FLOAT32_TOL)
