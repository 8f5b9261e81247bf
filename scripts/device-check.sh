#!/usr/bin/env bash
# The device check: on a machine with a GPU and no network, with what was carried there (the
# release binary, and the Vulkan and EGL loaders as .deb files if the machine lacks them):
#
#   1. says which libraries each graphics API needs and which it found (Vulkan first, then
#      OpenGL through EGL), unpacking carried loaders from .gl/*.deb when none is installed;
#   2. lists the adapters amnav sees (`amnav adapters`);
#   3. checks the CPU path against every API with an adapter on a sample (`amnav check
#      --every-api`);
#   4. runs the benchmark on the GPU and on the CPU (`amnav bench`, the standard rows: whole
#      trials), each into its own file;
#   5. runs the session rows (`amnav bench --rows session`): an agent's steps per second in a
#      stepping session of 4,096 environments beside the built-in controller's decisions, on
#      the CPU and on the GPU in one run.
#
# Usage: scripts/device-check.sh [OUT]   (default OUT: out/device-check; the binary is
# AMNAV_BIN or target/release/amnav). QUICK=1 shrinks the check and the bench to seconds, for a
# dry run on a machine without a GPU. Everything printed is also in OUT/.
set -uo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/device-check}
bin=${AMNAV_BIN:-target/release/amnav}
# The folder is the script's own: a folder holding anything else is refused.
if [ -d "$out" ] && [ -n "$(ls -A "$out")" ] && [ ! -f "$out/environment.txt" ]; then
    echo "device-check: $out holds files this script did not write; give another folder" >&2
    exit 2
fi
mkdir -p "$out"
log() { echo "device-check: $*" | tee -a "$out/environment.txt" >&2; }
: >"$out/environment.txt"

if [ ! -x "$bin" ]; then
    log "no amnav binary at $bin: build it with cargo build --release and carry it"
    exit 2
fi

# Carried loaders: unpacked only when the machine has none of its own.
if ! ldconfig -p 2>/dev/null | grep -q 'libvulkan.so.1' && ls .gl/*.deb >/dev/null 2>&1; then
    log "no Vulkan loader installed; unpacking the carried ones: $(ls .gl/*.deb | xargs -n1 basename | tr '\n' ' ')"
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
fi
# NVIDIA's container runtime puts its ICD and EGL vendor files here, outside the loaders' paths.
nv=/usr/local/nvidia/share
if [ -z "${VK_DRIVER_FILES:-}" ] && [ -f "$nv/vulkan/icd.d/nvidia_icd.json" ]; then
    export VK_DRIVER_FILES="$nv/vulkan/icd.d/nvidia_icd.json"
fi
if [ -z "${__EGL_VENDOR_LIBRARY_FILENAMES:-}" ] && [ -f "$nv/glvnd/egl_vendor.d/10_nvidia.json" ]; then
    export __EGL_VENDOR_LIBRARY_FILENAMES="$nv/glvnd/egl_vendor.d/10_nvidia.json"
fi

# What each API needs, and what is here.
have_lib() { ldconfig -p 2>/dev/null | grep -q "$1"; }
files_in() { ls "$@" 2>/dev/null | tr '\n' ' '; }
vk_icds=$(files_in /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json "$nv"/vulkan/icd.d/*.json)
egl_vendors=$(files_in /usr/share/glvnd/egl_vendor.d/*.json /etc/glvnd/egl_vendor.d/*.json "$nv"/glvnd/egl_vendor.d/*.json)
missing_vk=""
have_lib libvulkan.so.1 || missing_vk="$missing_vk libvulkan.so.1 (the loader: package libvulkan1)"
[ -n "$vk_icds$(echo "${VK_DRIVER_FILES:-}")" ] || missing_vk="$missing_vk a Vulkan ICD (the driver's icd.d/*.json)"
missing_gl=""
have_lib libEGL.so.1 || missing_gl="$missing_gl libEGL.so.1 (packages libegl1 libglvnd0)"
[ -n "$egl_vendors$(echo "${__EGL_VENDOR_LIBRARY_FILENAMES:-}")" ] || missing_gl="$missing_gl an EGL vendor (glvnd/egl_vendor.d/*.json)"
log "Vulkan: loader $(have_lib libvulkan.so.1 && echo found || echo missing); ICDs: ${vk_icds:-none}${VK_DRIVER_FILES:+ (VK_DRIVER_FILES=$VK_DRIVER_FILES)}"
log "OpenGL (EGL): libEGL $(have_lib libEGL.so.1 && echo found || echo missing), libGL $(have_lib libGL.so.1 && echo found || echo missing); EGL vendors: ${egl_vendors:-none}"
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader \
    | sed 's/^/device-check: nvidia-smi: /' | tee -a "$out/environment.txt" >&2
log "cores: $(nproc); $("$bin" --version)"

# The adapters amnav sees, through each API.
"$bin" adapters | tee "$out/adapters.txt"
if ! grep -q '^Vulkan: ' "$out/adapters.txt"; then
    log "no Vulkan adapter is visible; missing:${missing_vk:- nothing, yet the driver did not answer (check VK_DRIVER_FILES)}"
fi
if ! grep -q '^Gl: ' "$out/adapters.txt"; then
    log "no OpenGL adapter is visible; missing:${missing_gl:- nothing, yet the driver did not answer (check __EGL_VENDOR_LIBRARY_FILENAMES)}"
fi
if ! grep -q -E '^(Vulkan|Gl|Metal|Dx12): ' "$out/adapters.txt"; then
    log "no GPU adapter at all: nothing to check or measure"
    exit 1
fi

status=0
if [ "${QUICK:-0}" = 1 ]; then
    check_args=(--seeds 5 --trials 1)
    bench_args=(--world worlds/sparse6.toml --instances 200)
else
    check_args=(--seeds 100)
    bench_args=(--rows standard)
fi
log "amnav check --every-api ${check_args[*]}"
"$bin" check --every-api "${check_args[@]}" 2>"$out/check.err" | tee "$out/check.txt" || status=1
log "amnav bench --backend gpu ${bench_args[*]}"
"$bin" bench --backend gpu "${bench_args[@]}" 2>"$out/bench-gpu.err" | tee "$out/bench-gpu.txt" || status=1
log "amnav bench --backend cpu ${bench_args[*]}"
"$bin" bench --backend cpu "${bench_args[@]}" 2>"$out/bench-cpu.err" | tee "$out/bench-cpu.txt" || status=1
log "amnav bench --rows session"
"$bin" bench --rows session 2>"$out/bench-session.err" | tee "$out/bench-session.txt" || status=1
log "done (status $status); results in $out/"
exit $status
