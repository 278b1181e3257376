#!/usr/bin/env bash
# Peak memory of a real `handeye evolve run`: COUNT demo fingertip scenes of SIZE (default 100 of
# 640x480) in a new project, 8 islands, SECONDS s (default 120), measured by /usr/bin/time -v.
#   bash bench/cgp/memory.sh                    needs a build (scripts/build.sh) in build/
#   COUNT=100 SIZE=640x480 SECONDS_PER_RUN=120 EVOLVE_ARGS="--memory-limit 0" bash bench/cgp/memory.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${BUILD_DIR:-$(pwd)/build}
out=${OUT_DIR:-$build/memory}
count=${COUNT:-100}
size=${SIZE:-640x480}
seconds=${SECONDS_PER_RUN:-120}
extra=${EVOLVE_ARGS:-}
export QT_QPA_PLATFORM=${QT_QPA_PLATFORM:-offscreen}
hy="$build/bin/handeye"
[[ -x /usr/bin/time ]] || { echo "error: /usr/bin/time: not installed (apt-get install time)" >&2; exit 1; }
rm -rf "$out"
mkdir -p "$out"
"$build/bin/handeye_bench_scenes" "$out/scenes" "$count" "$size" >/dev/null
project="$out/memory.handeye"
"$hy" project create "$project" >/dev/null
"$hy" project import-images "$project" "$out/scenes/images" --role train >/dev/null
"$hy" project import-masks "$project" "$out/scenes/masks" --class fingertips >/dev/null
# shellcheck disable=SC2086
/usr/bin/time -v -o "$out/time.txt" "$hy" evolve run "$project" --class fingertips --islands 8 \
  --max-seconds "$seconds" --max-evaluations 0 --allow-no-validation $extra --json >"$out/run.json"
rss_kb=$(sed -n 's/.*Maximum resident set size (kbytes): \([0-9]*\).*/\1/p' "$out/time.txt")
evals=$(sed -n 's/.*"evaluations":\([0-9]*\).*/\1/p' "$out/run.json" | tail -n 1)
peak=$(sed -n 's/.*"peakMemoryBytes":\([0-9]*\).*/\1/p' "$out/run.json" | tail -n 1)
printf 'memory benchmark: %s scenes of %s, 8 islands, %s s%s\n' "$count" "$size" "$seconds" "${extra:+, $extra}"
awk -v rss="$rss_kb" -v peak="${peak:-0}" -v evals="$evals" 'BEGIN {
  printf "peak RSS (time -v) %.0f MiB, peak reported by the run %.0f MiB, %s evaluations\n", rss / 1024, peak / 1048576, evals }'
