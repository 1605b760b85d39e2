#include "dynamics/integrator.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "dynamics/cvode_driver.h"

namespace fetalsim::dynamics {

namespace {
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}
}  // namespace

std::unique_ptr<Integrator> makeIntegrator(const IntegratorModel& model, const SolverOptions& options,
                                           RhsFunction rhs, RhsFunction dq_rhs, RhsFunction jacobian_rhs) {
  switch (options.method) {
    case Method::Adams:
    case Method::Bdf:
      return std::make_unique<CvodeDriver>(model.n, options, std::move(rhs), std::move(dq_rhs), std::move(jacobian_rhs));
    case Method::RkMerson:
    case Method::CpodesBdf:
    case Method::CpodesAdams: return makeSimbodyIntegrator(model.n, options, std::move(rhs));
    case Method::SemiImplicitEuler:
      if (!(options.fixed_step > 0) || !std::isfinite(options.fixed_step))
        throw std::invalid_argument("solver.fixed_step = " + num(options.fixed_step) + " must be > 0");
      if (model.min_delay > 0 && options.fixed_step >= model.min_delay)
        throw std::invalid_argument("solver.fixed_step = " + num(options.fixed_step) +
                                    " s must be below the smallest delay of the model, " + num(model.min_delay) + " s");
      return makeSemiImplicitEuler(model, options, std::move(rhs));
  }
  throw std::invalid_argument("makeIntegrator: unknown solver method");
}

}  // namespace fetalsim::dynamics
