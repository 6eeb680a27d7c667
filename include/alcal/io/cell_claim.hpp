#pragma once
// Claims on experiment cells, so that two runners on one directory (the same shard
// started twice, overlapping shards, a resubmitted cluster task whose first attempt
// still runs) do not compute one cell at the same time.
//
// A claim is a small file (claims/<cell>.claim) created exclusively (O_EXCL) and holding
// "host pid". While it is held, a heartbeat thread refreshes its modification time every
// few seconds. A claim is stale, and may be taken over, when
//   - its holder is a process of this host that no longer exists (a killed runner), or
//   - it has not been refreshed for `stale_after` seconds (a runner on a lost node).
// Taking over a stale claim is not atomic across runners: two runners may, rarely,
// compute the same cell. That costs time, never correctness: a cell's bytes depend only
// on the grid, and every write is an atomic rename.
#include <memory>
#include <string>

namespace alcal {

// Whether `pid` names a live process on this host.
bool process_alive(long pid);

struct ClaimHolder {
  std::string host;
  long pid = 0;
  double age_seconds = 0;  // since the holder's last heartbeat
};

class CellClaim {
 public:
  CellClaim(const CellClaim&) = delete;
  CellClaim& operator=(const CellClaim&) = delete;
  ~CellClaim();  // stops the heartbeat and removes the claim file
  const std::string& path() const { return path_; }

  struct Attempt {
    std::unique_ptr<CellClaim> claim;  // set: ours
    ClaimHolder holder;                // otherwise: who holds it
  };
  // Claims `path`, taking over a stale claim. Throws FileError naming the file when it
  // cannot be written (a full disk, no permission).
  static Attempt acquire(const std::string& path, double stale_after_seconds);

  // The holder of the claim at `path`, and whether the claim is stale. False when there
  // is no claim.
  static bool is_stale(const std::string& path, double stale_after_seconds,
                       ClaimHolder* holder = nullptr);

 private:
  struct Heartbeat;
  CellClaim(std::string path, double period_seconds);
  std::string path_;
  std::unique_ptr<Heartbeat> heartbeat_;
};

}  // namespace alcal
