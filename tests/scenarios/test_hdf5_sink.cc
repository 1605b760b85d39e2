// results.h5's matrix groups: a one-joint run's learned weights, written through the HDF5 sink
// over several flushes, read back with the HDF5 C API equal the simulation's discrete state at
// each snapshot bit for bit, in datasets (N, units, tactile) chunked one snapshot per chunk;
// cutting the file back (resume) keeps that layout; plain groups keep `data` and `columns`.
#include <doctest/doctest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dynamics/spinal_circuit_block.h"
#include "scenarios/hdf5_sink.h"
#include "scenarios/models.h"

using namespace fetalsim;
using namespace fetalsim::dynamics;

namespace {

// Passes every row on to the HDF5 sink and, for one group, keeps a copy of the simulation's
// discrete parameters at the moment the sample is taken.
class RecordingSink : public OutputSink {
 public:
  RecordingSink(OutputSink& inner, const Simulation*& sim, std::size_t group, Slice params)
      : inner_(inner), sim_(sim), group_(group), params_(params) {}
  void append(std::size_t g, double t, const double* row) override {
    if (g == group_) {
      times.push_back(t);
      const double* d = sim_->discrete().data() + params_.offset;
      weights.insert(weights.end(), d, d + params_.size);
    }
    inner_.append(g, t, row);
  }
  void flush(double t, const SolverStats& s) override {
    ++flushes;
    inner_.flush(t, s);
  }
  std::vector<std::uint64_t> rows() const override { return inner_.rows(); }
  void truncate(const std::vector<std::uint64_t>& r) override { inner_.truncate(r); }

  std::vector<double> times, weights;  // weights: one paramSize() block per snapshot
  int flushes = 0;

 private:
  OutputSink& inner_;
  const Simulation*& sim_;
  std::size_t group_;
  Slice params_;
};

struct H5 {
  hid_t id;
  herr_t (*close)(hid_t);
  ~H5() {
    if (id >= 0) close(id);
  }
};

std::vector<hsize_t> dims(hid_t ds) {
  H5 space{H5Dget_space(ds), H5Sclose};
  std::vector<hsize_t> d(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space.id)));
  H5Sget_simple_extent_dims(space.id, d.data(), nullptr);
  return d;
}

std::vector<hsize_t> chunk(hid_t ds) {
  H5 dcpl{H5Dget_create_plist(ds), H5Pclose};
  hsize_t c[8] = {};
  const int rank = H5Pget_chunk(dcpl.id, 8, c);
  return std::vector<hsize_t>(c, c + (rank > 0 ? rank : 0));
}

std::vector<double> readAll(hid_t ds) {
  std::size_t n = 1;
  for (hsize_t d : dims(ds)) n *= d;
  std::vector<double> v(n);
  if (n > 0) REQUIRE(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
  return v;
}

bool exists(hid_t loc, const char* name) { return H5Lexists(loc, name, H5P_DEFAULT) > 0; }

}  // namespace

TEST_CASE("circuit_params in results.h5: one dataset per weight matrix, equal to the run's weights") {
  // 0.6 s at 20 snapshots per second with a flush every 0.2 s: 13 snapshots over 3 flushes;
  // a fast learning rate so that the weights differ from snapshot to snapshot.
  // The quick-start scenario (the one-joint model, uneven touch), found beside this file.
  const auto scenario = std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() /
                        "scenarios" / "default.toml";
  auto sc = scenarios::Scenario::fromFile(scenario.string());
  for (const char* s : {"run.duration=0.6", "output.checkpoint_interval=0.2", "output.circuit_params.rate=20",
                        "learning.eta=0.5"})
    sc.set(s);
  auto cm = scenarios::compile(sc);
  const Engine& e = *cm.engine;
  const auto& groups = e.outputGroups();
  const std::size_t g_params = e.findGroup("circuit_params");
  std::size_t b_circuit = e.numBlocks();
  for (std::size_t b = 0; b < e.numBlocks(); ++b)
    if (e.block(b).name() == "circuit") b_circuit = b;
  REQUIRE(b_circuit < e.numBlocks());
  const auto& circuit = dynamic_cast<const SpinalCircuitBlock&>(e.block(b_circuit));
  const std::size_t n = circuit.params().units, K = circuit.params().tactile;
  REQUIRE(n > 0);
  REQUIRE(K > 0);
  REQUIRE(groups[g_params].isMatrixGroup());
  CHECK(groups[g_params].columns.empty());
  CHECK(groups[g_params].width() == 2 * n * K);

  const std::string path = (std::filesystem::temp_directory_path() /
                            ("fetalsim_test_matrix_groups_" + std::to_string(::getpid()) + ".h5"))
                               .string();
  const Simulation* simp = nullptr;
  std::vector<double> times, weights;
  {
    scenarios::Hdf5Sink h5(path, groups, cm.settings.sampling, true);
    RecordingSink sink(h5, simp, g_params, e.paramSlice(b_circuit));
    Simulation sim(e, cm.settings, 11);
    simp = &sim;
    sim.start();
    sim.run(sink, "");
    CHECK(sink.flushes == 3);
    times = sink.times;
    weights = sink.weights;
  }
  const std::size_t N = times.size();
  REQUIRE(N == 13);
  // The weights move between snapshots, so a shifted or interleaved read would be caught.
  CHECK(std::memcmp(weights.data(), weights.data() + (N - 1) * 2 * n * K, 2 * n * K * sizeof(double)) != 0);

  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  {
    H5 file{H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
    REQUIRE(file.id >= 0);
    H5 grp{H5Gopen2(file.id, "circuit_params", H5P_DEFAULT), H5Gclose};
    REQUIRE(grp.id >= 0);
    CHECK_FALSE(exists(grp.id, "data"));
    CHECK(H5Aexists(grp.id, "columns") == 0);
    CHECK(H5Aexists(grp.id, "matrices") > 0);
    CHECK(H5Aexists(grp.id, "rate_hz") > 0);
    CHECK(H5Aexists(grp.id, "window_s") > 0);
    H5 time{H5Dopen2(grp.id, "time", H5P_DEFAULT), H5Dclose};
    const std::vector<double> t_file = readAll(time.id);
    REQUIRE(t_file.size() == N);
    CHECK(std::memcmp(t_file.data(), times.data(), N * sizeof(double)) == 0);
    const char* names[] = {"W_alpha", "W_no"};
    for (std::size_t m = 0; m < 2; ++m) {
      INFO(names[m]);
      H5 ds{H5Dopen2(grp.id, names[m], H5P_DEFAULT), H5Dclose};
      REQUIRE(ds.id >= 0);
      CHECK(dims(ds.id) == std::vector<hsize_t>{N, n, K});
      CHECK(chunk(ds.id) == std::vector<hsize_t>{1, n, K});
      const std::vector<double> w = readAll(ds.id);
      REQUIRE(w.size() == N * n * K);
      // Snapshot s of matrix m is the slice [m·n·K, (m + 1)·n·K) of the weights at s.
      for (std::size_t s = 0; s < N; ++s)
        CHECK(std::memcmp(w.data() + s * n * K, weights.data() + s * 2 * n * K + m * n * K,
                          n * K * sizeof(double)) == 0);
    }
    // A plain group as before.
    H5 q{H5Gopen2(file.id, "q", H5P_DEFAULT), H5Gclose};
    CHECK(exists(q.id, "data"));
    CHECK(H5Aexists(q.id, "columns") > 0);
    CHECK(H5Aexists(q.id, "matrices") == 0);
  }

  // Cut back to 5 snapshots (as a resume does) through a sink that reopens the file.
  {
    scenarios::Hdf5Sink h5(path, groups, cm.settings.sampling, false);
    std::vector<std::uint64_t> rows = h5.rows();
    CHECK(rows[g_params] == N);
    rows[g_params] = 5;
    h5.truncate(rows);
  }
  {
    H5 file{H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
    H5 ds{H5Dopen2(file.id, "circuit_params/W_no", H5P_DEFAULT), H5Dclose};
    CHECK(dims(ds.id) == std::vector<hsize_t>{5, n, K});
    const std::vector<double> w = readAll(ds.id);
    const double* last = weights.data() + 4 * 2 * n * K + n * K;  // W_no of snapshot 4
    CHECK(std::memcmp(w.data() + 4 * n * K, last, n * K * sizeof(double)) == 0);
  }
  std::remove(path.c_str());
}

TEST_CASE("a block that declares no parameter matrices gets one 1 × paramSize matrix 'params'") {
  struct Flat : OdeBlock {
    std::string name() const override { return "flat"; }
    std::size_t stateSize() const override { return 1; }
    std::vector<std::string> stateNames() const override { return {"x"}; }
    void initialState(std::mt19937_64&, double* y0) const override { y0[0] = 0; }
    void derivatives(const EvalContext&, const double*, double* ydot) const override { ydot[0] = 0; }
    std::size_t paramSize() const override { return 3; }
  };
  Engine e(nullptr);
  e.addBlock(std::make_unique<Flat>());
  e.finalize();
  REQUIRE(e.outputGroups().size() == 2);
  const OutputGroupSpec& g = e.outputGroups()[1];
  CHECK(g.name == "flat_params");
  REQUIRE(g.matrices.size() == 1);
  CHECK(g.matrices[0].name == "params");
  CHECK(g.matrices[0].rows == 1);
  CHECK(g.matrices[0].cols == 3);
  CHECK(g.width() == 3);
}
