#!/usr/bin/env bash
# VM test (issue 12, "must show"): servoctl frf over vcan0 in the VM against servo-fw + hil-plant
# (tests/hil/guest/frf.sh: the refusals, the stepped sine, progress), then on the host
# tests/hil/frf_check.cpp compares the tool's CSV and its printed crossover and margins with the
# analytic discrete loop for the same plant (the hdd preset with the friction off) and PID.
#   vm_frf.sh VCAN_VM SERVO_FW HIL_PLANT SERVOCTL PLANT_TOML FRF_CHECK [OUT_DIR [POINTS [REFINE]]]
# OUT_DIR (optional) keeps the CSV, the logs and the Bode plot (docs/frf.md).
set -euo pipefail
vm=$1 fw=$2 plant=$3 servoctl=$4 toml=$5 check=$6
keep=${7:-} points=${8:-10} refine=${9:-2}
root=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# A test key (not the development default); the drive gets it with --key-file, servoctl too.
echo "00112233445566778899aabbccddeeff" > "$tmp/drive.key"
chmod 600 "$tmp/drive.key"
# The plant with its friction off (the analytic loop is the friction-free one).
awk '/^\[/ { sec = $0 } sec == "[friction]" && /^enabled *=/ { $0 = "enabled = false" } { print }' "$toml" > "$tmp/plant.toml"
grep -A1 '^\[friction\]' "$tmp/plant.toml" | grep -q 'enabled = false' || { echo "vm_frf: cannot switch the friction off in $toml" >&2; exit 2; }
# The drive's set: PID on a constant reference (the table's default reference is the sine).
printf 'ref_type = 0\n' > "$tmp/frf.toml"
status=0
"$vm" run --timeout 900 --out "$tmp/vm" \
  --copy "$fw" "$plant" "$servoctl" "$tmp/plant.toml" "$tmp/frf.toml" "$tmp/drive.key" "$root/tests/hil/guest/frf.sh" \
  -- chmod 600 drive.key '&&' sh frf.sh "$points" "$refine" || status=$?
png=
if [ -n "$keep" ]; then
  mkdir -p "$keep"
  cp "$tmp"/vm/* "$keep"/ 2>/dev/null || true
  png=$keep/frf_vm_bode.png
fi
[ -s "$tmp/vm/frf.csv" ] || { echo "vm_frf: no CSV came back (guest status $status)" >&2; exit 1; }
echo "== stepped sine"
"$check" "$tmp/plant.toml" "$tmp/vm/frf.csv" "$tmp/vm/frf_stdout.txt" ${png:+--png "$png"} --min-points "$points" || status=1
# The chirp: 1220 bins of 2.44 Hz from 20 Hz to 3 kHz; nearly all of them coherent.
echo "== chirp"
"$check" "$tmp/plant.toml" "$tmp/vm/chirp.csv" "$tmp/vm/chirp_stdout.txt" ${keep:+--png "$keep/chirp_vm_bode.png"} \
  --min-points 1100 --quiet --title "servoctl frf --method chirp over vcan (VM): 4 periods of 4096 samples, 1 V, PID, friction off" \
  || status=1
exit $status
