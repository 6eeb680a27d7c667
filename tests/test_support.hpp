#pragma once
// Helpers shared by the tests: paths, running the CLI, temporary directories.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace alcal::test {

inline std::string data_path(const std::string& name) {
  return std::string(ALCAL_DATA_DIR) + "/" + name;
}

// A fresh empty directory under the system temp dir, removed by the destructor.
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& tag) {
    path = std::filesystem::temp_directory_path() /
           ("alcal-test-" + tag + "-" + std::to_string(std::rand()) +
            std::to_string(getpid_wrapper()));
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
  static int getpid_wrapper();
};

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}
inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs the alcal binary with `args` (a shell-quoted string); returns the exit status
// and the combined stdout+stderr.
struct RunResult {
  int status;
  std::string output;
};
RunResult run_cli(const std::string& args, const std::string& env = "");
// Runs a shell command; returns its exit status and the combined stdout+stderr.
RunResult run_shell(const std::string& command);

// Runs a command that must fail: a non-zero exit, `expected` in its output, and no
// file at `out_file` afterwards.
void check_cli_fails(const std::string& args, const std::string& expected,
                     const std::string& out_file);

}  // namespace alcal::test
