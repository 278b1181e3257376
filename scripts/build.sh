#!/usr/bin/env bash
# Configures (preset "default": Release, build/) and builds everything. Used by demo.sh and test.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset default
ninja -C build -j"$(nproc)"
