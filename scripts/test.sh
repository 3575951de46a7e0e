#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test:
#   1. x86-64 Debug build (preset dev), its ctest suite, then scripts/lint.sh (clang-format, clang-tidy),
#      then every libFuzzer target for a bounded time (bench/fuzz.sh --all; POINTACT_FUZZ_SECONDS, 15);
#   2. aarch64 cross build (preset aarch64) and its ctest suite under qemu-aarch64-static;
#   3. the optimised host build (preset release, demo.sh's targets) and the flashable install trees
#      (preset static; the arm64 tree from the aarch64 build, static-aarch64's link); pointactd --version from
#      each tree; the .deb of each (CPack) checked by scripts/check_deb.sh (contents, lintian,
#      --self-check in a minimal root fs).
# Options: --no-aarch64 (skip 2 and the aarch64 half of 3), --asan (also the ASan+UBSan suite).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
aarch64=1 asan=0
for a in "$@"; do
  case "$a" in
    --no-aarch64) aarch64=0 ;;
    --asan) asan=1 ;;
    -h|--help) sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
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

step "x86-64: configure, build, test (preset dev)"
cmake --preset dev >/dev/null
cmake --build --preset dev
ctest --preset dev

step "lint: clang-format and clang-tidy on every source (the repo's .clang-format and .clang-tidy)"
scripts/lint.sh build/dev

step "fuzz: every libFuzzer target for ${POINTACT_FUZZ_SECONDS:-15} s (preset fuzz; bench/fuzz.sh runs one long)"
bench/fuzz.sh --all --seconds "${POINTACT_FUZZ_SECONDS:-15}"

if [[ $asan == 1 ]]; then
  step "x86-64 ASan + UBSan (preset asan)"
  cmake --preset asan >/dev/null
  cmake --build --preset asan
  ctest --preset asan
fi

if [[ $aarch64 == 1 ]]; then
  step "aarch64: cross build, tests under qemu-aarch64-static (preset aarch64)"
  cmake --preset aarch64 >/dev/null
  cmake --build --preset aarch64
  ctest --preset aarch64
fi

step "x86-64 optimised host build (preset release: the targets scripts/demo.sh builds)"
cmake --preset release >/dev/null
cmake --build --preset release --target pointactd pointact-rig pointact-convert pointact-vlm

# The x86-64 tree from preset static, built whole; the arm64 tree from the aarch64 build above (the same
# static link as static-aarch64, at RelWithDebInfo rather than Release), so the cross build is not
# compiled a second time within CI's 30 minutes.
step "flashable install trees and their .deb (static; the arm64 tree from build/aarch64)"
for preset in static $([[ $aarch64 == 1 ]] && echo aarch64); do
  tree="build/$preset/pointact"
  if [[ $preset == static ]]; then
    cmake --preset static >/dev/null
    cmake --build --preset static
    cmake --install build/static --component firmware >/dev/null
    run=()
  else
    cmake --install build/aarch64 --component firmware --prefix "$tree" >/dev/null
    run=(qemu-aarch64-static -L /usr/aarch64-linux-gnu)
  fi
  echo "$tree: $(ls "$tree/lib" | tr '\n' ' ')"
  env -u LD_LIBRARY_PATH "${run[@]}" "$tree/bin/pointactd" --version
  (cd "build/$preset" && cpack --config CPackConfig.cmake >/dev/null)
  scripts/check_deb.sh "build/$preset/packages/pointact_$(awk '$1 == "version" {print $2}' "$tree/share/pointact/BUILD_INFO")_$(awk '$1 == "arch" {print $2}' "$tree/share/pointact/BUILD_INFO").deb"
done

step "all tests passed"
