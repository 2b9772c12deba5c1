#!/usr/bin/env bash
# `mfvins bench --executor slurm` against a real one-node Slurm (ci/slurm_local.sh):
#  1. a quick Table 2 of 2 scenarios x 1 configuration x 2 noise seeds through Slurm and the
#     same jobs through the local executor give the same table, cell for cell, and the same
#     ATE per run (six significant digits, as table2.json has them);
#  2. a job that fails is named with its log, the bench exits non-zero, the other jobs'
#     results stay, and a rerun with --reuse runs only what is missing;
#  3. a partition Slurm does not have, and a controller that does not answer, are one line;
#     a task on a node that does not see the work folder refuses with one line;
#  4. a bench stopped by SIGTERM while its tasks run passes the signal on through scancel,
#     leaves nothing of its own in the queue, exits 143 and keeps every finished task: a rerun
#     with --reuse runs only what did not finish.
# If Slurm cannot be started the test fails with the reason (it never skips).
# Usage: cluster_test.sh MFVINS ROOT WORK
set -euo pipefail
MFVINS=$1 ROOT=$2 WORK=$3
export SLURM_LOCAL_DIR="$WORK/slurm-daemons"
bash "$ROOT/ci/slurm_local.sh" stop > /dev/null 2>&1 || true  # daemons a killed run left
rm -rf "$WORK"
mkdir -p "$WORK"
start=$(date +%s)
bash "$ROOT/ci/slurm_local.sh" start
trap 'bash "$ROOT/ci/slurm_local.sh" stop' EXIT
export SLURM_CONF="$SLURM_LOCAL_DIR/slurm.conf"
# From a folder that is not the checkout, with the root given relative to it: every path a job
# gets must be absolute, since a task runs in the submitting folder of its own node.
cd "$WORK"
ROOT=$(realpath --relative-to="$WORK" "$ROOT")

check() {  # check WHAT COMMAND...: fails the test with WHAT when COMMAND fails
  local what=$1
  shift
  if ! "$@"; then
    echo "cluster_test: FAILED: $what" >&2
    exit 1
  fi
}
# A bench that fails prints what its log says of the failed jobs.
run_bench() {  # run_bench LOG ARGS...
  local log=$1
  shift
  if ! "$MFVINS" "$@" > "$log" 2>&1; then
    grep -E 'failed|error' "$log" >&2 || tail -n 20 "$log" >&2
    echo "cluster_test: FAILED: mfvins $*" >&2
    exit 1
  fi
}

bench=(bench --table 2 --quick --scenarios driving_case1,occlusion_case1 --configs omni
       --seeds 2 --duration 8 --root "$ROOT")

echo "== 1. the same table from Slurm and from the local executor"
t0=$(date +%s)
run_bench "$WORK/slurm.log" "${bench[@]}" --cache "$WORK/cache" --executor slurm \
  --out "$WORK/slurm" --time 00:20:00
t1=$(date +%s)
# The local executor on the same run jobs (the datasets Slurm rendered are read from the cache).
run_bench "$WORK/local.log" "${bench[@]}" --cache "$WORK/cache" --executor local --jobs 2 \
  --out "$WORK/local"
t2=$(date +%s)
echo "slurm: $((t1 - t0)) s (4 renders, 4 runs); local: $((t2 - t1)) s (4 runs)"
cells() { grep '^| omni ' "$1/table2.md"; }
ates() { grep -o '"noise_seed": [0-9]*, "failed": [a-z]*, "initialized": [a-z]*, "ate_rmse_m": [-0-9.e]*' "$1/table2.json"; }
cells "$WORK/slurm"
check "the Slurm table has 4 runs with an ATE" test "$(ates "$WORK/slurm" | grep -c '"failed": false, "initialized": true')" -eq 4
check "the Slurm and local tables differ" diff <(cells "$WORK/slurm") <(cells "$WORK/local")
check "the Slurm and local runs differ" diff <(ates "$WORK/slurm") <(ates "$WORK/local")
check "a cell is not a median [min, max] over 2 seeds" grep -q '^| omni .*\[[0-9.]*, [0-9.]*\]' "$WORK/slurm/table2.md"

# A node that cannot see the work folder (not shared): the task says so and computes nothing.
set +e
msg=$(SLURM_ARRAY_TASK_ID=0 bash "$WORK/slurm/jobs/task.sh" "$WORK/slurm/jobs/stage1/commands.txt" \
  "$WORK/noshare" /nonexistent/shared.probe 2>&1)
status=$?
set -e
check "a task on a node without the shared folder did not refuse ($status: $msg)" \
  test "$status" -eq 3 -a "$(echo "$msg" | grep -c 'not visible.*shared with the compute nodes')" -eq 1

echo "== 2. a failed job is named, the rest is kept, a rerun runs only what is missing"
# A cached dataset that is broken (frames listed, no IMU): its run fails; occlusion's runs work.
bad="$WORK/badcache"
mkdir -p "$bad"
cp -r "$WORK/cache/occlusion_case1_smoke_first8s" "$bad/"
broken="$bad/driving_case1_smoke_first8s"
mkdir -p "$broken/mav0/cam0" "$broken/mav0/depth0"
printf 'noise_seed: 0\n' > "$broken/sim_info.yaml"
printf '#timestamp [ns],filename\n1,1.png\n' > "$broken/mav0/cam0/data.csv"
cp "$broken/mav0/cam0/data.csv" "$broken/mav0/depth0/data.csv"
base=(bench --table 2 --quick --scenarios driving_case1,occlusion_case1 --configs omni --seeds 1
      --duration 8 --root "$ROOT" --executor slurm)
one=("${base[@]}" --cache "$bad" --out "$WORK/partial")
set +e
"$MFVINS" "${one[@]}" > "$WORK/partial.log" 2>&1
status=$?
set -e
check "a failed job did not make the bench fail" test "$status" -ne 0
check "the failed job is not named with its log" \
  grep -q 'failed: run omni on driving_case1_smoke (noise seed 0): exit status [0-9]*.*(log .*\.log)' "$WORK/partial.log"
log=$(grep -o '(log [^)]*\.log)' "$WORK/partial.log" | head -n 1 | sed 's/^(log //; s/)$//')
check "the failed job's log $log is missing" test -s "$log"
check "the other job's result was lost" test -f "$WORK/partial/table2/occlusion_case1_smoke/seed0/omni/bench_job.yaml"
# Mend the dataset (it is rendered again) and rerun: occlusion's run is reused, not submitted.
rm -rf "$broken"
run_bench "$WORK/rerun.log" "${one[@]}" --reuse
check "the finished run was submitted again" grep -q 'occlusion_case1_smoke omni seed 0: .*(reused: ' "$WORK/rerun.log"
check "the rerun did not submit the missing render and run" grep -q 'slurm: stage 1, 1 tasks' "$WORK/rerun.log"

echo "== 3. bad Slurm input is one line"
set +e
msg=$("$MFVINS" "${base[@]}" --partition nosuch --out "$WORK/nopart" --cache "$WORK/cache" 2>&1 >/dev/null)
set -e
echo "$msg"
check "a partition Slurm lacks is not one line naming it" test "$(echo "$msg" | grep -c 'sbatch failed.*nosuch')" -eq 1
sed 's/^SlurmctldPort=.*/SlurmctldPort=6999/' "$SLURM_CONF" > "$WORK/unreachable.conf"
set +e
msg=$(SLURM_CONF="$WORK/unreachable.conf" "$MFVINS" "${base[@]}" --out "$WORK/unreachable" \
  --cache "$WORK/cache" 2>&1 >/dev/null)
set -e
echo "$msg"
check "an unreachable controller is not one line" test "$(echo "$msg" | grep -c 'controller does not answer')" -eq 1
echo "== 4. a bench stopped by SIGTERM on Slurm keeps what finished"
stopped=(bench --table 2 --quick --scenarios driving_case1,occlusion_case1 --configs omni,front_rear
         --seeds 2 --duration 8 --root "$ROOT" --executor slurm --cache "$WORK/cache"
         --out "$WORK/stopped" --time 00:20:00)
"$MFVINS" "${stopped[@]}" > "$WORK/stopped.log" 2>&1 &
pid=$!
for _ in $(seq 1200); do  # up to 10 min for the first of its 8 tasks to finish
  grep -qE 'slurm: [1-7] of 8 tasks done' "$WORK/stopped.log" && break
  kill -0 $pid 2> /dev/null || break
  sleep 0.5
done
check "the stopped bench ended before its first task finished" kill -0 $pid
kill -s TERM $pid
rc=0
wait $pid || rc=$?
cat "$WORK/stopped.log" | grep -E 'SIGTERM|tasks done|stopped by' || true
check "the stopped bench exited $rc, not 143" test "$rc" -eq 143
check "the signal was not passed on through scancel" \
  grep -q 'slurm: SIGTERM passed on to the running tasks (scancel' "$WORK/stopped.log"
check "the stopped bench left jobs in the queue" test -z "$(squeue --noheader --me 2> /dev/null)"
# The tasks done when the signal came (those that end after it end interrupted, or finish).
finished=$(awk '/SIGTERM passed on/ {exit} /of 8 tasks done/ {n = $3} END {print n + 0}' \
  "$WORK/stopped.log")
run_bench "$WORK/stopped_rerun.log" "${stopped[@]}" --reuse
reused=$(grep -c '(reused: ' "$WORK/stopped_rerun.log" || true)
echo "stopped after $finished of 8 tasks; the rerun reused $reused"
check "the rerun reused $reused runs, fewer than the $finished done before the signal" \
  test "$reused" -ge "$finished" -a "$finished" -ge 1 -a "$reused" -lt 8
check "the rerun did not submit exactly the $((8 - reused)) runs it did not reuse" \
  grep -q "slurm: stage [0-9]*, $((8 - reused)) tasks" "$WORK/stopped_rerun.log"
echo "cluster_test: passed in $(( $(date +%s) - start )) s"
