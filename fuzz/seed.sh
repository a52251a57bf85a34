#!/bin/sh
# Seeds the fuzz corpora (fuzz/corpus/TARGET, not committed) from the project's own:
# the glTF corpus, the style files and the PNGs. Run from fuzz/.
set -e
mkdir -p corpus/gltf corpus/style corpus/stroke_png corpus/bench_json
# A recorded `bench --json` run with its sweep (table, ratios, sweep points).
cp ../docs/bench.json corpus/bench_json/
cp ../tests/corpus/*.gltf ../tests/corpus/*.glb ../tests/corpus/valid/* corpus/gltf/
cp ../styles/*.json ../tests/corpus/style_*.json corpus/style/
# (The large figures of docs/images would be cut to -max_len.)
cp ../tests/corpus/*.png ../docs/images/pareto.png corpus/stroke_png/
# A small stroke PNG of each colour type the decoder handles.
python3 - <<'PY'
import struct, zlib
def png(path, w, h, depth, colour, row):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    raw = b"".join(b"\0" + row(y) for y in range(h))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, colour, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
png("corpus/stroke_png/grey.png", 32, 4, 8, 0, lambda y: bytes(range(0, 256, 8)))
png("corpus/stroke_png/rgba.png", 16, 4, 8, 6, lambda y: bytes(v for x in range(16) for v in (0, 0, 0, 16 * x)))
png("corpus/stroke_png/grey_alpha16.png", 8, 2, 16, 4, lambda y: bytes(32))
png("corpus/stroke_png/grey1.png", 8, 8, 1, 0, lambda y: bytes([0x55]))
PY
