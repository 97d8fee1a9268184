// The paper's equations as printed, on the controller side only (docs/printed-equations.md): each
// printed slip of (13), (14) and (24) can be switched on by itself to test whether the paper's
// numbers come from a controller built on them and flown against the derived model of eqs (6)-(10).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace ctol {

// Which printed slips the controller side uses instead of the derived equations. All false (the
// default) is the suite's derived model, bit for bit.
struct EquationSlips {
  // (13), (17), (41): +(1 + K1) u_x sin(alpha) replaces the derived -(1 - K1) u_x sin(alpha).
  bool thrust_13 = false;
  // (13), (17), (41): the (K2/m) v theta' term of the lift (9) is dropped, as printed.
  bool k2_13 = false;
  // (14), (42): the printed delta, b, c replace the derived quadratic for u_x.
  bool quadratic_14 = false;
  // (24), LQR design only: the pitch row's a42 with the opposite sign.
  bool a42_sign = false;
  // (24), LQR design only: B = (0, 1, 0, 1) as printed instead of (0, 1, 0, b4).
  bool b_24 = false;

  bool any() const { return thrust_13 || k2_13 || quadratic_14 || a42_sign || b_24; }
  bool operator==(const EquationSlips&) const = default;
};

// The names, in the order of the struct: thrust_13, k2_13, quadratic_14, a42_sign, b_24.
const std::vector<std::string>& equation_slip_names();

// A comma-separated list of names ("" or "none": no slip). Throws InputError naming the unknown
// name and the known ones, or a name given twice.
EquationSlips parse_slips(std::string_view list);

// The names switched on, comma-separated in the order above; "none" when there is none.
std::string describe(const EquationSlips& slips);

// The names switched on, as a JSON array (empty when none).
nlohmann::json to_json(const EquationSlips& slips);

}  // namespace ctol
