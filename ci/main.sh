#!/usr/bin/env bash
# The main job: install what is missing, build, simulate the default scenario, run MFVINS on
# it, print the ATE and write a report. Stages that have not landed yet say so.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-results/main}
SCENARIO=${SCENARIO:-scenarios/driving_case1_smoke.yaml}
bash ci/install_deps.sh
bash ci/build.sh
mkdir -p "$OUT"
MFVINS=build/bin/mfvins
subcommands=$("$MFVINS" --help | awk '/^Subcommands:/{on=1; next} on && NF {print $1}')
has() { grep -qx "$1" <<<"$subcommands"; }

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

missing=()
for sub in run eval; do has "$sub" || missing+=("$sub"); done
if [ ${#missing[@]} -gt 0 ]; then
  msg="not yet implemented: mfvins ${missing[*]} (the estimator and the ATE arrive with their issues); the dataset is in $OUT/dataset"
  echo "[main] $msg"
  { echo; echo "## Estimation"; echo; echo "$msg"; } >> "$report"
  echo "[main] report: $report"
  exit 0
fi

"$MFVINS" run --dataset "$OUT/dataset" --config config/omni.yaml --out "$OUT/run"
"$MFVINS" eval --gt "$OUT/dataset/mav0/state_groundtruth_estimate0/data.csv" \
  --est "$OUT/run/trajectory.tum" --out "$OUT/eval.json" | tee -a "$report"
echo "[main] report: $report"
