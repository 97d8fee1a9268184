// "terrain": the terrain-following command (terrain_command.hpp) by name, for scenario files.
// The registry checks the parameters against the list below; the factory reads the profile.
#include <nlohmann/json.hpp>

#include "ctol/reference/command_registry.hpp"
#include "ctol/reference/terrain_command.hpp"

namespace ctol {
namespace {

std::shared_ptr<const Command> make_terrain(const nlohmann::json& p, const CommandContext& c) {
  return make_terrain_command(p, c.base_folder, c.path);
}

}  // namespace

// The ranges are make_terrain_command's own: a value above 0, at most the bound.
CTOL_REGISTER(CommandRegistry,
              {.name = "terrain",
               .summary = "terrain following: a ground profile (CSV x_m,ground_m) at a clearance "
                          "and a constant speed, smoothed to four continuous derivatives",
               .parameters = {{.name = "profile",
                               .type = ParameterType::text,
                               .description = "the ground profile, a CSV path relative to the "
                                              "scenario file's folder",
                               .required = true},
                              {.name = "clearance_m",
                               .description = "height kept above the ground, m",
                               .minimum = 0.0,
                               .maximum = 1e4,
                               .minimum_excluded = true,
                               .required = true},
                              {.name = "speed_mps",
                               .description = "speed along the path, m/s",
                               .minimum = 0.0,
                               .maximum = 1000.0,
                               .minimum_excluded = true,
                               .required = true},
                              {.name = "smoothing_m",
                               .default_value = 250.0,
                               .description = "half-width of the smoothing kernel, m",
                               .minimum = 0.0,
                               .maximum = 1e5,
                               .minimum_excluded = true}},
               .make = make_terrain,
               .rank = 20});

}  // namespace ctol
