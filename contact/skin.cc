#include "contact/skin.h"

#include "contact/triangle_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace fetalsim::contact {

void SkinMesh::computeFaces() {
  faces.clear();
  for (const auto& t : triangles) {
    const Eigen::Vector3d &a = vertices[t[0]], &b = vertices[t[1]], &c = vertices[t[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    SkinFace f;
    f.centroid = (a + b + c) / 3.0;
    f.area = 0.5 * n.norm();
    f.normal = n.normalized();
    surface.project(f.centroid, f.normal);
    faces.push_back(f);
  }
}

bool SmoothSurface::project(Eigen::Vector3d& x_mesh, Eigen::Vector3d& n_mesh) const {
  if (kind == Kind::None) return false;
  const Eigen::Vector3d x = R.transpose() * (x_mesh - p) / scale, n_flat = R.transpose() * n_mesh;
  Eigen::Vector3d y, n;
  if (kind == Kind::Superellipsoid) {
    // Barr's inside-outside function F = (|x/a|^(2/e2) + |y/b|^(2/e2))^(e2/e1) + |z/c|^(2/e1)
    // is homogeneous of degree 2/e1, so x·F(x)^(−e1/2) lies on F = 1; n ∥ ∇F there.
    const double ax = std::abs(x.x() / a), ay = std::abs(x.y() / b), az = std::abs(x.z() / c);
    const double A = std::pow(ax, 2 / e2) + std::pow(ay, 2 / e2);
    const double F = std::pow(A, e2 / e1) + std::pow(az, 2 / e1);
    if (!(F > 0) || !std::isfinite(F)) return false;
    y = x * std::pow(F, -0.5 * e1);
    const double by = std::abs(y.x() / a), bY = std::abs(y.y() / b), bz = std::abs(y.z() / c);
    const double Ay = std::pow(by, 2 / e2) + std::pow(bY, 2 / e2);
    const double k = Ay > 0 ? std::pow(Ay, e2 / e1 - 1) : 0.0;
    n = Eigen::Vector3d(k * std::pow(by, 2 / e2 - 1) * std::copysign(1.0, y.x()) / a,
                        k * std::pow(bY, 2 / e2 - 1) * std::copysign(1.0, y.y()) / b,
                        std::pow(bz, 2 / e1 - 1) * std::copysign(1.0, y.z()) / c);
  } else {
    const bool side = kind == Kind::CylinderSide || std::abs(x.z()) <= half_length;
    if (kind == Kind::CylinderSide && std::abs(n_flat.z()) > 0.5) return false;  // an end disc: flat
    const Eigen::Vector3d centre = side ? Eigen::Vector3d(0, 0, x.z()) : Eigen::Vector3d(0, 0, std::copysign(half_length, x.z()));
    const Eigen::Vector3d d = x - centre;
    const double r = d.norm();
    if (!(r > 0)) return false;
    n = d / r;
    y = centre + radius * n;
  }
  const double nn = n.norm();
  if (!(nn > 0) || !std::isfinite(nn) || !y.allFinite()) return false;
  x_mesh = R * (scale * y) + p;
  n_mesh = R * (n / nn);
  return true;
}

double SkinMesh::area() const {
  double s = 0;
  for (const auto& f : faces) s += f.area;
  return s;
}

SkinMesh cylinderSkin(double radius, double length, int around, int along, int rings) {
  SkinMesh m;
  auto ring_vertex = [&](int k, double z, double r) {
    const double a = 2 * M_PI * k / around;
    return Eigen::Vector3d(r * std::cos(a), r * std::sin(a), z);
  };
  // Side: (along + 1) vertex rings.
  for (int j = 0; j <= along; ++j)
    for (int k = 0; k < around; ++k) m.vertices.push_back(ring_vertex(k, length * j / along, radius));
  auto side = [&](int j, int k) { return j * around + (k % around); };
  for (int j = 0; j < along; ++j)
    for (int k = 0; k < around; ++k) {
      m.triangles.emplace_back(side(j, k), side(j, k + 1), side(j + 1, k + 1));
      m.triangles.emplace_back(side(j, k), side(j + 1, k + 1), side(j + 1, k));
    }
  // Top disc: the side's last ring, inner rings, and the centre.
  const int top0 = along * around;  // index of the outer top ring
  std::vector<int> ring_start = {top0};
  for (int r = 1; r < rings; ++r) {
    ring_start.push_back(static_cast<int>(m.vertices.size()));
    const double rr = radius * (1.0 - static_cast<double>(r) / rings);
    for (int k = 0; k < around; ++k) m.vertices.push_back(ring_vertex(k, length, rr));
  }
  const int centre = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0, 0, length);
  for (int r = 0; r + 1 < rings; ++r)
    for (int k = 0; k < around; ++k) {
      const int o0 = ring_start[r] + k, o1 = ring_start[r] + (k + 1) % around;
      const int i0 = ring_start[r + 1] + k, i1 = ring_start[r + 1] + (k + 1) % around;
      m.triangles.emplace_back(o0, o1, i1);
      m.triangles.emplace_back(o0, i1, i0);
    }
  for (int k = 0; k < around; ++k)
    m.triangles.emplace_back(ring_start.back() + k, ring_start.back() + (k + 1) % around, centre);
  m.surface.kind = SmoothSurface::Kind::CylinderSide;  // the side; the top disc is flat
  m.surface.radius = radius;
  m.surface.half_length = 0.5 * length;
  m.surface.p = Eigen::Vector3d(0, 0, 0.5 * length);
  m.computeFaces();
  return m;
}

// The nearest triangle by exact point-triangle distance, pruned by each triangle's bounding
// sphere about its centroid (a triangle whose sphere lies farther than the best distance so far
// cannot be nearer), starting from the triangle whose centroid is nearest: the same triangle as
// a brute-force search (ties: the lowest index), at a fraction of its cost.
void attachToFaces(const SkinMesh& mesh, std::vector<TactilePoint>& points) {
  const std::size_t nt = mesh.triangles.size();
  std::vector<Eigen::Vector3d> centre(nt);
  std::vector<double> radius(nt);
  for (std::size_t f = 0; f < nt; ++f) {
    const Eigen::Vector3i& t = mesh.triangles[f];
    const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    centre[f] = (a + b + c) / 3.0;
    radius[f] = std::sqrt(std::max({(a - centre[f]).squaredNorm(), (b - centre[f]).squaredNorm(), (c - centre[f]).squaredNorm()}));
  }
  auto exact = [&](const Eigen::Vector3d& p, std::size_t f) {
    const Eigen::Vector3i& t = mesh.triangles[f];
    return squaredDistanceToTriangle(p, mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
  };
  for (auto& p : points) {
    if (nt == 0) continue;
    std::size_t start = 0;
    double near = std::numeric_limits<double>::infinity();
    for (std::size_t f = 0; f < nt; ++f) {
      const double d = (p.position - centre[f]).squaredNorm();
      if (d < near) near = d, start = f;
    }
    double best = exact(p.position, start);
    p.face = static_cast<int>(start);
    // A slack of 1e-9 relative on the bound keeps every triangle that could tie or win.
    for (std::size_t f = 0; f < nt; ++f) {
      const double lower = std::sqrt((p.position - centre[f]).squaredNorm()) - radius[f];
      if (lower > 0 && lower * lower > best * (1 + 1e-9)) continue;
      const double d = exact(p.position, f);
      if (d < best || (d == best && static_cast<int>(f) < p.face)) {
        best = d;
        p.face = static_cast<int>(f);
      }
    }
    if (p.face >= 0) {
      p.normal = mesh.faces[static_cast<std::size_t>(p.face)].normal;
      p.region = mesh.face_region.empty() ? 0 : mesh.face_region[static_cast<std::size_t>(p.face)];
    }
  }
}

std::vector<SkinFace> probeFaces(const std::vector<TactilePoint>& points) {
  std::vector<SkinFace> faces;
  faces.reserve(points.size());
  for (const TactilePoint& p : points) faces.push_back({p.position, p.normal, 0.0});
  return faces;
}

}  // namespace fetalsim::contact
