#include "progress_line.hpp"

#include <cmath>
#include <cstdio>
#include <ctime>

#include <unistd.h>

#include <fmt/format.h>

namespace ctol {

double wall_seconds() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

ProgressLine::ProgressLine(std::string label, std::size_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled && ::isatty(STDERR_FILENO) == 1),
      start_s_(wall_seconds()) {}

void ProgressLine::update(std::size_t done) {
  if (!enabled_) return;
  const double now = wall_seconds();
  if (last_s_ >= 0.0 && now - last_s_ < 0.5 && done < total_) return;
  last_s_ = now;
  const double elapsed = now - start_s_;
  const double rate = elapsed > 0.0 ? static_cast<double>(done) / elapsed : 0.0;
  std::string eta = "-";
  if (rate > 0.0) {
    const auto left = static_cast<long>(std::lround(static_cast<double>(total_ - done) / rate));
    eta = left >= 60 ? fmt::format("{}m{:02}s", left / 60, left % 60) : fmt::format("{}s", left);
  }
  fmt::print(stderr, "\r{}: {}/{} cases, {:.2f} cases/s, ETA {}   ", label_, done, total_, rate,
             eta);
  std::fflush(stderr);
}

void ProgressLine::finish() {
  if (!enabled_) return;
  fmt::print(stderr, "\n");
}

}  // namespace ctol
