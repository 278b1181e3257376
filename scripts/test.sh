#!/usr/bin/env bash
# Installs what is missing, builds Release and runs the whole test suite (ctest -j2).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
log=build/ctest.log
set +e
QT_QPA_PLATFORM=offscreen ctest --test-dir build --output-on-failure -j2 2>&1 | tee "$log"
rc=${PIPESTATUS[0]}
set -e
echo
echo "== ctest summary =="
grep -E "tests passed|tests failed|Total Test time" "$log" || true
exit "$rc"
