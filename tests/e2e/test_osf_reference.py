#!/usr/bin/env python3
"""OpenSeeFace and VMC output read as their receivers read it, side by side
with the real OpenSeeFace tracker on the same frames (issue 21).

The emulated camera plays tests/data/osf/one_motion.toml: one motion at a
time (head turns, shifts, brows, mouth, eyes) from a resting face. The
frames go through mien-device into a recording, which mien-host replays to
--forward osf and --forward vmc. Our OpenSeeFace packets and the real
tracker's (facetracker.py, model 0, on the same frames: the reference capture
in tests/data/osf/, or a live run with --tracker) are both read with
tests/e2e/osf_receiver.py, a reader of OpenSee.cs and OpenSeeIKTarget.cs
written from reading them. For every motion the reading it moves (yaw,
position x, the mouth-corner feature...) must change with the tracker's sign
and, for the pose, within a factor of two of the tracker's size. The
conventions of the resting face (quaternion signs, Euler roll, depth, the
2-D points) must be the tracker's, and the quaternion must never flip sign.
The VMC bundles are read as EVMC4U applies them (the Head bone's local
position and rotation, Unity's Euler angles): a turn or tilt to the person's
own side turns the avatar to its own side, or the other way with mirror=1.

--tracker DIR --tracker-python PY: also run OpenSeeFace's facetracker.py from
the checkout DIR (with a Python that has its packages) on the same frames and
compare with that (the opt-in check e2e.osf_tracker_live); --write-reference
then stores the frames used as the new reference capture."""

import argparse
import json
import math
import os
import socket
import struct
import subprocess
import sys
import threading
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
from osf_receiver import PACKET_SIZE, IkTarget, Packet, q_matrix, unity_euler  # noqa: E402

DATA = os.path.join(ROOT, "tests", "data", "osf")
SCRIPT = os.path.join(DATA, "one_motion.toml")
REFERENCE = os.path.join(DATA, "tracker_one_motion.bin")
REFERENCE_INDEX = os.path.join(DATA, "tracker_one_motion.json")

# What each motion of the script moves, as the receiver reads it: pose
# readings (pitch, yaw, roll in degrees; x, y, z position) and features.
MOTIONS = [
    ("yaw +25", [("yaw", "pose")]),
    ("yaw -25", [("yaw", "pose")]),
    ("pitch +15", [("pitch", "pose")]),
    ("roll +15", [("roll", "pose")]),
    ("x +70 mm", [("x", "pose")]),
    ("y +50 mm", [("y", "pose")]),
    ("z +150 mm", [("z", "pose")]),
    ("smile", [("mouth_corner_updown_l", "feature"), ("mouth_corner_updown_r", "feature")]),
    ("frown", [("eyebrow_steepness_l", "feature"), ("eyebrow_steepness_r", "feature")]),
    ("brows up", [("eyebrow_updown_l", "feature"), ("eyebrow_updown_r", "feature")]),
    ("mouth open", [("mouth_open", "feature")]),
    ("left eye closed", [("eye_l", "feature"), ("left_open", "field")]),
    ("stretch", [("mouth_wide", "feature")]),
]
# A feature change smaller than this in the tracker's packets says nothing
# about its sign (its features are normalised to its running range).
FEATURE_SIGNAL = 0.2
POSE_KEYS = ["pitch", "yaw", "roll", "x", "y", "z"]


def fail(msg):
    sys.exit("FAIL: " + msg)


def windows(script):
    """The calibration frame and, per motion, three frames at rest before it
    and three in the middle of its hold, from the script's keys."""
    s = tomllib.load(open(script, "rb"))
    fps = s["fps"]
    keys = s["key"]

    def state(k):
        return (json.dumps(k.get("au", {}), sort_keys=True), tuple(k.get("rotation", [0, 0, 0])),
                tuple(k.get("translation", [0, 0, 500])))

    neutral = state(keys[0])
    holds = []
    for a, b in zip(keys, keys[1:]):
        if state(a) == state(b) and state(a) != neutral:
            holds.append((a["t"], b["t"]))
    if len(holds) != len(MOTIONS):
        fail(f"{script}: {len(holds)} held motions, the test knows {len(MOTIONS)}")
    out = []
    for (t0, t1) in holds:
        ramp = t0 - 0.4
        rest = round((ramp - 0.3) * fps)
        mid = round(0.5 * (t0 + t1) * fps)
        out.append(([rest - 1, rest, rest + 1], [mid - 1, mid, mid + 1]))
    calibration = round(0.5 * fps)
    return calibration, out


def capture(run, port_holder):
    """Runs `run()` while receiving datagrams on a fresh port (its number
    appended to `port_holder` first); returns them once `run` has returned
    and a quiet 0.3 s has passed."""
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 24)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(0.3)
    got, done = [], threading.Event()

    def receive():
        while True:
            try:
                got.append(rx.recv(65536))
            except socket.timeout:
                if done.is_set():
                    return

    th = threading.Thread(target=receive)
    th.start()
    port_holder.append(rx.getsockname()[1])
    try:
        run()
    finally:
        done.set()
        th.join()
        rx.close()
    return got


def median(v):
    v = sorted(v)
    return v[len(v) // 2]


def readings(ik, p):
    (pitch, yaw, roll), (x, y, z) = ik.pose(p)
    r = dict(pitch=pitch, yaw=yaw, roll=roll, x=x, y=y, z=z, left_open=p.left_open,
             right_open=p.right_open)
    r.update(p.features)
    return r


def changes(packets, calibration, wins):
    """Per motion: hold minus rest of every reading (medians of 3 frames),
    after the receiver's calibration on the calibration frame."""
    ik = IkTarget(packets[calibration])
    out = []
    for rest, hold in wins:
        r = [readings(ik, packets[f]) for f in rest]
        h = [readings(ik, packets[f]) for f in hold]
        out.append({k: median([x[k] for x in h]) - median([x[k] for x in r]) for k in r[0]})
    return out


def osc_messages(data):
    """The messages of one OSC bundle (OSC 1.0: big-endian, 4-byte padded
    strings, '#bundle', a time tag, size-prefixed elements)."""
    def string(at):
        end = data.index(b"\0", at)
        return data[at:end].decode(), (end + 4) & ~3
    if data[:8] != b"#bundle\0":
        fail("VMC: not an OSC bundle")
    at, out = 16, {}
    while at < len(data):
        (size,) = struct.unpack(">I", data[at:at + 4])
        at += 4
        end = at + size
        addr, p = string(at)
        types, p = string(p)
        args = []
        for t in types[1:]:
            if t == "f":
                args.append(struct.unpack(">f", data[p:p + 4])[0])
                p += 4
            elif t == "i":
                args.append(struct.unpack(">i", data[p:p + 4])[0])
                p += 4
            elif t == "s":
                s, p = string(p)
                args.append(s)
        out.setdefault(addr, []).append(args)
        at = end
    return out


def vmc_head(bundle):
    """The Head bone as EVMC4U applies it: local position and Unity Euler
    angles (pitch x, yaw y, roll z) of its local rotation."""
    for args in osc_messages(bundle).get("/VMC/Ext/Bone/Pos", []):
        if args[0] == "Head":
            return args[1:4], unity_euler(tuple(args[4:8]))
    fail("VMC: no Head bone")


def vmc_blends(bundle):
    return {a[0]: a[1] for a in osc_messages(bundle).get("/VMC/Ext/Blend/Val", [])}


def run_tracker(args, video, work):
    """facetracker.py on the video: its packets by frame number."""
    log = os.path.join(work, "tracker_log.csv")
    port = []
    got = capture(lambda: subprocess.run(
        [args.tracker_python, "facetracker.py", "-c", video, "--model", "0", "-W", "640", "-H",
         "480", "--port", str(port[0]), "--log-data", log, "-s", "1", "--max-threads", "1"],
        cwd=args.tracker, check=True), port)
    frames = [int(line.split(",")[0]) - 1 for line in open(log).read().splitlines()[1:]]
    if len(frames) != len(got):
        fail(f"tracker: {len(got)} packets for {len(frames)} logged faces")
    return dict(zip(frames, got))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--device", required=True)
    ap.add_argument("--host", required=True)
    ap.add_argument("--synth-clip")
    ap.add_argument("--work", required=True)
    ap.add_argument("--tracker", help="an OpenSeeFace checkout: run its facetracker.py")
    ap.add_argument("--tracker-python", default=sys.executable)
    ap.add_argument("--write-reference", action="store_true")
    ap.add_argument("--require-tracker", action="store_true",
                    help="exit 77 unless a tracker is given (the opt-in live check)")
    args = ap.parse_args()
    if args.tracker is None and os.environ.get("MIEN_OPENSEEFACE"):
        args.tracker = os.environ["MIEN_OPENSEEFACE"]
        args.tracker_python = os.environ.get("MIEN_OPENSEEFACE_PYTHON", args.tracker_python)
    if args.require_tracker and not args.tracker:
        print("SKIP: no OpenSeeFace checkout: set MIEN_OPENSEEFACE to one (with its models) and "
              "MIEN_OPENSEEFACE_PYTHON to a Python with onnxruntime, opencv-python, numpy<2 "
              "and pillow (docs/forwarding.md)", file=sys.stderr)
        sys.exit(77)
    os.makedirs(args.work, exist_ok=True)
    calibration, wins = windows(SCRIPT)
    used = sorted({calibration} | {f for r, h in wins for f in r + h})

    # The tracker's packets on these frames.
    if args.tracker:
        if not args.synth_clip:
            fail("--tracker needs --synth-clip to render the frames")
        video = os.path.join(args.work, "one_motion.avi")
        subprocess.run([args.synth_clip, "--script", SCRIPT, "--video", video], check=True,
                       capture_output=True)
        tracker = run_tracker(args, video, args.work)
        missing = [f for f in used if f not in tracker]
        if missing:
            fail(f"tracker: no face in frames {missing}")
        if args.write_reference:
            with open(REFERENCE, "wb") as f:
                f.write(b"".join(tracker[k] for k in used))
            json.dump({"frames": used, "provenance":
                       "OpenSeeFace facetracker.py (emilianavt/OpenSeeFace dee5bb7), --model 0, "
                       "-W 640 -H 480, on tests/data/osf/one_motion.toml rendered by "
                       "mien-synth-clip --video (MJPG); the raw UDP packets of these frames, "
                       "in this order (tests/e2e/test_osf_reference.py --write-reference)"},
                      open(REFERENCE_INDEX, "w"), indent=1)
            print(f"wrote {len(used)} packets to {REFERENCE}")
        tracker = {k: Packet(v) for k, v in tracker.items()}
    else:
        index = json.load(open(REFERENCE_INDEX))
        blob = open(REFERENCE, "rb").read()
        if index["frames"] != used or len(blob) != PACKET_SIZE * len(used):
            fail(f"{REFERENCE}: its frames are not the script's; re-capture it (--tracker "
                 "DIR --write-reference)")
        tracker = {f: Packet(blob[i * PACKET_SIZE:(i + 1) * PACKET_SIZE])
                   for i, f in enumerate(used)}

    # Ours: device -> recording -> host replay -> OpenSeeFace and VMC.
    rec = os.path.join(args.work, "one_motion.jsonl")
    subprocess.run([args.device, "--camera", "synth:" + SCRIPT, "--record", rec, "--quiet"],
                   check=True)
    frames = [json.loads(line) for line in open(rec)]
    faces = [i for i, d in enumerate(frames) if d["face"]]
    missing = [f for f in used if not frames[f]["face"]]
    if missing:
        fail(f"mien-device: no face in frames {missing}")
    results = {}
    for name, extra in [("osf", ""), ("vmc", "?names=arkit"), ("vmc_mirror", "?mirror=1")]:
        port = []
        target = "osf" if name == "osf" else "vmc"

        def run():
            r = subprocess.run([args.host, "--replay", rec, "--speed", "max", "--forward",
                                f"{target}:127.0.0.1:{port[0]}{extra}"], capture_output=True,
                               text=True)
            if r.returncode != 0:
                fail(f"mien-host --forward {target}: {r.stderr}")
        got = capture(run, port)
        want = len(faces) if name == "osf" else len(frames)
        if len(got) != want:
            fail(f"{name}: {len(got)} datagrams for {want} frames")
        results[name] = dict(zip(faces if name == "osf" else range(len(frames)), got))
    ours = {k: Packet(v) for k, v in results["osf"].items()}

    # The resting face: the tracker's conventions.
    a, b = ours[calibration], tracker[calibration]
    errors = []

    def check(ok, what):
        if not ok:
            errors.append(what)
    check(a.width == b.width and a.height == b.height, f"frame size {a.width}x{a.height}")
    check(a.quaternion[0] > 0.5 and a.quaternion[1] > 0.5 and b.quaternion[0] > 0.5 and
          b.quaternion[1] > 0.5, f"resting quaternion {a.quaternion} (tracker {b.quaternion})")
    check(abs(a.euler[2] - b.euler[2]) < 15, f"resting Euler z {a.euler[2]} ({b.euler[2]})")
    check(a.translation[2] < 0 and 0.8 < a.translation[2] / b.translation[2] < 1.25,
          f"resting depth {a.translation[2]} (tracker {b.translation[2]})")
    # The fit error: a real RMS in pixels, under OpenSee.cs's limit (100) and
    # of the tracker's order on this clean face.
    check(0 < a.fit_error < 4 * b.fit_error + 2 and a.fit_error < 100,
          f"resting fit error {a.fit_error:.2f} px (tracker {b.fit_error:.2f})")
    flips = sum(1 for p in ours.values() if p.quaternion[0] < 0)
    check(flips == 0, f"quaternion x changes sign in {flips} of {len(ours)} frames")
    iod = math.dist(b.points[36], b.points[45])
    d2 = median([math.dist(p, q) for p, q in zip(a.points[:66], b.points[:66])])
    check(d2 < 0.1 * iod, f"2-D points {d2:.1f} px from the tracker's (eye corners {iod:.0f} px)")
    check(all(c > 0 for c in a.confidence), "confidence 0 on some points")
    iod3 = math.dist(b.points3d[36], b.points3d[45])
    d3 = median([math.dist(p, q) for p, q in zip(a.points3d[:66], b.points3d[:66])])
    check(d3 < 0.2 * iod3, f"3-D points {d3:.3f} from the tracker's (corners {iod3:.3f})")

    # Every motion, as the receiver reads it.
    ch_ours, ch_tracker = changes(ours, calibration, wins), changes(tracker, calibration, wins)
    table = []
    for (name, reads), mo, mt in zip(MOTIONS, ch_ours, ch_tracker):
        for key, kind in reads:
            o, t = mo[key], mt[key]
            if kind == "pose":
                ok = o * t > 0 and 0.5 < o / t < 2
            elif abs(t) < FEATURE_SIGNAL:
                ok = None  # the tracker does not move it: nothing to compare
            else:
                ok = o * t > 0 and abs(o) >= 0.05
            table.append((name, key, o, t, ok))
            check(ok is not False, f"{name}: {key} {o:+.3f}, the tracker {t:+.3f}")

    # VMC: as EVMC4U applies it, the avatar copies the person (or mirrors).
    truth = {"yaw +25": ("yaw", 25), "yaw -25": ("yaw", -25), "pitch +15": ("pitch", 15),
             "roll +15": ("roll", 15)}
    for mode, sign in [("vmc", 1), ("vmc_mirror", -1)]:
        for (name, _), (rest, hold), mt in zip(MOTIONS, wins, ch_tracker):
            if name not in truth:
                continue
            key, deg = truth[name]
            i = ["pitch", "yaw", "roll"].index(key)
            pos, e_hold = vmc_head(results[mode][hold[1]])
            _, e_rest = vmc_head(results[mode][rest[1]])
            d = e_hold[i] - e_rest[i]
            # Copying, the avatar shows the person's own side, as the
            # tracker's receiver does (same sign); mirrored, the turn and the
            # tilt reverse and the nod stays.
            side = sign if key != "pitch" else 1
            ok = d * mt[key] * side > 0 and 0.5 < abs(d / deg) < 2
            table.append((f"{mode}: {name}", key, d, mt[key], ok))
            check(ok, f"{mode}: {name}: Unity {key} {d:+.1f} deg (tracker's receiver "
                      f"{mt[key]:+.1f}, script {deg:+d})")
            check(abs(pos[1] - 0.06) < 1e-6, f"{mode}: Head position {pos}")
        smile = vmc_blends(results[mode][wins[7][1][1]])
        check(smile.get("mouthSmileLeft", 0) > 0.3 and smile.get("mouthSmileRight", 0) > 0.3,
              f"{mode}: smile reads {smile.get('mouthSmileLeft')}, "
              f"{smile.get('mouthSmileRight')}")

    print(f"{'motion':28s} {'reading':24s} {'mien':>9s} {'tracker':>9s}")
    for name, key, o, t, ok in table:
        mark = {True: "ok", False: "WRONG", None: "(tracker flat)"}[ok]
        print(f"{name:28s} {key:24s} {o:+9.3f} {t:+9.3f}  {mark}")
    if errors:
        fail("; ".join(errors))
    print(f"resting face: fit error {a.fit_error:.2f} px (tracker {b.fit_error:.2f}), 2-D points "
          f"{d2:.1f} px from the tracker's, 3-D points {d3:.3f} (its eye corners {iod3:.3f} apart)")
    print(f"osf/vmc: {len(table)} readings of {len(MOTIONS)} motions read as the tracker's")


if __name__ == "__main__":
    main()
