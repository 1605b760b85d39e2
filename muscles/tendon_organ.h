#pragma once
// Golgi tendon organ, group Ib (He et al. 2001 via KS06; MODEL.md §4.4):
//   Ib(s)/F̄(s) = (1 + s/0.15)(1 + s/1.5)(1 + s/16) / ((1 + s/0.2)(1 + s/2)(1 + s/37)),  F̄ = F/Fmax
// three lead-lag sections, DC gain 1, biproper (high-frequency gain ≈ 4.11). The output's
// unit is ambiguous in KS06: read as nA (Ib_norm = Ib/100) or as already normalised.

#include "muscles/lead_lag.h"

namespace fetalsim::muscles {

enum class TendonOrganUnits { NanoAmpere, Normalised };

struct TendonOrganParams {
  LeadLag s1{0.15, 0.2};
  LeadLag s2{1.5, 2.0};
  LeadLag s3{16.0, 37.0};
  TendonOrganUnits units = TendonOrganUnits::NanoAmpere;
};

/// State derivatives for input F̄; returns Ib in the filter's own unit.
double tendonOrganDot(const TendonOrganParams& p, double f_norm, const double* x, double* x_dot);
/// Ib as a normalised rate (÷100 for the nA reading).
inline double tendonOrganNormalised(const TendonOrganParams& p, double ib) {
  return p.units == TendonOrganUnits::NanoAmpere ? ib / 100.0 : ib;
}

}  // namespace fetalsim::muscles
