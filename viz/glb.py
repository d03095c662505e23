"""A textured triangle mesh as binary glTF (GLB) bytes, for viser's ``add_glb``.

Written here rather than through a mesh library, whose import alone costs the viewer most of a
second at start-up. The layout follows the glTF 2.0 specification (Khronos Group, version
2.0.1, 2021):

- sec. 4.4, GLB: a 12-byte header (magic ``glTF``, version 2, total length), then a JSON chunk
  padded with spaces and a BIN chunk padded with zeros, each to a multiple of 4 bytes;
- sec. 3.6, buffers, buffer views and accessors: one buffer (the BIN chunk), one view per
  array, each starting at a multiple of 4; POSITION needs its ``min`` and ``max``;
- sec. 3.7.2, the mesh's primitive: triangles (mode 4) with POSITION, TEXCOORD_0 and indices;
- sec. 3.8, textures: an image stored in a buffer view with its MIME type; texture
  coordinates start at the image's top-left corner, so an OpenGL ``v`` (0 at the bottom)
  becomes ``1 - v``;
- sec. 3.9.2, material: pbrMetallicRoughness with the base colour texture.

No normals are written: three.js (viser's renderer) then shades the mesh from its faces.
"""

import json
import struct

import numpy as np

GLB_MAGIC = b"glTF"
GLB_VERSION = 2
CHUNK_JSON = 0x4E4F534A  # "JSON"
CHUNK_BIN = 0x004E4942  # "BIN\0"
FLOAT, UNSIGNED_INT = 5126, 5125  # accessor component types (sec. 3.6.2.2)
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963  # buffer view targets
TRIANGLES = 4


def _padded(data, fill):
    return data + fill * (-len(data) % 4)


def textured_mesh(vertices, faces, uv_opengl, image_bytes, *, mime_type="image/jpeg"):
    """GLB bytes of a mesh: ``vertices`` (N, 3), ``faces`` (M, 3) indices, ``uv_opengl`` (N, 2)
    with v = 0 at the image's bottom row, and the image file's bytes (embedded as they are)."""
    vertices = np.ascontiguousarray(vertices, dtype="<f4")
    faces = np.ascontiguousarray(faces, dtype="<u4")
    uv = np.asarray(uv_opengl, dtype=float)
    texcoord = np.ascontiguousarray(np.stack([uv[:, 0], 1.0 - uv[:, 1]], -1), dtype="<f4")
    arrays = [faces.tobytes(), vertices.tobytes(), texcoord.tobytes(), bytes(image_bytes)]
    targets = [ELEMENT_ARRAY_BUFFER, ARRAY_BUFFER, ARRAY_BUFFER, None]
    views, blob = [], b""
    for data, target in zip(arrays, targets, strict=True):
        view = {"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        views.append(view)
        blob += _padded(data, b"\0")
    document = {
        "asset": {"version": "2.0", "generator": "adcs viz/glb.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [
            {
                "primitives": [
                    {
                        "attributes": {"POSITION": 1, "TEXCOORD_0": 2},
                        "indices": 0,
                        "material": 0,
                        "mode": TRIANGLES,
                    }
                ]
            }
        ],
        "materials": [
            {
                "pbrMetallicRoughness": {
                    "baseColorTexture": {"index": 0},
                    "metallicFactor": 0.0,
                    "roughnessFactor": 1.0,
                }
            }
        ],
        "textures": [{"source": 0}],
        "images": [{"bufferView": 3, "mimeType": mime_type}],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": UNSIGNED_INT,
                "count": faces.size,
                "type": "SCALAR",
                "min": [int(faces.min())],
                "max": [int(faces.max())],
            },
            {
                "bufferView": 1,
                "componentType": FLOAT,
                "count": len(vertices),
                "type": "VEC3",
                "min": vertices.min(axis=0).tolist(),
                "max": vertices.max(axis=0).tolist(),
            },
            {"bufferView": 2, "componentType": FLOAT, "count": len(texcoord), "type": "VEC2"},
        ],  # fmt: skip
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob)}],
    }
    text = _padded(json.dumps(document, separators=(",", ":")).encode("ascii"), b" ")
    chunks = struct.pack("<II", len(text), CHUNK_JSON) + text
    chunks += struct.pack("<II", len(blob), CHUNK_BIN) + blob
    return GLB_MAGIC + struct.pack("<II", GLB_VERSION, 12 + len(chunks)) + chunks
