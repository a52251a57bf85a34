#!/usr/bin/env python3
"""Writes the glTF corpus of this folder (run once; the files are committed).

Every file is small and hand-shaped to hit exactly one loader error; see README.md.
"""
import base64
import json
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def quad_buffer(positions=None, indices=None):
    positions = positions or [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)]
    normals = [(0, 0, 1)] * 4
    uvs = [(0, 0), (1, 0), (0, 1), (1, 1)]
    indices = indices or [0, 1, 2, 2, 1, 3]
    data = b"".join(struct.pack("<3f", *p) for p in positions)
    data += b"".join(struct.pack("<3f", *n) for n in normals)
    data += b"".join(struct.pack("<2f", *t) for t in uvs)
    data += struct.pack("<%dH" % len(indices), *indices)
    return data


def quad(mode=4, texcoord=True, buffer_uri=None, data=None, extra=None):
    data = data if data is not None else quad_buffer()
    attributes = {"POSITION": 0, "NORMAL": 1}
    if texcoord:
        attributes["TEXCOORD_0"] = 2
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "quad", "primitives": [
            {"attributes": attributes, "indices": 3, "mode": mode, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.6, 0.4, 1.0]}}],
        "buffers": [{"byteLength": len(data), "uri": buffer_uri if buffer_uri is not None else
                     "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 48},
            {"buffer": 0, "byteOffset": 96, "byteLength": 32},
            {"buffer": 0, "byteOffset": 128, "byteLength": 12},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
    }
    if extra:
        extra(doc)
    return doc


def write(name, content):
    mode = "wb" if isinstance(content, bytes) else "w"
    with open(os.path.join(HERE, name), mode) as f:
        f.write(content)


def write_json(name, doc):
    write(name, json.dumps(doc, separators=(",", ":")) + "\n")


def glb(doc, binary):
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    binary += b"\0" * (-len(binary) % 4)
    body = struct.pack("<I4s", len(js), b"JSON") + js + struct.pack("<I4s", len(binary), b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def main():
    write_json("good_triangle.gltf", quad())
    write_json("missing_texcoord.gltf", quad(texcoord=False))

    def draco(doc):
        doc["extensionsUsed"] = ["KHR_draco_mesh_compression"]
        doc["extensionsRequired"] = ["KHR_draco_mesh_compression"]
        doc["meshes"][0]["primitives"][0]["extensions"] = {
            "KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}}
    write_json("draco_required.gltf", quad(extra=draco))

    def oob(doc):
        doc["accessors"][0]["count"] = 40
    write_json("accessor_out_of_bounds.gltf", quad(extra=oob))

    def view_past_buffer(doc):
        doc["bufferViews"][2]["byteOffset"] = 120
    write_json("view_past_buffer.gltf", quad(extra=view_past_buffer))

    write_json("index_past_vertex_count.gltf", quad(data=quad_buffer(indices=[0, 1, 2, 2, 1, 7])))
    nan = float("nan")
    write_json("nan_position.gltf",
               quad(data=quad_buffer(positions=[(0, 0, 0), (1, 0, 0), (nan, 1, 0), (1, 1, 0)])))
    write_json("points_only.gltf", quad(mode=0))

    def two_line_primitives(doc):
        prim = doc["meshes"][0]["primitives"][0]
        doc["meshes"][0]["primitives"].append(dict(prim, mode=3))
    write_json("lines_only.gltf", quad(mode=1, extra=two_line_primitives))

    good = json.dumps(quad(), separators=(",", ":"))
    write("truncated.gltf", good[: len(good) // 2])
    write("malformed.gltf", "this is not JSON, just text in a .gltf file\n")
    write_json("missing_buffer_file.gltf", quad(buffer_uri="missing_buffer_file.bin"))
    write_json("bad_percent_uri.gltf", quad(buffer_uri="%FF%FE.bin"))

    def short_buffer(doc):
        doc["buffers"][0]["byteLength"] = 400
    write_json("buffer_too_short.gltf", quad(extra=short_buffer))

    def no_meshes(doc):
        for key in ("meshes", "materials", "accessors", "bufferViews", "buffers"):
            del doc[key]
        doc["nodes"] = [{"name": "empty"}]
    write_json("no_meshes.gltf", quad(extra=no_meshes))

    def cycle(doc):
        doc["nodes"] = [{"children": [1]}, {"children": [0], "mesh": 0}]
    write_json("node_cycle.gltf", quad(extra=cycle))

    def five_indices(doc):
        doc["accessors"][3]["count"] = 5
    write_json("indices_not_triangles.gltf", quad(extra=five_indices))

    def zero_matrix(doc):
        doc["nodes"] = [{"mesh": 0, "matrix": [0] * 16}]
    write_json("zero_matrix.gltf", quad(extra=zero_matrix))

    def bad_schema(doc):
        doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 99
    write_json("invalid_reference.gltf", quad(extra=bad_schema))

    # good_strip.glb: a non-indexed triangle strip without normals, under a parent node
    # (translation) and a child node (uniform scale 2): world x in [1, 5], y in [2, 4], z = 3.
    strip = [(0, 0, 0), (0, 1, 0), (1, 0, 0), (1, 1, 0), (2, 0, 0), (2, 1, 0)]
    uvs = [(p[0] / 2, p[1]) for p in strip]
    binary = b"".join(struct.pack("<3f", *p) for p in strip) + b"".join(struct.pack("<2f", *t) for t in uvs)
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"translation": [1, 2, 3], "children": [1]}, {"scale": [2, 2, 2], "mesh": 0}],
        "meshes": [{"name": "strip", "primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "mode": 5}]}],
        "buffers": [{"byteLength": len(binary)}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 72},
                        {"buffer": 0, "byteOffset": 72, "byteLength": 48}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 6, "type": "VEC3",
             "min": [0, 0, 0], "max": [2, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 6, "type": "VEC2"},
        ],
    }
    good_glb = glb(doc, binary)
    write("good_strip.glb", good_glb)
    write("truncated.glb", good_glb[: len(good_glb) - 40])
    write("bad_magic.glb", b"GLTF" + good_glb[4:])

    # Untrusted URIs (issue 15): outside the model's folder, absolute, a symbolic
    # link that leaves the folder, a device; each names an existing file.
    write_json("buffer_outside_folder.gltf", quad(buffer_uri="../scenes.rs"))
    write_json("buffer_absolute_path.gltf", quad(buffer_uri="/etc/passwd"))
    write_json("buffer_dev_zero.gltf", quad(buffer_uri="/dev/zero"))
    link = os.path.join(HERE, "link_outside.bin")
    if os.path.lexists(link):
        os.remove(link)
    os.symlink("../scenes.rs", link)
    write_json("buffer_symlink_outside.gltf", quad(buffer_uri="link_outside.bin"))
    # A buffer file longer than its byteLength: only byteLength bytes are read.
    write("good_long_buffer.bin", quad_buffer() + b"\xab" * 4000)
    write_json("good_long_buffer.gltf", quad(buffer_uri="good_long_buffer.bin"))

    def huge_length(doc):
        doc["buffers"][0]["byteLength"] = 1 << 40
    write_json("buffer_byte_length_too_large.gltf", quad(extra=huge_length))
    write_json("data_uri_not_base64.gltf",
               quad(buffer_uri="data:application/octet-stream,plain%20text"))
    write_json("data_uri_bad_digit.gltf",
               quad(buffer_uri="data:application/octet-stream;base64,AAAA*AAA"))

    # extras may hold any JSON.
    def string_extras(doc):
        doc["extras"] = "a string"
        doc["meshes"][0]["extras"] = [1, "two", None]
        doc["nodes"][0]["extras"] = 3.5
    write_json("good_extras.gltf", quad(extra=string_extras))

    # A long string repeated by the parser's message: the message quotes 200 characters.
    def long_string(doc):
        doc["meshes"][0]["primitives"][0]["mode"] = "m" * 20000
    write_json("long_string_in_error.gltf", quad(extra=long_string))

    # Style files with counts past the limits (checked before any seed set is built).
    layer = {"seeds": 1024, "angle_deg": 45, "stroke_px": [30, 3], "tone_range": [0, 1]}
    write_json("style_1000_layers.json", {"density": 0.01, "layers": [layer] * 1000})
    write_json("style_too_many_candidates.json", {
        "density": 0.01, "layers": [layer, dict(layer, candidates=1000000)]})

    # A stroke PNG bomb: 22000 x 22000 1-bit pixels in about 60 KB.
    side = 22000
    row = b"\0" + b"\0" * ((side + 7) // 8)
    idat = zlib.compress(row * side, 9)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    write("stroke_bomb.png", b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", side, side, 1, 0, 0, 0, 0))
          + chunk(b"IDAT", idat) + chunk(b"IEND", b""))


if __name__ == "__main__":
    main()
