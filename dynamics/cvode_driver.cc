#include "dynamics/cvode_driver.h"

#include <cmath>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <vector>

#include <Eigen/Dense>

#include "dynamics/nvector_ops.h"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_spgmr.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>
#include <sunnonlinsol/sunnonlinsol_newton.h>

namespace fetalsim::dynamics {

namespace {
// Every counter of SolverStats, for the field-wise operations.
constexpr long SolverStats::*kStatsFields[] = {
    &SolverStats::steps,     &SolverStats::rhs_evals,      &SolverStats::error_test_fails,
    &SolverStats::nonlin_iters, &SolverStats::nonlin_conv_fails, &SolverStats::lin_iters,
    &SolverStats::lin_conv_fails, &SolverStats::jac_evals,   &SolverStats::reinits};
static_assert(sizeof(kStatsFields) / sizeof(kStatsFields[0]) * sizeof(long) == sizeof(SolverStats),
              "kStatsFields must name every counter of SolverStats");
}  // namespace

SolverStats& SolverStats::operator+=(const SolverStats& o) {
  for (long SolverStats::*f : kStatsFields) this->*f += o.*f;
  return *this;
}

SolverStats& SolverStats::operator-=(const SolverStats& o) {
  for (long SolverStats::*f : kStatsFields) this->*f -= o.*f;
  return *this;
}

namespace {
// CVodeGetReturnFlagName returns a string it allocates with malloc (24 bytes), which the caller
// must free: read without it, every solver failure leaked it (LeakSanitizer found it).
std::string flagName(int flag) {
  std::unique_ptr<char, void (*)(void*)> name(CVodeGetReturnFlagName(flag), std::free);
  return name ? std::string(name.get()) : std::string("an unknown flag");
}

std::string describe(const std::string& call, int flag, double t) {
  std::ostringstream os;
  os << call << " failed with " << flagName(flag) << " (" << flag << ") at t = " << t;
  return os.str();
}
}  // namespace

SolverError::SolverError(const std::string& message, int flag, double t)
    : std::runtime_error(message), flag_(flag), t_(t) {}

// RAII owner of every SUNDIALS object the driver creates, released in reverse order.
struct CvodeDriver::Handles {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  N_Vector dky = nullptr;  // wraps caller memory for CVodeGetDky (does not own its data)
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  SUNNonlinearSolver NLS = nullptr;
  void* mem = nullptr;
  std::string last_message;
  ~Handles() {
    if (mem) CVodeFree(&mem);
    if (NLS) SUNNonlinSolFree(NLS);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (dky) N_VDestroy(dky);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
};

namespace {
// CVODE's messages go into the driver's last_message instead of stderr; the SolverError
// that follows carries the flag, and the caller decides what to print.
void errorHandler(int, const char*, const char*, char* msg, void* data) {
  static_cast<std::string*>(data)->assign(msg ? msg : "");
}
}  // namespace

void CvodeDriver::check(int flag, const char* call) const {
  if (flag < 0) {
    std::string what = describe(call, flag, t_);
    if (!h_->last_message.empty()) what += ": " + h_->last_message;
    throw SolverError(what, flag, t_);
  }
}

CvodeDriver::CvodeDriver(std::size_t n, const SolverOptions& options, RhsFunction rhs, RhsFunction dq_rhs,
                         RhsFunction jacobian_rhs)
    : n_(n),
      options_(options),
      rhs_(std::move(rhs)),
      dq_rhs_(dq_rhs ? dq_rhs : rhs_),
      jacobian_rhs_(jacobian_rhs ? jacobian_rhs : dq_rhs_),
      separate_dq_(static_cast<bool>(dq_rhs)),
      h_(std::make_unique<Handles>()) {
  if (n == 0) throw std::invalid_argument("CvodeDriver: empty state vector");
  check(SUNContext_Create(nullptr, &h_->ctx), "SUNContext_Create");
  h_->y = N_VNew_Serial(static_cast<sunindextype>(n), h_->ctx);
  if (!h_->y) throw SolverError("N_VNew_Serial returned NULL", -1, 0.0);
  installOptimisedSerialOps(h_->y);  // before CVodeInit: every clone copies the ops table
  N_VConst(0.0, h_->y);
  h_->dky = N_VMake_Serial(static_cast<sunindextype>(n), N_VGetArrayPointer(h_->y), h_->ctx);
  if (!h_->dky) throw SolverError("N_VMake_Serial returned NULL", -1, 0.0);
  installOptimisedSerialOps(h_->dky);
  const int lmm = options.method == Method::Adams ? CV_ADAMS : CV_BDF;
  h_->mem = CVodeCreate(lmm, h_->ctx);
  if (!h_->mem) throw SolverError("CVodeCreate returned NULL", -1, 0.0);
}

namespace {
// In-place LU with partial pivoting of the row-major n × n matrix a (the small group blocks
// of the structured solve; no allocation). piv[i]: the row swapped with row i at step i.
void luFactor(double* a, int* piv, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) {
    std::size_t p = k;
    double best = std::abs(a[k * n + k]);
    for (std::size_t i = k + 1; i < n; ++i)
      if (std::abs(a[i * n + k]) > best) {
        best = std::abs(a[i * n + k]);
        p = i;
      }
    piv[k] = static_cast<int>(p);
    if (p != k)
      for (std::size_t j = 0; j < n; ++j) std::swap(a[k * n + j], a[p * n + j]);
    const double d = a[k * n + k];
    if (d == 0.0) continue;  // singular: the solve gives inf/NaN, which CVODE treats as a failure
    for (std::size_t i = k + 1; i < n; ++i) {
      const double l = a[i * n + k] / d;
      a[i * n + k] = l;
      for (std::size_t j = k + 1; j < n; ++j) a[i * n + j] -= l * a[k * n + j];
    }
  }
}

void luSolve(const double* a, const int* piv, std::size_t n, double* x) {
  for (std::size_t k = 0; k < n; ++k) {
    std::swap(x[k], x[piv[k]]);
    for (std::size_t i = k + 1; i < n; ++i) x[i] -= a[i * n + k] * x[k];
  }
  for (std::size_t k = n; k-- > 0;) {
    for (std::size_t j = k + 1; j < n; ++j) x[k] -= a[k * n + j] * x[j];
    x[k] /= a[k * n + k];
  }
}
}  // namespace

// Block preconditioner (see SolverOptions::precondition_block), and its structured form
// (SolverOptions::jacobian_groups).
struct CvodeDriver::Preconditioner {
  std::size_t m = 0;
  Eigen::MatrixXd J;  // m × m block of ∂f/∂y
  Eigen::MatrixXd M;  // I − γ·J, factorised in place
  Eigen::PartialPivLU<Eigen::Ref<Eigen::MatrixXd>> lu{M};
  double gamma = 0;   // the γ of the factorisation
  bool refactor_on_gamma = false;  // Block: refactorise when γ changes (an exact block solve)
  Eigen::VectorXd rhs;
  std::vector<double> y, f;
  long setups = 0, rhs_evals = 0, factorisations = 0, jac_evals = 0;

  // --- the structured form ---
  bool structured = false;
  struct Slab {  // one StateGroups entry
    std::size_t offset, size, group_size;
    std::size_t k_row;   // its first row in K
    std::size_t g_base;  // its first entry in Gj, G
  };
  std::vector<Slab> slabs;
  std::size_t max_group = 0;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> K;  // grouped rows × m
  std::vector<double> Gj;  // each group's block of ∂f/∂y, row-major, group after group
  std::vector<double> G;   // I − γ·Gj, LU-factorised
  std::vector<int> piv;    // one per grouped state
  std::vector<double> x;   // max_group: one group's solve
  // The Jacobian's age: its segment (reinit count) and CVODE's step count when evaluated.
  bool have_jacobian = false;
  long jac_segment = -1, jac_step = -1;

  explicit Preconditioner(std::size_t m_)
      : m(m_),
        J(Eigen::MatrixXd::Zero(static_cast<long>(m_), static_cast<long>(m_))),
        M(Eigen::MatrixXd::Identity(static_cast<long>(m_), static_cast<long>(m_))),
        lu(M),
        rhs(static_cast<long>(m_)) {}
  void setGroups(const std::vector<StateGroups>& groups, std::size_t n) {
    structured = true;
    std::size_t rows = 0, entries = 0;
    for (const StateGroups& g : groups) {
      if (g.group_size == 0 || g.size % g.group_size != 0 || g.offset < m || g.offset + g.size > n)
        throw std::invalid_argument("CvodeDriver: state groups at " + std::to_string(g.offset) + " (" +
                                    std::to_string(g.size) + " states in groups of " + std::to_string(g.group_size) +
                                    ") must split evenly and lie after the mechanics block, within the state");
      if (!slabs.empty() && g.offset < slabs.back().offset + slabs.back().size)
        throw std::invalid_argument("CvodeDriver: state groups must be in state order and not overlap");
      slabs.push_back({g.offset, g.size, g.group_size, rows, entries});
      rows += g.size;
      entries += g.size * g.group_size;
      max_group = std::max(max_group, g.group_size);
    }
    K = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>::Zero(static_cast<long>(rows),
                                                                                   static_cast<long>(m));
    Gj.assign(entries, 0.0);
    G.assign(entries, 0.0);
    piv.assign(rows, 0);
    x.assign(max_group, 0.0);
  }
  void factorise(double g) {
    M.setIdentity();
    M.noalias() -= g * J;
    lu.compute(M);  // in place: no allocation
    for (const Slab& s : slabs) {
      const std::size_t gs = s.group_size, ng = s.size / gs;
      for (std::size_t b = 0; b < ng; ++b) {
        const double* src = Gj.data() + s.g_base + b * gs * gs;
        double* dst = G.data() + s.g_base + b * gs * gs;
        for (std::size_t i = 0; i < gs; ++i)
          for (std::size_t j = 0; j < gs; ++j) dst[i * gs + j] = (i == j ? 1.0 : 0.0) - g * src[i * gs + j];
        luFactor(dst, piv.data() + s.k_row + b * gs, gs);
      }
    }
    gamma = g;
    ++factorisations;
  }
};

namespace {
// The Block linear solver (LinearSolver::Block) as a SUNDIALS linear solver of the iterative
// kind, so that CVODE's linear solver interface decides when to refresh the Jacobian (its
// preconditioner setup, with the jok logic of an iterative solver) and passes the current γ;
// its solve is one application of the preconditioner solve: the block's LU, identity elsewhere.
struct BlockSolverContent {
  void* p_data = nullptr;
  SUNPSetupFn psetup = nullptr;
  SUNPSolveFn psolve = nullptr;
  long last_flag = 0;
};
BlockSolverContent* blockContent(SUNLinearSolver S) { return static_cast<BlockSolverContent*>(S->content); }

SUNLinearSolver makeBlockSolver(SUNContext ctx) {
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (!S) return nullptr;
  S->content = new BlockSolverContent;
  S->ops->gettype = [](SUNLinearSolver) { return SUNLINEARSOLVER_ITERATIVE; };
  S->ops->getid = [](SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; };
  // CVODE requires an iterative solver to take J·v products; the block solve needs none.
  S->ops->setatimes = [](SUNLinearSolver, void*, SUNATimesFn) { return SUNLS_SUCCESS; };
  S->ops->setpreconditioner = [](SUNLinearSolver S, void* p, SUNPSetupFn setup, SUNPSolveFn solve) {
    BlockSolverContent* c = blockContent(S);
    c->p_data = p;
    c->psetup = setup;
    c->psolve = solve;
    return SUNLS_SUCCESS;
  };
  S->ops->initialize = [](SUNLinearSolver) { return SUNLS_SUCCESS; };
  S->ops->setup = [](SUNLinearSolver S, SUNMatrix) {
    BlockSolverContent* c = blockContent(S);
    const int rc = c->psetup ? c->psetup(c->p_data) : 0;
    c->last_flag = rc == 0 ? SUNLS_SUCCESS : rc > 0 ? SUNLS_PSET_FAIL_REC : SUNLS_PSET_FAIL_UNREC;
    return static_cast<int>(c->last_flag);
  };
  S->ops->solve = [](SUNLinearSolver S, SUNMatrix, N_Vector x, N_Vector b, sunrealtype tol) {
    BlockSolverContent* c = blockContent(S);
    const int rc = c->psolve(c->p_data, b, x, tol, SUN_PREC_LEFT);
    c->last_flag = rc == 0 ? SUNLS_SUCCESS : rc > 0 ? SUNLS_PSOLVE_FAIL_REC : SUNLS_PSOLVE_FAIL_UNREC;
    return static_cast<int>(c->last_flag);
  };
  S->ops->numiters = [](SUNLinearSolver) { return 1; };
  S->ops->resnorm = [](SUNLinearSolver) { return sunrealtype(0); };
  S->ops->lastflag = [](SUNLinearSolver S) { return static_cast<sunindextype>(blockContent(S)->last_flag); };
  S->ops->free = [](SUNLinearSolver S) {
    if (!S) return SUNLS_SUCCESS;
    delete blockContent(S);
    S->content = nullptr;
    SUNLinSolFreeEmpty(S);
    return SUNLS_SUCCESS;
  };
  return S;
}
}  // namespace

CvodeDriver::~CvodeDriver() = default;

int CvodeDriver::precSetup(double t, void* yv, void* fyv, int jok, int* jcur, double gamma, void* user) {
  auto* self = static_cast<CvodeDriver*>(user);
  Preconditioner& P = *self->prec_;
  const double* y = N_VGetArrayPointer(static_cast<N_Vector>(yv));
  const double* fy = N_VGetArrayPointer(static_cast<N_Vector>(fyv));
  long nst = 0;
  if (P.structured) {
    // CVODE asks for a fresh Jacobian after every convergence failure. Within one step (the
    // same step count, the same segment) the stored one was taken at a nearby state and step
    // size: refactorising with the new γ is all that changes. It is then reported current,
    // so that the Newton iteration does not ask again but lets CVODE shrink the step.
    if (CVodeGetNumSteps(self->h_->mem, &nst) != CV_SUCCESS) return -1;
    if (!jok && P.have_jacobian && P.jac_segment == self->previous_.reinits && P.jac_step == nst) {
      P.factorise(gamma);
      ++P.setups;
      *jcur = 1;
      return 0;
    }
  }
  if (!jok) {
    if (const int rc = formJacobian(P, self->jacobian_rhs_, self->n_, t, y, fy, &self->pending_)) return rc;
    ++P.jac_evals;
    P.have_jacobian = true;
    P.jac_segment = self->previous_.reinits;
    P.jac_step = nst;
    *jcur = 1;
  } else {
    *jcur = 0;
  }
  P.factorise(gamma);
  ++P.setups;
  return 0;
}

int CvodeDriver::formJacobian(Preconditioner& P, const RhsFunction& rhs, std::size_t n, double t, const double* y,
                              const double* fy, std::exception_ptr* pending) {
  auto eval = [&]() -> int {
    try {
      if (rhs(t, P.y.data(), P.f.data()) != 0) return 1;
    } catch (...) {
      *pending = std::current_exception();
      return -1;
    }
    ++P.rhs_evals;
    return 0;
  };
  auto increment = [&](std::size_t i) { return std::sqrt(2.2e-16) * std::max(std::abs(y[i]), 1e-3); };
  // Finite-difference columns of the leading block, with CVODE's increment rule; the
  // structured form keeps the grouped states' rows too (J_km).
  std::copy(y, y + n, P.y.begin());
  for (std::size_t c = 0; c < P.m; ++c) {
    const double inc = increment(c);
    P.y[c] = y[c] + inc;
    if (const int rc = eval()) return rc;
    for (std::size_t r = 0; r < P.m; ++r) P.J(static_cast<long>(r), static_cast<long>(c)) = (P.f[r] - fy[r]) / inc;
    for (const auto& s : P.slabs)
      for (std::size_t r = 0; r < s.size; ++r)
        P.K(static_cast<long>(s.k_row + r), static_cast<long>(c)) = (P.f[s.offset + r] - fy[s.offset + r]) / inc;
    P.y[c] = y[c];
  }
  // The groups' diagonal blocks by colouring (Curtis, Powell and Reid): colour c perturbs
  // state c of every group at once; group b's rows see only its own perturbed state.
  for (std::size_t c = 0; c < P.max_group; ++c) {
    for (const auto& s : P.slabs)
      if (c < s.group_size)
        for (std::size_t i = s.offset + c; i < s.offset + s.size; i += s.group_size) P.y[i] = y[i] + increment(i);
    if (const int rc = eval()) return rc;
    for (const auto& s : P.slabs) {
      if (c >= s.group_size) continue;
      const std::size_t gs = s.group_size;
      for (std::size_t b = 0; b < s.size / gs; ++b) {
        const std::size_t first = s.offset + b * gs, i = first + c;
        const double inc = P.y[i] - y[i];  // the increment as represented
        double* blk = P.Gj.data() + s.g_base + b * gs * gs;
        for (std::size_t r = 0; r < gs; ++r) blk[r * gs + c] = (P.f[first + r] - fy[first + r]) / inc;
        P.y[i] = y[i];
      }
    }
  }
  return 0;
}

CvodeDriver::StructuredJacobian CvodeDriver::structuredJacobian(double t, const double* y) const {
  if (!prec_ || !prec_->structured)
    throw std::logic_error("CvodeDriver::structuredJacobian: the driver has no structured solve or preconditioner");
  Preconditioner P(prec_->m);
  std::vector<StateGroups> groups;
  for (const auto& s : prec_->slabs) groups.push_back({s.offset, s.size, s.group_size});
  P.setGroups(groups, n_);
  P.y.assign(n_, 0.0);
  P.f.assign(n_, 0.0);
  std::vector<double> fy(n_);
  if (dq_rhs_(t, y, fy.data()) != 0) throw std::runtime_error("CvodeDriver::structuredJacobian: the RHS failed");
  std::exception_ptr pending;
  const int rc = formJacobian(P, jacobian_rhs_, n_, t, y, fy.data(), &pending);
  if (pending) std::rethrow_exception(pending);
  if (rc != 0) throw std::runtime_error("CvodeDriver::structuredJacobian: the RHS failed");
  StructuredJacobian out;
  for (std::size_t r = 0; r < P.m; ++r)
    for (std::size_t c = 0; c < P.m; ++c) out.mm.push_back(P.J(static_cast<long>(r), static_cast<long>(c)));
  for (long r = 0; r < P.K.rows(); ++r)
    for (long c = 0; c < P.K.cols(); ++c) out.km.push_back(P.K(r, c));
  out.groups = P.Gj;
  return out;
}

int CvodeDriver::precSolve(double, void*, void*, void* rv, void* zv, double gamma, double, int, void* user) {
  auto* self = static_cast<CvodeDriver*>(user);
  Preconditioner& P = *self->prec_;
  const double* r = N_VGetArrayPointer(static_cast<N_Vector>(rv));
  double* z = N_VGetArrayPointer(static_cast<N_Vector>(zv));
  // The block solve is Newton's whole linear solve: with the γ of this step, not that of the
  // last setup (the Jacobian J_B itself is reused as CVODE decides).
  if (P.refactor_on_gamma && gamma != P.gamma) P.factorise(gamma);
  const long m = static_cast<long>(P.m);
  P.rhs = Eigen::Map<const Eigen::VectorXd>(r, m);
  std::copy(r + P.m, r + self->n_, z + P.m);
  Eigen::Map<Eigen::VectorXd> zm(z, m);
  zm = P.lu.solve(P.rhs);
  // Structured: I − γJ is block lower-triangular, so each group follows from the mechanics:
  // (I − γ·J_gg) z_g = r_g + γ·J_gm z_m, with the γ of the factorisation.
  for (const auto& s : P.slabs) {
    const std::size_t gs = s.group_size;
    for (std::size_t b = 0; b < s.size / gs; ++b) {
      const std::size_t first = s.offset + b * gs, row = s.k_row + b * gs;
      for (std::size_t i = 0; i < gs; ++i) P.x[i] = r[first + i] + P.gamma * P.K.row(static_cast<long>(row + i)).dot(zm);
      luSolve(P.G.data() + s.g_base + b * gs * gs, P.piv.data() + row, gs, P.x.data());
      std::copy(P.x.begin(), P.x.begin() + static_cast<long>(gs), z + first);
    }
  }
  return 0;
}

int CvodeDriver::rhsCallback(double t, void* yv, void* ydotv, void* user) {
  auto* self = static_cast<CvodeDriver*>(user);
  return callRhs(self, self->rhs_, t, yv, ydotv);
}

int CvodeDriver::dqRhsCallback(double t, void* yv, void* ydotv, void* user) {
  auto* self = static_cast<CvodeDriver*>(user);
  return callRhs(self, self->dq_rhs_, t, yv, ydotv);
}

int CvodeDriver::callRhs(CvodeDriver* self, const RhsFunction& f, double t, void* yv, void* ydotv) {
  const double* y = N_VGetArrayPointer(static_cast<N_Vector>(yv));
  double* ydot = N_VGetArrayPointer(static_cast<N_Vector>(ydotv));
  try {
    const int rc = f(t, y, ydot);
    if (rc != 0) return rc;
    for (std::size_t i = 0; i < self->n_; ++i)
      if (!std::isfinite(ydot[i])) return 1;  // recoverable: CVODE retries with a smaller step
    return 0;
  } catch (...) {
    self->pending_ = std::current_exception();
    return -1;
  }
}

void CvodeDriver::reinit(double t0, const double* y0) {
  double* y = N_VGetArrayPointer(h_->y);
  for (std::size_t i = 0; i < n_; ++i) y[i] = y0[i];
  t_ = t0;
  t_start_ = t0;
  y_start_.assign(y0, y0 + n_);
  if (!initialised_) {
    // CVRhsFn's signature uses N_Vector; the adapter keeps the driver free of SUNDIALS types.
    auto f = [](sunrealtype t, N_Vector yy, N_Vector yd, void* u) -> int {
      return rhsCallback(t, yy, yd, u);
    };
    check(CVodeInit(h_->mem, f, t0, h_->y), "CVodeInit");
    check(CVodeSetUserData(h_->mem, this), "CVodeSetUserData");
    check(CVodeSetErrHandlerFn(h_->mem, errorHandler, &h_->last_message), "CVodeSetErrHandlerFn");
    if (options_.atol_per_state.empty()) {
      check(CVodeSStolerances(h_->mem, options_.rtol, options_.atol), "CVodeSStolerances");
    } else {
      if (options_.atol_per_state.size() != n_)
        throw std::invalid_argument("CvodeDriver: atol_per_state has " + std::to_string(options_.atol_per_state.size()) +
                                    " values for " + std::to_string(n_) + " states");
      // CVodeSVtolerances copies the vector: a temporary wrapper of the options' data suffices.
      N_Vector atol = N_VMake_Serial(static_cast<sunindextype>(n_), options_.atol_per_state.data(), h_->ctx);
      if (!atol) throw SolverError("N_VMake_Serial returned NULL", -1, t0);
      installOptimisedSerialOps(atol);
      const int flag = CVodeSVtolerances(h_->mem, options_.rtol, atol);
      N_VDestroy(atol);
      check(flag, "CVodeSVtolerances");
    }
    if (!options_.newton()) {
      h_->NLS = SUNNonlinSol_FixedPoint(h_->y, 0, h_->ctx);
      if (!h_->NLS) throw SolverError("SUNNonlinSol_FixedPoint returned NULL", -1, t0);
      check(CVodeSetNonlinearSolver(h_->mem, h_->NLS), "CVodeSetNonlinearSolver");
    } else {
      h_->NLS = SUNNonlinSol_Newton(h_->y, h_->ctx);
      if (!h_->NLS) throw SolverError("SUNNonlinSol_Newton returned NULL", -1, t0);
      check(CVodeSetNonlinearSolver(h_->mem, h_->NLS), "CVodeSetNonlinearSolver");
      if (options_.linear_solver == LinearSolver::Dense) {
        const auto nn = static_cast<sunindextype>(n_);
        h_->A = SUNDenseMatrix(nn, nn, h_->ctx);
        if (!h_->A) throw SolverError("SUNDenseMatrix returned NULL", -1, t0);
        h_->LS = SUNLinSol_Dense(h_->y, h_->A, h_->ctx);
        if (!h_->LS) throw SolverError("SUNLinSol_Dense returned NULL", -1, t0);
      } else {
        const bool precondition = options_.precondition_block > 0 && options_.precondition_block <= n_;
        const bool direct =
            options_.linear_solver == LinearSolver::Block || options_.linear_solver == LinearSolver::Structured;
        if (direct) {
          if (!precondition)
            throw std::invalid_argument(std::string("CvodeDriver: the ") +
                                        (options_.linear_solver == LinearSolver::Block ? "block" : "structured") +
                                        " linear solver needs a block (precondition_block) of 1.." +
                                        std::to_string(n_) + " states");
          h_->LS = makeBlockSolver(h_->ctx);
          if (!h_->LS) throw SolverError("SUNLinSolNewEmpty returned NULL", -1, t0);
        } else {
          h_->LS = SUNLinSol_SPGMR(h_->y, precondition ? SUN_PREC_LEFT : SUN_PREC_NONE, 0, h_->ctx);
          if (!h_->LS) throw SolverError("SUNLinSol_SPGMR returned NULL", -1, t0);
        }
        if (precondition) {
          prec_ = std::make_unique<Preconditioner>(options_.precondition_block);
          prec_->refactor_on_gamma = direct;
          if (options_.linear_solver == LinearSolver::Structured ||
              (options_.linear_solver == LinearSolver::Spgmr && options_.structured_preconditioner))
            prec_->setGroups(options_.jacobian_groups, n_);
          prec_->y.assign(n_, 0.0);
          prec_->f.assign(n_, 0.0);
        }
      }
      check(CVodeSetLinearSolver(h_->mem, h_->LS, h_->A), "CVodeSetLinearSolver");
      if (options_.linear_solver == LinearSolver::Spgmr) {
        // SPGMR's Jacobian-vector products by difference quotients: through dq_rhs_.
        auto fq = [](sunrealtype t, N_Vector yy, N_Vector yd, void* u) -> int { return dqRhsCallback(t, yy, yd, u); };
        check(CVodeSetJacTimesRhsFn(h_->mem, fq), "CVodeSetJacTimesRhsFn");
      }
      if (options_.jacobian_max_age > 0)
        check(CVodeSetJacEvalFrequency(h_->mem, options_.jacobian_max_age), "CVodeSetJacEvalFrequency");
      if (prec_) {
        auto setup = [](sunrealtype t, N_Vector y, N_Vector fy, sunbooleantype jok, sunbooleantype* jcur,
                        sunrealtype gamma, void* u) -> int {
          int jc = 0;
          const int rc = precSetup(t, y, fy, jok, &jc, gamma, u);
          *jcur = jc;
          return rc;
        };
        auto solve = [](sunrealtype t, N_Vector y, N_Vector fy, N_Vector r, N_Vector z, sunrealtype gamma,
                        sunrealtype delta, int lr, void* u) -> int {
          return precSolve(t, y, fy, r, z, gamma, delta, lr, u);
        };
        check(CVodeSetPreconditioner(h_->mem, setup, solve), "CVodeSetPreconditioner");
      }
    }
    if (options_.max_step > 0) check(CVodeSetMaxStep(h_->mem, options_.max_step), "CVodeSetMaxStep");
    if (options_.initial_step > 0)
      check(CVodeSetInitStep(h_->mem, options_.initial_step), "CVodeSetInitStep");
    check(CVodeSetMaxNumSteps(h_->mem, options_.max_num_steps), "CVodeSetMaxNumSteps");
    if (options_.max_order > 0) check(CVodeSetMaxOrd(h_->mem, options_.max_order), "CVodeSetMaxOrd");
    check(CVodeSetMaxHnilWarns(h_->mem, -1), "CVodeSetMaxHnilWarns");
    initialised_ = true;
  } else {
    previous_ += currentSegmentStats();
    previous_.reinits += 1;
    check(CVodeReInit(h_->mem, t0, h_->y), "CVodeReInit");
    if (options_.initial_step > 0)
      check(CVodeSetInitStep(h_->mem, options_.initial_step), "CVodeSetInitStep");
  }
}

double CvodeDriver::step(double tstop) {
  if (!initialised_) throw std::logic_error("CvodeDriver::step before reinit");
  // The first step after a (re)start is CVODE's estimate (cvHin), bounded by the distance to
  // the output time or, if that lies beyond, to tstop; later steps are shortened only to land
  // on tstop. With a horizon beyond tstop (setHorizon) the first step is estimated towards the
  // horizon, tstop set to it for that step alone, so that it does not depend on tstop (the
  // run's end); should it pass tstop (a stop within the first step), it is taken again from
  // the start, to tstop in one step (its evaluations then not in the counters).
  long nst = 0;
  check(CVodeGetNumSteps(h_->mem, &nst), "CVodeGetNumSteps");
  const bool towards_horizon = nst == 0 && horizon_ > tstop && options_.initial_step <= 0;
  const double tout = towards_horizon ? horizon_ : tstop;
  check(CVodeSetStopTime(h_->mem, tout), "CVodeSetStopTime");
  double tret = t_;
  h_->last_message.clear();
  int flag = CVode(h_->mem, tout, h_->y, &tret, CV_ONE_STEP);
  if (towards_horizon && flag >= 0 && tret > tstop) {
    double* y = N_VGetArrayPointer(h_->y);
    std::copy(y_start_.begin(), y_start_.end(), y);
    check(CVodeReInit(h_->mem, t_start_, h_->y), "CVodeReInit");
    check(CVodeSetInitStep(h_->mem, tstop - t_start_), "CVodeSetInitStep");
    check(CVodeSetStopTime(h_->mem, tstop), "CVodeSetStopTime");
    tret = t_start_;
    flag = CVode(h_->mem, tstop, h_->y, &tret, CV_ONE_STEP);
    check(CVodeSetInitStep(h_->mem, 0.0), "CVodeSetInitStep");  // the next restart estimates again
  }
  if (towards_horizon && flag >= 0) check(CVodeSetStopTime(h_->mem, tstop), "CVodeSetStopTime");
  if (pending_) {
    auto e = pending_;
    pending_ = nullptr;
    std::rethrow_exception(e);
  }
  if (flag < 0) {
    t_ = tret;
    std::string msg = describe("CVode", flag, tret);
    if (!h_->last_message.empty()) msg += ": " + h_->last_message;
    throw SolverError(msg, flag, tret);
  }
  t_ = tret;
  reached_stop_ = (flag == CV_TSTOP_RETURN);
  return tret;
}

void CvodeDriver::interpolate(double t, int k, double* out) const {
  N_VSetArrayPointer(out, h_->dky);  // a persistent wrapper: no allocation per call
  check(CVodeGetDky(h_->mem, t, k, h_->dky), "CVodeGetDky");
}

const double* CvodeDriver::y() const { return N_VGetArrayPointer(h_->y); }

bool CvodeDriver::evaluatesAtStepEnd() const {
  if (!options_.newton()) return true;
  // CVODE's own dense difference quotients call the RHS function itself.
  return separate_dq_ && options_.linear_solver != LinearSolver::Dense;
}

SolverStats CvodeDriver::currentSegmentStats() const {
  SolverStats s;
  if (!initialised_) return s;
  check(CVodeGetNumSteps(h_->mem, &s.steps), "CVodeGetNumSteps");
  check(CVodeGetNumRhsEvals(h_->mem, &s.rhs_evals), "CVodeGetNumRhsEvals");
  check(CVodeGetNumErrTestFails(h_->mem, &s.error_test_fails), "CVodeGetNumErrTestFails");
  check(CVodeGetNumNonlinSolvIters(h_->mem, &s.nonlin_iters), "CVodeGetNumNonlinSolvIters");
  check(CVodeGetNumNonlinSolvConvFails(h_->mem, &s.nonlin_conv_fails),
        "CVodeGetNumNonlinSolvConvFails");
  // CVodeReInit resets CVODE's counters at once, the linear solver's only when the next step
  // initialises it (DESIGN.md pitfall 11): until then they still hold the finished segment's
  // counts, which previous_ already has. A segment without a step has done no linear work.
  if (h_->LS && s.steps > 0) {
    long fe_ls = 0;
    check(CVodeGetNumLinIters(h_->mem, &s.lin_iters), "CVodeGetNumLinIters");
    check(CVodeGetNumLinConvFails(h_->mem, &s.lin_conv_fails), "CVodeGetNumLinConvFails");
    check(CVodeGetNumJacEvals(h_->mem, &s.jac_evals), "CVodeGetNumJacEvals");
    check(CVodeGetNumLinRhsEvals(h_->mem, &fe_ls), "CVodeGetNumLinRhsEvals");
    s.rhs_evals += fe_ls;
  }
  return s;
}

SolverStats CvodeDriver::stats() const {
  SolverStats s = previous_;
  s += currentSegmentStats();
  if (prec_) {
    s.rhs_evals += prec_->rhs_evals;
    s.jac_evals += prec_->jac_evals;
  }
  return s;
}

std::size_t CvodeDriver::largestErrorComponent() const {
  N_Vector ele = N_VClone(h_->y), ewt = N_VClone(h_->y);
  std::size_t best = n_;
  if (CVodeGetEstLocalErrors(h_->mem, ele) == CV_SUCCESS && CVodeGetErrWeights(h_->mem, ewt) == CV_SUCCESS) {
    const double* e = N_VGetArrayPointer(ele);
    const double* w = N_VGetArrayPointer(ewt);
    double m = -1;
    for (std::size_t i = 0; i < n_; ++i) {
      const double v = std::abs(e[i] * w[i]);
      if (v > m) {
        m = v;
        best = i;
      }
    }
  }
  N_VDestroy(ele);
  N_VDestroy(ewt);
  return best;
}

double CvodeDriver::lastStep() const {
  double h = 0;
  check(CVodeGetLastStep(h_->mem, &h), "CVodeGetLastStep");
  return h;
}

int CvodeDriver::lastOrder() const {
  int q = 0;
  check(CVodeGetCurrentOrder(h_->mem, &q), "CVodeGetCurrentOrder");
  return q;
}

}  // namespace fetalsim::dynamics
