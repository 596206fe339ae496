#!/usr/bin/python3
"""A common CAN tool (canmatrix, Debian python3-canmatrix) loads hddservo.dbc and loses nothing:
every BO_ of the file with its id, name, length and number of signals, the multiplexed ones with
their multiplexor and every multiplexor value; and it encodes and decodes a multiplexed frame
(the documented cansend write of nn_lambda). Field layouts against the codecs: test_protocol.cpp."""
import re
import sys

import canmatrix
import canmatrix.formats

dbc = sys.argv[1]
text = open(dbc).read()
in_file = {}
for m in re.finditer(r"^BO_ (\d+) (\w+): (\d+) \w+\n((?: SG_ .*\n)*)", text, re.M):
    sigs = re.findall(r"^ SG_ \w+(?: (M|m\d+))? :", m.group(4), re.M)
    in_file[int(m.group(1))] = (m.group(2), int(m.group(3)), len(sigs), {int(s[1:]) for s in sigs if s.startswith("m")}, "M" in sigs)

db = canmatrix.formats.loadp(dbc)[""]
frames = {f.arbitration_id.id: f for f in db.frames}
bad = []
for can_id, (name, size, nsig, muxes, multiplexed) in in_file.items():
    f = frames.get(can_id)
    got = f and (f.name, f.size, len(f.signals), {s.mux_val for s in f.signals if s.mux_val is not None}, f.is_multiplexed)
    if got != (name, size, nsig, muxes, multiplexed):
        bad.append(f"0x{can_id:03x}: the file says {(name, size, nsig, sorted(muxes), multiplexed)}, canmatrix loaded {got}")
if set(frames) != set(in_file):
    bad.append(f"canmatrix frames {sorted(frames)} != the file's {sorted(in_file)}")
if not bad:
    request = db.frame_by_id(canmatrix.ArbitrationId(0x601))
    payload = bytes.fromhex("1101140000580200")  # docs/hil.md: stage nn_lambda (id 20) = 600.0 (Q16)
    decoded = {k: v.raw_value for k, v in request.decode(payload).items()}
    if decoded != {"command": 0x11, "write_seq": 1, "write_id": 20, "write_value": 600 << 16}:
        bad.append(f"601#1101140000580200 decodes to {decoded}")
    if bytes(request.encode({"command": 0x11, "write_seq": 1, "write_id": 20, "write_value": 600 << 16})) != payload:
        bad.append("encoding the nn_lambda write does not give 1101140000580200")
if bad:
    print("\n".join(bad))
    sys.exit(1)
print(f"canmatrix loaded {len(frames)} frames ({sum(f.is_multiplexed for f in frames.values())} multiplexed) from {dbc}")
