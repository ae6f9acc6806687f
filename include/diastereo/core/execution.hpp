#pragma once
// What a library function needs to know about *how* to run: its thread budget and where to
// report progress. Passed explicitly; there is no global option state.

#include "diastereo/core/progress.hpp"

namespace diastereo {

struct Execution {
  int threads = 0;  // 0: all hardware threads
  Progress* progress = nullptr;

  Progress& progress_sink() const;
  int resolved_threads() const;
};

// Applies the thread count to the process-wide pools our dependencies own (OpenMP, OpenCV are
// set by the CLI layer). Called once by an executable at start-up.
void set_openmp_threads(int threads);

}  // namespace diastereo
