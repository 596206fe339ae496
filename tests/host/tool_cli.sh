#!/usr/bin/env bash
# Every host tool speaks one language (docs/hil.md "Exit status", docs/csv.md): the exit codes
# (0 ok, 2 for every bad argument including CLI11's own parse errors, 4 no CAN), defaults and exit
# codes in every --help, readable range errors, refused inputs (transient outside the run, empty
# CSV, ADC counts beyond 16 bits, missing output directory), preset names for every --plant from
# a copied binary, and servo-report reading servo-replay's output.
# usage: tool_cli.sh WORK_DIR HDDSIM SERVOCTL SERVO_FW HIL_PLANT SERVO_REPORT SERVO_REPLAY CAN_BUS_LOAD SERVO_UNLOCK_RESPONSE
set -uo pipefail
work=$1 hddsim=$2 servoctl=$3 fw=$4 plant=$5 report=$6 replay=$7 busload=$8 unlock=$9
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0
ok() { echo "ok:   $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
tools=("$hddsim" "$servoctl" "$fw" "$plant" "$report" "$replay" "$busload" "$unlock")

# expect STATUS TEXT_IN_STDERR_OR_STDOUT NAME -- COMMAND...
expect() {
  local want=$1 text=$2 name=$3
  shift 4
  "$@" > out.txt 2>&1
  local s=$?
  if [ "$s" -ne "$want" ]; then fail "$name: exit $s, expected $want: $(head -c 400 out.txt)"; return; fi
  if [ -n "$text" ] && ! grep -qF -- "$text" out.txt; then fail "$name: no '$text' in: $(head -c 400 out.txt)"; return; fi
  if grep -qE '[0-9]{20}' out.txt; then fail "$name: a number with 20+ digits: $(head -c 400 out.txt)"; return; fi
  ok "$name: exit $s$( [ -n "$text" ] && echo ": $(grep -m1 -F -- "$text" out.txt | cut -c1-140)")"
}

# --- Every tool: --help (exit 0, the exit codes listed), unknown flag and bad value (exit 2) -----
for t in "${tools[@]}"; do
  n=$(basename "$t")
  expect 0 "4 no CAN" "$n --help lists the exit codes" -- "$t" --help
  expect 2 "" "$n: unknown flag" -- "$t" --no-such-flag
  expect 2 "" "$n: a stray argument" -- "$t" stray-argument
done
expect 2 "" "hddsim: no subcommand" -- "$hddsim"
expect 2 "" "servoctl: missing NAME" -- "$servoctl" get
expect 2 "--node" "servoctl: --node not a number" -- "$servoctl" --node one list
expect 2 "--node" "servoctl: --node out of range" -- "$servoctl" --node 16 list
expect 2 "--input" "servo-replay: missing required option" -- "$replay" --out x.csv
expect 2 "nofile.csv" "servo-replay: missing input file" -- "$replay" --input nofile.csv --out x.csv
expect 2 "--run" "servo-report: missing --run" -- "$report"
expect 2 "fast" "hddsim: bad choice" -- "$hddsim" closed-loop --controller fast
expect 2 "--flash" "servo-fw: --flash-cut-at needs --flash" -- "$fw" --flash-cut-at 3

# --- Defaults shown in --help ------------------------------------------------------------------
expect 0 "=vcan0" "servoctl --help: default bus" -- "$servoctl" --help
expect 0 "=500" "servoctl --help: default timeout" -- "$servoctl" --help
expect 0 "--node INT:[1, 15]=1" "servoctl --help: default node" -- "$servoctl" --help
expect 0 "=e,u" "servoctl stream --help: default signals" -- "$servoctl" stream --help
expect 0 "=1" "servoctl stream --help: default duration" -- "$servoctl" stream --help
expect 0 "=now" "servoctl capture --help: default trigger" -- "$servoctl" capture --help
expect 0 "=10" "servoctl capture --help: default wait" -- "$servoctl" capture --help
expect 0 "=hdd" "hil-plant --help: default plant" -- "$plant" --help
expect 0 "=1.5" "hil-plant --help: default duration" -- "$plant" --help
expect 0 "=lockstep" "hil-plant --help: default mode" -- "$plant" --help
expect 0 "=vcan0" "servo-fw --help: default bus" -- "$fw" --help
expect 0 "=500" "servo-fw --help: default hold" -- "$fw" --help
expect 0 "=30" "servo-fw --help: default unlock timeout" -- "$fw" --help
expect 0 "=nn" "hddsim closed-loop --help: default controller" -- "$hddsim" closed-loop --help
expect 0 "=sine200" "hddsim closed-loop --help: default scenario" -- "$hddsim" closed-loop --help
expect 0 "=hdd" "hddsim closed-loop --help: default plant" -- "$hddsim" closed-loop --help
expect 0 "=0.5" "hddsim closed-loop --help: default transient" -- "$hddsim" closed-loop --help
expect 0 "=classic" "hddsim hysteresis --help: default plant" -- "$hddsim" hysteresis --help
expect 0 "=report" "servo-report --help: default out dir" -- "$report" --help

# --- Range errors are readable (no 300-digit limits), with the unit -------------------------------
expect 2 "--amplitude-v: -1 is outside [1e-09, 10] V" "hddsim frf: negative amplitude" -- "$hddsim" frf --amplitude-v -1 --out f.csv
expect 2 "-1 is outside [0.0001, 3600] s" "hddsim closed-loop: --duration-s -1" -- "$hddsim" closed-loop --duration-s -1
expect 2 "-0.1 is outside [0.001, 3600] s" "hil-plant: --peer-timeout-s" -- "$plant" --peer-timeout-s -0.1
expect 2 "0 is outside [0.001, 86400] s" "servoctl stream: --duration-s 0" -- "$servoctl" stream --out s.csv --duration-s 0
expect 2 "'abc' is not a finite number" "servo-fw: --hold-ms abc" -- "$fw" --hold-ms abc

# --- The transient must lie inside the run ----------------------------------------------------------
expect 2 "-1 is outside [0, 3600] s" "hddsim closed-loop: --transient-s -1" -- "$hddsim" closed-loop --duration-s 0.05 --transient-s -1
expect 2 "--transient-s 0.2 is not inside the run" "hddsim closed-loop: transient past the end" -- \
  "$hddsim" closed-loop --duration-s 0.1 --transient-s 0.2
expect 0 "closed-loop nn sine200 on" "hddsim closed-loop: a short run" -- \
  "$hddsim" closed-loop --duration-s 0.05 --transient-s 0.01 --out fw.csv
expect 2 "not inside the run" "servo-report: transient past the end of a run" -- \
  "$report" --run "NN=fw.csv" --out-dir r --transient-s 0.2 --no-plots
# Not given, the default 0.5 s stands on a longer run and shrinks to a third of a run not longer
# than that (t >= 0.02 s for 0.06 s).
expect 0 "(t >= 0.50 s)" "hddsim closed-loop: default transient on a 1 s run" -- "$hddsim" closed-loop --duration-s 1
expect 0 "(t >= 0.02 s)" "hddsim closed-loop: default transient on a short run" -- "$hddsim" closed-loop --duration-s 0.06
# The loop measurement (docs/frf.md): a few points around the PID's crossover, and its refusals.
expect 0 "measured: crossover 30" "hddsim closed-loop --inject: PID crossover" -- \
  "$hddsim" closed-loop --controller pid --inject sine --no-friction --fmin-hz 250 --fmax-hz 400 --points 3 --refine 2
expect 2 "--fmax-hz 100 is below --fmin-hz 200" "hddsim closed-loop --inject: reversed range" -- \
  "$hddsim" closed-loop --controller pid --inject sine --fmin-hz 200 --fmax-hz 100
expect 2 "parameter inject_kind: parameter set is inconsistent" "hddsim closed-loop --inject: the controller off is refused" -- \
  "$hddsim" closed-loop --controller off --inject sine --fmin-hz 200 --fmax-hz 300 --points 2
expect 0 "=670" "servoctl frf --help: default knee" -- "$servoctl" frf --help
expect 0 "| NN | " "servo-report: default transient on a short run" -- "$report" --run "NN=fw.csv" --out-dir r --no-plots
expect 2 "-1 is outside" "servo-report: --transient-s -1" -- "$report" --run "NN=fw.csv" --out-dir r --transient-s -1 --no-plots

# --- Empty and out-of-range input ----------------------------------------------------------------
echo "adc_counts" > empty.csv
expect 2 "empty.csv: no data rows after the header" "servo-replay: header-only CSV" -- "$replay" --input empty.csv --out e.csv
printf 'u_V\n' > empty_u.csv
expect 2 "empty_u.csv: no data rows" "hddsim replay: header-only CSV" -- "$hddsim" replay --input empty_u.csv --out y.csv
head -1 fw.csv > empty_fw.csv
expect 2 "empty_fw.csv: no data rows" "servo-report: header-only record" -- "$report" --run "NN=empty_fw.csv" --out-dir r --no-plots
printf 'adc_counts\n0\n70000\n' > big.csv
expect 2 "big.csv:3: adc_counts: 70000 is outside the 16-bit ADC's range [-32768, 32767]" "servo-replay: adc_counts 70000" -- \
  "$replay" --input big.csv --out b.csv
[ ! -e b.csv ] && [ ! -e e.csv ] && ok "nothing written for refused inputs" || fail "an output was written for a refused input"

# --- A missing output directory is named, with its reason, before any work -----------------------
expect 2 "directory 'no_dir' does not exist" "hddsim closed-loop --out no_dir/fw.csv" -- "$hddsim" closed-loop --out no_dir/fw.csv
expect 2 "directory 'no_dir' does not exist" "servo-replay --out no_dir/x.csv" -- "$replay" --input big.csv --out no_dir/x.csv
expect 2 "directory 'no_dir' does not exist" "servoctl capture --out no_dir/c.csv" -- "$servoctl" capture --out no_dir/c.csv
expect 2 "directory 'no_dir' does not exist" "servo-fw --out no_dir/fw.csv" -- "$fw" --out no_dir/fw.csv
if grep -q "tmp" out.txt; then fail "the message names a temporary file: $(cat out.txt)"; else ok "no temporary file named"; fi

# --- Presets by name everywhere, from a binary copied out of the build tree ---------------------------
mkdir -p copied && cp "$hddsim" "$plant" copied/
(cd copied && ./hddsim closed-loop --plant hdd --duration-s 0.02 --transient-s 0 > ../copied.txt 2>&1) &&
  grep -q "on hdd" copied.txt && ok "copied hddsim finds the hdd preset" || fail "copied hddsim: $(cat copied.txt)"
{ echo u_V; for k in $(seq 1 50); do echo 0.01; done; } > u.csv
expect 0 "replay: 50 samples" "hddsim replay --plant hdd" -- copied/hddsim replay --plant hdd --input u.csv --out y.csv
expect 0 "frf: 2 frequencies" "hddsim frf --plant hdd" -- copied/hddsim frf --plant hdd --no-friction --amplitude-v 0.01 \
  --fmin-hz 100 --fmax-hz 1000 --points 2 --out frf.csv
expect 2 "neither a preset (classic, hdd) nor a plant file" "hddsim: unknown preset" -- copied/hddsim closed-loop --plant hddd
# hil-plant loads its plant before it opens CAN: with the preset found, the copied binary gets as
# far as the missing interface (4), not a plant error (2).
expect 4 "" "copied hil-plant --plant hdd: preset found, then no CAN" -- copied/hil-plant --plant hdd --bus hddservo_none0

# --- can-bus-load: flags with units, --frame fields checked -----------------------------------------
expect 0 "CAN FD" "can-bus-load with unit-named flags" -- "$busload" --sample-rate-hz 5000 --heartbeat-rate-hz 10 --data-bit-rate 8M --target-load-percent 80
expect 2 "" "can-bus-load: the unitless --sample-rate is gone" -- "$busload" --sample-rate 5000
expect 2 "BYTES 'x8'" "can-bus-load: --frame BYTES not a number" -- "$busload" --frame PARAM:x8:100
expect 2 "payload length 0..64" "can-bus-load: --frame BYTES over 64" -- "$busload" --frame PARAM:65:100
expect 2 "RATE_HZ '-5'" "can-bus-load: --frame rate not above 0" -- "$busload" --frame PARAM:8:-5
expect 2 "bad bit rate unit" "can-bus-load: bit rate with a bad unit" -- "$busload" --data-bit-rate 5G

# --- No CAN: 4 -------------------------------------------------------------------------------------
expect 4 "hddservo_none0" "servoctl: no such interface" -- "$servoctl" --bus hddservo_none0 list
expect 4 "hddservo_none0" "servoctl stream: no such interface" -- "$servoctl" --bus hddservo_none0 stream --out s.csv
expect 4 "hddservo_none0" "servo-fw: no such interface" -- "$fw" --bus hddservo_none0 --no-write-lock
# The published development key only on a bench (--dev-key), whether built in or in a key file.
expect 2 "the build-time key is the published development key" "servo-fw: development key refused" -- "$fw" --bus hddservo_none0
echo 686464736572766f2d6465762d6b6579 > dev.key
expect 2 "dev.key is the published development key" "servo-fw: development key file refused" -- "$fw" --bus hddservo_none0 --key-file dev.key
expect 4 "hddservo_none0" "servo-fw --dev-key: accepted, then no CAN" -- "$fw" --bus hddservo_none0 --dev-key
expect 2 "excludes" "servo-fw: --dev-key with --no-write-lock" -- "$fw" --dev-key --no-write-lock

# --- servo-report reads servo-replay's output ---------------------------------------------------------
{ echo adc_counts; for k in $(seq 0 1999); do echo $(( (k / 250 % 2) * 400 - 200 )); done; } > rec.csv
expect 0 "servo-replay: 2000 samples" "servo-replay on a recording" -- "$replay" --input rec.csv --out signals.csv --twin --scenario step5
expect 0 "| replay | " "servo-report on servo-replay's output" -- "$report" --run "replay=signals.csv" --out-dir r --transient-s 0.05 --no-plots
expect 0 "off | pid | nn" "servo-replay --list-params" -- "$replay" --list-params
grep -q "^nn_k .*V\*s/um" out.txt && ok "--list-params: nn_k with its unit" || fail "--list-params: $(head -5 out.txt)"

[ $failures -eq 0 ] && echo "tool CLI: all checks passed" || echo "tool CLI: $failures failure(s)"
exit $((failures > 0))
