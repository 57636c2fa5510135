#!/usr/bin/env bash
# Relighting from K photos with estimated normals (docs/RESULTS.md, "Own photographs"), tested
# on the other photos of each DiLiGenT folder:
#   ps-relight   photometric-stereo relighting: per-pixel albedo on the robust normals of the
#                inputs (`--model lambertian` on a `--normals ps --normals-method robust
#                --refine-normals off` capture);
#   ps-ls        the same on least-squares (Woodham) normals (`--normals-method least-squares`);
#                `best` is the better of the two, the baseline the last ratio is taken to;
#   auto-on-ps   `auto` on that same capture;
#   default      the default pipeline: `capture new --normals ps` (the folds choose robust,
#                least squares or robust refined), then `auto`;
#   auto-true    `auto` on the true normals; true+refine: the same with `--refine-normals auto`.
#
#   scripts/own_normals_bench.sh OUT K DIR...      (DiLiGenT folders; seed 1, as ER)
#
# TRUE=0 leaves out the two true-normal columns (printed as "-").
#
# Prints one row per object, the ratios of auto-on-ps and default to ps-relight, and of default
# to the better photometric-stereo relighting (ps-relight or ps-ls); each
# capture's refinement line is in OUT/NAME-kK-*.log.
set -euo pipefail
out=$1; k=$2; shift 2
bin=${REFSHARE:-target/release/refshare}
mkdir -p "$out"
rms() { "$bin" eval --model "$1" --capture "$2" 2>/dev/null | sed -n 's/^relative RMS error over .*: \([0-9.]*\) .*/\1/p'; }
new() { rm -rf "$1"; "$bin" capture new --from "$2" --k "$k" --seed 1 "${@:3}" --out "$1" > "$1.log" 2>&1; }
auto() { "$bin" fit --capture "$1" --out "$1.auto.rsm" --force > /dev/null 2>&1; rms "$1.auto.rsm" "$1"; }
printf '%-8s %3s %10s %10s %6s %10s %6s %8s %6s %10s %12s\n' object K ps-relight auto-on-ps ratio default ratio ps-ls /best auto-true true+refine
for dir in "$@"; do
  name=$(basename "$dir"); name=${name#diligent8-}; name=${name#diligent-}
  ps="$out/$name-k$k-ps"; def="$out/$name-k$k-default"; gt="$out/$name-k$k-gt"; gtr="$out/$name-k$k-gt-refined"
  new "$ps" "$dir" --normals ps --normals-method robust --refine-normals off
  new "$def" "$dir" --normals ps
  ls="$out/$name-k$k-ls"
  new "$ls" "$dir" --normals ps --normals-method least-squares --refine-normals off
  "$bin" fit --capture "$ps" --model lambertian --out "$ps.lambertian.rsm" --force > /dev/null 2>&1
  "$bin" fit --capture "$ls" --model lambertian --out "$ls.lambertian.rsm" --force > /dev/null 2>&1
  a=$(rms "$ps.lambertian.rsm" "$ps"); b=$(auto "$ps"); c=$(auto "$def"); d=-; e=-
  f=$(rms "$ls.lambertian.rsm" "$ls"); best=$(echo "if ($a < $f) $a else $f" | bc -l)
  if [ "${TRUE:-1}" != 0 ]; then
    new "$gt" "$dir"; new "$gtr" "$dir" --refine-normals auto; d=$(auto "$gt"); e=$(auto "$gtr")
  fi
  printf '%-8s %3s %10s %10s %6.3f %10s %6.3f %8s %6.3f %10s %12s\n' "$name" "$k" "$a" "$b" "$(echo "$b / $a" | bc -l)" \
    "$c" "$(echo "$c / $a" | bc -l)" "$f" "$(echo "$c / $best" | bc -l)" "$d" "$e"
done
