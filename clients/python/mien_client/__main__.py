"""mien-listen: print the stream, one line per frame."""

import argparse

from .auth import load_key
from .receiver import Receiver


def main(argv=None):
    ap = argparse.ArgumentParser(prog="mien-listen", description=__doc__)
    ap.add_argument("--port", type=int, default=9000)
    ap.add_argument("--timeout", type=float, default=None,
                    help="stop when no packet came for this many seconds")
    ap.add_argument("--key", help="accept only packets authenticated with this key file "
                    "(mien-device --new-key; mode 0600)")
    args = ap.parse_args(argv)
    try:
        key = load_key(args.key) if args.key else None
    except (OSError, ValueError) as e:
        ap.exit(1, f"mien-listen: {e}\n")
    with Receiver(port=args.port, key=key) as rx:
        for f in rx.frames(timeout=args.timeout):
            aus = " ".join(f"{k}={v:+.3f}" for k, v in f.au.items())
            print(f"device {f.device_id} seq {f.sequence} face {int(f.face_present)} {aus}",
                  flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
