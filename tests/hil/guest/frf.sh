# Runs in the VM (busybox sh, cwd /work): servoctl frf against servo-fw (PID, constant reference,
# write lock with a test key) and hil-plant (friction off, lockstep) over vcan0: refused on a
# locked drive, a stepped sine of 10 points from 20 Hz to 3 kHz (+ refinement) with progress on
# stderr, then the chirp (--method chirp), their CSVs and printed margins left in out/ (the host compares them with the analytic loop:
# tests/hil/frf_check.cpp), then refused on a moving reference and on a latched fault.
#   sh frf.sh POINTS REFINE
set -u
points=${1:-10}
refine=${2:-2}
failures=0
ok() { echo "ok:   $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
# Generous timeouts: on a loaded host the VM's drive answered a request in more than servoctl's
# default 500 ms, and the lockstep plant paused for more than servo-fw's default 500 ms hold
# (the safe state then stops the injection, by design). Nothing here depends on wall time.
sc() { ./servoctl --timeout-ms 10000 "$@"; }
now() { cut -d' ' -f1 /proc/uptime; }
mkdir -p out
./servo-fw --key-file drive.key --controller pid --params frf.toml --unlock-timeout-s 300 --hold-ms 20000 \
  --peer-timeout-s 60 2>out/fw.log &
fw=$!
# A long run, stopped at the end (kill): the test's pace is the VM's, not the plant's.
./hil-plant --plant plant.toml --duration-s 3600 --peer-timeout-s 60 2>out/plant.log &
plant=$!
i=0
while [ $i -lt 120 ] && ! grep -q "waiting for SAMPLE" out/fw.log 2>/dev/null; do sleep 0.5; i=$((i + 1)); done

# Locked (no unlock yet): refused before anything is changed, no CSV.
sc frf --out out/locked.csv > out/locked.txt 2>&1; s=$?
[ $s -eq 1 ] && grep -q "drive is locked" out/locked.txt && [ ! -e out/locked.csv ] \
  && ok "locked drive refused: $(cat out/locked.txt)" || { fail "locked drive: exit $s"; cat out/locked.txt; }

# The measurement.
sc unlock --key-file drive.key > out/unlock.txt 2>&1 || { fail "unlock"; cat out/unlock.txt; }
t0=$(now)
sc frf --out out/frf.csv --points "$points" --refine "$refine" --wait-s 120 > out/frf_stdout.txt 2>out/frf_progress.txt; s=$?
t1=$(now)
echo "servoctl frf: $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }') s in the VM" > out/frf_wall.txt
[ $s -eq 0 ] && ok "frf: $(cat out/frf_wall.txt); $(head -1 out/frf_stdout.txt)" || { fail "frf exit $s"; cat out/frf_progress.txt out/frf_stdout.txt; }
n=$(grep -c "^servoctl frf: [0-9]*/$points .* Hz  |L| .* coherence" out/frf_progress.txt)
[ "$n" -ge "$points" ] && ok "progress: $n lines on stderr, e.g. '$(sed -n 3p out/frf_progress.txt)'" \
  || { fail "progress: $n point lines, expected >= $points"; cat out/frf_progress.txt; }
[ "$(grep -c '^[0-9]' out/frf.csv)" -eq "$n" ] && ok "CSV: one row per measured point ($n)" || { fail "CSV rows"; cat out/frf.csv; }

# The chirp: the drive's periodic sweep 20 Hz -> 3 kHz, 4 periods of 4096 samples (a capture each,
# the first with the settling), H1 per DFT bin.
t0=$(now)
sc frf --method chirp --out out/chirp.csv --wait-s 120 > out/chirp_stdout.txt 2>out/chirp_progress.txt; s=$?
t1=$(now)
echo "servoctl frf --method chirp: $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }') s in the VM" > out/chirp_wall.txt
[ $s -eq 0 ] && ok "chirp: $(cat out/chirp_wall.txt); $(head -1 out/chirp_stdout.txt)" || { fail "chirp exit $s"; cat out/chirp_progress.txt out/chirp_stdout.txt; }
grep -q "^servoctl frf: chirp capture 4: 4/4 periods" out/chirp_progress.txt && ok "chirp progress: $(tail -1 out/chirp_progress.txt)" \
  || { fail "chirp progress"; cat out/chirp_progress.txt; }

# A moving reference: refused naming it, nothing applied. Then a latched fault: a square reference
# to offset + amplitude = 100 um, beyond the LDV's ADC range (+-80 um), latches the ADC over-range
# fault; with the reference constant again the injection is refused (the drive's wrong_state).
sc unlock --key-file drive.key > /dev/null 2>&1 || fail "unlock for the refusals"
sc mode reference step --amplitude-um 50 --offset-um 50 --freq-hz 20 > out/square.txt 2>&1 || { fail "mode reference step"; cat out/square.txt; }
sc frf --out out/moving.csv > out/moving.txt 2>&1; s=$?
[ $s -eq 1 ] && grep -q "reference is not constant" out/moving.txt && [ ! -e out/moving.csv ] \
  && ok "moving reference refused: $(cat out/moving.txt)" || { fail "moving reference: exit $s"; cat out/moving.txt; }
sc unlock --key-file drive.key > /dev/null 2>&1 || fail "unlock for the fault"
sc mode reference constant --offset-um 0 > out/constant.txt 2>&1 || { fail "mode reference constant"; cat out/constant.txt; }
sc frf --out out/faulted.csv > out/faulted.txt 2>&1; s=$?
[ $s -eq 1 ] && grep -q "latched fault" out/faulted.txt && [ ! -e out/faulted.csv ] \
  && ok "latched fault refused: $(cat out/faulted.txt)" || { fail "latched fault: exit $s"; cat out/faulted.txt; }

kill $plant 2>/dev/null
wait $plant 2>/dev/null
wait $fw 2>/dev/null
echo "$failures failure(s)"
exit $failures
