"""An independent reader of OpenSeeFace's per-face packet and of what its
Unity receiver makes of it, written from reading OpenSeeFace's
Unity/OpenSee.cs (readFromPacket) and Unity/OpenSeeIKTarget.cs (RunUpdate),
not copied from them: the packet layout, the receiver's quaternion and
translation conversions, its calibration (the first accepted pose is the
neutral one: rotation q * inverse(q0), position (t - t0) * 0.3) and Unity's
Euler angles (Quaternion.eulerAngles: Z, then X, then Y, in degrees).

Used by tests/e2e/test_osf_reference.py and tools/forward/osf_side_by_side.py."""

import math
import struct

LAYOUT = struct.Struct("<d i 2f 2f B f 4f 3f 3f 68f 136f 210f 14f")
PACKET_SIZE = LAYOUT.size
assert PACKET_SIZE == 1785

FEATURES = ["eye_l", "eye_r", "eyebrow_steepness_l", "eyebrow_updown_l", "eyebrow_quirk_l",
            "eyebrow_steepness_r", "eyebrow_updown_r", "eyebrow_quirk_r",
            "mouth_corner_updown_l", "mouth_corner_inout_l", "mouth_corner_updown_r",
            "mouth_corner_inout_r", "mouth_open", "mouth_wide"]

# OpenSeeIKTarget's default translation scale.
TRANSLATION_SCALE = 0.3


class Packet:
    """The fields of one packet, as the tracker writes them."""

    def __init__(self, data):
        if len(data) != PACKET_SIZE:
            raise ValueError(f"packet of {len(data)} bytes, not {PACKET_SIZE}")
        v = LAYOUT.unpack(data)
        self.time, self.id = v[0], v[1]
        self.width, self.height = v[2], v[3]
        self.right_open, self.left_open = v[4], v[5]
        self.got_3d, self.fit_error = v[6], v[7]
        self.quaternion = v[8:12]  # x, y, z, w
        self.euler = v[12:15]
        self.translation = v[15:18]
        self.confidence = v[18:86]
        self.points = [(v[86 + 2 * i], v[87 + 2 * i]) for i in range(68)]  # column, row
        self.points3d = [v[222 + 3 * i:225 + 3 * i] for i in range(70)]
        self.features = dict(zip(FEATURES, v[432:446]))


def read_packets(blob):
    if len(blob) % PACKET_SIZE:
        raise ValueError(f"{len(blob)} bytes is not a whole number of packets")
    return [Packet(blob[i:i + PACKET_SIZE]) for i in range(0, len(blob), PACKET_SIZE)]


# Quaternions as (x, y, z, w), Hamilton products, as Unity's.
def q_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def q_inverse(q):
    n = sum(c * c for c in q)
    return (-q[0] / n, -q[1] / n, -q[2] / n, q[3] / n)


def q_matrix(q):
    x, y, z, w = q
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def unity_euler(q):
    """Unity's eulerAngles of q as signed degrees (x pitch, y yaw, z roll):
    the rotation is Ry(y) Rx(x) Rz(z)."""
    m = q_matrix(q)
    x = math.degrees(math.asin(max(-1.0, min(1.0, -m[1][2]))))
    y = math.degrees(math.atan2(m[0][2], m[2][2]))
    z = math.degrees(math.atan2(m[1][0], m[1][1]))
    return (x, y, z)


def receiver_rotation(p):
    """OpenSeeIKTarget's converted quaternion of a packet."""
    qx, qy, qz, qw = p.quaternion
    return (-qy, -qx, qz, qw)


def receiver_translation(p):
    """OpenSee.cs stores (-y, x, -z) of the packet's translation, and
    OpenSeeIKTarget negates x and z of that: (y, x, z)."""
    x, y, z = p.translation
    return (y, x, z)


class IkTarget:
    """OpenSeeIKTarget without smoothing, interpolation or outlier skipping:
    the first packet it is given calibrates."""

    def __init__(self, neutral):
        self.dr = q_inverse(receiver_rotation(neutral))
        self.dt = receiver_translation(neutral)

    def pose(self, p):
        """(pitch, yaw, roll) in degrees and position (x, y, z) in the
        receiver's units, as the target transform would be set."""
        r = q_mul(receiver_rotation(p), self.dr)
        t = receiver_translation(p)
        pos = tuple((a - b) * TRANSLATION_SCALE for a, b in zip(t, self.dt))
        return unity_euler(r), pos
