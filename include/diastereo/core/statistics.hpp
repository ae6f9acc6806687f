#pragma once
// Robust statistics the stages share: the median (numpy's: the mean of the two middle values for
// an even count) and the scaled median absolute deviation.

#include <vector>

namespace diastereo {

// The median of `values`; 0 for none.
double median(std::vector<double> values);
// 1.4826 · median |v − median(v)|: σ for Gaussian data; 0 for none.
double scaled_mad(std::vector<double> values);

}  // namespace diastereo
