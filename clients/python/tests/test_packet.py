"""The wire protocol's test vectors (docs/wire-protocol.md), both ways, and
the documented reject cases. The hex is copied from the document; a test
checks that the document still holds the same hex when the repository is
around."""

import os
import re
import struct
import sys
import unittest
import zlib

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from mien_client import AU_NAMES, DecodeError, decode_packet, encode_packet  # noqa: E402

VECTORS = {
    "neutral": """
6d 69 01 00 01 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00
00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00
00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 7d 1b e6 af""",
    "expressive": """
6d 69 01 07 02 01 40 e2 01 00 40 4a e7 cf 8b 01 00 00 b7 02
00 e0 00 10 00 40 00 30 00 40 00 20 00 c0 00 08 33 13 00 f0
00 d0 cd fc 00 10 00 f8 9c ff 1a 00 c0 12 c8 00 95 d6 3f cc""",
    "edge": """
6d 69 01 01 ff ff ff ff ff ff ff ff ff ff ff ff ff ff 4a 01
00 80 ff 7f 00 80 ff 7f ff ff 01 00 00 80 ff 7f 00 00 00 80
ff 7f ff 7f 00 80 01 00 00 80 ff 7f ff ff ff 00 5d 67 95 ff""",
}


def vector(name):
    return bytes.fromhex(VECTORS[name].replace("\n", " "))


def with_crc(b):
    b = bytearray(b[:56])
    return bytes(b) + struct.pack("<I", zlib.crc32(bytes(b)))


class Vectors(unittest.TestCase):
    def test_neutral(self):
        f = decode_packet(vector("neutral"))
        self.assertEqual(f.device_id, 1)
        self.assertEqual(f.sequence, 0)
        self.assertFalse(f.face_present)
        self.assertTrue(all(v == 0 for v in f.au.values()))

    def test_expressive_values(self):
        f = decode_packet(vector("expressive"))
        self.assertEqual((f.flags, f.device_id, f.sequence, f.capture_time_us),
                         (7, 258, 123456, 1700000123456))
        want = [-0.5, 0.25, 1.0, 0.75, 1.0, 0.5, -1.0, 0.125, 4915 / 16384, -0.25, -0.75]
        self.assertEqual([f.au[n] for n in AU_NAMES], want)
        p = f.pose
        self.assertEqual((p.rx, p.ry, p.rz), (-819 / 8192, 0.5, -0.25))
        self.assertEqual((p.tx, p.ty, p.tz), (-12.5, 3.25, 600.0))
        self.assertAlmostEqual(f.confidence, 200 / 255)
        s = f.states
        self.assertEqual((s.brow_frown, s.eye_closed_left, s.eye_closed_right, s.mouth_emotion,
                          s.mouth_shape, s.mouth_closed, s.asymmetry),
                         (True, True, True, -1, 1, True, -1))

    def test_edge_values(self):
        f = decode_packet(vector("edge"))
        self.assertEqual((f.device_id, f.sequence, f.capture_time_us),
                         (65535, 2**32 - 1, 2**64 - 1))
        self.assertEqual(f.au["LBV"], -2.0)
        self.assertEqual(f.au["RBV"], 32767 / 16384)
        self.assertEqual(f.pose.rz, 1 / 8192)
        self.assertEqual(f.pose.tz, -0.125)
        s = f.states
        self.assertEqual((s.eye_closed_left, s.mouth_emotion, s.mouth_shape, s.asymmetry),
                         (True, 1, -1, 1))

    def test_every_vector_reencodes_to_the_same_bytes(self):
        for name in VECTORS:
            with self.subTest(name):
                self.assertEqual(encode_packet(decode_packet(vector(name))), vector(name))

    def test_vectors_match_the_document(self):
        doc = os.path.join(os.path.dirname(__file__), "..", "..", "..", "docs",
                           "wire-protocol.md")
        if not os.path.exists(doc):
            self.skipTest("docs/wire-protocol.md not beside this copy of the client")
        text = open(doc, encoding="utf-8").read()
        # The plain packets' vectors (the authenticated ones come before them).
        text = text[text.index("\n## Test vectors\n"):]
        blocks = re.findall(r"```\n((?:[0-9a-f]{2}[ \n])+)```", text)
        self.assertEqual([bytes.fromhex(b.replace("\n", " ")) for b in blocks],
                         [vector(n) for n in ("neutral", "expressive", "edge")])


class Rejects(unittest.TestCase):
    def status(self, b):
        with self.assertRaises(DecodeError) as e:
            decode_packet(b)
        return e.exception.status

    def test_truncations_are_bad_length(self):
        v = vector("expressive")
        for n in range(3, 60):
            self.assertEqual(self.status(v[:n]), "bad length")
        self.assertEqual(self.status(v + b"\0"), "bad length")

    def test_flipped_bits_are_bad_crc(self):
        v = vector("expressive")
        for i in range(3, 60):
            for bit in range(8):
                b = bytearray(v)
                b[i] ^= 1 << bit
                self.assertEqual(self.status(bytes(b)), "bad CRC", (i, bit))

    def test_magic_version_and_fields(self):
        v = bytearray(vector("neutral"))
        self.assertEqual(self.status(b"\x4d" + bytes(v[1:])), "bad magic")
        v2 = bytearray(v)
        v2[2] = 2
        self.assertEqual(self.status(bytes(v2)), "unknown version")
        for off, val in ((3, 0x08), (19, 0x04), (18, 0x18), (55, 0x01)):
            b = bytearray(v)
            b[off] = val
            self.assertEqual(self.status(with_crc(b)), "malformed", off)


if __name__ == "__main__":
    unittest.main()
