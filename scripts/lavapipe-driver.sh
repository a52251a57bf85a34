#!/usr/bin/env bash
# Unpacks lavapipe from Mesa 25.0.7 (Debian's bookworm-backports suite) into a
# private folder beside the system driver, and runs a command with it selected.
#
#   bash scripts/lavapipe-driver.sh install        # once: download and unpack
#   bash scripts/lavapipe-driver.sh run CMD ARGS   # CMD with Mesa 25.0.7's lavapipe
#   bash scripts/lavapipe-driver.sh env            # prints the two variables
#
# Nothing of the system changes: apt runs with a private source list, package
# lists and cache under the folder, the packages (mesa-vulkan-drivers and libdrm2
# from bookworm-backports) are unpacked with dpkg-deb, never installed, and the
# driver is selected per command with VK_DRIVER_FILES (an ICD JSON naming the
# unpacked libvulkan_lvp.so) and LD_LIBRARY_PATH (the unpacked libdrm). Without
# this script, rptam and its tests use the system's Mesa 22.3.6.
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
dir="${RPTAM_DRIVER_DIR:-$root/target/drivers/mesa-bookworm-backports}"
icd="$dir/lvp_icd.json"
arch="$(dpkg --print-architecture)"
triple="$(gcc -dumpmachine 2>/dev/null || echo x86_64-linux-gnu)"
triple="${triple/-pc-/-}"

install() {
    mkdir -p "$dir/apt/lists/partial" "$dir/apt/cache/archives/partial" "$dir/debs" "$dir/root"
    cat > "$dir/apt/sources.list" <<SOURCES
deb [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] http://deb.debian.org/debian bookworm-backports main
SOURCES
    local opts=(-o "Dir::Etc::sourcelist=$dir/apt/sources.list" -o "Dir::Etc::sourceparts=-"
        -o "Dir::State::Lists=$dir/apt/lists" -o "Dir::Cache=$dir/apt/cache"
        -o "APT::Get::List-Cleanup=0" -o "Debug::NoLocking=1" -o "APT::Sandbox::User=root")
    echo "lavapipe-driver: fetching the bookworm-backports package list"
    apt-get "${opts[@]}" update -qq
    (cd "$dir/debs" && apt-get "${opts[@]}" download -qq "mesa-vulkan-drivers:$arch/bookworm-backports" "libdrm2:$arch/bookworm-backports")
    for deb in "$dir"/debs/*.deb; do
        dpkg-deb -x "$deb" "$dir/root"
    done
    local lib
    lib="$(find "$dir/root" -name libvulkan_lvp.so | head -n1)"
    if [[ -z "$lib" ]]; then
        echo "lavapipe-driver: error: no libvulkan_lvp.so in the unpacked packages" >&2
        exit 1
    fi
    local api
    api="$(grep -h -o '"api_version": *"[^"]*"' "$dir"/root/usr/share/vulkan/icd.d/lvp_icd*.json | head -n1 | sed 's/.*: *//')"
    cat > "$icd" <<JSON
{
    "file_format_version": "1.0.0",
    "ICD": {
        "library_path": "$lib",
        "api_version": ${api:-"1.3.0"}
    }
}
JSON
    echo "lavapipe-driver: unpacked $(ls "$dir/debs" | tr '\n' ' ')into $dir"
}

env_vars() {
    if [[ ! -f "$icd" ]]; then
        echo "lavapipe-driver: error: not installed; run: bash scripts/lavapipe-driver.sh install" >&2
        exit 1
    fi
    echo "VK_DRIVER_FILES=$icd"
    echo "LD_LIBRARY_PATH=$dir/root/usr/lib/$triple${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
}

case "${1:-}" in
    install) install ;;
    env) env_vars ;;
    run)
        shift
        vars="$(env_vars)"
        exec env $vars "$@"
        ;;
    *)
        sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'
        exit 2
        ;;
esac
