// Mass properties of closed meshes: exact for a box, converging to the analytic solids as the
// resolution rises, and transforming as a rigid body's must.

#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "contact/mass_properties.h"
#include "contact/shapes.h"

using namespace fetalsim::contact;

namespace {

double relativeError(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) { return (a - b).norm() / b.norm(); }

Eigen::Matrix3d diagonal(double xx, double yy, double zz) { return Eigen::Vector3d(xx, yy, zz).asDiagonal(); }

// Analytic solids at density ρ: volume and inertia about the centre.
struct Solid {
  double volume;
  Eigen::Matrix3d inertia;
};

Solid ellipsoid(double a, double b, double c, double rho) {
  const double V = 4.0 / 3.0 * M_PI * a * b * c, m = rho * V;
  return {V, diagonal(m * (b * b + c * c) / 5, m * (a * a + c * c) / 5, m * (a * a + b * b) / 5)};
}

// Cylinder of length L plus two hemispheres: each hemisphere has 2/5·m_h·r² about a diameter of
// its base, its com 3r/8 from the base, the base L/2 from the centre (parallel-axis theorem).
Solid capsule(double r, double L, double rho) {
  const double mc = rho * M_PI * r * r * L, mh = rho * 2.0 / 3.0 * M_PI * r * r * r;
  const double zz = mc * r * r / 2 + 2 * (2.0 / 5.0) * mh * r * r;
  const double xx = mc * (3 * r * r + L * L) / 12 + 2 * mh * (2.0 / 5.0 * r * r + L * L / 4 + 3 * L * r / 8);
  return {M_PI * r * r * L + 4.0 / 3.0 * M_PI * r * r * r, diagonal(xx, xx, zz)};
}

// Superellipsoid volume 2abc·e1·e2·B(e1/2 + 1, e1)·B(e2/2, e2/2) (A. Jaklič, A. Leonardis,
// F. Solina, "Segmentation and Recovery of Superquadrics", Springer 2000, §2.5).
double superellipsoidVolume(double a, double b, double c, double e1, double e2) {
  auto beta = [](double x, double y) {
    return std::exp(std::lgamma(x) + std::lgamma(y) - std::lgamma(x + y));
  };
  return 2 * a * b * c * e1 * e2 * beta(e1 / 2 + 1, e1) * beta(e2 / 2, e2 / 2);
}

struct Errors {
  double volume, inertia;
};

Errors errors(const SkinMesh& m, const Solid& s, double rho) {
  const MassProperties mp = meshMassProperties(m, rho);
  return {std::abs(mp.volume - s.volume) / s.volume, relativeError(mp.inertia, s.inertia)};
}

}  // namespace

TEST_CASE("mass properties: a box mesh is exact to rounding") {
  const double hx = 0.3, hy = 0.5, hz = 0.7, rho = 1000;
  const MassProperties mp = meshMassProperties(boxSkin(hx, hy, hz, 3, "a"), rho);
  const double V = 8 * hx * hy * hz, m = rho * V;
  CHECK(mp.volume == doctest::Approx(V).epsilon(1e-12));
  CHECK(mp.mass == doctest::Approx(m).epsilon(1e-12));
  CHECK(mp.com.norm() < 1e-12 * hz);
  // A box of full sides 2h: I_xx = m((2hy)² + (2hz)²)/12 = m(hy² + hz²)/3.
  const Eigen::Matrix3d I =
      diagonal(m * (hy * hy + hz * hz) / 3, m * (hx * hx + hz * hz) / 3, m * (hx * hx + hy * hy) / 3);
  CHECK(relativeError(mp.inertia, I) < 1e-12);
  CHECK((mp.inertia - mp.inertia.transpose()).norm() == 0.0);
}

// An inscribed mesh of a smooth surface has an O(h²) error (h the edge length): doubling both
// resolutions should divide the error by about 4. Measured ratios from (32, 16) to (64, 32):
// ellipsoid 3.98 (volume) and 3.97 (inertia), capsule 3.99 and 3.98, superellipsoid(1, 1) with
// other a, b, c 3.98 and 3.97. The window [3.6, 4.4] fails for first order (ratio 2) or a wrong
// analytic value (the error stalls: ratio → 1).
TEST_CASE("mass properties: ellipsoid mesh converges to the analytic ellipsoid at second order") {
  const double a = 0.05, b = 0.07, c = 0.09, rho = 1050;
  const Solid s = ellipsoid(a, b, c, rho);
  const Errors coarse = errors(ellipsoidSkin(a, b, c, 32, 16, "a"), s, rho);
  const Errors fine = errors(ellipsoidSkin(a, b, c, 64, 32, "a"), s, rho);
  MESSAGE("ellipsoid volume error ", coarse.volume, " -> ", fine.volume, " ratio ",
          coarse.volume / fine.volume, "; inertia ", coarse.inertia, " -> ", fine.inertia, " ratio ",
          coarse.inertia / fine.inertia);
  CHECK(fine.volume < 1e-2);
  CHECK(coarse.volume / fine.volume == doctest::Approx(4).epsilon(0.1));
  CHECK(coarse.inertia / fine.inertia == doctest::Approx(4).epsilon(0.1));
}

TEST_CASE("mass properties: capsule mesh converges to the analytic capsule at second order") {
  const double r = 0.03, L = 0.1, rho = 1000;
  const Solid s = capsule(r, L, rho);
  const Errors coarse = errors(capsuleSkin(r, L, 32, 2, 8, "a"), s, rho);
  const Errors fine = errors(capsuleSkin(r, L, 64, 2, 16, "a"), s, rho);
  MESSAGE("capsule volume error ", coarse.volume, " -> ", fine.volume, " ratio ", coarse.volume / fine.volume,
          "; inertia ", coarse.inertia, " -> ", fine.inertia, " ratio ", coarse.inertia / fine.inertia);
  CHECK(fine.volume < 1e-2);
  CHECK(coarse.volume / fine.volume == doctest::Approx(4).epsilon(0.1));
  CHECK(coarse.inertia / fine.inertia == doctest::Approx(4).epsilon(0.1));
}

TEST_CASE(
    "mass properties: superellipsoid(1, 1) converges to the ellipsoid, a boxy one to Barr's "
    "volume") {
  const double a = 0.04, b = 0.06, c = 0.1, rho = 1000;
  const Solid s = ellipsoid(a, b, c, rho);
  const Errors coarse = errors(superellipsoidSkin(a, b, c, 1, 1, 32, 16, "a"), s, rho);
  const Errors fine = errors(superellipsoidSkin(a, b, c, 1, 1, 64, 32, "a"), s, rho);
  MESSAGE("superellipsoid(1, 1) volume error ratio ", coarse.volume / fine.volume, "; inertia ratio ",
          coarse.inertia / fine.inertia);
  CHECK(coarse.volume / fine.volume == doctest::Approx(4).epsilon(0.1));
  CHECK(coarse.inertia / fine.inertia == doctest::Approx(4).epsilon(0.1));
  // The analytic volume formula itself at e = 1: 4/3·π·abc.
  CHECK(superellipsoidVolume(a, b, c, 1, 1) == doctest::Approx(4.0 / 3.0 * M_PI * a * b * c).epsilon(1e-12));
  // Boxy (e = 0.5), against Barr's volume: measured error 1.3e-2, 3.2e-3, 7.9e-4 at n = 16, 32,
  // 64 (ratios 4.1, 4.08): second order as well, from n = 16 on (ratio taken from 32 to 64).
  const double V = superellipsoidVolume(a, b, c, 0.5, 0.5);
  auto boxy = [&](int n) {
    return std::abs(meshMassProperties(superellipsoidSkin(a, b, c, 0.5, 0.5, 2 * n, n, "a"), 1).volume - V) /
           V;
  };
  const double e32 = boxy(32), e64 = boxy(64);
  MESSAGE("superellipsoid(0.5, 0.5) volume error ", e32, " -> ", e64, " ratio ", e32 / e64);
  CHECK(e64 < 1e-3);
  CHECK(e32 / e64 == doctest::Approx(4).epsilon(0.1));
}

// Tolerances: measured 4e-16 (volume), 2e-16 m (com) and 1e-15 (inertia) for the near move;
// the asserted 1e-13 leaves room for the ~600-triangle sums' rounding on another compiler.
// The far move (|p| = 5000 sizes) checks the integration about the vertex mean: measured 4e-14
// with it and 8e-5 without it (about the frame origin, (|p|/size)²·ε of cancellation); the
// vertex coordinates themselves round to ulp(500 m) ≈ 1e-13 m, 1e-12 of the size, hence 1e-11.
TEST_CASE("mass properties: a moved mesh has com R·s·c + p and inertia s⁵·R·I·Rᵀ") {
  SkinMesh m0 = superellipsoidSkin(0.04, 0.06, 0.1, 0.6, 0.8, 24, 12, "a");
  transformMesh(m0, Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.01, 0.02, -0.03));  // com off the origin
  const MassProperties before = meshMassProperties(m0, 1000);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(1.1, Eigen::Vector3d(-1, 2, 0.5).normalized()).toRotationMatrix();
  const double s = 1.5;
  struct Move {
    Eigen::Vector3d p;
    double tolerance;
  };
  for (const Move& move : {Move{{3, -2, 5}, 1e-13}, Move{{300, -200, 500}, 1e-11}}) {
    CAPTURE(move.p.transpose());
    SkinMesh m = m0;
    transformMesh(m, R, move.p, s);
    const MassProperties after = meshMassProperties(m, 1000);
    CHECK(after.volume == doctest::Approx(s * s * s * before.volume).epsilon(move.tolerance));
    CHECK((after.com - (R * (s * before.com) + move.p)).norm() < move.tolerance * 0.1);  // size ~0.1 m
    CHECK(relativeError(after.inertia, std::pow(s, 5) * R * before.inertia * R.transpose()) < move.tolerance);
    // Not diagonal any more, so the rotation was really tested.
    CHECK(std::abs(after.inertia(0, 1)) > 1e-3 * after.inertia.norm());
  }
}

TEST_CASE("mass properties: massFromVolume uses density = mass / volume") {
  const SkinMesh m = ellipsoidSkin(0.05, 0.07, 0.09, 16, 8, "a");
  const MassProperties unit = meshMassProperties(m, 1.0);
  const MassProperties mp = massFromVolume(m, 2.5);
  CHECK(mp.mass == 2.5);
  CHECK(mp.volume == unit.volume);
  CHECK(relativeError(mp.inertia, (2.5 / unit.volume) * unit.inertia) < 1e-14);
  CHECK_THROWS_AS(massFromVolume(m, 0.0), std::invalid_argument);
}

TEST_CASE("mass properties: an inward mesh and a bad density are rejected") {
  SkinMesh m = boxSkin(1, 1, 1, 2, "a");
  CHECK_THROWS_AS(meshMassProperties(m, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(meshMassProperties(m, -1.0), std::invalid_argument);
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  m.computeFaces();
  CHECK_THROWS_WITH_AS(meshMassProperties(m, 1.0), doctest::Contains("not positive"), std::invalid_argument);
}
