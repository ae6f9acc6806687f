#include "diastereo/dsm/fuse.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "diastereo/core/error.hpp"

namespace diastereo::dsm {

ImageF fuse_median(const std::vector<ImageF>& dsms) {
  if (dsms.empty()) throw_usage_error("fuse_median: no DSM to fuse");
  const int w = dsms[0].width(), h = dsms[0].height();
  for (const ImageF& dsm : dsms)
    if (dsm.width() != w || dsm.height() != h || dsm.bands() != 1)
      throw_usage_error("fuse_median: the DSMs differ in size (", dsm.width(), "x", dsm.height(),
                        " and ", w, "x", h, ")");
  ImageF out(w, h, 1, std::numeric_limits<float>::quiet_NaN());
  const std::ptrdiff_t cells = static_cast<std::ptrdiff_t>(out.size());
#pragma omp parallel
  {
    std::vector<float> values;
#pragma omp for schedule(static)
    for (std::ptrdiff_t i = 0; i < cells; ++i) {
      values.clear();
      for (const ImageF& dsm : dsms)
        if (std::isfinite(dsm.values()[i])) values.push_back(dsm.values()[i]);
      if (values.empty()) continue;
      std::sort(values.begin(), values.end());
      const std::size_t n = values.size();
      out.values()[i] = n % 2
                            ? values[n / 2]
                            : static_cast<float>(0.5 * (double(values[n / 2 - 1]) + values[n / 2]));
    }
  }
  return out;
}

}  // namespace diastereo::dsm
