#!/usr/bin/env bash
# Runs libFuzzer targets one after the other (docs/robustness.md), each on a scratch copy of its
# seed corpus in fuzz/corpus/<name>, at the lowest CPU priority, and prints each run's final stats.
#   scripts/fuzz.sh [seconds per target] [target ...]      default: 300 s, every target
# Needs a fuzz build: FURROW_FUZZ_BUILD_DIR (default build-fuzz), configured as docs/robustness.md says.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-300}
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(obj gltf mask landmarks identity expressions face_model dataset_config)
build_dir=${FURROW_FUZZ_BUILD_DIR:-build-fuzz}
work=${FURROW_FUZZ_WORK:-/tmp/furrow-fuzz}
status=0
for t in "${targets[@]}"; do
  exe="$build_dir/fuzz/${t}_fuzz"
  [ -x "$exe" ] || { echo "error: $exe not built (ninja -C $build_dir ${t}_fuzz)" >&2; exit 1; }
  rm -rf "$work/$t" "$work/$t-artifacts"
  mkdir -p "$work/$t" "$work/$t-artifacts"
  cp fuzz/corpus/"$t"/* "$work/$t/"
  max_len=()
  [ "$t" = gltf ] && max_len=(-max_len=4096)
  echo "== $t: $exe -max_total_time=$seconds -rss_limit_mb=2048 -timeout=10 ${max_len[*]:-} $work/$t"
  if ! nice -n 19 "$exe" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
      "${max_len[@]}" -artifact_prefix="$work/$t-artifacts/" "$work/$t" >"$work/$t.log" 2>&1; then
    echo "   FAILED (see $work/$t.log, artifacts in $work/$t-artifacts/)"
    status=1
  fi
  # A build without -fno-sanitize-recover only prints UBSan findings: count them as failures too.
  if grep -q "runtime error:" "$work/$t.log"; then
    echo "   FAILED: UBSan reported undefined behaviour (grep 'runtime error:' $work/$t.log)"
    status=1
  fi
  grep -E "^stat::(number_of_executed_units|peak_rss_mb)|^(Done|SUMMARY)|ERROR" "$work/$t.log" | sed 's/^/   /' || true
  echo "   corpus: $(ls "$work/$t" | wc -l) files, $(du -sk "$work/$t" | cut -f1) KiB"
done
exit $status
