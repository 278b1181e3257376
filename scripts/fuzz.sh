#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ (preset `fuzz`: clang, ASan + UBSan, build-fuzz/) and runs
# each for SECONDS (default 30), one after the other, from its committed seed corpus
# (fuzz/corpus/<target>/; new inputs go to build-fuzz/corpus/<target>/). Prints one line per
# target and exits non-zero when any target finds a crash, a leak, an out-of-memory or a hang
# (an input taking more than 10 s). The input that failed is saved in build-fuzz/artifacts/.
#   scripts/fuzz.sh [SECONDS] [TARGET ...]     targets: project_open genome_json coco_json
#                                              labelme_json mask_import image_import csv_import
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
shift || true
targets=("$@")
((${#targets[@]})) || targets=(project_open genome_json coco_json labelme_json mask_import image_import csv_import)
[[ $seconds =~ ^[0-9]+$ ]] || { echo "fuzz: SECONDS must be a whole number, not '$seconds'" >&2; exit 2; }

as_root() {
  if [[ $(id -u) -eq 0 ]]; then "$@"; else sudo "$@"; fi
}
# clang and its libFuzzer runtime (libclang-rt-N-dev is only a Recommends of clang on Debian).
bash scripts/setup.sh >/dev/null
fuzzer_runtime() {
  command -v clang >/dev/null || return 1
  local dir
  dir=$(clang -print-resource-dir 2>/dev/null) || return 1
  compgen -G "$dir/lib/linux/libclang_rt.fuzzer-*.a" >/dev/null
}
if ! fuzzer_runtime; then
  echo "fuzz: installing clang and its libFuzzer runtime"
  export DEBIAN_FRONTEND=noninteractive
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends clang >/dev/null
  major=$(clang --version | sed -n 's/.*clang version \([0-9]*\).*/\1/p' | head -1)
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    "libclang-rt-$major-dev" >/dev/null
  fuzzer_runtime || { echo "fuzz: clang's libFuzzer runtime is still missing" >&2; exit 1; }
fi

cmake --preset fuzz >build-fuzz.configure.log 2>&1 || { cat build-fuzz.configure.log >&2; exit 1; }
rm -f build-fuzz.configure.log
# The build's own output only when it fails (set -e would otherwise end the script silently).
if ! ninja -C build-fuzz -j"${HANDEYE_JOBS:-2}" "${targets[@]/#/fuzz_}" >build-fuzz/build.log 2>&1; then
  grep -E -A3 'FAILED|error' build-fuzz/build.log | head -40 >&2
  echo "fuzz: building the targets failed (clang $(clang -dumpversion)); whole log: build-fuzz/build.log" >&2
  exit 1
fi

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
failed=0
for t in "${targets[@]}"; do
  seeds=fuzz/corpus/$t
  [[ -d $seeds ]] || { echo "fuzz_$t: no seed corpus $seeds" >&2; exit 2; }
  work=build-fuzz/corpus/$t
  artifacts=build-fuzz/artifacts/$t
  log=build-fuzz/fuzz_$t.log
  mkdir -p "$work" "$artifacts"
  set +e
  build-fuzz/bin/fuzz_$t -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$artifacts/" "$work" "$seeds" >"$log" 2>&1
  rc=$?
  set -e
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rss=$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -1)
  cov=$(grep -oE 'cov: [0-9]+ ft: [0-9]+ corp: [0-9]+' "$log" | tail -1)
  if ((rc == 0)); then
    echo "fuzz_$t: ok, ${runs:-?} inputs in ${seconds} s, ${cov:-no coverage line}, peak ${rss:-?} MB"
  else
    failed=1
    what=$(grep -m1 -oE 'ERROR: (AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer|libFuzzer): [a-zA-Z -]+|runtime error: .*|ALARM: .*|deadly signal' "$log" || echo "exit $rc")
    echo "fuzz_$t: FAILED ($what) after ${runs:-?} inputs; input in $artifacts/, log $log"
  fi
done
exit "$failed"
