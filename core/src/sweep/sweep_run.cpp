#include "ctol/sweep/sweep_run.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <pthread.h>
#include <sched.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "sweep_engine.hpp"

namespace ctol {

using nlohmann::json;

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
        const json row = study.compute_row(pending[k]);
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

}  // namespace ctol
