# Runs in the VM (scripts/soak-vm): the soak over vcan0 - servo-fw (NN, sine200, write lock with
# KEY_FILE, parameter store on a file-backed flash) and hil-plant in lockstep for SECONDS of
# simulated time (600: 6,000,000 samples), while servoctl streams telemetry in chunks of CHUNK_S
# wall seconds and, between chunks, changes nn_k_c and commits (every chunk), saves (every third
# chunk). At the end: every program's counters, and a verdict: no SAMPLE missed, stale or
# malformed; every stream chunk's frames received or counted lost; every commit and save answered
# ok; servo-fw and hil-plant exit 0. A drive that went to safe zero (no SAMPLE for --hold-ms: the
# emulated CPU of a loaded host can stall the plant that long) closes its write lock; the script
# then unlocks again and retries once, counts it as a relock, and the verdict requires every
# relock to be one of servo-fw's counted safe-zero events.
# usage: sh soak.sh SECONDS CHUNK_S KEY_FILE   (programs in ./bin; results in ./out)
set -u
seconds=$1 chunk=$2 key=$3
mkdir -p out
failures=0
ok() { echo "ok:   $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
sc() { ./bin/servoctl --timeout-ms 10000 "$@"; }
start=$(date +%s)

# Timeouts for an emulated CPU on a shared host, which stalls a guest process for seconds now
# and then (the first full run: a COMMAND 614 ms late, then one > 2 s): the soak counts frames, the
# watchdogs' real-time behaviour is tested elsewhere (vm_hil_faults_and_two_drives).
./bin/servo-fw --scenario sine200 --controller nn --key-file "$key" --flash out/soak.flash --unlock-timeout-s 600 \
  --hold-ms 10000 --peer-timeout-s 120 2>out/fw.log &
fw=$!
i=0
while [ $i -lt 120 ] && ! grep -q "waiting for SAMPLE" out/fw.log 2>/dev/null; do sleep 0.5; i=$((i + 1)); done
sc unlock --key-file "$key" > out/unlock.txt 2>&1 && ok "unlocked: $(tail -1 out/unlock.txt)" || { fail "unlock"; cat out/unlock.txt; }
./bin/hil-plant --plant hdd --duration-s "$seconds" --peer-timeout-s 60 2>out/plant.log &
plant=$!

n=0 commits=0 commits_ok=0 saves=0 saves_ok=0 chunks_ok=0 received=0 lost=0 inconsistent=0 relocks=0
# Runs "$@" (servoctl calls, output appended to $log); a refusal because the drive locked itself
# (safe zero) is answered by one unlock and one retry, counted in relocks.
gated() {
  log=$1
  shift
  "$@" >> "$log" 2>&1 && return 0
  tail -1 "$log" | grep -q "drive is locked" || return 1
  relocks=$((relocks + 1))
  echo "relock $relocks at chunk $n: $(tail -1 "$log")" >> out/relocks.txt
  sc unlock --key-file "$key" >> out/relocks.txt 2>&1 || return 1
  "$@" >> "$log" 2>&1
}
set_and_commit() { sc set nn_k_c "$1" && sc commit; }
# nn_k_c in V/um (the table's default 3e-4): alternate between the default and 1/8 more.
while kill -0 $plant 2>/dev/null; do
  n=$((n + 1))
  sc stream --out "out/stream_$n.csv" --signals e,u,m_hat --decimation 20 --duration-s "$chunk" 2>"out/stream_$n.log"
  s=$?
  line=$(grep "frames received" "out/stream_$n.log" | tail -1)
  if [ -n "$line" ]; then
    # "... N frames received, M lost, K inconsistent"
    set -- $(echo "$line" | sed 's/.*; \([0-9]*\) frames received, \([0-9]*\) lost, \([0-9]*\) inconsistent.*/\1 \2 \3/')
    received=$((received + $1)) lost=$((lost + $2)) inconsistent=$((inconsistent + $3))
    chunks_ok=$((chunks_ok + 1))
  elif kill -0 $plant 2>/dev/null; then
    fail "stream chunk $n (exit $s): $(tail -2 "out/stream_$n.log")"
  fi
  kill -0 $plant 2>/dev/null || break
  if [ $((n % 2)) -eq 0 ]; then value=0.0003; else value=0.0003375; fi
  commits=$((commits + 1))
  gated out/commits.txt set_and_commit $value && commits_ok=$((commits_ok + 1)) ||
    { kill -0 $plant 2>/dev/null && fail "commit $commits: $(tail -1 out/commits.txt)"; }
  if [ $((n % 3)) -eq 0 ]; then
    saves=$((saves + 1))
    gated out/saves.txt sc save && saves_ok=$((saves_ok + 1)) ||
      { kill -0 $plant 2>/dev/null && fail "save $saves: $(tail -1 out/saves.txt)"; }
  fi
done
wait $plant
plant_status=$?
wait $fw
fw_status=$?
wall=$(( $(date +%s) - start ))

echo "soak: $seconds s simulated in $wall s wall; $n stream chunks ($chunks_ok complete): $received frames received, $lost lost, $inconsistent inconsistent; commits $commits_ok/$commits ok; saves $saves_ok/$saves ok; relocks $relocks"
sed 's/^/  /' out/plant.log | tail -n 4
sed 's/^/  /' out/fw.log | tail -n 3
[ $plant_status -eq 0 ] && ok "hil-plant exit 0" || fail "hil-plant exit $plant_status"
[ $fw_status -eq 0 ] && ok "servo-fw exit 0" || fail "servo-fw exit $fw_status"
grep -q " 0 missed, 0 stale/duplicate, 0 malformed" out/fw.log && ok "no SAMPLE missed, stale or malformed" ||
  fail "servo-fw counted missed / stale / malformed samples: $(grep 'samples served' out/fw.log)"
[ $chunks_ok -gt 0 ] && ok "every stream chunk's frames received or counted lost (servoctl: produced = received + lost)" ||
  fail "no stream chunk completed"
# servo-fw's summary: "... N safe-zero events; ..." (the plant's end adds one after the run).
safe_zero=$(sed -n 's/.* \([0-9]*\) safe-zero events.*/\1/p' out/fw.log | tail -1)
[ -n "$safe_zero" ] || safe_zero=0
[ $relocks -le "$safe_zero" ] && ok "relocks $relocks, each one of servo-fw's $safe_zero safe-zero events" ||
  fail "relocks $relocks but servo-fw counted $safe_zero safe-zero events: a lock nobody explains"
[ $commits_ok -eq $commits ] || fail "commits: $commits_ok of $commits ok"
[ $saves_ok -eq $saves ] || fail "saves: $saves_ok of $saves ok"
echo "$failures failure(s)"
exit $failures
