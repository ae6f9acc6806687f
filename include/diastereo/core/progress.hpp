#pragma once
// Progress reporting is passed *into* library functions as an interface, so algorithms never
// print: the executable picks a sink (GDAL-style terminal bar, periodic log lines for files and
// batch logs, or nothing with --quiet). Sinks are thread-safe: OpenMP loops may report.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <ostream>
#include <string>
#include <string_view>

namespace diastereo {

class Progress {
 public:
  virtual ~Progress() = default;
  // `fraction` in [0, 1] of the whole task; values outside are clamped, decreasing values are
  // ignored. Reaching 1 finishes the task.
  virtual void update(double fraction, std::string_view message = {}) = 0;
};

// Reports nothing.
class NullProgress final : public Progress {
 public:
  void update(double, std::string_view) override {}
};

// GDAL's terminal style: "0...10...20...30...40...50...60...70...80...90...100 - done."
class TerminalProgress final : public Progress {
 public:
  explicit TerminalProgress(std::ostream& out, std::string label = {});
  void update(double fraction, std::string_view message = {}) override;

 private:
  std::ostream& out_;
  std::string label_;
  std::mutex mutex_;
  int ticks_printed_ = -1;  // GDAL prints 41 ticks: one every 2.5 %
};

// One line per step of at least `min_step` (or after `min_interval`), for logs and Slurm
// output files where a carriage-return bar would be noise.
class LineProgress final : public Progress {
 public:
  LineProgress(std::ostream& out, std::string label, double min_step = 0.1,
               std::chrono::seconds min_interval = std::chrono::seconds(30));
  void update(double fraction, std::string_view message = {}) override;

 private:
  std::ostream& out_;
  std::string label_;
  double min_step_;
  std::chrono::seconds min_interval_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_time_;
  std::mutex mutex_;
  double last_fraction_ = -1.0;
  bool finished_ = false;
};

// Maps [0, 1] of a sub-task onto [begin, end] of its parent (GDALCreateScaledProgress).
class ScaledProgress final : public Progress {
 public:
  ScaledProgress(Progress& parent, double begin, double end)
      : parent_(parent), begin_(begin), end_(end) {}
  void update(double fraction, std::string_view message = {}) override;

 private:
  Progress& parent_;
  double begin_;
  double end_;
};

// Counts finished work items from any thread and reports their share.
class ProgressCounter {
 public:
  ProgressCounter(Progress& progress, std::size_t total, std::string message = {});
  void advance(std::size_t items = 1);

 private:
  Progress& progress_;
  std::size_t total_;
  std::string message_;
  std::atomic<std::size_t> done_{0};
};

enum class ProgressStyle { Auto, Terminal, Lines, None };

// Auto picks Terminal when `out` is stderr attached to a terminal, Lines otherwise.
std::unique_ptr<Progress> make_progress(ProgressStyle style, std::ostream& out,
                                        std::string label = {});

}  // namespace diastereo
