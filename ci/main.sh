#!/usr/bin/env bash
# The main job: install what is missing, build, simulate the default scenario, run MFVINS on
# it, print the ATE and write a report.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-results/main}
SCENARIO=${SCENARIO:-scenarios/driving_case1_smoke.yaml}
# This project's row (the four cameras and their overlaps); CONFIG=config/omni.yaml runs the
# paper's.
CONFIG=${CONFIG:-config/omni_overlap.yaml}
bash ci/install_deps.sh
bash ci/build.sh
mkdir -p "$OUT"
MFVINS=build/bin/mfvins

report="$OUT/report.md"
{
  echo "# MFVINS main job"
  echo
  echo "- date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "- commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo "- machine: $(nproc) cores, $(uname -m), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
  echo "- scenario: $SCENARIO"
  echo
  echo "## Rig"
  echo '```'
  "$MFVINS" calib --camchain config/camchain-imucam.yaml --imu config/imu.yaml
  echo '```'
} > "$report"

echo "[main] simulating $SCENARIO"
"$MFVINS" sim --scenario "$SCENARIO" --out "$OUT/dataset" | tee "$OUT/sim.txt"
"$MFVINS" render --scenario "$SCENARIO" --time 10 --out "$OUT/frame_t10.png" | tee -a "$OUT/sim.txt"
{
  echo
  echo "## Simulation"
  echo '```'
  cat "$OUT/sim.txt"
  echo '```'
  echo
  echo "![four cameras and their range at t = 10 s](frame_t10.png)"
} >> "$report"

echo "[main] running MFVINS ($CONFIG)"
"$MFVINS" run --dataset "$OUT/dataset" --config "$CONFIG" --out "$OUT/run" | tee "$OUT/run.txt"
"$MFVINS" eval --gt "$OUT/dataset/mav0/state_groundtruth_estimate0/data.csv" \
  --est "$OUT/run/trajectory.tum" --out "$OUT/eval.json" | tee "$OUT/eval.txt"
{
  echo
  echo "## Estimation ($CONFIG)"
  echo '```'
  cat "$OUT/run.txt" "$OUT/eval.txt"
  echo '```'
  echo
  echo "Trajectory, result.json (timings, real-time factor, feature metrics, events): run/"
  echo
  echo "![estimate against ground truth](run/trajectory.png)"
} >> "$report"
echo "[main] $(cat "$OUT/eval.txt")"
echo "[main] report: $report"
