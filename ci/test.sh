#!/usr/bin/env bash
# The test suite: installs what is missing, builds, runs ctest. Pass ctest arguments through,
# e.g. `bash ci/test.sh -L unit` for one label (unit, integration, accuracy).
set -euo pipefail
cd "$(dirname "$0")/.."
bash ci/install_deps.sh
# The scenario tests render their datasets into the build folder (about 5 GB in all): say so
# at once when the disk cannot hold them, rather than as a write error deep in a test.
free_kb=$(df -Pk . | awk 'NR == 2 {print $4}')
if [ "${free_kb:-0}" -lt 6000000 ]; then
  echo "warning: $((free_kb / 1024)) MB free under $PWD; the scenario tests need about 5 GB" >&2
fi
bash ci/build.sh
ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure -j "${JOBS:-2}" "$@"
