#!/usr/bin/env bash
# Checks that every C++ source follows .clang-format (prints the offenders, exits non-zero).
set -euo pipefail
cd "$(dirname "$0")/.."
files=$(git ls-files -co --exclude-standard -- '*.cc' '*.h' | grep -v '^build' || true)
[ -z "$files" ] && exit 0
# shellcheck disable=SC2086
clang-format --dry-run --Werror $files
echo "[lint] clang-format: $(echo "$files" | wc -l) files clean"
