// Private to the sweep engines (not installed): the clocks a run is measured by, and the line that
// shows its progress.
#pragma once

#include <cstddef>
#include <string>

namespace ctol {

// "label: 120/576 cases, 3.1 cases/s, ETA 2m27s" rewritten in place on stderr, at most twice a
// second, when stderr is a terminal; nothing otherwise.
class ProgressLine {
 public:
  ProgressLine(std::string label, std::size_t total, bool enabled);
  void update(std::size_t done);  // cases done in this run
  void finish();

 private:
  std::string label_;
  std::size_t total_;
  bool enabled_;
  double start_s_, last_s_ = -1.0;
};

double wall_seconds();
double process_cpu_seconds();

}  // namespace ctol
