#!/usr/bin/python3
"""Writes the seed corpus of fuzz_can_frames (tests/fuzz/corpus/): short scripted sessions in the
target's record format, one per file, so the fuzzer starts from every command, an unlocked drive,
commits on sample boundaries and the security frames. Rerun after changing the record format."""
import os
import struct
import sys

REQ, SAMPLE, UNLOCK_RESP, LEGIT_UNLOCK, ANY_ID, OWN_ID, IDLE, NEXT_SAMPLE = range(8)
FD, EXT, OTHER_NODE = 0x08, 0x10, 0x20


def rec(kind, payload=b"", dt=1, length=None):
    length = len(payload) if length is None else length
    return bytes([kind, dt, length]) + payload


def req(*b, dt=1):
    return rec(REQ, bytes(b), dt)


def write(pid, value, seq=1):
    return rec(REQ, bytes([0x11, seq, pid]) + struct.pack("<i", value) + b"\0")


def sample(index, adc=0, flags=0, dt=0):
    return rec(SAMPLE, struct.pack("<IhBx", index, adc, flags), dt)


def steps(n, adc=0):
    return b"".join(rec(NEXT_SAMPLE, struct.pack("<h", adc), 0) for _ in range(n))


def fault(what, a=0, b=0):
    """An idle record that injects a fault: 1 bus (a = 0 free, else it takes a - 1 frames, then
    refuses), 2 flash (operation a from now: b < 2 refused, else a power cut of model b - 2),
    3 flash power back."""
    return rec(IDLE, bytes([what, a, b, 0]))


COMMIT, ROLLBACK, DISCARD = req(0x12, 2), req(0x13, 3), req(0x14, 4)
SAVE, LOAD, DEFAULTS = req(0x15, 5), req(0x16, 6), req(0x17, 7)
seeds = {
    "info_describe_read": req(0x01, 1) + req(0x02, 2, 0, 0) + req(0x02, 3, 5, 16) + req(0x02, 4, 5, 32)
    + req(0x10, 5, 20, 0) + req(0x10, 6, 20, 1) + req(0x10, 7, 99, 0),
    "locked_write_commit_mode": write(20, 600 << 16) + COMMIT + req(0x20, 8, 1, 0) + ROLLBACK + steps(2),
    "unlock_write_commit_rollback": rec(LEGIT_UNLOCK) + write(20, 600 << 16) + COMMIT + steps(2) + ROLLBACK + steps(2)
    + req(0x10, 9, 20, 0),
    "unlock_mode_changes": rec(LEGIT_UNLOCK) + req(0x20, 1, 1, 0) + steps(1) + req(0x20, 2, 1, 2) + steps(1)
    + req(0x20, 3, 1, 1) + req(0x20, 4, 2, 1),
    "unlock_stop_then_scale": rec(LEGIT_UNLOCK) + write(1, 0) + COMMIT + steps(1) + write(71, 2 << 24) + write(1, 1)
    + COMMIT + steps(2) + ROLLBACK + steps(1) + ROLLBACK + steps(1),
    "unlock_inconsistent_commit": rec(LEGIT_UNLOCK) + write(43, -5 << 24) + COMMIT + DISCARD + COMMIT + COMMIT + steps(1),
    "unlock_expires": rec(LEGIT_UNLOCK) + write(60, 1 << 26) + rec(IDLE, dt=255) + write(60, 1 << 25) + COMMIT,
    "security_frames": req(0x50, 1) + req(0x50, 9) + req(0x52) + req(0x51) + rec(UNLOCK_RESP, bytes(8))
    + rec(UNLOCK_RESP, bytes(range(8))) + rec(UNLOCK_RESP, bytes(4)),
    "samples_gaps_stale_idle": sample(0) + sample(1, 100) + sample(5, -200) + sample(3) + sample(6, 32767, 1)
    + sample(7, flags=0x80) + rec(SAMPLE, bytes(7)) + rec(IDLE, dt=2) + rec(IDLE, dt=5) + sample(8)
    + sample(0xFFFFFFFF) + steps(2),
    "malformed_requests": req(0x12, 1, 0, 0, 1) + req(0x11, 2, 20) + rec(REQ, b"\x01") + rec(REQ, b"") + req(0x7F, 3)
    + rec(REQ | FD, bytes([0x01, 4]) + bytes(10)) + rec(REQ | EXT, bytes([0x01, 5])) + rec(REQ | OTHER_NODE, bytes([0x01, 6] + [0] * 6))
    + rec(REQ, bytes([0x01, 7]) + bytes(10)),
    "other_ids": rec(ANY_ID, bytes([0x01, 0x06, 0x01, 0x01])) + rec(OWN_ID, bytes([0, 0, 0, 0, 0, 0, 2, 0]))
    + rec(OWN_ID, bytes([0x81, 1, 0, 0, 0, 0, 3, 0])) + rec(ANY_ID | EXT, bytes([0x01, 0x06, 0, 0])),
    "pid_run_with_gains": rec(LEGIT_UNLOCK) + write(1, 1) + write(60, 1 << 27) + write(61, 100 << 17) + COMMIT
    + steps(5, 1000) + steps(5, -32768) + steps(5, 32767),
    "storage_save_load_defaults": SAVE + rec(LEGIT_UNLOCK) + write(60, 1 << 26) + COMMIT + steps(1) + SAVE + SAVE
    + LOAD + COMMIT + steps(1) + DEFAULTS + req(0x10, 8, 60, 1) + DISCARD + LOAD + DEFAULTS + COMMIT + steps(1),
    "storage_write_failures": rec(LEGIT_UNLOCK) + SAVE + fault(2, 0, 0) + SAVE + fault(2, 1, 1) + SAVE
    + write(60, 1 << 25) + COMMIT + steps(1) + fault(2, 2, 2) + SAVE + LOAD + fault(3) + LOAD + SAVE
    + fault(2, 3, 4) + SAVE + fault(3) + fault(2, 0, 7) + SAVE + fault(3) + LOAD + COMMIT + steps(1),
    "bus_full_inbox_overflow": rec(LEGIT_UNLOCK) + fault(1, 3) + b"".join(req(0x10, i, 60, 0) for i in range(20))
    + steps(3) + write(60, 1 << 25) + COMMIT + fault(1, 0) + req(0x01, 30) + steps(2) + fault(1, 1) + steps(2)
    + req(0x50, 31) + rec(IDLE, dt=3) + fault(1, 0) + rec(IDLE, dt=1),
    "nn_adapting": rec(LEGIT_UNLOCK) + write(1, 2) + COMMIT + steps(10, 2000) + steps(10, -3000) + steps(10, 32767)
    + req(0x20, 9, 1, 2) + steps(5, 100) + write(60, 1 << 25) + COMMIT + steps(5, -32768),
    "capture_and_stream": req(0x38, 1, 6, 0, 8, 0, 0, 0) + steps(10, 500) + req(0x3A, 2) + req(0x3C, 3, 0, 0, 8, 0)
    + rec(IDLE, dt=0) + steps(2) + req(0x30, 4, 2, 0, 30, 0) + steps(65, 100) + req(0x31, 5) + steps(2),
}

out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")
os.makedirs(out, exist_ok=True)
for name, data in seeds.items():
    with open(os.path.join(out, name), "wb") as f:
        f.write(data)
print(f"{len(seeds)} seeds in {out}")
