#!/usr/bin/env node
// Reads a LAS file with an independent reader (copc.js by Hobu, npm "copc", not diastereo's code)
// and compares it with the PLY of the same triangulation, read here by a few lines of its own:
// point count, every point's XYZ within 0.5 mm (+ rounding), RGB = the PLY's 8-bit colour × 257,
// the CRS (the WKT names the PLY's EPSG code, and its UTM zone), the extra bytes (epipolar_error
// equal to the PLY's float32 column, pair_index the expected value), the header bounds.
//
// usage: NODE_PATH=<dir>/node_modules node compare_las_ply.js LAS PLY PAIR_INDEX [INTENSITY_OUT]
// INTENSITY_OUT: the LAS intensities as little-endian uint16, in point order, for the caller to
// check against the image. Exit 0: they match; 1: a mismatch (each said on stderr); 77: the
// reader is not installed (tests/las/install_reader.sh).
'use strict';

const fs = require('fs');

let Las;
try {
  ({ Las } = require('copc'));
} catch (e) {
  console.error(`compare_las_ply: the copc reader is not installed (${e.message}); ` +
                'run tests/las/install_reader.sh');
  process.exit(77);
}

const [lasPath, plyPath, pairText, intensityOut] = process.argv.slice(2);
if (!lasPath || !plyPath || pairText === undefined) {
  console.error('usage: compare_las_ply.js LAS PLY PAIR_INDEX [INTENSITY_OUT]');
  process.exit(2);
}
const expectedPair = Number(pairText);

const failures = [];
function check(ok, message) {
  if (!ok) failures.push(message);
}

// Binary little-endian PLY, scalar vertex properties only (what triangulate writes).
function readPly(path) {
  const bytes = fs.readFileSync(path);
  const end = bytes.indexOf('end_header\n');
  if (end < 0) throw new Error(`${path}: no end_header`);
  const lines = bytes.subarray(0, end).toString('latin1').split('\n');
  const sizes = { double: 8, float: 4, uchar: 1, int: 4, uint: 4, short: 2, ushort: 2, char: 1 };
  let count = 0, epsg = 0;
  const props = [];
  for (const line of lines) {
    const words = line.trim().split(/\s+/);
    if (words[0] === 'format' && words[1] !== 'binary_little_endian')
      throw new Error(`${path}: not binary_little_endian`);
    if (words[0] === 'element' && words[1] === 'vertex') count = Number(words[2]);
    if (words[0] === 'comment' && words[1] === 'crs') epsg = Number(words[2].replace(/^EPSG:/i, ''));
    if (words[0] === 'property') props.push({ type: words[1], name: words[2] });
  }
  let stride = 0;
  for (const p of props) {
    p.offset = stride;
    stride += sizes[p.type];
  }
  const dv = new DataView(bytes.buffer, bytes.byteOffset + end + 'end_header\n'.length);
  const get = {
    double: (o) => dv.getFloat64(o, true),
    float: (o) => dv.getFloat32(o, true),
    uchar: (o) => dv.getUint8(o),
  };
  const columns = {};
  for (const p of props) {
    const column = new Float64Array(count);
    for (let i = 0; i < count; ++i) column[i] = get[p.type](i * stride + p.offset);
    columns[p.name] = column;
  }
  return { count, epsg, columns };
}

async function main() {
  const ply = readPly(plyPath);
  const file = fs.readFileSync(lasPath);
  const buffer = new Uint8Array(file.buffer, file.byteOffset, file.byteLength);
  const header = Las.Header.parse(buffer.subarray(0, 375));
  const getter = async (begin, end) => buffer.subarray(begin, end);
  const vlrs = await Las.Vlr.walk(getter, header);

  check(header.majorVersion === 1 && header.minorVersion === 4,
        `LAS version ${header.majorVersion}.${header.minorVersion}, expected 1.4`);
  check(header.pointDataRecordFormat === 7, `point format ${header.pointDataRecordFormat}, expected 7`);
  check((header.globalEncoding & 16) !== 0, 'the global encoding lacks the WKT bit');
  check(header.pointCount === ply.count, `${header.pointCount} LAS points, the PLY has ${ply.count}`);
  check(header.pointCountByReturn[0] === ply.count, 'not every point is counted as return 1');
  check(header.scale.every((s) => s === 0.001), `scale ${header.scale}, expected 0.001`);

  const wktVlr = Las.Vlr.find(vlrs, 'LASF_Projection', 2112);
  check(wktVlr !== undefined, 'no LASF_Projection/2112 WKT VLR');
  const wkt = wktVlr ? Buffer.from(buffer.subarray(wktVlr.contentOffset,
      wktVlr.contentOffset + wktVlr.contentLength)).toString('latin1').replace(/\0+$/, '') : '';
  // The CRS's own authority is the WKT's last AUTHORITY (the root's).
  const authorities = [...wkt.matchAll(/AUTHORITY\["EPSG","(\d+)"\]/g)].map((m) => Number(m[1]));
  const wktEpsg = authorities.length ? authorities[authorities.length - 1] : 0;
  check(ply.epsg > 0 && wktEpsg === ply.epsg, `WKT names EPSG:${wktEpsg}, the PLY EPSG:${ply.epsg}`);
  if (ply.epsg >= 32601 && ply.epsg <= 32760) {
    const zone = `UTM zone ${ply.epsg % 100}${ply.epsg < 32700 ? 'N' : 'S'}`;
    check(wkt.includes(zone), `the WKT does not name ${zone}`);
  }

  const ebVlr = Las.Vlr.find(vlrs, 'LASF_Spec', 4);
  check(ebVlr !== undefined, 'no LASF_Spec/4 Extra Bytes VLR');
  const eb = ebVlr ? Las.ExtraBytes.parse(buffer.subarray(ebVlr.contentOffset,
      ebVlr.contentOffset + ebVlr.contentLength)) : [];
  const error = eb.find((e) => e.name === 'epipolar_error');
  const pair = eb.find((e) => e.name === 'pair_index');
  check(error && error.type === 'float' && error.length === 4, 'no float32 epipolar_error');
  check(pair && pair.type === 'unsigned' && pair.length === 2, 'no uint16 pair_index');

  const points = buffer.subarray(header.pointDataOffset,
      header.pointDataOffset + header.pointCount * header.pointDataRecordLength);
  const view = Las.View.create(points, header, eb);
  const get = {};
  for (const name of ['X', 'Y', 'Z', 'Red', 'Green', 'Blue', 'Intensity', 'ReturnNumber',
                      'NumberOfReturns', 'epipolar_error', 'pair_index'])
    get[name] = view.getter(name);
  const n = Math.min(view.pointCount, ply.count);
  const worst = [0, 0, 0];
  const low = [Infinity, Infinity, Infinity], high = [-Infinity, -Infinity, -Infinity];
  let colourMismatches = 0, errorMismatches = 0, pairMismatches = 0, returnMismatches = 0;
  const intensity = new Uint16Array(n);
  const hasRgb = 'red' in ply.columns;
  const axes = [['X', 'x'], ['Y', 'y'], ['Z', 'z']];
  for (let i = 0; i < n; ++i) {
    axes.forEach(([las, p], c) => {
      const v = get[las](i);
      worst[c] = Math.max(worst[c], Math.abs(v - ply.columns[p][i]));
      low[c] = Math.min(low[c], v);
      high[c] = Math.max(high[c], v);
    });
    if (hasRgb && (get.Red(i) !== 257 * ply.columns.red[i] ||
                   get.Green(i) !== 257 * ply.columns.green[i] ||
                   get.Blue(i) !== 257 * ply.columns.blue[i]))
      ++colourMismatches;
    if (error && get.epipolar_error(i) !== ply.columns.epipolar_error[i]) ++errorMismatches;
    if (pair && get.pair_index(i) !== expectedPair) ++pairMismatches;
    if (get.ReturnNumber(i) !== 1 || get.NumberOfReturns(i) !== 1) ++returnMismatches;
    intensity[i] = get.Intensity(i);
  }
  // 0.5 mm of rounding to the millimetre, and the doubles' own error at UTM magnitudes.
  const tolerance = 0.0005 + 1e-6;
  axes.forEach(([las], c) => check(worst[c] <= tolerance,
                                   `${las} differs from the PLY by up to ${worst[c]} m`));
  axes.forEach(([las], c) => check(Math.abs(header.min[c] - low[c]) < 1e-6 &&
                                   Math.abs(header.max[c] - high[c]) < 1e-6,
                                   `header bounds of ${las} [${header.min[c]}, ${header.max[c]}] ` +
                                   `are not the points' [${low[c]}, ${high[c]}]`));
  check(hasRgb, 'the PLY has no colours to compare');
  check(colourMismatches === 0, `${colourMismatches} points whose RGB is not the PLY's × 257`);
  check(errorMismatches === 0, `${errorMismatches} points whose epipolar_error is not the PLY's`);
  check(pairMismatches === 0, `${pairMismatches} points whose pair_index is not ${expectedPair}`);
  check(returnMismatches === 0, `${returnMismatches} points that are not return 1 of 1`);
  if (intensityOut) fs.writeFileSync(intensityOut, Buffer.from(intensity.buffer));

  console.log(JSON.stringify({ points: header.pointCount, epsg: wktEpsg,
                               max_abs_difference_m: worst, extra_bytes: eb.map((e) => e.name) }));
  for (const f of failures) console.error(`FAIL: ${f}`);
  process.exit(failures.length ? 1 : 0);
}

main().catch((e) => {
  console.error(`compare_las_ply: ${e.stack || e}`);
  process.exit(1);
});
