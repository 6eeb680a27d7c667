#include "alcal/io/cell_claim.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <sstream>
#include <thread>

#include "alcal/core/atomic_file.hpp"
#include "alcal/core/error.hpp"

namespace alcal {

bool process_alive(long pid) { return pid > 0 && (::kill(pid_t(pid), 0) == 0 || errno == EPERM); }

struct CellClaim::Heartbeat {
  std::mutex m;
  std::condition_variable cv;
  bool stop = false;
  std::thread thread;
};

CellClaim::CellClaim(std::string path, double period)
    : path_(std::move(path)), heartbeat_(new Heartbeat) {
  Heartbeat& h = *heartbeat_;
  const std::string file = path_;
  h.thread = std::thread([&h, file, period] {
    std::unique_lock lock(h.m);
    while (!h.cv.wait_for(lock, std::chrono::duration<double>(period), [&] { return h.stop; }))
      ::utimensat(AT_FDCWD, file.c_str(), nullptr, 0);  // now
  });
}

CellClaim::~CellClaim() {
  {
    std::lock_guard lock(heartbeat_->m);
    heartbeat_->stop = true;
  }
  heartbeat_->cv.notify_all();
  heartbeat_->thread.join();
  ::unlink(path_.c_str());
}

bool CellClaim::is_stale(const std::string& path, double stale_after, ClaimHolder* holder) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return false;
  ClaimHolder h;
  try {
    std::istringstream(read_file(path)) >> h.host >> h.pid;
  } catch (const FileError&) {
    return false;  // removed meanwhile
  }
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  h.age_seconds = std::chrono::duration<double>(now).count() -
                  (double(st.st_mtim.tv_sec) + 1e-9 * double(st.st_mtim.tv_nsec));
  if (holder) *holder = h;
  // An empty claim (its writer died between create and write) goes stale by age.
  if (h.host == this_host() && !process_alive(h.pid)) return true;
  return h.age_seconds > stale_after;
}

CellClaim::Attempt CellClaim::acquire(const std::string& path, double stale_after) {
  for (int attempt = 0; attempt < 3; ++attempt) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd >= 0) {
      const std::string text = this_host() + " " + std::to_string(::getpid()) + "\n";
      const bool written = ::write(fd, text.data(), text.size()) == ssize_t(text.size());
      const int err = errno;
      ::close(fd);
      if (!written) {
        ::unlink(path.c_str());
        throw FileError(path + ": cannot write: " + describe_errno(err));
      }
      // The heartbeat refreshes well inside the stale time, at most every 10 s.
      return {
          std::unique_ptr<CellClaim>(new CellClaim(path, std::clamp(stale_after / 4, 0.05, 10.0))),
          {}};
    }
    if (errno != EEXIST) throw FileError(path + ": cannot create: " + describe_errno(errno));
    ClaimHolder holder;
    if (!is_stale(path, stale_after, &holder)) {
      if (::access(path.c_str(), F_OK) == 0) return {nullptr, holder};
      continue;  // released meanwhile
    }
    ::unlink(path.c_str());
  }
  ClaimHolder holder;
  is_stale(path, stale_after, &holder);
  return {nullptr, holder};
}

}  // namespace alcal
