#!/usr/bin/env bash
# DDS Security end to end on loopback (issue 16's threat list against the secure configuration).
# Usage: security_test.sh CASE BUILD_TEST_DIR POINTACTD SECURE_PEER POINTACT_SECURITY MODEL CALIBRATION
#   setup            the files of pointact-security init --rig, and broken variants of them
#   check-ok         pointactd --check accepts a secure config
#   check-refusals   expired certificate, permissions of another subject, identity of another CA,
#                    altered governance, a missing file, secure profile without security: each refused
#                    by pointactd --check with its own message
#   attacks          pointactd secure; an unauthenticated participant spoofs every input and listens to
#                    every output; an authenticated operator tries to ground; the arm's side counts chunks
set -euo pipefail
case_name="$1" dir="$2" pointactd="$3" peer="$4" security="$5" model="$6" calibration="$7"
sec="$dir/sec"
fail() { echo "FAIL: $*" >&2; exit 1; }

config() {  # config NAME DOMAIN PROFILE [SECURITY_DIR ROLE]
  {
    printf 'model:\n  path: %s\n  threads: 1\ncalibration: %s\ndds:\n  domain: %s\n  profile: %s\n' \
      "$model" "$calibration" "$2" "$3"
    if [[ $# -ge 5 ]]; then printf '  security:\n    dir: %s\n    role: %s\n' "$4" "$5"; fi
    printf 'health:\n  rate_hz: 10\n'
  } > "$dir/$1.yaml"
  echo "$dir/$1.yaml"
}

expect_check_fails() {  # NAME REGEX CONFIG
  local out rc=0
  out=$("$pointactd" --config "$3" --check 2>&1) || rc=$?
  [[ $rc -eq 1 ]] || fail "$1: pointactd --check exited $rc, expected 1: $out"
  grep -qE "$2" <<< "$out" || fail "$1: the message does not say /$2/: $out"
  echo "ok: $1 refused: $(grep -m1 -E "$2" <<< "$out")"
}

case "$case_name" in
  setup)
    rm -rf "$dir"/sec*
    "$security" init --out "$sec" --rig --days 30 > /dev/null
    cp -r "$sec" "$dir/sec_expired"
    "$security" issue pointactd --dir "$dir/sec_expired" --days -1 > /dev/null
    cp -r "$sec" "$dir/sec_wrong_subject"
    cp "$sec/arm.permissions.p7s" "$dir/sec_wrong_subject/pointactd.permissions.p7s"
    "$security" init --out "$dir/sec_other_ca" > /dev/null
    cp -r "$sec" "$dir/sec_foreign_identity"
    cp "$dir/sec_other_ca/pointactd.pem" "$dir/sec_other_ca/pointactd.key" "$dir/sec_foreign_identity/"
    cp -r "$sec" "$dir/sec_tampered"
    sed -i 's#<data_protection_kind>ENCRYPT</data_protection_kind>#<data_protection_kind>NONE</data_protection_kind>#' \
      "$dir/sec_tampered/governance.p7s"
    cp -r "$sec" "$dir/sec_missing_key"
    rm "$dir/sec_missing_key/pointactd.key"
    "$security" check pointactd --dir "$sec"
    ;;
  check-ok)
    out=$("$pointactd" --config "$(config ok 98 loopback "$sec" pointactd)" --check 2>&1) || fail "secure --check: $out"
    grep -q "check passed" <<< "$out" || fail "no 'check passed': $out"
    echo "ok: secure config accepted"
    ;;
  check-refusals)
    expect_check_fails "expired certificate" "certificate has expired" "$(config expired 99 loopback "$dir/sec_expired" pointactd)"
    expect_check_fails "permissions of another subject" "Subject name is invalid" \
      "$(config wrong_subject 99 loopback "$dir/sec_wrong_subject" pointactd)"
    expect_check_fails "identity of another CA" "participant refused: .*(certificate|Certificate)" \
      "$(config foreign 99 loopback "$dir/sec_foreign_identity" pointactd)"
    expect_check_fails "altered governance" "participant refused: .*(governance|Governance|PKCS7|signature)" \
      "$(config tampered 99 loopback "$dir/sec_tampered" pointactd)"
    expect_check_fails "missing private key" "pointactd.key of role 'pointactd' is missing or unreadable" \
      "$(config missing 99 loopback "$dir/sec_missing_key" pointactd)"
    expect_check_fails "secure profile without security" "secure needs dds.security" "$(config plain_secure 99 secure)"
    ;;
  attacks)
    domain=100
    cfg=$(config victim $domain loopback "$sec" pointactd)
    "$pointactd" --config "$cfg" > "$dir/victim.log" 2>&1 &
    victim=$!
    trap 'kill $victim 2>/dev/null || true; wait 2>/dev/null || true' EXIT
    sleep 2
    kill -0 $victim 2>/dev/null || fail "pointactd did not start: $(cat "$dir/victim.log")"
    # 1. No identity: every input spoofed, every output listened to, while the arm's side and an
    #    operator watch. Nothing may arrive in either direction.
    "$peer" watch-chunks --domain $domain --security "$sec" --role arm --seconds 7 > "$dir/arm_side.txt" &
    arm_side=$!
    "$peer" watch-health --domain $domain --security "$sec" --role operator --seconds 7 > "$dir/operator.txt" &
    operator=$!
    sleep 1
    "$peer" spoof --domain $domain --seconds 5 > "$dir/unauthenticated.txt"
    wait $arm_side $operator
    cat "$dir/unauthenticated.txt" "$dir/arm_side.txt" "$dir/operator.txt"
    grep -q "^participant: no identity" "$dir/unauthenticated.txt" || fail "the attacker did not start"
    grep -q "^sent: [1-9]" "$dir/unauthenticated.txt" || fail "the attacker sent nothing (the test would prove nothing)"
    for topic in action_chunk health vlm_image; do
      grep -q "^received $topic: 0$" "$dir/unauthenticated.txt" || fail "an unauthenticated participant received $topic"
    done
    grep -q "^health samples: [1-9]" "$dir/operator.txt" || fail "the operator heard no Health from pointactd"
    grep -q "^last episode: 0$" "$dir/operator.txt" || fail "the spoofed instruction reached pointactd"
    grep -q "^last reasons: .*state_missing" "$dir/operator.txt" || fail "the spoofed robot_state reached pointactd"
    grep -q "^last reasons: .*features_missing" "$dir/operator.txt" || fail "the spoofed features reached pointactd"
    grep -q "^action_chunk spoofed: 0$" "$dir/arm_side.txt" || fail "a spoofed action_chunk reached the arm's side"
    echo "ok: an unauthenticated participant reached nothing and heard nothing"
    # 2. Authenticated, without the permission: the operator may instruct, never ground or command.
    "$peer" spoof --domain $domain --security "$sec" --role operator --seconds 2 > "$dir/operator_spoof.txt"
    cat "$dir/operator_spoof.txt"
    for topic in rt/pointact/grounding rt/pointact/robot_state rt/pointact/action_chunk rt/pointact/vl_features; do
      grep -q "^refused: $topic: .*Not Allowed By Security" "$dir/operator_spoof.txt" ||
        fail "the operator could open a writer on $topic"
    done
    echo "ok: an authenticated operator cannot ground, report robot state, command motion or send features"
    # 3. Positive control: the same spoofer with the rig's identity does reach pointactd, so the checks
    #    above can fail.
    "$peer" watch-health --domain $domain --security "$sec" --role operator --seconds 4 > "$dir/control.txt" &
    operator=$!
    "$peer" spoof --domain $domain --security "$sec" --role rig --seconds 3 > "$dir/rig_spoof.txt"
    wait $operator
    cat "$dir/control.txt"
    grep -q "^last episode: 666$" "$dir/control.txt" ||
      fail "an authorised peer's instruction did not reach pointactd: the negative checks prove nothing"
    echo "ok: positive control: an authorised peer's instruction reaches pointactd"
    kill -0 $victim 2>/dev/null || fail "pointactd died: $(tail -5 "$dir/victim.log")"
    ;;
  *) fail "unknown case $case_name" ;;
esac
