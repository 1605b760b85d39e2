// Self-contact benchmark (prints figures; not a test): at a model's initial posture, the cost
// per RHS evaluation of the whole RHS, the skin's sense stage (pressure field of wall and
// fluid, self-contact, tactile samples), the self-contact broad phase (own brute force, and
// FCL's DynamicAABBTreeCollisionManager over the same boxes for comparison) and depths; the
// SDF build time and size; and, per segment pair (joined ones too), how deep the skins
// overlap in this posture (for the model's exclusion list).
//
// usage: bench_self_contact [scenario.toml | model.toml] [repetitions] [--set key=value]...
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision_object.h>

#include "contact/self_contact.h"
#include "dynamics/skin_block.h"
#include "scenarios/model_file.h"
#include "scenarios/models.h"
#include "bench/bench_args.h"

using namespace fetalsim;
using Clock = std::chrono::steady_clock;

namespace {
double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

struct FclPairs {
  const std::vector<std::pair<int, int>>* ignore;
  int count = 0;
};
bool countPair(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto* d = static_cast<FclPairs*>(data);
  const int sa = static_cast<int>(reinterpret_cast<std::intptr_t>(a->getUserData()));
  const int sb = static_cast<int>(reinterpret_cast<std::intptr_t>(b->getUserData()));
  for (const auto& [x, y] : *d->ignore)
    if ((x == sa && y == sb) || (x == sb && y == sa)) return false;
  ++d->count;
  return false;
}
}  // namespace

int main(int argc, char** argv) try {
  const bench::Args args = bench::parseArgs(argc, argv);
  const std::vector<std::string>&positional = args.positional, &sets = args.sets;
  const std::string input = positional.empty() ? std::string(FETALSIM_MODEL_DIR "/fetus/body.toml") : positional[0];
  const int reps = positional.size() > 1 ? std::stoi(positional[1]) : 2000;
  // A model file gets a scenario around it.
  scenarios::Scenario sc = input.find("models/") != std::string::npos || input.find("body") != std::string::npos
                               ? scenarios::Scenario::fromString("[model]\nfile = \"" + input + "\"\n", "bench")
                               : scenarios::Scenario::fromFile(input);
  for (const auto& s : sets) sc.set(s);
  auto t_build = Clock::now();
  scenarios::CompiledModel cm = scenarios::compile(sc);
  std::printf("model: %s\ncompile (with the SDF grids): %.2f s\n", cm.description.c_str(), seconds(t_build, Clock::now()));
  const dynamics::Engine& e = *cm.engine;
  std::size_t skin_b = e.numBlocks();
  for (std::size_t b = 0; b < e.numBlocks(); ++b)
    if (dynamic_cast<const dynamics::SkinBlock*>(&e.block(b))) skin_b = b;
  if (skin_b == e.numBlocks()) throw std::runtime_error("the model has no skin block");
  const auto& skin = static_cast<const dynamics::SkinBlock&>(e.block(skin_b));
  const contact::SelfContact* self = skin.selfContact();
  std::printf("skin: %zu parts, %zu faces, %zu tactile points; self-contact %s\n", skin.params().parts.size(), skin.faces(),
              skin.points(), self ? "on" : "off");

  std::mt19937_64 rng(cm.seed);
  std::vector<double> y(e.stateSize()), ydot(e.stateSize());
  e.initialState(rng, y.data());
  std::vector<double> d(e.discreteSize());
  e.initialDiscrete(rng, d.data());
  dynamics::DelayBank bank = e.makeDelayBank(0.001);
  std::vector<double> zeros(e.numDelayedSignals(), 0.0);
  bank.reset(0.0, zeros.data(), zeros.data());
  dynamics::Workspace ws = e.makeWorkspace();
  e.evaluate(0.0, y.data(), bank, d.data(), ws, ydot.data());

  auto t0 = Clock::now();
  for (int i = 0; i < reps; ++i) e.evaluate(0.0, y.data(), bank, d.data(), ws, ydot.data());
  const double rhs_us = 1e6 * seconds(t0, Clock::now()) / reps;
  const dynamics::EvalContext ctx = e.context(skin_b, 0.0, d.data(), ws);
  const double* ys = y.data() + e.blockSlice(skin_b).offset;
  t0 = Clock::now();
  for (int i = 0; i < reps; ++i) skin.sense(ctx, ys);
  const double sense_us = 1e6 * seconds(t0, Clock::now()) / reps;
  auto& sws = dynamics::workspaceOf<dynamics::SkinWorkspace>(ctx);
  std::printf("one RHS evaluation: %.2f us; skin sense (field + self-contact + sampling): %.2f us\n", rhs_us, sense_us);
  std::printf("  wall force %.4g N, self-contact force %.4g N, self-contact energy %.4g J\n", sws.wall_force, sws.self_force,
              sws.self_energy);
  if (!self) return 0;

  std::size_t nodes = 0;
  for (std::size_t pi = 0; pi < self->parts(); ++pi)
    nodes += static_cast<std::size_t>(self->grid(pi).ni()) * self->grid(pi).nj() * self->grid(pi).nk();
  std::printf("  SDF grids: %zu nodes in all (%.1f MB: a float and a triangle index each), spacing %g m\n", nodes,
              8e-6 * static_cast<double>(nodes), self->grid(0).spacing());
  // The self-contact stages alone, on the kinematics of the last evaluation.
  contact::SelfContactScratch s = self->makeScratch();
  std::vector<double> p_self(self->faces()), force(6 * self->parts());
  std::vector<int> other(self->faces()), region(self->faces());
  const contact::SelfContactOutput out{p_self.data(), other.data(), region.data(), force.data()};
  const contact::PartMotion* mo = sws.motion.data();
  t0 = Clock::now();
  for (int i = 0; i < reps * 10; ++i) self->findCandidates(mo, s);
  const double broad_us = 1e6 * seconds(t0, Clock::now()) / (reps * 10);
  contact::SelfContactTotals tot;
  t0 = Clock::now();
  for (int i = 0; i < reps; ++i) tot = self->calcDepths(mo, skin.params().self_contact_params, s, out);
  const double depth_us = 1e6 * seconds(t0, Clock::now()) / reps;
  {  // the per-face outputs' zeroing alone (no candidate pairs)
    contact::SelfContactScratch none = self->makeScratch();
    t0 = Clock::now();
    for (int i = 0; i < reps; ++i) {
      none.last_p_self = nullptr;  // outputs new to the scratch: reset whole (an evaluation resets the touched faces)
      self->calcDepths(mo, skin.params().self_contact_params, none, out);
    }
    std::printf("  self-contact per-face output reset alone (all faces): %.2f us\n", 1e6 * seconds(t0, Clock::now()) / reps);
  }
  std::printf("  self-contact broad phase: %.3f us (%zu allowed pairs, %zu candidates)\n", broad_us,
              self->allowedPairs().size(), s.candidates);
  std::printf("  self-contact depths:      %.2f us (%zu faces in contact, %.4g N; %zu face lookups, %zu in the other's box)\n",
              depth_us, tot.faces, tot.force, tot.tested, tot.in_box);
  std::printf("  pressure field (wall, fluid) and sampling: about %.2f us\n", sense_us - broad_us - depth_us);
  std::printf("  self-contact share of the RHS: %.1f %%\n", 100 * (broad_us + depth_us) / rhs_us);

  // FCL's dynamic AABB tree over the same boxes (each part's skin box as an fcl::Box at its
  // pose): update the poses, then collide() with the joined/excluded filter.
  {
    const auto& parts = skin.params().parts;
    std::vector<std::shared_ptr<fcl::CollisionGeometryd>> geoms;
    std::vector<std::unique_ptr<fcl::CollisionObjectd>> objs;
    fcl::DynamicAABBTreeCollisionManagerd manager;
    for (std::size_t pi = 0; pi < parts.size(); ++pi) {
      Eigen::Vector3d lo = parts[pi].mesh.vertices[0], hi = lo;
      for (const auto& v : parts[pi].mesh.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
      geoms.push_back(std::make_shared<fcl::Boxd>(hi - lo));
      objs.push_back(std::make_unique<fcl::CollisionObjectd>(geoms.back()));
      objs.back()->setUserData(reinterpret_cast<void*>(static_cast<std::intptr_t>(parts[pi].segment)));
      manager.registerObject(objs.back().get());
    }
    manager.setup();
    FclPairs data{&skin.params().self_contact_ignore, 0};
    auto pose = [&](std::size_t pi) {
      const auto& m = mo[pi];
      Eigen::Matrix3d R;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) R(r, c) = m.R_WB[3 * r + c];
      Eigen::Vector3d lo = parts[pi].mesh.vertices[0], hi = lo;
      for (const auto& v : parts[pi].mesh.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
      return std::make_pair(R, Eigen::Vector3d(Eigen::Vector3d(m.p_WB[0], m.p_WB[1], m.p_WB[2]) + R * (0.5 * (lo + hi))));
    };
    std::vector<std::pair<Eigen::Matrix3d, Eigen::Vector3d>> poses;
    for (std::size_t pi = 0; pi < parts.size(); ++pi) poses.push_back(pose(pi));
    t0 = Clock::now();
    for (int i = 0; i < reps; ++i) {
      for (std::size_t pi = 0; pi < parts.size(); ++pi) {
        objs[pi]->setTransform(poses[pi].first, poses[pi].second);
        objs[pi]->computeAABB();
      }
      manager.update();
      data.count = 0;
      manager.collide(&data, countPair);
    }
    std::printf("  for comparison, FCL DynamicAABBTreeCollisionManager (update + collide on boxes): %.2f us, %d pairs\n",
                1e6 * seconds(t0, Clock::now()) / reps, data.count);
  }

  // Per segment pair in this posture: faces in contact and deepest penetration (any pair,
  // joined or not, from an unfiltered bank).
  {
    const auto& parts = skin.params().parts;
    std::vector<const contact::SkinMesh*> meshes;
    std::vector<int> segs;
    for (const auto& p : parts) meshes.push_back(&p.mesh), segs.push_back(static_cast<int>(p.segment));
    const contact::SelfContact all(meshes, segs, {}, self->grid(0).spacing(), self->grid(0).spacing() * 2);
    contact::SelfContactScratch sa = all.makeScratch();
    all.findCandidates(mo, sa);
    const scenarios::ModelDescription md = scenarios::readModelFile(sc.text("model.file"));
    auto name = [&](int seg) { return md.body.segments[static_cast<std::size_t>(seg)].name.c_str(); };
    std::printf("initial posture, overlapping skins per segment pair (j: joined, x: excluded, *: colliding):\n");
    const std::size_t n = sa.candidates;
    for (std::size_t c = 0; c < n; ++c) {
      contact::SelfContactScratch one = all.makeScratch();
      one.pairs[0] = sa.pairs[2 * c];
      one.pairs[1] = sa.pairs[2 * c + 1];
      one.candidates = 1;
      contact::SelfContactParams stiff;
      stiff.damping = 0;
      std::fill(force.begin(), force.end(), 0.0);
      const contact::SelfContactTotals t = all.calcDepths(mo, stiff, one, out);
      if (t.faces == 0) continue;
      double deepest = 0;
      for (double p : p_self) deepest = std::max(deepest, p / stiff.stiffness);
      const int a = segs[static_cast<std::size_t>(one.pairs[0])], b = segs[static_cast<std::size_t>(one.pairs[1])];
      bool ignored = false, allowed = false;
      for (const auto& [x, yy] : skin.params().self_contact_ignore) ignored = ignored || (x == a && yy == b) || (x == b && yy == a);
      for (const auto& [x, yy] : self->allowedPairs())
        allowed = allowed || (segs[static_cast<std::size_t>(x)] == a && segs[static_cast<std::size_t>(yy)] == b);
      std::printf("  %-16s %-16s %s %5zu faces, deepest %.2f mm\n", name(a), name(b), allowed ? "*" : (ignored ? "j/x" : "?"), t.faces,
                  1e3 * deepest);
    }
  }
  return 0;
} catch (const std::exception& ex) {
  std::fprintf(stderr, "bench_self_contact: %s\n", ex.what());
  return 2;
}
