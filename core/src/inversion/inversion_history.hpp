// Private to the inversion methods (not installed): the history as an error carries it and as
// its message shows it.
#pragma once

#include <string>
#include <vector>

#include <fmt/format.h>

#include "ctol/inversion/stable_inversion.hpp"

namespace ctol {

// " 1:0.05 2:0.0012 ...": iteration and update of each step, so that an error says whether the
// iteration stalled, diverged or was merely slow. " (none)" before the first step.
inline std::string format_update_history(const std::vector<InversionIteration>& history) {
  std::string text;
  for (const InversionIteration& h : history) {
    text += fmt::format(" {}:{:.3g}", h.iteration, h.update_rad);
  }
  return text.empty() ? std::string(" (none)") : text;
}

// The update of each iteration, in order: what InversionError carries.
inline std::vector<double> updates_of(const std::vector<InversionIteration>& history) {
  std::vector<double> updates;
  updates.reserve(history.size());
  for (const InversionIteration& h : history) updates.push_back(h.update_rad);
  return updates;
}

}  // namespace ctol
