#pragma once
// NumPy files, as the paper's training code reads them (docs/design/monster-contract.md §5.1):
// `.iio` = NPY v1.0, little-endian float32, C order, H × W × C; `.npz` = an uncompressed zip of
// NPY members (np.load reads stored archives). Written atomically.

#include <array>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "diastereo/core/image.hpp"

namespace diastereo::eval {

// The NPY bytes of a float32 array of `shape` (C order) holding `values`.
std::string npy_bytes_f32(const std::vector<float>& values, const std::vector<std::size_t>& shape);
std::string npy_bytes_f64(const std::vector<double>& values, const std::vector<std::size_t>& shape);

// A band-sequential image as H × W × bands (pixel-interleaved), float32.
void write_npy_image(const std::filesystem::path& path, const ImageF& image);

// {name → NPY bytes} as a stored (uncompressed) zip; names get ".npy" appended.
void write_npz(const std::filesystem::path& path,
               const std::vector<std::pair<std::string, std::string>>& members);

// An NPY file (v1–v3; (H, W) or (H, W, C); C or Fortran order; little-endian f4, f8, u1, u2, i2,
// i4) as a float image of C bands: the training layout's arrays read back. Error(Input) naming
// the file and what is wrong for anything else, a truncated file included; Error(Resource)
// beyond 2³¹ values.
ImageF read_npy_image(const std::filesystem::path& path);

// A 3×3 row-major float64 array's NPY bytes.
std::string npy_matrix3(const std::array<double, 9>& row_major);

}  // namespace diastereo::eval
