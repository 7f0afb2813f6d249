#!/usr/bin/env python3
"""End-to-end: authenticated packets (docs/wire-protocol.md).

mien-device --new-key writes a private key; a key file others can read is
refused by both programs; a keyed device into a keyed host delivers every
frame; the packets on the wire carry a tag that Python's own hmac accepts
(an implementation independent of libsodium); captured packets replayed
into the host are dropped as replays; a plain device into a keyed host, and
a keyed device into a plain host, deliver nothing and the host's summary
says why."""

import argparse
import hashlib
import hmac
import os
import shutil
import socket
import stat
import struct
import subprocess
import sys

from e2e_common import free_udp_port, read_lines

FRAMES = 20


class Checker:
    def __init__(self):
        self.errors = []

    def check(self, ok, what):
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            self.errors.append(what)


def start_host(args, extra, record):
    """mien-host on a free port, once it says it is listening."""
    for _ in range(5):
        port = free_udp_port()
        host = subprocess.Popen([args.host, "--listen", f"udp:127.0.0.1:{port}", "--record", record,
                                 *extra], stderr=subprocess.PIPE, text=True)
        first = host.stderr.readline()
        if "listening on" in first:
            return host, port
        host.wait()
    raise RuntimeError("could not start mien-host")


def finish(host):
    try:
        _, err = host.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        host.kill()
        _, err = host.communicate()
    return host.returncode, err


def device(args, port, key=None, frames=FRAMES, record=None):
    cmd = [args.device, "--camera", f"file:{args.image}?repeat={frames}", "--send",
           f"udp:127.0.0.1:{port}", "--quiet"]
    if key:
        cmd += ["--key", key]
    if record:
        cmd += ["--record", record]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=240)


def main():
    ap = argparse.ArgumentParser()
    for a in ("--device", "--host", "--image", "--work"):
        ap.add_argument(a, required=True)
    args = ap.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    c = Checker()

    # A new key: private, and never overwritten.
    key = os.path.join(args.work, "link.key")
    r = subprocess.run([args.device, "--new-key", key], capture_output=True, text=True)
    c.check(r.returncode == 0 and os.path.exists(key), f"--new-key exits 0 ({r.returncode})")
    c.check(stat.S_IMODE(os.stat(key).st_mode) == 0o600, "the new key file has mode 0600")
    with open(key) as f:
        text = f.read()
    c.check(len(text) == 65 and text.endswith("\n"), "the key file is 64 hex digits and a newline")
    key_bytes = bytes.fromhex(text.strip())
    r = subprocess.run([args.device, "--new-key", key], capture_output=True, text=True)
    c.check(r.returncode == 1 and "File exists" in r.stderr,
            f"--new-key refuses an existing file: {r.stderr.strip()}")

    # A key file others can read: refused by both, one line naming it.
    open_key = os.path.join(args.work, "open.key")
    shutil.copy(key, open_key)
    os.chmod(open_key, 0o644)
    r = device(args, 9, key=open_key, frames=1)
    lines = r.stderr.strip().splitlines()
    c.check(r.returncode == 1 and len(lines) == 1 and open_key in lines[0] and "0644" in lines[0],
            f"mien-device refuses a 0644 key: {r.stderr.strip()}")
    r = subprocess.run([args.host, "--listen", "udp:127.0.0.1:0", "--key", open_key, "--timeout",
                        "1"], capture_output=True, text=True, timeout=30)
    c.check(r.returncode != 0 and open_key in r.stderr and "chmod 600" in r.stderr,
            f"mien-host refuses a 0644 key: {r.stderr.strip()}")

    # Keyed device -> keyed host: every frame, the same lines at both ends.
    host_rec = os.path.join(args.work, "keyed_host.jsonl")
    dev_rec = os.path.join(args.work, "keyed_device.jsonl")
    host, port = start_host(args, ["--key", key, "--frames", str(FRAMES), "--timeout", "120"],
                            host_rec)
    d = device(args, port, key=key, record=dev_rec)
    code, err = finish(host)
    print(err.strip())
    c.check(d.returncode == 0, f"keyed device exits 0 ({d.returncode}: {d.stderr.strip()})")
    c.check(code == 0, f"keyed host exits 0 ({code})")
    got, sent = read_lines(host_rec), read_lines(dev_rec)
    c.check(len(got) == FRAMES and got == sent, f"keyed host got {len(got)} of {FRAMES}, as sent")
    c.check("authentication: 0 dropped" in err and "1 session(s)" in err,
            "the host's summary counts no drops and one session")

    # The packets on the wire: 84 bytes, with a tag Python's hmac accepts.
    # Captured, then sent twice into a keyed host: once accepted, then replays.
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as cap:
        cap.bind(("127.0.0.1", 0))
        cap.settimeout(5)
        d = device(args, cap.getsockname()[1], key=key, frames=10)
        packets = []
        try:
            while len(packets) < 10:
                packets.append(cap.recv(512))
        except socket.timeout:
            pass
    c.check(len(packets) == 10 and all(len(p) == 84 for p in packets),
            f"10 packets of 84 bytes on the wire ({[len(p) for p in packets]})")
    good = all(hmac.compare_digest(hmac.new(key_bytes, p[:68], hashlib.sha512).digest()[:16], p[68:])
               for p in packets)
    c.check(good, "every tag is HMAC-SHA-512 of bytes 0..67, cut to 16 (Python's hmac)")
    sessions = {struct.unpack("<Q", p[60:68])[0] for p in packets}
    c.check(len(sessions) == 1, "one session id in one run")
    replay_rec = os.path.join(args.work, "replay_host.jsonl")
    host, port = start_host(args, ["--key", key, "--timeout", "3"], replay_rec)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        for p in packets + packets:
            tx.sendto(p, ("127.0.0.1", port))
        forged = bytearray(packets[-1])
        forged[20] ^= 0x40  # an AU changed
        tx.sendto(bytes(forged), ("127.0.0.1", port))
    code, err = finish(host)
    print(err.strip())
    c.check(len(read_lines(replay_rec)) == 10, f"replayed packets: {len(read_lines(replay_rec))} "
            "frames recorded, 10 expected")
    c.check("10 replayed" in err and "1 bad tag" in err,
            "the host counts the 10 replays and the altered packet")

    # Plain device -> keyed host: nothing delivered, the cause counted.
    plain_rec = os.path.join(args.work, "plain_into_keyed.jsonl")
    host, port = start_host(args, ["--key", key, "--timeout", "3"], plain_rec)
    d = device(args, port, frames=5)
    code, err = finish(host)
    print(err.strip())
    c.check(not read_lines(plain_rec), "a plain device drives nothing on a keyed host")
    c.check("5 without a tag" in err, "the keyed host counts 5 packets without a tag")

    # Keyed device -> plain host: nothing delivered, and a hint.
    keyed_rec = os.path.join(args.work, "keyed_into_plain.jsonl")
    host, port = start_host(args, ["--timeout", "3"], keyed_rec)
    d = device(args, port, key=key, frames=5)
    code, err = finish(host)
    print(err.strip())
    c.check(not read_lines(keyed_rec), "a keyed device drives nothing on a plain host")
    c.check("give this host the key" in err, "the plain host says the packets carry a key")

    if c.errors:
        print(f"FAIL: {len(c.errors)} check(s)", file=sys.stderr)
        return 1
    print("PASS: authenticated stream")
    return 0


if __name__ == "__main__":
    sys.exit(main())
