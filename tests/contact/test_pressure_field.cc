// The pressure field bank against a face-by-face reference in ground, and tactile sampling.

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>

#include "contact/pressure_field.h"
#include "contact/shapes.h"
#include "contact/tactile_sampling.h"

using namespace fetalsim::contact;

TEST_CASE("pressure field: per-face pressure and the part's force equal a direct sum in ground") {
  // An ellipsoid skin, rotated, pushed partly through the wall and moving: every face's
  // pressure from its ground centroid and velocity, and the force and torque about the origin.
  const SkinMesh mesh = ellipsoidSkin(0.03, 0.02, 0.05, 16, 8, "limb");
  PressureField field({&mesh});
  REQUIRE(field.faces() == mesh.faces.size());
  PressureFieldParams p;
  p.wall.radius = 0.075;
  p.wall_centre = Eigen::Vector3d(0.01, -0.02, 0.0);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(3 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
                                  .toRotationMatrix();
    const Eigen::Vector3d o = p.wall_centre + Eigen::Vector3d(0.06, 0.02 * u(rng), 0.01 * u(rng));
    const Eigen::Vector3d w(2 * u(rng), 2 * u(rng), 2 * u(rng)), v(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Rr = R;
    const PartMotion m{Rr.data(), o.data(), w.data(), v.data()};
    std::vector<double> pf(field.faces()), pw(field.faces());
    double force[6];
    field.calcPart(0, m, p, pf.data(), pw.data(), force);
    Eigen::Vector3d F = Eigen::Vector3d::Zero(), T = Eigen::Vector3d::Zero();
    int touching = 0;
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      const SkinFace& face = mesh.faces[f];
      const Eigen::Vector3d c = R * face.centroid + o, n = R * face.normal;
      const Eigen::Vector3d vc = v + w.cross(c - o);
      const Eigen::Vector3d d = c - p.wall_centre;
      const double wall = wallPressure(p.wall, d.norm(), d.dot(vc) / d.norm());
      const double pe = fluidPressure(p.fluid, vc.dot(n)) + wall;
      touching += wall > 0;
      CHECK(pw[f] == doctest::Approx(wall).epsilon(1e-9));
      CHECK(pf[f] == doctest::Approx(pe).epsilon(1e-9));
      const Eigen::Vector3d ff = -pe * face.area * n;
      F += ff;
      T += (c - o).cross(ff);
    }
    CHECK(touching > 0);  // the wall takes part
    const double scale = F.norm() + T.norm() / 0.05;
    for (int i = 0; i < 3; ++i) {
      CHECK(std::abs(force[i] - T[i]) <= 1e-10 * scale);
      CHECK(std::abs(force[3 + i] - F[i]) <= 1e-10 * scale);
    }
  }
}

TEST_CASE("tactile sampling: each point reads its own face, faces numbered part after part") {
  const SkinMesh a = boxSkin(0.1, 0.1, 0.1, 1, "a"), b = boxSkin(0.1, 0.1, 0.1, 1, "b");
  std::vector<TactilePoint> pa(1), pb(2);
  pa[0].face = 3;
  pb[0].face = 0;
  pb[1].face = 5;
  TactileSampling s({{&a, &pa}, {&b, &pb}});
  REQUIRE(s.points() == 3);
  std::vector<double> p_face(a.faces.size() + b.faces.size());
  for (std::size_t f = 0; f < p_face.size(); ++f) p_face[f] = 10.0 + f;
  double p_point[3];
  s.sample(p_face.data(), p_point);
  CHECK(p_point[0] == 13.0);
  CHECK(p_point[1] == 10.0 + a.faces.size());
  CHECK(p_point[2] == 15.0 + a.faces.size());
  pb[1].face = static_cast<int>(b.faces.size());
  CHECK_THROWS_AS(TactileSampling({{&a, &pa}, {&b, &pb}}), std::invalid_argument);
}
