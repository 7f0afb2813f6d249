#!/usr/bin/env python3
"""VMC forwarding end to end: wire packets over UDP on loopback into mien-host
--forward vmc (twice: ARKit names and VRM presets), read back with python-osc,
an independent OSC parser, which checks addresses, types and values. Values
are computed here from config/rig/arkit.txt and the section 6 rule.

python-osc comes from PyPI into a venv under the build tree (--venv); when
pip cannot reach PyPI the test is skipped (exit 77).

--measure N: also send N packets as fast as the host forwards them and print
the added latency (packet sent -> bundle received, minus the loopback time of
the same packet size) and the host's own figure (--latency)."""

import argparse
import math
import os
import re
import socket
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "clients", "python"))
from mien_client import AU_NAMES, Frame, encode_packet  # noqa: E402


def ensure_python_osc(venv):
    """Re-runs this script under a venv that has python-osc, or exits 77."""
    try:
        import pythonosc  # noqa: F401
        return
    except ImportError:
        pass
    py = os.path.join(venv, "bin", "python")
    if os.environ.get("MIEN_IN_VENV"):
        print("SKIP: python-osc is not importable even in the venv", file=sys.stderr)
        sys.exit(77)
    if not os.path.exists(py):
        if subprocess.call([sys.executable, "-m", "venv", venv]) != 0:
            print("SKIP: cannot create a venv (python3-venv missing?)", file=sys.stderr)
            sys.exit(77)
    if subprocess.call([py, "-c", "import pythonosc"], stderr=subprocess.DEVNULL) != 0:
        r = subprocess.call([py, "-m", "pip", "install", "-q", "--disable-pip-version-check",
                             "--timeout", "20", "python-osc"])
        if r != 0:
            print("SKIP: pip could not install python-osc from PyPI (offline?)", file=sys.stderr)
            sys.exit(77)
    os.environ["MIEN_IN_VENV"] = "1"
    os.execv(py, [py] + sys.argv)


def load_arkit(path):
    rules = []
    for line in open(path, encoding="utf-8"):
        line = line.split("#")[0].strip()
        if not line:
            continue
        name, formula = (x.strip() for x in line.split("="))
        terms = []
        if formula != "0":
            for t in formula.split("+"):
                t = t.strip()
                c, _, tgt = t.rpartition("*")
                terms.append((float(c) if c else 1.0, tgt))
        rules.append((name, terms))
    return rules


DRIVES = {"browRaiseLeft": ("LBV", 1), "browLowerLeft": ("LBV", -1),
          "browRaiseRight": ("RBV", 1), "browLowerRight": ("RBV", -1),
          "browFrownLeft": ("LBI", 1), "browFrownRight": ("RBI", 1),
          "eyeCloseLeft": ("LEC", 1), "eyeCloseRight": ("REC", 1),
          "mouthStretch": ("DCH", 1), "mouthPucker": ("DCH", -1),
          "upperLipRaise": ("CLV", 1), "jawOpen": ("CJV", 1),
          "mouthCornerUpLeft": ("LCV", 1), "mouthCornerDownLeft": ("LCV", -1),
          "mouthCornerUpRight": ("RCV", 1), "mouthCornerDownRight": ("RCV", -1)}


def clamp01(x):
    return min(1.0, max(0.0, x))


def targets(au):
    return {t: clamp01(s * au[a]) for t, (a, s) in DRIVES.items()}


def quaternion(rx, ry, rz):
    """Of R = Rz*Ry*Rx, through the matrix (not the half-angle product the
    host uses), w >= 0."""
    cx, sx, cy, sy, cz, sz = (math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry),
                              math.cos(rz), math.sin(rz))
    m = [[cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
         [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
         [-sy, cy * sx, cy * cx]]
    w = math.sqrt(max(0.0, 1 + m[0][0] + m[1][1] + m[2][2])) / 2
    return ((m[2][1] - m[1][2]) / (4 * w), (m[0][2] - m[2][0]) / (4 * w),
            (m[1][0] - m[0][1]) / (4 * w), w)


def start_host(host_bin, extra):
    p = subprocess.Popen([host_bin, "--listen", "udp:127.0.0.1:0"] + extra,
                         stderr=subprocess.PIPE, text=True)
    line = p.stderr.readline()
    m = re.search(r"port (\d+)", line)
    if not m:
        p.kill()
        sys.exit(f"FAIL: no port in {line!r}")
    return p, int(m.group(1))


def osc_socket():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(5)
    return s


def messages(dgram):
    from pythonosc.osc_bundle import OscBundle
    from pythonosc.osc_message import OscMessage
    assert OscBundle.dgram_is_bundle(dgram), "not an OSC bundle"
    out = []
    for c in OscBundle(dgram):
        assert isinstance(c, OscMessage)
        types = "".join("f" if isinstance(a, float) else "i" if isinstance(a, int) else "s"
                        for a in c.params)
        out.append((c.address, types, list(c.params)))
    return out


def check(cond, what):
    if not cond:
        sys.exit("FAIL: " + what)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--host", required=True)
    ap.add_argument("--venv", required=True)
    ap.add_argument("--measure", type=int, default=0)
    ap.add_argument("--rates", default="",
                    help="comma-separated packet rates: for each, send 2 s of packets at that "
                         "rate and report what the host lost")
    args = ap.parse_args()
    ensure_python_osc(args.venv)
    rules = load_arkit(os.path.join(ROOT, "config", "rig", "arkit.txt"))

    arkit_rx, vrm_rx = osc_socket(), osc_socket()
    host, port = start_host(args.host, [
        "--forward", f"vmc:127.0.0.1:{arkit_rx.getsockname()[1]}",
        "--forward", f"vmc:127.0.0.1:{vrm_rx.getsockname()[1]}?names=vrm", "--frames", "3"])
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    frames = []
    for i in range(3):
        f = Frame(device_id=4, sequence=i, capture_time_us=2_000_000 + 250_000 * i, flags=1)
        f.au.update({"LBV": -0.5 + 0.25 * i, "LCV": 0.3 * i, "RCV": -0.4, "LEC": 0.5 * i,
                     "DCH": -0.6 + 0.5 * i, "CJV": 0.2 * i, "CLV": 0.1, "LBI": 0.3})
        f.pose.rx, f.pose.ry, f.pose.rz = 0.1 * i, -0.3, 0.05
        frames.append(f)
        tx.sendto(encode_packet(f), ("127.0.0.1", port))
    for i, f in enumerate(frames):
        au = {n: round(f.au[n] * 16384) / 16384 for n in AU_NAMES}
        t = targets(au)
        msgs = messages(arkit_rx.recv(65536))
        check(msgs[0] == ("/VMC/Ext/OK", "i", [1]), f"OK message {msgs[0]}")
        check(msgs[1][0] == "/VMC/Ext/T" and abs(msgs[1][2][0] - 0.25 * i) < 1e-6, "time")
        addr, types, params = msgs[2]
        check(addr == "/VMC/Ext/Bone/Pos" and types == "sfffffff" and params[0] == "Head",
              f"bone message {msgs[2]}")
        q = quaternion(*(round(v * 8192) / 8192 for v in (f.pose.rx, f.pose.ry, f.pose.rz)))
        check(all(abs(a - b) < 1e-5 for a, b in zip(params[4:], q)), f"head {params} vs {q}")
        # The head's rest position under its neck (the default, 6 cm up), so
        # that a Marionette that sets bone positions keeps the head in place.
        check(params[1] == 0.0 and abs(params[2] - 0.06) < 1e-6 and params[3] == 0.0,
              f"head position {params[1:4]}")
        blends = msgs[3:-1]
        check(len(blends) == 52 and msgs[-1] == ("/VMC/Ext/Blend/Apply", "", []),
              "52 Blend/Val then Apply")
        for (addr, types, (name, value)), (want_name, terms) in zip(blends, rules):
            check(addr == "/VMC/Ext/Blend/Val" and types == "sf", f"{addr} {types}")
            want = clamp01(sum(c * t[tg] for c, tg in terms))
            check(name == want_name and abs(value - want) < 1e-6,
                  f"frame {i} {name}={value} want {want_name}={want}")
        vrm = messages(vrm_rx.recv(65536))[3:-1]
        want_vrm = {"Blink_L": t["eyeCloseLeft"], "Blink_R": t["eyeCloseRight"],
                    "Joy": clamp01(0.5 * (t["mouthCornerUpLeft"] + t["mouthCornerUpRight"])),
                    "Angry": 0.5 * (t["browFrownLeft"] + t["browFrownRight"]),
                    "Sorrow": 0.5 * (t["mouthCornerDownLeft"] + t["mouthCornerDownRight"]),
                    "Fun": 0.0, "A": t["jawOpen"], "I": t["mouthStretch"],
                    "U": t["mouthPucker"],
                    "E": clamp01(0.5 * t["mouthStretch"] + 0.5 * t["upperLipRaise"]),
                    "O": clamp01(0.5 * t["mouthPucker"] + 0.5 * t["jawOpen"])}
        check([p[0] for _, _, p in vrm] == list(want_vrm), "VRM preset names")
        for _, _, (name, value) in vrm:
            check(abs(value - want_vrm[name]) < 1e-6, f"VRM {name}={value} want {want_vrm[name]}")
    check(host.wait(timeout=10) == 0, "mien-host exit code")
    err = host.stderr.read()
    check("vmc:127.0.0.1:%d (ARKit 52): 3 frames sent" % arkit_rx.getsockname()[1] in err, err)
    print("vmc: 3 frames, ARKit 52 and VRM 11 checked with python-osc")
    if args.measure:
        measure(args, tx)
    for rate in (int(r) for r in args.rates.split(",") if r):
        sustained(args, tx, rate)


def sustained(args, tx, rate, seconds=2.0):
    """Sends `rate` packets/s for `seconds` (paced in 1 ms batches) into a
    host forwarding VMC, and reports the host's losses and bundles sent."""
    rx = osc_socket()
    rx.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    host, port = start_host(args.host, ["--forward", f"vmc:127.0.0.1:{rx.getsockname()[1]}",
                                        "--idle-exit", "1"])
    n = int(rate * seconds)
    packets = []
    for i in range(n):
        f = Frame(device_id=1, sequence=i, capture_time_us=i * 1000, flags=1)
        f.au["CJV"] = (i % 100) / 100
        packets.append(encode_packet(f))
    t0 = time.perf_counter()
    sent = 0
    while sent < n:
        due = min(n, int((time.perf_counter() - t0) * rate) + 1)
        while sent < due:
            tx.sendto(packets[sent], ("127.0.0.1", port))
            sent += 1
    took = time.perf_counter() - t0
    host.wait(timeout=30)
    err = host.stderr.read()
    m = re.search(r"device 1: (\d+) accepted, (\d+) lost", err)
    fwd = re.search(r"\(ARKit 52\): (\d+) frames sent", err)
    print(f"rate {rate}/s (achieved {n / took:.0f}/s): host accepted {m.group(1) if m else '?'}, "
          f"lost {m.group(2) if m else '?'}, forwarded {fwd.group(1) if fwd else '?'} of {n}")


def measure(args, tx):
    """Latency added by the host: the host's own figure (frame in -> sent) and
    packet sent -> bundle received here minus a direct loopback of the same
    size, medians over the run."""
    rx = osc_socket()
    host, port = start_host(args.host, ["--forward", f"vmc:127.0.0.1:{rx.getsockname()[1]}",
                                        "--frames", str(args.measure), "--latency"])
    direct = osc_socket()
    lat, base = [], []
    for i in range(args.measure):
        f = Frame(device_id=1, sequence=i, capture_time_us=i * 1000, flags=1)
        f.au["CJV"] = (i % 100) / 100
        data = encode_packet(f)
        t0 = time.perf_counter()
        tx.sendto(data, ("127.0.0.1", port))
        rx.recv(65536)
        lat.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        tx.sendto(data, direct.getsockname())
        direct.recv(65536)
        base.append(time.perf_counter() - t0)
    host.wait(timeout=30)
    own = [l for l in host.stderr.read().splitlines() if "latency" in l]
    lat.sort()
    base.sort()
    med = lambda v: v[len(v) // 2] * 1e6  # noqa: E731
    p99 = lambda v: v[int(len(v) * 0.99)] * 1e6  # noqa: E731
    print(f"loopback round trip through mien-host: median {med(lat):.1f} us, p99 {p99(lat):.1f} us;"
          f" direct loopback median {med(base):.1f} us, p99 {p99(base):.1f} us")
    print("host: " + (own[0] if own else "?"))


if __name__ == "__main__":
    main()
