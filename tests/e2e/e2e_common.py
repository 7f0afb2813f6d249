"""Helpers the end-to-end scripts share (they import it from their own folder)."""

import json
import os
import shutil
import socket
import sys


def fail(msg):
    """Ends the test as failed with one line."""
    print("FAILED:", msg, file=sys.stderr)
    sys.exit(1)


def fresh_dir(path):
    """The folder at path, emptied (made when absent)."""
    shutil.rmtree(path, ignore_errors=True)
    os.makedirs(path)
    return path


def free_udp_port():
    """A UDP port on loopback that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def read_lines(path):
    """The JSON lines of a recording; [] when the file is not there."""
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]
