#!/usr/bin/env bash
# GDAL's conventions on every executable that writes rasters:
#   1. --of GTiff|COG, --co KEY=VALUE and -q are in each one's --help;
#   2. the chain rpc-rectify → sgm-match → triangulate → rasterize-dsm run with --of COG writes
#      Cloud Optimized GeoTIFFs that GDAL's own validator accepts;
#   3. DSMs are COGs by default: rasterize-dsm without --of, and `diastereo run`'s dsm.tif;
#   4. --of GTiff --co COMPRESS=LZW gives a plain tiled GeoTIFF in LZW, not a COG.
# GDAL's validator ships with python3-gdal (osgeo_utils.samples.validate_cloud_optimized_geotiff).
#   tests/e2e/raster_formats_test.sh BIN_DIR
set -euo pipefail
bin="$(cd "${1:?usage: raster_formats_test.sh BIN_DIR}" && pwd)"
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
python=/usr/bin/python3
validator=osgeo_utils.samples.validate_cloud_optimized_geotiff
"$python" -c "import $validator" 2> /dev/null ||
  fail "GDAL's COG validator is missing: install python3-gdal (scripts/setup.sh does)"
layout() {  # FILE → COG (written by GDAL's COG driver), or nothing for a plain GeoTIFF
  "$python" -c "from osgeo import gdal; import sys
print(gdal.Open(sys.argv[1]).GetMetadataItem('LAYOUT', 'IMAGE_STRUCTURE') or '')" "$1"
}
# FILE: written as a COG (the validator alone accepts a small tiled GeoTIFF too) and valid for
# GDAL's validator, which prints what is wrong.
is_cog() {
  [ "$(layout "$1")" = COG ] || fail "$1 was not written as a COG"
  "$python" -m "$validator" -q "$1" || fail "$1 is not a valid COG"
}
compression() {
  "$python" -c "from osgeo import gdal; import sys
print(gdal.Open(sys.argv[1]).GetMetadataItem('COMPRESSION', 'IMAGE_STRUCTURE') or '')" "$1"
}

for tool in rpc-rectify sgm-match triangulate rasterize-dsm eval-mae dsm-to-disparity \
  synth-scene monster-infer; do
  [ -x "$bin/$tool" ] || continue # monster-infer is not built without LibTorch
  help="$("$bin/$tool" --help)"
  for option in "--of" "--co" "-q,--quiet"; do
    grep -q -- "$option" <<< "$help" || fail "$tool --help has no $option"
  done
done
echo "every raster writer takes --of, --co and -q"

work="$(mktemp -d /tmp/diastereo-formats-test.XXXXXX)"
trap 'rm -rf "$work"' EXIT
"$bin/synth-scene" --preset synchronic --seed 1 -o "$work/scene" -q
"$bin/rpc-rectify" "$work/scene/left.tif" "$work/scene/right.tif" -o "$work/rect" \
  --alt-range -40 60 --of COG -q
is_cog "$work/rect/left.tif"
is_cog "$work/rect/right.tif"
"$bin/sgm-match" "$work/rect/rect.json" -o "$work/rect/disp.tif" --of COG -q
is_cog "$work/rect/disp.tif"
"$bin/triangulate" "$work/rect/disp.json" -o "$work/rect/height.tif" --of COG -q
is_cog "$work/rect/height.tif"
"$bin/rasterize-dsm" "$work/rect/cloud.ply" -o "$work/dsm.tif" --count "$work/count.tif" -q
is_cog "$work/dsm.tif"
is_cog "$work/count.tif"
echo "rpc-rectify, sgm-match, triangulate --of COG and rasterize-dsm by default: valid COGs"

"$bin/rasterize-dsm" "$work/rect/cloud.ply" -o "$work/plain.tif" --of GTiff --co COMPRESS=LZW -q
[ -z "$(layout "$work/plain.tif")" ] || fail "--of GTiff wrote a COG"
[ "$(compression "$work/plain.tif")" = LZW ] || fail "--co COMPRESS=LZW was not applied"
"$bin/rasterize-dsm" "$work/rect/cloud.ply" -o "$work/bad.tif" --of PNG -q 2> "$work/err" &&
  fail "--of PNG was accepted"
[ ! -e "$work/bad.tif" ] || fail "--of PNG left a file"
echo "--of GTiff --co COMPRESS=LZW: a plain LZW GeoTIFF; --of PNG refused"

cat > "$work/run.json" << J
{"images": ["$work/scene/left.tif", "$work/scene/right.tif"], "altitude_range": [-40, 60],
 "dsm": {"like": "$work/scene/gt_dsm.tif"}, "output": "$work/run"}
J
"$bin/diastereo" run "$work/run.json" -q
is_cog "$work/run/dsm.tif"
is_cog "$work/run/dsm_count.tif"
"$python" -c "import json, sys
d = json.load(open(sys.argv[1]))['dsm']
assert d['format'] == 'COG' and d['creation_options'] == [], d" "$work/run/config.resolved.json" ||
  fail "the resolved config does not name the DSM format"
echo "diastereo run: dsm.tif and dsm_count.tif are valid COGs"
echo "PASS"
