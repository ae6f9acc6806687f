#include "diastereo/core/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

namespace diastereo {
namespace {

double clamp01(double f) { return std::isfinite(f) ? std::clamp(f, 0.0, 1.0) : 0.0; }

}  // namespace

TerminalProgress::TerminalProgress(std::ostream& out, std::string label)
    : out_(out), label_(std::move(label)) {}

void TerminalProgress::update(double fraction, std::string_view) {
  std::lock_guard lock(mutex_);
  const int target = static_cast<int>(std::floor(clamp01(fraction) * 40.0 + 1e-9));
  if (target <= ticks_printed_) return;
  if (ticks_printed_ < 0 && !label_.empty()) out_ << label_ << ": ";
  for (int tick = ticks_printed_ + 1; tick <= target; ++tick) {
    if (tick % 4 == 0)
      out_ << tick / 4 * 10;
    else
      out_ << '.';
  }
  ticks_printed_ = target;
  if (target == 40) out_ << " - done." << '\n';
  out_.flush();
}

LineProgress::LineProgress(std::ostream& out, std::string label, double min_step,
                           std::chrono::seconds min_interval)
    : out_(out),
      label_(std::move(label)),
      min_step_(min_step),
      min_interval_(min_interval),
      start_(std::chrono::steady_clock::now()),
      last_time_(start_) {}

void LineProgress::update(double fraction, std::string_view message) {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  const double f = clamp01(fraction);
  const auto now = std::chrono::steady_clock::now();
  const bool first = last_fraction_ < 0.0;
  const bool stepped = f - last_fraction_ >= min_step_ - 1e-12;
  const bool waited = now - last_time_ >= min_interval_ && f > last_fraction_;
  if (!(first || stepped || waited || f >= 1.0) || f < last_fraction_) return;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  char line[64];
  std::snprintf(line, sizeof line, "%3.0f%% (%.1f s)", f * 100.0, elapsed);
  out_ << (label_.empty() ? "progress" : label_) << ": " << line;
  if (!message.empty()) out_ << ' ' << message;
  out_ << '\n';
  out_.flush();
  last_fraction_ = f;
  last_time_ = now;
  finished_ = f >= 1.0;
}

void ScaledProgress::update(double fraction, std::string_view message) {
  parent_.update(begin_ + (end_ - begin_) * clamp01(fraction), message);
}

ProgressCounter::ProgressCounter(Progress& progress, std::size_t total, std::string message)
    : progress_(progress), total_(total), message_(std::move(message)) {}

void ProgressCounter::advance(std::size_t items) {
  const std::size_t done = done_.fetch_add(items) + items;
  progress_.update(total_ == 0 ? 1.0 : static_cast<double>(done) / static_cast<double>(total_),
                   message_);
}

std::unique_ptr<Progress> make_progress(ProgressStyle style, std::ostream& out,
                                        std::string label) {
  if (style == ProgressStyle::Auto)
    style = (&out == &std::cerr && isatty(STDERR_FILENO)) ? ProgressStyle::Terminal
                                                           : ProgressStyle::Lines;
  switch (style) {
    case ProgressStyle::Terminal: return std::make_unique<TerminalProgress>(out, std::move(label));
    case ProgressStyle::Lines: return std::make_unique<LineProgress>(out, std::move(label));
    default: return std::make_unique<NullProgress>();
  }
}

}  // namespace diastereo
