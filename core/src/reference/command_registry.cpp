#include "ctol/reference/command_registry.hpp"

#include <nlohmann/json.hpp>

namespace ctol {

std::shared_ptr<const Command> make_command(const std::string& type,
                                            const nlohmann::json& parameters,
                                            const std::filesystem::path& base_folder,
                                            const std::string& path) {
  const CommandType& entry = CommandRegistry::instance().find(type);
  const nlohmann::json checked = checked_parameters(parameters, entry.parameters, path);
  try {
    return entry.make(checked, CommandContext{base_folder, path});
  } catch (const ParameterError&) {
    throw;
  } catch (const InputError& e) {
    throw ParameterError(path, e.what());
  }
}

}  // namespace ctol
