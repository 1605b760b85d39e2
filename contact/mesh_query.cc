#include "contact/mesh_query.h"

#include "contact/triangle_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace fetalsim::contact {
namespace {

// Does the ray p + t·d (t > 0) cross the triangle (a, b, c)? Möller & Trumbore 1997.
bool rayHits(const Eigen::Vector3d& p, const Eigen::Vector3d& d, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
             const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a, h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-300) return false;
  const double f = 1 / det;
  const Eigen::Vector3d s = p - a;
  const double u = f * s.dot(h);
  if (u < 0 || u > 1) return false;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = f * d.dot(q);
  if (v < 0 || u + v > 1) return false;
  return f * e2.dot(q) > 0;
}

}  // namespace

bool insideClosedMesh(const SkinMesh& m, const Eigen::Vector3d& p) {
  static const Eigen::Vector3d dirs[3] = {Eigen::Vector3d(0.5773, 0.6123, 0.5402).normalized(),
                                          Eigen::Vector3d(-0.3719, 0.8171, -0.4405).normalized(),
                                          Eigen::Vector3d(0.2287, -0.4519, -0.8624).normalized()};
  int votes = 0;
  for (const auto& d : dirs) {
    int crossings = 0;
    for (const auto& t : m.triangles)
      crossings += rayHits(p, d, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]) ? 1 : 0;
    votes += crossings % 2;
  }
  return votes >= 2;
}

double distanceToMesh(const SkinMesh& m, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : m.triangles)
    best = std::min(best, squaredDistanceToTriangle(p, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]));
  return std::sqrt(best);
}

}  // namespace fetalsim::contact
