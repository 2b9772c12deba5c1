#!/usr/bin/env bash
# The test suite: installs what is missing, builds, runs ctest. Pass ctest arguments through,
# e.g. `bash ci/test.sh -L unit` for one label (unit, integration, accuracy).
set -euo pipefail
cd "$(dirname "$0")/.."
bash ci/install_deps.sh
bash ci/build.sh
ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure -j "${JOBS:-2}" "$@"
