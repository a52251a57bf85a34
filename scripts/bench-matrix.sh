#!/usr/bin/env bash
# The driver matrix of `rptam bench` (issue 11): Table 1 on each driver, the
# drivers alternating (ABBA order, so that drift of the machine's load falls on
# both), N repeats at each resolution, one JSON per run, then the summary that
# BENCHMARKS.md carries: per row and ratio the min-max over the runs, a column per
# driver and resolution, with the targets.
#
#   bash scripts/bench-matrix.sh [--drivers system,mesa-25] [--repeats 3]
#        [--resolutions 640x400,1920x1200] [--frames 5] [--out DIR]
#        [--device NAME] [--rows NAMES]
#
#   --drivers      system: the installed Vulkan driver (what the tests use);
#                  mesa-25: lavapipe of Mesa 25.0.7 unpacked beside it by
#                  scripts/lavapipe-driver.sh (run its `install` once first)
#   --device       rptam --device NAME (a GPU among several devices)
#   --rows         only these rows of Table 1 (rptam bench --rows)
#   --out          default target/bench-matrix; writes
#                  <resolution>-<driver>-<k>.json and summary.md (also printed)
#
# RPTAM=path/to/rptam runs that binary; otherwise `cargo build` makes it (the dev
# profile: the GPU times do not depend on how the CPU side was compiled). The
# machine's load averages before and after each run are in its JSON.
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
drivers="system,mesa-25"
repeats=3
resolutions="640x400,1920x1200"
frames=5
out="$root/target/bench-matrix"
device=""
rows=""
while [[ $# -gt 0 ]]; do
    case "$1" in
        --drivers) drivers="$2"; shift 2 ;;
        --repeats) repeats="$2"; shift 2 ;;
        --resolutions) resolutions="$2"; shift 2 ;;
        --frames) frames="$2"; shift 2 ;;
        --out) out="$2"; shift 2 ;;
        --device) device="$2"; shift 2 ;;
        --rows) rows="$2"; shift 2 ;;
        -h|--help) sed -n '2,26p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "bench-matrix: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
done
if ! [[ "$repeats" =~ ^[1-9][0-9]*$ ]]; then
    echo "bench-matrix: --repeats $repeats is not a positive number" >&2
    exit 2
fi

if [[ -z "${RPTAM:-}" ]]; then
    (cd "$root" && cargo build --quiet --bin rptam)
    RPTAM="${CARGO_TARGET_DIR:-$root/target}/debug/rptam"
fi
IFS=',' read -r -a driver_list <<< "$drivers"
IFS=',' read -r -a resolution_list <<< "$resolutions"
for d in "${driver_list[@]}"; do
    case "$d" in
        system) ;;
        mesa-25) bash "$root/scripts/lavapipe-driver.sh" env > /dev/null ;;
        *) echo "bench-matrix: unknown driver $d (expected system or mesa-25)" >&2; exit 2 ;;
    esac
done
mkdir -p "$out"

args=(bench --frames "$frames")
[[ -n "$device" ]] && args=(--device "$device" "${args[@]}")
[[ -n "$rows" ]] && args+=(--rows "$rows")
files=()
for ((k = 1; k <= repeats; k++)); do
    order=("${driver_list[@]}")
    if ((k % 2 == 0)); then
        # Reversed on even repeats: A B, B A, A B, ...
        order=()
        for ((i = ${#driver_list[@]} - 1; i >= 0; i--)); do order+=("${driver_list[$i]}"); done
    fi
    for res in "${resolution_list[@]}"; do
        for d in "${order[@]}"; do
            json="$out/$res-$d-$k.json"
            echo "bench-matrix: run $k/$repeats, $res, driver $d -> $json ($(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo 'load ?'))" >&2
            cmd=("$RPTAM" "${args[@]}" --resolution "$res" --json "$json")
            if [[ "$d" == mesa-25 ]]; then
                bash "$root/scripts/lavapipe-driver.sh" run "${cmd[@]}" > "$out/$res-$d-$k.md"
            else
                "${cmd[@]}" > "$out/$res-$d-$k.md"
            fi
            files+=("$json")
        done
    done
done
"$RPTAM" bench --summarize "${files[@]}" | tee "$out/summary.md"
