#include "diastereo/core/execution.hpp"

#include <omp.h>

#include <thread>

namespace diastereo {

Progress& Execution::progress_sink() const {
  static NullProgress null_sink;  // stateless, shared safely
  return progress ? *progress : null_sink;
}

int Execution::resolved_threads() const {
  if (threads > 0) return threads;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

void set_openmp_threads(int threads) {
  if (threads > 0) omp_set_num_threads(threads);
}

}  // namespace diastereo
