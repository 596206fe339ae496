#!/usr/bin/python3
"""Stages a minimal Python for the vcan VM (whose initramfs has only busybox): the interpreter and
exactly the modules a script needs, found by importing it here and exercising python-can the way
it will run (a virtual bus, the socketcan interface module), then copying every module file in
sys.modules (.py with its .pyc, extension .so made executable so vcan-vm copies their libraries).

    stage_python.py OUT_DIR SCRIPT.py      ->  OUT_DIR/bin/python3, OUT_DIR/lib/python3.11/...
In the guest: PYTHONHOME=/work/OUT_DIR_NAME ./OUT_DIR_NAME/bin/python3 SCRIPT.py ...
"""
import importlib.util
import os
import shutil
import stat
import sys

out, script = sys.argv[1], sys.argv[2]
spec = importlib.util.spec_from_file_location("staged_script", script)
spec.loader.exec_module(importlib.util.module_from_spec(spec))  # its imports (main() is not run)
import can  # noqa: E402
import can.interfaces.socketcan  # noqa: E402,F401
with can.Bus(interface="virtual", channel="stage", can_filters=[{"can_id": 0x581, "can_mask": 0x7FF}]) as bus:
    bus.send(can.Message(arbitration_id=0x601, data=bytes(8), is_extended_id=False))
    bus.recv(0.01)

ver = f"python{sys.version_info.major}.{sys.version_info.minor}"
lib = os.path.join(out, "lib", ver)
stdlib = os.path.dirname(os.__file__)
roots = sorted({p for p in sys.path if p and os.path.isdir(p)}, key=len, reverse=True)


def place(path):
    """Where a module file goes: stdlib files keep their place, everything else joins the stdlib dir."""
    for r in roots:
        if path.startswith(r + os.sep):
            rel = os.path.relpath(path, r)
            return os.path.join(lib, rel) if r != os.path.join(stdlib, "lib-dynload") else os.path.join(lib, "lib-dynload", rel)
    return None


files = set()
for m in list(sys.modules.values()):
    f = getattr(m, "__file__", None)
    if f and os.path.isfile(f):
        files.add(os.path.realpath(f) if not f.startswith(stdlib) else f)
        files.add(f)
for dirpath, _, names in os.walk(os.path.join(stdlib, "encodings")):  # codecs load lazily
    files.update(os.path.join(dirpath, n) for n in names if n.endswith(".py"))
copied = 0
for f in sorted(files):
    dest = place(f)
    if dest is None:
        continue
    os.makedirs(os.path.dirname(dest), exist_ok=True)
    shutil.copy2(f, dest)
    copied += 1
    if f.endswith(".so"):
        os.chmod(dest, os.stat(dest).st_mode | stat.S_IXUSR)
    elif f.endswith(".py"):
        pyc = importlib.util.cache_from_source(f)
        if os.path.isfile(pyc):
            os.makedirs(os.path.dirname(importlib.util.cache_from_source(dest)), exist_ok=True)
            shutil.copy2(pyc, importlib.util.cache_from_source(dest))
os.makedirs(os.path.join(out, "bin"), exist_ok=True)
shutil.copy2(os.path.realpath(sys.executable), os.path.join(out, "bin", "python3"))
print(f"stage_python: {copied} module files into {out}")
