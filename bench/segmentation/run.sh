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
#   SEEDS="1 2 3" (default): one evolve run per seed and task. Test MCC varies a lot from seed to
#   seed (0.42 to 0.58 mean test MCC over the tasks at 20,000 evaluations), so the summary is
#   the mean over the seeds; SEEDS=1 for a quick look.
#   EXTRA_TRAIN=N: N more training images per task (the same 8 + 4 + 12 images beside them),
#   for a learning curve over the number of labelled images
#   The baseline's threshold on the forest's votes is the one with the best training MCC;
#   rf+obj is the forest's masks through the object filter handeye's final filters get
#   (learnt the same way on the forest's training masks), so the peer has every step handeye has.
#   rfaug is the same forest trained on brightness-augmented copies of its images as well
#   (gains 0.8 and 1.25), a stronger peer than the issue's; rfaug+obj adds the object filter.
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
seeds=${SEEDS:-"1 2 3"}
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
"$tool" generate "$photos" "$out/tasks" "${EXTRA_TRAIN:-0}" >/dev/null

# baseline CACHE [GAIN...]: the forest's figures for $dir into CACHE. BASELINE_CACHE=1
# (development only) keeps a CACHE computed by this very tool binary.
baseline() {
  local cache=$1
  shift
  if [[ "${BASELINE_CACHE:-0}" != 1 || ! "$cache" -nt "$tool" ]]; then
    "$tool" baseline "$dir" "$@" >"$cache"
  fi
}

rows=()
for task in $tasks; do
  dir="$out/tasks/$task"
  project="$out/$task.handeye"
  rm -f "$project" "$project-wal" "$project-shm"
  "$hy" project create "$project" >/dev/null
  "$hy" project import-images "$project" "$dir/train" --role train >/dev/null
  "$hy" project import-images "$project" "$dir/validation" --role validation >/dev/null
  "$hy" project import-masks "$project" "$dir/masks" --class part >/dev/null
  baseline "$out/baseline-$task.txt"
  read -r b_train b_test bo_train bo_test <"$out/baseline-$task.txt"
  # The same forest trained on brightness-augmented copies as well (gains 0.8 and 1.25): a
  # stronger peer than the issue's, printed beside it.
  baseline "$out/baseline-aug-$task.txt" 0.8 1.25
  read -r _ ba_test _ bao_test <"$out/baseline-aug-$task.txt"
  for seed in $seeds; do
    # shellcheck disable=SC2086
    run_json=$("$hy" evolve run "$project" --class part --threads "$threads" --seed "$seed" \
      "${budget[@]}" $extra --json 2>/dev/null | tail -n 1)
    run=$(sed -n 's/.*"run":\([0-9][0-9]*\).*/\1/p' <<<"$run_json")
    [[ -n "$run" ]] || { echo "error: $task: evolve run failed: $run_json" >&2; exit 1; }
    evals=$(sed -n 's/.*"evaluations":\([0-9][0-9]*\).*/\1/p' <<<"$run_json")
    h_train=$(sed -n 's/.*"train":{[^}]*"mcc":\([-0-9.e]*\).*/\1/p' <<<"$run_json")
    h_val=$(sed -n 's/.*"validation":{[^}]*"mcc":\([-0-9.e]*\).*/\1/p' <<<"$run_json")
    applied="$out/applied/$task-seed$seed"
    rm -rf "$applied"
    "$hy" evolve apply "$project" "$run" "$dir"/test/*.png --out "$applied" >/dev/null
    # The test MCC pooled, then what its errors are made of: the MCC without the false objects,
    # with the missed objects found too, and the objects of the truth, missed, predicted, false.
    read -r h_test h_nofalse h_bound n_truth n_missed n_pred n_false < <("$tool" errors "$dir/test-masks" "$applied")
    [[ -n "$n_false" ]] || { echo "error: $task: scoring $applied failed" >&2; exit 1; }
    row="$task $seed $h_train $h_test $b_train $b_test $evals ${h_val:-0} $bo_train $bo_test $ba_test $bao_test"
    row+=" $n_truth $n_missed $n_pred $n_false $h_nofalse $h_bound"
    rows+=("$row")
    echo "$row" >"$out/row-$task-seed$seed.txt"
    printf '%s seed %s done: handeye test %s, baseline test %s, %s evaluations\n' "$task" "$seed" \
      "$h_test" "$b_test" "$evals" >&2
  done
done

echo
more=""
[[ "${EXTRA_TRAIN:-0}" != 0 ]] &&
  more=", $(find "$out/tasks/$task/train" -name '*.png' | wc -l) training images"
if [[ -n "${EVALUATIONS:-}" ]]; then
  echo "segmentation benchmark: ${EVALUATIONS} evaluations per evolve run on ${threads} threads, seeds ${seeds}${more}${extra:+, $extra}"
else
  echo "segmentation benchmark: ${seconds} s per evolve run on ${threads} threads, seeds ${seeds}${more}${extra:+, $extra}"
fi
printf '%-12s %4s %9s %9s %9s %12s %7s %7s %9s %9s\n' task seed "cgp-train" "cgp-test" "cgp-val" evaluations \
  found false "no-false" "all-found"
printf '%s\n' "${rows[@]}" | awk '{ printf "%-12s %4s %9.4f %9.4f %9.4f %12d %7s %7s %9.4f %9.4f\n",
  $1, $2, $3, $4, $8, $7, ($13 - $14) "/" $13, $16 "/" $15, $17, $18 }'
echo
echo "mean over the seeds (the forest is trained once per task):"
printf '%-12s %9s %9s %17s %9s %9s %11s %12s %11s %11s\n' task "cgp-train" "cgp-test" "cgp-test min-max" "rf-train" "rf-test" "rf+obj-test" evaluations "rfaug-test" "rfaug+obj"
printf '%s\n' "${rows[@]}" | awk '
  { t = $1; if (!(t in n)) order[++tasks] = t
    n[t] += 1; tr[t] += $3; te[t] += $4; bt[t] = $5; bs[t] = $6; ev[t] += $7; bo[t] = $10; ba[t] = $11; bao[t] = $12
    if (!(t in lo) || $4 < lo[t]) lo[t] = $4
    if (!(t in hi) || $4 > hi[t]) hi[t] = $4 }
  END {
    for (i = 1; i <= tasks; ++i) {
      t = order[i]
      printf "%-12s %9.4f %9.4f %8.4f-%-8.4f %9.4f %9.4f %11.4f %12d %11.4f %11.4f\n", t, tr[t] / n[t], te[t] / n[t], lo[t], hi[t], bt[t], bs[t], bo[t], ev[t] / n[t], ba[t], bao[t]
      s1 += tr[t] / n[t]; s2 += te[t] / n[t]; s3 += bt[t]; s4 += bs[t]; s5 += bo[t]; s6 += ba[t]; s7 += bao[t]
      if (te[t] / n[t] < bs[t]) lose += 1
      if (te[t] / n[t] < bo[t]) loseO += 1
      if (te[t] / n[t] < bao[t]) loseA += 1
    }
    printf "%-12s %9.4f %9.4f %17s %9.4f %9.4f %11.4f %12s %11.4f %11.4f\n", "mean", s1 / tasks, s2 / tasks, "", s3 / tasks, s4 / tasks, s5 / tasks, "", s6 / tasks, s7 / tasks
    printf "bar: every task cgp-test >= rf-test: %s (>= rf+obj-test: %s; >= rfaug+obj: %s); mean cgp-test >= 0.8: %s\n",
           (lose ? "no" : "yes"), (loseO ? "no" : "yes"), (loseA ? "no" : "yes"), ((s2 / tasks >= 0.8) ? "yes" : "no") }'
