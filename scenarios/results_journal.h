#pragma once
// Crash-safe modification of results.h5: a rollback journal under an HDF5 file driver.
//
// HDF5 updates its metadata (superblock, object headers, chunk indexes, the last partly
// filled chunk) in place, so a process killed while HDF5 writes leaves a file that HDF5 can
// no longer open, and with it every result of the run. fetalsim therefore opens results.h5
// for writing only through the driver below (POSIX pread/pwrite, like HDF5's sec2 driver),
// and only between FileJournal::begin() and commit():
//
//   begin()   records the file's size in `results.h5.journal` and syncs it;
//   a write   into the bytes that existed at begin() is held in memory (by 4 KiB page; reads
//             see it); writes past that size go to the file at once (undone by truncation);
//   settling  (at the close, or a truncation) writes the held pages' old contents, and the
//             bytes a truncation drops, into the journal, syncs it once, then writes the
//             pages into the file, which the close syncs;
//   commit()  (after H5Fclose, which syncs the file) removes the journal and syncs the folder:
//             the modification is durable;
//   rollback() or recover() (a journal left by a kill, a power cut or a failed write) writes
//             the old bytes back, truncates the file to its size at begin(), syncs, and
//             removes the journal: the file is again exactly as at the last commit.
//
// Each journal record carries its own checksum, and the journal is synced before any byte of
// the old file is overwritten, so a torn record belongs to a write that never reached it. Recovery is
// idempotent, so a kill during recovery is recovered by the next one. No data is copied but
// the bytes HDF5 overwrites (metadata and the last chunk of each dataset): see
// docs/performance.md for the measured cost.
//
// Testing aids (environment variables, read once per process): FETALSIM_FAULT_KILL_AT_WRITE=k
// sends SIGKILL to the process at its k-th write (journal record or file write; odd k after
// writing half of it), FETALSIM_FAULT_ENOSPC_AFTER=n makes writes fail with "No space left on
// device" once n bytes have been written by this driver.

#include <hdf5.h>

#include <cstdint>
#include <map>
#include <set>
#include <string>

namespace fetalsim::scenarios {

class FileJournal {
 public:
  explicit FileJournal(std::string path);
  ~FileJournal();
  FileJournal(const FileJournal&) = delete;
  FileJournal& operator=(const FileJournal&) = delete;

  const std::string& path() const { return path_; }
  std::string journalPath() const { return path_ + ".journal"; }

  /// Roll back a modification that a crash interrupted (a journal left on disk). Returns true
  /// if there was one. Throws std::runtime_error if the file cannot be restored.
  bool recover();
  /// Start a modification (recovering a stale journal first).
  void begin();
  /// The modification is complete and the file closed: make it permanent.
  void commit();
  /// Undo the current modification (after a failure); safe to call when none is active.
  void rollback();
  bool active() const { return jfd_ >= 0; }
  /// A write of the current modification failed. The driver then discards further writes
  /// (HDF5 can still close the file, which rollback() restores), and commit() refuses.
  bool failed() const { return failed_; }
  void setFailed() { failed_ = true; }

  /// A file-access property list with the journalled driver, for H5Fcreate/H5Fopen with
  /// write access. The caller closes it.
  hid_t fileAccess();

  // Used by the driver. Writes into the bytes the file had at begin() are held in memory,
  // by 4 KiB page; reads see them. settle() journals the held pages' old bytes (and those a
  // truncation to `new_size` drops), syncs the journal once, then writes the pages.
  bool write(int fd, std::uint64_t addr, std::size_t size, const void* buf);
  bool read(int fd, std::uint64_t addr, std::size_t size, void* buf) const;
  bool settle(int fd, std::uint64_t new_size);

  /// What journalling has cost so far (for bench/bench_results_io).
  struct Stats {
    std::uint64_t modifications = 0, records = 0, bytes = 0, syncs = 0;
    double seconds = 0;  ///< in begin(), write(), settle() and commit(): copies, journal writes, syncs
  };
  const Stats& stats() const { return stats_; }

 private:
  bool appendRecord(std::uint64_t addr, const std::string& bytes);
  std::string path_;
  int jfd_ = -1;
  std::uint64_t orig_size_ = 0;
  std::uint64_t journal_end_ = 0;  // bytes in the journal
  bool failed_ = false;
  struct Page {
    std::string old, now;  // the bytes at begin(), and as written since
  };
  std::map<std::uint64_t, Page> pages_;       // held overwrites of the old file, by page index
  std::set<std::uint64_t> journalled_;        // pages whose old bytes are in the journal
  Stats stats_;
};

/// The last error the driver met (errno text and the file), for the message of a failed
/// HDF5 call; empty if none since the last call.
std::string takeDriverError();

}  // namespace fetalsim::scenarios
