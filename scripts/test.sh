#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test:
#   1. x86-64 ASan + UBSan Debug build (preset asan) and its ctest suite (unit, integration, the rig, the
#      2-minute soak under faults, DDS Security; all but what step 3 runs); scripts/lint.sh (clang-format,
#      clang-tidy) runs in the background from here at nice 19 and is waited for before the rig's tests;
#      every libFuzzer target for a bounded time (bench/fuzz.sh --all; POINTACT_FUZZ_SECONDS, 15);
#   2. aarch64 cross build (preset aarch64) and its ctest suite under qemu-aarch64-static;
#   3. the optimised host build (preset release: demo.sh's targets and pointact-arm), the tests a sanitizer
#      build cannot run (the flash tests: static firmware; the zero-allocation test: it interposes malloc;
#      the soak again, for its memory bound: ASan's quarantine keeps freed memory), and the flashable install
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
    -h|--help) sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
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
# clang-tidy is the longest step, and the test suites below leave part of the CPU idle (DDS, sleeps, the
# flash tests' ssh): lint runs from here in the background at the lowest priority, so that the tests keep
# their CPU, and its verdict is read before the install trees are made.
lint_log="build/$host/lint.log"
setsid nice -n 19 scripts/lint.sh "build/$host" > "$lint_log" 2>&1 &  # its own process group, for the trap
lint_pid=$!
trap 'if [[ -n ${lint_pid:-} ]]; then kill -- "-$lint_pid" 2>/dev/null || true; fi' EXIT
ctest --preset "$host" -LE '^rig$'
# The rig's end-to-end runs judge latency (pointactd refuses a robot state older than 100 ms, and the
# episodes have a time budget): they run once clang-tidy is done. On a slow evening its last minutes
# overlapped them twice and rig_demo_short_pi05 failed, a 2.7 s head stall, where it passed alone (26 s
# against 10.8 s). ctest runs the fixtures they need again.
lint_rc=0
wait "$lint_pid" || lint_rc=$?
lint_pid=""
ctest --preset "$host" -L '^rig$'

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
# pointact_deb_changelog: the .deb's changelog.gz, which only an ALL build makes otherwise (CPack with
# Ninja builds nothing before it packs).
cmake --build --preset release --target pointactd pointact-arm pointact-rig pointact-convert pointact-vlm \
  pointact_deb_changelog $([[ $host == asan ]] && echo node_zero_alloc_test)
if [[ $host == asan ]]; then
  # What the sanitizer build cannot run: the flash tests (static firmware), the allocation counter
  # (it interposes malloc, which ASan owns) and the soak's memory bound (ASan's quarantine); and the
  # trained demo policy's closed-loop regression (20 lockstep episodes: seconds here, minutes under ASan).
  ctest --preset release \
    -R '^(runtime_small_model|rig_soak_2min|NodeZeroAlloc\..*|flash_.*|pointactd_needed_allowlist|pointactd_install_tree|demo_policy_committed_spatial_succeeds_16_of_20)$'
fi

step "lint: clang-format and clang-tidy on every source (ran in the background since the $host build)"
cat "$lint_log"
[[ $lint_rc == 0 ]] || { echo "test.sh: lint failed (above)" >&2; exit 1; }

# The x86-64 tree from build/release (the static preset's link and flags: the same firmware), the arm64
# tree from the aarch64 build above (static-aarch64's link, at -O2 rather than -O3), so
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
