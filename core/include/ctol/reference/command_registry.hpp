// Commands by name: each command type registers itself in its own source with one statement,
//
//   CTOL_REGISTER(CommandRegistry, {.name = "noe", .summary = "...", .parameters = {...},
//                                   .make = [](const nlohmann::json& p, const CommandContext& c)
//                                               { ... }});
//
// and a scenario file names it ({"type": "noe", "parameters": {...}}). docs/extending.md shows
// how to add one.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "ctol/foundation/parameters.hpp"
#include "ctol/foundation/registry.hpp"
#include "ctol/reference/commands.hpp"

namespace ctol {

// What a command's factory gets besides its parameters (checked against its ParameterList, every
// default filled in): the folder relative paths in them are resolved against (a scenario file's
// folder).
struct CommandContext {
  std::filesystem::path base_folder{};
  std::string path{};  // the JSON path of `parameters`, for the factory's own errors
};

struct CommandType {
  static constexpr const char* kind = "command";
  std::string name{};
  std::string summary{};
  ParameterList parameters{};
  std::function<std::shared_ptr<const Command>(const nlohmann::json&, const CommandContext&)>
      make{};
  int rank = 100;
};

using CommandRegistry = Registry<CommandType>;

// The command `type` with `parameters` (path: their JSON path, for errors). Throws InputError for
// an unknown type and ParameterError naming the path for a bad parameter; an InputError of the
// factory (a combination of values it refuses) is reported at `path`.
std::shared_ptr<const Command> make_command(const std::string& type,
                                            const nlohmann::json& parameters,
                                            const std::filesystem::path& base_folder = {},
                                            const std::string& path = "parameters");

}  // namespace ctol
