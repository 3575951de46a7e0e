"""pointactd under a stand-in systemd: with NOTIFY_SOCKET and WATCHDOG_USEC set it must send READY=1
once its control loop ticks, WATCHDOG=1 while it ticks, and STOPPING=1 on SIGTERM, then exit 0.
Usage: check_sd_notify.py POINTACTD CONFIG"""
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

pointactd, config = sys.argv[1], sys.argv[2]
with tempfile.TemporaryDirectory() as tmp:
    path = os.path.join(tmp, "notify")
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(path)
    sock.settimeout(0.2)
    env = dict(os.environ, NOTIFY_SOCKET=path, WATCHDOG_USEC="400000")
    proc = subprocess.Popen([pointactd, "--config", config], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    messages = []
    start = time.monotonic()
    while time.monotonic() - start < 4.0:
        try:
            messages.append((time.monotonic() - start, sock.recv(4096).decode()))
        except socket.timeout:
            pass
    proc.send_signal(signal.SIGTERM)
    try:
        out, _ = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        sys.exit("FAIL: pointactd did not stop within 10 s of SIGTERM")
    try:
        while True:
            messages.append((time.monotonic() - start, sock.recv(4096).decode()))
    except socket.timeout:
        pass

texts = [m for _, m in messages]
print("\n".join(f"{t:6.2f} s  {m!r}" for t, m in messages[:8]), "\n...", len(messages), "messages")
ready = [i for i, m in enumerate(texts) if m.startswith("READY=1")]
if proc.returncode != 0:
    sys.exit(f"FAIL: pointactd exited {proc.returncode}:\n{out}")
if len(ready) != 1:
    sys.exit(f"FAIL: expected one READY=1, got {len(ready)}")
pings_after_ready = [m for m in texts[ready[0]:] if m == "WATCHDOG=1"]
# 0.2 s ping period over the ~3 s after READY: at least 8 pings, unless the loop stalled.
if len(pings_after_ready) < 8:
    sys.exit(f"FAIL: only {len(pings_after_ready)} WATCHDOG=1 after READY=1")
if not texts or texts[-1] != "STOPPING=1":
    sys.exit(f"FAIL: the last message is {texts[-1] if texts else None!r}, not STOPPING=1")
if "systemd notify with watchdog" not in out:
    sys.exit("FAIL: pointactd did not say it runs under systemd notify with a watchdog:\n" + out)
print("sd_notify: READY once, %d pings, STOPPING at the end: passed" % len(pings_after_ready))
