#include "ctol/sweep/sweep_mpi.hpp"

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <mpi.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "sweep_engine.hpp"

namespace ctol {
namespace {

// Worker -> rank 0: a request for a case (empty), a finished row (which also asks for the next),
// an error. Rank 0 -> worker: a case index, or -1 when there is none left.
constexpr int kRequestTag = 1;
constexpr int kRowTag = 2;
constexpr int kErrorTag = 3;
constexpr int kWorkTag = 4;

// Polling with a short sleep instead of a blocking receive: OpenMPI spins in a blocking call,
// which would take the core from this rank's own compute thread.
void pause_briefly() {
  std::this_thread::sleep_for(std::chrono::microseconds(200));
}

std::string what_of(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "unknown error";
  }
}

void send_text(const std::string& text, int destination, int tag) {
  MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, destination, tag, MPI_COMM_WORLD);
}

// Starts `count` threads running `body`; a thread that cannot be started is reported to
// `failed` (its message) instead of escaping, so that no thread is left unjoined.
void start_threads(std::vector<std::thread>& threads, unsigned count,
                   const std::function<void()>& body,
                   const std::function<void(const std::string&)>& failed) {
  for (unsigned i = 0; i < count; ++i) {
    try {
      threads.emplace_back(body);
    } catch (const std::exception& e) {
      failed(fmt::format("cannot start worker thread {} of {}: {}; ask for fewer with --threads",
                         i + 1, count, e.what()));
    }
  }
}

// Rank 0: serves the queue to the other ranks' threads while its own threads compute. After the
// first error (of its own threads or of a rank) it hands out no more cases; it returns once every
// slot has been told to stop, with that error in `first_error`.
std::vector<std::string> serve(const SweepStudy& study, const std::vector<std::size_t>& pending,
                               PartialFile* partial, unsigned local_threads, int remote_slots,
                               bool show_progress, std::string& first_error) {
  std::mutex mutex;
  std::size_t next = 0, finished = 0;
  std::vector<std::string> lines;
  ProgressLine progress(study.name(), pending.size(), show_progress);
  const auto record_error = [&](int rank, const std::string& what) {
    const std::lock_guard<std::mutex> lock(mutex);
    if (first_error.empty()) first_error = fmt::format("rank {}: {}", rank, what);
  };
  auto take = [&]() -> long long {
    const std::lock_guard<std::mutex> lock(mutex);
    if (!first_error.empty()) return -1;
    return next < pending.size() ? static_cast<long long>(pending[next++]) : -1;
  };
  auto record = [&](std::string line) {
    const std::lock_guard<std::mutex> lock(mutex);
    if (partial) partial->append(line);
    lines.push_back(std::move(line));
    progress.update(++finished);
  };
  std::vector<std::thread> threads;
  start_threads(
      threads, local_threads,
      [&] {
        try {
          for (long long index = take(); index >= 0; index = take()) {
            record(study.compute_row(static_cast<std::size_t>(index)).dump());
          }
        } catch (...) {
          record_error(0, what_of(std::current_exception()));
        }
      },
      [&](const std::string& what) { record_error(0, what); });
  while (remote_slots > 0) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (!flag) {
      pause_briefly();
      continue;
    }
    int count = 0;
    MPI_Get_count(&status, MPI_CHAR, &count);
    std::string text(static_cast<std::size_t>(count), '\0');
    MPI_Recv(text.data(), count, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
             MPI_STATUS_IGNORE);
    try {
      if (status.MPI_TAG == kErrorTag) record_error(status.MPI_SOURCE, text);
      if (status.MPI_TAG == kRowTag) record(std::move(text));
    } catch (...) {
      record_error(0, what_of(std::current_exception()));  // the partial file could not be written
    }
    long long reply = take();
    MPI_Send(&reply, 1, MPI_LONG_LONG, status.MPI_SOURCE, kWorkTag, MPI_COMM_WORLD);
    if (reply < 0) --remote_slots;
  }
  for (std::thread& t : threads) t.join();
  progress.finish();
  return lines;
}

// What a rank other than 0 shares between its compute threads and its MPI thread.
struct WorkerState {
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<long long> queue;              // case indices from rank 0, -1 to stop
  std::vector<std::string> outbox, errors;  // for rank 0
};

// A compute thread: rows for the queued cases until a -1 or its first error.
void compute_queued(const SweepStudy& study, WorkerState& state) {
  while (true) {
    long long index = -1;
    {
      std::unique_lock<std::mutex> lock(state.mutex);
      state.ready.wait(lock, [&] { return !state.queue.empty(); });
      index = state.queue.front();
      state.queue.pop_front();
    }
    if (index < 0) return;
    try {
      std::string line = study.compute_row(static_cast<std::size_t>(index)).dump();
      const std::lock_guard<std::mutex> lock(state.mutex);
      state.outbox.push_back(std::move(line));
    } catch (...) {
      const std::string what = what_of(std::current_exception());
      const std::lock_guard<std::mutex> lock(state.mutex);
      state.errors.push_back(what);  // sent in place of this slot's next request
      return;
    }
  }
}

// The MPI thread: sends the rows and errors, queues the replies, until all `thread_count` slots
// have had their -1.
void relay(WorkerState& state, unsigned thread_count) {
  unsigned stops = 0;
  while (stops < thread_count) {
    std::vector<std::string> rows, failures;
    {
      const std::lock_guard<std::mutex> lock(state.mutex);
      rows.swap(state.outbox);
      failures.swap(state.errors);
    }
    for (const std::string& what : failures) send_text(what, 0, kErrorTag);
    for (const std::string& row : rows) send_text(row, 0, kRowTag);
    int flag = 0;
    MPI_Iprobe(0, kWorkTag, MPI_COMM_WORLD, &flag, MPI_STATUS_IGNORE);
    if (!flag) {
      if (rows.empty() && failures.empty()) pause_briefly();
      continue;
    }
    long long index = -1;
    MPI_Recv(&index, 1, MPI_LONG_LONG, 0, kWorkTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (index < 0) ++stops;
    {
      const std::lock_guard<std::mutex> lock(state.mutex);
      state.queue.push_back(index);
    }
    state.ready.notify_one();
  }
}

// A rank other than 0: `threads` compute threads fed by this thread, which alone talks MPI.
// Every message to rank 0 (a request, a row, an error) is answered with a case index or -1; each
// -1 ends one thread, and the rank is done when all its slots have had theirs.
void work(const SweepStudy& study, unsigned thread_count) {
  WorkerState state;
  std::vector<std::thread> threads;
  start_threads(
      threads, thread_count, [&] { compute_queued(study, state); },
      [&](const std::string& what) {
        const std::lock_guard<std::mutex> lock(state.mutex);
        state.errors.push_back(what);
      });
  for (std::size_t i = 0; i < threads.size(); ++i) send_text("", 0, kRequestTag);
  relay(state, thread_count);
  {
    // Threads still waiting (a slot whose thread failed left its -1 to another) end here.
    const std::lock_guard<std::mutex> lock(state.mutex);
    for (std::size_t i = 0; i < threads.size(); ++i) state.queue.push_back(-1);
  }
  state.ready.notify_all();
  for (std::thread& t : threads) t.join();
}

}  // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw Error("MPI: this library does not support threads (MPI_THREAD_FUNNELED)");
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  MPI_Finalize();
}

int MpiSession::first_failing_rank(bool failed_here) const {
  const int mine = failed_here ? rank_ : size_;
  int lowest = size_;
  MPI_Allreduce(&mine, &lowest, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  return lowest < size_ ? lowest : -1;
}

void MpiSession::abort(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

std::optional<SweepRows> run_sweep_mpi(const MpiSession& session, const SweepStudy& study,
                                       const SweepOptions& options) {
  const double wall0 = wall_seconds(), cpu0 = process_cpu_seconds();
  const bool root = session.rank() == 0;
  std::optional<PartialFile> partial;
  std::vector<std::string> lines;
  std::vector<std::size_t> pending;
  std::exception_ptr setup_error;
  if (root) {
    try {
      check_sweep_size(study.case_count(), options.shard);
      if (!options.partial_file.empty())
        partial.emplace(options.partial_file, study, options.shard);
      if (partial) lines = partial->done();
      pending = pending_cases(study, options.shard, lines);
    } catch (...) {
      setup_error = std::current_exception();
    }
  }
  if (session.first_failing_rank(setup_error != nullptr) >= 0) {
    if (root) std::rethrow_exception(setup_error);
    throw QuietError();
  }
  const int threads = static_cast<int>(options.threads == 0 ? 1 : options.threads);
  std::vector<int> per_rank(static_cast<std::size_t>(session.size()), 0);
  MPI_Gather(&threads, 1, MPI_INT, per_rank.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (!root) {
    work(study, static_cast<unsigned>(threads));
    int failed = 0;
    MPI_Bcast(&failed, 1, MPI_INT, 0, MPI_COMM_WORLD);
    if (failed) throw QuietError();
    return std::nullopt;
  }
  int remote = 0, total = 0;
  for (std::size_t r = 0; r < per_rank.size(); ++r) {
    total += per_rank[r];
    if (r > 0) remote += per_rank[r];
  }
  SweepRows result;
  result.dropped = partial ? partial->dropped() : 0;
  result.resumed = lines.size();
  result.computed = pending.size();
  result.workers = static_cast<unsigned>(total);
  std::string first_error;
  const std::vector<std::string> fresh =
      serve(study, pending, partial ? &*partial : nullptr, static_cast<unsigned>(threads), remote,
            options.progress, first_error);
  int failed = first_error.empty() ? 0 : 1;
  MPI_Bcast(&failed, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (failed) throw Error(fmt::format("{}: {}", study.name(), first_error));
  lines.insert(lines.end(), fresh.begin(), fresh.end());
  result.rows = rows_from_lines(lines, study, options.shard);
  if (result.rows.size() != result.resumed + result.computed) {
    throw Error(fmt::format("{}: {} rows gathered for {} cases", study.name(), result.rows.size(),
                            result.resumed + result.computed));
  }
  result.wall_s = wall_seconds() - wall0;
  result.cpu_s = process_cpu_seconds() - cpu0;
  return result;
}

}  // namespace ctol
