#!/usr/bin/env bash
# Runs pointact's libFuzzer targets (fuzz/, preset fuzz: clang, ASan + UBSan) and reports, per target,
# executions, speed, coverage (libFuzzer's cov/ft), the corpus grown and every finding.
#   bench/fuzz.sh TARGET [--runs N]        one target for N executions (default 10000000)
#   bench/fuzz.sh --all --seconds S        every target for S seconds, two at a time (scripts/test.sh: 20)
# Options: --seconds S (a time bound, also with --runs), --build-dir DIR (default build/fuzz).
# The seed corpora are fuzz/corpus/<target>/ (committed); the grown corpus and findings are written to
# DIR/corpus/<target>/ and DIR/findings/<target>/ (never committed). Exit 1 if any target found a
# crash, a leak, undefined behaviour or a timeout (the finding is named; replay it with
# DIR/fuzz/<target> <finding>, and add it as a regression seed once fixed).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
targets_all=(fuzz_vlm_reply fuzz_safetensors fuzz_device_model_metadata fuzz_calibration_file fuzz_node_config
  fuzz_camera_info fuzz_png fuzz_dds_samples)
runs="" seconds="" all=0 build=build/fuzz target=""
while (($#)); do
  case "$1" in
    --all) all=1; shift ;;
    --runs) runs="${2:?--runs needs a value}"; shift 2 ;;
    --seconds) seconds="${2:?--seconds needs a value}"; shift 2 ;;
    --build-dir) build="${2:?--build-dir needs a value}"; shift 2 ;;
    -h|--help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) target="$1"; shift ;;
  esac
done
if ((all)); then
  [[ -n $seconds ]] || { echo "fuzz.sh: --all needs --seconds S" >&2; exit 2; }
  targets=("${targets_all[@]}")
else
  [[ -n $target ]] || { echo "fuzz.sh: name a target (${targets_all[*]}) or --all (see --help)" >&2; exit 2; }
  [[ " ${targets_all[*]} " == *" $target "* ]] || { echo "fuzz.sh: unknown target '$target' (${targets_all[*]})" >&2; exit 2; }
  targets=("$target")
  [[ -n $runs || -n $seconds ]] || runs=10000000
fi
[[ -z $runs || $runs =~ ^[0-9]+$ ]] || { echo "fuzz.sh: --runs: expected a whole number, found '$runs'" >&2; exit 2; }
[[ -z $seconds || $seconds =~ ^[0-9]+$ ]] || { echo "fuzz.sh: --seconds: expected whole seconds, found '$seconds'" >&2; exit 2; }

if [[ $build == build/fuzz ]]; then
  echo "fuzz.sh: building preset fuzz (clang, ASan + UBSan, libFuzzer)"
  cmake --preset fuzz > /dev/null
  cmake --build --preset fuzz
fi

run_one() {
  local t="$1" corpus="$build/corpus/$1" findings="$build/findings/$1" log="$build/logs/$1.log"
  mkdir -p "$corpus" "$findings" "$build/logs"
  rm -f "$findings"/* 2>/dev/null || true
  local args=(-print_final_stats=1 -timeout=10 -rss_limit_mb=2048 -max_len=65536 "-artifact_prefix=$findings/")
  [[ -n $runs ]] && args+=("-runs=$runs")
  [[ -n $seconds ]] && args+=("-max_total_time=$seconds")
  local rc=0
  "$build/fuzz/$t" "${args[@]}" "$corpus" "fuzz/corpus/$t" > "$log" 2>&1 || rc=$?
  local execs cov ft speed
  # Any of these may be absent (a seed that crashes before libFuzzer's INITED line): never fatal here.
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1 || true)
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1 || true)
  cov=$({ grep -oE 'cov: [0-9]+' "$log" || true; } | tail -1 | cut -d' ' -f2)
  ft=$({ grep -oE 'ft: [0-9]+' "$log" || true; } | tail -1 | cut -d' ' -f2)
  local found
  found=$(find "$findings" -type f | wc -l)
  printf '%-28s %12s execs %8s/s  cov %6s  ft %6s  corpus %5s  findings %s%s\n' "$t" "${execs:-?}" "${speed:-?}" \
    "${cov:-?}" "${ft:-?}" "$(find "$corpus" -type f | wc -l)" "$found" \
    "$( ((rc != 0 || found > 0)) && echo " (exit $rc; $log: $(grep -m1 -E 'ERROR|SUMMARY|Deadly|timeout' "$log" || echo see log))" || true)"
  ((rc == 0 && found == 0))
}

echo "fuzz.sh: ${#targets[@]} target(s); ${runs:+$runs executions}${runs:+${seconds:+, }}${seconds:+$seconds s} each"
failed=0
if ((all)); then
  # Two at a time (the CI machine has 2 cores); each pair's results in order.
  for ((i = 0; i < ${#targets[@]}; i += 2)); do
    out_a=$(mktemp) out_b=$(mktemp)
    run_one "${targets[i]}" > "$out_a" & a=$!
    if ((i + 1 < ${#targets[@]})); then run_one "${targets[i + 1]}" > "$out_b" & b=$!; else b=""; fi
    wait $a || failed=1
    if [[ -n $b ]]; then wait "$b" || failed=1; fi
    cat "$out_a" "$out_b"
    rm -f "$out_a" "$out_b"
  done
else
  run_one "${targets[0]}" || failed=1
fi
if ((failed)); then
  echo "fuzz.sh: FINDINGS (see above); each is in $build/findings/<target>/" >&2
  exit 1
fi
echo "fuzz.sh: no findings"
