#!/usr/bin/env python3
"""Read and set one parameter of an hddservo drive over CAN, with python-can.

    python3 set_gain.py pid_kp                  # read:  pid_kp = 0.02618 V/um
    python3 set_gain.py pid_kp 0.05             # stage, commit, read back
    python3 set_gain.py --channel can0 --node 2 nn_lambda 600

Everything it needs to know about the parameter (raw id, fixed-point format, range, unit) comes
from the drive itself (GET_INFO and DESCRIBE), so the script works with any firmware version.
The frames are plain 8-byte classic CAN frames, built with struct: docs/hil.md and
firmware/protocol/param_frames.hpp describe them; firmware/protocol/hddservo.dbc decodes them in
any CAN tool. Needs python-can (Debian: python3-can) and a SocketCAN interface.
Exit status: 0 ok, 1 refused by the drive, 2 bad arguments, 3 no answer.
"""
import argparse
import struct
import sys
import time

import can

REQUEST_BASE, RESPONSE_BASE = 0x600, 0x580
GET_INFO, DESCRIBE, READ, WRITE, COMMIT = 0x01, 0x02, 0x10, 0x11, 0x12
STATUS = ["ok", "unknown id", "out of range", "read-only", "wrong state (stop the controller first?)",
          "locked (the write lock is on: unlock the drive first, docs/security.md)", "malformed", "inconsistent set"]


class DriveError(Exception):
    def __init__(self, message, exit_code):
        super().__init__(message)
        self.exit_code = exit_code


class Drive:
    """One drive on a bus: request/response matched on the sequence number."""

    def __init__(self, bus, node, timeout_s=0.5):
        self.bus, self.node, self.timeout_s, self.seq = bus, node, timeout_s, 0

    def request(self, command, payload=b""):
        self.seq = (self.seq + 1) & 0xFF
        data = (bytes([command, self.seq]) + payload).ljust(8, b"\0")
        self.bus.send(can.Message(arbitration_id=REQUEST_BASE + self.node, data=data, is_extended_id=False))
        deadline = time.monotonic() + self.timeout_s
        while (left := deadline - time.monotonic()) > 0:
            msg = self.bus.recv(left)
            if msg is None or msg.arbitration_id != RESPONSE_BASE + self.node or len(msg.data) != 8:
                continue
            echo, seq, status, arg, value = struct.unpack("<BBBBI", msg.data)
            if echo == command | 0x80 and seq == self.seq:
                return status, arg, value
        raise DriveError(f"no answer from node {self.node} on {self.bus.channel_info}", 3)

    def checked(self, what, command, payload=b""):
        status, arg, value = self.request(command, payload)
        if status != 0:
            raise DriveError(f"{what}: refused by the drive: {STATUS[status] if status < len(STATUS) else status}", 1)
        return arg, value

    def text(self, index, first_chunk, length=32):
        out = b""
        for k in range((length + 3) // 4):
            _, chunk = self.checked("describe", DESCRIBE, bytes([index, first_chunk + k]))
            out += struct.pack("<I", chunk)
        return out.split(b"\0")[0][:length].decode()

    def find(self, name):
        """The drive's description of parameter `name`: raw id, Q format, range, unit."""
        count, _ = self.checked("get_info", GET_INFO)
        for index in range(count):
            _, header = self.checked("describe", DESCRIBE, bytes([index, 0]))
            raw_id, frac_bits, name_len = header & 0xFF, struct.unpack("b", bytes([(header >> 8) & 0xFF]))[0], header >> 24
            if name_len != len(name) or self.text(index, 16, name_len) != name:
                continue
            lo = struct.unpack("<i", struct.pack("<I", self.checked("describe", DESCRIBE, bytes([index, 1]))[1]))[0]
            hi = struct.unpack("<i", struct.pack("<I", self.checked("describe", DESCRIBE, bytes([index, 2]))[1]))[0]
            return {"id": raw_id, "scale": 2.0 ** frac_bits, "min": lo, "max": hi, "unit": self.text(index, 32)}
        raise DriveError(f"the drive has no parameter named {name!r}", 2)

    def read(self, p, staged=False):
        _, raw = self.checked("read", READ, bytes([p["id"], 1 if staged else 0]))
        return struct.unpack("<i", struct.pack("<I", raw))[0] / p["scale"]

    def write_and_commit(self, p, value):
        raw = round(value * p["scale"])
        if not p["min"] <= raw <= p["max"]:
            raise DriveError(f"{value} is outside [{p['min'] / p['scale']:.6g}, {p['max'] / p['scale']:.6g}] {p['unit']}", 2)
        self.checked("write", WRITE, struct.pack("<Bi", p["id"], raw))
        _, generation = self.checked("commit", COMMIT)
        return generation


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("name", help="parameter name, e.g. pid_kp")
    ap.add_argument("value", nargs="?", type=float, help="new value in the parameter's unit (omit to read)")
    ap.add_argument("--channel", default="vcan0", help="SocketCAN interface (default vcan0)")
    ap.add_argument("--node", type=int, default=1, choices=range(1, 16), metavar="1..15", help="drive node id (default 1)")
    ap.add_argument("--timeout-s", type=float, default=0.5, help="wait this long for each answer")
    args = ap.parse_args()
    try:
        with can.Bus(interface="socketcan", channel=args.channel,
                     can_filters=[{"can_id": RESPONSE_BASE + args.node, "can_mask": 0x7FF}]) as bus:
            drive = Drive(bus, args.node, args.timeout_s)
            p = drive.find(args.name)
            if args.value is not None:
                generation = drive.write_and_commit(p, args.value)
                print(f"committed as generation {generation}")
                time.sleep(0.05)  # the commit lands on the next sample boundary
            print(f"{args.name} = {drive.read(p):.6g} {p['unit']}")
    except DriveError as e:
        print(f"set_gain: {e}", file=sys.stderr)
        return e.exit_code
    return 0


if __name__ == "__main__":
    sys.exit(main())
