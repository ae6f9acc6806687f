#include "diastereo/eval/npy.hpp"

#include <cstdint>
#include <cstring>

#include "diastereo/io/atomic_file.hpp"

namespace diastereo::eval {

namespace {

std::string npy_header(const char* descr, const std::vector<std::size_t>& shape) {
  std::string s = "(";
  for (std::size_t d : shape) s += std::to_string(d) + ", ";
  s.pop_back();  // "(1," for one dimension, as numpy writes it
  if (shape.size() > 1) s.pop_back();
  s += ")";
  std::string dict =
      std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': " + s + ", }";
  // Magic (6) + version (2) + length (2) + dict + padding + '\n' is a multiple of 64.
  const std::size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(dict.size() & 0xff);
  out += static_cast<char>(dict.size() >> 8);
  return out + dict;
}

template <class T>
std::string npy_bytes(const char* descr, const std::vector<T>& values,
                      const std::vector<std::size_t>& shape) {
  std::string out = npy_header(descr, shape);
  const std::size_t start = out.size();
  out.resize(start + values.size() * sizeof(T));
  std::memcpy(out.data() + start, values.data(), values.size() * sizeof(T));  // x86: little-endian
  return out;
}

std::uint32_t crc32(const std::string& data) {
  std::uint32_t table[256];
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  std::uint32_t crc = 0xFFFFFFFFu;
  for (unsigned char b : data) crc = table[(crc ^ b) & 0xff] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

void put16(std::string& s, std::uint32_t v) {
  s += static_cast<char>(v & 0xff), s += static_cast<char>((v >> 8) & 0xff);
}
void put32(std::string& s, std::uint32_t v) {
  put16(s, v & 0xffff), put16(s, v >> 16);
}

}  // namespace

std::string npy_bytes_f32(const std::vector<float>& values, const std::vector<std::size_t>& shape) {
  return npy_bytes("<f4", values, shape);
}
std::string npy_bytes_f64(const std::vector<double>& values,
                          const std::vector<std::size_t>& shape) {
  return npy_bytes("<f8", values, shape);
}

std::string npy_matrix3(const std::array<double, 9>& m) {
  return npy_bytes_f64(std::vector<double>(m.begin(), m.end()), {3, 3});
}

void write_npy_image(const std::filesystem::path& path, const ImageF& image) {
  const std::size_t w = image.width(), h = image.height(), c = image.bands();
  std::vector<float> interleaved(w * h * c);
  for (std::size_t b = 0; b < c; ++b)
    for (std::size_t i = 0; i < w * h; ++i) interleaved[i * c + b] = image.band_data(int(b))[i];
  io::write_file_atomically(path, npy_bytes_f32(interleaved, {h, w, c}));
}

void write_npz(const std::filesystem::path& path,
               const std::vector<std::pair<std::string, std::string>>& members) {
  std::string zip, central;
  for (const auto& member : members) {
    // Named copies, not structured bindings: lambdas capture those only from C++20 on clang 16.
    const std::string& data = member.second;
    const std::string name = member.first + ".npy";
    const std::uint32_t crc = crc32(data), offset = static_cast<std::uint32_t>(zip.size());
    const auto common = [&](std::string& s) {
      put16(s, 20), put16(s, 0), put16(s, 0);  // version needed, flags, method: stored
      put16(s, 0), put16(s, 0x21);             // time, date (1980-01-01)
      put32(s, crc), put32(s, static_cast<std::uint32_t>(data.size())),
          put32(s, static_cast<std::uint32_t>(data.size()));
      put16(s, static_cast<std::uint32_t>(name.size())), put16(s, 0);  // name, extra lengths
    };
    put32(zip, 0x04034b50);
    common(zip);
    zip += name + data;
    put32(central, 0x02014b50);
    put16(central, 20);  // version made by
    common(central);
    put16(central, 0), put16(central, 0), put16(central, 0);  // comment, disk, internal attrs
    put32(central, 0), put32(central, offset);
    central += name;
  }
  const std::uint32_t central_offset = static_cast<std::uint32_t>(zip.size());
  zip += central;
  put32(zip, 0x06054b50);
  put16(zip, 0), put16(zip, 0);
  put16(zip, static_cast<std::uint32_t>(members.size())),
      put16(zip, static_cast<std::uint32_t>(members.size()));
  put32(zip, static_cast<std::uint32_t>(central.size())), put32(zip, central_offset);
  put16(zip, 0);
  io::write_file_atomically(path, zip);
}

}  // namespace diastereo::eval
