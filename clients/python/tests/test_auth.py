"""Authenticated packets: the vectors of docs/wire-protocol.md, and the
receiver's rules (bad tag, replays, sessions) as mien-host applies them."""

import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from mien_client.auth import (BAD_TAG, NO_TAG, REPLAYED, RETIRED_SESSION, SESSION_BUSY,  # noqa: E402
                              Opener, load_key, seal)
from mien_client.packet import Frame, decode_packet, encode_packet  # noqa: E402

KEY = bytes(range(32))
EXPRESSIVE_AUTH = bytes.fromhex(
    "6d 69 01 07 02 01 40 e2 01 00 40 4a e7 cf 8b 01 00 00 b7 02 "
    "00 e0 00 10 00 40 00 30 00 40 00 20 00 c0 00 08 33 13 00 f0 "
    "00 d0 cd fc 00 10 00 f8 9c ff 1a 00 c0 12 c8 00 95 d6 3f cc "
    "ef cd ab 89 67 45 23 01 63 53 90 bd 64 80 3b 36 5a 8c d2 b0 "
    "96 36 02 1b")


def packet(device, seq):
    f = Frame(device_id=device, sequence=seq, capture_time_us=1000 + seq)
    return encode_packet(f)


class Vectors(unittest.TestCase):
    def test_seals_and_opens_the_documented_vector(self):
        self.assertEqual(seal(KEY, EXPRESSIVE_AUTH[:60], 0x0123456789ABCDEF), EXPRESSIVE_AUTH)
        inner = Opener(KEY).open(EXPRESSIVE_AUTH, 0.0)
        self.assertEqual(decode_packet(inner).device_id, 258)

    def test_every_flipped_byte_fails(self):
        for i in range(84):
            bad = bytearray(EXPRESSIVE_AUTH)
            bad[i] ^= 0x10
            o = Opener(KEY)
            self.assertIsNone(o.open(bytes(bad), 0.0))
            self.assertEqual(o.dropped, {BAD_TAG: 1})
        o = Opener(KEY)
        self.assertIsNone(o.open(EXPRESSIVE_AUTH[:60], 0.0))
        self.assertEqual(o.dropped, {NO_TAG: 1})


class Rules(unittest.TestCase):
    def test_replays_and_sessions(self):
        o = Opener(KEY, retired_sessions=2)
        op = lambda sid, seq, t: o.open(seal(KEY, packet(3, seq), sid), t) is not None
        self.assertTrue(op(10, 500, 0.0))
        self.assertFalse(op(10, 500, 0.01))        # replayed
        self.assertTrue(op(10, 503, 0.02))
        self.assertTrue(op(10, 501, 0.03))         # late, in the window
        self.assertFalse(op(11, 0, 0.1))           # a second live session
        self.assertTrue(op(11, 0, 0.6))            # the old one silent 0.5 s: a restart
        self.assertFalse(op(10, 504, 5.0))         # the retired session again
        self.assertTrue(op(10 + 3, 0, 6.0))
        self.assertEqual(o.dropped, {REPLAYED: 1, SESSION_BUSY: 1, RETIRED_SESSION: 1})
        self.assertEqual(o.sessions, 3)


class KeyFiles(unittest.TestCase):
    def test_refuses_a_key_others_can_read(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "k")
            with open(path, "w") as f:
                f.write(KEY.hex() + "\n")
            os.chmod(path, 0o644)
            with self.assertRaises(ValueError) as e:
                load_key(path)
            self.assertIn("chmod 600", str(e.exception))
            os.chmod(path, 0o600)
            self.assertEqual(load_key(path), KEY)


if __name__ == "__main__":
    unittest.main()
