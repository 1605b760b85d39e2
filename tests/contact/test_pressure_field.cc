// The pressure field bank against a face-by-face reference in ground, and the tactile points as
// probes of it.

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>

#include "contact/pressure_field.h"
#include "contact/shapes.h"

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

TEST_CASE("tactile probes: each point reads the wall and fluid pressure at its own position, not its face's") {
  // Points spread over a coarse ellipsoid's faces (several per face, off the centroids): the
  // probe field over them as faces of zero area gives each point the laws of pressure.h at
  // its own ground position and velocity with its face's normal, in point order across parts;
  // a point at a face's centroid reads what the face field gives that face, bit for bit.
  const SkinMesh a = ellipsoidSkin(0.03, 0.02, 0.05, 12, 6, "limb"), b = ellipsoidSkin(0.02, 0.02, 0.02, 8, 4, "ball");
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u01(0.0, 1.0), u(-1.0, 1.0);
  auto pointsOn = [&](const SkinMesh& m, int per_face) {
    std::vector<TactilePoint> pts;
    for (std::size_t f = 0; f < m.triangles.size(); ++f)
      for (int k = 0; k < per_face; ++k) {
        double r1 = u01(rng), r2 = u01(rng);
        if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
        const Eigen::Vector3i& t = m.triangles[f];
        TactilePoint p;
        p.position = k == 0 ? m.faces[f].centroid
                            : Eigen::Vector3d(m.vertices[t[0]] + r1 * (m.vertices[t[1]] - m.vertices[t[0]]) +
                                              r2 * (m.vertices[t[2]] - m.vertices[t[0]]));
        pts.push_back(p);
      }
    attachToFaces(m, pts);
    return pts;
  };
  const std::vector<TactilePoint> pa = pointsOn(a, 3), pb = pointsOn(b, 2);
  for (std::size_t i = 0; i < pa.size(); ++i) {
    REQUIRE(pa[i].face == static_cast<int>(i / 3));  // each lies on its own triangle
    CHECK(pa[i].normal == a.faces[i / 3].normal);
  }
  PressureField faces({&a, &b});
  const PressureField probes = PressureField::ofFaces({probeFaces(pa), probeFaces(pb)});
  REQUIRE(probes.faces() == pa.size() + pb.size());
  CHECK(probes.firstFace(1) == pa.size());
  PressureFieldParams p;
  p.wall.radius = 0.075;
  int wall_points = 0, off_centroid_differs = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(3 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
                                  .toRotationMatrix();
    const Eigen::Vector3d o(0.06, 0.02 * u(rng), 0.01 * u(rng));
    const Eigen::Vector3d w(2 * u(rng), 2 * u(rng), 2 * u(rng)), v(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Rr = R;
    const PartMotion m{Rr.data(), o.data(), w.data(), v.data()};
    std::vector<double> pf(faces.faces()), pw(faces.faces()), pp(probes.faces()), ppw(probes.faces());
    double force[6], pforce[6];
    for (std::size_t part = 0; part < 2; ++part) {
      faces.calcPart(part, m, p, pf.data(), pw.data(), force);
      probes.calcPart(part, m, p, pp.data(), ppw.data(), pforce);
    }
    for (int i = 0; i < 6; ++i) CHECK(pforce[i] == 0.0);  // no area: no force
    for (std::size_t part = 0; part < 2; ++part) {
      const std::vector<TactilePoint>& pts = part == 0 ? pa : pb;
      const std::size_t k0 = probes.firstFace(part), f0 = faces.firstFace(part);
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const Eigen::Vector3d c = R * pts[i].position + o, n = R * pts[i].normal;
        const Eigen::Vector3d vc = v + w.cross(c - o);
        const double wall = wallPressure(p.wall, c.norm(), c.dot(vc) / c.norm());
        const double pe = fluidPressure(p.fluid, vc.dot(n)) + wall;
        wall_points += wall > 0;
        CHECK(pp[k0 + i] == doctest::Approx(pe).epsilon(1e-9));
        const std::size_t face = f0 + static_cast<std::size_t>(pts[i].face);
        if (pts[i].position == (part == 0 ? a : b).faces[static_cast<std::size_t>(pts[i].face)].centroid)
          CHECK(pp[k0 + i] == pf[face]);
        else
          off_centroid_differs += pp[k0 + i] != pf[face];
      }
    }
  }
  CHECK(wall_points > 0);
  CHECK(off_centroid_differs > 0);  // the points off the centroids read their own pressure
}
