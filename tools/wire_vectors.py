#!/usr/bin/env python3
"""Independent generator of the wire-protocol v1 test vectors.

Uses only `struct`, `zlib`, `hmac` and `hashlib`, not the C++ code (nor
libsodium), so the vectors in docs/wire-protocol.md,
tests/unit/core/test_wire_packet.cpp and tests/unit/drivers/test_link_auth.cpp
check the codec and the authenticated packets against a second
implementation of the layout.

  tools/wire_vectors.py              print the vectors (markdown)
  tools/wire_vectors.py --auth       print the authenticated vectors (markdown)
  tools/wire_vectors.py --corpus DIR write fuzz seeds to DIR/packet, DIR/cobs, DIR/auth
"""
import argparse
import hashlib
import hmac
import os
import random
import struct
import zlib

AU_NAMES = ["LBV", "RBV", "LBI", "RBI", "LEC", "REC", "DCH", "CLV", "CJV", "LCV", "RCV"]
TRI = {0: 0, 1: 1, -1: 2}  # neutral, positive, negative -> wire code


def states_word(s):
    return (s["brow_frown"] << 0 | s["eye_closed_left"] << 1 | s["eye_closed_right"] << 2
            | TRI[s["mouth_emotion"]] << 3 | TRI[s["mouth_shape"]] << 5
            | s["mouth_closed"] << 7 | TRI[s["asymmetry"]] << 8)


def packet(v):
    body = struct.pack("<2sBBHIQH11h3h3hBB", b"mi", 1, v["flags"], v["device"], v["sequence"],
                       v["capture_us"], states_word(v["states"]), *v["au"], *v["rot"],
                       *v["trans"], v["confidence"], 0)
    assert len(body) == 56
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


NEUTRAL_STATES = dict(brow_frown=0, eye_closed_left=0, eye_closed_right=0, mouth_emotion=0,
                      mouth_shape=0, mouth_closed=0, asymmetry=0)

VECTORS = [
    dict(name="neutral", title="Neutral frame, no face",
         flags=0x00, device=1, sequence=0, capture_us=0, states=NEUTRAL_STATES,
         au=[0] * 11, rot=[0, 0, 0], trans=[0, 0, 0], confidence=0),
    dict(name="expressive", title="Expressive frame: negative values, every state set",
         flags=0x07, device=0x0102, sequence=123456, capture_us=1_700_000_123_456,
         states=dict(brow_frown=1, eye_closed_left=1, eye_closed_right=1, mouth_emotion=-1,
                     mouth_shape=1, mouth_closed=1, asymmetry=-1),
         # LBV -0.5, RBV 0.25, LBI 1.0, RBI 0.75, LEC 1.0, REC 0.5, DCH -1.0,
         # CLV 0.125, CJV 0.3 (raw 4915), LCV -0.25, RCV -0.75
         au=[-8192, 4096, 16384, 12288, 16384, 8192, -16384, 2048, 4915, -4096, -12288],
         # rx -0.1 rad (raw -819), ry 0.5 rad, rz -0.25 rad
         rot=[-819, 4096, -2048],
         # tx -12.5 mm, ty 3.25 mm, tz 600 mm
         trans=[-100, 26, 4800], confidence=200),
    dict(name="edge", title="Saturated and edge values",
         flags=0x01, device=0xFFFF, sequence=0xFFFFFFFF, capture_us=0xFFFFFFFFFFFFFFFF,
         states=dict(brow_frown=0, eye_closed_left=1, eye_closed_right=0, mouth_emotion=1,
                     mouth_shape=-1, mouth_closed=0, asymmetry=1),
         au=[-32768, 32767, -32768, 32767, -1, 1, -32768, 32767, 0, -32768, 32767],
         rot=[32767, -32768, 1], trans=[-32768, 32767, -1], confidence=255),
]


# Authenticated packets (docs/wire-protocol.md): the packet, a u64 session id,
# and the first 16 bytes of HMAC-SHA-512-256 (= HMAC-SHA-512 cut to 32 bytes,
# libsodium's crypto_auth) of the 68 bytes before it.
AUTH_KEY = bytes(range(32))
AUTH_SESSION = 0x0123456789ABCDEF


def auth_packet(p, key=AUTH_KEY, session=AUTH_SESSION):
    signed = p + struct.pack("<Q", session)
    return signed + hmac.new(key, signed, hashlib.sha512).digest()[:16]


def hexstr(b):
    return " ".join(f"{x:02x}" for x in b)


def cobs_encode(data):
    """COBS with a trailing 0x00 delimiter (reference for the corpus)."""
    out = bytearray()
    block = bytearray()
    for i, b in enumerate(data):
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out += b"\xff" + block
                block = bytearray()
                if i + 1 == len(data):
                    return bytes(out) + b"\x00"
    out += bytes([len(block) + 1]) + block
    return bytes(out) + b"\x00"


def serial_frame(data):
    return b"\x00" + cobs_encode(data)


def print_markdown():
    for v in VECTORS:
        p = packet(v)
        print(f"### {v['title']} (`{v['name']}`)\n")
        print(f"flags 0x{v['flags']:02x}, device {v['device']}, sequence {v['sequence']}, "
              f"capture {v['capture_us']} us, states word 0x{states_word(v['states']):04x}, "
              f"confidence {v['confidence']}")
        print("AU raw: " + ", ".join(f"{n} {a}" for n, a in zip(AU_NAMES, v["au"])))
        print(f"rotation raw {v['rot']}, translation raw {v['trans']}, "
              f"crc 0x{zlib.crc32(p[:56]):08x}\n")
        print("```")
        for i in range(0, len(p), 20):
            print(hexstr(p[i:i + 20]))
        print("```\n")
        print("Serial frame: `" + hexstr(serial_frame(p)) + "`\n")


def print_auth_markdown():
    print(f"Key (the file's text): `{AUTH_KEY.hex()}`; session id 0x{AUTH_SESSION:016x}\n")
    for v in VECTORS:
        a = auth_packet(packet(v))
        print(f"### `{v['name']}`, authenticated\n")
        print("```")
        for i in range(0, len(a), 20):
            print(hexstr(a[i:i + 20]))
        print("```\n")
        print(f"Tag: `{hexstr(a[68:])}`\n")


def write(path, data):
    with open(path, "wb") as f:
        f.write(data)


def write_corpus(root):
    rng = random.Random(1)
    pk = os.path.join(root, "packet")
    cb = os.path.join(root, "cobs")
    os.makedirs(pk, exist_ok=True)
    os.makedirs(cb, exist_ok=True)
    packets = {v["name"]: packet(v) for v in VECTORS}
    for name, p in packets.items():
        write(os.path.join(pk, f"{name}.bin"), p)
        write(os.path.join(pk, f"{name}_trunc.bin"), p[:rng.randrange(1, 60)])
    e = bytearray(packets["expressive"])
    write(os.path.join(pk, "empty.bin"), b"")
    write(os.path.join(pk, "long.bin"), bytes(e) + b"\x00")
    for at, name in [(56, "bad_crc"), (0, "bad_magic")]:
        b = bytearray(e)
        b[at] ^= 0xFF
        write(os.path.join(pk, f"{name}.bin"), bytes(b))
    write(os.path.join(pk, "version2.bin"), bytes(e[:2]) + b"\x02" + bytes(e[3:]))

    def resealed(edit):
        b = bytearray(e[:56])
        edit(b)
        return bytes(b) + struct.pack("<I", zlib.crc32(bytes(b)))

    write(os.path.join(pk, "flag_unknown.bin"), resealed(lambda b: b.__setitem__(3, 0x08)))
    write(os.path.join(pk, "reserved55.bin"), resealed(lambda b: b.__setitem__(55, 1)))
    write(os.path.join(pk, "states_reserved.bin"), resealed(lambda b: b.__setitem__(19, 0x04)))
    write(os.path.join(pk, "tristate3.bin"), resealed(lambda b: b.__setitem__(18, 0x18)))

    frames = [serial_frame(p) for p in packets.values()]
    for name, f in zip(packets, frames):
        write(os.path.join(cb, f"{name}.bin"), f)
    write(os.path.join(cb, "all.bin"), b"".join(frames))
    noise = bytes(rng.randrange(256) for _ in range(200))
    write(os.path.join(cb, "noise_then_frame.bin"), noise + frames[1])
    write(os.path.join(cb, "frame_noise_frame.bin"), frames[0] + noise[:50] + frames[2])
    write(os.path.join(cb, "partial_frame.bin"), frames[1][:30] + frames[2])
    write(os.path.join(cb, "no_leading_delim.bin"), cobs_encode(packets["edge"]))
    write(os.path.join(cb, "oversize.bin"), b"\x00" + b"\x11" * 400 + frames[1])
    write(os.path.join(cb, "delims.bin"), b"\x00" * 8)
    write(os.path.join(cb, "bad_crc.bin"), serial_frame(bytes(e[:56]) + b"\x00\x00\x00\x00"))
    write(os.path.join(cb, "wiki_254.bin"), cobs_encode(bytes(range(1, 255))))
    write(os.path.join(cb, "wiki_255.bin"), cobs_encode(bytes(range(0, 255))))
    write(os.path.join(cb, "bad_block.bin"), b"\x00\x05\x11\x22\x00")

    au = os.path.join(root, "auth")
    os.makedirs(au, exist_ok=True)
    for name, p in packets.items():
        write(os.path.join(au, f"{name}.bin"), auth_packet(p))
    write(os.path.join(au, "plain.bin"), packets["neutral"])
    bad = bytearray(auth_packet(packets["expressive"]))
    bad[70] ^= 1
    write(os.path.join(au, "bad_tag.bin"), bytes(bad))
    write(os.path.join(au, "other_session.bin"), auth_packet(packets["expressive"], session=7))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", help="write fuzz seed corpora under this directory")
    ap.add_argument("--auth", action="store_true", help="the authenticated vectors")
    args = ap.parse_args()
    if args.corpus:
        write_corpus(args.corpus)
    elif args.auth:
        print_auth_markdown()
    else:
        print_markdown()


if __name__ == "__main__":
    main()
