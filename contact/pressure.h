#pragma once
// Skin pressure from the uterine wall and the amniotic fluid (MODEL.md §2), per skin point.
// Pressures are never negative (nothing pulls the skin).

#include <algorithm>

namespace fetalsim::contact {

/// Uterine wall: a sphere of radius R. A skin point at distance r > R from the centre presses
/// the wall by δ = r − R: p = E·δ·(1 + d·δ̇)₊ (Hunt-Crossley; zero at first touch).
struct WallParams {
  double radius = 0.075;     ///< m
  double stiffness = 7e5;    ///< E, Pa/m
  double damping = 0.5;      ///< d, s/m
};

inline double wallPressure(const WallParams& w, double r, double r_dot) {
  const double delta = r - w.radius;
  if (delta <= 0) return 0.0;
  return std::max(0.0, w.stiffness * delta * (1.0 + w.damping * r_dot));
}

/// Amniotic fluid: quadratic drag on a face moving into the fluid with normal speed v_n > 0:
/// p = ½·ρ·C_d·v_n² (0 when the face moves away from the fluid).
struct FluidParams {
  double density = 1005.0;  ///< ρ, kg/m³
  double drag = 1.0;        ///< C_d
};

inline double fluidPressure(const FluidParams& f, double v_n) {
  return v_n > 0 ? 0.5 * f.density * f.drag * v_n * v_n : 0.0;
}

}  // namespace fetalsim::contact
