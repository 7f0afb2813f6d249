"""Receive and decode mien's face-coefficient stream (wire protocol v1)."""

from .auth import Opener, load_key
from .packet import (AU_NAMES, PACKET_SIZE, DecodeError, FaceStates, Frame, HeadPose,
                     decode_packet, encode_packet)
from .receiver import Receiver, StreamStats
from .rig import TARGET_NAMES, target_weights

__all__ = [
    "AU_NAMES", "PACKET_SIZE", "DecodeError", "FaceStates", "Frame", "HeadPose",
    "decode_packet", "encode_packet", "Receiver", "StreamStats", "TARGET_NAMES",
    "target_weights", "Opener", "load_key",
]
