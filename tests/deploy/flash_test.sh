#!/usr/bin/env bash
# pointact-flash end to end, without hardware: an sshd started here on 127.0.0.1 (throwaway keys) logs
# into this machine, and a temporary folder stands in for the robot's /opt/pointact; fake_service.sh
# stands in for systemd. Usage: flash_test.sh BUILD_DIR WORK_DIR CASE
#   setup | cleanup              the fixture: install tree, signing keys, bundles, sshd
#   bundle_verify                good bundle verifies; tampered, re-signed-by-another-key, extra-file and
#                                truncated bundles are refused with the reason
#   push_good                    push, switch, healthy, status shows it; a second push; manual rollback
#   push_tampered                refused on the robot before anything is switched
#   push_model_broken            a release whose model does not load is refused by --check, not switched
#   push_unhealthy               a release that never reports healthy is rolled back by itself
#   push_interrupted             a dropped upload leaves the current release running; the next push works
#   push_no_ssh                  an unreachable robot is a clear message, nothing changes
#   recover_after_reboot         a gate interrupted by a reboot is undone before the service starts
set -euo pipefail
build="$(cd "$1" && pwd)"
work="$(realpath -m "$2")"
case_name="$3"
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
flash="$src/deploy/flash/pointact-flash"
domain=94
# Health of a pointactd with no peers at all (no arm, backbone, VLM): the gate counts that as healthy.
no_peers=state_missing,features_missing,instruction_missing,grounding_missing

fail() { echo "FAIL: $*" >&2; exit 1; }
expect_in() {  # expect_in FILE REGEX WHAT
  grep -qE -- "$2" "$1" || { echo "--- $1:" >&2; cat "$1" >&2; fail "$3: no match for /$2/"; }
}

ssh_opts() {
  echo --port "$(cat "$work/ssh/port")" --identity "$work/ssh/client_key" \
    --ssh-option StrictHostKeyChecking=no --ssh-option UserKnownHostsFile=/dev/null --ssh-option LogLevel=ERROR
}
user_at="$(id -un)@127.0.0.1"

config_for() {  # config_for OUT [extra yaml]
  cat > "$1" <<EOF
model:
  path: any.safetensors   # rewritten by pointact-flash bundle
  threads: 1
calibration: any.yaml
dds:
  domain: $domain
$2
EOF
}

setup() {
  rm -rf "$work" && mkdir -p "$work/ssh" "$work/keys" "$work/bundles"
  echo "setup: the firmware tree from $build"
  cmake --install "$build" --component firmware --prefix "$work/tree" > "$work/install.log"
  "$flash" keygen --out "$work/keys" > /dev/null
  mkdir -p "$work/other" && "$flash" keygen --out "$work/other" > /dev/null
  local model="$build/tests/runtime/small_model.safetensors" calib="$src/tests/firmware/data/calibration_good.yaml"
  config_for "$work/good.yaml" ""
  config_for "$work/camera.yaml" "sensor:
  source: dds_camera   # no camera publishes: depth_stale, never healthy"
  head -c 4096 "$model" > "$work/broken_model.safetensors"
  local b=("$flash" bundle --tree "$work/tree" --calibration "$calib" --key "$work/keys/bundle-signing.key")
  "${b[@]}" --config "$work/good.yaml" --model "$model" --version 1.0.0-a --out "$work/bundles/a.tar.gz" > "$work/bundle_a.log"
  "${b[@]}" --config "$work/good.yaml" --model "$model" --version 1.0.0-b --out "$work/bundles/b.tar.gz" > /dev/null
  "${b[@]}" --config "$work/good.yaml" --model "$model" --version 1.0.0-c --out "$work/bundles/c.tar.gz" > /dev/null
  "${b[@]}" --config "$work/camera.yaml" --model "$model" --version 1.0.0-camera --out "$work/bundles/camera.tar.gz" > /dev/null
  "${b[@]}" --config "$work/good.yaml" --model "$work/broken_model.safetensors" --version 1.0.0-broken \
    --out "$work/bundles/broken.tar.gz" > /dev/null
  "$flash" bundle --tree "$work/tree" --calibration "$calib" --key "$work/other/bundle-signing.key" \
    --config "$work/good.yaml" --model "$model" --version 1.0.0-other --out "$work/bundles/other_key.tar.gz" > /dev/null
  # Tampered: one byte of the model changed after signing, archive rebuilt around the old MANIFEST.
  mkdir -p "$work/tamper" && tar -xzf "$work/bundles/b.tar.gz" -C "$work/tamper"
  printf 'X' | dd of="$work/tamper/config/model.safetensors" bs=1 seek=100 conv=notrunc status=none
  (cd "$work/tamper" && tar -cf - MANIFEST MANIFEST.sig bin lib share config | gzip -1 > "$work/bundles/tampered.tar.gz")
  # Extra: a file MANIFEST does not list.
  mkdir -p "$work/extra" && tar -xzf "$work/bundles/b.tar.gz" -C "$work/extra" && echo evil > "$work/extra/bin/evil"
  (cd "$work/extra" && tar -cf - MANIFEST MANIFEST.sig bin lib share config | gzip -1 > "$work/bundles/extra.tar.gz")
  head -c 300000 "$work/bundles/b.tar.gz" > "$work/bundles/truncated.tar.gz"
  # Mode: pointactd made world-writable after signing (hashes unchanged).
  mkdir -p "$work/mode" && tar -xzf "$work/bundles/b.tar.gz" -C "$work/mode" && chmod 777 "$work/mode/bin/pointactd"
  (cd "$work/mode" && tar -cf - MANIFEST MANIFEST.sig bin lib share config | gzip -1 > "$work/bundles/mode.tar.gz")

  echo "setup: sshd on 127.0.0.1"
  ssh-keygen -q -t ed25519 -N '' -f "$work/ssh/host_key"
  ssh-keygen -q -t ed25519 -N '' -f "$work/ssh/client_key"
  cp "$work/ssh/client_key.pub" "$work/ssh/authorized_keys"
  chmod 600 "$work/ssh/authorized_keys"
  local port
  port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  echo "$port" > "$work/ssh/port"
  cat > "$work/ssh/sshd_config" <<EOF
Port $port
ListenAddress 127.0.0.1
HostKey $work/ssh/host_key
AuthorizedKeysFile $work/ssh/authorized_keys
PidFile $work/ssh/sshd.pid
PasswordAuthentication no
KbdInteractiveAuthentication no
UsePAM no
StrictModes no
PermitRootLogin prohibit-password
# bash sources ~/.bashrc for sshd sessions unless SHLVL >= 2: keeps a slow developer .bashrc (pyenv
# init: 0.6 s) out of every step's timing. The robot's own sshd needs nothing of the kind.
SetEnv SHLVL=2
EOF
  [[ $(id -u) != 0 ]] || mkdir -p /run/sshd  # privilege separation folder sshd insists on as root
  /usr/sbin/sshd -f "$work/ssh/sshd_config" -E "$work/ssh/sshd.log" || { cat "$work/ssh/sshd.log" >&2; fail "sshd did not start"; }
  for _ in $(seq 50); do [[ -s $work/ssh/sshd.pid ]] && break; sleep 0.1; done
  [[ -s $work/ssh/sshd.pid ]] || fail "sshd did not write its pid"
  echo "setup: done (sshd pid $(cat "$work/ssh/sshd.pid"), port $port)"
}

cleanup() {
  local r
  for r in "$work"/robot_*; do [[ -d $r ]] && "$src/tests/deploy/fake_service.sh" "$r" stop || true; done
  [[ -s $work/ssh/sshd.pid ]] && kill "$(cat "$work/ssh/sshd.pid")" 2>/dev/null || true
  echo "cleanup: done"
}

# A fresh robot root with the signing key trusted and release a running and healthy.
robot=""
robot_with_a() {
  robot="$work/robot_$case_name"
  "$src/tests/deploy/fake_service.sh" "$robot" stop 2>/dev/null || true
  rm -rf "$robot" && mkdir -p "$robot"
  trap '"$src/tests/deploy/fake_service.sh" "$robot" stop || true' EXIT
  # shellcheck disable=SC2046
  "$flash" trust --target "$user_at" --root "$robot" --pubkey "$work/keys/bundle-signing.pub" $(ssh_opts) > "$work/$case_name.trust.log" 2>&1 ||
    { cat "$work/$case_name.trust.log" >&2; fail "trust failed"; }
  push "$work/bundles/a.tar.gz" "$work/$case_name.a.log" --pubkey "$work/keys/bundle-signing.pub" ||
    { cat "$work/$case_name.a.log" >&2; fail "push of release a failed"; }
  [[ $(readlink "$robot/current") == releases/1.0.0-a ]] || fail "current is not release a after its push"
}

push() {  # push BUNDLE LOG [extra options]
  local bundle="$1" log="$2"; shift 2
  # shellcheck disable=SC2046
  "$flash" push "$bundle" --target "$user_at" --root "$robot" $(ssh_opts) \
    --restart-command "$src/tests/deploy/fake_service.sh $robot restart" \
    --health-timeout 5 --healthy-for 1 --allow-reasons "$no_peers" "$@" > "$log" 2>&1
}

service_pid() { cat "$robot/state/service.pid"; }
assert_runs() {  # assert_runs VERSION: current link and the running process are VERSION
  [[ $(readlink "$robot/current") == "releases/$1" ]] || fail "current is $(readlink "$robot/current"), expected releases/$1"
  local pid; pid=$(service_pid)
  kill -0 "$pid" 2>/dev/null || fail "the service (pid $pid) is not running"
  [[ $(readlink -f "/proc/$pid/exe") == "$(readlink -f "$robot/releases/$1/bin/pointactd")" ]] ||
    fail "the running pointactd is $(readlink -f "/proc/$pid/exe"), not release $1's"
}

case_bundle_verify() {
  local pub="$work/keys/bundle-signing.pub" log="$work/verify.log"
  expect_in "$work/bundle_a.log" "release 1.0.0-a for (amd64|arm64), [0-9]+ files" "bundle summary"
  tar -xzOf "$work/bundles/a.tar.gz" MANIFEST > "$work/manifest_a"
  expect_in "$work/manifest_a" "^model_source_sha256 " "manifest model source hash"
  expect_in "$work/manifest_a" "^calibration_provenance .*camera_name=d435_front.*method=handeye_park" "manifest calibration provenance"
  expect_in "$work/manifest_a" "^file [0-9a-f]{64} 755 bin/pointactd$" "manifest entry of pointactd"
  tar -xzOf "$work/bundles/a.tar.gz" config/pointactd.yaml > "$work/config_a"
  expect_in "$work/config_a" "^  path: model.safetensors" "rewritten model.path"
  expect_in "$work/config_a" "^calibration: calibration.yaml" "rewritten calibration"
  "$flash" verify "$work/bundles/a.tar.gz" --pubkey "$pub" > "$log" 2>&1 || { cat "$log" >&2; fail "a good bundle did not verify"; }
  expect_in "$log" "signature good, [0-9]+ files match" "good verify"
  local bad want
  for bad in tampered:"HASH MISMATCH: config/model.safetensors" other_key:"BAD SIGNATURE" extra:"not in MANIFEST: bin/evil" \
    truncated:"truncated|corrupt|not a pointact bundle" mode:"unpacked as: file 777 bin/pointactd"; do
    want="${bad#*:}"
    if "$flash" verify "$work/bundles/${bad%%:*}.tar.gz" --pubkey "$pub" > "$log" 2>&1; then fail "${bad%%:*} bundle verified"; fi
    expect_in "$log" "$want" "${bad%%:*} bundle"
  done
  echo "bundle_verify: passed"
}

case_push_good() {
  robot_with_a
  local log="$work/push_good.a.log"
  expect_in "$log" "\[1/6\] verify here" "step 1 with --pubkey"
  expect_in "$log" "\[4/6\] verify on the robot" "step 4"
  expect_in "$log" "running: release 1.0.0-a's pointactd is pid [0-9]+" "the running binary checked"
  expect_in "$log" "signature good" "robot-side verification"
  expect_in "$log" "check passed" "pointactd --check from the slot"
  expect_in "$log" "health gate: passed" "health gate"
  expect_in "$log" "runs release 1.0.0-a, healthy" "push summary"
  assert_runs 1.0.0-a
  push "$work/bundles/b.tar.gz" "$work/push_good.b.log" || { cat "$work/push_good.b.log" >&2; fail "second push failed"; }
  assert_runs 1.0.0-b
  [[ $(readlink "$robot/previous") == releases/1.0.0-a ]] || fail "previous is not release a"
  # The switch's own restart ran recover (as ExecStartPre does), which saw the trial and left it alone.
  [[ $(cat "$robot/state/trial.seen_at_restart" 2>/dev/null) == "1.0.0-a 1.0.0-b - push" ]] ||
    fail "no trial marker 'a b - push' during the gate: $(cat "$robot/state/trial.seen_at_restart" 2>&1)"
  # shellcheck disable=SC2046
  "$flash" status --target "$user_at" --root "$robot" $(ssh_opts) > "$work/status.log" 2>&1 || { cat "$work/status.log" >&2; fail "status failed"; }
  expect_in "$work/status.log" "^current:  1.0.0-b" "status current"
  expect_in "$work/status.log" "^previous: 1.0.0-a" "status previous"
  expect_in "$work/status.log" "push 1.0.0-a -> 1.0.0-b ok" "status history"
  # shellcheck disable=SC2046
  "$flash" rollback --target "$user_at" --root "$robot" $(ssh_opts) --restart-command "$src/tests/deploy/fake_service.sh $robot restart" \
    --health-timeout 5 --healthy-for 1 --allow-reasons "$no_peers" > "$work/rollback.log" 2>&1 || { cat "$work/rollback.log" >&2; fail "rollback failed"; }
  assert_runs 1.0.0-a
  expect_in "$robot/state/history" "rollback 1.0.0-b -> 1.0.0-a ok" "rollback history"
  [[ ! -e $robot/state/trial ]] || fail "a passed gate left its trial marker"
  # A third release with --keep 2: the oldest that is neither current nor previous goes.
  push "$work/bundles/c.tar.gz" "$work/push_good.c.log" --keep 2 || { cat "$work/push_good.c.log" >&2; fail "third push failed"; }
  assert_runs 1.0.0-c
  [[ $(readlink "$robot/previous") == releases/1.0.0-a ]] || fail "previous is not release a after the third push"
  [[ ! -e $robot/releases/1.0.0-b ]] || fail "release b was not pruned with --keep 2"
  expect_in "$work/push_good.c.log" "prune: removed release 1.0.0-b" "prune message"
  echo "push_good: passed"
}

# expect_refused BUNDLE LOG REGEX...: the push fails, its log matches every REGEX, and release a keeps
# running untouched (same process: never restarted).
expect_refused() {
  local bundle="$1" log="$2" pid re; shift 2
  pid=$(service_pid)
  if push "$bundle" "$log"; then fail "$(basename "$bundle") was pushed"; fi
  for re in "$@"; do expect_in "$log" "$re" "$(basename "$bundle")"; done
  assert_runs 1.0.0-a
  [[ $(service_pid) == "$pid" ]] || fail "the service was restarted by the refused $(basename "$bundle")"
}

case_push_tampered() {
  robot_with_a
  expect_refused "$work/bundles/tampered.tar.gz" "$work/push_tampered.log" "HASH MISMATCH: config/model.safetensors" \
    "\[4/6\] verify on the robot: release 1.0.0-b refused.*nothing was switched"
  [[ ! -e $robot/releases/1.0.0-b ]] || fail "the tampered release got a slot"
  expect_refused "$work/bundles/other_key.tar.gz" "$work/push_other_key.log" "BAD SIGNATURE"
  echo "push_tampered: passed"
}

case_push_model_broken() {
  robot_with_a
  expect_refused "$work/bundles/broken.tar.gz" "$work/push_broken.log" \
    "\[5/6\] check: pointactd --check failed for release 1.0.0-broken.*nothing was switched" "model.safetensors"
  [[ ! -e $robot/releases/1.0.0-broken ]] || fail "the refused release kept its slot"
  echo "push_model_broken: passed"
}

case_push_unhealthy() {
  robot_with_a
  if push "$work/bundles/camera.tar.gz" "$work/push_unhealthy.log"; then fail "an unhealthy release was accepted"; fi
  local log="$work/push_unhealthy.log"
  expect_in "$log" "health gate FAILED: .*depth_stale" "why the gate failed"
  expect_in "$log" "rollback: health gate failed; switching back to 1.0.0-a" "rollback"
  expect_in "$log" "back on 1.0.0-a \(healthy again\)" "old release healthy"
  expect_in "$log" "\[6/6\] health gate: release 1.0.0-camera did not come up healthy; the robot rolled back" "the step"
  assert_runs 1.0.0-a
  expect_in "$robot/state/history" "push 1.0.0-a -> 1.0.0-camera ROLLED_BACK \(health gate failed" "history"
  echo "push_unhealthy: passed"
}

case_push_interrupted() {
  robot_with_a
  local pid; pid=$(service_pid)
  # An ssh client whose connection drops halfway through the upload (the one call that streams stdin).
  cat > "$work/dropping_ssh" <<'EOF'
#!/usr/bin/env bash
if [[ "$*" == *".part"* ]]; then
  { head -c 200000; sleep 30; } | ssh "$@" &
  ssh_pid=$!
  sleep 1
  kill -KILL "$ssh_pid" 2>/dev/null
  pkill -P $$ 2>/dev/null
  exit 255
fi
exec ssh "$@"
EOF
  chmod +x "$work/dropping_ssh"
  if push "$work/bundles/b.tar.gz" "$work/push_interrupted.log" --ssh-command "$work/dropping_ssh"; then fail "an interrupted push succeeded"; fi
  expect_in "$work/push_interrupted.log" "\[3/6\] upload: interrupted or incomplete; nothing was switched" "the step"
  assert_runs 1.0.0-a
  [[ $(service_pid) == "$pid" ]] || fail "the service was restarted"
  [[ ! -e $robot/releases/1.0.0-b ]] || fail "the interrupted release got a slot"
  [[ ! -e $robot/incoming/1.0.0-b.tar.gz ]] || fail "a partial upload was renamed as complete"
  push "$work/bundles/b.tar.gz" "$work/push_after.log" || { cat "$work/push_after.log" >&2; fail "the push after the interruption failed"; }
  assert_runs 1.0.0-b
  [[ -z $(ls -A "$robot/incoming") ]] || fail "incoming not cleaned: $(ls -A "$robot/incoming")"
  echo "push_interrupted: passed"
}

case_recover_after_reboot() {
  # What a reboot in the middle of a push's health gate leaves: current switched to c, the trial marker
  # "b c a push", no push running. recover (the A/B unit's ExecStartPre) must go back to a; while a switch
  # holds the lock it must do nothing.
  robot_with_a
  push "$work/bundles/b.tar.gz" "$work/recover.b.log" || { cat "$work/recover.b.log" >&2; fail "push of b failed"; }
  push "$work/bundles/c.tar.gz" "$work/recover.c.log" || { cat "$work/recover.c.log" >&2; fail "push of c failed"; }
  # current c, previous b; the interrupted switch was b -> c with a as b's previous.
  echo "1.0.0-b 1.0.0-c 1.0.0-a push" > "$robot/state/trial"
  flock "$robot/state/lock" env POINTACT_ROOT="$robot" bash "$robot/state/target.sh" recover > "$work/recover_locked.log" 2>&1
  [[ $(readlink "$robot/current") == releases/1.0.0-c && -e $robot/state/trial ]] ||
    fail "recover acted while a switch held the lock"
  POINTACT_ROOT="$robot" bash "$robot/state/target.sh" recover > "$work/recover.log" 2>&1 || { cat "$work/recover.log" >&2; fail "recover failed"; }
  expect_in "$work/recover.log" "health gate of 1.0.0-c never finished; current -> 1.0.0-b" "recover message"
  [[ $(readlink "$robot/current") == releases/1.0.0-b ]] || fail "recover did not switch back to b"
  [[ $(readlink "$robot/previous") == releases/1.0.0-a ]] || fail "recover did not restore previous (a): $(readlink "$robot/previous")"
  [[ ! -e $robot/state/trial ]] || fail "recover left the trial marker"
  expect_in "$robot/state/history" "push 1.0.0-b -> 1.0.0-c ROLLED_BACK \(its health gate never finished" "history"
  # Nothing to do without a marker.
  POINTACT_ROOT="$robot" bash "$robot/state/target.sh" recover > "$work/recover_none.log" 2>&1
  [[ ! -s $work/recover_none.log && $(readlink "$robot/current") == releases/1.0.0-b ]] || fail "recover without a marker changed something"
  # An interrupted manual rollback stays where it went.
  echo "1.0.0-c 1.0.0-b 1.0.0-a rollback" > "$robot/state/trial"
  POINTACT_ROOT="$robot" bash "$robot/state/target.sh" recover > "$work/recover_rb.log" 2>&1
  [[ $(readlink "$robot/current") == releases/1.0.0-b && ! -e $robot/state/trial ]] || fail "recover undid a manual rollback"
  expect_in "$robot/state/history" "rollback 1.0.0-c -> 1.0.0-b UNCONFIRMED" "rollback history"
  echo "recover_after_reboot: passed"
}

case_push_no_ssh() {
  robot="$work/robot_no_ssh"
  local log="$work/push_no_ssh.log" closed
  closed=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  if "$flash" push "$work/bundles/a.tar.gz" --target "$user_at" --root "$robot" --port "$closed" > "$log" 2>&1; then
    fail "a push to a closed port succeeded"
  fi
  expect_in "$log" "\[2/6\] connect" "the step"
  expect_in "$log" "connect: cannot reach $user_at over ssh \(port $closed\).*Nothing was changed" "the message"
  [[ ! -e $robot ]] || fail "something was created for an unreachable robot"
  echo "push_no_ssh: passed"
}

case "$case_name" in
  setup) setup ;;
  cleanup) cleanup ;;
  bundle_verify | push_good | push_tampered | push_model_broken | push_unhealthy | push_interrupted | push_no_ssh | \
    recover_after_reboot)
    [[ -s $work/ssh/port ]] || fail "no fixture: run the setup case first"
    "case_$case_name" ;;
  *) fail "unknown case $case_name" ;;
esac
