#include "diastereo/io/quicklook.hpp"

#include <gdal_priv.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/gdal.hpp"

namespace diastereo::io {

ImageU8 stretch_to_u8(const ImageF& image, double low_percent, double high_percent) {
  ImageU8 out(image.width(), image.height(), image.bands());
  for (int b = 0; b < image.bands(); ++b) {
    const float* in = image.band_data(b);
    std::vector<float> finite;
    finite.reserve(image.band_size());
    for (std::size_t i = 0; i < image.band_size(); ++i)
      if (std::isfinite(in[i])) finite.push_back(in[i]);
    if (finite.empty()) continue;
    const auto at = [&](double percent) {
      const auto k =
          static_cast<std::size_t>(std::clamp(percent / 100.0, 0.0, 1.0) * (finite.size() - 1));
      std::nth_element(finite.begin(), finite.begin() + static_cast<std::ptrdiff_t>(k),
                       finite.end());
      return finite[k];
    };
    const float lo = at(low_percent), hi = at(high_percent);
    const float range = hi > lo ? hi - lo : 1.0f;
    std::uint8_t* o = out.band_data(b);
    for (std::size_t i = 0; i < image.band_size(); ++i)
      o[i] = std::isfinite(in[i]) ? static_cast<std::uint8_t>(std::clamp(
                                        std::lround((in[i] - lo) / range * 255.0f), 0L, 255L))
                                  : 0;
  }
  return out;
}

void write_png(const std::filesystem::path& path, const ImageU8& image) {
  if (image.bands() != 1 && image.bands() != 3)
    throw_usage_error(path.string(), ": a PNG quicklook needs 1 or 3 bands, got ", image.bands());
  ensure_gdal_registered();
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDriver* png = GetGDALDriverManager()->GetDriverByName("PNG");
  if (!mem || !png) throw_runtime_error("GDAL has no PNG driver");
  std::unique_ptr<GDALDataset> source(
      mem->Create("", image.width(), image.height(), image.bands(), GDT_Byte, nullptr));
  for (int b = 0; b < image.bands(); ++b)
    if (source->GetRasterBand(b + 1)->RasterIO(GF_Write, 0, 0, image.width(), image.height(),
                                               const_cast<std::uint8_t*>(image.band_data(b)),
                                               image.width(), image.height(), GDT_Byte, 0, 0,
                                               nullptr) != CE_None)
      throw_runtime_error("cannot fill the quicklook of ", path.string());
  AtomicFile file(path);
  const char* options[] = {"WORLDFILE=NO", nullptr};
  GDALDataset* written = png->CreateCopy(file.temp_path().c_str(), source.get(), FALSE,
                                         const_cast<char**>(options), nullptr, nullptr);
  if (!written) throw_runtime_error("cannot write ", path.string(), ": ", CPLGetLastErrorMsg());
  GDALClose(written);
  std::error_code ec;
  std::filesystem::remove(std::filesystem::path(file.temp_path().string() + ".aux.xml"), ec);
  file.commit();
}

}  // namespace diastereo::io
