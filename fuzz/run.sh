#!/usr/bin/env bash
# Runs every fuzz target in turn, one at a time, each for SECONDS (default 600), under
# nice, logging to LOG_DIR (default /tmp/fuzz-logs); seed the corpus first (fuzz/seed.sh).
# Needs cargo-fuzz; RUSTC_BOOTSTRAP=1 lets a stable toolchain take cargo-fuzz's -Z flags.
# Usage: fuzz/run.sh [SECONDS] [TARGET...]
set -uo pipefail
cd "$(dirname "$0")"
seconds=${1:-600}
shift || true
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(motive c3d bvh bids table recording segments osc)
logs=${LOG_DIR:-/tmp/fuzz-logs}
mkdir -p "$logs"
export RUSTC_BOOTSTRAP=1 CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$PWD/target}
export TMPDIR=${FUZZ_TMPDIR:-/dev/shm}
flags=(-O -a)
nice -n 19 cargo fuzz build "${flags[@]}" > "$logs/build.log" 2>&1 || { tail "$logs/build.log"; exit 1; }
bin=$CARGO_TARGET_DIR/x86_64-unknown-linux-gnu/release
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t" "artifacts/$t"
  echo "$(date -Is) start $t" >> "$logs/summary.txt"
  # The binaries built above, run directly: edits to the sources meanwhile do not rebuild.
  nice -n 19 "$bin/$t" "corpus/$t" -artifact_prefix="artifacts/$t/" \
    -max_total_time="$seconds" -max_len=131072 \
    -rss_limit_mb=2048 -timeout=10 -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
    > "$logs/$t.log" 2>&1
  rc=$?
  # Fork mode's status lines: `#EXECUTIONS: cov: … oom/timeout/crash: O/T/C time: …`.
  last=$(grep -E '^#[0-9]+: cov' "$logs/$t.log" | tail -1)
  execs=$(sed -E 's/^#([0-9]+):.*/\1/' <<< "$last")
  otc=$(grep -oE 'oom/timeout/crash: [0-9/]+' <<< "$last")
  crashes=$(ls "artifacts/$t" | wc -l)
  echo "$(date -Is) done $t rc=$rc executions=${execs:-?} ${otc:-} artifacts=$crashes" >> "$logs/summary.txt"
done
