#include "draw.hpp"

#include <algorithm>

namespace diastereo::dsm::draw {

namespace {

// Rows top to bottom, bit 4 = leftmost column.
const std::array<std::uint8_t, 7>* glyph(char c) {
  static const std::array<std::uint8_t, 7> kDigits[10] = {
      {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}, {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},
      {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}, {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},
      {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}, {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},
      {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},
      {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}, {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}};
  static const std::array<std::uint8_t, 7> kMinus = {0, 0, 0, 0x1F, 0, 0, 0};
  static const std::array<std::uint8_t, 7> kDot = {0, 0, 0, 0, 0, 0x0C, 0x0C};
  static const std::array<std::uint8_t, 7> kM = {0, 0, 0x1A, 0x15, 0x15, 0x11, 0x11};
  static const std::array<std::uint8_t, 7> kK = {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12};
  if (c >= '0' && c <= '9') return &kDigits[c - '0'];
  if (c == '-') return &kMinus;
  if (c == '.') return &kDot;
  if (c == 'm') return &kM;
  if (c == 'k') return &kK;
  return nullptr;  // blank
}

void put(ImageU8& image, int x, int y, const Colour& colour) {
  if (x < 0 || y < 0 || x >= image.width() || y >= image.height()) return;
  for (int b = 0; b < 3; ++b) image(x, y, b) = colour[b];
}

}  // namespace

void fill_rect(ImageU8& image, int x, int y, int width, int height, Colour colour) {
  for (int j = std::max(0, y); j < std::min(image.height(), y + height); ++j)
    for (int i = std::max(0, x); i < std::min(image.width(), x + width); ++i)
      put(image, i, j, colour);
}

int text_width(const std::string& text, int scale) {
  return text.empty() ? 0 : static_cast<int>(text.size()) * 6 * scale - scale;
}

void text(ImageU8& image, int x, int y, const std::string& text, int scale, Colour colour) {
  for (std::size_t k = 0; k < text.size(); ++k) {
    const auto* rows = glyph(text[k]);
    if (!rows) continue;
    const int left = x + static_cast<int>(k) * 6 * scale;
    for (int r = 0; r < 7; ++r)
      for (int c = 0; c < 5; ++c)
        if ((*rows)[r] & (0x10 >> c))
          fill_rect(image, left + c * scale, y + r * scale, scale, scale, colour);
  }
}

}  // namespace diastereo::dsm::draw
