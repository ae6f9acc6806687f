"""What the learned-path parity tests share (tests/stereo_net/monster_parity.py,
tests/match_net/lightglue_parity.py, bench/monster_cpu_bench.py): the exit codes ctest reads,
the folders of the upstream sources and of the test data, running a tool, reading a raster."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

SKIP = 77  # ctest's SKIP_RETURN_CODE for these tests
ROOT = Path(__file__).resolve().parents[2]


def fail(message: str) -> None:
    print(f"FAIL: {message}", file=sys.stderr)
    sys.exit(1)


def skip(message: str) -> None:
    print(f"SKIPPED: {message}", file=sys.stderr)
    sys.exit(SKIP)


def third_party(variable: str, folder: str, marker: str) -> Path:
    """`variable`, else `folder` under CMake's DIASTEREO_THIRD_PARTY (../shared/third_party);
    skips with a message when `marker` is not inside."""
    default = Path(os.environ.get("DIASTEREO_DEFAULT_THIRD_PARTY",
                                  ROOT.parent / "shared" / "third_party")) / folder
    path = Path(os.environ.get(variable, default))
    if not (path / marker).exists():
        skip(f"no {folder} sources at {path} (set {variable}); the real-architecture tests "
             "need them")
    return path


def test_data() -> Path:
    """The real test data (DIASTEREO_TEST_DATA, else CMake's default, ../shared/data)."""
    default = os.environ.get("DIASTEREO_DEFAULT_TEST_DATA", ROOT.parent / "shared" / "data")
    path = Path(os.environ.get("DIASTEREO_TEST_DATA", default))
    if not (path / "pleiades_pair" / "img_01.tif").is_file():
        skip(f"no Pléiades pair under {path} (set DIASTEREO_TEST_DATA)")
    return path


def run(command, cwd=None, expect=0):
    result = subprocess.run([str(c) for c in command], cwd=cwd, capture_output=True, text=True)
    if result.returncode != expect:
        fail(f"{' '.join(map(str, command))} exited {result.returncode} (expected {expect}):\n"
             f"{result.stderr[-3000:]}")
    return result


def read_float_raster(path: Path, bands_last=True):
    """A GeoTIFF through gdal_translate to raw float32 (no GDAL Python binding in Debian's
    python3 here)."""
    import numpy as np
    with tempfile.TemporaryDirectory() as scratch:
        raw = Path(scratch) / "image.raw"
        run(["gdal_translate", "-q", "-ot", "Float32", "-of", "ENVI", "-co", "INTERLEAVE=BSQ",
             path, raw])
        header = (Path(scratch) / "image.hdr").read_text()
        fields = dict(line.split("=", 1) for line in header.splitlines() if "=" in line)
        width, height = int(fields["samples "]), int(fields["lines   "])
        bands = int(fields["bands   "])
        byte_order = int(fields.get("byte order ", "0"))
        values = np.fromfile(raw, dtype=">f4" if byte_order else "<f4").astype(np.float32)
    values = values.reshape(bands, height, width)
    return values.transpose(1, 2, 0) if bands_last else values
