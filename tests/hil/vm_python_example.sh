#!/usr/bin/env bash
# VM test: examples/python/set_gain.py (python-can) reads and sets pid_kp on servo-fw over the
# VM's vcan0 while hil-plant drives it. The VM has no Python: stage_python.py copies the
# interpreter and exactly the modules the example needs.
#   vm_python_example.sh VCAN_VM SERVO_FW HIL_PLANT SERVOCTL PLANT_TOML EXAMPLE GUEST_SCRIPT
set -euo pipefail
vm=$1 fw=$2 plant=$3 servoctl=$4 toml=$5 example=$6 guest=$7
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
/usr/bin/python3 "$here/stage_python.py" "$tmp/py" "$example"
exec "$vm" run --timeout 480 --copy "$fw" "$plant" "$servoctl" "$toml" "$tmp/py" "$example" "$guest" -- sh "$(basename "$guest")"
