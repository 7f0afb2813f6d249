#!/usr/bin/env python3
"""End-to-end: mien-device loses its camera mid-stream and gets it back.

The camera is a folder of frames played in real time; the test moves the
folder away (the file source fails on the next frame, then cannot reopen) and
back. Checks that the device reports the loss, keeps the UDP link alive with
"no face" packets at the frame rate, reopens with back-off and tracks again,
that --leds console shows the states, that SIGTERM stops it cleanly and
promptly with the --stats summary, and that a missing V4L2 camera is one line."""

import argparse
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

FPS = 20


class Receiver(threading.Thread):
    """Counts raw datagrams on a loopback port."""

    def __init__(self):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.packets = []
        self.stop = False

    def run(self):
        while not self.stop:
            try:
                data, _ = self.sock.recvfrom(2048)
                self.packets.append((time.monotonic(), data))
            except socket.timeout:
                pass


def wait_for(pred, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.05)
    return False


def main():
    ap = argparse.ArgumentParser()
    for a in ("--device", "--make-sequence", "--image", "--work"):
        ap.add_argument(a, required=True)
    args = ap.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    frames = os.path.join(args.work, "frames")
    gone = frames + ".gone"
    subprocess.run([args.make_sequence, "--image", args.image, "--out", frames, "--frames", "10",
                    "--size", "640x480", "--shift", "4"], check=True)
    errors = []

    # A missing V4L2 camera: one clear line, exit 1.
    if not os.path.exists("/dev/video7"):
        r = subprocess.run([args.device, "--camera", "/dev/video7", "--record", os.devnull],
                           capture_output=True, text=True, timeout=30)
        lines = r.stderr.strip().splitlines()
        if r.returncode != 1 or len(lines) != 1 or not lines[0].startswith(
                "mien-device: no camera at /dev/video7: "):
            errors.append(f"missing camera: exit {r.returncode}, stderr {r.stderr!r}")

    rx = Receiver()
    rx.start()
    record = os.path.join(args.work, "device.jsonl")
    log = open(os.path.join(args.work, "device.log"), "w+")
    dev = subprocess.Popen([args.device, "--camera", f"file:{frames}?repeat=10000&fps={FPS}",
                            "--realtime", "--send", f"udp:127.0.0.1:{rx.port}", "--record", record,
                            "--leds", "console", "--stats"], stderr=log, text=True)

    def log_text():
        log.flush()
        with open(log.name) as f:
            return f.read()

    if not wait_for(lambda: len(rx.packets) >= 15, 60):
        errors.append(f"device sent {len(rx.packets)} packets in 60 s before the outage")
    os.rename(frames, gone)
    lost_at = time.monotonic()
    if not wait_for(lambda: "still no camera" in log_text(), 10):
        errors.append("device did not report the lost camera")
    time.sleep(1.5)
    during = [t for t, _ in rx.packets if t > lost_at + 0.3]
    os.rename(gone, frames)
    if not wait_for(lambda: "camera back" in log_text(), 15):
        errors.append("device did not reopen the camera")
    back_count = len(rx.packets)
    wait_for(lambda: len(rx.packets) >= back_count + 15, 30)
    stop_at = time.monotonic()
    dev.send_signal(signal.SIGTERM)
    try:
        code = dev.wait(timeout=10)
    except subprocess.TimeoutExpired:
        dev.kill()
        code = dev.wait()
        errors.append("device did not stop within 10 s of SIGTERM")
    stop_s = time.monotonic() - stop_at
    time.sleep(0.3)
    rx.stop = True
    rx.join()
    text = log_text()
    print(text.strip())
    print(f"stopped {stop_s * 1000:.0f} ms after SIGTERM; {len(rx.packets)} packets received")

    if code != 0:
        errors.append(f"device exited {code} after SIGTERM")
    if stop_s > 2.0:  # a hang check, not a speed check: the loop must see the signal
        errors.append(f"device took {stop_s:.1f} s to stop")
    for needle in ("camera lost: ", "still no camera: no such file or folder", "camera back: file:",
                   "(stopped by signal)", "mien-device: stats at exit", "capture-to-send ",
                   "resident memory", "leds: tracking on", "leds: error on", "leds: error off"):
        if needle not in text:
            errors.append(f"device log lacks '{needle}'")
    # The link stayed alive during the outage: a packet every frame period or so.
    expected = 1.2 * FPS
    if len(during) < expected * 0.5:
        errors.append(f"{len(during)} packets in the 1.2 s of outage, expected about {expected:.0f}")
    with open(record) as f:
        recs = [json.loads(line) for line in f if line.strip()]
    if [r["seq"] for r in recs] != list(range(len(recs))):
        errors.append("recorded sequence numbers are not 0..N-1")
    if len(recs) != len(rx.packets):
        errors.append(f"recorded {len(recs)} frames, received {len(rx.packets)} packets")
    faces = [r["face"] for r in recs]
    first_gap = faces.index(False) if False in faces else -1
    if first_gap < 10 or not any(faces[first_gap:]) or faces.count(False) < 10:
        errors.append(f"face pattern: {''.join('F' if f else '.' for f in faces)}")
    # The wire's capture times are monotonic, across the outage and the
    # reopened folder (which starts again at its first frame) too.
    times = [r["t_us"] for r in recs]
    if any(b < a for a, b in zip(times, times[1:])):
        errors.append("capture times went backwards")

    for e in errors:
        print("FAIL:", e, file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
