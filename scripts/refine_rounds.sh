#!/usr/bin/env bash
# Normal refinement alternated with auto's refit (docs/RESULTS.md, "Own photographs"): from a
# capture made by scripts/own_normals_bench.sh (OUT/NAME-k5-ps and its auto model), ROUNDS times
# refine the normals with the current model (prior PRIOR towards the photometric-stereo normals),
# refit auto, and print the error on the test photos.
#
#   scripts/refine_rounds.sh OUT NAME ROUNDS PRIOR        e.g. scripts/refine_rounds.sh /tmp/onb buddha 2 2e-4
set -euo pipefail
out=$1; name=$2; rounds=$3; prior=$4
bin=${REFSHARE:-target/release/refshare}
cargo build --release --quiet -p refshare-lab --example refine_check
start=$out/$name-k5-ps; cap=$start; model=$start.auto.rsm
for r in $(seq 1 "$rounds"); do
  next=$out/$name-refined-p$prior-r$r; rm -rf "$next"
  target/release/examples/refine_check "$start" "$cap" "$model" "$next" "$prior" 2>&1 | tail -1
  "$bin" fit --capture "$next" --out "$next.auto.rsm" --force > /dev/null 2>&1
  rms=$("$bin" eval --model "$next.auto.rsm" --capture "$next" 2>/dev/null | sed -n 's/^relative RMS error over .*: \([0-9.]*\) .*/\1/p')
  echo "$name round $r prior $prior: auto $rms"
  cap=$next; model=$next.auto.rsm
done
