// The preview program as a user runs it: its ranges and combinations of options refused as a bad
// command line, a scenario given twice refused, --smoke with the options given, and its
// metrics.json with the provenance block.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "program_runs.hpp"
#include "temporary_folder.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string preview_program() {
  const char* folder = std::getenv("CTOL_TEST_PROGRAMS");
  return std::string(folder != nullptr ? folder : CTOL_BINARY_DIR) + "/preview";
}

std::string scenario_file(const std::string& name) {
  return std::string(CTOL_SOURCE_DIR) + "/scenarios/" + name;
}

test_support::ProgramRun run_preview(const TemporaryFolder& scratch, const std::string& arguments) {
  return test_support::run_shell(scratch.path(), preview_program() + " " + arguments);
}

std::size_t line_count(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

json metrics_of(const fs::path& out) {
  std::ifstream in(out / "metrics.json");
  return json::parse(in);
}

// scenarios/fig6.json with a NOE of `duration_s` (and a run as long), written to `file`.
void write_long_noe(const fs::path& file, double duration_s) {
  std::ifstream in(scenario_file("fig6.json"));
  json document = json::parse(in);
  document["command"]["parameters"]["duration_s"] = duration_s;
  document["duration_s"] = duration_s;
  std::ofstream(file) << document.dump(2);
}

}  // namespace

TEST_CASE("preview program: ranges and combinations refused as a bad command line",
          "[experiments][preview]") {
  const TemporaryFolder scratch;
  const fs::path out = scratch / "out";
  fs::create_directories(scratch / "other");
  fs::copy_file(scenario_file("fig6.json"), scratch / "other" / "fig6.json");
  write_long_noe(scratch / "long.json", 3000.0);
  struct Case {
    std::string arguments;
    std::string says;
  };
  const std::string fig6 = scenario_file("fig6.json");
  const std::vector<Case> cases = {
      {"--preview-min 5 --preview-max 1", "--preview-min 5 is not below --preview-max 1"},
      {"--smoke --preview-min 5", "--preview-min 5 is not below --preview-max 1 (--smoke's)"},
      {"--preview-max 0.01", "--preview-min 0.05 (the default) is not below --preview-max 0.01"},
      {"--smoke --interval 1e-30", "--interval: 1e-30 is out of range: must be from 0.001 to 100"},
      {"--smoke --interval 1e-6", "must be from 0.001 to 100"},
      {"--smoke --preview-min 1e-3",
       "--preview-min: 1e-3 is out of range: must be from 0.002 to 1000"},
      {"--smoke --scenario " + fig6 + " --scenario " + fig6, "--scenario: two files named 'fig6'"},
      {"--smoke --scenario " + fig6 + " --scenario " + (scratch / "other" / "fig6.json").string(),
       "two files named 'fig6'"},
      // About 3e6 windows at 1 ms: refused before anything runs.
      {"--scenario " + (scratch / "long.json").string() +
           " --previews 2 --preview-min 0.2 --preview-max 1 --interval 1e-3",
       "at most 1000000 windows"},
  };
  for (const Case& c : cases) {
    const test_support::ProgramRun r =
        test_support::run_shell(scratch.path(), "timeout 60 " + preview_program() + " " +
                                                    c.arguments + " --out " + out.string());
    INFO(c.arguments << ": " << r.stderr_text);
    CHECK(r.exit_code == 2);
    CHECK(line_count(r.stderr_text) == 1);
    CHECK(r.stderr_text.find("preview: error: ") == 0);
    CHECK(r.stderr_text.find(c.says) != std::string::npos);
    CHECK(!fs::exists(out));
  }
}

TEST_CASE("preview program: --smoke takes the options given, and writes its provenance",
          "[experiments][preview]") {
  const TemporaryFolder scratch;
  const fs::path out = scratch / "out";
  const test_support::ProgramRun r =
      run_preview(scratch, "--smoke --previews 3 --preview-min 0.3 --preview-max 0.6 --scenario " +
                               scenario_file("fig6.json") + " --scenario " +
                               scenario_file("noe_500m_60s_ideal.json") + " --out " + out.string());
  INFO(r.stderr_text);
  REQUIRE(r.exit_code == 0);
  const json metrics = metrics_of(out);
  const json& settings = metrics.at("settings");
  CHECK(settings.at("previews") == 3);
  CHECK(settings.at("preview_s") == json({0.3, 0.6}));
  REQUIRE(settings.at("scenarios").size() == 2);
  CHECK(settings.at("scenarios")[1].at("name") == "noe_500m_60s_ideal");
  CHECK(settings.at("scenarios")[1].at("duration_s") == 20.0);  // --smoke shortens a NOE
  CHECK(metrics.at("summary").at("cases") == 8);
  const json& provenance = metrics.at("provenance");
  for (const char* key : {"suite", "build", "libraries", "machine", "date_utc", "command_line"}) {
    CHECK(provenance.contains(key));
  }

  // Without options, one NOE shortened and two preview times.
  const test_support::ProgramRun plain = run_preview(scratch, "--smoke --out " + out.string());
  REQUIRE(plain.exit_code == 0);
  const json smoke = metrics_of(out).at("settings");
  CHECK(smoke.at("previews") == 2);
  CHECK(smoke.at("preview_s") == json({0.2, 1.0}));
  CHECK(smoke.at("scenarios").size() == 1);
}

TEST_CASE("preview program: --smoke flies a scenario whose command is not a NOE as it is",
          "[experiments][preview]") {
  const TemporaryFolder scratch;
  const fs::path out = scratch / "out";
  const test_support::ProgramRun r =
      run_preview(scratch, "--smoke --scenario " + scenario_file("terrain_ridge_valley.json") +
                               " --out " + out.string());
  INFO(r.stderr_text);
  CHECK(r.stderr_text.find("--height") == std::string::npos);
  REQUIRE(r.exit_code == 0);
  const json settings = metrics_of(out).at("settings");
  CHECK(settings.at("scenarios")[0].at("duration_s") == 110.0);
}
