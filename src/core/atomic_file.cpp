#include "alcal/core/atomic_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "alcal/core/error.hpp"

namespace alcal {

namespace {
constexpr const char* kTemporary = ".tmp.";
}  // namespace

std::string this_host() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0) return "localhost";
  return name;
}

std::string describe_errno(int err) {
  if (err == ENOSPC || err == EDQUOT)
    return std::string("the disk is full (") + std::strerror(err) + ")";
  return std::strerror(err);
}

void write_file_atomically(const std::string& path, std::string_view content) {
  // Host and pid: writers on several machines may share the directory.
  const std::string tmp = path + kTemporary + this_host() + "." + std::to_string(::getpid());
  auto fail = [&](const char* what) {
    const std::string reason = describe_errno(errno);
    ::unlink(tmp.c_str());
    throw FileError(path + ": cannot " + what + ": " + reason);
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw FileError(path + ": cannot create: " + describe_errno(errno));
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      errno = err;
      fail("write");
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    errno = err;
    fail("flush");
  }
  if (::close(fd) != 0) fail("close");
  if (std::rename(tmp.c_str(), path.c_str()) != 0) fail("rename into place");
}

bool is_abandoned_temporary(const std::string& path, double stale_after) {
  const std::size_t at = path.rfind(kTemporary);
  const std::size_t dot = path.rfind('.');
  if (at == std::string::npos || dot <= at + 4) return false;
  const std::string host = path.substr(at + 5, dot - at - 5);
  char* end = nullptr;
  const long pid = std::strtol(path.c_str() + dot + 1, &end, 10);
  if (*end != '\0' || pid <= 0) return false;
  if (host == this_host()) return ::kill(pid_t(pid), 0) != 0 && errno == ESRCH;
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return false;
  const double age =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count() -
      double(st.st_mtim.tv_sec);
  return age > stale_after;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw FileError(path + ": read error");
  return ss.str();
}

}  // namespace alcal
