#!/usr/bin/env python3
"""Writes tentacle.gltf: a tube 2 units tall (16 sides, 24 rings, radius 0.25 tapering
to 0.1) with POSITION, NORMAL, TEXCOORD_0 (u around, v up, in model units so that
strokes keep their size), skinned to a chain of four joints along +y (each vertex
weighted between the two joints nearest its height), and one animation "sway" that
bends each joint about z by up to 25 degrees and back over 4 seconds (LINEAR).
The README's animated GIF uses it. Run once from the repository root:
python3 tests/data/generate_tentacle.py"""
import base64, json, math, struct

SIDES, RINGS, HEIGHT = 16, 24, 2.0
JOINTS = 4
SEG = HEIGHT / (JOINTS - 1)
pos, nrm, uv, jnt, wgt, idx = [], [], [], [], [], []
for r in range(RINGS + 1):
    y = HEIGHT * r / RINGS
    radius = 0.25 - 0.15 * y / HEIGHT
    for s in range(SIDES + 1):
        a = 2 * math.pi * s / SIDES
        c, d = math.cos(a), math.sin(a)
        pos += [radius * c, y, -radius * d]
        # The taper tilts the normal up by atan(0.15 / HEIGHT).
        k = 0.15 / HEIGHT
        n = math.sqrt(1 + k * k)
        nrm += [c / n, k / n, -d / n]
        uv += [2 * math.pi * 0.25 * s / SIDES, y]
        f = min(y / SEG, JOINTS - 1 - 1e-9)
        j = int(f)
        t = f - j
        jnt += [j, j + 1, 0, 0]
        wgt += [1 - t, t, 0, 0]
for r in range(RINGS):
    for s in range(SIDES):
        a = r * (SIDES + 1) + s
        b, c, d = a + 1, a + SIDES + 2, a + SIDES + 1
        idx += [a, b, c, a, c, d]

times = [0.0, 1.0, 2.0, 3.0, 4.0]
def quat_z(deg):
    h = math.radians(deg) / 2
    return [0.0, 0.0, math.sin(h), math.cos(h)]
rotations = {j: [q for deg in (0, 25, 0, -25, 0) for q in quat_z(deg * (0.6 + 0.2 * j))] for j in (1, 2, 3)}

chunks, views, accessors = bytearray(), [], []
def add(data, fmt, component, count, kind, extra=None):
    while len(chunks) % 4:
        chunks.append(0)
    raw = struct.pack("<%d%s" % (len(data), fmt), *data)
    views.append({"buffer": 0, "byteOffset": len(chunks), "byteLength": len(raw)})
    chunks.extend(raw)
    acc = {"bufferView": len(views) - 1, "componentType": component, "count": count, "type": kind}
    acc.update(extra or {})
    accessors.append(acc)
    return len(accessors) - 1

n = len(pos) // 3
lo = [min(pos[k::3]) for k in range(3)]
hi = [max(pos[k::3]) for k in range(3)]
a_pos = add(pos, "f", 5126, n, "VEC3", {"min": lo, "max": hi})
a_nrm = add(nrm, "f", 5126, n, "VEC3")
a_uv = add(uv, "f", 5126, n, "VEC2")
a_jnt = add(jnt, "H", 5123, n, "VEC4")
a_wgt = add(wgt, "f", 5126, n, "VEC4")
a_idx = add(idx, "H", 5123, len(idx), "SCALAR")
ibm = []
for j in range(JOINTS):
    ibm += [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -j * SEG, 0, 1]
a_ibm = add(ibm, "f", 5126, JOINTS, "MAT4")
a_t = add(times, "f", 5126, len(times), "SCALAR", {"min": [times[0]], "max": [times[-1]]})
a_rot = {j: add(rotations[j], "f", 5126, len(times), "VEC4") for j in (1, 2, 3)}

# Node 0: the mesh; nodes 1..4: the joint chain (1 at the root, each next one SEG up).
nodes = [{"name": "tentacle", "mesh": 0, "skin": 0}]
for j in range(JOINTS):
    node = {"name": "joint%d" % j}
    if j > 0:
        node["translation"] = [0.0, SEG, 0.0]
    if j < JOINTS - 1:
        node["children"] = [j + 2]
    nodes.append(node)
gltf = {
    "asset": {"version": "2.0", "generator": "rptam tests/data/generate_tentacle.py"},
    "scene": 0,
    "scenes": [{"nodes": [0, 1]}],
    "nodes": nodes,
    "skins": [{"joints": [1, 2, 3, 4], "inverseBindMatrices": a_ibm}],
    "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.85, 0.85, 0.85, 1.0]}}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": a_pos, "NORMAL": a_nrm, "TEXCOORD_0": a_uv, "JOINTS_0": a_jnt, "WEIGHTS_0": a_wgt}, "indices": a_idx, "material": 0}]}],
    "animations": [{"name": "sway",
                    "samplers": [{"input": a_t, "output": a_rot[j]} for j in (1, 2, 3)],
                    "channels": [{"sampler": k, "target": {"node": j + 1, "path": "rotation"}} for k, j in enumerate((1, 2, 3))]}],
    "buffers": [{"byteLength": len(chunks), "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(chunks)).decode()}],
    "bufferViews": views,
    "accessors": accessors,
}
with open("tests/data/tentacle.gltf", "w") as f:
    json.dump(gltf, f, separators=(",", ":"))
