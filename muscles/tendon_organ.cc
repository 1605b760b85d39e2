#include "muscles/tendon_organ.h"

namespace fetalsim::muscles {

double tendonOrganDot(const TendonOrganParams& p, double f, const double* x, double* x_dot) {
  const double y1 = leadLagOutput(p.s1, f, x[0]);
  const double y2 = leadLagOutput(p.s2, y1, x[1]);
  const double y3 = leadLagOutput(p.s3, y2, x[2]);
  x_dot[0] = leadLagStateDot(p.s1, f, x[0]);
  x_dot[1] = leadLagStateDot(p.s2, y1, x[1]);
  x_dot[2] = leadLagStateDot(p.s3, y2, x[2]);
  return y3;
}

}  // namespace fetalsim::muscles
