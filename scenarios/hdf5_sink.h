#pragma once
// results.h5: one HDF5 group per output group, each with a `time` dataset (N) and attributes
// `rate_hz` and `window_s`. A plain group adds `data` (N × columns) and the attribute
// `columns`; a matrix group (learned weights) adds one dataset per matrix, (N, rows, cols) with
// one snapshot per chunk, and the attribute `matrices` (their names, in row order). Every
// dataset is extendible, chunked and compressed (shuffle + deflate). /solver/stats has one row
// per flush (t and CVODE's cumulative counters).
//
// Rows are buffered in memory and appended at each flush (at every checkpoint and at the end).
// The file is open only during a flush, and every modification (creation, a flush, the
// truncation of a resume) is journalled (scenarios/results_journal.h): a kill, a power cut or
// a failed write at any moment leaves, after recovery, the file exactly as its last complete
// flush left it. A flush returns only once its data are synced to disk. Every HDF5 call's
// status is checked; after a failed write the sink writes nothing more. Object timestamps are
// off, so two runs with the same scenario and seed write identical datasets.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dynamics/engine.h"
#include "dynamics/simulation.h"

namespace fetalsim::scenarios {

class FileJournal;

class Hdf5Sink : public dynamics::OutputSink {
 public:
  /// Create a new file (fails if the directory is not writable), or open an existing one to
  /// continue (resume) when `create` is false.
  Hdf5Sink(const std::string& path, const std::vector<dynamics::OutputGroupSpec>& groups,
           const std::vector<dynamics::GroupSampling>& sampling, bool create);
  ~Hdf5Sink() override;

  void append(std::size_t group, double t, const double* row) override;
  void flush(double t, const dynamics::SolverStats& stats) override;
  std::vector<std::uint64_t> rows() const override;
  void truncate(const std::vector<std::uint64_t>& rows) override;

  const std::string& path() const { return path_; }
  /// A write failed: the file holds what the last complete flush wrote, and nothing more is
  /// written.
  bool failed() const { return failed_; }
  /// The journal's costs so far (bench/bench_results_io).
  const FileJournal& journal() const { return *journal_; }
  /// Write a constant table /model/<name> (rows × columns, attribute `columns`).
  /// A constant table under /model/<name>, with its column names and, if given, the names that
  /// a column of indices refers to (attribute "labels", e.g. the region names).
  void writeStatic(const std::string& name, const std::vector<std::string>& columns, const std::vector<double>& data,
                   const std::vector<std::string>& labels = {});

 private:
  struct Group {
    std::string name;
    std::size_t width = 0;
    std::vector<dynamics::MatrixShape> matrices;  // empty: a plain group
    bool enabled = false;
    std::uint64_t rows_on_disk = 0;
    std::vector<double> times, data;  // buffered rows
  };
  /// One journalled modification: open (or create) the file, run `body`, close, commit; on
  /// any failure roll back and rethrow.
  void modify(bool create, const std::function<void(std::int64_t)>& body);  // an hid_t
  std::string path_;
  std::unique_ptr<FileJournal> journal_;
  bool failed_ = false;
  std::vector<Group> groups_;
  std::uint64_t stats_rows_ = 0;
};

/// Column names of /solver/stats.
const std::vector<std::string>& solverStatColumns();

}  // namespace fetalsim::scenarios
