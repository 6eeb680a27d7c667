// The faults a long study meets on a shared cluster: damaged or foreign cell files, two
// runners on one directory, claims left by killed runners, a full disk.
#include <doctest/doctest.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <thread>

#include "alcal/core/atomic_file.hpp"
#include "alcal/io/cell_file.hpp"
#include "alcal/io/experiment.hpp"
#include "test_support.hpp"

using alcal::test::read_text;
using alcal::test::run_cli;
using alcal::test::TempDir;
using alcal::test::write_text;
namespace fs = std::filesystem;

namespace {
const std::string kFaultsGrid = alcal::test::data_path("tiny_grid.toml");
constexpr int kCells = 16;

std::string experiment(const std::string& dir, const std::string& extra = "") {
  const auto r = run_cli("experiment --config " + kFaultsGrid + " --out " + dir + extra);
  CAPTURE(r.output);
  REQUIRE(r.status == 0);
  return r.output;
}

std::string merged_summary(const std::string& dir) {
  const auto r = run_cli("merge " + dir);
  CAPTURE(r.output);
  REQUIRE(r.status == 0);
  CHECK(r.output.find("warning") == std::string::npos);
  return read_text(dir + "/summary.csv");
}

// "N run now" of a runner's last line.
int cells_run(const std::string& output) {
  std::smatch m;
  REQUIRE(std::regex_search(output, m, std::regex("cells, ([0-9]+) run now")));
  return std::stoi(m[1]);
}

// Every file under a final name in cells/ opens as a sealed cell of the directory's grid.
void check_cells_intact(const std::string& dir) {
  const std::string grid = alcal::grid_identity(read_text(dir + "/grid.toml"));
  for (const auto& e : fs::directory_iterator(dir + "/cells")) {
    const std::string name = e.path().filename().string();
    CAPTURE(name);
    REQUIRE(name.find(".tmp.") == std::string::npos);
    const std::string id =
        name.substr(0, name.find('.')) + (name.ends_with(".timing.csv") ? ".timing" : "");
    CHECK_NOTHROW(alcal::open_cell_file(read_text(e.path().string()), {grid, id}, name));
  }
}

struct Reference {
  TempDir d{"faults-ref"};
  std::string summary, results;
  Reference() {
    experiment(d.file("run"));
    summary = merged_summary(d.file("run"));
    results = read_text(d.file("run") + "/results.csv");
  }
};
const Reference& reference() {
  static const Reference r;
  return r;
}
}  // namespace

TEST_CASE(
    "merge refuses flipped, truncated, foreign and other-version cells by name; the next run "
    "recomputes them") {
  const Reference& ref = reference();
  TempDir d("faults-corrupt");
  const std::string dir = d.file("run");
  fs::copy(ref.d.file("run"), dir, fs::copy_options::recursive);
  const std::string flipped = dir + "/cells/gsx_pool_b20_p300_r0.csv",
                    cut = dir + "/cells/mcd_query_b20_p0_r1.csv",
                    foreign = dir + "/cells/random_pool_b20_p300_r1.csv",
                    old = dir + "/cells/igs_pool_b20_p300_r0.csv";
  std::string bytes = read_text(flipped);
  bytes[bytes.size() / 2] ^= 0x01;
  write_text(flipped, bytes);
  bytes = read_text(cut);
  write_text(cut, bytes.substr(0, bytes.size() - 30));
  // A cell of the same name from a grid with another seed.
  const std::string other_grid = d.file("other.toml");
  write_text(other_grid,
             std::regex_replace(read_text(kFaultsGrid), std::regex("seed = 7"), "seed = 8"));
  REQUIRE(
      run_cli("experiment --config " + other_grid + " --out " + d.file("other") + " --shard 1/16")
          .status == 0);
  fs::copy_file(d.file("other") + "/cells/random_pool_b20_p300_r0.csv", foreign,
                fs::copy_options::overwrite_existing);
  // A cell written by another alcal version: its own integrity line is intact.
  bytes = read_text(old);
  const std::string table = bytes.substr(0, bytes.rfind("# alcal-cell"));
  write_text(old, alcal::seal_cell_file(table, {alcal::grid_identity(read_text(dir + "/grid.toml")),
                                                "igs_pool_b20_p300_r0", "0.0.1"}));

  // Without --partial: an error naming each cell, and the tables of the copy left as they were.
  const auto m = run_cli("merge " + dir);
  CAPTURE(m.output);
  CHECK(m.status != 0);
  CHECK(m.output.find("alcal: error: " + flipped +
                      ": checksum mismatch: the file is corrupt; not merged") != std::string::npos);
  CHECK(m.output.find("alcal: error: " + cut +
                      ": no integrity line at the end (the file is truncated") !=
        std::string::npos);
  CHECK(m.output.find(foreign + ": belongs to another grid") != std::string::npos);
  CHECK(m.output.find(old + ": written by alcal 0.0.1") != std::string::npos);
  CHECK(m.output.find("4 of 16 cells are missing or damaged; nothing merged") != std::string::npos);
  CHECK(read_text(dir + "/summary.csv") == ref.summary);
  // With --partial: the 12 others, and summary.md says so.
  const auto p = run_cli("merge --partial " + dir);
  CAPTURE(p.output);
  REQUIRE(p.status == 0);
  CHECK(p.output.find("alcal: warning: " + flipped + ": checksum mismatch") != std::string::npos);
  CHECK(p.output.find("merged 12 of 16 cells") != std::string::npos);
  CHECK(read_text(dir + "/summary.csv") != ref.summary);
  CHECK(read_text(dir + "/summary.md").find("Cells merged: 12 of 16 (a partial study") !=
        std::string::npos);

  const std::string rerun = experiment(dir);
  CHECK(cells_run(rerun) == 4);
  CHECK(rerun.find("checksum mismatch: the file is corrupt; computing it again") !=
        std::string::npos);
  CHECK(merged_summary(dir) == ref.summary);
  CHECK(read_text(dir + "/results.csv") == ref.results);
  check_cells_intact(dir);
}

TEST_CASE(
    "merge refuses a study with unfinished cells or a truncated or missing timing file, naming "
    "each and writing nothing, unless --partial; the next run recomputes the untimed cells") {
  const Reference& ref = reference();
  CHECK(read_text(ref.d.file("run") + "/summary.md").find("\nCells merged: 16 of 16.\n") !=
        std::string::npos);
  TempDir d("faults-partial");
  // Half the grid run: 8 cells missing.
  const std::string half = d.file("half");
  experiment(half, " --shard 1/2");
  const auto m = run_cli("merge " + half);
  CAPTURE(m.output);
  CHECK(m.status != 0);
  const std::string grid = alcal::grid_identity(read_text(half + "/grid.toml"));
  int named = 0;
  for (const auto& cell : alcal::grid_cells(alcal::load_grid(kFaultsGrid))) {
    const std::string path = half + "/cells/" + cell.id() + ".csv";
    if (fs::exists(path)) continue;
    CAPTURE(path);
    CHECK(m.output.find("alcal: error: " + path + ": missing (the cell is not finished yet)") !=
          std::string::npos);
    ++named;
  }
  CHECK(named == kCells / 2);
  CHECK(m.output.find("8 of 16 cells are missing or damaged; nothing merged") != std::string::npos);
  for (const char* table : {"results.csv", "timing.csv", "summary.csv", "summary.md"})
    CHECK_FALSE(fs::exists(half + "/" + table));
  const auto p = run_cli("merge --partial " + half);
  CAPTURE(p.output);
  REQUIRE(p.status == 0);
  CHECK(p.output.find("merged 8 of 16 cells") != std::string::npos);
  CHECK(read_text(half + "/summary.md").find("Cells merged: 8 of 16 (a partial study") !=
        std::string::npos);

  // Every cell finished, but one timing file cut short and another one gone.
  const std::string dir = d.file("run");
  fs::copy(ref.d.file("run"), dir, fs::copy_options::recursive);
  fs::remove(dir + "/summary.csv");
  const std::string cut = dir + "/cells/gsx_pool_b20_p300_r0.timing.csv",
                    gone = dir + "/cells/mcd_query_b20_p0_r1.timing.csv";
  const std::string bytes = read_text(cut);
  write_text(cut, bytes.substr(0, bytes.size() - 30));
  fs::remove(gone);
  const auto t = run_cli("merge " + dir);
  CAPTURE(t.output);
  CHECK(t.status != 0);
  CHECK(t.output.find("alcal: error: " + cut + ": no integrity line at the end") !=
        std::string::npos);
  CHECK(t.output.find("alcal: error: " + gone + ": missing (the results file is there)") !=
        std::string::npos);
  CHECK(t.output.find("2 of 16 cells are missing or damaged; nothing merged") != std::string::npos);
  CHECK_FALSE(fs::exists(dir + "/summary.csv"));
  // The next run computes those two cells again; then the study merges as the reference.
  const std::string rerun = experiment(dir);
  CHECK(cells_run(rerun) == 2);
  CHECK(merged_summary(dir) == ref.summary);
  CHECK(read_text(dir + "/results.csv") == ref.results);
  const auto lines = [](const std::string& text) {
    return std::count(text.begin(), text.end(), '\n');
  };
  CHECK(lines(read_text(dir + "/timing.csv")) ==
        lines(read_text(ref.d.file("run") + "/timing.csv")));
  check_cells_intact(dir);
}

TEST_CASE(
    "two runners on one directory, the same shard or overlapping shards, compute each cell once") {
  const Reference& ref = reference();
  for (const auto& shards : {std::pair<std::string, std::string>{"1/1", "1/1"}, {"1/1", "2/3"}}) {
    // Plain references: lambdas (CAPTURE's and the threads') cannot capture structured
    // bindings under clang 14.
    const std::string& a = shards.first;
    const std::string& b = shards.second;
    CAPTURE(a);
    CAPTURE(b);
    TempDir d("faults-two");
    const std::string dir = d.file("run");
    alcal::test::RunResult ra, rb;
    std::thread ta([&] {
      ra = run_cli("experiment --config " + kFaultsGrid + " --out " + dir + " --shard " + a);
    });
    std::thread tb([&] {
      rb = run_cli("experiment --config " + kFaultsGrid + " --out " + dir + " --shard " + b);
    });
    ta.join();
    tb.join();
    CAPTURE(ra.output);
    CAPTURE(rb.output);
    REQUIRE(ra.status == 0);
    REQUIRE(rb.status == 0);
    // The 1/1 runner may finish first and skip the other's cells: rerun what is left.
    const int left = cells_run(experiment(dir));
    CHECK(cells_run(ra.output) + cells_run(rb.output) + left == kCells);
    CHECK(merged_summary(dir) == ref.summary);
    CHECK(read_text(dir + "/results.csv") == ref.results);
    check_cells_intact(dir);
    CHECK(fs::is_empty(dir + "/claims"));
  }
}

TEST_CASE("claims left by killed runners do not block the next run; a live runner's claim does") {
  const Reference& ref = reference();
  TempDir d("faults-claims");
  const std::string dir = d.file("run");
  fs::create_directories(dir + "/claims");
  // A dead process of this host: a child that has exited and been reaped.
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  const std::string host = alcal::this_host();
  write_text(dir + "/claims/gsx_pool_b20_p300_r0.claim", host + " " + std::to_string(child) + "\n");
  // Another host's runner with a fresh heartbeat, and one silent for an hour.
  const std::string live = dir + "/claims/mcd_pool_b20_p300_r0.claim",
                    lost = dir + "/claims/igs_query_b20_p0_r1.claim";
  write_text(live, "node-7 4242\n");
  write_text(lost, "node-8 4343\n");
  const struct timespec hour_ago[2] = {{::time(nullptr) - 3600, 0}, {::time(nullptr) - 3600, 0}};
  REQUIRE(::utimensat(AT_FDCWD, lost.c_str(), hour_ago, 0) == 0);

  const std::string first = experiment(dir);
  CHECK(cells_run(first) == kCells - 1);
  CHECK(first.find("mcd_pool_b20_p300_r0: being computed by node-7 (pid 4242") !=
        std::string::npos);
  CHECK(first.find("1 being computed by other runners") != std::string::npos);
  CHECK(fs::exists(live));
  CHECK_FALSE(fs::exists(lost));
  // node-7 goes silent: after the claim timeout its cell is taken over.
  const struct timespec minute_ago[2] = {{::time(nullptr) - 60, 0}, {::time(nullptr) - 60, 0}};
  REQUIRE(::utimensat(AT_FDCWD, live.c_str(), minute_ago, 0) == 0);
  CHECK(cells_run(experiment(dir)) == 0);
  CHECK(cells_run(experiment(dir, " --claim-timeout 30")) == 1);
  CHECK(merged_summary(dir) == ref.summary);
  CHECK(fs::is_empty(dir + "/claims"));
}

TEST_CASE(
    "a full disk: the error names the file and says so, finished cells stay intact, and the run "
    "resumes") {
  if (::geteuid() != 0) {
    MESSAGE("not root: cannot mount a small tmpfs; the full-disk test did not run");
    return;
  }
  const Reference& ref = reference();
  TempDir d("faults-disk");
  const std::string mnt = d.file("disk");
  fs::create_directories(mnt);
  // 16 pages: the grid copy and a few cells (each file takes at least a page) fit.
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=64k") != 0) {
    MESSAGE("mount of a tmpfs refused (" << std::strerror(errno)
                                         << "): the full-disk test did not run");
    return;
  }
  struct Unmount {
    std::string at;
    ~Unmount() { ::umount2(at.c_str(), MNT_DETACH); }
  } unmount{mnt};
  const std::string dir = mnt + "/run";
  const auto full = run_cli("experiment --config " + kFaultsGrid + " --out " + dir);
  CAPTURE(full.output);
  CHECK(full.status != 0);
  CHECK(std::regex_search(full.output, std::regex("alcal: error: " + dir +
                                                  "/(cells|claims)/[a-z_0-9]+\\.[a-z.]+: cannot "
                                                  "[a-z ]+: the disk is full")));
  check_cells_intact(dir);
  CHECK(fs::is_empty(dir + "/claims"));
  // Space is freed: the same command finishes the study.
  REQUIRE(::mount("tmpfs", mnt.c_str(), "tmpfs", MS_REMOUNT, "size=4m") == 0);
  const std::string rest = experiment(dir);
  CHECK(cells_run(rest) > 0);
  CHECK(cells_run(rest) < kCells);  // the cells finished before the disk filled were kept
  CHECK(merged_summary(dir) == ref.summary);
  check_cells_intact(dir);
}
