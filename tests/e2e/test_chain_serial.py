#!/usr/bin/env python3
"""End-to-end over serial: mien-device writes COBS frames to one pseudo-terminal,
this test relays them to a second one with bursts of line noise in between,
and mien-host --listen serial:... records what arrives. Every frame sent must
arrive, in order, byte-identical to the device's own recording."""

import argparse
import json
import os
import pty
import random
import select
import shutil
import subprocess
import sys
import threading
import tty

FRAMES = 20


def main():
    ap = argparse.ArgumentParser()
    for a in ("--device", "--host", "--image", "--work"):
        ap.add_argument(a, required=True)
    args = ap.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    dev_master, dev_slave = pty.openpty()
    host_master, host_slave = pty.openpty()
    for fd in (dev_master, dev_slave, host_master, host_slave):
        tty.setraw(fd)
    dev_tty, host_tty = os.ttyname(dev_slave), os.ttyname(host_slave)

    stop = threading.Event()
    rng = random.Random(1234)
    relayed = [0, 0]  # bytes relayed, noise bytes injected

    def relay():
        while not stop.is_set():
            r, _, _ = select.select([dev_master], [], [], 0.05)
            if not r:
                continue
            try:
                data = os.read(dev_master, 4096)
            except OSError:
                break
            # Noise before every chunk: random bytes, zeros included.
            noise = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 200)))
            os.write(host_master, noise + data)
            relayed[0] += len(data)
            relayed[1] += len(noise)

    t = threading.Thread(target=relay, daemon=True)
    t.start()
    host_rec = os.path.join(args.work, "host.jsonl")
    dev_rec = os.path.join(args.work, "device.jsonl")
    host = subprocess.Popen([args.host, "--listen", f"serial:{host_tty}@115200", "--record", host_rec,
                             "--frames", str(FRAMES), "--timeout", "120"],
                            stderr=subprocess.PIPE, text=True)
    # The host drops what reached the port before it opened it (tcflush), so
    # the device starts only once the host says it is listening.
    first = host.stderr.readline()
    if "listening on" not in first:
        print(first + host.stderr.read(), file=sys.stderr)
        host.kill()
        print("FAIL: mien-host did not start listening", file=sys.stderr)
        return 1
    print(first.strip())
    dev = subprocess.run([args.device, "--camera", f"file:{args.image}?repeat={FRAMES}",
                          "--send", f"serial:{dev_tty}@115200", "--record", dev_rec],
                         capture_output=True, text=True, timeout=240)
    print(dev.stderr.strip())
    try:
        _, host_err = host.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        host.kill()
        _, host_err = host.communicate()
    stop.set()
    t.join(timeout=2)
    print(host_err.strip())
    print(f"relayed {relayed[0]} bytes with {relayed[1]} bytes of noise")

    errors = []
    if dev.returncode != 0:
        errors.append(f"mien-device exited {dev.returncode}")
    if host.returncode != 0:
        errors.append(f"mien-host exited {host.returncode}")
    sent = [json.loads(l) for l in open(dev_rec)] if os.path.exists(dev_rec) else []
    got = [json.loads(l) for l in open(host_rec)] if os.path.exists(host_rec) else []
    if len(sent) != FRAMES:
        errors.append(f"device sent {len(sent)} frames, expected {FRAMES}")
    if got != sent:
        errors.append(f"host got {[r.get('seq') for r in got]}, device sent {[r.get('seq') for r in sent]}")
    if not all(r.get("face") for r in got):
        errors.append("face not found in every frame")
    if errors:
        print("FAIL:\n  " + "\n  ".join(errors), file=sys.stderr)
        return 1
    print(f"PASS: {FRAMES} frames over serial through line noise, all arrived intact")
    return 0


if __name__ == "__main__":
    sys.exit(main())
