// "bobyqa_restarts": NLopt's BOBYQA (Powell 2009), a local search by quadratic models within the
// box, from uniform random starts: each start runs until it converges and the next begins.
#include <nlohmann/json.hpp>

#include "nlopt_search.hpp"

namespace ctol {
namespace {

void search_bobyqa_restarts(SearchSession& session, const nlohmann::json& parameters,
                            std::uint64_t seed) {
  const double initial_step = parameters["initial_step"].get<double>();
  const double xtol_rel = parameters["xtol_rel"].get<double>();
  detail::nlopt_search(
      session, NLOPT_LN_BOBYQA, seed, [&](nlopt_opt opt, const std::vector<double>& /*start*/) {
        detail::check_nlopt_setting(nlopt_set_initial_step1(opt, initial_step), opt,
                                    "nlopt_set_initial_step1");
        detail::check_nlopt_setting(nlopt_set_xtol_rel(opt, xtol_rel), opt, "nlopt_set_xtol_rel");
      });
}

}  // namespace

// BOBYQA refuses an initial step above half the box (NLOPT_INVALID_ARGS): hence the maximum.
CTOL_REGISTER(FalsifierRegistry,
              {.name = "bobyqa_restarts",
               .summary = "NLopt's BOBYQA local search from uniform random starts, a new start "
                          "each time one converges",
               .parameters = {{.name = "initial_step",
                               .default_value = 0.25,
                               .description = "the first trust-region radius, a fraction of "
                                              "each side of the box",
                               .minimum = 0.0,
                               .maximum = 0.5,
                               .minimum_excluded = true},
                              {.name = "xtol_rel",
                               .default_value = 1e-4,
                               .description = "a start has converged, and the next begins, "
                                              "when its trust region has shrunk to this "
                                              "fraction of initial_step",
                               .minimum = 0.0,
                               .maximum = 1.0,
                               .minimum_excluded = true}},
               .search = search_bobyqa_restarts,
               .rank = 20});

}  // namespace ctol
