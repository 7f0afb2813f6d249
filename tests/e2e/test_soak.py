#!/usr/bin/env python3
"""Soak: mien-device -> mien-host over UDP on loopback for a long time, through
a relay that drops 1 % of the datagrams and holds back another 1 % until
after the next one (reordering). Sampled every second: both processes'
resident memory (VmRSS) and open file descriptors.

Checks:
  - every frame the host recorded is byte for byte the device's frame of the
    same sequence number (nothing corrupted, nothing invented);
  - the host got every frame the relay passed on (dropped ones excepted);
  - neither side's RSS grows: the median of the last quarter of the run is
    within 2 MiB of the median of the second quarter (the first is warm-up);
  - neither side's descriptor count grows: the fewest open in the last
    quarter is at most the most open in the second.

--seconds 600 is the opt-in soak (CTest label "soak"); the default suite
runs --seconds 20 (label "e2e")."""

import argparse
import json
import os
import random
import shutil
import socket
import statistics
import subprocess
import sys
import threading
import time

from e2e_common import free_udp_port


def rss_kib(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def fd_count(pid):
    try:
        return len(os.listdir(f"/proc/{pid}/fd"))
    except OSError:
        return None


def main():
    ap = argparse.ArgumentParser()
    for a in ("--device", "--host", "--image", "--work"):
        ap.add_argument(a, required=True)
    ap.add_argument("--seconds", type=float, default=20)
    args = ap.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    fps = 30
    frames = int(args.seconds * fps)

    relay_in = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    relay_in.bind(("127.0.0.1", 0))
    relay_in.settimeout(0.2)
    in_port = relay_in.getsockname()[1]
    out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    stop = threading.Event()
    counts = {"in": 0, "dropped": 0, "reordered": 0, "forwarded": 0}
    host_port = free_udp_port()
    rng = random.Random(7)

    def relay():
        held = None
        while not stop.is_set():
            try:
                data = relay_in.recv(2048)
            except socket.timeout:
                continue
            counts["in"] += 1
            r = rng.random()
            if r < 0.01:
                counts["dropped"] += 1
                continue
            if r < 0.02 and held is None:
                held = data  # sent after the next one
                counts["reordered"] += 1
                continue
            out.sendto(data, ("127.0.0.1", host_port))
            counts["forwarded"] += 1
            if held is not None:
                out.sendto(held, ("127.0.0.1", host_port))
                counts["forwarded"] += 1
                held = None
        if held is not None:
            out.sendto(held, ("127.0.0.1", host_port))
            counts["forwarded"] += 1

    host_rec = os.path.join(args.work, "host.jsonl")
    dev_rec = os.path.join(args.work, "device.jsonl")
    host = subprocess.Popen([args.host, "--listen", f"udp:127.0.0.1:{host_port}", "--record", host_rec,
                             "--idle-exit", "3", "--timeout", str(args.seconds + 120)],
                            stderr=subprocess.PIPE, text=True)
    first = host.stderr.readline()
    if "listening on" not in first:
        print("FAIL: mien-host did not start:", first + host.stderr.read(), file=sys.stderr)
        return 1
    t = threading.Thread(target=relay, daemon=True)
    t.start()
    dev = subprocess.Popen([args.device, "--camera", f"file:{args.image}?repeat={frames}&fps={fps}",
                            "--realtime", "--send", f"udp:127.0.0.1:{in_port}", "--record", dev_rec,
                            "--quiet"], stderr=subprocess.PIPE, text=True)
    samples = []  # (t, dev rss, host rss, dev fds, host fds)
    start = time.monotonic()
    while dev.poll() is None:
        time.sleep(1.0)
        samples.append((time.monotonic() - start, rss_kib(dev.pid), rss_kib(host.pid), fd_count(dev.pid),
                        fd_count(host.pid)))
    dev_err = dev.stderr.read()
    try:
        _, host_err = host.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        host.kill()
        _, host_err = host.communicate()
    stop.set()
    t.join(timeout=2)

    errors = []
    if dev.returncode != 0:
        errors.append(f"mien-device exited {dev.returncode}: {dev_err.strip()[:300]}")
    if host.returncode != 0:
        errors.append(f"mien-host exited {host.returncode}")
    sent = {}
    for line in open(dev_rec):
        r = json.loads(line)
        sent[r["seq"]] = line
    got = [l for l in open(host_rec)] if os.path.exists(host_rec) else []
    if len(sent) != frames:
        errors.append(f"device recorded {len(sent)} frames, expected {frames}")
    corrupt = sum(1 for l in got if sent.get(json.loads(l)["seq"]) != l)
    if corrupt:
        errors.append(f"{corrupt} frames at the host differ from the device's")
    expected = counts["forwarded"]
    if len(got) != expected:
        errors.append(f"host recorded {len(got)} frames, the relay passed on {expected}")

    def growth(col):
        vals = [s[col] for s in samples if s[col]]  # none or 0: the process was exiting
        q = len(vals) // 4
        if q < 1:
            return 0, vals
        return statistics.median(vals[-q:]) - statistics.median(vals[q:2 * q]), vals

    report = {}
    for name, rss_col, fd_col in (("device", 1, 3), ("host", 2, 4)):
        g, vals = growth(rss_col)
        fds = [s[fd_col] for s in samples if s[fd_col]]
        q = max(len(fds) // 4, 1)
        report[name] = {"rss_kib_first": vals[0] if vals else None, "rss_kib_last": vals[-1] if vals else None,
                        "rss_growth_kib": g, "fds": sorted(set(fds[q:]))}
        if g > 2048:
            errors.append(f"{name} RSS grew by {g} KiB over the run")
        # A file open for a moment (an image being read) is not a leak; a
        # count that stays above all it was earlier is.
        if fds[-q:] and fds[q:2 * q] and min(fds[-q:]) > max(fds[q:2 * q]):
            errors.append(f"{name} descriptors grew: {fds[q:2 * q]} -> {fds[-q:]}")
    print(f"{args.seconds:.0f} s, {frames} frames; relay: {counts}")
    print(f"host recorded {len(got)} frames; memory and descriptors: {json.dumps(report)}")
    print(host_err.strip().splitlines()[-2] if host_err.strip() else "")
    if errors:
        print("FAIL:\n  " + "\n  ".join(errors), file=sys.stderr)
        return 1
    print("PASS: every delivered frame intact, memory and descriptors flat")
    return 0


if __name__ == "__main__":
    sys.exit(main())
