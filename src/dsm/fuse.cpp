#include "diastereo/dsm/fuse.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "diastereo/core/error.hpp"

namespace diastereo::dsm {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void check_same_size(const std::vector<ImageF>& dsms, const char* who) {
  if (dsms.empty()) throw_usage_error(who, ": no DSM to fuse");
  const int w = dsms[0].width(), h = dsms[0].height();
  for (const ImageF& dsm : dsms)
    if (dsm.width() != w || dsm.height() != h || dsm.bands() != 1)
      throw_usage_error(who, ": the DSMs differ in size (", dsm.width(), "x", dsm.height(), " and ",
                        w, "x", h, ")");
}

// The median of `values` (reordered), the mean of the two middle ones for an even count.
double median_of(std::vector<double>& values) {
  const std::size_t n = values.size(), mid = n / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  const double upper = values[mid];
  if (n % 2) return upper;
  return 0.5 * (*std::max_element(values.begin(), values.begin() + mid) + upper);
}

double quantile_of(std::vector<double>& values, double q) {
  const std::size_t k = std::min(values.size() - 1, static_cast<std::size_t>(q * values.size()));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

// b − a over the common cells, on a lattice of at most kAgreementSamples cells so that many
// pairs over a large grid stay cheap; the stride depends on the grid only (deterministic).
std::vector<double> differences(const ImageF& a, const ImageF& b) {
  const std::size_t cells = a.size();
  const std::size_t stride = std::max<std::size_t>(1, cells / kAgreementSamples);
  std::vector<double> d;
  for (std::size_t i = 0; i < cells; i += stride) {
    const float va = a.values()[i], vb = b.values()[i];
    if (std::isfinite(va) && std::isfinite(vb)) d.push_back(double(vb) - va);
  }
  return d;
}

std::vector<Agreement> all_agreements(const std::vector<ImageF>& dsms) {
  std::vector<Agreement> out;
  for (std::size_t i = 0; i < dsms.size(); ++i)
    for (std::size_t j = i + 1; j < dsms.size(); ++j) {
      Agreement a = agreement(dsms[i], dsms[j]);
      a.a = static_cast<int>(i), a.b = static_cast<int>(j);
      out.push_back(a);
    }
  return out;
}

// Each pair's level relative to pair 0: least squares over the median differences of every two
// pairs with enough common cells (l_h − l_g = median(dsm_h − dsm_g)), so that no pair is the
// reference the others are measured against and the result does not depend on the pairs' order.
// A pair with no such neighbour keeps offset 0, unregistered.
std::vector<PairOffset> register_levels(const std::vector<ImageF>& dsms,
                                        const FusionOptions& options) {
  const std::size_t n = dsms.size();
  std::vector<PairOffset> offsets(n);
  offsets[0].common_cells = std::count_if(dsms[0].values().begin(), dsms[0].values().end(),
                                          [](float v) { return std::isfinite(v); });
  const std::size_t stride = std::max<std::size_t>(1, dsms[0].size() / kAgreementSamples);
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n) * 1e-9;
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  A(0, 0) += 1e9;  // pair 0's level is the origin the offsets are reported from
  std::vector<int> edges(n, 0);
  for (std::size_t g = 0; g < n; ++g)
    for (std::size_t h = g + 1; h < n; ++h) {
      std::vector<double> d = differences(dsms[g], dsms[h]);
      if (g == 0) offsets[h].common_cells = d.size() * stride;  // the sampled count, scaled back
      if (!options.register_heights || d.size() * stride < options.min_common_cells) continue;
      const double m = median_of(d);
      A(g, g) += 1, A(h, h) += 1, A(g, h) -= 1, A(h, g) -= 1;
      b(h) += m, b(g) -= m;
      ++edges[g], ++edges[h];
    }
  const Eigen::VectorXd level = A.ldlt().solve(b);
  for (std::size_t g = 1; g < n; ++g) {
    if (!edges[g]) continue;
    offsets[g].offset_m = level(g) - level(0);
    offsets[g].registered = true;
  }
  return offsets;
}

// The level the fused DSM keeps, relative to pair 0's, over pair 0 and the registered pairs.
double chosen_level(const std::vector<PairOffset>& offsets, Level level) {
  if (level == Level::First) return 0;
  std::vector<double> levels = {0.0};
  for (std::size_t g = 1; g < offsets.size(); ++g)
    if (offsets[g].registered) levels.push_back(offsets[g].offset_m);
  if (level == Level::Mean) {
    double sum = 0;
    for (double l : levels) sum += l;
    return sum / levels.size();
  }
  return median_of(levels);
}

// The fused height of one cell from its pairs' (registered) heights; NaN where the method
// refuses the cell.
float fuse_cell(std::vector<float>& values, const FusionOptions& options, float& spread) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  spread = n >= 2 ? values.back() - values.front() : kNaN;
  if (options.method == Fusion::AverageIfClose && n >= 2 && !(spread <= options.close_m))
    return kNaN;
  return n % 2 ? values[n / 2]
               : static_cast<float>(0.5 * (double(values[n / 2 - 1]) + values[n / 2]));
}

}  // namespace

const NameTable<Fusion>& fusion_names() {
  static const NameTable<Fusion> names("fusion", {{Fusion::None, "none"},
                                                  {Fusion::Median, "median"},
                                                  {Fusion::AverageIfClose, "average_if_close"}});
  return names;
}

const NameTable<Level>& level_names() {
  static const NameTable<Level> names(
      "registration level",
      {{Level::Consensus, "consensus"}, {Level::First, "first"}, {Level::Mean, "mean"}});
  return names;
}

void check_options(const FusionOptions& options) {
  if (!(options.close_m > 0) || !std::isfinite(options.close_m))
    throw_usage_error("fusion_threshold must be a positive number of metres, got ",
                      options.close_m);
}

Agreement agreement(const ImageF& a, const ImageF& b) {
  if (a.width() != b.width() || a.height() != b.height())
    throw_usage_error("agreement: the DSMs differ in size (", a.width(), "x", a.height(), " and ",
                      b.width(), "x", b.height(), ")");
  Agreement out;
  std::vector<double> d = differences(a, b);
  const std::size_t stride = std::max<std::size_t>(1, a.size() / kAgreementSamples);
  out.common_cells = d.size() * stride;
  if (d.empty()) {
    out.median_m = out.median_abs_m = out.p90_abs_m = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  out.median_m = median_of(d);
  for (double& v : d) v = std::abs(v);
  out.median_abs_m = median_of(d);
  out.p90_abs_m = quantile_of(d, 0.9);
  return out;
}

FusedDsm fuse_pairs(std::vector<ImageF> dsms, const FusionOptions& options) {
  check_same_size(dsms, "fuse_pairs");
  check_options(options);
  if (options.method == Fusion::None)
    throw_usage_error("fuse_pairs: fusion none puts every cloud in one grid; nothing to fuse");
  FusedDsm out;
  out.before = all_agreements(dsms);
  out.offsets = register_levels(dsms, options);
  out.offset_added_m = chosen_level(out.offsets, options.level);
  for (std::size_t g = 0; g < dsms.size(); ++g)
    if (out.offsets[g].offset_m != 0)
      for (float& v : dsms[g].values()) v = static_cast<float>(v - out.offsets[g].offset_m);
  out.after = all_agreements(dsms);

  const int w = dsms[0].width(), h = dsms[0].height();
  out.dsm = ImageF(w, h, 1, kNaN);
  out.spread = ImageF(w, h, 1, kNaN);
  out.pairs = Image<std::uint16_t>(w, h, 1, 0);
  const std::ptrdiff_t cells = static_cast<std::ptrdiff_t>(out.dsm.size());
  const float added = static_cast<float>(out.offset_added_m);
#pragma omp parallel
  {
    std::vector<float> values;
#pragma omp for schedule(static)
    for (std::ptrdiff_t i = 0; i < cells; ++i) {
      values.clear();
      for (const ImageF& dsm : dsms)
        if (std::isfinite(dsm.values()[i])) values.push_back(dsm.values()[i]);
      out.pairs.values()[i] =
          static_cast<std::uint16_t>(std::min<std::size_t>(values.size(), 65535));
      if (values.empty()) continue;
      float spread = kNaN;
      const float z = fuse_cell(values, options, spread);
      out.spread.values()[i] = spread;
      out.dsm.values()[i] = std::isfinite(z) ? z + added : kNaN;
    }
  }
  return out;
}

ImageF fuse_median(const std::vector<ImageF>& dsms) {
  FusionOptions plain;  // the per-cell median of fuse_pairs, without registration
  plain.method = Fusion::Median;
  plain.register_heights = false;
  return fuse_pairs(dsms, plain).dsm;
}

}  // namespace diastereo::dsm
