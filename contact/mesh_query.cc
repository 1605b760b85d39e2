#include "contact/mesh_query.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace fetalsim::contact {
namespace {

// Squared distance from p to the triangle (a, b, c): the closest point by the Voronoi regions
// of its vertices, edges and face (Ericson, Real-Time Collision Detection, 2005, §5.1.5).
double squaredDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                       const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).squaredNorm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).squaredNorm();
  const double denom = 1 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).squaredNorm();
}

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
    best = std::min(best, squaredDistance(p, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]));
  return std::sqrt(best);
}

}  // namespace fetalsim::contact
