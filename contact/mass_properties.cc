#include "contact/mass_properties.h"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace fetalsim::contact {
namespace {

// Eberly (2002), "Subexpressions": for one coordinate w of a triangle's three vertices, the
// polynomials whose sums give the face integrals.
struct Sub {
  double f1, f2, f3, g0, g1, g2;
};

Sub subexpressions(double w0, double w1, double w2) {
  Sub s;
  const double t0 = w0 + w1, t1 = w0 * w0, t2 = t1 + w1 * t0;
  s.f1 = t0 + w2;
  s.f2 = t2 + w2 * s.f1;
  s.f3 = w0 * t1 + w1 * t2 + w2 * s.f2;
  s.g0 = s.f2 + w0 * (s.f1 + w0);
  s.g1 = s.f2 + w1 * (s.f1 + w1);
  s.g2 = s.f2 + w2 * (s.f1 + w2);
  return s;
}

// The ten volume integrals ∫1, ∫x, ∫y, ∫z, ∫x², ∫y², ∫z², ∫xy, ∫yz, ∫zx of the solid, with
// the vertices taken relative to `origin` (Eberly 2002, "Compute").
std::array<double, 10> volumeIntegrals(const SkinMesh& m, const Eigen::Vector3d& origin) {
  std::array<double, 10> in{};
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d p0 = m.vertices[t[0]] - origin, p1 = m.vertices[t[1]] - origin,
                          p2 = m.vertices[t[2]] - origin;
    const Eigen::Vector3d d = (p1 - p0).cross(p2 - p0);  // twice the area times the normal
    const Sub x = subexpressions(p0.x(), p1.x(), p2.x());
    const Sub y = subexpressions(p0.y(), p1.y(), p2.y());
    const Sub z = subexpressions(p0.z(), p1.z(), p2.z());
    in[0] += d.x() * x.f1;
    in[1] += d.x() * x.f2;
    in[2] += d.y() * y.f2;
    in[3] += d.z() * z.f2;
    in[4] += d.x() * x.f3;
    in[5] += d.y() * y.f3;
    in[6] += d.z() * z.f3;
    in[7] += d.x() * (p0.y() * x.g0 + p1.y() * x.g1 + p2.y() * x.g2);
    in[8] += d.y() * (p0.z() * y.g0 + p1.z() * y.g1 + p2.z() * y.g2);
    in[9] += d.z() * (p0.x() * z.g0 + p1.x() * z.g1 + p2.x() * z.g2);
  }
  const double mult[10] = {1 / 6.0,  1 / 24.0, 1 / 24.0,  1 / 24.0,  1 / 60.0,
                           1 / 60.0, 1 / 60.0, 1 / 120.0, 1 / 120.0, 1 / 120.0};
  for (int k = 0; k < 10; ++k) in[k] *= mult[k];
  return in;
}

}  // namespace

MassProperties meshMassProperties(const SkinMesh& m, double density) {
  if (!(density > 0) || !std::isfinite(density))
    throw std::invalid_argument("meshMassProperties: density must be positive and finite, got " +
                                std::to_string(density));
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const auto& v : m.vertices) origin += v;
  if (!m.vertices.empty()) origin /= static_cast<double>(m.vertices.size());
  const auto in = volumeIntegrals(m, origin);
  const double volume = in[0];
  if (!(volume > 0) || !std::isfinite(volume))
    throw std::invalid_argument("meshMassProperties: the mesh volume is " + std::to_string(volume) +
                                " (not positive: the mesh is inward-oriented, open or degenerate)");
  // Centre of mass and the inertia about it (parallel-axis shift from `origin`), unit density.
  const Eigen::Vector3d c(in[1] / volume, in[2] / volume, in[3] / volume);
  Eigen::Matrix3d I;
  I(0, 0) = in[5] + in[6] - volume * (c.y() * c.y() + c.z() * c.z());
  I(1, 1) = in[4] + in[6] - volume * (c.z() * c.z() + c.x() * c.x());
  I(2, 2) = in[4] + in[5] - volume * (c.x() * c.x() + c.y() * c.y());
  I(0, 1) = I(1, 0) = -(in[7] - volume * c.x() * c.y());
  I(1, 2) = I(2, 1) = -(in[8] - volume * c.y() * c.z());
  I(0, 2) = I(2, 0) = -(in[9] - volume * c.z() * c.x());
  MassProperties mp;
  mp.volume = volume;
  mp.mass = density * volume;
  mp.com = origin + c;
  mp.inertia = density * I;
  return mp;
}

MassProperties massFromVolume(const SkinMesh& m, double mass) {
  if (!(mass > 0) || !std::isfinite(mass))
    throw std::invalid_argument("massFromVolume: mass must be positive and finite, got " +
                                std::to_string(mass));
  const double volume = meshMassProperties(m, 1.0).volume;
  MassProperties mp = meshMassProperties(m, mass / volume);
  mp.mass = mass;  // exactly, not density·volume rounded
  return mp;
}

}  // namespace fetalsim::contact
