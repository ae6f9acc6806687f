// Reading NPY files (the MonSter training layout's L/, R/, disparity/ arrays) back into images.
// The header is a Python dict literal; it is parsed strictly for the three keys NumPy writes,
// because the files come from other tools and a misread shape would silently scramble pixels.
// No std::regex: its recursive matcher can exhaust the stack on long hostile headers.

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string_view>

#include "diastereo/core/error.hpp"
#include "diastereo/eval/npy.hpp"
#include "diastereo/io/file.hpp"

namespace diastereo::eval {

namespace {

// Beyond these an array is refused as a resource error before anything is allocated.
constexpr std::size_t kMaxPixels = std::size_t{1} << 31;  // values of all bands
constexpr std::size_t kMaxSide = std::size_t{1} << 30;

struct NpyHeader {
  std::string descr;
  bool fortran_order = false;
  std::vector<std::size_t> shape;
  std::size_t data_offset = 0;
};

[[noreturn]] void refuse(const std::filesystem::path& path, const std::string& what) {
  throw_input_error(path.string(), ": not a NPY array diastereo reads (", what,
                    "); expected NPY v1–v3, C or Fortran order, shape (H, W) or (H, W, C), "
                    "dtype <f4, <f8, |u1, <u2, <i2 or <i4");
}

std::size_t little_endian(const std::string& bytes, std::size_t at, int count) {
  std::size_t v = 0;
  for (int i = count - 1; i >= 0; --i) v = v * 256 + static_cast<unsigned char>(bytes[at + i]);
  return v;
}

// What follows `'key':` in the header dict (spaces skipped), or refuses.
std::string_view value_of(const std::filesystem::path& path, std::string_view dict,
                          std::string_view key) {
  const std::string quoted = "'" + std::string(key) + "'";
  std::size_t at = dict.find(quoted);
  if (at == std::string_view::npos) refuse(path, "no " + quoted + " in the header");
  at = dict.find_first_not_of(' ', at + quoted.size());
  if (at == std::string_view::npos || dict[at] != ':') refuse(path, "no value for " + quoted);
  at = dict.find_first_not_of(' ', at + 1);
  if (at == std::string_view::npos) refuse(path, "no value for " + quoted);
  return dict.substr(at);
}

std::vector<std::size_t> parse_shape(const std::filesystem::path& path, std::string_view text) {
  if (text.empty() || text[0] != '(') refuse(path, "a shape that is not a tuple");
  const std::size_t close = text.find(')');
  if (close == std::string_view::npos) refuse(path, "an unterminated shape");
  std::vector<std::size_t> shape;
  std::string_view rest = text.substr(1, close - 1);
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    std::string_view item = rest.substr(0, comma);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (item.empty() && comma == std::string_view::npos) break;  // "(3, 4, )"
    if (item.empty() || item.size() > 12 ||
        !std::all_of(item.begin(), item.end(), [](char c) { return c >= '0' && c <= '9'; }))
      refuse(path, "a shape item \"" + std::string(item) + "\"");
    shape.push_back(std::stoull(std::string(item)));
    if (shape.size() > 8) refuse(path, "more than 8 dimensions");
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  return shape;
}

NpyHeader parse_header(const std::filesystem::path& path, const std::string& bytes) {
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0) refuse(path, "no NPY magic");
  const int major = static_cast<unsigned char>(bytes[6]);
  if (major < 1 || major > 3) refuse(path, "version " + std::to_string(major));
  const int length_bytes = major == 1 ? 2 : 4;
  const std::size_t start = 8 + length_bytes;
  if (bytes.size() < start) refuse(path, "truncated header");
  const std::size_t length = little_endian(bytes, 8, length_bytes);
  // NumPy itself refuses headers above 10 000 bytes (max_header_size) unless told otherwise.
  if (length > 10000) refuse(path, "a header of " + std::to_string(length) + " bytes");
  if (length > bytes.size() - start) refuse(path, "truncated header");
  const std::string_view dict(bytes.data() + start, length);
  NpyHeader h;
  const std::string_view descr = value_of(path, dict, "descr");
  const std::size_t end = descr.find('\'', 1);
  if (descr[0] != '\'' || end == std::string_view::npos || end < 3)
    refuse(path, "a 'descr' that is not a dtype string");
  h.descr = std::string(descr.substr(1, end - 1));
  const std::string_view order = value_of(path, dict, "fortran_order");
  if (order.starts_with("True"))
    h.fortran_order = true;
  else if (!order.starts_with("False"))
    refuse(path, "a 'fortran_order' that is not True or False");
  h.shape = parse_shape(path, value_of(path, dict, "shape"));
  h.data_offset = start + length;
  return h;
}

template <class T>
double value_at(const std::string& bytes, std::size_t offset) {
  T v;
  std::memcpy(&v, bytes.data() + offset, sizeof v);  // x86: the file's little-endian order
  return static_cast<double>(v);
}

// The reader of one element of `descr`, and its size; refuses big-endian and other types.
std::pair<double (*)(const std::string&, std::size_t), std::size_t> element_reader(
    const std::filesystem::path& path, const std::string& descr) {
  const char order = descr[0];
  const std::string type = descr.substr(1);
  if (order != '<' && order != '>' && order != '|' && order != '=') refuse(path, "dtype " + descr);
  if (type != "u1" && order == '>') refuse(path, "big-endian dtype " + descr);
  if (type == "f4") return {value_at<float>, 4};
  if (type == "f8") return {value_at<double>, 8};
  if (type == "u1") return {value_at<std::uint8_t>, 1};
  if (type == "u2") return {value_at<std::uint16_t>, 2};
  if (type == "i2") return {value_at<std::int16_t>, 2};
  if (type == "i4") return {value_at<std::int32_t>, 4};
  refuse(path, "dtype " + descr);
}

}  // namespace

ImageF read_npy_image(const std::filesystem::path& path) {
  const std::string bytes = io::read_file(path);
  const NpyHeader h = parse_header(path, bytes);
  if (h.shape.size() != 2 && h.shape.size() != 3)
    refuse(path, std::to_string(h.shape.size()) + " dimensions");
  const std::size_t height = h.shape[0], width = h.shape[1];
  const std::size_t bands = h.shape.size() == 3 ? h.shape[2] : 1;
  if (width == 0 || height == 0 || bands == 0) refuse(path, "an empty array");
  if (width > kMaxSide || height > kMaxSide || bands > 64 || width * height > kMaxPixels / bands)
    throw_resource_error(path.string(), ": a ", height, " × ", width, " × ", bands,
                         " array is beyond what diastereo reads at once");
  const auto [read, size] = element_reader(path, h.descr);
  const std::size_t count = width * height * bands;
  if ((bytes.size() - h.data_offset) / size < count)
    refuse(path, "the data holds fewer than the " + std::to_string(count) + " values of its shape");
  ImageF image(static_cast<int>(width), static_cast<int>(height), static_cast<int>(bands));
  for (std::size_t y = 0; y < height; ++y)
    for (std::size_t x = 0; x < width; ++x)
      for (std::size_t b = 0; b < bands; ++b) {
        // C order: the last index runs fastest; Fortran order: the first.
        const std::size_t index =
            h.fortran_order ? y + height * (x + width * b) : (y * width + x) * bands + b;
        image.band_data(static_cast<int>(b))[y * width + x] =
            static_cast<float>(read(bytes, h.data_offset + index * size));
      }
  return image;
}

}  // namespace diastereo::eval
