// "crs2_lm": NLopt's controlled random search with local mutation (CRS2-LM, Kaelo and Ali 2006),
// a global search of the box from a random population.
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "nlopt_search.hpp"

namespace ctol {
namespace {

// The population as NLopt takes it (0: its default); InputError unless it is whole and either 0
// or enough for a simplex of the box.
unsigned population_of(const nlohmann::json& parameters, std::size_t dimension) {
  const double population = parameters["population"].get<double>();
  if (population != std::floor(population)) {
    throw InputError(
        fmt::format("falsifier crs2_lm: population {} is not a whole number", population));
  }
  if (population != 0.0 && population < double(dimension + 1)) {
    throw InputError(fmt::format("falsifier crs2_lm: population {} is below dimension + 1 = {}",
                                 population, dimension + 1));
  }
  return static_cast<unsigned>(population);
}

void search_crs2_lm(SearchSession& session, const nlohmann::json& parameters, std::uint64_t seed) {
  const unsigned population = population_of(parameters, session.dimension());
  detail::nlopt_search(session, NLOPT_GN_CRS2_LM, seed,
                       [&](nlopt_opt opt, const std::vector<double>& /*start*/) {
                         detail::check_nlopt_setting(nlopt_set_population(opt, population), opt,
                                                     "nlopt_set_population");
                       });
}

}  // namespace

CTOL_REGISTER(FalsifierRegistry,
              {.name = "crs2_lm",
               .summary = "NLopt's CRS2-LM global search of the box, restarted with a new random "
                          "population if it stops early",
               .parameters = {{.name = "population",
                               .default_value = 0.0,
                               .description = "points of the initial population, a whole number "
                                              ">= dimension + 1; 0: NLopt's 10 (dimension + 1)",
                               .minimum = 0.0,
                               .maximum = 1e6}},
               .search = search_crs2_lm,
               .rank = 10});

}  // namespace ctol
