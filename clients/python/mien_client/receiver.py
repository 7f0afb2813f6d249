"""A UDP receiver for the stream: decodes packets, tracks each device's
sequence numbers (new, late, duplicate, restart; 64-entry window as in
docs/wire-protocol.md) and iterates frames."""

import socket
import time
from dataclasses import dataclass
from typing import Dict, Iterator, Optional

from .auth import Opener
from .packet import DecodeError, Frame, decode_packet

WINDOW = 64


@dataclass
class StreamStats:
    accepted: int = 0
    duplicates: int = 0
    late: int = 0
    restarts: int = 0
    lost: int = 0


class _Tracker:
    def __init__(self):
        self.stats = StreamStats()
        self.newest: Optional[int] = None
        self.newest_t = 0
        self.seen = set()
        self.since = 0

    def offer(self, seq: int, t_us: int) -> bool:
        s = self.stats
        if self.newest is None:
            return self._restart(seq, t_us, count=False)
        ahead = (seq - self.newest) & 0xFFFFFFFF
        if 0 < ahead < 0x80000000:
            # Numbers that leave the window unseen are lost; those from before
            # the stream started (`since`) never count.
            for k in range(min(ahead, WINDOW)):
                x = (self.newest - (WINDOW - 1) + k) & 0xFFFFFFFF
                if ((x - self.since) & 0xFFFFFFFF) < 0x80000000 and x not in self.seen:
                    s.lost += 1
            s.lost += max(0, ahead - WINDOW)
            self.newest, self.newest_t = seq, t_us
            self.seen.add(seq)
            self.seen = {x for x in self.seen if ((seq - x) & 0xFFFFFFFF) < WINDOW}
            s.accepted += 1
            return True
        behind = (self.newest - seq) & 0xFFFFFFFF
        if behind >= WINDOW or t_us > self.newest_t:
            return self._restart(seq, t_us, count=True)
        if seq in self.seen:
            s.duplicates += 1
            return False
        self.seen.add(seq)
        s.late += 1
        s.accepted += 1
        return True

    def _restart(self, seq, t_us, count):
        self.newest, self.newest_t, self.seen, self.since = seq, t_us, {seq}, seq
        self.stats.accepted += 1
        if count:
            self.stats.restarts += 1
        return True


class Receiver:
    """Receiver(port=9000) binds UDP; frames() yields decoded frames."""

    def __init__(self, port: int = 9000, host: str = "0.0.0.0", key: Optional[bytes] = None):
        """key: the stream's pre-shared key (auth.load_key): then only packets
        authenticated with it count, and `opener.dropped` says why others
        did not."""
        self.opener = Opener(key) if key is not None else None
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, port))
        self.port = self.sock.getsockname()[1]
        self.bad: Dict[str, int] = {}
        self._trackers: Dict[int, _Tracker] = {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        self.sock.close()

    @property
    def streams(self) -> Dict[int, StreamStats]:
        return {d: t.stats for d, t in self._trackers.items()}

    def receive(self, timeout: Optional[float] = None) -> Optional[Frame]:
        """The next deliverable frame, or None when timeout seconds passed."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            self.sock.settimeout(left)
            try:
                data = self.sock.recv(512)
            except (socket.timeout, BlockingIOError):
                return None
            if self.opener is not None:
                data = self.opener.open(data, time.monotonic())
                if data is None:
                    continue
            try:
                frame = decode_packet(data)
            except DecodeError as e:
                self.bad[e.status] = self.bad.get(e.status, 0) + 1
                continue
            tracker = self._trackers.setdefault(frame.device_id, _Tracker())
            if tracker.offer(frame.sequence, frame.capture_time_us):
                return frame

    def frames(self, timeout: Optional[float] = None) -> Iterator[Frame]:
        """Frames until none came for `timeout` seconds (forever when None)."""
        while True:
            f = self.receive(timeout)
            if f is None:
                return
            yield f
