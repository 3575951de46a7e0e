#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test:
#   1. x86-64 ASan + UBSan Debug build (preset asan) and its whole ctest suite (unit, integration, the rig,
#      the 2-minute soak under faults, DDS Security); then scripts/lint.sh (clang-format, clang-tidy), then
#      every libFuzzer target for a bounded time (bench/fuzz.sh --all; POINTACT_FUZZ_SECONDS, 15);
#   2. aarch64 cross build (preset aarch64) and its ctest suite under qemu-aarch64-static;
#   3. the optimised host build (preset release: demo.sh's targets and pointact-arm), its flash tests (they
#      need the static firmware link, which the sanitizer build does not make) and the soak again (its
#      memory bound holds only without ASan's quarantine), and the flashable install
#      trees (x86-64 from build/release, arm64 from build/aarch64: both the static presets' link);
#      pointactd --version from each tree; the .deb of each (CPack) checked by scripts/check_deb.sh
#      (contents, lintian, --self-check in a minimal root fs).
# Options: --no-aarch64 (skip 2 and the aarch64 half of 3), --dev (step 1 with preset dev: no sanitizers,
# faster; the flash tests then run there too).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
aarch64=1 host=asan
for a in "$@"; do
  case "$a" in
    --no-aarch64) aarch64=0 ;;
    --dev) host=dev ;;
    --asan) host=asan ;;  # the default since the sanitizer suite became CI's main suite
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "test.sh: unknown option '$a' (see --help)" >&2; exit 2 ;;
  esac
done
export CTEST_OUTPUT_ON_FAILURE=1

# Each step prints how long the previous one took and the time since the start (CI's budget is 30 min).
t_start=$SECONDS t_step=$SECONDS
step() {
  printf '\n=== %s === (previous step %d s; %d s since start)\n' "$*" $((SECONDS - t_step)) $((SECONDS - t_start))
  t_step=$SECONDS
}

step "dependencies"
if [[ $aarch64 == 1 ]]; then scripts/deps.sh; else scripts/deps.sh --host; fi

if [[ $host == asan ]]; then
  step "x86-64 ASan + UBSan: configure, build, test (preset asan)"
else
  step "x86-64: configure, build, test (preset dev)"
fi
cmake --preset "$host" >/dev/null
cmake --build --preset "$host"
ctest --preset "$host"

step "lint: clang-format and clang-tidy on every source (the repo's .clang-format and .clang-tidy)"
scripts/lint.sh "build/$host"

step "fuzz: every libFuzzer target for ${POINTACT_FUZZ_SECONDS:-15} s (preset fuzz; bench/fuzz.sh runs one long)"
bench/fuzz.sh --all --seconds "${POINTACT_FUZZ_SECONDS:-15}"

if [[ $aarch64 == 1 ]]; then
  step "aarch64: cross build, tests under qemu-aarch64-static (preset aarch64)"
  cmake --preset aarch64 >/dev/null
  cmake --build --preset aarch64
  ctest --preset aarch64
fi

step "x86-64 optimised host build (preset release: demo.sh's targets, pointact-arm), the flash tests and the soak"
cmake --preset release >/dev/null
cmake --build --preset release --target pointactd pointact-arm pointact-rig pointact-convert pointact-vlm
if [[ $host == asan ]]; then
  ctest --preset release -R '^(runtime_small_model|rig_soak_2min|flash_.*|pointactd_needed_allowlist|pointactd_install_tree)$'
fi

# The x86-64 tree from build/release (the static preset's link and flags: the same firmware), the arm64
# tree from the aarch64 build above (static-aarch64's link, at RelWithDebInfo rather than Release), so
# that no firmware is compiled twice within CI's 30 minutes.
step "flashable install trees and their .deb (x86-64 from build/release, arm64 from build/aarch64)"
for preset in release $([[ $aarch64 == 1 ]] && echo aarch64); do
  tree="build/$preset/pointact"
  rm -rf "$tree"
  cmake --install "build/$preset" --component firmware --prefix "$tree" >/dev/null
  run=()
  [[ $preset == aarch64 ]] && run=(qemu-aarch64-static -L /usr/aarch64-linux-gnu)
  echo "$tree: $(ls "$tree/lib" | tr '\n' ' ')"
  env -u LD_LIBRARY_PATH "${run[@]}" "$tree/bin/pointactd" --version
  (cd "build/$preset" && cpack --config CPackConfig.cmake >/dev/null)
  scripts/check_deb.sh "build/$preset/packages/pointact_$(awk '$1 == "version" {print $2}' "$tree/share/pointact/BUILD_INFO")_$(awk '$1 == "arch" {print $2}' "$tree/share/pointact/BUILD_INFO").deb"
done

step "all tests passed"
