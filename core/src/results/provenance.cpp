// The provenance block (provenance.hpp). The build's side comes from two generated headers: the
// compiler and flags from configure time, the commit from a step that runs at every build
// (cmake/git_state.cmake); the machine, date and command line are read when the block is made.
#include "ctol/results/provenance.hpp"

#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <sundials/sundials_config.h>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "ctol_git_state.hpp"
#include "ctol_provenance_build.hpp"

#if __has_include(<CLI/Version.hpp>)
#include <CLI/Version.hpp>
#endif

namespace ctol {

namespace {

using nlohmann::json;

json dirty_flag() {
  const std::string dirty = CTOL_PROVENANCE_DIRTY;
  if (dirty == "true") return true;
  if (dirty == "false") return false;
  return nullptr;  // not a git checkout, or git could not tell
}

json libraries() {
  return {
      {"sundials", SUNDIALS_VERSION},
      {"eigen",
       fmt::format("{}.{}.{}", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION)},
      {"fmt",
       fmt::format("{}.{}.{}", FMT_VERSION / 10000, FMT_VERSION / 100 % 100, FMT_VERSION % 100)},
      {"nlohmann_json", fmt::format("{}.{}.{}", NLOHMANN_JSON_VERSION_MAJOR,
                                    NLOHMANN_JSON_VERSION_MINOR, NLOHMANN_JSON_VERSION_PATCH)},
#ifdef CLI11_VERSION
      {"cli11", CLI11_VERSION},
#else
      {"cli11", "unknown"},
#endif
  };
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) {
      const std::size_t colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  }
  return "unknown";
}

// argv as the kernel holds it: NUL-separated, so arguments with spaces stay whole.
json command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  json arguments = json::array();
  std::string argument;
  for (const char c : text.str()) {
    if (c == '\0') {
      arguments.push_back(argument);
      argument.clear();
    } else {
      argument += c;
    }
  }
  if (!argument.empty()) arguments.push_back(argument);
  return arguments;
}

std::string date_utc() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

}  // namespace

json provenance() {
  return {
      {"suite",
       {{"name", CTOL_PROVENANCE_NAME},
        {"version", CTOL_PROVENANCE_VERSION},
        {"commit", CTOL_PROVENANCE_COMMIT},
        {"dirty", dirty_flag()}}},
      {"build",
       {{"compiler", CTOL_PROVENANCE_COMPILER},
        {"build_type", CTOL_PROVENANCE_BUILD_TYPE},
        {"flags", CTOL_PROVENANCE_FLAGS}}},
      {"libraries", libraries()},
      {"machine", {{"cpu", cpu_model()}, {"cores", std::thread::hardware_concurrency()}}},
      {"date_utc", date_utc()},
      {"command_line", command_line()},
  };
}

json with_provenance(json document) {
  document[kProvenanceKey] = provenance();
  return document;
}

json without_provenance(json document) {
  if (document.is_object()) document.erase(kProvenanceKey);
  return document;
}

}  // namespace ctol
