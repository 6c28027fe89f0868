#!/usr/bin/env bash
# Usage: scripts/same_bytes.sh OLD_BINARY NEW_BINARY
# Renders a fixed set of scenes (the shared models beside the checkout, the
# bundled scenes, the 15-bunny scene of ~1 M triangles) with both binaries
# and reports every PNG that differs: a speed change must print
# "byte-identical". Keep the old binary first, e.g.
#   cp target/release/scanline /tmp/old-scanline
set -u
OUT=$(mktemp -d); mkdir -p $OUT/a $OUT/b
OLD=$(realpath "${1:?usage: same_bytes.sh OLD_BINARY NEW_BINARY}")
NEW=$(realpath "${2:?usage: same_bytes.sh OLD_BINARY NEW_BINARY}")
M=$(cd "$(dirname "$0")/.." && pwd); S=$M/../shared/models
[ -d "$S" ] || { echo "needs ../shared/models beside the checkout"; exit 2; }
# The 15-bunny scene of the flat/1M benchmark.
{ printf 'width = 1920\nheight = 1080\n[camera]\neye = [0, 0, 10]\ntarget = [0, 0, 0]\n'
  for y in -2.2 0 2.2; do for x in -4.4 -2.2 0 2.2 4.4; do
    printf '[[model]]\npath = "%s"\ntranslate = [%s, %s, 0]\n' "$S/stanford-bunny.obj" $x $y; done; done; } > $OUT/m.toml
cases=(
 "$S/stanford-bunny.obj --width 1920 --height 1080 --shading flat"
 "$S/stanford-bunny.obj --width 1920 --height 1080 --shading faceted"
 "$S/stanford-bunny.obj --width 1920 --height 1080 --shading gouraud"
 "$S/stanford-bunny.obj --width 1920 --height 1080 --shading phong"
 "$S/stanford-bunny.obj --width 640 --height 480 --shading flat --samples 2"
 "$S/stanford-bunny.obj --width 640 --height 480 --shading phong --samples 3"
 "$S/teapot.obj --width 800 --height 600 --shading phong"
 "$S/teapot.obj --width 800 --height 600 --shading flat --cull none"
 "$S/suzanne.obj --width 800 --height 600 --shading gouraud"
 "$S/spot.obj --width 800 --height 600 --shading faceted --threads 1"
 "$S/cow.obj --width 1024 --height 768 --shading flat --threads 1"
 "$S/fandisk.obj --width 1024 --height 768 --shading phong"
 "$M/scenes/cornell_box.toml"
 "$M/scenes/showcase.toml"
 "$M/scenes/terms.toml"
 "$M/scenes/showcase.toml --shading flat --samples 2"
 "$OUT/m.toml"
 "$OUT/m.toml --width 3840 --height 2160 --threads 1"
)
fail=0; i=0
for c in "${cases[@]}"; do
  i=$((i+1))
  (cd $M && $OLD render $c -o $OUT/a/$i.png >/dev/null 2>&1) || { echo "baseline failed: $c"; continue; }
  (cd $M && $NEW render $c -o $OUT/b/$i.png >/dev/null 2>&1) || { echo "NEW FAILED: $c"; fail=1; continue; }
  if ! cmp -s $OUT/a/$i.png $OUT/b/$i.png; then echo "DIFFERS: $c"; fail=1; fi
done
[ $fail = 0 ] && echo "all ${#cases[@]} cases byte-identical"
rm -rf $OUT
exit $fail
