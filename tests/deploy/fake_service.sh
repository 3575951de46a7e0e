#!/usr/bin/env bash
# Stands in for systemd in the flash tests (the test's ssh target has no service manager):
# `fake_service.sh ROOT restart` stops the pointactd it started last and starts ROOT/current's, detached
# from the ssh session, with its log in ROOT/state/pointactd.log.
set -euo pipefail
root="$1"
pidfile="$root/state/service.pid"
stop() {
  if [[ -f $pidfile ]]; then
    local pid; pid=$(cat "$pidfile")
    if kill -0 "$pid" 2>/dev/null; then
      kill -TERM "$pid"
      for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.05; done
      kill -KILL "$pid" 2>/dev/null || true
    fi
    rm -f "$pidfile"
  fi
}
case "$2" in
  restart)
    stop
    # As the A/B unit's ExecStartPre does before every start; and what it saw, for the tests.
    [[ ! -f $root/state/trial ]] || cp "$root/state/trial" "$root/state/trial.seen_at_restart"
    POINTACT_ROOT="$root" bash "$root/state/target.sh" recover
    [[ -x $root/current/bin/pointactd ]] || { echo "fake_service: no current release" >&2; exit 1; }
    cur=$(readlink -f "$root/current")
    setsid "$cur/bin/pointactd" --config "$cur/config/pointactd.yaml" < /dev/null >> "$root/state/pointactd.log" 2>&1 &
    echo $! > "$pidfile"
    echo "fake_service: started $(basename "$cur") as pid $!"
    ;;
  stop) stop ;;
  *) echo "fake_service: unknown command $2" >&2; exit 2 ;;
esac
