// Studies at scale: a sweep runs many independent cases on every core, restartably, in shards
// across machines, and always gives the same rows, because each row is a pure function of the
// study's settings and the case index (never of the thread, the shard or the order of work).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/control/controller.hpp"
#include "ctol/model/plant.hpp"
#include "ctol/simulation/simulation.hpp"

namespace ctol {

// ---- one closed-loop case and its class --------------------------------------------------------

// What became of a run. A method breaking down is a result of a study, not an error.
enum class RunClass {
  ok,
  diverged,              // pitch or error past the run's limits, or the integrator gave up
  inversion_failed,      // the stable inversion behind the feedforward found no bounded solution
  transform_infeasible,  // the control transform (13)-(14) had no physical solution mid-run
  actuator_limits_exceeded,  // limited actuators: the commanded controls went beyond a limit
  no_trim,  // the true (perturbed) aircraft has no level trim to start from, or its data leave
            // the model: nothing was flown
};
const char* to_string(RunClass run_class);
RunClass run_class_from_string(std::string_view name);  // InputError naming the known ones
std::vector<RunClass> all_run_classes();
// The classes a run can end in once it has a level trim to start from (all but no_trim).
std::vector<RunClass> flown_run_classes();
// integrator -> diverged (CVODE gives up when the state runs away), the others by name.
RunClass run_class_of(SimulationFailure failure);

struct SweepCase {
  std::shared_ptr<const Plant> plant;
  // Builds (or hands out a shared) controller; an InversionError it throws is the case's result
  // (inversion_failed). Controllers are used read-only, so one may serve many threads.
  std::function<std::shared_ptr<const Controller>()> controller;
  State initial_state;
  SimulationOptions options;        // stop_at_failure is forced on: a failure is a result
  double fallback_pitch_rad = 0.0;  // summarize(): pitch deviation without a theta*
};

struct CaseOutcome {
  RunClass run_class = RunClass::ok;
  std::string message;                // why it failed; empty when ok
  std::optional<RunSummary> summary;  // absent when no controller could be built
};

// Runs one case and classifies it: a failure of the simulation by its kind, an InversionError
// of the controller's design as inversion_failed, a limited plant whose controller asked for
// more than its limits (ActuatorReport::feasible false) as actuator_limits_exceeded. Other
// errors (bad input, a bug) propagate.
CaseOutcome run_case(const SweepCase& sweep_case);

// A case on an ideal plant, and the same case on `limited`: the same aircraft and limits,
// limited actuators without dynamics. When no evaluation of the ideal run (right-hand side or
// output) asked for controls beyond the limits (Plant::within_limits), the limited plant lets
// every control act unchanged, so its run would evaluate the same right-hand side at the same
// points and give the same numbers bit for bit: its outcome is the ideal run's, classified for
// the limited plant, and it is not flown. Otherwise both are flown. InputError for other plants.
std::pair<CaseOutcome, CaseOutcome> run_ideal_and_limited(
    const SweepCase& ideal, const std::shared_ptr<const Plant>& limited);

// A study's integrator setting is a registered integrator's name (every run with its default
// tolerances) or this one: per run, the fastest setting that the work-precision data shows to be
// at least as accurate as the figures' (docs/performance.md): verner7 at rtol 10^-5.5 for
// feedback-only runs; cvode_adams at rtol 1e-10, the figures' own, for runs with a feedforward,
// whose theta*(t) (a quintic Hermite on a 0.01 s grid) holds the high-order methods to small steps.
inline constexpr std::string_view fastest_equal_accuracy = "fastest_equal_accuracy";
// The integrator of one run of a study under `setting`; InputError for an unknown name.
OdeOptions study_integrator(const std::string& setting, bool with_feedforward);

// {"class", "message", "max_total_error_m", "rms_total_error_m", "failed_at_s", "simulated_s",
// "feasible"}; unknown numbers are null (read back as NaN by number_at).
nlohmann::json to_json(const CaseOutcome& outcome);
// A number of a row: null (JSON's NaN) and a missing key give NaN.
double number_at(const nlohmann::json& row, const char* key);

// ---- deterministic randomness
// --------------------------------------------------------------------

// SplitMix64 (Steele, Lea, Flood 2014) seeded by (seed, case index) only, so a case draws the
// same numbers whichever thread, rank or shard runs it. Normals by Box-Muller from its own
// uniforms: no std:: distribution, whose algorithm differs between standard libraries.
class CaseRandom {
 public:
  CaseRandom(std::uint64_t seed, std::uint64_t case_index);
  std::uint64_t next();
  double uniform();  // in (0, 1), 53 random bits
  double normal();   // N(0, 1)

 private:
  std::uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// ---- the sweep engine
// -----------------------------------------------------------------------------

// ---- counts and sizes ----------------------------------------------------------------------

// The one reader of every count the suite is given (--samples, --grid, --shard, --seed, a case
// index, ...): decimal digits only (no sign, space or exponent), the value in [low, high], never
// wrapped around. Anything else is InputError, one line: "<what> '<text>': <why>" (without
// "<what> " when `what` is empty).
std::uint64_t parse_count(std::string_view text, std::uint64_t low, std::uint64_t high,
                          std::string_view what);

// A sweep keeps the row of every case it runs in memory until it commits them (about 12 kB of
// memory per envelope row and 8 kB per robustness row: 1e5 rows are about 1.2 GB), and its
// bookkeeping grows with the cases of the study. Beyond these a study
// is refused before any work: a larger one runs in shards (--shard I/N) of at most
// kMaxCasesPerRun cases each, on one machine after another or on many.
inline constexpr std::uint64_t kMaxStudyCases = 1'000'000'000;
inline constexpr std::uint64_t kMaxCasesPerRun = 100'000;  // of one run, one shard, one merge

// Cases with index = index (mod count) of a sweep split in `count` pieces.
struct Shard {
  std::size_t index = 0;
  std::size_t count = 1;
  bool contains(std::size_t case_index) const { return case_index % count == index; }
  // How many of `cases` (indexes 0 .. cases-1) belong to the shard.
  std::uint64_t size_of(std::uint64_t cases) const {
    return cases > index ? (cases - index - 1) / count + 1 : 0;
  }
};
// "I/N" with 0 <= I < N <= kMaxStudyCases; anything else is InputError with one line saying
// what is wrong.
Shard parse_shard(std::string_view text);
std::string to_string(const Shard& shard);

// InputError (one line with the numbers, the limit and the shards it needs) when a study of
// `cases` cases exceeds kMaxStudyCases, or its shard more than kMaxCasesPerRun.
void check_sweep_size(std::uint64_t cases, const Shard& shard);

// A study: a fixed list of cases, the row of each (a JSON object with "index"), and the files a
// set of rows makes. Everything is computed from the rows alone, so a merge of shards writes
// the same bytes as one run.
class SweepStudy {
 public:
  virtual ~SweepStudy() = default;
  virtual std::string name() const = 0;         // "envelope", "robustness"
  virtual nlohmann::json settings() const = 0;  // all the rows depend on
  virtual std::size_t case_count() const = 0;
  // The row of one case; called from several threads at once, so it shares only const data.
  virtual nlohmann::json run_case(std::size_t index) const = 0;
  virtual std::string table_file() const = 0;  // e.g. "cells.csv"
  // From rows sorted by index (all cases, or one shard's): the CSV and the summary.
  virtual std::string table(const std::vector<nlohmann::json>& rows) const = 0;
  virtual nlohmann::json summary(const std::vector<nlohmann::json>& rows) const = 0;
  // Further files of the results (name, text), made from the settings and the rows alone.
  virtual std::vector<std::pair<std::string, std::string>> extra_files(
      const std::vector<nlohmann::json>& /*rows*/) const {
    return {};
  }
};

// 16 hex digits: FNV-1a 64 of the study's name and settings (compact JSON, sorted keys).
std::string fingerprint(const SweepStudy& study);
// The same of the study's fingerprint and the shard "I/N": what a shard folder's metrics.json
// records of its shard, so that an edited index or count is found.
std::string fingerprint(const SweepStudy& study, const Shard& shard);

struct SweepOptions {
  unsigned threads = 0;  // 0: std::thread::hardware_concurrency()
  Shard shard;
  // Restart file: rows are appended (one line each, written at once) as they finish; a rerun
  // with the same settings and shard skips them. Empty: none.
  std::filesystem::path partial_file;
  bool progress = true;  // a progress line on stderr (rate, ETA), only when it is a terminal
  // Bind worker i to the i-th CPU the process may use (as mpirun binds ranks to cores). On a
  // machine shared with other jobs this can decide the share of the CPU a sweep gets.
  bool pin_threads = false;
};

struct SweepRows {
  std::vector<nlohmann::json> rows;  // the shard's rows, sorted by index
  std::size_t resumed = 0;           // read from the partial file
  std::size_t computed = 0;          // run now
  std::size_t dropped = 0;           // lines of the partial file that were no row of the shard
  unsigned workers = 0;              // threads (or threads x ranks) that ran them
  double wall_s = 0.0;
  double cpu_s = 0.0;  // of this process, all threads
};

// Runs the shard's cases on `threads` workers (std::thread, each taking the next case from an
// atomic counter), storing every row by case index. The first error of a worker stops the
// others and is rethrown; the rows done so far stay in the partial file. A worker thread that
// cannot be started (no memory, a process limit) is an Error after the others have stopped.
// A restart-file row that is not a row of this study's shard (no unsigned integer "index", an
// index out of range, of another shard or given twice, a row the study's table cannot read) is
// dropped when the file is read, counted in `dropped`, and its case runs again.
SweepRows run_sweep(const SweepStudy& study, const SweepOptions& options = {});

// Writes the results of `rows` (sorted by index) to `folder`: rows.jsonl (one row per line),
// the study's table, and metrics.json ({"sweep": study, fingerprint, cases, rows, shard when
// count > 1; "settings"; "summary"}), each to a temporary and renamed.
void write_sweep_results(const SweepStudy& study, const Shard& shard,
                         const std::vector<nlohmann::json>& rows,
                         const std::filesystem::path& folder);

// Writes the results of `rows` into the result folder `out` as one commit (ResultFolder: the
// files go to a staging folder that replaces `out` whole, so `out` never holds a mix of runs).
// A `partial_file` given is removed right after the commit, with SIGTERM, SIGINT and SIGHUP held
// back from the commit until it is gone.
void commit_sweep_results(const SweepStudy& study, const Shard& shard,
                          const std::vector<nlohmann::json>& rows, const std::filesystem::path& out,
                          const std::filesystem::path& partial_file = {});

// The restart file of a sweep into result folder `out`: beside it, `<out>.partial.jsonl` (inside
// it would be lost when the folder is replaced whole, and would make it a folder of no run).
// `out` is normalised first (result_folder_path): "--out ." or "D/sub/.." name the folder they
// resolve to, and the file lands beside that folder.
std::filesystem::path sweep_partial_file(const std::filesystem::path& out);

// Removes the restart file beside `out` when `out` already holds that run committed whole (the
// study, fingerprint and shard of its header are those of out/metrics.json, with every row of the
// shard): a kill between the commit and the removal leaves it, and it would refuse a later run
// of other settings. Returns whether it removed one.
bool remove_committed_partial_file(const std::filesystem::path& out);

// Builds a study from what metrics.json records of it (name, settings).
using StudyFactory = std::function<std::unique_ptr<SweepStudy>(const std::string& name,
                                                               const nlohmann::json& settings)>;

// Combines shard folders written by write_sweep_results into result folder `out` (one commit),
// byte for byte what one unsharded run writes. Throws InputError (one line) when the folders are
// of different studies or settings, a field of a metrics.json is missing, of the wrong type or
// out of its range (a shard count of 0, an index past it, a shard fingerprint that does not
// match), a shard is missing or twice, a row is missing, or the study has more than
// kMaxCasesPerRun cases.
void merge_sweep_folders(const std::vector<std::filesystem::path>& shards,
                         const std::filesystem::path& out, const StudyFactory& make_study);

}  // namespace ctol
