#!/usr/bin/env bash
# The robot-side half of pointact-flash: verifies a bundle against the robot's own signing key, installs
# it into a release slot, switches the `current` link atomically, restarts the service, runs the
# health gate and rolls back by itself. pointact-flash copies this file to ROOT/state/target.sh and runs
# it over ssh; `verify-archive` is also used offline. Needs bash, coreutils, tar, gzip, openssl, flock.
#
# ROOT layout:  releases/<version>/   one unpacked, verified bundle each (bin lib share config MANIFEST)
#               current, previous    links to releases/<version>, switched by rename (atomic)
#               incoming/            uploads in progress (an interrupted push leaves only these)
#               trust/bundle-signing.pub   the key bundles must be signed with
#               state/history        one line per switch and its outcome; state/lock
#               state/trial          "FROM TO PREVIOUS ACTION" while a switch waits for its health gate: if
#                                    the robot reboots or loses power then, `recover` (the A/B unit's
#                                    ExecStartPre) switches back to FROM before the service starts
set -euo pipefail
shopt -s inherit_errexit

root="${POINTACT_ROOT:-/opt/pointact}"
restart_cmd="${POINTACT_RESTART:-systemctl reset-failed pointactd.service 2>/dev/null; systemctl restart pointactd.service}"
health_timeout="${POINTACT_HEALTH_TIMEOUT:-60}"
healthy_for="${POINTACT_HEALTHY_FOR:-3}"
allow_reasons="${POINTACT_ALLOW_REASONS:-none}"
keep="${POINTACT_KEEP:-3}"

say() { echo "  robot: $*"; }
fail() { echo "  robot: $*" >&2; exit 1; }
now() { date -u +%Y-%m-%dT%H:%M:%SZ; }
log_history() { echo "$(now) $*" >> "$root/state/history"; }

lock() {  # one pointact-flash at a time per robot
  exec 9> "$root/state/lock"
  flock -n 9 || fail "another pointact-flash is working on this robot (ROOT/state/lock); try again when it is done"
}

release_of() {  # the version a link points at, "" if none
  local l="$root/$1"
  [[ -L $l ]] || { echo ""; return; }
  basename "$(readlink "$l")"
}

set_link() {  # set_link NAME VERSION|"" : atomic switch by rename(2), on disk before it returns
  if [[ -z $2 ]]; then rm -f "$root/$1" || return 1; sync -f "$root" 2>/dev/null || sync; return 0; fi
  ln -sfn "releases/$2" "$root/.$1.new" || return 1
  mv -Tf "$root/.$1.new" "$root/$1" || return 1
  sync -f "$root" 2>/dev/null || sync
  [[ $(release_of "$1") == "$2" ]]
}

# The pointactd processes running the binary of release $1 (by /proc/PID/exe), space separated.
release_pids() {
  local exe want out="" p
  want=$(readlink -f "$root/releases/$1/bin/pointactd")
  for p in /proc/[0-9]*; do
    exe=$(readlink -f "$p/exe" 2>/dev/null) || continue
    [[ $exe != "$want" ]] || out+="${p#/proc/} "
  done
  echo "$out"
}

deb_arch() {
  case "$(uname -m)" in
    x86_64) echo amd64 ;;
    aarch64 | arm64) echo arm64 ;;
    *) uname -m ;;
  esac
}

# verify-archive BUNDLE PUBKEY DEST: signature, then the archive's listing against MANIFEST, then every
# hash, mode and link of what it unpacked into DEST (which must not exist).
verify_archive() {
  local bundle="$1" pub="$2" dest="$3"
  [[ -f $bundle ]] || fail "verify: $bundle: no such file"
  [[ -f $pub ]] || fail "verify: no bundle-signing key at $pub (pointact-flash trust --pubkey PUB)"
  [[ ! -e $dest ]] || fail "verify: $dest exists"
  mkdir -p "$dest"
  local meta="$dest.meta"
  rm -rf "$meta" && mkdir -p "$meta"
  tar -xzf "$bundle" -C "$meta" MANIFEST MANIFEST.sig 2>/dev/null ||
    fail "verify: $(basename "$bundle") is not a pointact bundle (no MANIFEST and MANIFEST.sig, or not a tar.gz)"
  if ! openssl pkeyutl -verify -pubin -inkey "$pub" -rawin -in "$meta/MANIFEST" -sigfile "$meta/MANIFEST.sig" >/dev/null 2>&1; then
    rm -rf "$meta"
    fail "verify: BAD SIGNATURE: MANIFEST of $(basename "$bundle") is not signed by the key $pub"
  fi
  local m="$meta/MANIFEST"
  [[ $(head -1 "$m") == "pointact-bundle 1" ]] || fail "verify: unknown bundle format '$(head -1 "$m")'"

  # The listing: only names MANIFEST holds, only files, folders and links.
  # Every MANIFEST line has a known shape (a malformed line must not slip past the checks below).
  local bad_line
  bad_line=$(awk 'NR > 1 && !($1 == "file" && NF == 4 && $2 ~ /^[0-9a-f]+$/ && length($2) == 64 && $3 ~ /^(755|644|640)$/) &&
    !($1 == "dir" && NF == 3 && $2 == "755") && !($1 == "link" && NF == 3) &&
    !($1 ~ /^(version|git|arch|multiarch|created|model_sha256|model_source_sha256|calibration_sha256|calibration_provenance|security)$/) {
      print NR ": " $0; exit}' "$m")
  [[ -z $bad_line ]] || fail "verify: MANIFEST line $bad_line is malformed (or a mode other than 755/644/640)"
  local listing expected
  listing=$(tar -tzvf "$bundle" 2>/dev/null) || fail "verify: $(basename "$bundle") is truncated or corrupt (tar cannot list it)"
  if grep -qvE '^[-dl]' <<< "$listing"; then fail "verify: the archive holds something other than files, folders and links"; fi
  if grep -E ' MANIFEST(\.sig)?$' <<< "$listing" | grep -qv '^-'; then fail "verify: MANIFEST or MANIFEST.sig is not a regular file"; fi
  expected=$( (echo MANIFEST; echo MANIFEST.sig; awk '$1 == "file" {print $4} $1 == "dir" {print $3} $1 == "link" {print $3}' "$m") | sort)
  local names
  names=$(tar -tzf "$bundle" | sed -e 's#^\./##' -e 's#/$##' | grep -v '^$' | sort)
  if [[ $names != "$expected" ]]; then
    local extra missing
    extra=$(comm -13 <(echo "$expected") <(echo "$names") | sed -n 1,5p | tr '\n' ' ')
    missing=$(comm -23 <(echo "$expected") <(echo "$names") | sed -n 1,5p | tr '\n' ' ')
    fail "verify: archive and MANIFEST disagree${extra:+; not in MANIFEST: $extra}${missing:+; missing: $missing}"
  fi

  tar -xzpf "$bundle" -C "$dest" --no-same-owner 2>/dev/null || fail "verify: unpacking $(basename "$bundle") failed (truncated?)"
  # Every hash in one sha256sum, every mode and link in one find (a process per file is slow here).
  local bad=0 n problems checked ok_count
  n=$(grep -c '^file ' "$m")
  checked=$(cd "$dest" && awk '$1 == "file" {print $2 "  " $4}' "$m" | sha256sum -c 2>/dev/null || true)
  ok_count=$(grep -c ': OK$' <<< "$checked" || true)
  problems=$(grep -v ': OK$' <<< "$checked" | grep -v '^$' | sed 's/: FAILED.*$//; s/^/HASH MISMATCH: /' || true)
  ((ok_count == n)) || [[ -n $problems ]] || problems="only $ok_count of $n files could be checked"
  local actual expected_meta
  actual=$(cd "$dest" && find . -mindepth 1 ! -path ./MANIFEST ! -path ./MANIFEST.sig \( \( -type l -printf 'link %l %P\n' \) -o \
    \( -type d -printf 'dir %m %P\n' \) -o \( -type f -printf 'file %m %P\n' \) -o -printf 'other - %P\n' \) | LC_ALL=C sort -k3)
  expected_meta=$(awk '$1 == "file" {print "file", $3, $4; next} $1 == "dir" || $1 == "link" {print}' "$m" | LC_ALL=C sort -k3)
  if [[ $actual != "$expected_meta" ]]; then
    problems+=$'\n'$(diff <(echo "$expected_meta") <(echo "$actual") | awk '/^>/ {print "unpacked as: " $2 " " $3 " " $4} /^</ {print "MANIFEST says: " $2 " " $3 " " $4}' | sed -n 1,6p || true)
  fi
  if awk '$1 == "link" && ($2 ~ /^\// || $2 ~ /\.\./) {found = 1} END {exit !found}' "$m"; then
    problems+=$'\n'"a link in MANIFEST leaves the tree"
  fi
  if [[ -n ${problems//$'\n'/} ]]; then
    grep -v '^$' <<< "$problems" | sed 's/^/  robot: verify: /' >&2
    bad=1
  fi
  mv "$meta/MANIFEST.sig" "$dest/MANIFEST.sig" && mv "$meta/MANIFEST" "$dest/MANIFEST.checked" && rmdir "$meta"
  cmp -s "$dest/MANIFEST" "$dest/MANIFEST.checked" || bad=1
  rm -f "$dest/MANIFEST.checked"
  ((bad == 0)) || fail "verify: $(basename "$bundle") does not match its signed MANIFEST"
  say "verify: signature good, $n files match their hashes and modes ($(awk '$1 == "version" {print $2}' "$dest/MANIFEST"), $(awk '$1 == "arch" {print $2}' "$dest/MANIFEST"))"
}

manifest_field() { awk -v k="$2" '$1 == k {sub(/^[^ ]+ /, ""); print; exit}' "$1/MANIFEST"; }

cmd_install() {
  local v="$1" slot="$root/releases/$1" tar="$root/incoming/$1.tar.gz"
  lock
  # Leftovers of interrupted pushes: this version's, and any older than 30 minutes (a push to this robot
  # from another workstation may be uploading right now).
  find "$root/incoming" -mindepth 1 -maxdepth 1 ! -name "$v.tar.gz" \( -name "$v.*" -o -mmin +30 \) -exec rm -rf {} + 2>/dev/null || true
  [[ -f $tar ]] || fail "install: $tar missing (upload incomplete)"
  local staging="$root/incoming/$v.d"
  if ! (verify_archive "$tar" "$root/trust/bundle-signing.pub" "$staging"); then
    rm -rf "$staging" "$staging.meta" "$tar"  # a refused upload is not kept
    exit 1
  fi
  local arch
  if [[ $(manifest_field "$staging" version) != "$v" ]]; then
    rm -rf "$staging" "$tar"
    fail "install: the signed MANIFEST says version $(manifest_field "$staging" version), the upload was named $v"
  fi
  arch=$(manifest_field "$staging" arch)
  if [[ $arch != "$(deb_arch)" ]]; then
    rm -rf "$staging" "$tar"
    fail "install: release $v is built for $arch, this robot is $(deb_arch)"
  fi
  if [[ -d $slot ]]; then
    if cmp -s "$slot/MANIFEST" "$staging/MANIFEST"; then
      say "install: release $v is already on the robot with the same MANIFEST; reusing it"
      rm -rf "$staging" "$tar"
      return
    fi
    rm -rf "$staging" "$tar"
    fail "install: a different release named $v is already on the robot; bundle again with another --version"
  fi
  mv -T "$staging" "$slot"
  touch "$slot"  # the install time orders releases (tar restored the build's times)
  rm -f "$tar"
  sync -f "$slot" 2>/dev/null || sync  # on disk before anything can switch to it
  say "install: $slot"
}

cmd_check() {
  local slot="$root/releases/$1"
  [[ -d $slot ]] || fail "check: release $1 is not installed"
  local rc=0
  "$slot/bin/pointactd" --config "$slot/config/pointactd.yaml" --check 2>&1 | sed 's/^/  robot: /' || rc=$?  # pipefail: pointactd's status
  if ((rc != 0)); then
    # A release that fails its check was never switched to: its slot goes, so a fixed bundle of the same
    # version can be pushed.
    if [[ $(release_of current) != "$1" && $(release_of previous) != "$1" ]]; then rm -rf "${slot:?}"; fi
    return "$rc"
  fi
  # The gate's own options, by the binary that will use them (a misspelt reason must not cause a rollback):
  # a 0.1 s gate fails for lack of Health (1); only a usage error (2) counts here.
  local out
  out=$("$slot/bin/pointactd" --config "$slot/config/pointactd.yaml" --wait-healthy 0.1 --healthy-for "$healthy_for" \
    --allow-reasons "$allow_reasons" 2>&1) || rc=$?
  if ((rc == 2)); then
    echo "$out" | sed 's/^/  robot: /' >&2
    fail "check: the health gate options are refused (--healthy-for $healthy_for --allow-reasons $allow_reasons)"
  fi
  return 0
}

restart_service() {
  say "restart: $restart_cmd"
  local rc=0
  { bash -c "$restart_cmd" 2>&1 | sed 's/^/  robot:   /'; } 9>&- || rc=$?
  return "$rc"
}

running_check() {  # running_check VERSION: its pointactd is running (within 5 s of a restart)
  local pids i
  for i in $(seq 50); do
    pids=$(release_pids "$1")
    if [[ -n $pids ]]; then say "running: release $1's pointactd is pid ${pids% }"; return 0; fi
    sleep 0.1
  done
  say "running: no process runs $root/releases/$1/bin/pointactd"
  return 1
}

health_gate() {  # health_gate VERSION: 0 if its pointactd came up healthy
  local slot="$root/releases/$1" rc=0
  { "$slot/bin/pointactd" --config "$slot/config/pointactd.yaml" --wait-healthy "$health_timeout" \
    --healthy-for "$healthy_for" --allow-reasons "$allow_reasons" 2>&1 | sed 's/^/  robot: /'; } 9>&- || rc=$?
  return "$rc"
}

clear_trial() {  # on disk before the outcome is logged: a power cut must not bring a passed trial back
  rm -f "$root/state/trial"
  sync -f "$root/state" 2>/dev/null || sync
}

# bring_up VERSION: restart the service, check that VERSION's binary is what runs, and gate its Health.
# 0 if all passed; else 1 with the reason in $why.
why=""
bring_up() {
  why=""
  if ! restart_service; then
    why="the restart command failed"
  elif ! running_check "$1"; then
    why="release $1's pointactd is not running after the restart"
  elif ! health_gate "$1"; then
    why="health gate failed"
  elif ! running_check "$1"; then
    why="release $1's pointactd stopped during the health gate"
  fi
  [[ -z $why ]]
}

# switch_to FROM TO PREV_AFTER ACTION: switch, restart, gate; on failure back to FROM. 0 ok, 3 rolled back,
# 1 failed with nothing to go back to.
switch_to() {
  local from="$1" to="$2" prev_before="$3" action="$4"
  if [[ -n $from && $from != "$to" ]]; then
    { echo "$from $to ${prev_before:--} $action" > "$root/state/trial.new" && mv -f "$root/state/trial.new" "$root/state/trial"; } ||
      fail "switch: cannot write $root/state/trial (disk full? read-only?); nothing was switched"
    sync -f "$root/state" 2>/dev/null || sync
  fi
  set_link current "$to" || { log_history "$action ${from:-none} -> $to FAILED (cannot switch current)"; fail "switch: cannot switch current to $to (disk full? read-only?); still on ${from:-none}"; }
  if [[ -n $from && $from != "$to" ]]; then set_link previous "$from" || say "switch: cannot set previous -> $from"; fi
  say "switch: current -> $to${from:+ (was $from)}"
  if bring_up "$to"; then
    clear_trial
    log_history "$action ${from:-none} -> $to ok"
    say "switch: release $to is healthy"
    return 0
  fi
  if [[ -z $from || $from == "$to" ]]; then
    log_history "$action ${from:-none} -> $to FAILED ($why; no previous release to go back to)"
    say "switch: $why and there is no previous release to go back to: the robot stays on $to"
    return 4
  fi
  say "rollback: $why; switching back to $from"
  set_link current "$from"
  set_link previous "$prev_before"
  local failed_why="$why" back="healthy again"
  bring_up "$from" || back="NOT healthy either: $why; check the robot's peers (pointactd Health)"
  why="$failed_why"
  clear_trial
  log_history "$action ${from} -> $to ROLLED_BACK ($why; back on $from: $back)"
  say "rollback: back on $from ($back)"
  return 3
}

cmd_activate() {
  local v="$1"
  # Keep going if the ssh connection drops: the robot must never be left half switched.
  trap '' HUP PIPE
  exec > >(tee -a "$root/state/activate.log" --output-error=warn-nopipe) 2>&1
  echo "=== $(now) activate $v"
  lock
  [[ -d $root/releases/$v ]] || fail "activate: release $v is not installed"
  local cur prev
  cur=$(release_of current)
  prev=$(release_of previous)
  local rc=0
  switch_to "$cur" "$v" "$prev" push || rc=$?
  if ((rc == 0 || rc == 3)); then prune_releases || say "prune: failed (harmless: releases left in place)"; fi
  return "$rc"
}

# recover: run before pointactd starts (the A/B unit's ExecStartPre). A trial left behind means the
# health gate never finished (reboot, power loss, a killed push): go back to the release it came from.
# While a switch holds the lock, this start is that switch's own restart, and nothing is done.
cmd_recover() {
  [[ -f $root/state/trial ]] || return 0
  exec 9> "$root/state/lock"
  flock -n 9 || return 0
  local from to prev action
  read -r from to prev action < "$root/state/trial" || true
  [[ $prev != - ]] || prev=""
  if [[ $action == rollback ]]; then
    # A manual rollback went to the release believed good; going back would restore the one rolled away from.
    log_history "rollback $from -> $to UNCONFIRMED (its health gate never finished; staying on $to)"
    say "recover: the rollback to $to was not confirmed healthy; staying on it"
  elif [[ -n $from && -d $root/releases/$from && $(release_of current) == "$to" ]]; then
    set_link current "$from" || fail "recover: cannot switch current back to $from"
    set_link previous "$prev" || say "recover: cannot set previous back to ${prev:-none}"
    log_history "$action $from -> $to ROLLED_BACK (its health gate never finished: reboot, power loss or a killed push; recovered at service start)"
    say "recover: the health gate of $to never finished; current -> $from"
  fi
  clear_trial
}

cmd_rollback() {
  lock
  local cur prev
  cur=$(release_of current)
  prev=$(release_of previous)
  [[ -n $prev && -d $root/releases/$prev ]] || fail "rollback: no previous release on this robot (current: ${cur:-none})"
  say "rollback: $cur -> $prev"
  local rc=0
  switch_to "$cur" "$prev" "$prev" rollback || rc=$?
  # A manual rollback that went back leaves the links as they were.
  [[ $rc != 3 ]] || set_link previous "$prev"
  return "$rc"
}

prune_releases() {  # keep $keep slots: current and previous always, then the newest installed
  local cur prev kept=0 v
  cur=$(release_of current)
  prev=$(release_of previous)
  [[ -z $cur ]] || kept=$((kept + 1))
  [[ -z $prev || $prev == "$cur" ]] || kept=$((kept + 1))
  while read -r v; do
    [[ -n $v && $v != "$cur" && $v != "$prev" ]] || continue
    if ((kept < keep)); then
      kept=$((kept + 1))
    else
      rm -rf "${root:?}/releases/$v"
      say "prune: removed release $v"
    fi
  done < <(ls -1t "$root/releases")
}

cmd_status() {
  local cur prev v mark
  cur=$(release_of current)
  prev=$(release_of previous)
  echo "robot: $(hostname) ($(deb_arch)), root $root"
  echo "current:  ${cur:-none}"
  echo "previous: ${prev:-none}"
  echo "releases (newest first):"
  while read -r v; do
    [[ -n $v ]] || continue
    mark="  "
    [[ $v != "$prev" ]] || mark="p "
    [[ $v != "$cur" ]] || mark="* "
    printf '  %s%-40s %s git %.10s, model %.12s, calibration %s, created %s\n' "$mark" "$v" \
      "$(manifest_field "$root/releases/$v" arch)" "$(manifest_field "$root/releases/$v" git)" \
      "$(manifest_field "$root/releases/$v" model_sha256)" \
      "$(manifest_field "$root/releases/$v" calibration_provenance | cut -c1-60)" \
      "$(manifest_field "$root/releases/$v" created)"
  done < <(ls -1t "$root/releases" 2>/dev/null)
  echo "last switches:"
  if [[ -s $root/state/history ]]; then tail -5 "$root/state/history" | sed 's/^/  /'; else echo "  none"; fi
  if [[ -d $root/incoming ]] && [[ -n $(ls -A "$root/incoming" 2>/dev/null) ]]; then
    echo "incoming: $(ls -A "$root/incoming" | tr '\n' ' ')(an interrupted push; removed by the next one)"
  fi
}

(($#)) || fail "usage: target.sh verify-archive|install|check|activate|rollback|recover|status ..."
cmd="$1"; shift
case "$cmd" in
  verify-archive) verify_archive "$@" ;;
  install) cmd_install "$@" ;;
  check) cmd_check "$@" ;;
  activate) cmd_activate "$@" ;;
  rollback) cmd_rollback ;;
  recover) cmd_recover ;;
  status) cmd_status ;;
  *) fail "unknown command '$cmd'" ;;
esac
