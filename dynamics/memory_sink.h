#pragma once
// An OutputSink that keeps every row in memory: for validation cases, tests and benchmarks.

#include <cstdint>
#include <vector>

#include "dynamics/simulation.h"

namespace fetalsim::dynamics {

class MemorySink : public OutputSink {
 public:
  explicit MemorySink(const std::vector<OutputGroupSpec>& groups) {
    for (const auto& g : groups) groups_.push_back({g.width(), {}, {}});
  }
  void append(std::size_t g, double t, const double* row) override {
    groups_[g].times.push_back(t);
    groups_[g].data.insert(groups_[g].data.end(), row, row + groups_[g].width);
  }
  void flush(double, const SolverStats& s) override { last_stats = s; }
  std::vector<std::uint64_t> rows() const override {
    std::vector<std::uint64_t> r;
    for (const auto& g : groups_) r.push_back(g.times.size());
    return r;
  }
  void truncate(const std::vector<std::uint64_t>& rows) override {
    for (std::size_t g = 0; g < groups_.size(); ++g) {
      groups_[g].times.resize(rows[g]);
      groups_[g].data.resize(rows[g] * groups_[g].width);
    }
  }
  const std::vector<double>& times(std::size_t g) const { return groups_[g].times; }
  /// Value c of row r of group g (in a matrix group, matrix after matrix, each row-major).
  double at(std::size_t g, std::size_t r, std::size_t c) const {
    return groups_[g].data[r * groups_[g].width + c];
  }
  SolverStats last_stats;

 private:
  struct Group {
    std::size_t width;
    std::vector<double> times, data;
  };
  std::vector<Group> groups_;
};

}  // namespace fetalsim::dynamics
