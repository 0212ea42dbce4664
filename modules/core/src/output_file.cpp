#include "voxflow/core/output_file.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <mutex>
#include <set>

#include "voxflow/core/error.hpp"

namespace voxflow {

namespace fs = std::filesystem;

namespace {

constexpr const char* kTag = ".voxflow-tmp.";

// This process's temporaries, where a signal handler can reach them without allocating: a
// fixed table of paths, each slot claimed with an atomic flag.
constexpr int kSlots = 64;
constexpr std::size_t kPathMax = 4096;
struct Slot {
  std::atomic<bool> used{false};
  char path[kPathMax] = {};
};
Slot g_slots[kSlots];

int claimSlot(const std::string& path) {
  if (path.size() >= kPathMax) return -1;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (g_slots[i].used.compare_exchange_strong(expected, true)) {
      std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
      return i;
    }
  }
  return -1;  // more than 64 writes at once: still safe, only not removed on a signal
}

void releaseSlot(int i) {
  if (i >= 0) g_slots[i].used.store(false);
}

extern "C" void removeTemporariesAndDie(int sig) {
  for (auto& slot : g_slots) {
    if (slot.used.load()) ::unlink(slot.path);
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

std::time_t processStart() {
  static const std::time_t t = std::time(nullptr);
  return t;
}

std::string errnoText(int e) {
  return std::strerror(e);
}

[[noreturn]] void fail(const fs::path& file, const std::string& why) {
  ErrorContext c;
  c.file = file.string();
  throw Error("writing failed: " + why, c, ErrorKind::Output);
}

}  // namespace

void checkWritable(const fs::path& file) {
  ErrorContext c;
  c.file = file.string();
  const fs::path dir = fs::absolute(file).parent_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw Error("cannot write: the folder '" + dir.string() + "' does not exist", c,
                ErrorKind::Output);
  }
  if (::access(dir.c_str(), W_OK) != 0) {
    throw Error("cannot write: the folder '" + dir.string() + "' is not writable", c,
                ErrorKind::Output);
  }
  if (fs::is_directory(file, ec)) {
    throw Error("cannot write: it is a folder", c, ErrorKind::Output);
  }
}

int removeStaleTemporaries(const fs::path& dir) {
  int removed = 0;
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return 0;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    // ".NAME.voxflow-tmp.PID.N": ours only.
    const auto at = name.rfind(kTag);
    if (name.empty() || name[0] != '.' || at == std::string::npos || at == 0) continue;
    const std::string rest = name.substr(at + std::strlen(kTag));
    const auto dot = rest.find('.');
    if (dot == std::string::npos || dot == 0) continue;
    long pid = 0;
    try {
      pid = std::stol(rest.substr(0, dot));
    } catch (const std::exception&) {
      continue;
    }
    if (pid <= 0) continue;
    if (pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM) continue;  // still running
    const fs::path p = dir / name;
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
    if (st.st_mtime >= processStart()) continue;
    if (::unlink(p.c_str()) == 0) ++removed;
  }
  ::closedir(d);
  return removed;
}

void installTemporaryFileCleanup() {
  static std::once_flag once;
  std::call_once(once, [] {
    processStart();
    for (const int sig : {SIGINT, SIGTERM}) {
      struct sigaction old {};
      ::sigaction(sig, nullptr, &old);
      if (old.sa_handler == SIG_IGN) continue;  // e.g. nohup: keep ignoring
      struct sigaction sa {};
      sa.sa_handler = removeTemporariesAndDie;
      sigemptyset(&sa.sa_mask);
      ::sigaction(sig, &sa, nullptr);
    }
  });
}

namespace {

// The folder's stale temporaries go once per process, then a fresh temporary's name.
fs::path temporaryFor(const fs::path& file) {
  checkWritable(file);
  const fs::path dir = fs::absolute(file).parent_path();
  {
    static std::mutex mutex;
    static std::set<std::string> cleaned;
    const std::lock_guard<std::mutex> lock(mutex);
    if (cleaned.insert(dir.string()).second) removeStaleTemporaries(dir);
  }
  static std::atomic<unsigned> counter{0};
  return dir / ("." + file.filename().string() + kTag + std::to_string(::getpid()) + "." +
                std::to_string(counter++));
}

void syncFolder(const fs::path& dir) {
  // The rename is durable once the folder is synced (best effort: some filesystems refuse).
  if (const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace

void writeFileAtomicallyVia(const fs::path& file,
                            const std::function<void(const fs::path&)>& write,
                            const std::function<void(const fs::path&)>& verify) {
  const fs::path tmp = temporaryFor(file);
  const int slot = claimSlot(tmp.string());
  auto drop = [&] {
    ::unlink(tmp.c_str());
    releaseSlot(slot);
  };
  try {
    write(tmp);
    verify(tmp);
  } catch (const Error& e) {
    drop();
    ErrorContext c;
    c.file = file.string();
    throw Error("writing failed: " + e.message(), c, ErrorKind::Output);
  } catch (...) {
    drop();
    throw;
  }
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0 || ::fsync(fd) != 0) {
    const int e = errno;
    if (fd >= 0) ::close(fd);
    drop();
    fail(file, "fsync: " + errnoText(e));
  }
  ::close(fd);
  if (::rename(tmp.c_str(), file.c_str()) != 0) {
    const int e = errno;
    drop();
    fail(file, "cannot rename the temporary file into place: " + errnoText(e));
  }
  releaseSlot(slot);
  syncFolder(fs::absolute(file).parent_path());
}

void writeFileAtomically(const fs::path& file, const void* data, std::size_t size) {
  const fs::path tmp = temporaryFor(file);
  const fs::path dir = tmp.parent_path();
  const int slot = claimSlot(tmp.string());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    const int e = errno;
    releaseSlot(slot);
    fail(file, "cannot create a temporary file in '" + dir.string() + "': " + errnoText(e));
  }
  auto abandon = [&](const std::string& why) {
    ::close(fd);
    ::unlink(tmp.c_str());
    releaseSlot(slot);
    fail(file, why);
  };
  const char* p = static_cast<const char*>(data);
  std::size_t left = size;
  while (left > 0) {
    const ssize_t w = ::write(fd, p, left);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) abandon(w < 0 ? errnoText(errno) : "the disk accepted no more bytes");
    p += w;
    left -= static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0) abandon("fsync: " + errnoText(errno));
  if (::close(fd) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    releaseSlot(slot);
    fail(file, "close: " + errnoText(e));
  }
  if (::rename(tmp.c_str(), file.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    releaseSlot(slot);
    fail(file, "cannot rename the temporary file into place: " + errnoText(e));
  }
  releaseSlot(slot);
  syncFolder(dir);
}

void writeFileAtomically(const fs::path& file, const std::string& bytes) {
  writeFileAtomically(file, bytes.data(), bytes.size());
}

}  // namespace voxflow
