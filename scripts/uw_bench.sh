#!/usr/bin/env bash
# The uw-psm photos end to end (docs/RESULTS.md, "UW photometric-stereo photos"): lights and
# intensities from the chrome and grey balls, normals from the 5 inputs, fit, predict the other 7.
#   ps-relight   `--model lambertian` on robust photometric-stereo normals (`--normals-method
#                robust --refine-normals off`), and auto-on-ps: `auto` on that capture;
#   ps-ls        `--model lambertian` on least-squares normals; the last ratio is the default's
#                to the better of ps-relight and ps-ls;
#   default      `capture new` with its defaults (the folds choose the normals), then `auto`.
#
#   scripts/uw_bench.sh OUT [UW_DIR]      (UW_DIR: ../shared/data/uw-psm by default)
set -euo pipefail
out=$1; uw=${2:-../shared/data/uw-psm}
bin=${REFSHARE:-target/release/refshare}
mkdir -p "$out"
rms() { "$bin" eval --model "$1" --capture "$2" 2>/dev/null | sed -n 's/^relative RMS error over .*: \([0-9.]*\) .*/\1/p'; }
new() {
  rm -rf "$1"
  "$bin" capture new --photos "$uw/$2" --mirror-ball "$uw/chrome" --matte-ball "$uw/gray" --normals ps \
    --k 5 --seed 1 "${@:3}" --out "$1" > "$1.log" 2>&1
}
auto() { "$bin" fit --capture "$1" --out "$1.auto.rsm" --force > /dev/null 2>&1; rms "$1.auto.rsm" "$1"; }
printf '%-8s %10s %10s %6s %10s %6s %8s %6s\n' object ps-relight auto-on-ps ratio default ratio ps-ls /best
for obj in cat buddha; do
  ps="$out/uw-$obj-ps"; def="$out/uw-$obj-default"
  new "$ps" "$obj" --normals-method robust --refine-normals off
  new "$def" "$obj"
  ls="$out/uw-$obj-ls"
  new "$ls" "$obj" --normals-method least-squares --refine-normals off
  "$bin" fit --capture "$ps" --model lambertian --out "$ps.lambertian.rsm" --force > /dev/null 2>&1
  "$bin" fit --capture "$ls" --model lambertian --out "$ls.lambertian.rsm" --force > /dev/null 2>&1
  a=$(rms "$ps.lambertian.rsm" "$ps"); b=$(auto "$ps"); c=$(auto "$def")
  f=$(rms "$ls.lambertian.rsm" "$ls"); best=$(echo "if ($a < $f) $a else $f" | bc -l)
  printf '%-8s %10s %10s %6.3f %10s %6.3f %8s %6.3f\n' "$obj" "$a" "$b" "$(echo "$b / $a" | bc -l)" "$c" \
    "$(echo "$c / $a" | bc -l)" "$f" "$(echo "$c / $best" | bc -l)"
done
