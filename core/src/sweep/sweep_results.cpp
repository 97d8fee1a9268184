#include "ctol/sweep/sweep_results.hpp"

#include <fstream>
#include <string>

#include <pthread.h>
#include <signal.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/results/provenance.hpp"
#include "ctol/results/result_folder.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/sweep/option_values.hpp"

namespace ctol {

using nlohmann::json;

void write_sweep_results(const SweepStudy& study, const Shard& shard, const std::vector<json>& rows,
                         const std::filesystem::path& folder) {
  std::string text;
  for (const json& row : rows) text += row.dump() + "\n";
  json sweep = {{"study", study.name()},
                {"fingerprint", fingerprint(study)},
                {"cases", study.case_count()},
                {"rows", rows.size()}};
  if (shard.count > 1) {
    sweep["shard"] = {
        {"index", shard.index}, {"count", shard.count}, {"fingerprint", fingerprint(study, shard)}};
  }
  const json document = {
      {"sweep", sweep}, {"settings", study.settings()}, {"summary", study.summary(rows)}};
  // The summary first checks the rows; the files follow only when all of them can be made.
  const std::string table = study.table(rows);
  write_file_atomically(folder / "rows.jsonl", text);
  write_file_atomically(folder / study.table_file(), table);
  write_json(folder / "metrics.json", with_provenance(document));
  for (const auto& [name, contents] : study.extra_files(rows)) {
    write_file_atomically(folder / name, contents);
  }
}

namespace {

// Holds SIGTERM, SIGINT and SIGHUP back from the calling thread while it lives; one that came
// meanwhile is delivered when it ends.
class HeldTerminationSignals {
 public:
  HeldTerminationSignals() {
    sigset_t held;
    sigemptyset(&held);
    for (int s : {SIGTERM, SIGINT, SIGHUP}) sigaddset(&held, s);
    pthread_sigmask(SIG_BLOCK, &held, &before_);
  }
  ~HeldTerminationSignals() { pthread_sigmask(SIG_SETMASK, &before_, nullptr); }
  HeldTerminationSignals(const HeldTerminationSignals&) = delete;
  HeldTerminationSignals& operator=(const HeldTerminationSignals&) = delete;

 private:
  sigset_t before_{};
};

}  // namespace

void commit_sweep_results(const SweepStudy& study, const Shard& shard,
                          const std::vector<json>& rows, const std::filesystem::path& out,
                          const std::filesystem::path& partial_file) {
  ResultFolder folder(out, study.name());
  write_sweep_results(study, shard, rows, folder.staging());
  if (partial_file.empty()) {
    folder.commit();
    return;
  }
  // The new set and no restart file, or the old set and the restart file: a signal between the
  // two steps would leave a restart file of a committed run.
  const HeldTerminationSignals held;
  folder.commit();
  std::error_code ignored;
  std::filesystem::remove(partial_file, ignored);
}

std::filesystem::path sweep_partial_file(const std::filesystem::path& out) {
  const std::filesystem::path folder = result_folder_path(out);
  return folder.parent_path() / (folder.filename().string() + ".partial.jsonl");
}

bool remove_committed_partial_file(const std::filesystem::path& out) {
  const std::filesystem::path partial = sweep_partial_file(out);
  const std::filesystem::path metrics_file = result_folder_path(out) / "metrics.json";
  std::error_code error;
  if (!std::filesystem::is_regular_file(partial, error) ||
      !std::filesystem::is_regular_file(metrics_file, error)) {
    return false;
  }
  try {
    std::ifstream in(partial, std::ios::binary);
    std::string header;
    std::getline(in, header);
    const json first = parse_json(header, "a restart file header");
    const json sweep = read_json(metrics_file).at("sweep");
    const json shard = sweep.contains("shard") ? sweep.at("shard") : json();
    const std::string committed_shard =
        shard.is_null() ? "0/1"
                        : fmt::format("{}/{}", shard.at("index").get<std::size_t>(),
                                      shard.at("count").get<std::size_t>());
    const Shard parsed = parse_shard(committed_shard);
    const bool same = first.at("study") == sweep.at("study") &&
                      first.at("fingerprint") == sweep.at("fingerprint") &&
                      first.at("shard") == committed_shard &&
                      first.at("cases") == sweep.at("cases") &&
                      sweep.at("rows").get<std::uint64_t>() ==
                          parsed.size_of(sweep.at("cases").get<std::uint64_t>());
    if (!same) return false;
  } catch (const std::exception&) {
    return false;  // not a pair this function recognises: left for the run to judge
  }
  return std::filesystem::remove(partial, error);
}

}  // namespace ctol
