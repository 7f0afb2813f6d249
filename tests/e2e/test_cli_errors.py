#!/usr/bin/env python3
"""Both binaries print one clear error line and exit non-zero on a bad
argument, a missing file and a port in use."""

import argparse
import os
import socket
import subprocess
import sys


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    return p.returncode, p.stderr.strip()


def main():
    ap = argparse.ArgumentParser()
    for a in ("--device", "--host", "--work", "--image"):
        ap.add_argument(a, required=True)
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    failures = []

    def expect(cmd, needle):
        code, err = run(cmd)
        first = err.splitlines()[0] if err else ""
        if code == 0 or needle not in first:
            failures.append(f"{' '.join(cmd[1:])}: exit {code}, first line {first!r}, wanted {needle!r}")

    missing = os.path.join(args.work, "no-such-file.mp4")
    expect([args.device, "--bogus"], "unknown argument '--bogus'")
    expect([args.device, "--camera", f"file:{missing}", "--record", "/dev/null"], "no such file")
    expect([args.device, "--camera", "v4l9:x", "--record", "/dev/null"], "unknown camera")
    expect([args.device, "--camera", f"file:{args.image}", "--send", "udp:nowhere"], "udp:nowhere")
    expect([args.device, "--frames", "zero"], "--frames")
    expect([args.device, "--camera", f"file:{args.work}", "--record", "/dev/null"], "no images")
    # Every write error on a recording is an error (a full disk here).
    expect([args.device, "--camera", f"file:{args.image}?repeat=3", "--record", "/dev/full", "--quiet"],
           "cannot write /dev/full")
    expect([args.device, "--config", args.work], "it is a directory")
    # A cascade file that is empty or zeroed is named, not an OpenCV assertion.
    empty = os.path.join(args.work, "empty-cascade.xml")
    open(empty, "w").close()
    zeroed = os.path.join(args.work, "zeroed-cascade.xml")
    with open(zeroed, "wb") as f:
        f.write(bytes(4096))
    for bad in (empty, zeroed):
        expect([args.device, "--camera", f"file:{args.image}", "--record", "/dev/null", "--quiet",
                "--cascade", bad], f"face cascade {bad}: not an OpenCV cascade")
    expect([args.host, "--config", args.work], "it is a directory")
    expect([args.host, "--bogus"], "unknown argument '--bogus'")
    expect([args.host], "--listen is required")
    expect([args.host, "--listen", "tcp:9"], "tcp:9")
    typo = os.path.join(args.work, "host-typo.toml")
    with open(typo, "w") as f:
        f.write('[input]\nlisten = "udp:0"\n[render]\nmdoe = "window"\n')
    expect([args.host, "--config", typo], "render.mdoe: unknown key")
    expect([args.host, "--listen", "serial:/dev/no-such-tty"], "/dev/no-such-tty")
    expect([args.host, "--listen", "udp:0", "--record", "/no/such/dir/x.jsonl"], "/no/such/dir")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        expect([args.host, "--listen", f"udp:127.0.0.1:{port}", "--timeout", "1"], "in use")
    if failures:
        print("FAIL:\n  " + "\n  ".join(failures), file=sys.stderr)
        return 1
    print("PASS: every bad invocation gave one clear line and a non-zero exit")
    return 0


if __name__ == "__main__":
    sys.exit(main())
