// The run loop: the same seed gives identical samples; a run restored from a checkpoint
// continues bit for bit like one that never stopped (delay lines included); the delay step
// limit and breakpoints are as documented.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "dynamics/checkpoint.h"
#include "dynamics/memory_sink.h"
#include "dynamics/simulation.h"
#include "resume_support.h"
#include "scenarios/models.h"

using namespace fetalsim;
using dynamics::MemorySink;
using dynamics::Simulation;

namespace {
// A validation model by name: chain, delayed_feedback, delay_equation, or the one-joint model
// with uneven touch (simple).
scenarios::CompiledModel model(const std::string& kind, const std::vector<std::string>& sets) {
  const std::string dir = FETALSIM_MODEL_DIR;
  const std::string text = kind == "chain"            ? "[model]\nfile = \"" + dir + "/validation/chain.toml\"\n"
                         : kind == "delayed_feedback" ? "[model]\nkind = \"delayed_feedback\"\nfile = \"" + dir + "/validation/oscillator.toml\"\n"
                         : kind == "simple"           ? "[model]\nfile = \"" + dir + "/simple/uneven.toml\"\n"
                                                      : "[model]\nkind = \"" + kind + "\"\n";
  auto sc = scenarios::Scenario::fromString(text, "test");
  for (const auto& s : sets) sc.set(s);
  return scenarios::compile(sc);
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  // (memcmp must not see the null data() of an empty vector: a group sampled never.)
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}
}  // namespace

TEST_CASE("same scenario and seed: identical samples, bit for bit, another seed differs") {
  // The one-joint model draws its oscillators' initial states and its weights from the seed.
  auto run = [](int seed) {
    auto cm = model("simple", {"run.duration=0.2", "output.checkpoint_interval=0.05", "run.seed=" + std::to_string(seed)});
    Simulation sim(*cm.engine, cm.settings, cm.seed);
    MemorySink sink(cm.engine->outputGroups());
    sim.start();
    sim.run(sink, "");
    const std::size_t g_q = cm.engine->findGroup("q");
    std::vector<double> all;
    for (std::size_t r = 0; r < sink.times(g_q).size(); ++r)
      for (std::size_t c = 0; c < 4; ++c) all.push_back(sink.at(g_q, r, c));
    return all;
  };
  const auto a = run(1), b = run(1), c = run(2);
  CHECK(a.size() == 21 * 4);
  CHECK(sameBits(a, b));
  CHECK_FALSE(sameBits(a, c));
}

TEST_CASE("restoring a checkpoint continues exactly as the uninterrupted run") {
  for (const std::string kind : {"chain", "delayed_feedback", "delay_equation"}) {
    INFO(kind);
    const std::vector<std::string> sets = {"run.duration=3", "output.checkpoint_interval=1"};
    auto cm = model(kind, sets);
    // Uninterrupted, and stopped at t = 1 (checkpoint payload taken there), restored into a
    // new simulation.
    auto cm1 = model(kind, {"run.duration=1", "output.checkpoint_interval=1"});
    const auto r = testing::runAndResume(cm, cm1);
    CHECK(r.t_restored == 1.0);
    CHECK(sameBits(r.full->y(), r.resumed->y()));
    CHECK(r.full->stats().steps == r.resumed->stats().steps);
    CHECK(r.full->stats().rhs_evals == r.resumed->stats().rhs_evals);
    for (std::size_t g = 0; g < cm.engine->outputGroups().size(); ++g)
      CHECK(sameBits(r.sink_full->times(g), r.sink_part->times(g)));
  }
}

TEST_CASE("a step limit at or above the smallest delay is refused, the default is half of it") {
  CHECK_THROWS(model("delayed_feedback", {"solver.max_step=0.05"}));
  auto cm = model("delayed_feedback", {});
  CHECK(cm.engine->minDelay() == 0.05);
  Simulation sim(*cm.engine, cm.settings, cm.seed);
  const auto bp = sim.breakpoints();
  REQUIRE(bp.size() == 3);  // breakpoint_order 3 by default
  CHECK(bp[0] == 0.05);
  CHECK(bp[2] == doctest::Approx(0.15));
}

TEST_CASE("stops 1 ulp apart are one stop: checkpoint intervals that are not binary fractions") {
  // The breakpoint 3 × 0.05 is 0.15000000000000002, a checkpoint at 0.15 is 1 ulp before it; a
  // learning interval of 0.01 puts an update at 15 × 0.01 = 0.15 too. As two stops, the second
  // asks CVODE for a step of 1 ulp (CV_TOO_CLOSE). Intervals 0.1, 0.15, 0.3 and 0.07 (neither is a
  // binary fraction) each run to the end with every checkpoint written, and a resume from each
  // checkpoint ends bit for bit where the run ends.
  REQUIRE(3 * 0.05 != 0.15);
  for (const std::string interval : {"0.15", "0.1", "0.3", "0.07"}) {
    INFO("checkpoint_interval = " << interval);
    const std::vector<std::string> sets = {"run.duration=0.45", "output.checkpoint_interval=" + interval};
    auto cm = model("simple", sets);
    Simulation full(*cm.engine, cm.settings, cm.seed);
    MemorySink sink_full(cm.engine->outputGroups());
    full.start();
    std::vector<std::string> payloads;
    // Checkpoints are taken from inside the run through its callback: the payload at each one.
    const std::string dir = "stop_merge_ck_" + interval;
    full.run(sink_full, dir, {}, [&](const std::string&) { payloads.push_back(full.checkpoint(sink_full)); });
    CHECK(full.t() == 0.45);
    const double ival = std::stod(interval);
    // One checkpoint per interval that ends within the run (the last one may be the end), then
    // the final one.
    const auto periodic = static_cast<std::size_t>(std::floor(0.45 / ival + 1e-9));
    const bool last_is_end = std::abs(periodic * ival - 0.45) < 1e-12;
    CHECK(payloads.size() == periodic + (last_is_end ? 0 : 1));
    REQUIRE(payloads.size() >= 2);
    const double t_first = Simulation::peek(payloads.front()).t;
    CHECK(t_first == doctest::Approx(ival).epsilon(1e-14));
    Simulation resumed(*cm.engine, cm.settings, cm.seed);
    MemorySink sink_part(cm.engine->outputGroups());
    resumed.restore(payloads.front(), sink_part);
    resumed.run(sink_part, "");
    CHECK(sameBits(full.y(), resumed.y()));
    CHECK(full.stats().steps == resumed.stats().steps);
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
}

TEST_CASE("a thinned delay history (solver.history_step) keeps the Hermite bound and resumes bit for bit") {
  // The pin oscillator angle = A·sin(ωt) (A 0.1 rad, ω 2 rad/s) fed through a 50 ms delay line
  // into dz/dt = g·angle(t − D): z = gA(1 − cos ω(t − D))/ω. With samples at least 20 ms apart
  // (and a step of at most 25 ms) a Hermite piece is at most h = 45 ms long, so the delayed
  // angle is off by at most h⁴/384·Aω⁴ = 1.7e-8 rad and z by at most T times that.
  const double A = 0.1, w = 2.0, g = 1.0, D = 0.05, T = 3.0, h_max = 0.045;
  const std::vector<std::string> sets = {"run.duration=3", "solver.rtol=1e-11", "solver.atol=1e-13", "output.dde.rate=100",
                                         "output.checkpoint_interval=1", "solver.history_step=0.02"};
  auto cm = model("delayed_feedback", sets);
  REQUIRE(cm.settings.history_step == 0.02);
  Simulation sim(*cm.engine, cm.settings, cm.seed);
  MemorySink sink(cm.engine->outputGroups());
  sim.start();
  const std::size_t cap = sim.history().capacity();
  double last = 0, min_gap = 1.0;
  std::size_t samples_seen = 0;
  std::vector<std::string> payloads;
  sim.run(sink, "thinned_history_ck", [&](double, double) {
    const auto& h = sim.history();
    if (h.lastTime() != last) {
      min_gap = std::min(min_gap, h.lastTime() - last);
      last = h.lastTime();
      ++samples_seen;
    }
  }, [&](const std::string&) { payloads.push_back(sim.checkpoint(sink)); });
  // Samples at least history_step apart, except where a stop (a breakpoint 0.05, 0.1, 0.15 s, a
  // checkpoint) comes sooner: no gap below the shortest distance of a stop to a sample.
  CHECK(samples_seen < T / 0.02 + 20);
  CHECK(min_gap > 1e-6);
  CHECK(sim.history().capacity() == cap);  // fixed: never grown
  const std::size_t g_dde = cm.engine->findGroup("dde");
  double worst = 0;
  for (std::size_t r = 0; r < sink.times(g_dde).size(); ++r) {
    const double t = sink.times(g_dde)[r];
    const double z = t <= D ? 0.0 : g * A * (1 - std::cos(w * (t - D))) / w;
    worst = std::max(worst, std::abs(sink.at(g_dde, r, 0) - z));
  }
  const double bound = T * g * std::pow(h_max, 4) / 384 * A * std::pow(w, 4);
  MESSAGE("thinned history: max |z - z_exact| " << worst << ", bound " << bound << ", " << samples_seen << " samples");
  CHECK(worst <= bound + 1e-9);
  // Resumed from the first checkpoint: the same end, bit for bit.
  REQUIRE(!payloads.empty());
  Simulation resumed(*cm.engine, cm.settings, cm.seed);
  MemorySink sink2(cm.engine->outputGroups());
  resumed.restore(payloads.front(), sink2);
  resumed.run(sink2, "");
  CHECK(sameBits(sim.y(), resumed.y()));
  std::error_code ec;
  std::filesystem::remove_all("thinned_history_ck", ec);
  // A history step that, with the largest step, reaches the smallest delay is refused.
  CHECK_THROWS_WITH(model("delayed_feedback", {"solver.history_step=0.03"}),
                    doctest::Contains("solver.history_step"));
}

TEST_CASE("window reducer: one row per window holding the mean of that window's samples") {
  auto raw_cm = model("delay_equation", {"run.duration=3", "output.dde.rate=100"});
  auto red_cm = model("delay_equation", {"run.duration=3", "output.dde.rate=100", "output.dde.window=0.5"});
  Simulation raw(*raw_cm.engine, raw_cm.settings, 1), red(*red_cm.engine, red_cm.settings, 1);
  MemorySink rs(raw_cm.engine->outputGroups()), ws(red_cm.engine->outputGroups());
  raw.start();
  raw.run(rs, "");
  red.start();
  red.run(ws, "");
  // Windows [0, 0.5), ..., [2.5, 3): six complete windows of 50 samples each; the sample at
  // t = 3 opens a seventh, incomplete window, which is not written.
  const std::size_t g = raw_cm.engine->findGroup("dde");
  REQUIRE(red_cm.engine->findGroup("dde") == g);
  REQUIRE(ws.times(g).size() == 6);
  for (std::size_t w = 0; w < 6; ++w) {
    double sum = 0;
    for (std::size_t r = 50 * w; r < 50 * (w + 1); ++r) sum += rs.at(g, r, 0);
    CHECK(ws.times(g)[w] == doctest::Approx(0.5 * (w + 1)));
    CHECK(ws.at(g, w, 0) == doctest::Approx(sum / 50).epsilon(1e-14));
  }
}

TEST_CASE("Adams, BDF dense, BDF SPGMR and Adams-Newton agree on the chain within their tolerance") {
  std::vector<std::vector<double>> finals;
  for (const char* m : {"solver.method=adams", "solver.method=bdf", "solver.linear_solver=spgmr",
                        "solver.iteration=newton"}) {
    std::vector<std::string> sets = {"run.duration=2", "solver.rtol=1e-10", "solver.atol=1e-12", m};
    if (std::string(m).find("spgmr") != std::string::npos) sets.push_back("solver.method=bdf");
    if (std::string(m).find("newton") != std::string::npos) sets.push_back("solver.linear_solver=spgmr");
    auto cm = model("chain", sets);
    Simulation sim(*cm.engine, cm.settings, cm.seed);
    MemorySink sink(cm.engine->outputGroups());
    sim.start();
    sim.run(sink, "");
    finals.push_back(sim.y());
    if (std::string(m).find("spgmr") != std::string::npos || std::string(m).find("newton") != std::string::npos)
      CHECK(sim.stats().lin_iters > 0);  // Newton with SPGMR really ran
    if (std::string(m) == "solver.method=bdf") CHECK(sim.stats().jac_evals > 0);
  }
  // The chain is chaotic: 2 s keeps the three within ~1e-6 of each other at rtol 1e-10.
  for (std::size_t i = 0; i < finals[0].size(); ++i) {
    CHECK(finals[1][i] == doctest::Approx(finals[0][i]).epsilon(1e-5).scale(1.0));
    CHECK(finals[2][i] == doctest::Approx(finals[0][i]).epsilon(1e-5).scale(1.0));
    CHECK(finals[3][i] == doctest::Approx(finals[0][i]).epsilon(1e-5).scale(1.0));
  }
}

TEST_CASE("output groups are found by name, a missing name is an error that names it") {
  auto cm = model("delay_equation", {"run.duration=0.1"});
  const dynamics::Engine& e = *cm.engine;
  const std::size_t g = e.findGroup("dde");
  CHECK(e.outputGroups()[g].name == "dde");
  CHECK(e.outputGroups()[g].findColumn("z") == 0);
  try {
    e.findGroup("energy");  // no body: no energy group
    FAIL("findGroup accepted a missing group");
  } catch (const std::invalid_argument& ex) {
    CHECK(std::string(ex.what()).find("'energy'") != std::string::npos);
    CHECK(std::string(ex.what()).find("dde") != std::string::npos);
  }
  CHECK_THROWS_AS(e.outputGroups()[g].findColumn("y"), std::invalid_argument);
}

TEST_CASE("a checkpoint streamed into its file is the file of the whole payload, byte for byte") {
  auto cm = model("simple", {"run.duration=0.1", "output.checkpoint_interval=0"});
  Simulation sim(*cm.engine, cm.settings, cm.seed);
  MemorySink sink(cm.engine->outputGroups());
  sim.start();
  sim.run(sink, "");
  const std::string payload = sim.checkpoint(sink);
  REQUIRE(payload.size() > (1u << 20));  // more than the stream's 1 MiB buffer
  const auto a = dynamics::writeCheckpoint("ck_stream_a", 1, payload);
  const auto b = dynamics::writeCheckpoint("ck_stream_b", 1, [&](std::ostream& os) { sim.writeCheckpointPayload(os, sink); });
  auto bytes = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  CHECK(bytes(a) == bytes(b));
  CHECK(dynamics::readCheckpoint(b) == payload);
  // A payload writer that fails (as a full disk would) leaves no file behind and names the file.
  CHECK_THROWS_WITH(dynamics::writeCheckpoint("ck_stream_b", 2, [](std::ostream& os) { os.setstate(std::ios::badbit); }),
                    doctest::Contains("checkpoint_00000002.bin.tmp"));
  CHECK_FALSE(std::filesystem::exists("ck_stream_b/checkpoint_00000002.bin.tmp"));
  std::error_code ec;
  std::filesystem::remove_all("ck_stream_a", ec);
  std::filesystem::remove_all("ck_stream_b", ec);
}

TEST_CASE("a checkpoint's checksum is the CRC-32 of its payload: a flipped byte is refused, version 3 files still read") {
  auto bytes = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  auto put = [](const std::filesystem::path& p, const std::string& b) {
    std::ofstream(p, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
  };
  // CRC-32's standard check value: "123456789" -> 0xCBF43926 (the checksum's last 8 bytes).
  const auto f = dynamics::writeCheckpoint("ck_crc", 1, std::string("123456789"));
  const std::string b = bytes(f);
  REQUIRE(b.size() == 8 + 4 + 8 + 9 + 8);
  std::uint64_t sum = 0;
  std::memcpy(&sum, b.data() + b.size() - 8, 8);
  CHECK(sum == 0xCBF43926ull);
  std::uint32_t version = 0;
  std::memcpy(&version, b.data() + 8, 4);
  CHECK(version == 4);
  CHECK(dynamics::readCheckpoint(f) == "123456789");
  // One payload byte flipped: the file fails its checksum, by name.
  std::string bad = b;
  bad[20] ^= 0x01;
  put("ck_crc/checkpoint_00000002.bin", bad);
  CHECK_THROWS_WITH(dynamics::readCheckpoint("ck_crc/checkpoint_00000002.bin"), doctest::Contains("fails its checksum"));
  // The newest file damaged: the previous one is taken, and why is reported.
  std::vector<std::string> problems;
  std::filesystem::path which;
  CHECK(dynamics::readLatestCheckpoint("ck_crc", &which, &problems).value() == "123456789");
  CHECK(which.filename() == "checkpoint_00000001.bin");
  REQUIRE(problems.size() == 1);
  // A version 3 file (the same payload, FNV-1a's checksum) is still read; a newer version is refused.
  std::string v3 = b;
  const std::uint32_t three = 3, five = 5;
  std::memcpy(&v3[8], &three, 4);
  const std::uint64_t fnv = dynamics::fnv1a64("123456789");
  std::memcpy(&v3[v3.size() - 8], &fnv, 8);
  put("ck_crc/v3.bin", v3);
  CHECK(dynamics::readCheckpoint("ck_crc/v3.bin") == "123456789");
  std::string v5 = b;
  std::memcpy(&v5[8], &five, 4);
  put("ck_crc/v5.bin", v5);
  CHECK_THROWS_WITH(dynamics::readCheckpoint("ck_crc/v5.bin"), doctest::Contains("format version 5"));
  std::error_code ec;
  std::filesystem::remove_all("ck_crc", ec);
}
