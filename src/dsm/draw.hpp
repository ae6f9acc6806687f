#pragma once
// Tiny drawing helpers for the quicklook: rectangles and a 5×7 bitmap font (digits, '-', '.',
// 'm', 'k', ' '), so labels need no font library.

#include <array>
#include <cstdint>
#include <string>

#include "diastereo/core/image.hpp"

namespace diastereo::dsm::draw {

using Colour = std::array<std::uint8_t, 3>;

void fill_rect(ImageU8& image, int x, int y, int width, int height, Colour colour);
// Text with its top-left corner at (x, y), each font pixel drawn as scale × scale.
void text(ImageU8& image, int x, int y, const std::string& text, int scale, Colour colour);
int text_width(const std::string& text, int scale);
inline int text_height(int scale) {
  return 7 * scale;
}

}  // namespace diastereo::dsm::draw
