// "random": uniform sampling of the box, the baseline every report includes.
#include <nlohmann/json.hpp>

#include "ctol/falsification/falsifier.hpp"

namespace ctol {
namespace {

void search_random(SearchSession& session, const nlohmann::json& /*parameters*/,
                   std::uint64_t seed) {
  CaseRandom random(seed, 0);
  while (!session.done()) session.simulate_unit(uniform_unit_point(random, session.dimension()));
}

}  // namespace

CTOL_REGISTER(FalsifierRegistry,
              {.name = "random",
               .summary = "uniform random sampling of the box until the budget is spent; the "
                          "baseline",
               .parameters = {},
               .search = search_random,
               .rank = 0});

}  // namespace ctol
