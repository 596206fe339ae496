# Runs in the VM: servoctl stream and capture against servo-fw over vcan0 while hil-plant drives
# it (lockstep); the CSV values must be the firmware's own record (servo-fw --out) for the
# same sample index: e, x, x_d, u, faults, generation exactly (same 17-digit text), m_hat to
# the telemetry's resolution (high word of Q64<83>: 2^-51 V s^2/um; phi_hat, streamed before,
# is 0 since the learning law of issue 11 no longer adapts it); and a stream whose reader stalls
# ends with exit 5 (data lost) and the loss counted.
set -u
failures=0
ok() { echo "ok:   $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
mkdir -p out
./servo-fw --dev-key --scenario step5 --controller nn --out out/fw.csv 2>out/fw.log &
fw=$!
./hil-plant --plant hdd --duration-s 9 2>out/plant.log &
plant=$!
sleep 1
# Bad input first: refused with the reason, nothing started.
./servoctl stream --out out/bad.csv --signals e,bogus > out/bad1.txt 2>&1; s=$?
[ $s -eq 2 ] && grep -q "unknown signal 'bogus'" out/bad1.txt && ok "unknown signal refused: $(cat out/bad1.txt)" || { fail "unknown signal exit $s"; cat out/bad1.txt; }
./servoctl stream --out out/bad.csv --decimation 0 > out/bad2.txt 2>&1; s=$?
[ $s -eq 2 ] && grep -q "decimation 0" out/bad2.txt && ok "decimation 0 refused: $(cat out/bad2.txt)" || { fail "decimation 0 exit $s"; cat out/bad2.txt; }
./servoctl capture --out out/bad.csv --signals e,x,x_d,u --samples 5000 > out/bad3.txt 2>&1; s=$?
[ $s -eq 1 ] && grep -q "do not fit" out/bad3.txt && ok "capture too big refused: $(cat out/bad3.txt)" || { fail "capture too big exit $s"; cat out/bad3.txt; }
./servoctl stream --out out/bad.csv --signals e,x,x_d,u,phi_hat,faults,generation --decimation 10 > out/bad4.txt 2>&1; s=$?
[ $s -eq 1 ] && grep -q "over the drive's bus budget" out/bad4.txt && grep -q "decimation 22 or more" out/bad4.txt &&
  ok "stream over the bus budget refused: $(cat out/bad4.txt)" || { fail "stream over the bus budget exit $s"; cat out/bad4.txt; }
[ ! -e out/bad.csv ] && ok "no CSV written on refusal" || fail "a CSV was written on refusal"

./servoctl stream --out out/stream.csv --signals e,x,x_d,u,m_hat,faults,generation --decimation 25 --duration-s 1.5 2>out/stream.log; s=$?
[ $s -eq 0 ] && ok "stream: $(tail -1 out/stream.log)" || { fail "stream exit $s"; cat out/stream.log; }
# Data lost (exit 5): the host stops reading (SIGSTOP) while the drive streams, so its socket's
# receive queue overflows; what arrived is written and the loss is counted, never hidden.
./servoctl stream --out out/lossy.csv --signals e,x,x_d,u,m_hat,faults,generation --decimation 25 --duration-s 2.5 2>out/lossy.log &
lossy=$!
sleep 0.5
kill -STOP $lossy; sleep 1.5; kill -CONT $lossy
wait $lossy; s=$?
lost=$(sed -n 's/.*frames received, \([0-9]*\) lost.*/\1/p' out/lossy.log)
[ $s -eq 5 ] && [ "${lost:-0}" -gt 0 ] && [ -s out/lossy.csv ] && ok "stream with a stalled reader: exit 5, $(tail -1 out/lossy.log)" \
  || { fail "stream with a stalled reader: exit $s, expected 5 with frames lost"; cat out/lossy.log; }
./servoctl capture --out out/capture.csv --signals e,x_d,u --samples 2000 --trigger step:1 --wait-s 30 2>out/capture.log; s=$?
[ $s -eq 0 ] && ok "capture: $(tail -1 out/capture.log)" || { fail "capture exit $s"; cat out/capture.log; }
grep -q "uploaded 2000/2000" out/capture.log && grep -q "armed: 2000 samples" out/capture.log && ok "capture progress on stderr" || fail "capture progress"
wait $plant
wait $fw

head -1 out/stream.csv | grep -q "^k,t_s,e_um,x_um,x_d_um,u_V,m_hat_V_s2_per_um,faults,generation$" && ok "stream header in user units" || { fail "stream header"; head -1 out/stream.csv; }
head -1 out/capture.csv | grep -q "^k,t_s,e_um,x_d_um,u_V$" && ok "capture header in user units" || { fail "capture header"; head -1 out/capture.csv; }
# fw.csv (docs/csv.md): k,t_s,adc_counts,x_um,v_um_s,x_d_um,dx_d_um_s,e_um,r_um_s,u_V,dac_counts,mode,faults,generation,sigma_hat_V_s_per_um,m_hat_V_s2_per_um,phi_hat_V,...
awk -F, 'NR == FNR { if (FNR > 1) { e[$1] = $8; x[$1] = $4; xd[$1] = $6; u[$1] = $10; f[$1] = $13; g[$1] = $14; p[$1] = $16 } next }
  FNR > 1 { n++; k = $1
    if (!(k in e)) { bad++; if (bad < 4) print "no firmware row for k " k; next }
    d = $7 - p[k]; if (d < 0) d = -d; m = p[k] < 0 ? -p[k] : p[k]
    if ($3 != e[k] || $4 != x[k] || $5 != xd[k] || $6 != u[k] || $8 != f[k] || $9 != g[k] || d > 1e-6 * m + 4.5e-16) { bad++; if (bad < 4) print "k " k ": " $0 }
    if (p[k] != 0) live++ }
  END { printf "%d rows, %d differ, %d with m_hat != 0\n", n, bad, live; exit (n > 100 && bad == 0 && live > 0) ? 0 : 1 }' out/fw.csv out/stream.csv > out/cmp_stream.txt \
  && ok "stream CSV = firmware record: $(tail -1 out/cmp_stream.txt)" || { fail "stream CSV against the record"; cat out/cmp_stream.txt; }
awk -F, 'NR == FNR { if (FNR > 1) { e[$1] = $8; xd[$1] = $6; u[$1] = $10 } next }
  FNR == 2 { first = $1 }
  FNR > 1 { n++; k = $1
    if (!(k in e) || $3 != e[k] || $4 != xd[k] || $5 != u[k]) { bad++; if (bad < 4) print "k " k ": " $0 } }
  END { prev = xd[first - 1]; jump = xd[first] - prev; if (jump < 0) jump = -jump
    printf "%d rows from k %d, %d differ, reference jump at the trigger %.3f um\n", n, first, bad, jump
    exit (n == 2000 && bad == 0 && jump >= 1) ? 0 : 1 }' out/fw.csv out/capture.csv > out/cmp_capture.txt \
  && ok "capture CSV = firmware record, starts at the reference edge: $(tail -1 out/cmp_capture.txt)" || { fail "capture CSV against the record"; cat out/cmp_capture.txt; }
echo "$failures failure(s)"
exit $failures
