#include "contact/skin.h"

#include "contact/triangle_distance.h"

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
    faces.push_back(f);
  }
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
  m.computeFaces();
  return m;
}

void attachToFaces(const SkinMesh& mesh, std::vector<TactilePoint>& points) {
  for (auto& p : points) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      const Eigen::Vector3i& t = mesh.triangles[f];
      const double d = squaredDistanceToTriangle(p.position, mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
      if (d < best) {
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
