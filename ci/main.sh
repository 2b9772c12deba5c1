#!/usr/bin/env bash
# The main job: install what is missing, build, simulate the default scenario, run MFVINS on
# it, print the ATE and write a report. Stages that have not landed yet say so.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-results/main}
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
  echo
  echo "## Rig"
  echo '```'
  "$MFVINS" calib --camchain config/camchain-imucam.yaml --imu config/imu.yaml
  echo '```'
} > "$report"
"$MFVINS" calib --camchain config/camchain-imucam.yaml --imu config/imu.yaml

missing=()
subcommands=$("$MFVINS" --help | awk '/^Subcommands:/{on=1; next} on && NF {print $1}')
for sub in sim run eval; do
  if ! grep -qx "$sub" <<<"$subcommands"; then missing+=("$sub"); fi
done
if [ ${#missing[@]} -gt 0 ]; then
  msg="not yet implemented: mfvins ${missing[*]} (simulation, estimation and ATE arrive with their issues)"
  echo "[main] $msg"
  { echo; echo "## Pipeline"; echo; echo "$msg"; } >> "$report"
  echo "[main] report: $report"
  exit 0
fi

SCENARIO=${SCENARIO:-scenarios/driving_case1_smoke.yaml}
"$MFVINS" sim --scenario "$SCENARIO" --out "$OUT/dataset"
"$MFVINS" run --dataset "$OUT/dataset" --config config/omni.yaml --out "$OUT/run"
"$MFVINS" eval --gt "$OUT/dataset/mav0/state_groundtruth_estimate0/data.csv" \
  --est "$OUT/run/trajectory.tum" --out "$OUT/eval.json" | tee -a "$report"
echo "[main] report: $report"
