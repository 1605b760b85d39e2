// Newton's structured linear solve (LinearSolver::Structured, docs/integrators.md): the
// Jacobian structure the muscle bank and the spinal circuit declare holds on real models, the
// coloured finite differences give the dense Jacobian's diagonal groups, the solve is exact on
// a stiff problem of that structure, and a run with it resumes bit for bit.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "dynamics/cvode_driver.h"
#include "dynamics/memory_sink.h"
#include "dynamics/simulation.h"
#include "scenarios/models.h"
#include "resume_support.h"

using namespace fetalsim;
using namespace fetalsim::dynamics;

namespace {
scenarios::CompiledModel compileFile(const std::string& file, const std::vector<std::string>& sets) {
  auto sc = scenarios::Scenario::fromString("[model]\nfile = \"" + std::string(FETALSIM_MODEL_DIR) + "/" + file + "\"\n",
                                            "test");
  for (const auto& s : sets) sc.set(s);
  return scenarios::compile(sc);
}

// A model run for a while (so that its muscles are active and its neurons firing), with what
// it takes to evaluate its right-hand side at the state reached.
struct Snapshot {
  scenarios::CompiledModel cm;
  std::unique_ptr<Simulation> sim;
  Workspace ws;
  double t = 0;
  std::vector<double> y, d;
  std::size_t m = 0;  // q and u
  void f(const double* yy, double* out) { cm.engine->evaluate(t, yy, sim->history(), d.data(), ws, out); }
};

Snapshot snapshot(const std::string& file, double duration) {
  Snapshot s{compileFile(file, {"run.duration=" + std::to_string(duration)}), nullptr, {}, 0, {}, {}, 0};
  s.sim = std::make_unique<Simulation>(*s.cm.engine, s.cm.settings, s.cm.seed);
  MemorySink sink(s.cm.engine->outputGroups());
  s.sim->start();
  s.sim->run(sink, "");
  s.ws = s.cm.engine->makeWorkspace();
  s.t = s.sim->t();
  s.y = s.sim->y();
  s.d = s.sim->discrete();
  s.m = s.cm.engine->qSlice().size + s.cm.engine->uSlice().size;
  return s;
}

// The dense Jacobian by central differences (column-major: J[c * n + r]).
std::vector<double> denseJacobian(Snapshot& s) {
  const std::size_t n = s.y.size();
  const std::vector<double> scale = s.cm.engine->stateScales();
  std::vector<double> J(n * n), yp = s.y, fp(n), fm(n);
  for (std::size_t c = 0; c < n; ++c) {
    const double h = 1e-6 * std::max(std::abs(s.y[c]), scale[c]);
    yp[c] = s.y[c] + h;
    s.f(yp.data(), fp.data());
    yp[c] = s.y[c] - h;
    s.f(yp.data(), fm.data());
    yp[c] = s.y[c];
    for (std::size_t r = 0; r < n; ++r) J[c * n + r] = (fp[r] - fm[r]) / (2 * h);
  }
  return J;
}

// For each state: its group's first state and size (0: not grouped).
struct GroupOf {
  std::vector<std::size_t> first, size;
};
GroupOf groupsOf(const Engine& e) {
  GroupOf g{std::vector<std::size_t>(e.stateSize(), 0), std::vector<std::size_t>(e.stateSize(), 0)};
  for (const GroupedSlice& s : e.jacobianGroups())
    for (std::size_t i = s.slice.offset; i < s.slice.offset + s.slice.size; ++i) {
      g.first[i] = s.slice.offset + (i - s.slice.offset) / s.group_size * s.group_size;
      g.size[i] = s.group_size;
    }
  return g;
}

void checkDeclaredStructure(const std::string& file, std::size_t muscles, std::size_t units) {
  INFO(file);
  Snapshot s = snapshot(file, 0.3);
  const Engine& e = *s.cm.engine;
  // Both blocks declare groups, of 9 and 8 states.
  std::size_t grouped = 0;
  bool have9 = false, have8 = false;
  for (const GroupedSlice& g : e.jacobianGroups()) {
    grouped += g.slice.size;
    have9 = have9 || (g.group_size == 9 && g.slice.size == 9 * muscles);
    have8 = have8 || (g.group_size == 8 && g.slice.size == 8 * units);
  }
  CHECK(have9);
  CHECK(have8 == (units > 0));
  const std::size_t n = s.y.size();
  const std::vector<double> J = denseJacobian(s);
  const GroupOf go = groupsOf(e);
  // A grouped state's derivative depends only on q, u and its own group: every other entry
  // of its row is zero (the evaluation is deterministic, so an entry without a dependence is
  // exactly 0; the bound allows for rounding). The rows' own entries are not all zero.
  double worst = 0, inside = 0, mechanics = 0;
  std::size_t worst_r = 0, worst_c = 0;
  for (std::size_t r = s.m; r < n; ++r) {
    if (go.size[r] == 0) continue;
    double row_max = 0;
    for (std::size_t c = 0; c < n; ++c) row_max = std::max(row_max, std::abs(J[c * n + r]));
    for (std::size_t c = 0; c < n; ++c) {
      const double v = std::abs(J[c * n + r]) / (row_max + 1e-300);
      const bool own = c >= go.first[r] && c < go.first[r] + go.size[r];
      if (c < s.m) mechanics = std::max(mechanics, std::abs(J[c * n + r]));
      else if (own) inside = std::max(inside, std::abs(J[c * n + r]));
      else if (v > worst) {
        worst = v;
        worst_r = r;
        worst_c = c;
      }
    }
  }
  CAPTURE(worst_r);
  CAPTURE(worst_c);
  CHECK(worst < 1e-10);
  CHECK(inside > 0);
  CHECK(mechanics > 0);  // the muscles' rows see their paths
  CHECK(grouped > 0);
}
}  // namespace

TEST_CASE("structured solve: the declared Jacobian groups hold on the one-joint model and the arm") {
  checkDeclaredStructure("simple/uneven.toml", 12, 12);
  checkDeclaredStructure("examples/arm.toml", 2, 2);
}

TEST_CASE("structured solve: the coloured group blocks and the mechanics rows equal the dense Jacobian") {
  Snapshot s = snapshot("simple/uneven.toml", 0.3);
  const Engine& e = *s.cm.engine;
  const std::size_t n = s.y.size();
  SolverOptions o = s.cm.settings.solver;
  o.iteration = Iteration::Newton;
  o.linear_solver = LinearSolver::Structured;
  o.precondition_block = s.m;
  o.jacobian_groups.clear();
  for (const GroupedSlice& g : e.jacobianGroups()) o.jacobian_groups.push_back({g.slice.offset, g.slice.size, g.group_size});
  REQUIRE(o.jacobian_groups.size() == 2);
  CvodeDriver driver(n, o, [&](double, const double* yy, double* out) {
    s.f(yy, out);
    return 0;
  });
  driver.reinit(s.t, s.y.data());
  const CvodeDriver::StructuredJacobian sj = driver.structuredJacobian(s.t, s.y.data());
  const std::vector<double> J = denseJacobian(s);
  // Forward differences against central ones: agreement to about 1e-6 of each row's largest
  // entry (the increments' truncation and rounding), bounded here at 1e-4.
  std::vector<double> row_max(n, 0.0);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c) row_max[r] = std::max(row_max[r], std::abs(J[c * n + r]));
  double worst_mm = 0, worst_km = 0, worst_g = 0;
  for (std::size_t r = 0; r < s.m; ++r)
    for (std::size_t c = 0; c < s.m; ++c)
      worst_mm = std::max(worst_mm, std::abs(sj.mm[r * s.m + c] - J[c * n + r]) / (row_max[r] + 1e-12));
  std::size_t row = 0, base = 0;
  std::size_t compared = 0;
  for (const StateGroups& g : o.jacobian_groups) {
    for (std::size_t i = 0; i < g.size; ++i, ++row) {
      const std::size_t r = g.offset + i;
      for (std::size_t c = 0; c < s.m; ++c)
        worst_km = std::max(worst_km, std::abs(sj.km[row * s.m + c] - J[c * n + r]) / (row_max[r] + 1e-12));
    }
    const std::size_t gs = g.group_size;
    for (std::size_t b = 0; b < g.size / gs; ++b)
      for (std::size_t i = 0; i < gs; ++i)
        for (std::size_t j = 0; j < gs; ++j) {
          const std::size_t r = g.offset + b * gs + i, c = g.offset + b * gs + j;
          const double colour = sj.groups[base + b * gs * gs + i * gs + j];
          worst_g = std::max(worst_g, std::abs(colour - J[c * n + r]) / (row_max[r] + 1e-12));
          ++compared;
        }
    base += g.size * gs;
  }
  CHECK(compared == 12 * 81 + 12 * 64);
  CAPTURE(worst_mm);
  CAPTURE(worst_km);
  CAPTURE(worst_g);
  CHECK(worst_mm < 1e-4);
  CHECK(worst_km < 1e-4);
  CHECK(worst_g < 1e-4);
}

namespace {
// A stiff problem of the structured solve's exact shape: the mechanics, a stiff damped
// oscillator x'' = −k·x − c·x' (λ = −1, −1e4), drives three groups of two states each, each
// group a stiff linear filter z' = A_g z + b_g·x (eigenvalues −2e3·g and −1 − g); nothing
// feeds back (J_mk = 0), and one non-stiff state w' = −w is in no group.
struct Run {
  std::vector<double> y;
  SolverStats stats;
};
Run stiffStructured(const SolverOptions& base, LinearSolver ls, bool newton, bool structured_prec = false) {
  SolverOptions o = base;
  o.method = newton ? Method::Bdf : Method::Adams;
  o.iteration = newton ? Iteration::Newton : Iteration::FixedPoint;
  o.linear_solver = ls;
  o.precondition_block = 2;
  o.jacobian_groups = {{2, 6, 2}};
  o.structured_preconditioner = structured_prec;
  const double k = 1e4, c = 1e4 + 1.0;
  CvodeDriver d(9, o, [=](double, const double* y, double* f) {
    f[0] = y[1];
    f[1] = -k * y[0] - c * y[1];
    for (int g = 0; g < 3; ++g) {
      const double* z = y + 2 + 2 * g;
      double* dz = f + 2 + 2 * g;
      const double fast = 2e3 * (g + 1), slow = 1.0 + g;
      // A = [−fast, 0.5·fast; 0, −slow] (upper triangular: eigenvalues −fast, −slow).
      dz[0] = -fast * z[0] + 0.5 * fast * z[1] + 3.0 * y[0];
      dz[1] = -slow * z[1] + (1.0 + g) * y[0];
    }
    f[8] = -y[8];
    return 0;
  });
  std::vector<double> y0 = {1.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 1.0, 1.0};
  d.reinit(0.0, y0.data());
  while (d.t() < 2.0) d.step(2.0);
  return {std::vector<double>(d.y(), d.y() + 9), d.stats()};
}
}  // namespace

TEST_CASE("structured solve: exact on a stiff problem of its structure, with far fewer steps than fixed point") {
  SolverOptions o;
  o.rtol = 1e-8;
  o.atol = 1e-12;
  SolverOptions ref = o;
  ref.rtol = 1e-12;
  ref.atol = 1e-15;
  const Run reference = stiffStructured(ref, LinearSolver::Dense, true);
  const Run s = stiffStructured(o, LinearSolver::Structured, true);
  const Run fp = stiffStructured(o, LinearSolver::Dense, false);
  const Run blk = stiffStructured(o, LinearSolver::Block, true);
  const Run gm = stiffStructured(o, LinearSolver::Spgmr, true, true);
  for (std::size_t i = 0; i < 9; ++i) {
    CAPTURE(i);
    const double tol = 1e-6 * std::max(std::abs(reference.y[i]), 1e-3);
    CHECK(std::abs(s.y[i] - reference.y[i]) < tol);
    CHECK(std::abs(gm.y[i] - reference.y[i]) < tol);
  }
  CAPTURE(s.stats.steps);
  CAPTURE(fp.stats.steps);
  CAPTURE(blk.stats.steps);
  CAPTURE(s.stats.rhs_evals);
  CAPTURE(blk.stats.rhs_evals);
  // Fixed point's steps are bound by the stiff modes (λ down to −1e4; measured: 205,836 steps
  // over 2 s against the structured solve's 395).
  CHECK(s.stats.steps * 10 < fp.stats.steps);
  // The block solve leaves the groups' stiffness to fixed point: more steps or evaluations.
  CHECK(s.stats.rhs_evals < blk.stats.rhs_evals);
  // An exact Newton matrix: no Newton convergence failures; each Jacobian costs 2 columns and
  // 2 colours (RHS evaluations), and SPGMR with it as preconditioner needs about one
  // iteration per Newton iteration.
  CHECK(s.stats.nonlin_conv_fails == 0);
  CHECK(s.stats.jac_evals > 0);
  CHECK(gm.stats.lin_iters <= 2 * gm.stats.nonlin_iters);
  // The problem is linear, so an old Jacobian is as good as a new one: allowed to age over
  // 1,000 steps (solver.jacobian_max_age) it is evaluated less often, for the same answer.
  SolverOptions aged = o;
  aged.jacobian_max_age = 1000;
  const Run a = stiffStructured(aged, LinearSolver::Structured, true);
  CAPTURE(s.stats.jac_evals);
  CAPTURE(a.stats.jac_evals);
  CHECK(a.stats.jac_evals < s.stats.jac_evals);
  for (std::size_t i = 0; i < 9; ++i) CHECK(std::abs(a.y[i] - reference.y[i]) < 1e-6 * std::max(std::abs(reference.y[i]), 1e-3));
}

TEST_CASE("structured solve: a run resumes from a checkpoint bit for bit") {
  const std::vector<std::string> solver = {"solver.iteration=newton", "solver.linear_solver=structured"};
  auto with = [&](std::vector<std::string> v) {
    v.insert(v.end(), solver.begin(), solver.end());
    return compileFile("simple/uneven.toml", v);
  };
  auto cm = with({"run.duration=0.2", "output.checkpoint_interval=0.1"});
  REQUIRE(cm.settings.solver.linear_solver == LinearSolver::Structured);
  REQUIRE(cm.settings.solver.jacobian_groups.size() == 2);
  auto cm1 = with({"run.duration=0.1", "output.checkpoint_interval=0.1"});
  const auto r = fetalsim::testing::runAndResume(cm, cm1);
  const Simulation& full = *r.full;
  const Simulation& second = *r.resumed;
  CHECK(full.stats().jac_evals > 0);
  CHECK(r.t_restored == 0.1);
  const std::vector<double>& a = full.y();
  const std::vector<double>& b = second.y();
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
  CHECK(full.stats().steps == second.stats().steps);
  CHECK(full.stats().rhs_evals == second.stats().rhs_evals);
  CHECK(full.stats().jac_evals == second.stats().jac_evals);
}

namespace {
// A block of `n` states, x' = −x, declaring groups of `group` and exporting its first state;
// it reads `reads` (signal, delay) pairs.
class GroupedBlock : public OdeBlock {
 public:
  GroupedBlock(std::string name, std::size_t n, std::size_t group, std::vector<DelayedRead> reads)
      : name_(std::move(name)), n_(n), group_(group), reads_(std::move(reads)) {}
  std::string name() const override { return name_; }
  std::size_t stateSize() const override { return n_; }
  std::vector<std::string> stateNames() const override { return std::vector<std::string>(n_, "x"); }
  void initialState(std::mt19937_64&, double* y0) const override { std::fill(y0, y0 + n_, 1.0); }
  std::size_t jacobianGroupSize() const override { return group_; }
  std::vector<std::string> signalNames() const override { return {"x"}; }
  void signals(const EvalContext&, const double* y, const double*, double* values, double* slopes) const override {
    values[0] = y[0];
    if (slopes) slopes[0] = -y[0];
  }
  std::vector<DelayedRead> delayedReads() const override { return reads_; }
  void derivatives(const EvalContext& ctx, const double* y, double* ydot) const override {
    for (std::size_t i = 0; i < n_; ++i) ydot[i] = -y[i] + (reads_.empty() ? 0.0 : ctx.delayed[0]);
  }

 private:
  std::string name_;
  std::size_t n_, group_;
  std::vector<DelayedRead> reads_;
};
}  // namespace

TEST_CASE("structured solve: a block's declaration holds only if it divides its size and reads nothing without delay") {
  Engine e(nullptr);
  e.addBlock(std::make_unique<GroupedBlock>("a", 4, 2, std::vector<DelayedRead>{}));
  e.addBlock(std::make_unique<GroupedBlock>("b", 4, 2, std::vector<DelayedRead>{{"a.x", 0.0}}));   // immediate
  e.addBlock(std::make_unique<GroupedBlock>("c", 4, 2, std::vector<DelayedRead>{{"a.x", 0.01}}));  // delayed
  e.addBlock(std::make_unique<GroupedBlock>("d", 4, 3, std::vector<DelayedRead>{}));  // 3 does not divide 4
  e.addBlock(std::make_unique<GroupedBlock>("f", 4, 0, std::vector<DelayedRead>{}));  // nothing declared
  e.finalize();
  const std::vector<GroupedSlice> g = e.jacobianGroups();
  REQUIRE(g.size() == 2);
  CHECK(g[0].slice.offset == e.blockSlice(0).offset);
  CHECK(g[0].group_size == 2);
  CHECK(g[1].slice.offset == e.blockSlice(2).offset);
  CHECK(g[1].slice.size == 4);
}
