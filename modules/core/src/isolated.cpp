#include "voxflow/core/isolated.hpp"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <string>

#include "voxflow/core/error.hpp"

// The sanitizers' interface (compiler-rt), present only in sanitized builds.
extern "C" void __sanitizer_set_death_callback(void (*)()) __attribute__((weak));
extern "C" void __sanitizer_set_report_fd(void* fd) __attribute__((weak));

namespace voxflow {

namespace {

void writeAll(int fd, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w <= 0) {
      if (w < 0 && errno == EINTR) continue;
      return;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

std::string readAll(int fd) {
  std::string s;
  char chunk[1 << 16];
  while (true) {
    const ssize_t r = ::read(fd, chunk, sizeof chunk);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    s.append(chunk, static_cast<std::size_t>(r));
  }
  return s;
}

// The process's data size now (/proc/self/status VmData: heap and private writable mappings,
// what RLIMIT_DATA limits; a sanitizer's reserved shadow memory included).
std::uint64_t dataInUse() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmData:", 0) == 0) return std::stoull(line.substr(7)) * 1024;  // kB
  }
  return 0;
}

[[noreturn]] void childMain(int resultFd, int messageFd, const IsolatedOptions& options,
                            const std::function<std::string()>& work) {
  ::dup2(messageFd, 2);  // an assertion's message
  // The default actions: a crash here ends this child only, whatever handlers the parent
  // installed (a fuzzer's would report the child's crash as its own).
  for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, SIG_DFL);
  // Under a sanitizer, its report of a crash here must not run the fuzzer's death callback
  // (which would store this child's input as the parent's crash).
  if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(nullptr);
  // And its report goes where an assertion's does (a fuzzer may have set a log file).
  if (__sanitizer_set_report_fd) __sanitizer_set_report_fd(reinterpret_cast<void*>(2));
  if (options.dataGrowth > 0) {
    const rlim_t limit = static_cast<rlim_t>(dataInUse() + options.dataGrowth);
    const rlimit r{limit, limit};
    ::setrlimit(RLIMIT_DATA, &r);
  }
  if (options.cpuSeconds > 0) {
    // SIGXCPU at the soft limit; the hard limit a second later kills a child that ignores it.
    const rlimit r{static_cast<rlim_t>(options.cpuSeconds),
                   static_cast<rlim_t>(options.cpuSeconds) + 1};
    ::setrlimit(RLIMIT_CPU, &r);
  }
  std::string out;
  try {
    if (options.inChild) options.inChild();
    out = "I" + work();
  } catch (const Error& e) {
    out = "E" + e.message();
  } catch (const std::bad_alloc&) {
    out = "Eits contents claim more memory than voxflow's memory budget allows (" +
          options.library + " ran out of memory reading it): the file is damaged";
  } catch (const std::exception& e) {
    out = "E" + options.library + " failed: " + e.what();
  }
  const std::uint64_t n = out.size();
  writeAll(resultFd, &n, sizeof n);
  writeAll(resultFd, out.data(), out.size());
  ::_exit(0);
}

}  // namespace

unsigned isolatedCpuSeconds(const std::string& path) {
  if (const char* env = std::getenv("VOXFLOW_ISOLATED_CPU_SECONDS"); env && *env) {
    char* end = nullptr;
    const unsigned long v = std::strtoul(env, &end, 10);
    if (end && *end == '\0' && v > 0 && v < 1000000) return static_cast<unsigned>(v);
    throw Error("VOXFLOW_ISOLATED_CPU_SECONDS is '" + std::string(env) +
                "': give a whole number of seconds from 1 to 999999");
  }
  namespace fs = std::filesystem;
  std::error_code ec;
  std::uintmax_t bytes = 0;
  if (fs::is_directory(path, ec)) {
    for (const auto& entry : fs::directory_iterator(path, ec)) {
      if (entry.is_regular_file(ec)) bytes += entry.file_size(ec);
    }
  } else {
    bytes = fs::file_size(path, ec);
    if (ec) bytes = 0;
  }
  constexpr std::uintmax_t kBytesPerSecond = std::uintmax_t{4} << 20;
  constexpr std::uintmax_t kMost = 1000000;
  return static_cast<unsigned>(std::min<std::uintmax_t>(30 + bytes / kBytesPerSecond, kMost));
}

std::string runIsolated(const std::string& file, const IsolatedOptions& options,
                        const std::function<std::string()>& work) {
  const ErrorContext where = fileContext(file);
  int result[2], messages[2];
  if (::pipe(result) != 0) throw Error("cannot create a pipe for " + options.library, where);
  if (::pipe(messages) != 0) {
    ::close(result[0]);
    ::close(result[1]);
    throw Error("cannot create a pipe for " + options.library, where);
  }
  std::fflush(nullptr);
  const pid_t child = ::fork();
  if (child < 0) {
    for (int fd : {result[0], result[1], messages[0], messages[1]}) ::close(fd);
    throw Error("cannot start a process for " + options.library, where);
  }
  if (child == 0) {
    ::close(result[0]);
    ::close(messages[0]);
    childMain(result[1], messages[1], options, work);
  }
  ::close(result[1]);
  ::close(messages[1]);
  const std::string sent = readAll(result[0]);
  ::close(result[0]);
  std::string why = readAll(messages[0]);
  ::close(messages[0]);
  int status = 0;
  rusage usage{};
  while (::wait4(child, &status, 0, &usage) < 0 && errno == EINTR) {
  }
  std::uint64_t n = 0;
  if (sent.size() >= 8) std::memcpy(&n, sent.data(), 8);
  // Ended by its CPU bound: SIGXCPU, or SIGKILL at the hard limit, after that much CPU time.
  const double cpuUsed =
      static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
      1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  const bool outOfTime = WIFSIGNALED(status) && options.cpuSeconds > 0 &&
                         (WTERMSIG(status) == SIGXCPU || WTERMSIG(status) == SIGKILL) &&
                         cpuUsed >= static_cast<double>(options.cpuSeconds) - 0.5;
  if (outOfTime) {
    throw Error(options.library + " was still reading it after " +
                    std::to_string(options.cpuSeconds) +
                    " s of CPU time, the bound for a file of its size: the file is damaged or "
                    "of a kind " +
                    options.library + " does not handle",
                where);
  }
  if (!WIFEXITED(status) || sent.size() < 9 || sent.size() != 8 + n) {
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    why = why.substr(why.find_last_of('\n') == std::string::npos ? 0 : why.find_last_of('\n') + 1);
    // An assertion says "prog: file:line: function: Assertion `x' failed.": keep the check.
    if (const std::size_t a = why.find("Assertion"); a != std::string::npos) why = why.substr(a);
    throw Error(options.library + " stopped while reading it" +
                    (WIFSIGNALED(status) ? " (signal " + std::to_string(WTERMSIG(status)) + ")"
                                         : std::string()) +
                    (why.empty() ? std::string() : ": " + why) +
                    ": the file is damaged or of a kind " + options.library + " does not handle",
                where);
  }
  if (sent[8] == 'E') throw Error(sent.substr(9), where);
  return sent.substr(9);
}

}  // namespace voxflow
