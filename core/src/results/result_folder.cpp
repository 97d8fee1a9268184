// ResultFolder: a run's files go to a staging folder that replaces the target folder whole, under
// a lock, and is removed on failure or on a termination signal.
#include "ctol/results/result_folder.hpp"

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <random>
#include <system_error>
#include <vector>

#include <fcntl.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"
#include "ctol/results/results_io.hpp"
#include "system_message.hpp"

namespace ctol {
namespace fs = std::filesystem;
namespace {

// ---- the staging folders the signal handler removes ------------------------------------------

// Fixed storage, written before a slot is armed: the handler reads only these.
struct SignalSlot {
  std::atomic<int> armed{0};
  char path[4096] = {};
};
std::array<SignalSlot, 8> signal_slots;

int arm_signal_slot(const fs::path& path) {
  const std::string text = path.string();
  if (text.size() >= sizeof(SignalSlot::path)) return -1;
  for (std::size_t i = 0; i < signal_slots.size(); ++i) {
    SignalSlot& slot = signal_slots[i];
    if (slot.armed.load() != 0) continue;
    std::memcpy(slot.path, text.c_str(), text.size() + 1);
    slot.armed.store(1);
    return static_cast<int>(i);
  }
  return -1;  // more live folders than slots: that one is left for the next run to remove
}

void disarm_signal_slot(int index) {
  if (index >= 0) signal_slots[static_cast<std::size_t>(index)].armed.store(0);
}

// Removes the entries of the open folder `folder` (depth levels of subfolders) with
// async-signal-safe calls only: getdents64 through syscall(), unlinkat, openat, close, lseek.
// readdir() and std::filesystem may allocate, so they cannot be used in a signal handler.
void remove_contents_signal_safe(int folder, int depth) {
  alignas(8) char buffer[4096];
  for (int pass = 0; pass < 16; ++pass) {
    bool removed_any = false;
    ::lseek(folder, 0, SEEK_SET);
    while (true) {
      const long bytes = ::syscall(SYS_getdents64, folder, buffer, sizeof buffer);
      if (bytes <= 0) break;
      for (long offset = 0; offset < bytes;) {
        // struct linux_dirent64: u64 inode, s64 offset, u16 record length, u8 type, name.
        unsigned short length = 0;
        std::memcpy(&length, buffer + offset + 16, sizeof length);
        const char* name = buffer + offset + 19;
        if (length == 0) break;
        offset += length;
        if (name[0] == '.' && (name[1] == '\0' || (name[1] == '.' && name[2] == '\0'))) continue;
        if (::unlinkat(folder, name, 0) == 0) {
          removed_any = true;
        } else if (errno == EISDIR && depth > 0) {
          const int sub = ::openat(folder, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
          if (sub >= 0) {
            remove_contents_signal_safe(sub, depth - 1);
            ::close(sub);
          }
          if (::unlinkat(folder, name, AT_REMOVEDIR) == 0) removed_any = true;
        }
      }
    }
    if (!removed_any) break;
  }
}

void remove_folder_signal_safe(const char* path) {
  const int folder = ::open(path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (folder < 0) return;
  remove_contents_signal_safe(folder, 4);
  ::close(folder);
  ::rmdir(path);
}

extern "C" void remove_staging_and_die(int signal_number) {
  const int saved_errno = errno;
  for (SignalSlot& slot : signal_slots) {
    if (slot.armed.load() != 0) remove_folder_signal_safe(slot.path);
  }
  errno = saved_errno;
  // SA_RESETHAND restored the default action; the signal is blocked while we run, so it is
  // delivered, and kills the process as it would have, as soon as this handler returns.
  ::raise(signal_number);
}

// ---- locking, fsync, replaceable targets -----------------------------------------------------

class FolderLock {
 public:
  explicit FolderLock(const fs::path& path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd_ < 0) {
      throw Error(
          fmt::format("cannot open lock file '{}': {}", path.string(), system_message(errno)));
    }
    while (::flock(fd_, LOCK_EX) != 0) {
      if (errno == EINTR) continue;
      const int cause = errno;
      ::close(fd_);
      throw Error(fmt::format("cannot lock '{}': {}", path.string(), system_message(cause)));
    }
  }
  ~FolderLock() { ::close(fd_); }  // closing releases the flock
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

void fsync_path(const fs::path& path, bool folder) {
  const int fd = ::open(path.c_str(), (folder ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  if (fd < 0 || ::fsync(fd) != 0) {
    const int cause = errno;
    if (fd >= 0) ::close(fd);
    throw Error(fmt::format("cannot fsync '{}': {}", path.string(), system_message(cause)));
  }
  ::close(fd);
}

// What earlier versions of the suite left in a result folder: *.csv, *.json and their
// *.tmp<pid> temporaries, regular files only.
bool written_by_earlier_version(const std::string& name) {
  std::string base = name;
  const std::size_t tmp = base.rfind(".tmp");
  if (tmp != std::string::npos && tmp + 4 < base.size() &&
      base.find_first_not_of("0123456789", tmp + 4) == std::string::npos) {
    base.resize(tmp);
  }
  return base.ends_with(".csv") || base.ends_with(".json");
}

// Throws InputError unless `target` is absent, an empty folder, or a result folder.
void require_replaceable(const fs::path& target) {
  std::error_code error;
  const fs::file_status status = fs::symlink_status(target, error);
  if (!fs::exists(status)) return;
  if (!fs::is_directory(status)) {
    throw InputError(fmt::format("--out '{}' exists and is not a folder", target.string()));
  }
  if (fs::exists(target / ResultFolder::kMarker)) return;
  for (const fs::directory_entry& entry : fs::directory_iterator(target, error)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || entry.is_symlink() || !written_by_earlier_version(name)) {
      throw InputError(fmt::format(
          "--out '{}' holds '{}', which no run of the suite wrote: a result folder is replaced "
          "as a whole, so choose a new or empty folder",
          target.string(), name));
    }
  }
  if (error) {
    throw InputError(fmt::format("cannot read --out '{}': {}", target.string(), error.message()));
  }
}

// Staging folders `.<name>.staging-<pid>-<random>` of processes that no longer exist.
void remove_dead_staging_folders(const fs::path& parent, const std::string& name) {
  const std::string prefix = fmt::format(".{}.staging-", name);
  std::error_code error;
  std::vector<fs::path> dead;
  for (const fs::directory_entry& entry : fs::directory_iterator(parent, error)) {
    const std::string file = entry.path().filename().string();
    if (!file.starts_with(prefix)) continue;
    const std::string rest = file.substr(prefix.size());
    const std::size_t dash = rest.find('-');
    if (dash == 0 || dash == std::string::npos ||
        rest.substr(0, dash).find_first_not_of("0123456789") != std::string::npos) {
      continue;
    }
    const long pid = std::stol(rest.substr(0, dash));
    if (pid > 0 && pid != ::getpid() && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      dead.push_back(entry.path());
    }
  }
  for (const fs::path& path : dead) fs::remove_all(path, error);
}

// Swaps the two folders in one step. Where the file system cannot (EINVAL: some network and
// FUSE file systems), in two renames under the same lock: a reader in between finds no folder,
// never a mixed one.
void exchange(const fs::path& staging, const fs::path& target) {
  if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
    return;
  }
  const int cause = errno;
  const fs::path aside = staging.string() + ".old";
  if ((cause == EINVAL || cause == ENOSYS) && ::rename(target.c_str(), aside.c_str()) == 0) {
    if (::rename(staging.c_str(), target.c_str()) == 0 &&
        ::rename(aside.c_str(), staging.c_str()) == 0) {
      return;
    }
    ::rename(aside.c_str(), target.c_str());
  }
  throw Error(fmt::format("cannot exchange '{}' with '{}': {}", staging.string(), target.string(),
                          system_message(cause)));
}

// `<parent>/.<name>.lock`: beside the target, never inside it, so that it survives the exchange.
fs::path lock_path(const fs::path& target) {
  return target.parent_path() / fmt::format(".{}.lock", target.filename().string());
}

fs::path resolve_target(const fs::path& requested) {
  if (requested.empty()) throw InputError("--out must not be empty");
  std::error_code error;
  fs::path target = fs::weakly_canonical(fs::absolute(requested), error);
  if (error) {
    throw InputError(fmt::format("--out '{}': {}", requested.string(), error.message()));
  }
  if (!target.has_filename()) target = target.parent_path();
  const std::string name = target.filename().string();
  if (name.empty() || name == "." || name == ".." || target == target.root_path()) {
    throw InputError(fmt::format("--out '{}' names no folder", requested.string()));
  }
  return target;
}

}  // namespace

// ---- ResultFolder ------------------------------------------------------------------------------

fs::path result_folder_path(const fs::path& requested) {
  return resolve_target(requested);
}

void check_result_folder_target(const fs::path& requested) {
  require_replaceable(resolve_target(requested));
}

ResultFolder::ResultFolder(const fs::path& requested, std::string_view program)
    : target_(resolve_target(requested)), program_(program) {
  const fs::path parent = target_.parent_path();
  const std::string name = target_.filename().string();
  std::error_code error;
  fs::create_directories(parent, error);
  if (error) {
    throw Error(fmt::format("cannot create folder '{}': {}", parent.string(), error.message()));
  }
  require_replaceable(target_);
  {
    const FolderLock lock(lock_path(target_));
    remove_dead_staging_folders(parent, name);
  }
  std::random_device random;
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path candidate =
        parent / fmt::format(".{}.staging-{}-{:08x}", name, static_cast<long>(::getpid()),
                             static_cast<unsigned>(random()));
    // Armed before it exists, so a signal between mkdir and arming cannot leave it behind.
    signal_slot_ = arm_signal_slot(candidate);
    if (::mkdir(candidate.c_str(), 0777) == 0) {  // the umask applies, as for any folder
      staging_ = candidate;
      return;
    }
    const int cause = errno;
    disarm_signal_slot(signal_slot_);
    signal_slot_ = -1;
    if (cause != EEXIST) {
      throw Error(fmt::format("cannot create staging folder '{}': {}", candidate.string(),
                              system_message(cause)));
    }
  }
  throw Error(fmt::format("cannot create a staging folder beside '{}'", target_.string()));
}

ResultFolder::~ResultFolder() {
  if (!committed_ && !staging_.empty()) {
    std::error_code ignored;
    fs::remove_all(staging_, ignored);
  }
  disarm_signal_slot(signal_slot_);
}

fs::path ResultFolder::file(std::string_view name) const {
  return staging_ / name;
}

void ResultFolder::commit() {
  if (committed_) throw Error(fmt::format("result folder '{}' committed twice", target_.string()));
  write_file_atomically(file(kMarker),
                        fmt::format("Written by ctol {}. The next run replaces this folder as a "
                                    "whole (docs/running.md).\n",
                                    program_));
  // Data first, then the folder entries: after a crash the new set is complete or absent.
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(staging_, error)) {
    if (entry.is_regular_file()) fsync_path(entry.path(), false);
  }
  if (error) {
    throw Error(fmt::format("cannot read '{}': {}", staging_.string(), error.message()));
  }
  fsync_path(staging_, true);

  const fs::path parent = target_.parent_path();
  const FolderLock lock(lock_path(target_));
  require_replaceable(target_);
  const bool replacing = fs::exists(fs::symlink_status(target_));
  if (replacing) {
    exchange(staging_, target_);
  } else if (::rename(staging_.c_str(), target_.c_str()) != 0) {
    throw Error(fmt::format("cannot rename '{}' to '{}': {}", staging_.string(), target_.string(),
                            system_message(errno)));
  }
  committed_ = true;
  fsync_path(parent, true);
  // The staging name now holds the old set (or nothing): remove it. Should that fail, the next
  // run removes it as the leftover of a dead process.
  if (replacing) fs::remove_all(staging_, error);
  disarm_signal_slot(signal_slot_);
  signal_slot_ = -1;
}

void remove_staging_on_termination_signals() {
  static bool installed = false;
  if (installed) return;
  installed = true;
  for (int signal_number : {SIGTERM, SIGINT, SIGHUP}) {
    struct sigaction current {};
    if (::sigaction(signal_number, nullptr, &current) != 0) continue;
    if (current.sa_handler == SIG_IGN) continue;  // e.g. SIGHUP under nohup: leave it ignored
    struct sigaction action {};
    action.sa_handler = remove_staging_and_die;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND;
    ::sigaction(signal_number, &action, nullptr);
  }
}

}  // namespace ctol
