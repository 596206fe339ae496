# Runs in the VM: servoctl against servo-fw over vcan0 while hil-plant drives it (lockstep).
set -u
failures=0
ok() { echo "ok:   $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
mkdir -p out
# Answers can take a while in a VM on a loaded host (TCG): a generous timeout per answer.
sc() { ./servoctl --timeout-ms 3000 "$@"; }
# candump that gives up after 20 s instead of hanging the test when a frame never comes.
dump_bg() { candump "$@" & dump=$!; (sleep 20; kill $dump 2>/dev/null) & }
# The drive's key (a test key, not the development default) and a wrong one.
echo "00112233445566778899aabbccddeeff" > drive.key
echo "ffeeddccbbaa99887766554433221100" > wrong.key
chmod 600 drive.key wrong.key
./servo-fw --scenario step5 --controller pid --out out/fw.csv --key-file drive.key --unlock-timeout-s 15 2>out/fw.log &
fw=$!
# A long run, stopped at the end (kill): the test's pace is the VM's, not the plant's.
./hil-plant --plant hdd --duration-s 120 2>out/plant.log &  # the preset compiled in: no file needed in the VM
plant=$!
# Until servo-fw has said it is up (a fixed sleep is not enough on a loaded host).
i=0
while [ $i -lt 120 ] && ! grep -q "waiting for SAMPLE" out/fw.log; do sleep 0.5; i=$((i + 1)); done
# The table cache (issue 13): a call without it reads the drive's whole table (DESCRIBE); the first
# call with it reads and caches the table under the drive's hash (STATE which = 2); the next asks
# for the hash and reads the cache. Request frames (0x601) and wall time of one `get` each; a cache
# file edited by hand is refused (its entries no longer hash to the drive's) and read afresh.
export HDDSERVO_CACHE_DIR=$PWD/out/cache
calls() {  # calls NAME servoctl-args...: prints "frames seconds" of one servoctl call
  name=$1
  shift
  candump -L vcan0,601:7FF > "out/$name.candump" &
  d=$!
  sleep 0.3
  t_start=$(cut -d' ' -f1 /proc/uptime)  # seconds, 10 ms resolution (busybox date has no %N)
  ./servoctl --timeout-ms 3000 "$@" > "out/$name.txt" 2>&1
  t_end=$(cut -d' ' -f1 /proc/uptime)
  sleep 0.3
  kill $d 2> /dev/null
  wait $d 2> /dev/null
  echo "$(wc -l < "out/$name.candump") $(awk -v a="$t_start" -v b="$t_end" 'BEGIN { printf "%.2f", b - a }')"
}
set -- $(calls nocache --no-table-cache get pid_kp); n0=$1 t0=$2
set -- $(calls fill get pid_kp); n1=$1 t1=$2
set -- $(calls cached get pid_kp); n2=$1 t2=$2
echo "table cache: get pid_kp without the cache $n0 request frames in $t0 s; first call with it (reads and caches) $n1 in $t1 s; cached $n2 in $t2 s"
cache_file=$(ls out/cache/servoctl/table-*.json 2> /dev/null | head -1)
[ -n "$cache_file" ] && ok "table cached in $cache_file" || fail "no table cache file"
[ "$n0" -gt 100 ] && [ "$n1" -gt 100 ] && [ "$n2" -le 3 ] && grep -q "pid_kp = 0.02618 V/um" out/cached.txt &&
  ok "a cached call sends $n2 request frames (uncached $n0) and reads the same value" ||
  { fail "table cache frames: $n0 / $n1 / $n2"; cat out/cached.txt; }
[ -n "$cache_file" ] && sed -i 's/"max": /"max": 1/' "$cache_file"
set -- $(calls edited get pid_kp); n3=$1
[ "$n3" -gt 100 ] && grep -q "table cache not used" out/edited.txt && grep -q "pid_kp = 0.02618 V/um" out/edited.txt &&
  ok "an edited cache file is read afresh: $(grep 'table cache not used' out/edited.txt | cut -c1-120)" ||
  { fail "edited cache file: $n3 frames"; cat out/edited.txt; }
set -- $(calls again get pid_kp); n4=$1
[ "$n4" -le 3 ] && ok "rewritten: the next call is cached again ($n4 frames)" || fail "cache not rewritten: $n4 frames"
# Write protection: locked from the start; a wrong key is refused; the right one unlocks.
sc set pid_kp 0.05 > out/locked.txt 2>&1; s=$?
[ $s -eq 1 ] && grep -q "drive is locked" out/locked.txt && ok "set while locked refused: $(cat out/locked.txt)" || { fail "set while locked exit $s"; cat out/locked.txt; }
sc status > out/status0.txt 2>&1 && grep -q "write lock: locked" out/status0.txt && ok "status: $(cat out/status0.txt)" || { fail "status"; cat out/status0.txt; }
sc unlock --key-file wrong.key > out/wrong.txt 2>&1; s=$?
[ $s -eq 1 ] && grep -q "wrong response" out/wrong.txt && ok "wrong key refused: $(cat out/wrong.txt)" || { fail "wrong key exit $s"; cat out/wrong.txt; }
sc list > out/list.txt 2>&1 && grep -q "^pid_kp " out/list.txt && ok "list shows the table" || { fail "list"; cat out/list.txt; }
sc get pid_kp > out/get1.txt 2>&1 && grep -q "pid_kp = 0.02618 V/um" out/get1.txt && ok "get in user units" || { fail "get"; cat out/get1.txt; }
sc unlock --key-file drive.key > out/unlock.txt 2>&1 && grep -q "^unlocked" out/unlock.txt && ok "$(cat out/unlock.txt)" || { fail "unlock"; cat out/unlock.txt; }
sc set pid_kp 0.05 > out/set.txt 2>&1 && ok "set pid_kp 0.05 staged" || { fail "set"; cat out/set.txt; }
sc get pid_kp --staged | grep -q "pid_kp = 0.05 V/um" && ok "staged value reads back" || fail "staged read"
sc get pid_kp | grep -q "pid_kp = 0.02618 V/um" && ok "active value unchanged before commit" || fail "active changed before commit"
sc commit > out/commit.txt 2>&1 && ok "commit: $(cat out/commit.txt)" || { fail "commit"; cat out/commit.txt; }
sleep 0.2
sc get pid_kp | grep -q "pid_kp = 0.05 V/um" && ok "active value after commit" || fail "active after commit"
sc set pid_kp 99 > out/bad1.txt 2>&1; s=$?
[ $s -eq 2 ] && grep -q "outside" out/bad1.txt && ok "out-of-range refused: $(cat out/bad1.txt)" || { fail "out of range exit $s"; cat out/bad1.txt; }
sc set no_such 1 > out/bad2.txt 2>&1; s=$?
[ $s -eq 2 ] && grep -q "unknown parameter" out/bad2.txt && ok "unknown name refused" || { fail "unknown name exit $s"; cat out/bad2.txt; }
# A choice by its name (the number works too); a wrong name lists the choices. Discarded again.
sc set controller nn > out/name.txt 2>&1 && grep -q "controller staged = nn" out/name.txt && ok "set by name: $(cat out/name.txt)" || { fail "set controller nn"; cat out/name.txt; }
sc set controller fast > out/bad4.txt 2>&1; s=$?
[ $s -eq 2 ] && grep -q "'fast' is not one of its choices (off | pid | nn" out/bad4.txt && ok "wrong choice refused: $(cat out/bad4.txt)" || { fail "wrong choice exit $s"; cat out/bad4.txt; }
sc discard > /dev/null 2>&1 || fail "discard the named choice"
# Reads do not extend an unlock, and the calls above took seconds in a loaded VM: unlock again
# for the next group.
sc unlock --key-file drive.key > /dev/null 2>&1 || fail "unlock for the refusals"
sc set dac_full_scale 2 > out/bad3.txt 2>&1; s=$?
[ $s -eq 1 ] && grep -q "not allowed in the current state" out/bad3.txt && ok "board scaling while running refused: $(cat out/bad3.txt)" || { fail "wrong_state exit $s"; cat out/bad3.txt; }
# The drive's own range check (servoctl checks before sending): a raw write of pid_kp = 0x7FFFFFFF
# (7.99 V/um, above its 7.9 max) with cansend gets status 02 out_of_range, echoing seq 0x40 and id 0x3C.
dump_bg -L -n 1 vcan0,581:7FF > out/range.candump
sleep 0.2
cansend vcan0 601#11403CFFFFFF7F00
wait $dump
grep -q "581#9140023C" out/range.candump && ok "drive refuses out-of-range with code 02: $(cat out/range.candump)" || { fail "drive range check"; cat out/range.candump; }
sc rollback > out/rb.txt 2>&1 && ok "rollback: $(cat out/rb.txt)" || { fail "rollback"; cat out/rb.txt; }
# Modes: controller / reference are staged and committed as one set; adaptation is a MODE command.
sc unlock --key-file drive.key > /dev/null 2>&1 || fail "unlock for the modes"
sc mode reference sine --amplitude-um 99 > out/m1.txt 2>&1; s=$?
[ $s -eq 2 ] && grep -q "ref_amplitude: 99 is outside" out/m1.txt && ok "mode reference out of range: $(cat out/m1.txt)" || { fail "mode range exit $s"; cat out/m1.txt; }
sc set pid_ki 3 > /dev/null 2>&1
sc mode stop > out/m2.txt 2>&1; s=$?
[ $s -eq 1 ] && grep -q "staged changes" out/m2.txt && ok "mode refused over staged changes: $(cat out/m2.txt)" || { fail "mode over staged exit $s"; cat out/m2.txt; }
sc discard > /dev/null 2>&1
sc mode stop > out/m3.txt 2>&1 && grep -q "controller off, committed as generation 4" out/m3.txt && ok "$(cat out/m3.txt)" || { fail "mode stop"; cat out/m3.txt; }
sleep 0.2
sc get controller | grep -q "controller = off" && ok "stopped: controller off" || fail "controller after stop"
sc mode start pid > out/m4.txt 2>&1 && grep -q "generation 5" out/m4.txt && ok "$(cat out/m4.txt)" || { fail "mode start"; cat out/m4.txt; }
sc mode adaptation freeze > out/m5.txt 2>&1 && ok "$(cat out/m5.txt)" || { fail "mode adaptation"; cat out/m5.txt; }
sc mode adaptation resume > out/m5b.txt 2>&1 && ok "$(cat out/m5b.txt)" || { fail "mode adaptation resume"; cat out/m5b.txt; }
sc adapt run > out/m5c.txt 2>&1; s=$?
[ $s -eq 2 ] && ok "the old 'adapt run' is gone (one verb: mode adaptation resume), exit 2" || { fail "adapt run exit $s"; cat out/m5c.txt; }
sc lock > /dev/null 2>&1
sc mode controller nn > out/m6.txt 2>&1; s=$?
[ $s -eq 1 ] && grep -q "drive is locked" out/m6.txt && ok "mode while locked refused: $(cat out/m6.txt)" || { fail "mode while locked exit $s"; cat out/m6.txt; }
# A replayed response: after LOCK, the recorded UNLOCK_RESPONSE finds no challenge; sent again
# after a fresh challenge it is the wrong answer. Either way the drive stays locked.
response=$(sed -n 's/.*response \([0-9a-f]*\),.*/\1/p' out/unlock.txt)
sc lock > out/lock.txt 2>&1 && grep -q "lock: locked" out/lock.txt && ok "$(cat out/lock.txt)" || { fail "lock"; cat out/lock.txt; }
dump_bg -L -n 2 vcan0,581:7FF > out/replay.candump
sleep 0.2
cansend vcan0 "681#$response"
cansend vcan0 601#5001
cansend vcan0 "681#$response"
wait $dump
# ACK [53 status detail ...]: 05 04 = locked, no_challenge; 05 06 = locked, wrong_response
grep -q "581#530504" out/replay.candump && grep -q "581#530506" out/replay.candump && ok "replayed response refused twice: $(tr '\n' ' ' < out/replay.candump)" || { fail "replay"; cat out/replay.candump; }
sc set pid_kp 0.07 > out/replayed.txt 2>&1; s=$?
[ $s -eq 1 ] && grep -q "drive is locked" out/replayed.txt && ok "set after the replays refused" || { fail "set after replay exit $s"; cat out/replayed.txt; }
# An expired unlock: unlocked, then idle past --unlock-timeout-s 15 (reads do not count as activity;
# 15 s because each servoctl call reads the whole table first, seconds in a loaded VM).
sc unlock --key-file drive.key > /dev/null 2>&1 || fail "unlock again"
sleep 15.5
sc set pid_kp 0.07 > out/expired.txt 2>&1; s=$?
[ $s -eq 1 ] && grep -q "drive is locked" out/expired.txt && ok "set after the unlock expired refused" || { fail "set after expiry exit $s"; cat out/expired.txt; }
sc get pid_kp | grep -q "pid_kp = 0.02618 V/um" && sc get controller | grep -q "controller = pid" && ok "active set unchanged by the refused writes" || fail "active set changed"
kill $plant
wait $plant
wait $fw  # exits 3 (the plant went silent) after writing its record
./servoctl --timeout-ms 200 get pid_kp > out/gone.txt 2>&1; s=$?
[ $s -eq 3 ] && grep -q "no answer" out/gone.txt && ok "no drive: exit 3 with a message" || { fail "no drive exit $s"; cat out/gone.txt; }
# Every commit landed on a sample boundary: the generation column steps 1 -> 2 -> 3 (rollback)
# -> 4 (mode stop) -> 5 (mode start pid).
gens=$(cut -d, -f14 out/fw.csv | tail -n +2 | uniq | tr '\n' ' ')
[ "$gens" = "1 2 3 4 5 " ] && ok "generations in the firmware record: $gens" || fail "generations: '$gens'"
echo "$failures failure(s)"
exit $failures
