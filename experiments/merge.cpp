// `build/merge --out DIR SHARD_DIR...`: combines the folders of a sweep run in shards
// (envelope, robustness, turbulence, ilc or scoreboard with --shard I/N) into the files one
// unsharded run writes, byte for byte (the scoreboard's CPU times are those of the shard that ran
// each cell). With --smoke it checks itself: a tiny envelope run whole and in two shards, merged.
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "ctol/falsification/falsification_campaign.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/foundation/exit_codes.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/result_folder.hpp"
#include "ctol/scoreboard/scoreboard_study.hpp"
#include "ctol/studies/envelope_study.hpp"
#include "ctol/studies/ilc_study.hpp"
#include "ctol/studies/robustness_study.hpp"
#include "ctol/studies/turbulence_study.hpp"
#include "ctol/sweep/sweep.hpp"
#include "experiment_common.hpp"

namespace {

using namespace ctol;

std::unique_ptr<SweepStudy> make_study(const std::string& name, const nlohmann::json& settings) {
  if (name == "envelope") {
    return std::make_unique<EnvelopeStudy>(envelope_settings_from_json(settings));
  }
  if (name == "robustness") {
    return std::make_unique<RobustnessStudy>(robustness_settings_from_json(settings));
  }
  if (name == "turbulence") {
    return std::make_unique<TurbulenceStudy>(turbulence_settings_from_json(settings));
  }
  if (name == "ilc") return std::make_unique<IlcStudy>(ilc_settings_from_json(settings));
  if (name == "scoreboard") return ScoreboardStudy::from_settings(settings);
  if (name == "falsification") return FalsificationCampaign::from_settings(settings);
  throw InputError(
      fmt::format("merge: unknown study '{}' (envelope, robustness, turbulence, ilc, scoreboard, "
                  "falsification)",
                  name));
}

// A file's bytes; metrics.json's without its provenance block, which names each run.
std::string contents(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (path.filename() == "metrics.json") {
    return without_provenance(nlohmann::json::parse(text.str())).dump(2) + "\n";
  }
  return text.str();
}

// A folder of merge --smoke results written without the result-folder marker: only the
// subfolders whole, shard0, shard1 and merged, each with only the three sweep files (and their
// temporaries; merged also its marker), and the lock file of the merged folder. It is what a run of
// the smoke test writes, so it may be replaced.
bool unmarked_smoke_results(const std::filesystem::path& out) {
  std::error_code error;
  if (!std::filesystem::is_directory(std::filesystem::symlink_status(out, error)) ||
      std::filesystem::exists(out / ResultFolder::kMarker, error)) {
    return false;
  }
  const std::set<std::string> folders = {"whole", "shard0", "shard1", "merged"};
  const std::set<std::string> files = {"rows.jsonl", "cells.csv", "metrics.json"};
  for (const auto& entry : std::filesystem::directory_iterator(out, error)) {
    if (entry.path().filename() == ".merged.lock" && entry.is_regular_file()) continue;
    if (!folders.contains(entry.path().filename().string()) || entry.is_symlink() ||
        !entry.is_directory()) {
      return false;
    }
    for (const auto& file : std::filesystem::directory_iterator(entry.path(), error)) {
      std::string name = file.path().filename().string();
      if (const auto tmp = name.rfind(".tmp"); tmp != std::string::npos) name.resize(tmp);
      if (!(files.contains(name) || name == ResultFolder::kMarker) || file.is_symlink() ||
          !file.is_regular_file()) {
        return false;
      }
    }
  }
  return !error;
}

// The smoke test: the merged files must equal the unsharded ones, byte for byte (metrics.json
// outside its provenance block). Everything goes into one result folder, `out`, committed whole
// like any other program's.
void self_check(const std::filesystem::path& out) {
  if (unmarked_smoke_results(out)) std::filesystem::remove_all(out);
  ResultFolder folder(out, "merge");
  const EnvelopeStudy study(envelope_smoke_settings());
  const auto whole = folder.file("whole");
  write_sweep_results(study, Shard{}, run_sweep(study).rows, whole);
  std::vector<std::filesystem::path> shards;
  for (std::size_t i = 0; i < 2; ++i) {
    SweepOptions options;
    options.shard = Shard{i, 2};
    shards.push_back(folder.file(fmt::format("shard{}", i)));
    write_sweep_results(study, options.shard, run_sweep(study, options).rows, shards.back());
  }
  const auto merged = folder.file("merged");
  merge_sweep_folders(shards, merged, make_study);
  for (const char* file : {"rows.jsonl", "cells.csv", "metrics.json"}) {
    if (contents(whole / file) != contents(merged / file)) {
      throw Error(fmt::format("merged {} differs from the unsharded run's", file));
    }
  }
  folder.commit();
  fmt::print("merge: 2 shards of the smoke envelope merged into the unsharded files\n");
}

// One line on stderr, whatever the message quotes.
void print_error(const std::string& what) {
  fmt::print(stderr, "merge: error: {}\n", experiments::one_line(what));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Merge the shard folders of a sweep into one result folder", "merge"};
  std::filesystem::path out;
  std::vector<std::filesystem::path> shards;
  bool smoke = false;
  app.add_option("--out", out, "folder for the merged results");
  app.add_option("shards", shards, "the shard folders (--out of each --shard I/N run)");
  app.add_flag("--smoke", smoke, "check merging on a tiny envelope (needs only --out)");
  try {
    app.parse(argc, argv);
    if (out.empty()) throw InputError("--out is required");
    if (!smoke && shards.empty()) throw InputError("no shard folders given");
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    print_error(e.what());
    return kBadCommandLine;
  } catch (const InputError& e) {
    print_error(e.what());
    return kBadCommandLine;
  }
  try {
    if (smoke) {
      self_check(out);
    } else {
      merge_sweep_folders(shards, out, make_study);
      fmt::print("merge: {} shards merged into {}\n", shards.size(), out.string());
    }
    return kSucceeded;
  } catch (const std::exception& e) {
    print_error(e.what());
    return kRunFailed;
  }
}
