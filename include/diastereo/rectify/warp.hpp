#pragma once
// Resampling a source image onto a rectified canvas: out(p) = in(H⁻¹ p), reading only the
// source window the canvas needs.
//
// Float mode (classical matching): Keys bicubic (a = −0.5) at exact coordinates, float32, NaN
// outside the source and wherever a contributing source pixel is NaN.
// Paper mode (the MonSter network): what the paper's training data was made with (skimage
// warp, docs/design/rectification.md §3.4): bilinear, 0 outside, values truncated (not rounded) to
// 8 bit. A source that is not 8-bit is first stretched to [0, 255] between its 0.5 and 99.5
// percentiles (the paper divided by 255 whatever the type, F11, which clips 11-bit data).

#include <filesystem>
#include <string>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/homography.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/core/names.hpp"
#include "diastereo/mask/mask.hpp"

namespace diastereo::rectify {

enum class WarpMode { Float, Paper };
const NameTable<WarpMode>& warp_mode_names();  // float, paper

// `source_to_canvas` maps source pixel coordinates to canvas coordinates.
ImageF warp_image(const ImageF& source, const Homography& source_to_canvas, int width, int height,
                  WarpMode mode);

// Reads only the window of `path` that the canvas needs (all bands), blanks what `mask`
// excludes there, then warps it. Masked source pixels give NaN on the canvas in both modes (in
// paper mode wherever the bicubic support of a canvas pixel meets one: write_paper_rectified
// then writes them as its declared no data).
ImageF warp_file(const std::filesystem::path& path, const Homography& source_to_canvas, int width,
                 int height, WarpMode mode, const mask::ImageMask& mask = {});

}  // namespace diastereo::rectify
