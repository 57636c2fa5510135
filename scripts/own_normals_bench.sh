#!/usr/bin/env bash
# Relighting from K photos with estimated normals: photometric-stereo relighting (per-pixel
# albedo on the robust normals of the inputs = `--model lambertian` on a `--normals ps` capture)
# against `auto` on the same capture, and `auto` on the true normals; tested on the other photos.
#
#   scripts/own_normals_bench.sh OUT K DIR...      (DiLiGenT folders; seed 1, as ER)
#
# Prints one row per object and the ratio auto / photometric-stereo relighting.
set -euo pipefail
out=$1; k=$2; shift 2
bin=${REFSHARE:-target/release/refshare}
mkdir -p "$out"
rms() { "$bin" eval --model "$1" --capture "$2" 2>/dev/null | sed -n 's/^relative RMS error over .*: \([0-9.]*\) .*/\1/p'; }
printf '%-10s %4s %12s %12s %8s %12s\n' object K ps-relight auto-on-ps ratio auto-true
for dir in "$@"; do
  name=$(basename "$dir"); name=${name#diligent8-}; name=${name#diligent-}
  ps="$out/$name-k$k-ps"; gt="$out/$name-k$k-gt"
  rm -rf "$ps" "$gt"
  "$bin" capture new --from "$dir" --k "$k" --seed 1 --normals ps --out "$ps" > /dev/null 2>&1
  "$bin" capture new --from "$dir" --k "$k" --seed 1 --out "$gt" > /dev/null
  "$bin" fit --capture "$ps" --model lambertian --out "$ps.lambertian.rsm" --force > /dev/null 2>&1
  "$bin" fit --capture "$ps" --out "$ps.auto.rsm" --force > /dev/null 2>&1
  "$bin" fit --capture "$gt" --out "$gt.auto.rsm" --force > /dev/null 2>&1
  a=$(rms "$ps.lambertian.rsm" "$ps"); b=$(rms "$ps.auto.rsm" "$ps"); c=$(rms "$gt.auto.rsm" "$gt")
  printf '%-10s %4s %12s %12s %8.3f %12s\n' "$name" "$k" "$a" "$b" "$(echo "$b / $a" | bc -l)" "$c"
done
