#pragma once
// 8-bit pictures for people to look at: robust stretches and PNG output.

#include <filesystem>

#include "diastereo/core/image.hpp"

namespace diastereo::io {

// Maps the [low, high] percentiles of the finite values of each band linearly to [0, 255];
// NaN pixels become 0. Robust to outliers and any input range (11-bit, float heights...).
ImageU8 stretch_to_u8(const ImageF& image, double low_percent = 0.5, double high_percent = 99.5);

// PNG through GDAL, 1 (grey) or 3 (RGB) bands, written atomically.
void write_png(const std::filesystem::path& path, const ImageU8& image);

}  // namespace diastereo::io
