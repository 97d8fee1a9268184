#include "ctol/sweep/sweep_merge.hpp"

#include <map>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/result_folder.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/sweep/sweep_results.hpp"
#include "partial_file.hpp"

namespace ctol {

using nlohmann::json;

namespace {

std::vector<std::string> read_lines(const std::filesystem::path& path) {
  const std::string text = read_regular_file(path, kMaxJsonFileBytes, "rows file");
  std::vector<std::string> lines;
  for (std::size_t start = 0; start < text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    if (end > start) lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

// A field of a shard folder's metrics.json "sweep": an unsigned integer or a string, else
// InputError naming the folder and the field.
std::uint64_t unsigned_field(const json& object, const char* key,
                             const std::filesystem::path& folder) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number_unsigned()) {
    throw InputError(
        fmt::format("merge: '{}': metrics.json sweep.{} is missing or not an unsigned "
                    "integer",
                    folder.string(), key));
  }
  return it->get<std::uint64_t>();
}

std::string string_field(const json& object, const char* key, const std::filesystem::path& folder) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_string()) {
    throw InputError(fmt::format("merge: '{}': metrics.json sweep.{} is missing or not a string",
                                 folder.string(), key));
  }
  return it->get<std::string>();
}

// The shard a folder holds, every field checked before anything divides by its count.
Shard shard_of(const json& sweep, const SweepStudy& study, const std::filesystem::path& folder) {
  if (!sweep.contains("shard")) return Shard{};
  const json& entry = sweep["shard"];
  if (!entry.is_object()) {
    throw InputError(
        fmt::format("merge: '{}': metrics.json sweep.shard is not an object", folder.string()));
  }
  const std::uint64_t index = unsigned_field(entry, "index", folder);
  const std::uint64_t count = unsigned_field(entry, "count", folder);
  if (count < 1 || count > kMaxStudyCases || index >= count) {
    throw InputError(fmt::format("merge: '{}': metrics.json names shard {}/{}, which is no shard",
                                 folder.string(), index, count));
  }
  const Shard shard{static_cast<std::size_t>(index), static_cast<std::size_t>(count)};
  if (string_field(entry, "fingerprint", folder) != fingerprint(study, shard)) {
    throw InputError(
        fmt::format("merge: '{}': its shard {} does not give its shard fingerprint (edited?)",
                    folder.string(), to_string(shard)));
  }
  return shard;
}

}  // namespace

namespace {

// What the shard folders read so far hold.
struct MergedShards {
  std::unique_ptr<SweepStudy> study;                  // of the first folder
  std::string fingerprint;                            // of the first folder
  std::size_t count = 0;                              // shards in the study
  std::map<std::size_t, std::filesystem::path> seen;  // shard indexes read, and their folders
  std::vector<std::string> lines;                     // their rows
  std::map<std::size_t, json> provenance;             // by shard index
};

// Reads one shard folder into `merged`, checked against the folders before it (`first` names
// the first of them).
void add_shard_folder(MergedShards& merged, const std::filesystem::path& folder,
                      const std::filesystem::path& first, const StudyFactory& make_study) {
  const json metrics = read_json(folder / "metrics.json");
  if (!metrics.is_object() || !metrics.contains("sweep") || !metrics["sweep"].is_object() ||
      !metrics.contains("settings")) {
    throw InputError(fmt::format("merge: '{}' holds no sweep results", folder.string()));
  }
  const json& sweep = metrics["sweep"];
  const std::string name = string_field(sweep, "study", folder);
  const std::string print = string_field(sweep, "fingerprint", folder);
  if (!merged.study) {
    merged.study = make_study(name, metrics["settings"]);
    merged.fingerprint = print;
    if (fingerprint(*merged.study) != merged.fingerprint) {
      throw InputError(
          fmt::format("merge: '{}': its settings do not give its fingerprint", folder.string()));
    }
    check_sweep_size(merged.study->case_count(), Shard{});
  }
  const SweepStudy& study = *merged.study;
  if (print != merged.fingerprint || name != study.name()) {
    throw InputError(fmt::format("merge: '{}' is of another study or other settings than '{}'",
                                 folder.string(), first.string()));
  }
  const Shard shard = shard_of(sweep, study, folder);
  if (merged.seen.empty()) merged.count = shard.count;
  const auto earlier = merged.seen.find(shard.index);
  if (shard.count == merged.count && earlier != merged.seen.end()) {
    throw InputError(fmt::format("merge: '{}' is shard {}, as is '{}': a shard given twice",
                                 folder.string(), to_string(shard), earlier->second.string()));
  }
  if (shard.count != merged.count) {
    throw InputError(fmt::format("merge: '{}' is shard {}, which does not fit shards of {}",
                                 folder.string(), to_string(shard), merged.count));
  }
  merged.seen.emplace(shard.index, folder);
  if (unsigned_field(sweep, "cases", folder) != study.case_count()) {
    throw InputError(fmt::format("merge: '{}': metrics.json sweep.cases is not the study's {}",
                                 folder.string(), study.case_count()));
  }
  merged.provenance[shard.index] = metrics.value(kProvenanceKey, json(nullptr));
  std::vector<std::string> rows = read_lines(folder / "rows.jsonl");
  if (unsigned_field(sweep, "rows", folder) != rows.size()) {
    throw InputError(fmt::format("merge: '{}': rows.jsonl holds {} rows, metrics.json says {}",
                                 folder.string(), rows.size(), sweep["rows"].dump()));
  }
  rows_from_lines(rows, study, shard);  // each row belongs to its shard, once
  merged.lines.insert(merged.lines.end(), rows.begin(), rows.end());
}

}  // namespace

void merge_sweep_folders(const std::vector<std::filesystem::path>& shards,
                         const std::filesystem::path& out, const StudyFactory& make_study) {
  if (shards.empty()) throw InputError("merge: no shard folders given");
  MergedShards merged;
  for (const std::filesystem::path& folder : shards) {
    add_shard_folder(merged, folder, shards.front(), make_study);
  }
  if (merged.seen.size() != merged.count) {
    throw InputError(fmt::format("merge: {} of {} shards given", merged.seen.size(), merged.count));
  }
  const SweepStudy& study = *merged.study;
  const std::vector<json> rows = rows_from_lines(merged.lines, study, Shard{});
  if (rows.size() != study.case_count()) {
    throw InputError(fmt::format("merge: {} of {} cases present (was a shard interrupted?)",
                                 rows.size(), study.case_count()));
  }
  // The merged file's block is the merge run's; it keeps the shards' blocks, which say what
  // made the rows.
  ResultFolder folder(out, study.name());
  write_sweep_results(study, Shard{}, rows, folder.staging());
  json document = read_json(folder.file("metrics.json"));
  document[kProvenanceKey]["shards"] = json::array();
  for (const auto& [index, block] : merged.provenance) {
    document[kProvenanceKey]["shards"].push_back(block);
  }
  write_json(folder.file("metrics.json"), document);
  folder.commit();
}

}  // namespace ctol
