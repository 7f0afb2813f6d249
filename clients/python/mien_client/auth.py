"""Authenticated packets (docs/wire-protocol.md, "Authenticated packets"):
the 60-byte packet, a u64 session id and a 16-byte tag, the first half of
HMAC-SHA-512-256 (HMAC-SHA-512 cut to 32 bytes, libsodium's crypto_auth) of
the 68 bytes before it, under a 32-byte pre-shared key. Standard library
only (hmac, hashlib); the same rules as mien-host's receiver."""

import hashlib
import hmac
import os
import stat
import struct
from typing import Dict, List

AUTH_PACKET_SIZE = 84
_SIGNED = 68
_WINDOW = 64

# Why a keyed receiver dropped a packet, as mien-host counts them.
NO_TAG = "without a tag"
BAD_TAG = "bad tag"
REPLAYED = "replayed"
RETIRED_SESSION = "of a retired session"
SESSION_BUSY = "of a second live session"


def load_key(path: str) -> bytes:
    """The key of a key file: 64 hex digits and an optional newline, in a
    file neither group nor others may read (ValueError otherwise)."""
    st = os.stat(path)
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"key file {path}: not a regular file")
    if st.st_mode & 0o077:
        raise ValueError(f"key file {path} is open to others (mode {stat.S_IMODE(st.st_mode):04o}): "
                         f"chmod 600 {path}")
    with open(path, "rb") as f:
        text = f.read(130)
    if text.endswith(b"\n"):
        text = text[:-1]
    if len(text) != 64:
        raise ValueError(f"key file {path}: expected 64 hex digits (a 32-byte key)")
    return bytes.fromhex(text.decode("ascii"))


def tag(key: bytes, signed: bytes) -> bytes:
    return hmac.new(key, signed, hashlib.sha512).digest()[:16]


def seal(key: bytes, packet: bytes, session: int) -> bytes:
    """An authenticated packet (what mien-device --key sends)."""
    signed = packet + struct.pack("<Q", session)
    return signed + tag(key, signed)


class _Session:
    def __init__(self, sid, seq, now):
        self.id, self.newest, self.seen, self.last = sid, seq, 0, now
        self.retired: List[int] = []


class Opener:
    """Checks authenticated packets; open() gives the 60-byte packet inside,
    or None, counting the cause in `dropped`."""

    def __init__(self, key: bytes, session_quiet_s: float = 0.5, retired_sessions: int = 8):
        if len(key) != 32:
            raise ValueError("the key must be 32 bytes")
        self.key, self.quiet, self.keep = key, session_quiet_s, retired_sessions
        self.dropped: Dict[str, int] = {}
        self.sessions = 0
        self._devices: Dict[int, _Session] = {}

    def _drop(self, why):
        self.dropped[why] = self.dropped.get(why, 0) + 1
        return None

    def open(self, data: bytes, now: float):
        if len(data) != AUTH_PACKET_SIZE:
            return self._drop(NO_TAG)
        if not hmac.compare_digest(tag(self.key, data[:_SIGNED]), data[_SIGNED:]):
            return self._drop(BAD_TAG)
        device, seq = struct.unpack_from("<HI", data, 4)
        sid = struct.unpack_from("<Q", data, 60)[0]
        s = self._devices.get(device)
        if s is None or sid != s.id:
            if s is not None:
                if sid in s.retired:
                    return self._drop(RETIRED_SESSION)
                if now - s.last < self.quiet:
                    return self._drop(SESSION_BUSY)
            retired = ([s.id] + s.retired)[:self.keep] if s is not None else []
            s = self._devices[device] = _Session(sid, seq, now)
            s.retired = retired
            self.sessions += 1
            return data[:60]
        ahead = (seq - s.newest) % (1 << 32)
        if ahead != 0 and ahead < (1 << 31):
            s.seen = ((s.seen << ahead) | (1 << (ahead - 1))) & ((1 << _WINDOW) - 1) if ahead <= _WINDOW else 0
            s.newest = seq
        else:
            behind = (s.newest - seq) % (1 << 32)
            if behind == 0 or behind > _WINDOW or s.seen >> (behind - 1) & 1:
                return self._drop(REPLAYED)
            s.seen |= 1 << (behind - 1)
        s.last = now
        return data[:60]
