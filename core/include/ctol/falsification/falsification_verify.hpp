// The validator of a campaign's results.csv, in the manner of ARCH-COMP's: every row is checked
// against the campaign that metrics.json beside it records (its problems with their ranges, its
// controllers, falsifiers, seeds and budget), and re-flown from its recorded input. A row is
// rejected when it is over its budget, its input is outside the declared ranges, its verdict
// (falsified) disagrees with the sign of its robustness, or the re-flown robustness differs
// from the recorded one by more than the problem's robustness_tolerance or has the other sign.
// It writes nothing.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace ctol {

struct RowDisagreement {
  std::size_t line = 0;  // of results.csv, the header being line 1
  std::string field;     // the column, or "row"
  std::string reason;
};

struct FalsificationVerification {
  std::size_t rows = 0;
  std::size_t reflown = 0;
  std::size_t falsifying = 0;
  std::vector<RowDisagreement> disagreements;
  bool accepted() const { return disagreements.empty(); }
};

// InputError when the file or the metrics.json beside it cannot be read or is not a
// falsification campaign's; a row's problems are disagreements, not errors. `threads`: re-flights
// side by side (0: every core).
FalsificationVerification verify_falsification_results(const std::filesystem::path& results_csv,
                                                       unsigned threads = 0);

}  // namespace ctol
