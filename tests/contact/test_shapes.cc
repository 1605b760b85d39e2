// Procedural skin shapes: closed, outward, one region; bad sizes and resolutions rejected.

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "contact/mass_properties.h"
#include "contact/mesh_io.h"
#include "contact/shapes.h"

using namespace fetalsim::contact;

namespace {

struct NamedShape {
  std::string name;
  SkinMesh mesh;
};

std::vector<NamedShape> allShapes() {
  return {{"capsule", capsuleSkin(0.03, 0.1, 12, 4, 3, "arm")},
          {"capsule minimal", capsuleSkin(1, 1, 3, 1, 1, "arm")},
          {"ellipsoid", ellipsoidSkin(0.05, 0.07, 0.09, 16, 8, "head")},
          {"ellipsoid minimal", ellipsoidSkin(1, 2, 3, 3, 2, "head")},
          {"superellipsoid boxy", superellipsoidSkin(0.04, 0.02, 0.08, 0.3, 0.4, 16, 10, "hand")},
          {"superellipsoid concave", superellipsoidSkin(1, 1, 1, 2.5, 3, 12, 8, "hand")},
          {"box", boxSkin(0.1, 0.2, 0.3, 3, "torso")},
          {"box n=1", boxSkin(1, 1, 1, 1, "torso")}};
}

}  // namespace

TEST_CASE("shapes: every generated shape is closed, outward and has one region") {
  for (const auto& s : allShapes()) {
    CAPTURE(s.name);
    CHECK(closedMeshProblem(s.mesh) == "");
    CHECK(meshMassProperties(s.mesh, 1.0).volume > 0);
    REQUIRE(s.mesh.regions.size() == 1);
    CHECK(s.mesh.face_region == std::vector<int>(s.mesh.triangles.size(), 0));
    CHECK(s.mesh.faces.size() == s.mesh.triangles.size());
    // Outward at every face: the normal points away from the centre (all these shapes are
    // star-shaped about the origin).
    int inward = 0;
    for (const auto& f : s.mesh.faces) inward += f.normal.dot(f.centroid) <= 0;
    CHECK(inward == 0);
    // No sliver that loadMesh() would call degenerate: the sine of a corner angle above 1e-6.
    double min_sine = 1;
    for (const auto& t : s.mesh.triangles) {
      const Eigen::Vector3d e1 = s.mesh.vertices[t[1]] - s.mesh.vertices[t[0]];
      const Eigen::Vector3d e2 = s.mesh.vertices[t[2]] - s.mesh.vertices[t[0]];
      min_sine = std::min(min_sine, e1.cross(e2).norm() / (e1.norm() * e2.norm()));
    }
    CHECK(min_sine > 1e-6);
  }
}

TEST_CASE("shapes: triangle and vertex counts follow the resolutions") {
  const SkinMesh c = capsuleSkin(1, 2, 10, 3, 4, "a");  // rings: 2·4 + 3 − 1 = 10, plus 2 poles
  CHECK(c.vertices.size() == 10 * 10 + 2);
  CHECK(c.triangles.size() == 2 * 10 * 10);  // 2 fans of 10 and 9 bands of 2·10
  const SkinMesh e = ellipsoidSkin(1, 1, 1, 8, 6, "a");
  CHECK(e.vertices.size() == 5 * 8 + 2);
  CHECK(e.triangles.size() == 2 * 8 * 5);
  const SkinMesh b = boxSkin(1, 1, 1, 4, "a");
  CHECK(b.vertices.size() == 5 * 5 * 5 - 3 * 3 * 3);
  CHECK(b.triangles.size() == 6 * 4 * 4 * 2);
}

// Tolerances: the vertices come from one sin/cos (or pow) each, a few ulps; 1e-14 relative is
// ~50 ulps. Barr's implicit form raises coordinates to powers up to 2/e = 4, which multiplies
// their relative rounding by up to 4 and adds pow's own: 1e-12. Box vertices are exact at ±h.
TEST_CASE("shapes: the vertices lie on the analytic surfaces") {
  const double r = 0.03, L = 0.1;
  for (const auto& v : capsuleSkin(r, L, 12, 4, 3, "a").vertices) {
    const double z_axis = std::clamp(v.z(), -L / 2, L / 2);  // nearest point on the axis segment
    CHECK((v - Eigen::Vector3d(0, 0, z_axis)).norm() == doctest::Approx(r).epsilon(1e-14));
  }
  for (const auto& v : ellipsoidSkin(2, 3, 5, 12, 7, "a").vertices)
    CHECK(std::pow(v.x() / 2, 2) + std::pow(v.y() / 3, 2) + std::pow(v.z() / 5, 2) ==
          doctest::Approx(1).epsilon(1e-14));
  const double e1 = 0.5, e2 = 0.7;
  for (const auto& v : superellipsoidSkin(2, 3, 5, e1, e2, 12, 7, "a").vertices) {
    // Barr's implicit form: ((x/a)^(2/e2) + (y/b)^(2/e2))^(e2/e1) + (z/c)^(2/e1) = 1.
    const double xy = std::pow(std::abs(v.x() / 2), 2 / e2) + std::pow(std::abs(v.y() / 3), 2 / e2);
    CHECK(std::pow(xy, e2 / e1) + std::pow(std::abs(v.z() / 5), 2 / e1) == doctest::Approx(1).epsilon(1e-12));
  }
  for (const auto& v : boxSkin(1, 2, 3, 3, "a").vertices)
    CHECK(std::max({std::abs(v.x()) / 1, std::abs(v.y()) / 2, std::abs(v.z()) / 3}) == 1.0);
}

TEST_CASE("shapes: superellipsoid with e1 = e2 = 1 is the ellipsoid, bit for bit") {
  const SkinMesh s = superellipsoidSkin(1, 2, 3, 1, 1, 10, 6, "a");
  const SkinMesh e = ellipsoidSkin(1, 2, 3, 10, 6, "a");
  CHECK(s.vertices == e.vertices);
  CHECK(s.triangles == e.triangles);
}

// Tolerances: coordinates of size ~7 after the move, ulp ~1e-15; 1e-14 is a few roundings of
// the 3×3 product. Normals and areas are recomputed from the moved vertices: same order.
TEST_CASE("shapes: transformMesh moves vertices and faces") {
  SkinMesh m = boxSkin(1, 2, 3, 2, "a");
  const SkinMesh before = m;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d p(0.5, -1, 2);
  transformMesh(m, R, p, 2.0);
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    CHECK((m.vertices[i] - (R * (2.0 * before.vertices[i]) + p)).norm() < 1e-14);
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    CHECK((m.faces[f].normal - R * before.faces[f].normal).norm() < 1e-14);
    CHECK(m.faces[f].area == doctest::Approx(4 * before.faces[f].area).epsilon(1e-14));
  }
  CHECK_THROWS_AS(transformMesh(m, -R, p), std::invalid_argument);  // det −1: a mirror
  CHECK_THROWS_AS(transformMesh(m, 2 * R, p), std::invalid_argument);
  CHECK_THROWS_AS(transformMesh(m, R, p, 0.0), std::invalid_argument);
}

TEST_CASE("shapes: non-positive sizes and too-low resolutions are rejected, naming the argument") {
  auto message = [](auto&& make) {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  CHECK(message([] { capsuleSkin(0, 1, 8, 2, 2, "a"); }).find("radius") != std::string::npos);
  CHECK(message([] { capsuleSkin(1, -1, 8, 2, 2, "a"); }).find("length") != std::string::npos);
  CHECK(message([] { capsuleSkin(1, 1, 2, 2, 2, "a"); }).find("around must be at least 3") !=
        std::string::npos);
  CHECK(message([] { capsuleSkin(1, 1, 8, 0, 2, "a"); }).find("along") != std::string::npos);
  CHECK(message([] { capsuleSkin(1, 1, 8, 2, 0, "a"); }).find("cap_rings") != std::string::npos);
  CHECK(message([] { ellipsoidSkin(1, 0, 1, 8, 4, "a"); }).find("ellipsoidSkin: b") != std::string::npos);
  CHECK(message([] { ellipsoidSkin(1, 1, 1, 8, 1, "a"); }).find("along must be at least 2") !=
        std::string::npos);
  CHECK(message([] { superellipsoidSkin(1, 1, 1, 0, 1, 8, 4, "a"); }).find("e1") != std::string::npos);
  CHECK(message([] { superellipsoidSkin(1, 1, 1, 1, NAN, 8, 4, "a"); }).find("e2") != std::string::npos);
  CHECK(message([] { boxSkin(1, 1, -2, 1, "a"); }).find("hz") != std::string::npos);
  CHECK(message([] { boxSkin(1, 1, 1, 0, "a"); }).find("n must be at least 1") != std::string::npos);
}

TEST_CASE("shapes: the closed cylinder is closed, outward, and its volume and inertia are the prism's") {
  using namespace fetalsim::contact;
  const double r = 0.02, l = 0.1;
  const int n = 36;
  const SkinMesh m = closedCylinderSkin(r, l, n, 5, 3, "arm");
  CHECK(closedMeshProblem(m).empty());
  CHECK(m.regions == std::vector<std::string>{"arm"});
  // A regular n-gon prism: area (n/2)·sin(2π/n)·r², Izz = ρ·l·(n·r⁴/12)·sin(2π/n)·(2 + cos(2π/n)).
  const double area = 0.5 * n * std::sin(2 * M_PI / n) * r * r;
  const MassProperties mp = meshMassProperties(m, 1000.0);
  CHECK(mp.volume == doctest::Approx(area * l).epsilon(1e-12));
  const double Izz = 1000.0 * l * n * std::pow(r, 4) / 12.0 * std::sin(2 * M_PI / n) * (2 + std::cos(2 * M_PI / n));
  CHECK(mp.inertia(2, 2) == doctest::Approx(Izz).epsilon(1e-10));
  CHECK(mp.com.norm() < 1e-15);
  CHECK_THROWS_AS(closedCylinderSkin(r, l, 2, 5, 3, "arm"), std::invalid_argument);
}

TEST_CASE("shapes: the faces' quadrature points lie on the smooth surface, with its normal, also after a move") {
  // Each face's centroid is moved onto the shape the mesh discretises (the flat centroid lies
  // inside it by up to the sagitta), and its normal is the shape's there; moved with the mesh.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d p(0.01, -0.02, 0.03);
  const double s = 1.5;
  auto back = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return R.transpose() * (x - p) / s; };
  const double e1 = 0.5, e2 = 0.7, a = 0.02, b = 0.03, c = 0.05;
  SkinMesh se = superellipsoidSkin(a, b, c, e1, e2, 24, 12, "a");
  SkinMesh cap = capsuleSkin(0.01, 0.04, 16, 4, 4, "a");
  SkinMesh cyl = cylinderSkin(0.01, 0.05, 16, 4, 3);
  const SkinMesh se_flat = [&] {
    SkinMesh m = se;
    m.surface = SmoothSurface{};
    m.computeFaces();
    return m;
  }();
  for (SkinMesh* m : {&se, &cap, &cyl}) transformMesh(*m, R, p, s);
  double moved = 0;
  for (std::size_t f = 0; f < se.faces.size(); ++f) {
    const Eigen::Vector3d x = back(se.faces[f].centroid);
    const double xy = std::pow(std::abs(x.x() / a), 2 / e2) + std::pow(std::abs(x.y() / b), 2 / e2);
    const double F = std::pow(xy, e2 / e1) + std::pow(std::abs(x.z() / c), 2 / e1);
    CHECK(F == doctest::Approx(1).epsilon(1e-12));
    // The normal is the gradient of F's direction (finite differences in the shape's frame).
    Eigen::Vector3d g;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[k] = 1e-7;
      auto Fof = [&](const Eigen::Vector3d& y) {
        const double q = std::pow(std::abs(y.x() / a), 2 / e2) + std::pow(std::abs(y.y() / b), 2 / e2);
        return std::pow(q, e2 / e1) + std::pow(std::abs(y.z() / c), 2 / e1);
      };
      g[k] = (Fof(x + d) - Fof(x - d)) / 2e-7;
    }
    if (std::abs(x.x()) > 1e-4 && std::abs(x.y()) > 1e-4 && std::abs(x.z()) > 1e-4)  // away from the exponents' kinks
      CHECK((R.transpose() * se.faces[f].normal - g.normalized()).norm() < 1e-6);
    CHECK(se.faces[f].area == doctest::Approx(s * s * se_flat.faces[f].area).epsilon(1e-12));  // the flat face's area
    moved = std::max(moved, (x - se_flat.faces[f].centroid).norm());
  }
  CHECK(moved > 1e-5);  // the flat centroids were inside by more than rounding
  for (const auto& f : cap.faces) {
    const Eigen::Vector3d x = back(f.centroid);
    const Eigen::Vector3d axis(0, 0, std::clamp(x.z(), -0.02, 0.02));
    CHECK((x - axis).norm() == doctest::Approx(0.01).epsilon(1e-12));
    CHECK((R.transpose() * f.normal - (x - axis).normalized()).norm() < 1e-12);
  }
  for (const auto& f : cyl.faces) {
    const Eigen::Vector3d x = back(f.centroid), n = R.transpose() * f.normal;
    if (std::abs(n.z()) > 0.5) {
      CHECK(x.z() == doctest::Approx(0.05).epsilon(1e-12));  // the top disc stays flat
      CHECK(std::hypot(x.x(), x.y()) < 0.01);
    } else {
      CHECK(std::hypot(x.x(), x.y()) == doctest::Approx(0.01).epsilon(1e-12));
      CHECK(std::abs(n.z()) < 1e-12);
    }
  }
}
