#!/usr/bin/env python3
"""Writes sphere-no-uv.gltf: a unit UV sphere (32 segments, 16 rings) with POSITION,
NORMAL and indices but no TEXCOORD_0, light grey, in one embedded buffer. rptam renders
it with automatic box charts; the README's chart-seam image uses it. Run once from the
repository root: python3 tests/data/generate_sphere.py"""
import base64, json, math, struct

SEGMENTS, RINGS = 32, 16
pos, nrm, idx = [], [], []
for r in range(RINGS + 1):
    theta = math.pi * r / RINGS
    for s in range(SEGMENTS + 1):
        phi = 2 * math.pi * s / SEGMENTS
        n = (math.sin(theta) * math.cos(phi), math.cos(theta), -math.sin(theta) * math.sin(phi))
        pos += n
        nrm += n
for r in range(RINGS):
    for s in range(SEGMENTS):
        a = r * (SEGMENTS + 1) + s
        b, c, d = a + 1, a + SEGMENTS + 2, a + SEGMENTS + 1
        idx += [a, c, b, a, d, c]
n = len(pos) // 3
binary = struct.pack(f"<{len(pos)}f", *pos) + struct.pack(f"<{len(nrm)}f", *nrm) + struct.pack(f"<{len(idx)}H", *idx)
doc = {
    "asset": {"version": "2.0", "generator": "rptam tests/data/generate_sphere.py"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0}],
    "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.85, 0.85, 0.85, 1]}}],
    "meshes": [{"name": "sphere", "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]}],
    "buffers": [{"byteLength": len(binary), "uri": "data:application/octet-stream;base64," + base64.b64encode(binary).decode()}],
    "bufferViews": [
        {"buffer": 0, "byteOffset": 0, "byteLength": 12 * n},
        {"buffer": 0, "byteOffset": 12 * n, "byteLength": 12 * n},
        {"buffer": 0, "byteOffset": 24 * n, "byteLength": 2 * len(idx)},
    ],
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": [-1, -1, -1], "max": [1, 1, 1]},
        {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"},
        {"bufferView": 2, "componentType": 5123, "count": len(idx), "type": "SCALAR"},
    ],
}
with open("tests/data/sphere-no-uv.gltf", "w") as f:
    json.dump(doc, f, separators=(",", ":"))
