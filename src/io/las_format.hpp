#pragma once
// Internal to the io module: the byte layout of LAS 1.4 (ASPRS LAS 1.4 R15, tables 3 to 4 and
// 13 to 24) that las_write.cpp and las_read.cpp share, and little-endian stores and loads. Not
// a public header.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <utility>

namespace diastereo::io::las {

// Public header block (LAS 1.4: 375 bytes); offsets of its fields.
inline constexpr std::size_t kHeaderSize14 = 375;
inline constexpr std::size_t kHeaderSize12 = 227;  // what LAS 1.0 to 1.2 have
inline constexpr std::size_t kSignature = 0;       // "LASF"
inline constexpr std::size_t kGlobalEncoding = 6;
inline constexpr std::size_t kVersionMajor = 24;
inline constexpr std::size_t kVersionMinor = 25;
inline constexpr std::size_t kSystemIdentifier = 26;    // char[32]
inline constexpr std::size_t kGeneratingSoftware = 58;  // char[32]
inline constexpr std::size_t kHeaderSizeField = 94;
inline constexpr std::size_t kPointDataOffset = 96;
inline constexpr std::size_t kVlrCount = 100;
inline constexpr std::size_t kPointFormat = 104;
inline constexpr std::size_t kRecordLength = 105;
inline constexpr std::size_t kLegacyPointCount = 107;
inline constexpr std::size_t kScale = 131;   // x, y, z doubles
inline constexpr std::size_t kOffset = 155;  // x, y, z doubles
inline constexpr std::size_t kMaxX = 179;    // max x, min x, max y, min y, max z, min z
inline constexpr std::size_t kEvlrStart = 235;
inline constexpr std::size_t kEvlrCount = 243;
inline constexpr std::size_t kPointCount = 247;
inline constexpr std::size_t kPointsByReturn = 255;  // uint64[15]

// Global encoding bit 4: the CRS is WKT (required for point formats 6 to 10).
inline constexpr std::uint16_t kWktEncoding = 1u << 4;

inline constexpr std::size_t kVlrHeaderSize = 54;   // reserved, user id[16], id, length, desc[32]
inline constexpr std::size_t kEvlrHeaderSize = 60;  // the same with a uint64 length
inline constexpr std::size_t kExtraBytesEntrySize = 192;
inline constexpr std::size_t kExtraBytesName = 4;           // char[32]
inline constexpr std::size_t kExtraBytesDescription = 160;  // char[32]

inline constexpr const char* kProjectionUser = "LASF_Projection";
inline constexpr std::uint16_t kWktRecord = 2112;
inline constexpr std::uint16_t kGeoKeysRecord = 34735;
inline constexpr const char* kSpecUser = "LASF_Spec";
inline constexpr std::uint16_t kExtraBytesRecord = 4;

// The bytes of each point data record format without extra bytes (formats 0 to 10).
inline constexpr std::size_t kBaseRecordSize[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};

template <class T>
void store(char* out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  std::memcpy(out, bytes, sizeof(T));
}

template <class T>
T load(const char* at) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, at, sizeof(T));
  if constexpr (std::endian::native == std::endian::big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

}  // namespace diastereo::io::las
