#!/usr/bin/env bash
# The bad-input matrix (docs/reliability.md): each case runs one executable as a user would and
# checks three things:
#   - the documented exit code;
#   - exactly one `error:` line on stderr, saying what is wrong (the expected words);
#   - no file at the final output path.
#   tests/e2e/bad_input_test.sh BIN_DIR DATA_DIR
# DATA_DIR is ../shared/data. Exit 77 (CTest skip) when it or gdal_translate is absent.
set -uo pipefail
bin="$(cd "${1:?usage: bad_input_test.sh BIN_DIR DATA_DIR}" && pwd)"
data="${2:?usage: bad_input_test.sh BIN_DIR DATA_DIR}/pleiades_pair"
[ -d "$data" ] && data="$(cd "$data" && pwd)"  # the cases run in a scratch folder
[ -f "$data/img_01.tif" ] || { echo "SKIP: $data/img_01.tif not found (DIASTEREO_TEST_DATA)"; exit 77; }
command -v gdal_translate > /dev/null || { echo "SKIP: gdal_translate not installed"; exit 77; }
work="$(mktemp -d /tmp/diastereo-bad-input.XXXXXX)"
trap 'rm -rf "$work"' EXIT
cd "$work"
img1="$data/img_01.tif" img2="$data/img_02.tif"
head -c 100000 "$img1" > truncated.tif
python3 -c "import random; random.seed(5); open('garbled.tif','wb').write(bytes(random.getrandbits(8) for _ in range(5000)))"
gdal_translate -q -b 1 -b 1 -b 1 -b 1 "$img1" four_bands.tif
gdal_translate -q -scale 0 65535 0 0 "$img1" constant.tif
echo "ply but not really" > not_a_model.pt
# img_02 with its RPC's latitude and longitude scales swapped; img_01 as uint8 and float32; a
# float32 img_01 that is NaN (its nodata) everywhere. (Debian's Python: it has GDAL's bindings.)
/usr/bin/python3 - "$img1" "$img2" << 'PY'
import sys
from osgeo import gdal
gdal.UseExceptions()
img1, img2 = sys.argv[1:]
ds = gdal.Translate("swapped_scales.tif", img2)
rpc = ds.GetMetadata("RPC")
rpc["LAT_SCALE"], rpc["LONG_SCALE"] = rpc["LONG_SCALE"], rpc["LAT_SCALE"]
ds.SetMetadata(rpc, "RPC")
ds = None
for name, path in (("1", img1), ("2", img2)):
    gdal.Translate(f"u8_{name}.tif", path, outputType=gdal.GDT_Byte, scaleParams=[[0, 2000, 0, 255]])
    gdal.Translate(f"f32_{name}.tif", path, outputType=gdal.GDT_Float32)
# DEMs for the reference-DEM cases: one far from the images (lon 0, lat 0), one in a CRS of
# Mars (PROJ has no way there from the Earth's longitude/latitude).
import numpy
for name, srs in (("far_dem.tif", "EPSG:4326"), ("mars_dem.tif", "IAU_2015:49900")):
    d = gdal.GetDriverByName("GTiff").Create(name, 10, 10, 1, gdal.GDT_Float32)
    d.SetGeoTransform((0, 0.01, 0, 0.1, 0, -0.01))
    d.SetProjection(srs)
    d.GetRasterBand(1).WriteArray(numpy.full((10, 10), 5.0, numpy.float32))
    d = None
ds = gdal.Translate("nan.tif", img1, outputType=gdal.GDT_Float32, noData="nan")
band = ds.GetRasterBand(1)
band.Fill(float("nan"))
ds = None
PY
failures=0 cases=0
# check NAME EXPECTED_EXIT "WORDS" OUTPUT_PATH -- COMMAND...
check() {
  local name="$1" code="$2" words="$3" output="$4"
  shift 5
  cases=$((cases + 1))
  "$@" > stdout.txt 2> stderr.txt
  local rc=$? errors
  errors=$(grep -ac "^error:" stderr.txt)
  local problem=""
  [ "$rc" = "$code" ] || problem="exit $rc, expected $code"
  [ "$errors" = 1 ] || problem="$problem; $errors error lines"
  grep -aq -- "$words" stderr.txt || problem="$problem; no \"$words\" in the error"
  [ -e "$output" ] && problem="$problem; $output exists"
  if [ -n "$problem" ]; then
    echo "FAIL $name: $problem"; sed 's/^/    /' stderr.txt
    failures=$((failures + 1))
  else
    echo "ok   $name: $(grep -a "^error:" stderr.txt | cut -c1-150)"
  fi
}
configs=0
# config_case NAME EXIT WORDS 'JSON MEMBERS' [OUTPUT]: `diastereo run` on {MEMBERS, "output"}.
config_case() {
  configs=$((configs + 1))
  local out="${5:-$work/o$configs}"
  echo "{$4, \"output\": \"$out\"}" > "config$configs.json"
  check "diastereo $1" "$2" "$3" "$out/dsm.tif" -- "$bin/diastereo" run "config$configs.json" --quiet
}
pair="\"images\": [\"$img1\", \"$img2\"]"
roi='"roi": {"x": 150, "y": 150, "w": 300, "h": 300}'

check "rpc-info truncated TIFF" 3 "truncated.tif" none -- "$bin/rpc-info" truncated.tif
check "rpc-info garbled bytes" 3 "unsupported RPC format" none -- "$bin/rpc-info" garbled.tif
check "rpc-rectify truncated TIFF" 3 "cannot open it as a raster" r1/rect.json -- \
  "$bin/rpc-rectify" truncated.tif "$img2" -o r1 --quiet
check "rpc-rectify 4-band image" 3 "4 bands" r2/rect.json -- \
  "$bin/rpc-rectify" four_bands.tif "$img2" -o r2 --quiet
check "rpc-rectify constant image" 3 "constant image" r3/rect.json -- \
  "$bin/rpc-rectify" constant.tif "$img2" -o r3 --quiet
check "rpc-rectify ROI outside the image" 3 "ROI" r4/rect.json -- \
  "$bin/rpc-rectify" "$img1" "$img2" -o r4 --roi 5000 5000 100 100 --quiet
check "synth-scene --view-bias of a view that is not there" 2 "expected VIEW,A,B" vb/scene.json -- \
  "$bin/synth-scene" --preset synchronic --view-bias 7,0.5,0 -o vb --quiet
check "synth-scene --view-bias not numbers" 2 "expected VIEW,A,B" vb/scene.json -- \
  "$bin/synth-scene" --preset synchronic --view-bias 1,half,0 -o vb --quiet
check "synth-scene --view-bias-epipolar against itself" 2 "another view" vb/scene.json -- \
  "$bin/synth-scene" --preset synchronic --view-bias-epipolar 1,1,0.8 -o vb --quiet
config_case "DEM that does not cover the ROI" 3 "does not cover" \
  "$pair, $roi, \"dem\": \"$work/far_dem.tif\", \"dem_vertical\": \"egm96\""
config_case "DEM in a CRS PROJ cannot reach" 3 "mars_dem.tif" \
  "$pair, $roi, \"dem\": \"$work/mars_dem.tif\""
config_case "DEM without georeferencing" 3 "georeferencing" \
  "$pair, $roi, \"dem\": \"$img1\""
config_case "unknown dem_vertical" 3 "/dem_vertical: expected ellipsoid, egm96, egm2008" \
  "$pair, $roi, \"dem\": \"$work/far_dem.tif\", \"dem_vertical\": \"egm84\""
if [ ! -e /usr/share/proj/egm08_25.gtx ] && [ ! -e /usr/share/proj/us_nga_egm08_25.tif ]; then
  config_case "geoid grid not installed" 3 "egm08_25.gtx" \
    "$pair, $roi, \"dem\": \"$work/far_dem.tif\", \"dem_vertical\": \"egm2008\""
fi
check "rpc-rectify DEM that does not cover" 3 "does not cover" rd/rect.json -- \
  "$bin/rpc-rectify" "$img1" "$img2" -o rd --roi 150 150 300 300 --dem far_dem.tif \
  --dem-vertical egm96 --quiet
config_case "identical images" 3 "identical images" "\"images\": [\"$img1\", \"$img1\"], $roi"
config_case "ROI outside the image" 3 "does not overlap" \
  "$pair, \"roi\": {\"x\": 5000, \"y\": 150, \"w\": 300, \"h\": 300}"
config_case "ROI of 20 px" 3 "at least 32 px" "$pair, \"roi\": {\"x\": 150, \"y\": 150, \"w\": 20, \"h\": 20}"
config_case "altitude range of ±10 km" 3 "/altitude_range must be within" \
  "$pair, $roi, \"altitude_range\": [-10000, 10000]"
config_case "tiles.size 16" 3 "/tiles/size must be at least 64" "$pair, \"tiles\": {\"size\": 16}"
config_case "unknown key" 3 "unknown key /dsm/resolutoin" "$pair, \"dsm\": {\"resolutoin\": 1}"
config_case "wrong type" 3 "/dsm/resolution must be a number" "$pair, \"dsm\": {\"resolution\": \"fine\"}"
config_case "constant image" 3 "constant image" "\"images\": [\"$work/constant.tif\", \"$img2\"], $roi"
config_case "output folder impossible" 1 "/output: cannot create the folder" "$pair, $roi" \
  /proc/diastereo-out
check "rasterize-dsm input is not a PLY" 3 "not a PLY file" x.tif -- \
  "$bin/rasterize-dsm" "$img1" -o x.tif --quiet
check "eval-mae prediction is garbled" 3 "garbled.tif" report.json -- \
  "$bin/eval-mae" --pred garbled.tif --gt "$data/s2p_dsm.tif" -o report.json --quiet
# A rectified pair for the matchers' cases.
"$bin/rpc-rectify" "$img1" "$img2" -o rect --roi 150 150 200 200 --quiet
check "sgm-match rect.json garbled" 3 "garbled.tif" d1.tif -- \
  "$bin/sgm-match" garbled.tif -o d1.tif --quiet
left_before=$(sha256sum < rect/left.tif)
check "sgm-match output = input" 2 "would overwrite the input" rect/left.conf.tif -- \
  "$bin/sgm-match" rect/rect.json -o rect/left.tif --quiet
[ "$(sha256sum < rect/left.tif)" = "$left_before" ] || {
  echo "FAIL sgm-match output = input: rect/left.tif was modified"; failures=$((failures + 1)); }
# Only where monster-infer is built with LibTorch (not in the sanitizer build).
if ! "$bin/monster-infer" --version 2> /dev/null | grep -q "LibTorch none" && [ -f rect/rect.json ]; then
  check "monster-infer model is not TorchScript" 3 "not_a_model.pt" d2.tif -- \
    "$bin/monster-infer" rect/rect.json --model not_a_model.pt -o d2.tif --quiet
fi
config_case "swapped lon/lat scales of an RPC" 3 "or an RPC is wrong" \
  "\"images\": [\"$img1\", \"$work/swapped_scales.tif\"], $roi"
config_case "a pair with no overlap (another place's RPC)" 3 "do not overlap there" \
  "\"images\": [\"$img1\", {\"image\": \"$img2\", \"rpc\": \"$data/../rpc/JAX_068_001_RGB.json\"}], $roi"
config_case "NaN-flooded image" 3 "no pixel with data" "\"images\": [\"$work/nan.tif\", \"$img2\"], $roi"

# Every pixel type a user's images come in: uint16 (the Pléiades files), uint8 and float32
# copies. Each must run (exit 0); float32 holds the same values, so the DSM must be the same
# heights; uint8 loses precision (values scaled from 12 bits), so only close.
types_ok=1
for t in u16 u8 f32; do
  case $t in
    u16) images="\"$img1\", \"$img2\"" ;;
    *) images="\"$work/${t}_1.tif\", \"$work/${t}_2.tif\"" ;;
  esac
  echo "{\"images\": [$images], $roi, \"dsm\": {\"like\": \"$data/s2p_dsm.tif\"}, \"output\": \"$work/type_$t\"}" > "type_$t.json"
  "$bin/diastereo" run "type_$t.json" --quiet 2> "type_$t.err" || {
    echo "FAIL $t images: exit $?: $(cat "type_$t.err")"; types_ok=0; }
done
mae_against_u16() {  # TYPE
  "$bin/dsm_compare" "type_$1/dsm.tif" type_u16/dsm.tif 2>&1 | sed -n 's/.*mae \([0-9.]*\).*/\1/p'
}
if [ ! -x "$bin/dsm_compare" ]; then  # a build without the bench tools (the sanitizer build)
  echo "skip pixel types' DSM comparison: $bin/dsm_compare is not built"
elif [ $types_ok = 1 ]; then
  f32=$(mae_against_u16 f32) u8=$(mae_against_u16 u8)
  if awk -v a="$f32" -v b="$u8" 'BEGIN { exit !(a == 0 && b > 0 && b < 0.35) }'; then
    echo "ok   uint16, uint8 and float32 images: float32 DSM = uint16 DSM, uint8 within MAE $u8 m"
  else
    echo "FAIL pixel types: MAE against the uint16 DSM: float32 $f32 m (expected 0), uint8 $u8 m (expected < 0.35)"
    types_ok=0
  fi
fi
cases=$((cases + 1))
[ $types_ok = 1 ] || failures=$((failures + 1))

# Unwritable outputs: a read-only file system and a full disk (1 MiB tmpfs). Root (CI) can
# write anywhere but can mount; a user cannot mount but is refused a folder without write
# permission. Where neither works the cases are skipped and say so.
mkdir -p readonly full
if mount -t tmpfs -o size=1m,ro tmpfs readonly 2> /dev/null; then
  mounted_ro=1
elif [ "$(id -u)" -ne 0 ]; then
  chmod 555 readonly && mounted_ro=0
else
  mounted_ro=""
fi
if [ -n "$mounted_ro" ]; then
  check "rpc-rectify output on a read-only folder" 1 "cannot create the output folder" \
    readonly/rect/rect.json -- "$bin/rpc-rectify" "$img1" "$img2" -o readonly/rect --quiet
  check "rasterize-dsm output on a read-only folder" 1 "readonly/dsm.tif" readonly/dsm.tif -- \
    "$bin/rasterize-dsm" "$(find type_u16/pairs -name cloud.ply | head -n 1)" -o readonly/dsm.tif \
    --quiet
  config_case "output on a read-only folder" 1 "/output: cannot create the folder" "$pair, $roi" \
    "$work/readonly/run"
  [ "$mounted_ro" = 1 ] && umount readonly
else
  echo "skip read-only folder cases: running as root without the right to mount"
fi
if mount -t tmpfs -o size=1m tmpfs full 2> /dev/null; then
  # Uncompressed float32 700 × 700 rectified images do not fit in 1 MiB.
  check "rpc-rectify on a full disk" 4 "the disk is full" full/rect/left.tif -- \
    "$bin/rpc-rectify" "$img1" "$img2" -o full/rect --roi 100 100 700 700 --co COMPRESS=NONE --quiet
  [ -z "$(find full -name '*.tmp*')" ] || {
    echo "FAIL rpc-rectify on a full disk: temporary files left: $(find full -name '*.tmp*')"
    failures=$((failures + 1)); }
  rm -rf full/*
  config_case "output on a full disk" 4 "the disk is full" \
    "$pair, \"roi\": {\"x\": 100, \"y\": 100, \"w\": 700, \"h\": 700}" "$work/full/run"
  umount full
else
  echo "skip full-disk cases: cannot mount a tmpfs here (not root)"
fi

echo "$((cases - failures)) of $cases cases pass"
[ "$failures" = 0 ]
