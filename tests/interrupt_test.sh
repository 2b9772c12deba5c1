#!/usr/bin/env bash
# A run stopped part-way keeps what it computed (the reliability part of the calibration issue):
#  1. `mfvins run` stopped by SIGINT and by SIGTERM after its first poses: the exit status is
#     128 + the signal, result.json says "interrupted" and by which signal, and the trajectory
#     of the frames so far reads back (`mfvins eval`), as many poses as result.json counts;
#     The SIGTERM run estimates the time offsets and extrinsics: the Kalibr camchain it
#     writes beside the trajectory reads back with `mfvins calib`, four cameras;
#  2. `mfvins bench` stopped by SIGTERM while its second job runs: the signal reaches the job,
#     the bench exits 143, and a rerun with --reuse reuses the finished job and runs only the
#     interrupted one.
# Usage: interrupt_test.sh MFVINS ROOT DATASET WORK   (DATASET: the rendered smoke dataset)
set -euo pipefail
MFVINS=$1 ROOT=$2 DATA=$3 WORK=$4
rm -rf "$WORK"
mkdir -p "$WORK"
fail() {
  echo "interrupt_test: FAILED: $*" >&2
  exit 1
}
# wait_for SECONDS COMMAND...: polls COMMAND every 0.2 s until it succeeds
wait_for() {
  local until=$(($(date +%s) + $1))
  shift
  until "$@"; do
    [ "$(date +%s)" -lt "$until" ] || return 1
    sleep 0.2
  done
}
poses() { if [ -f "$1" ]; then grep -vc '^#' "$1" || true; else echo 0; fi; }
has_poses() { [ "$(poses "$1")" -ge "$2" ]; }
frames=$(grep -vc '^#' "$DATA/mav0/cam0/data.csv")

echo "== 1. mfvins run, stopped by SIGINT and by SIGTERM"
for sig in INT TERM; do
  out="$WORK/run_$sig"
  calib=()
  [ "$sig" = TERM ] && calib=(--set estimator.estimate_time_offsets=true --set estimator.estimate_extrinsics=true)
  "$MFVINS" run --dataset "$DATA" --config "$ROOT/config/omni.yaml" "${calib[@]}" --out "$out" --quiet \
    > "$WORK/run_$sig.log" 2>&1 &
  pid=$!
  # 40 poses on disk: the estimator has initialized and the file is written as the run goes.
  wait_for 600 has_poses "$out/trajectory.tum" 40 || { kill -9 $pid; fail "no poses written as the run went ($sig)"; }
  kill -s "$sig" $pid
  rc=0
  wait $pid || rc=$?
  expected=$([ "$sig" = INT ] && echo 130 || echo 143)
  [ "$rc" -eq "$expected" ] || { cat "$WORK/run_$sig.log" >&2; fail "SIG$sig: exit status $rc, expected $expected"; }
  grep -q '"interrupted": true' "$out/result.json" || fail "SIG$sig: result.json does not say interrupted"
  grep -q "\"interrupted_by\": \"SIG$sig\"" "$out/result.json" || fail "SIG$sig: result.json does not name the signal"
  grep -q "SIG$sig: stopped after" "$WORK/run_$sig.log" || fail "SIG$sig: no line says the run stopped"
  n=$(poses "$out/trajectory.tum")
  [ "$n" -lt $((frames - 20)) ] || fail "SIG$sig: $n poses of $frames frames: the run was not stopped part-way"
  "$MFVINS" eval --gt "$DATA/mav0/state_groundtruth_estimate0/data.csv" \
    --est "$out/trajectory.tum" --out "$out/eval.json" > "$out/eval.log" \
    || fail "SIG$sig: the trajectory does not read back"
  grep -q "\"poses\": $n," "$out/result.json" || fail "SIG$sig: result.json does not count the $n poses on disk"
  echo "SIG$sig: exit $rc, $n of $frames frames' poses kept; $(cat "$out/eval.log")"
done
"$MFVINS" calib --camchain "$WORK/run_TERM/camchain_estimated.yaml" > "$WORK/calib.log" 2>&1 \
  || { cat "$WORK/calib.log" >&2; fail "the estimated camchain does not read back"; }
grep -q "4 camera(s)" "$WORK/calib.log" || fail "the estimated camchain does not hold four cameras"
echo "the estimated camchain reads back: $(head -1 "$WORK/calib.log")"

echo "== 2. mfvins bench, stopped by SIGTERM while its second job runs"
bench=(bench --table 2 --quick --scenarios driving_case1 --configs front,omni --jobs 1
       --cache "$(dirname "$DATA")" --root "$ROOT" --out "$WORK/bench")
"$MFVINS" "${bench[@]}" > "$WORK/bench.log" 2>&1 &
pid=$!
wait_for 600 grep -q "1 of 2 jobs done" "$WORK/bench.log" || { kill -9 $pid; fail "the bench's first job never finished"; }
sleep 2
kill -s TERM $pid
rc=0
wait $pid || rc=$?
[ "$rc" -eq 143 ] || { cat "$WORK/bench.log" >&2; fail "bench: exit status $rc, expected 143"; }
grep -q "SIGTERM: passed on to the 1 running jobs" "$WORK/bench.log" || fail "bench: the signal was not passed on"
grep -q "interrupted (SIGTERM)" "$WORK/bench.log" || fail "bench: the interrupted run is not named"
"$MFVINS" "${bench[@]}" --reuse > "$WORK/bench_reuse.log" 2>&1 || { cat "$WORK/bench_reuse.log" >&2; fail "bench --reuse"; }
grep -q "\[bench\] 1 jobs on the local executor" "$WORK/bench_reuse.log" || fail "bench --reuse did not run exactly the missing job"
grep -q "(reused: " "$WORK/bench_reuse.log" || fail "bench --reuse did not reuse the finished job"
echo "bench: exit 143 on SIGTERM; the rerun reused 1 job and ran 1"
echo "interrupt_test: passed"
