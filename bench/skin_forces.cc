// The skin's forces at given states (prints a table; not a test): for the physics-skin
// convergence study (tools/skin_resolution.sh), each state (t, q, u) of a stored run is put into
// a model and the skin sensed there, so that two physics skins are compared at the same states
// rather than along trajectories that part. Per state: t, the wall and self-contact force
// totals (Σ p·A, N; the self-contact's half, as the "contact" measure), the wall and
// self-contact contact areas (faces above measures.threshold, m²; the self-contact's half), then
// per skin part its summed force on its segment (x, y, z, ground, N).
//
// usage: skin_forces SCENARIO STATES [--set key=value]...
//   STATES: text, one state per line: t, then the model's nq q values, then its nu u values.
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dynamics/skin_block.h"
#include "scenarios/models.h"
#include "bench/bench_args.h"

using namespace fetalsim;

int main(int argc, char** argv) try {
  const bench::Args args = bench::parseArgs(argc, argv);
  const std::vector<std::string>&positional = args.positional, &sets = args.sets;
  if (positional.size() != 2) {
    std::fprintf(stderr, "usage: skin_forces SCENARIO STATES [--set key=value]...\n");
    return 2;
  }
  scenarios::Scenario sc = scenarios::Scenario::fromFile(positional[0]);
  for (const auto& s : sets) sc.set(s);
  const scenarios::CompiledModel cm = scenarios::compile(sc);
  const dynamics::Engine& e = *cm.engine;
  std::size_t b = e.numBlocks();
  for (std::size_t i = 0; i < e.numBlocks(); ++i)
    if (dynamic_cast<const dynamics::SkinBlock*>(&e.block(i))) b = i;
  if (b == e.numBlocks()) throw std::runtime_error("the model has no skin block");
  const auto& skin = static_cast<const dynamics::SkinBlock&>(e.block(b));
  const double threshold = sc.number("measures.threshold");
  dynamics::Workspace ws = e.makeWorkspace();
  auto& sws = static_cast<dynamics::SkinWorkspace&>(*ws.blocks[b]);
  std::mt19937_64 rng(cm.seed);
  std::vector<double> y(e.stateSize()), ydot(e.stateSize()), d(e.discreteSize());
  e.initialState(rng, y.data());
  e.initialDiscrete(rng, d.data());
  dynamics::DelayBank bank = e.makeDelayBank(0.001);
  const dynamics::Slice qs = e.qSlice(), us = e.uSlice();
  std::vector<double> area;
  for (const auto& part : skin.params().parts)
    for (const auto& f : part.mesh.faces) area.push_back(f.area);
  std::ifstream in(positional[1]);
  if (!in) throw std::runtime_error("cannot read " + positional[1]);
  std::printf("# %s; %zu physics faces\n", cm.description.c_str(), skin.faces());
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    double t;
    if (!(ls >> t)) continue;
    for (std::size_t i = 0; i < qs.size; ++i) ls >> y[qs.offset + i];
    for (std::size_t i = 0; i < us.size; ++i) ls >> y[us.offset + i];
    if (!ls) throw std::runtime_error("a line of " + positional[1] + " has fewer than 1 + nq + nu numbers");
    e.evaluate(t, y.data(), bank, d.data(), ws, ydot.data());
    double wall_area = 0, self_area = 0;
    for (std::size_t f = 0; f < area.size(); ++f) {
      if (sws.p_wall[f] > threshold) wall_area += area[f];
      if (sws.p_self[f] > threshold) self_area += area[f];
    }
    std::printf("%.6f %.9g %.9g %.9g %.9g", t, sws.wall_force, 0.5 * sws.self_force, wall_area, 0.5 * self_area);
    for (std::size_t p = 0; p < skin.params().parts.size(); ++p)
      for (int k = 3; k < 6; ++k) std::printf(" %.9g", sws.part_force[6 * p + k]);
    std::printf("\n");
  }
  return 0;
} catch (const std::exception& ex) {
  std::fprintf(stderr, "skin_forces: %s\n", ex.what());
  return 1;
}
