#!/usr/bin/env python3
"""OpenSeeFace output end to end: a recording replayed by mien-host
--forward osf, every packet read here with struct from OpenSeeFace's
published field list (facetracker.py: d time, i id, 2f size, 2f eye open,
B success, f fit error, 4f quaternion, 3f euler, 3f translation, 68f
confidence, 68x2f points, 70x3f 3-D points, 14f features = 1785 bytes) and
checked against the recorded frames."""

import argparse
import json
import os
import socket
import struct
import subprocess
import sys
import time

LAYOUT = struct.Struct("<d i 2f 2f B f 4f 3f 3f 68f 136f 210f 14f")
assert LAYOUT.size == 1785


def box_diagonal(pts):
    xs, ys = pts[0::2], pts[1::2]
    return ((max(xs) - min(xs)) ** 2 + (max(ys) - min(ys)) ** 2) ** 0.5


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--host", required=True)
    ap.add_argument("--work", required=True)
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    rec = os.path.join(args.work, "in.jsonl")
    names = "LBV RBV LBI RBI LEC REC DCH CLV CJV LCV RCV".split()
    frames = []
    with open(rec, "w") as f:
        for i in range(6):
            au = {n: 0.0 for n in names}
            au.update(LEC=0.2 * i, REC=1.0 - 0.2 * i, CJV=0.1 * i, LCV=0.5, RCV=-0.25,
                      LBV=0.3, DCH=-0.4)
            # Frames 4 and 5 come from a restarted device: its clock starts again.
            t_us = 10_000_000 + 20_000 * i if i < 4 else 20_000 * (i - 4)
            d = {"seq": i, "t_us": t_us, "face": i != 3, "au": au,
                 "pose": {"rx": 0.0, "ry": 0.1 * (i - 2), "rz": 0.0, "tx": 5.0, "ty": -3.0,
                          "tz": 550.0}, "device": 9, "conf": 0.8}
            frames.append(d)
            f.write(json.dumps(d) + "\n")
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 21)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(5)
    started = time.time()
    r = subprocess.run([args.host, "--replay", rec, "--speed", "max", "--forward",
                        f"osf:127.0.0.1:{rx.getsockname()[1]}"], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("FAIL: mien-host: " + r.stderr)
    got = []
    rx.settimeout(1)
    try:
        while True:
            got.append(rx.recv(4096))
    except socket.timeout:
        pass
    ended = time.time()
    with_face = [d for d in frames if d["face"]]
    if len(got) != len(with_face):
        sys.exit(f"FAIL: {len(got)} packets for {len(with_face)} frames with a face")
    for d, pkt in zip(with_face, got):
        if len(pkt) != 1785:
            sys.exit(f"FAIL: packet of {len(pkt)} bytes")
        v = LAYOUT.unpack(pkt)
        t, fid, w, h, right_open, left_open, ok, err = v[:8]
        quat, euler, trans = v[8:12], v[12:15], v[15:18]
        conf, pts, pts3, feats = v[18:86], v[86:222], v[222:432], v[432:446]
        checks = [
            (started - 1 <= t <= ended + 1, "time: the host's wall clock, as the tracker's"),
            (fid == 9, "face id = device id"),
            ((w, h) == (640.0, 480.0), "camera size"),
            (abs(right_open - (1 - d["au"]["REC"])) < 1e-3, "right eye open"),
            (abs(left_open - (1 - d["au"]["LEC"])) < 1e-3, "left eye open"),
            # The device's confidence 0.8 is 1 - rms / (0.06 x the face box's
            # diagonal): the fit error is that RMS in pixels.
            (ok == 1 and abs(err - 0.2 * 0.06 * box_diagonal(pts)) < 1e-3 * err,
             f"success and fit error {err}"),
            (abs(sum(q * q for q in quat) - 1) < 1e-5, "unit quaternion"),
            # The nose tip, behind OpenSeeFace's mirrored camera: negative
            # depth, about 550 mm less the nose's height, at 0.916 units a
            # decimetre (tests/e2e/test_osf_reference.py checks the motions).
            (-5.5 * 0.916 - 0.3 < trans[2] < -5.5 * 0.916 + 0.3, f"translation {trans}"),
            (all(c > 0 for c in conf) and
             all(abs(c - 204 / 255) < 1e-6 for c in conf), "confidences: all 68 points"),
            (all(0 < pts[2 * k] < 640 and 0 < pts[2 * k + 1] < 480 for k in range(68)),
             "points inside the image"),
            (abs(feats[0] + d["au"]["LEC"]) < 1e-3 and abs(feats[1] + d["au"]["REC"]) < 1e-3,
             "eye features"),
            # The tracker's corner feature is negative for a raised corner.
            (abs(feats[8] + 0.5) < 1e-3 and abs(feats[10] - 0.25) < 1e-3, "mouth corners"),
            (abs(feats[13] + 0.4) < 1e-3 and abs(feats[3] - 0.3) < 1e-3, "mouth wide, brow"),
            (abs(feats[12] - min(1, d["au"]["CJV"])) < 1e-3, "mouth open"),
        ]
        # Yaw: the Euler component that follows ry changes sign with it.
        for good, what in checks:
            if not good:
                sys.exit(f"FAIL: frame {d['seq']}: {what}")
    # Receivers take a packet only when its time is later than the last one
    # they took: across the device's restart too.
    times = [LAYOUT.unpack(p)[0] for p in got]
    if not all(b > a for a, b in zip(times, times[1:])):
        sys.exit(f"FAIL: packet times do not increase across the device restart: {times}")
    yaws = [LAYOUT.unpack(p)[13] for p in got]
    if not (yaws[0] * yaws[-1] < 0):
        sys.exit(f"FAIL: Euler y does not follow the yaw: {yaws}")
    # The device's frame size and focal length, given to the forwarder: the
    # size is sent and the points are projected into that frame.
    r = subprocess.run([args.host, "--replay", rec, "--speed", "max", "--forward",
                        f"osf:127.0.0.1:{rx.getsockname()[1]}?size=1280x720&focal=1280"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("FAIL: mien-host with size=: " + r.stderr)
    big = []
    try:
        while True:
            big.append(LAYOUT.unpack(rx.recv(4096)))
    except socket.timeout:
        pass
    if len(big) != len(with_face):
        sys.exit(f"FAIL: size=: {len(big)} packets for {len(with_face)} frames")
    small = [LAYOUT.unpack(p) for p in got]
    for a, b in zip(small, big):
        if (b[2], b[3]) != (1280.0, 720.0):
            sys.exit(f"FAIL: size=1280x720 sent as {b[2]}x{b[3]}")
        # Twice the focal length about a centre moved by (320, 120).
        for k in range(68):
            u, v = a[86 + 2 * k], a[87 + 2 * k]
            U, V = b[86 + 2 * k], b[87 + 2 * k]
            if abs(U - (640 + 2 * (u - 320))) > 1e-2 or abs(V - (360 + 2 * (v - 240))) > 1e-2:
                sys.exit(f"FAIL: point {k} at {(U, V)} in 1280x720, {(u, v)} in 640x480")
    print(f"osf: {len(got)} packets of 1785 bytes checked field by field, "
          f"and {len(big)} with the frame size and focal length given")


if __name__ == "__main__":
    main()
