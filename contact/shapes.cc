#include "contact/shapes.h"

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

namespace fetalsim::contact {
namespace {

void requirePositive(double x, const char* what, const char* shape) {
  if (!(x > 0) || !std::isfinite(x))
    throw std::invalid_argument(std::string(shape) + ": " + what + " must be positive and finite, got " +
                                std::to_string(x));
}

void requireAtLeast(int n, int minimum, const char* what, const char* shape) {
  if (n < minimum)
    throw std::invalid_argument(std::string(shape) + ": " + what + " must be at least " +
                                std::to_string(minimum) + ", got " + std::to_string(n));
}

// A sphere-like grid: `rings` vertex rings from south to north, `around` vertices each
// (ring_vertex(j, k), longitude index k counter-clockwise seen from +z), and a single vertex at
// each pole. Quads (j, k) (j, k+1) (j+1, k+1) (j+1, k) run east, north, west: counter-clockwise
// seen from outside.
SkinMesh latLongSkin(int around, int rings, const std::function<Eigen::Vector3d(int, int)>& ring_vertex,
                     const Eigen::Vector3d& south, const Eigen::Vector3d& north, const std::string& region) {
  SkinMesh m;
  for (int j = 0; j < rings; ++j)
    for (int k = 0; k < around; ++k) m.vertices.push_back(ring_vertex(j, k));
  const int s = static_cast<int>(m.vertices.size()), n = s + 1;
  m.vertices.push_back(south);
  m.vertices.push_back(north);
  auto v = [&](int j, int k) { return j * around + k % around; };
  for (int k = 0; k < around; ++k) m.triangles.emplace_back(s, v(0, k + 1), v(0, k));
  for (int j = 0; j + 1 < rings; ++j)
    for (int k = 0; k < around; ++k) {
      m.triangles.emplace_back(v(j, k), v(j, k + 1), v(j + 1, k + 1));
      m.triangles.emplace_back(v(j, k), v(j + 1, k + 1), v(j + 1, k));
    }
  for (int k = 0; k < around; ++k) m.triangles.emplace_back(v(rings - 1, k), v(rings - 1, k + 1), n);
  m.regions = {region};
  m.face_region.assign(m.triangles.size(), 0);
  m.computeFaces();
  return m;
}

// sign(t)·|t|^e, Barr's signed power.
double signedPower(double t, double e) { return std::copysign(std::pow(std::abs(t), e), t); }

// Barr's superquadric on the latitude-longitude grid (superellipsoidSkin's doc); pow(t, 1) is
// exact, so e1 = e2 = 1 gives the ellipsoid's vertices bit for bit.
SkinMesh superquadric(const char* shape, double a, double b, double c, double e1, double e2, int around,
                      int along, const std::string& region) {
  requirePositive(a, "a", shape);
  requirePositive(b, "b", shape);
  requirePositive(c, "c", shape);
  requirePositive(e1, "e1", shape);
  requirePositive(e2, "e2", shape);
  requireAtLeast(around, 3, "around", shape);
  requireAtLeast(along, 2, "along", shape);
  auto ring_vertex = [&](int j, int k) {
    const double beta = -0.5 * M_PI + M_PI * (j + 1) / along, w = 2 * M_PI * k / around;
    const double cb = signedPower(std::cos(beta), e1);
    return Eigen::Vector3d(a * cb * signedPower(std::cos(w), e2), b * cb * signedPower(std::sin(w), e2),
                           c * signedPower(std::sin(beta), e1));
  };
  SkinMesh m = latLongSkin(around, along - 1, ring_vertex, {0, 0, -c}, {0, 0, c}, region);
  m.surface.kind = SmoothSurface::Kind::Superellipsoid;
  m.surface.a = a, m.surface.b = b, m.surface.c = c, m.surface.e1 = e1, m.surface.e2 = e2;
  m.computeFaces();
  return m;
}

}  // namespace

SkinMesh capsuleSkin(double radius, double length, int around, int along, int cap_rings,
                     const std::string& region) {
  requirePositive(radius, "radius", "capsuleSkin");
  requirePositive(length, "length", "capsuleSkin");
  requireAtLeast(around, 3, "around", "capsuleSkin");
  requireAtLeast(along, 1, "along", "capsuleSkin");
  requireAtLeast(cap_rings, 1, "cap_rings", "capsuleSkin");
  // Rings south to north: cap_rings on the south cap (the last one at z = −length/2), along on
  // the cylinder (the last at +length/2), cap_rings − 1 on the north cap.
  const int rings = 2 * cap_rings + along - 1;
  auto ring_radius_z = [=](int j) -> std::pair<double, double> {
    if (j >= cap_rings - 1 && j <= cap_rings - 1 + along)
      return {radius, -0.5 * length + length * (j - cap_rings + 1) / along};
    const bool south = j < cap_rings;
    const int from_pole = south ? j + 1 : rings - j;  // 1 .. cap_rings − 1 bands from the pole
    const double polar = 0.5 * M_PI * from_pole / cap_rings;
    const double z = 0.5 * length + radius * std::cos(polar);
    return {radius * std::sin(polar), south ? -z : z};
  };
  auto ring_vertex = [&](int j, int k) {
    const auto [rho, z] = ring_radius_z(j);
    const double w = 2 * M_PI * k / around;
    return Eigen::Vector3d(rho * std::cos(w), rho * std::sin(w), z);
  };
  const double zp = 0.5 * length + radius;
  SkinMesh m = latLongSkin(around, rings, ring_vertex, {0, 0, -zp}, {0, 0, zp}, region);
  m.surface.kind = SmoothSurface::Kind::Capsule;
  m.surface.radius = radius, m.surface.half_length = 0.5 * length;
  m.computeFaces();
  return m;
}

SkinMesh closedCylinderSkin(double radius, double length, int around, int along, int disc_rings,
                            const std::string& region) {
  requirePositive(radius, "radius", "closedCylinderSkin");
  requirePositive(length, "length", "closedCylinderSkin");
  requireAtLeast(around, 3, "around", "closedCylinderSkin");
  requireAtLeast(along, 1, "along", "closedCylinderSkin");
  requireAtLeast(disc_rings, 1, "disc_rings", "closedCylinderSkin");
  // Rings south to north: disc_rings on the south disc (the last one the rim at z = −length/2),
  // along on the side (the last the north rim), disc_rings − 1 on the north disc.
  const int rings = 2 * disc_rings + along - 1;
  const double h = 0.5 * length;
  auto ring_radius_z = [=](int j) -> std::pair<double, double> {
    if (j < disc_rings) return {radius * (j + 1) / disc_rings, -h};
    if (j < disc_rings + along) return {radius, -h + length * (j - disc_rings + 1) / along};
    return {radius * (rings - j) / disc_rings, h};
  };
  auto ring_vertex = [&](int j, int k) {
    const auto [rho, z] = ring_radius_z(j);
    const double w = 2 * M_PI * k / around;
    return Eigen::Vector3d(rho * std::cos(w), rho * std::sin(w), z);
  };
  SkinMesh m = latLongSkin(around, rings, ring_vertex, {0, 0, -h}, {0, 0, h}, region);
  m.surface.kind = SmoothSurface::Kind::CylinderSide;
  m.surface.radius = radius, m.surface.half_length = h;
  m.computeFaces();
  return m;
}

SkinMesh superellipsoidSkin(double a, double b, double c, double e1, double e2, int around, int along,
                            const std::string& region) {
  return superquadric("superellipsoidSkin", a, b, c, e1, e2, around, along, region);
}

SkinMesh ellipsoidSkin(double a, double b, double c, int around, int along, const std::string& region) {
  return superquadric("ellipsoidSkin", a, b, c, 1.0, 1.0, around, along, region);
}

SkinMesh boxSkin(double hx, double hy, double hz, int n, const std::string& region) {
  requirePositive(hx, "hx", "boxSkin");
  requirePositive(hy, "hy", "boxSkin");
  requirePositive(hz, "hz", "boxSkin");
  requireAtLeast(n, 1, "n", "boxSkin");
  // Vertices: the grid points (i, j, k) ∈ {0..n}³ on the boundary, at h·(2i − n)/n (exact at ±h).
  SkinMesh m;
  const Eigen::Vector3d h(hx, hy, hz);
  std::vector<int> index((n + 1) * (n + 1) * (n + 1), -1);
  auto vertex = [&](Eigen::Vector3i g) {
    int& id = index[(g[0] * (n + 1) + g[1]) * (n + 1) + g[2]];
    if (id < 0) {
      id = static_cast<int>(m.vertices.size());
      m.vertices.push_back(h.cwiseProduct((2 * g - Eigen::Vector3i::Constant(n)).cast<double>()) / n);
    }
    return id;
  };
  // Each face: axis a at ±h, grid over the other two axes (u, v) with e_u × e_v = e_a.
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          Eigen::Vector3i g0 = Eigen::Vector3i::Zero();
          g0[axis] = side * n;
          g0[u] = i;
          g0[v] = j;
          Eigen::Vector3i g1 = g0, g2 = g0, g3 = g0;
          g1[u] += 1;
          g2[u] += 1;
          g2[v] += 1;
          g3[v] += 1;
          int q[4] = {vertex(g0), vertex(g1), vertex(g2), vertex(g3)};
          if (side == 0) std::swap(q[1], q[3]);  // the −axis face looks the other way
          m.triangles.emplace_back(q[0], q[1], q[2]);
          m.triangles.emplace_back(q[0], q[2], q[3]);
        }
    }
  m.regions = {region};
  m.face_region.assign(m.triangles.size(), 0);
  m.computeFaces();
  return m;
}

void transformMesh(SkinMesh& m, const Eigen::Matrix3d& R, const Eigen::Vector3d& p, double scale) {
  requirePositive(scale, "scale", "transformMesh");
  if (!((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-9) || !(R.determinant() > 0))
    throw std::invalid_argument("transformMesh: R is not a rotation (orthonormal with determinant +1)");
  for (auto& v : m.vertices) v = R * (scale * v) + p;
  m.surface.R = R * m.surface.R;
  m.surface.p = R * (scale * m.surface.p) + p;
  m.surface.scale *= scale;
  m.computeFaces();
}

}  // namespace fetalsim::contact
