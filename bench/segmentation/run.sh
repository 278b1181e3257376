#!/usr/bin/env bash
# Segmentation benchmark: handeye's evolve against a random-forest pixel classifier on an
# ilastik-style filter bank, on four tasks composited into real photographs (scikit-image's data
# images from Debian's python3-skimage). Per task: `handeye evolve run` on the training and
# validation images (SECONDS s on THREADS threads), `handeye evolve apply` on the test images,
# which never enter the project, and the baseline trained on the same labelled images.
#   bash bench/segmentation/run.sh            needs a build (scripts/build.sh) in build/
#   SECONDS_PER_RUN=120 THREADS=2 TASKS="dark-caps thin-parts" EVOLVE_ARGS="--islands 4"
#   EVALUATIONS=N: an evaluation budget instead of the time limit (reproducible, and comparable
#   across machines and loads; for choosing settings, not for the table the issue asks for)
#   The baseline's threshold on the forest's votes is the one with the best training MCC.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
build=${BUILD_DIR:-$root/build}
hy="$build/bin/handeye"
tool="$build/bin/handeye_segbench"
out=${OUT_DIR:-$build/segmentation}
seconds=${SECONDS_PER_RUN:-120}
threads=${THREADS:-2}
tasks=${TASKS:-"dark-caps bright-hand thin-parts colour-part"}
extra=${EVOLVE_ARGS:-}
budget=(--max-seconds "$seconds" --max-evaluations 0)
[[ -n "${EVALUATIONS:-}" ]] && budget=(--max-seconds 0 --max-evaluations "$EVALUATIONS")
export QT_QPA_PLATFORM=${QT_QPA_PLATFORM:-offscreen}
for f in "$hy" "$tool"; do
  [[ -x "$f" ]] || { echo "error: $f: not built (run scripts/build.sh)" >&2; exit 1; }
done

# The photographs: python3-skimage's data folder, unpacked from the package (its Python
# dependencies are not needed for a folder of images).
photos=/usr/lib/python3/dist-packages/skimage/data
if [[ ! -f "$photos/astronaut.png" ]]; then
  photos="$out/debs/usr/lib/python3/dist-packages/skimage/data"
  if [[ ! -f "$photos/astronaut.png" ]]; then
    mkdir -p "$out/debs"
    (cd "$out/debs" && apt-get download python3-skimage >/dev/null 2>&1) ||
      { echo "error: python3-skimage: apt-get download failed (run apt-get update)" >&2; exit 1; }
    dpkg-deb -x "$out"/debs/python3-skimage_*.deb "$out/debs"
  fi
fi

mkdir -p "$out"
"$tool" generate "$photos" "$out/tasks" >/dev/null

rows=()
for task in $tasks; do
  dir="$out/tasks/$task"
  project="$out/$task.handeye"
  rm -f "$project" "$project-wal" "$project-shm"
  "$hy" project create "$project" >/dev/null
  "$hy" project import-images "$project" "$dir/train" --role train >/dev/null
  "$hy" project import-images "$project" "$dir/validation" --role validation >/dev/null
  "$hy" project import-masks "$project" "$dir/masks" --class part >/dev/null
  # shellcheck disable=SC2086
  run_json=$("$hy" evolve run "$project" --class part --threads "$threads" "${budget[@]}" \
    $extra --json 2>/dev/null | tail -n 1)
  run=$(sed -n 's/.*"run":\([0-9][0-9]*\).*/\1/p' <<<"$run_json")
  [[ -n "$run" ]] || { echo "error: $task: evolve run failed: $run_json" >&2; exit 1; }
  evals=$(sed -n 's/.*"evaluations":\([0-9][0-9]*\).*/\1/p' <<<"$run_json")
  h_train=$(sed -n 's/.*"train":{[^}]*"mcc":\([-0-9.e]*\).*/\1/p' <<<"$run_json")
  h_val=$(sed -n 's/.*"validation":{[^}]*"mcc":\([-0-9.e]*\).*/\1/p' <<<"$run_json")
  rm -rf "$out/applied/$task"
  "$hy" evolve apply "$project" "$run" "$dir"/test/*.png --out "$out/applied/$task" >/dev/null
  h_test=$("$tool" score "$dir/test-masks" "$out/applied/$task")
  # BASELINE_CACHE=1 (development only) reuses a baseline computed by this very tool binary.
  cache="$out/baseline-$task.txt"
  if [[ "${BASELINE_CACHE:-0}" == 1 && "$cache" -nt "$tool" ]]; then
    read -r b_train b_test <"$cache"
  else
    "$tool" baseline "$dir" >"$cache"
    read -r b_train b_test <"$cache"
  fi
  rows+=("$task $h_train $h_test $b_train $b_test $evals ${h_val:-0}")
  echo "$task $h_train $h_test $b_train $b_test $evals ${h_val:-0}" >"$out/row-$task.txt"
  printf '%s done: handeye test %s, baseline test %s, %s evaluations\n' "$task" "$h_test" "$b_test" "$evals" >&2
done

echo
if [[ -n "${EVALUATIONS:-}" ]]; then
  echo "segmentation benchmark: ${EVALUATIONS} evaluations per evolve run on ${threads} threads${extra:+, $extra}"
else
  echo "segmentation benchmark: ${seconds} s per evolve run on ${threads} threads${extra:+, $extra}"
fi
printf '%-12s %9s %9s %9s %9s %12s %9s\n' task "cgp-train" "cgp-test" "rf-train" "rf-test" evaluations "cgp-val"
printf '%s\n' "${rows[@]}" | awk '
  { printf "%-12s %9.4f %9.4f %9.4f %9.4f %12d %9.4f\n", $1, $2, $3, $4, $5, $6, $7
    for (i = 2; i <= 5; ++i) s[i] += $i; n += 1; if ($3 < $5) lose += 1 }
  END { printf "%-12s %9.4f %9.4f %9.4f %9.4f\n", "mean", s[2]/n, s[3]/n, s[4]/n, s[5]/n
        printf "bar: every task cgp-test >= rf-test: %s; mean cgp-test >= 0.8: %s\n",
               (lose ? "no" : "yes"), ((s[3] / n >= 0.8) ? "yes" : "no") }'
