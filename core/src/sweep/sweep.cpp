#include "ctol/sweep/sweep.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <ctime>
#include <exception>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/simulation/integrator_registry.hpp"
#include "sweep_engine.hpp"

namespace ctol {

using nlohmann::json;

// ---- classes ----------------------------------------------------------------------------------

const char* to_string(RunClass run_class) {
  switch (run_class) {
    case RunClass::ok:
      return "ok";
    case RunClass::diverged:
      return "diverged";
    case RunClass::inversion_failed:
      return "inversion_failed";
    case RunClass::transform_infeasible:
      return "transform_infeasible";
    case RunClass::no_trim:
      return "no_trim";
    case RunClass::actuator_limits_exceeded:
      break;
  }
  return "actuator_limits_exceeded";
}

std::vector<RunClass> flown_run_classes() {
  return {RunClass::ok, RunClass::diverged, RunClass::inversion_failed,
          RunClass::transform_infeasible, RunClass::actuator_limits_exceeded};
}

std::vector<RunClass> all_run_classes() {
  std::vector<RunClass> classes = flown_run_classes();
  classes.push_back(RunClass::no_trim);
  return classes;
}

RunClass run_class_from_string(std::string_view name) {
  for (const RunClass c : all_run_classes()) {
    if (name == to_string(c)) return c;
  }
  throw InputError(
      fmt::format("unknown run class '{}' (ok, diverged, inversion_failed, transform_infeasible, "
                  "actuator_limits_exceeded, no_trim)",
                  name));
}

RunClass run_class_of(SimulationFailure failure) {
  switch (failure) {
    case SimulationFailure::transform_infeasible:
      return RunClass::transform_infeasible;
    case SimulationFailure::diverged:
    case SimulationFailure::integrator:
      break;
  }
  return RunClass::diverged;
}

namespace {

// The class of a flown run on `plant` from its summary.
void classify(CaseOutcome& outcome, const Plant& plant) {
  outcome.run_class = RunClass::ok;
  outcome.message.clear();
  if (outcome.summary->failure) {
    outcome.run_class = run_class_of(outcome.summary->failure->kind);
    outcome.message = outcome.summary->failure->message;
  } else if (plant.actuators().mode == ActuatorMode::limited && outcome.summary->actuators &&
             !outcome.summary->actuators->feasible) {
    const ActuatorReport& a = *outcome.summary->actuators;
    outcome.run_class = RunClass::actuator_limits_exceeded;
    outcome.message = fmt::format(
        "commanded beyond the limits for {:.3g} s (thrust above max), {:.3g} s (thrust below "
        "idle), {:.3g} s (elevator travel)",
        a.seconds_thrust_above_max, a.seconds_thrust_below_min, a.seconds_elevator_beyond_max);
  }
}

// The controller of a case, or the outcome inversion_failed when its design fails.
std::shared_ptr<const Controller> controller_of(const SweepCase& c, CaseOutcome& outcome) {
  if (!c.plant || !c.controller) throw InputError("sweep case: no plant or no controller");
  try {
    return c.controller();
  } catch (const InversionError& e) {
    outcome.run_class = RunClass::inversion_failed;
    outcome.message = e.what();
    return nullptr;
  }
}

CaseOutcome fly(const SweepCase& c, const Controller& controller, bool watch_limits) {
  SimulationOptions options = c.options;
  options.stop_at_failure = true;
  options.watch_limits = watch_limits;
  CaseOutcome outcome;
  outcome.summary =
      simulate_summary(*c.plant, controller, c.initial_state, options, c.fallback_pitch_rad);
  classify(outcome, *c.plant);
  return outcome;
}

}  // namespace

CaseOutcome run_case(const SweepCase& c) {
  CaseOutcome outcome;
  const std::shared_ptr<const Controller> controller = controller_of(c, outcome);
  if (!controller) return outcome;
  return fly(c, *controller, false);
}

std::pair<CaseOutcome, CaseOutcome> run_ideal_and_limited(
    const SweepCase& ideal, const std::shared_ptr<const Plant>& limited) {
  if (!ideal.plant || ideal.plant->actuators().mode != ActuatorMode::ideal || !limited ||
      limited->actuators().mode != ActuatorMode::limited || limited->actuator_state_size() != 0) {
    throw InputError(
        "run_ideal_and_limited: needs an ideal plant and a limited one without actuator dynamics");
  }
  // The ideal run watches the limits the limited plant would clamp at: they must be the same.
  const std::optional<ActuatorLimits>& watched = ideal.plant->actuators().limits;
  if (watched && watched != limited->actuators().limits) {
    throw InputError("run_ideal_and_limited: the two plants have different actuator limits");
  }
  CaseOutcome failed;
  const std::shared_ptr<const Controller> controller = controller_of(ideal, failed);
  if (!controller) return {failed, failed};
  CaseOutcome first = fly(ideal, *controller, true);
  if (first.summary->within_limits.value_or(false)) {
    CaseOutcome same = first;  // the limited plant would have let every control act unchanged
    classify(same, *limited);
    return {first, same};
  }
  SweepCase on_limited = ideal;
  on_limited.plant = limited;
  return {first, fly(on_limited, *controller, false)};
}

OdeOptions study_integrator(const std::string& setting, bool with_feedforward) {
  if (setting != fastest_equal_accuracy) return integrator_options(setting, json::object());
  if (with_feedforward) return integrator_options("cvode_adams", json::object());
  return integrator_options("verner7", {{"relative_tolerance", std::pow(10.0, -5.5)}});
}

json to_json(const CaseOutcome& o) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  json j = {{"class", to_string(o.run_class)}, {"message", o.message}};
  const RunSummary* s = o.summary ? &*o.summary : nullptr;
  j["max_total_error_m"] = number_or_null(s ? s->tracking.max_total_error_m : nan);
  j["rms_total_error_m"] = number_or_null(s ? s->tracking.rms_total_error_m : nan);
  j["failed_at_s"] = number_or_null(s && s->failure ? s->failure->time_s : nan);
  j["simulated_s"] = number_or_null(s ? s->simulated_s : nan);
  j["feasible"] = s && s->actuators ? json(s->actuators->feasible) : json(nullptr);
  return j;
}

double number_at(const json& row, const char* key) {
  const auto it = row.find(key);
  if (it == row.end() || !it->is_number()) return std::numeric_limits<double>::quiet_NaN();
  return it->get<double>();
}

// ---- randomness -------------------------------------------------------------------------------

namespace {

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

CaseRandom::CaseRandom(std::uint64_t seed, std::uint64_t case_index) {
  // Two rounds of the mixer decorrelate neighbouring seeds and indices.
  std::uint64_t s = seed;
  const std::uint64_t a = splitmix64(s);
  std::uint64_t t = a ^ (case_index * 0xd1342543de82ef95ULL + 0x632be59bd9b4e019ULL);
  state_ = splitmix64(t);
}

std::uint64_t CaseRandom::next() {
  return splitmix64(state_);
}

double CaseRandom::uniform() {
  // (k + 0.5) / 2^53: never 0 or 1, so log(u) is finite.
  return (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53;
}

double CaseRandom::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  constexpr double two_pi = 6.283185307179586476925286766559;
  const double r = std::sqrt(-2.0 * std::log(uniform()));
  const double angle = two_pi * uniform();
  spare_ = r * std::sin(angle);
  has_spare_ = true;
  return r * std::cos(angle);
}

// ---- shards and fingerprints ------------------------------------------------------------------

std::uint64_t parse_count(std::string_view text, std::uint64_t low, std::uint64_t high,
                          std::string_view what) {
  const auto fail = [&](const std::string& why) {
    return InputError(fmt::format("{}{}'{}': {}", what, what.empty() ? "" : " ", text, why));
  };
  const std::string range = fmt::format("an integer from {} to {}", low, high);
  if (text.empty() || text.find_first_not_of("0123456789") != std::string_view::npos) {
    throw fail(fmt::format("not {}", range));
  }
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error == std::errc::result_out_of_range || (error == std::errc() && value > high)) {
    throw fail(fmt::format("too large: must be {}", range));
  }
  if (error != std::errc() || end != text.data() + text.size()) {
    throw fail(fmt::format("not {}", range));
  }
  if (value < low) throw fail(fmt::format("too small: must be {}", range));
  return value;
}

Shard parse_shard(std::string_view text) {
  const auto slash = text.find('/');
  const auto fail = [&](const std::string& why) {
    return InputError(fmt::format("--shard '{}': {} (expected I/N with 0 <= I < N)", text, why));
  };
  if (slash == std::string_view::npos) throw fail("no '/'");
  std::uint64_t index = 0, count = 0;
  try {
    index = parse_count(text.substr(0, slash), 0, kMaxStudyCases - 1, "I");
    count = parse_count(text.substr(slash + 1), 1, kMaxStudyCases, "N");
  } catch (const InputError& e) {
    throw fail(e.what());
  }
  if (index >= count) throw fail("I must lie in [0, N)");
  return {static_cast<std::size_t>(index), static_cast<std::size_t>(count)};
}

void check_sweep_size(std::uint64_t cases, const Shard& shard) {
  if (cases > kMaxStudyCases) {
    throw InputError(
        fmt::format("{} cases, more than a study may have ({})", cases, kMaxStudyCases));
  }
  const std::uint64_t in_shard = shard.size_of(cases);
  if (in_shard > kMaxCasesPerRun) {
    const std::uint64_t shards = (cases + kMaxCasesPerRun - 1) / kMaxCasesPerRun;
    throw InputError(fmt::format(
        "{} cases in shard {}, more than one run holds ({}); run it in at least {} shards "
        "(--shard I/{}, docs/studies.md)",
        in_shard, to_string(shard), kMaxCasesPerRun, shards, shards));
  }
}

std::string to_string(const Shard& shard) {
  return fmt::format("{}/{}", shard.index, shard.count);
}

namespace {

std::string fnv1a64(const std::string& text) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const unsigned char c : text) {
    hash ^= c;
    hash *= 0x100000001b3ULL;
  }
  return fmt::format("{:016x}", hash);
}

}  // namespace

std::string fingerprint(const SweepStudy& study) {
  return fnv1a64(study.name() + "\n" + study.settings().dump());
}

std::string fingerprint(const SweepStudy& study, const Shard& shard) {
  return fnv1a64(fingerprint(study) + "\n" + to_string(shard));
}

// ---- time ---------------------------------------------------------------------------------------

double wall_seconds() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

ProgressLine::ProgressLine(std::string label, std::size_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled && ::isatty(STDERR_FILENO) == 1),
      start_s_(wall_seconds()) {}

void ProgressLine::update(std::size_t done) {
  if (!enabled_) return;
  const double now = wall_seconds();
  if (last_s_ >= 0.0 && now - last_s_ < 0.5 && done < total_) return;
  last_s_ = now;
  const double elapsed = now - start_s_;
  const double rate = elapsed > 0.0 ? static_cast<double>(done) / elapsed : 0.0;
  std::string eta = "-";
  if (rate > 0.0) {
    const auto left = static_cast<long>(std::lround(static_cast<double>(total_ - done) / rate));
    eta = left >= 60 ? fmt::format("{}m{:02}s", left / 60, left % 60) : fmt::format("{}s", left);
  }
  fmt::print(stderr, "\r{}: {}/{} cases, {:.2f} cases/s, ETA {}   ", label_, done, total_, rate,
             eta);
  std::fflush(stderr);
}

void ProgressLine::finish() {
  if (!enabled_) return;
  fmt::print(stderr, "\n");
}

// ---- the restart file ---------------------------------------------------------------------------

namespace {

json partial_header(const SweepStudy& study, const Shard& shard) {
  return {{"ctol_sweep", 1},
          {"study", study.name()},
          {"fingerprint", fingerprint(study)},
          {"shard", to_string(shard)},
          {"cases", study.case_count()}};
}

std::optional<std::size_t> index_of(const json& row) {
  if (!row.is_object()) return std::nullopt;
  const auto it = row.find("index");
  if (it == row.end() || !it->is_number_unsigned()) return std::nullopt;
  return it->get<std::size_t>();
}

std::optional<json> row_of_shard(const std::string& line, const SweepStudy& study,
                                 const Shard& shard) {
  json row;
  try {
    row = parse_json(line, "a row");
  } catch (const InputError&) {
    return std::nullopt;
  }
  const std::optional<std::size_t> index = index_of(row);
  if (!index || *index >= study.case_count() || !shard.contains(*index)) return std::nullopt;
  try {
    // The study's own readers of a row: a field missing or of the wrong type throws here.
    const std::vector<json> one = {row};
    study.table(one);
    study.summary(one);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  return row;
}

}  // namespace

PartialFile::PartialFile(const std::filesystem::path& path, const SweepStudy& study,
                         const Shard& shard)
    : path_(path) {
  const std::string header = partial_header(study, shard).dump();
  std::error_code error;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), error);
  bool fresh = true;
  bool rewrite = false;  // a row was dropped or a line cut short: the file is written anew
  if (std::filesystem::exists(std::filesystem::symlink_status(path))) {
    const std::string text = read_regular_file(path, kMaxJsonFileBytes, "partial results file");
    const std::size_t first_end = text.find('\n');
    if (first_end != std::string::npos) {
      fresh = false;
      if (text.substr(0, first_end) != header) {
        throw InputError(fmt::format(
            "{}: partial results of other settings ({}, expected {}); delete it or use another "
            "--out",
            path.string(), text.substr(0, std::min<std::size_t>(first_end, 160)), header));
      }
      std::set<std::size_t> seen;
      std::size_t start = first_end + 1;
      for (; start < text.size();) {
        const std::size_t end = text.find('\n', start);
        if (end == std::string::npos) break;  // cut short by a kill: dropped, run again
        std::string line = text.substr(start, end - start);
        start = end + 1;
        const std::optional<json> row = row_of_shard(line, study, shard);
        if (!row || !seen.insert(*index_of(*row)).second) {
          ++dropped_;  // no row of this shard, or its case twice: it runs again
          continue;
        }
        done_.push_back(std::move(line));
      }
      rewrite = dropped_ > 0 || start < text.size();
    }
  }
  if (fresh || rewrite) {
    std::string text = header + "\n";
    for (const std::string& line : done_) text += line + "\n";
    write_file_atomically(path, text);
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  struct stat status {};
  if (fd_ < 0 || ::fstat(fd_, &status) != 0 || !S_ISREG(status.st_mode)) {
    if (fd_ >= 0) ::close(fd_);
    throw Error(fmt::format("cannot open the partial results file '{}'", path.string()));
  }
}

PartialFile::~PartialFile() {
  if (fd_ >= 0) ::close(fd_);
}

void PartialFile::append(const std::string& row_line) {
  const std::string line = row_line + "\n";
  std::size_t written = 0;
  while (written < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + written, line.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw Error(fmt::format("cannot write '{}'", path_.string()));
    written += static_cast<std::size_t>(n);
  }
}

std::size_t row_index(const std::string& line) {
  std::optional<std::size_t> index;
  try {
    index = index_of(parse_json(line, "a row"));
  } catch (const InputError&) {
  }
  if (!index) throw InputError(fmt::format("sweep row without an index: {}", line.substr(0, 120)));
  return *index;
}

std::vector<json> rows_from_lines(const std::vector<std::string>& lines, const SweepStudy& study,
                                  const Shard& shard) {
  std::vector<json> rows;
  rows.reserve(lines.size());
  std::set<std::size_t> seen;
  for (const std::string& line : lines) {
    json row;
    try {
      row = parse_json(line, "a row");
    } catch (const InputError&) {
      throw InputError(fmt::format("{}: a row is not JSON: {}", study.name(), line.substr(0, 120)));
    }
    const std::optional<std::size_t> index = index_of(row);
    if (!index) {
      throw InputError(fmt::format("{}: a row has no case index (an unsigned integer): {}",
                                   study.name(), line.substr(0, 120)));
    }
    if (*index >= study.case_count() || !shard.contains(*index) || !seen.insert(*index).second) {
      throw InputError(fmt::format("{}: row of case {} is not expected here (shard {}, {} cases)",
                                   study.name(), *index, to_string(shard), study.case_count()));
    }
    rows.push_back(std::move(row));
  }
  std::sort(rows.begin(), rows.end(), [](const json& a, const json& b) {
    return a["index"].get<std::size_t>() < b["index"].get<std::size_t>();
  });
  return rows;
}

std::vector<std::size_t> pending_cases(const SweepStudy& study, const Shard& shard,
                                       const std::vector<std::string>& done) {
  std::set<std::size_t> finished;
  for (const std::string& line : done) finished.insert(row_index(line));
  std::vector<std::size_t> pending;
  for (std::size_t i = shard.index; i < study.case_count(); i += shard.count) {
    if (!finished.contains(i)) pending.push_back(i);
  }
  return pending;
}

// ---- the threaded engine ------------------------------------------------------------------------

namespace {

// Binds the calling thread to the k-th CPU it may run on (mod their number), as mpirun binds its
// ranks to cores. Returns the mask it had, to restore.
cpu_set_t pin_to_cpu(unsigned k) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  pthread_getaffinity_np(pthread_self(), sizeof(allowed), &allowed);
  const int count = CPU_COUNT(&allowed);
  if (count < 1) return allowed;
  int seen = 0;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (!CPU_ISSET(cpu, &allowed) || seen++ != static_cast<int>(k % static_cast<unsigned>(count))) {
      continue;
    }
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    pthread_setaffinity_np(pthread_self(), sizeof(one), &one);
    break;
  }
  return allowed;
}

// Runs `work` on `count` threads (on the calling thread when 1), thread i bound to CPU i when
// `pin`. A thread that cannot be started sets `stop`, so that those running end after their
// case, and is an Error once they have: no thread is left unjoined.
void run_on_threads(const std::string& name, unsigned count, bool pin, std::atomic<bool>& stop,
                    const std::function<void()>& work) {
  if (count == 1) {
    if (pin) {
      const cpu_set_t before = pin_to_cpu(0);
      work();
      pthread_setaffinity_np(pthread_self(), sizeof(before), &before);
    } else {
      work();
    }
    return;
  }
  std::vector<std::thread> workers;
  std::string start_failure;
  for (unsigned i = 0; i < count; ++i) {
    try {
      workers.emplace_back([&, i] {
        if (pin) pin_to_cpu(i);
        work();
      });
    } catch (const std::exception& e) {
      start_failure =
          fmt::format("{}: cannot start worker thread {} of {}: {}; ask for fewer with --threads",
                      name, i + 1, count, e.what());
      stop = true;
      break;
    }
  }
  for (std::thread& w : workers) w.join();
  if (!start_failure.empty()) throw Error(start_failure);
}

}  // namespace

SweepRows run_sweep(const SweepStudy& study, const SweepOptions& options) {
  const double wall0 = wall_seconds(), cpu0 = process_cpu_seconds();
  check_sweep_size(study.case_count(), options.shard);
  std::optional<PartialFile> partial;
  if (!options.partial_file.empty()) partial.emplace(options.partial_file, study, options.shard);
  std::vector<std::string> lines = partial ? partial->done() : std::vector<std::string>{};
  const std::vector<std::size_t> pending = pending_cases(study, options.shard, lines);

  SweepRows result;
  result.dropped = partial ? partial->dropped() : 0;
  result.resumed = lines.size();
  result.computed = pending.size();
  const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
  const unsigned wanted = options.threads == 0 ? hardware : options.threads;
  result.workers = static_cast<unsigned>(
      std::max<std::size_t>(1, std::min<std::size_t>(wanted, pending.size())));

  std::vector<std::string> new_lines(pending.size());
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;  // the partial file, the progress line, the first error
  std::exception_ptr first_error;
  std::size_t finished = 0;
  ProgressLine progress(study.name(), pending.size(), options.progress);
  auto work = [&] {
    while (!stop) {
      const std::size_t k = next++;
      if (k >= pending.size()) return;
      try {
        const json row = study.run_case(pending[k]);
        if (row.value("index", json()) != json(pending[k])) {
          throw Error(
              fmt::format("{}: row of case {} has the wrong index", study.name(), pending[k]));
        }
        new_lines[k] = row.dump();
        const std::lock_guard<std::mutex> lock(mutex);
        if (partial) partial->append(new_lines[k]);
        progress.update(++finished);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!first_error) first_error = std::current_exception();
        stop = true;
      }
    }
  };
  run_on_threads(study.name(), result.workers, options.pin_threads, stop, work);
  progress.finish();
  if (first_error) std::rethrow_exception(first_error);
  lines.insert(lines.end(), new_lines.begin(), new_lines.end());
  // Every row goes through its text, fresh or resumed: the same bytes whatever the history.
  result.rows = rows_from_lines(lines, study, options.shard);
  result.wall_s = wall_seconds() - wall0;
  result.cpu_s = process_cpu_seconds() - cpu0;
  return result;
}

// ---- results and merging ------------------------------------------------------------------------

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

void merge_sweep_folders(const std::vector<std::filesystem::path>& shards,
                         const std::filesystem::path& out, const StudyFactory& make_study) {
  if (shards.empty()) throw InputError("merge: no shard folders given");
  std::unique_ptr<SweepStudy> study;
  std::string first_fingerprint;
  std::size_t count = 0;
  std::set<std::size_t> seen;
  std::vector<std::string> lines;
  std::map<std::size_t, json> shard_provenance;  // by shard index
  for (const std::filesystem::path& folder : shards) {
    const json metrics = read_json(folder / "metrics.json");
    if (!metrics.is_object() || !metrics.contains("sweep") || !metrics["sweep"].is_object() ||
        !metrics.contains("settings")) {
      throw InputError(fmt::format("merge: '{}' holds no sweep results", folder.string()));
    }
    const json& sweep = metrics["sweep"];
    const std::string name = string_field(sweep, "study", folder);
    const std::string print = string_field(sweep, "fingerprint", folder);
    if (!study) {
      study = make_study(name, metrics["settings"]);
      first_fingerprint = print;
      if (fingerprint(*study) != first_fingerprint) {
        throw InputError(
            fmt::format("merge: '{}': its settings do not give its fingerprint", folder.string()));
      }
      check_sweep_size(study->case_count(), Shard{});
    }
    if (print != first_fingerprint || name != study->name()) {
      throw InputError(fmt::format("merge: '{}' is of another study or other settings than '{}'",
                                   folder.string(), shards.front().string()));
    }
    const Shard shard = shard_of(sweep, *study, folder);
    if (seen.empty()) count = shard.count;
    if (shard.count != count || !seen.insert(shard.index).second) {
      throw InputError(fmt::format("merge: '{}' is shard {}, which does not fit shards of {}",
                                   folder.string(), to_string(shard), count));
    }
    if (unsigned_field(sweep, "cases", folder) != study->case_count()) {
      throw InputError(fmt::format("merge: '{}': metrics.json sweep.cases is not the study's {}",
                                   folder.string(), study->case_count()));
    }
    shard_provenance[shard.index] = metrics.value(kProvenanceKey, json(nullptr));
    std::vector<std::string> rows = read_lines(folder / "rows.jsonl");
    if (unsigned_field(sweep, "rows", folder) != rows.size()) {
      throw InputError(fmt::format("merge: '{}': rows.jsonl holds {} rows, metrics.json says {}",
                                   folder.string(), rows.size(), sweep["rows"].dump()));
    }
    rows_from_lines(rows, *study, shard);  // each row belongs to its shard, once
    lines.insert(lines.end(), rows.begin(), rows.end());
  }
  if (seen.size() != count) {
    throw InputError(fmt::format("merge: {} of {} shards given", seen.size(), count));
  }
  const std::vector<json> rows = rows_from_lines(lines, *study, Shard{});
  if (rows.size() != study->case_count()) {
    throw InputError(fmt::format("merge: {} of {} cases present (was a shard interrupted?)",
                                 rows.size(), study->case_count()));
  }
  // The merged file's block is the merge run's; it keeps the shards' blocks, which say what
  // made the rows.
  ResultFolder folder(out, study->name());
  write_sweep_results(*study, Shard{}, rows, folder.staging());
  json merged = read_json(folder.file("metrics.json"));
  merged[kProvenanceKey]["shards"] = json::array();
  for (const auto& [index, block] : shard_provenance)
    merged[kProvenanceKey]["shards"].push_back(block);
  write_json(folder.file("metrics.json"), merged);
  folder.commit();
}

}  // namespace ctol
