#!/usr/bin/env bash
# Table 1 of `rptam bench` on a GPU: one command for any machine with a Vulkan 1.3
# GPU and a Rust toolchain. Builds rptam, runs the bench at 640x400 and 1920x1200
# (3 runs each, alternating, 20 timed frames per row), writes one JSON and one
# markdown table per run and the summary (min-max per row and ratio, with the
# targets) to target/gpu-bench/summary.md.
#
#   bash scripts/gpu-bench.sh [DEVICE] [bench-matrix options]
#
# DEVICE: a part of the GPU's name (e.g. "RTX", "Radeon", "Arc"), as rptam
# --device takes it. Without it the loader is asked to leave out lavapipe
# (VK_LOADER_DRIVERS_DISABLE), so the first GPU runs; the script stops with an
# error if a run still landed on a CPU driver. Other options go to
# scripts/bench-matrix.sh (--repeats, --frames, --resolutions, --rows).
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
device=""
if [[ $# -gt 0 && "$1" != --* ]]; then
    device="$1"
    shift
fi
out="$root/target/gpu-bench"
mkdir -p "$out"
rm -f "$out"/*.json "$out"/*.md
args=(--drivers system --frames 20 --out "$out")
if [[ -n "$device" ]]; then
    args+=(--device "$device")
else
    export VK_LOADER_DRIVERS_DISABLE="${VK_LOADER_DRIVERS_DISABLE:-*lvp*}"
fi
bash "$root/scripts/bench-matrix.sh" "${args[@]}" "$@"
if [[ -z "${RPTAM_GPU_BENCH_ALLOW_CPU:-}" ]] && grep -l '"device": "llvmpipe' "$out"/*.json > /dev/null 2>&1; then
    echo "gpu-bench: error: some runs used lavapipe (llvmpipe), the CPU driver: name the GPU (bash scripts/gpu-bench.sh NAME)" >&2
    exit 1
fi
