// Cost of writing results.h5 (prints figures; not a test): a scenario's output groups, at its
// sampling rates, filled with seeded random rows and flushed every `interval` simulated
// seconds through the journalled sink that runs use (scenarios/hdf5_sink.h). Prints the time
// per flush, the part of it spent journalling (copying the bytes HDF5 overwrites, writing and
// syncing the journal, syncing the folder), the journal's bytes per flush against the data's,
// and the cost per simulated second. Random rows barely compress: a worst case for size.
//
// usage: bench_results_io [scenario.toml] [flushes] [interval_s] [dir] [--set key=value]...
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "scenarios/hdf5_sink.h"
#include "scenarios/models.h"
#include "scenarios/results_journal.h"
#include "bench/bench_args.h"

using namespace fetalsim;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) try {
  const bench::Args args = bench::parseArgs(argc, argv);
  const std::vector<std::string>&positional = args.positional, &sets = args.sets;
  scenarios::Scenario sc = !positional.empty() ? scenarios::Scenario::fromFile(positional[0]) : scenarios::Scenario();
  const int flushes = positional.size() > 1 ? std::stoi(positional[1]) : 200;
  const double interval = positional.size() > 2 ? std::stod(positional[2]) : 1.0;
  const std::string dir = positional.size() > 3 ? positional[3] : std::filesystem::temp_directory_path().string();
  for (const auto& s : sets) sc.set(s);
  scenarios::CompiledModel cm = scenarios::compile(sc);
  const auto& groups = cm.engine->outputGroups();
  const auto& sampling = cm.settings.sampling;
  const std::string path = dir + "/bench_results_io.h5";
  std::filesystem::remove(path);

  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  scenarios::Hdf5Sink sink(path, groups, sampling, true);
  std::vector<double> per_flush;
  std::uint64_t data_bytes = 0;
  double t = 0;
  for (int f = 0; f < flushes; ++f) {
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const double rate = sampling[g].window > 0 ? 1.0 / sampling[g].window : sampling[g].rate;
      if (rate <= 0) continue;
      const auto rows = static_cast<std::size_t>(std::llround(rate * interval));
      std::vector<double> row(groups[g].width());
      for (std::size_t r = 0; r < rows; ++r) {
        for (double& v : row) v = u(rng);
        sink.append(g, t + static_cast<double>(r) / rate, row.data());
      }
      data_bytes += rows * (row.size() + 1) * 8;
    }
    t += interval;
    const auto t0 = Clock::now();
    sink.flush(t, dynamics::SolverStats{});
    per_flush.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  const auto& js = sink.journal().stats();
  double total = 0;
  for (double x : per_flush) total += x;
  std::sort(per_flush.begin(), per_flush.end());
  std::printf("model: %s\nfolder: %s\n", cm.description.c_str(), dir.c_str());
  std::printf("%d flushes, one per %g simulated s; %.3f MB of rows uncompressed, file %.3f MB\n", flushes, interval,
              data_bytes / 1e6, std::filesystem::file_size(path) / 1e6);
  std::printf("flush: mean %.3f ms, median %.3f ms, max %.3f ms\n", 1e3 * total / flushes,
              1e3 * per_flush[per_flush.size() / 2], 1e3 * per_flush.back());
  std::printf("journal: %.3f ms per modification (%.1f %% of the flush time), %.1f records and %.1f kB of old "
              "bytes per modification (%.2f %% of the rows' bytes), %.1f syncs per modification\n",
              1e3 * js.seconds / js.modifications, 100 * js.seconds / total,
              static_cast<double>(js.records) / js.modifications, js.bytes / 1e3 / js.modifications,
              100.0 * static_cast<double>(js.bytes) / static_cast<double>(data_bytes),
              static_cast<double>(js.syncs) / js.modifications);
  std::printf("cost per simulated second: %.3f ms of writing, of which %.3f ms journalling\n", 1e3 * total / t,
              1e3 * js.seconds / t);
  std::filesystem::remove(path);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_results_io: %s\n", e.what());
  return 1;
}
