#!/usr/bin/env bash
# Checks the library's layering: each file's layer is its first folder under src/, and
# a file may name (by `crate::` paths, or `super::` paths that leave its folder) only
# its own layer and the layers below it:
#
#   util < gpu < scene < method < passes < engine,   method < reference
#
# (engine and reference sit side by side: neither names the other). Inside a layer,
# the modules directly under the layer folder must not import each other in a circle.
# src/lib.rs (the facade and the old-path aliases) and the tool (src/main.rs,
# src/cli/, which use the library as `rptam::`) are not checked.
#
# Usage: scripts/check-layers.sh [--root DIR] [--self-test]
# Exits 1 naming every offending import, 0 with a one-line summary otherwise.
# --self-test plants an upward import and then a circle in temporary copies of src/
# and fails unless the check catches both (and passes on the unchanged copy).
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
self_test=0
while [[ $# -gt 0 ]]; do
    case "$1" in
    --root) root="$2"; shift 2 ;;
    --self-test) self_test=1; shift ;;
    *) echo "usage: $0 [--root DIR] [--self-test]" >&2; exit 2 ;;
    esac
done

# Which layers each layer may name, besides itself.
allowed() {
    case "$1" in
    util) echo "" ;;
    gpu) echo "util" ;;
    scene) echo "gpu util" ;;
    method) echo "scene gpu util" ;;
    passes) echo "method scene gpu util" ;;
    engine) echo "passes method scene gpu util" ;;
    reference) echo "method scene gpu util" ;;
    *) return 1 ;;
    esac
}
LAYERS="util gpu scene method passes engine reference"

if [[ $self_test == 1 ]]; then
    script="$(cd "$(dirname "$0")" && pwd)/$(basename "$0")"
    tmp="$(mktemp -d)"
    trap 'rm -rf "$tmp"' EXIT
    mkdir -p "$tmp/clean" "$tmp/up" "$tmp/circle"
    for d in clean up circle; do cp -r "$root/src" "$tmp/$d/src"; done
    bash "$script" --root "$tmp/clean" >/dev/null ||
        { echo "self-test: the unchanged copy of src/ fails the check" >&2; exit 1; }
    # An upward import: the lowest layer names the engine.
    echo "use crate::engine::Renderer;" >>"$tmp/up/src/util/names.rs"
    if out=$(bash "$script" --root "$tmp/up" 2>&1); then
        echo "self-test: a planted upward import (util -> engine) was not caught" >&2
        exit 1
    fi
    grep -q "src/util/names.rs:.*util names engine" <<<"$out" ||
        { echo "self-test: unexpected message for the upward import:" >&2; echo "$out" >&2; exit 1; }
    # A circle inside a layer: two method modules naming each other.
    echo "use crate::method::style::Style;" >>"$tmp/circle/src/method/seeds/mod.rs"
    echo "use crate::method::seeds::SeedSet;" >>"$tmp/circle/src/method/style.rs"
    if out=$(bash "$script" --root "$tmp/circle" 2>&1); then
        echo "self-test: a planted circle (method::seeds <-> method::style) was not caught" >&2
        exit 1
    fi
    grep -q "circle" <<<"$out" ||
        { echo "self-test: unexpected message for the circle:" >&2; echo "$out" >&2; exit 1; }
    echo "check-layers self-test: ok (clean copy passes, upward import and circle caught)"
    exit 0
fi

cd "$root"
mapfile -t files < <(find src -name '*.rs' -not -path 'src/cli/*' \
    -not -name lib.rs -not -name main.rs | sort)

# One line per named module: file, line, the importing module path, the named path
# (both with '/' between components, super:: resolved, crate root = "").
edges=$(awk '
    FNR == 1 {
        p = FILENAME; sub(/^src\//, "", p); sub(/\.rs$/, "", p); sub(/\/mod$/, "", p)
        self = p
        cur = p
    }
    # an inline module at the top level of a file (mod tests): its super is the file
    /^(pub(\([a-z]+\))? )?mod [a-z_0-9]+ *\{/ {
        name = $0; sub(/^(pub(\([a-z]+\))? )?mod /, "", name); sub(/ *\{.*/, "", name)
        cur = self "/" name
    }
    /^\}/ { cur = self }
    {
        line = $0
        sub(/\/\/.*/, "", line)  # comments (and doc links) are not imports
        while (match(line, /(\$?crate|super)(::super)*(::[A-Za-z_][A-Za-z0-9_]*)+/)) {
            path = substr(line, RSTART, RLENGTH)
            line = substr(line, RSTART + RLENGTH)
            n = split(path, part, "::")
            if (part[1] ~ /crate$/) { base = ""; i = 2 }
            else {
                base = cur; i = 1
                while (i <= n && part[i] == "super") {
                    if (base ~ /\//) sub(/\/[^\/]*$/, "", base); else base = ""
                    i++
                }
            }
            target = base
            for (; i <= n; i++) target = (target == "" ? part[i] : target "/" part[i])
            print FILENAME ":" FNR "\t" self "\t" target "\t" path
        }
    }' "${files[@]}")

fail=0
unit_edges=""
layer_edges=""
while IFS=$'\t' read -r where from target path; do
    [[ -z "$where" ]] && continue
    from_layer=${from%%/*}
    to_layer=${target%%/*}
    case "$to_layer" in
    Error | Result) to_layer=util ;; # the root re-exports of util::error
    esac
    if ! allowed "$to_layer" >/dev/null; then
        echo "$where: $path names \`$to_layer\`, which is not a layer folder (an old-path alias?); name the layer path" >&2
        fail=1
        continue
    fi
    if [[ "$to_layer" != "$from_layer" ]]; then
        ok=0
        for l in $(allowed "$from_layer"); do [[ $l == "$to_layer" ]] && ok=1; done
        if [[ $ok == 0 ]]; then
            echo "$where: $from_layer names $to_layer ($path): $from_layer may name only: $(allowed "$from_layer" | sed 's/^$/nothing else/')" >&2
            fail=1
        fi
        layer_edges+="$from_layer $to_layer"$'\n'
        continue
    fi
    # Inside a layer: the modules directly under its folder (the layer's own mod.rs,
    # which only declares and re-exports them, is left out).
    from_unit=$(cut -d/ -f2 <<<"$from/")
    to_unit=$(cut -d/ -f2 <<<"$target/")
    if [[ -n "$from_unit" && -n "$to_unit" && "$from_unit" != "$to_unit" ]]; then
        unit_edges+="$from_layer/$from_unit $from_layer/$to_unit"$'\n'
    fi
done <<<"$edges"

for kind in layer unit; do
    if [[ $kind == layer ]]; then e="$layer_edges"; else e="$unit_edges"; fi
    if ! loop=$(printf '%s' "$e" | sort -u | tsort 2>&1 >/dev/null); then
        echo "import circle between ${kind}s: $(grep -v 'input contains a loop' <<<"$loop" |
            sed 's/^tsort: //' | tr '\n' ' ')" >&2
        fail=1
    fi
done

if [[ $fail != 0 ]]; then
    echo "check-layers: FAILED (layers, lowest first: $LAYERS; reference beside engine)" >&2
    exit 1
fi
echo "check-layers: ok (${#files[@]} files; $(printf '%s' "$layer_edges" | sort -u | grep -c .) layer-to-layer and $(printf '%s' "$unit_edges" | sort -u | grep -c .) in-layer module dependencies, no upward import, no circle)"
