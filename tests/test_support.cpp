#include "test_support.hpp"

#include <doctest/doctest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

namespace alcal::test {

int TempDir::getpid_wrapper() { return static_cast<int>(::getpid()); }

RunResult run_cli(const std::string& args, const std::string& env) {
  return run_shell(env + " '" + std::string(ALCAL_CLI_PATH) + "' " + args);
}

RunResult run_shell(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  RunResult r{-1, ""};
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

void check_cli_fails(const std::string& args, const std::string& expected,
                     const std::string& out_file) {
  const auto r = run_cli(args);
  CAPTURE(args);
  CAPTURE(r.output);
  CHECK(r.status != 0);
  CHECK(r.output.find(expected) != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(out_file));
}

}  // namespace alcal::test
