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

TEST_CASE("pressure field: a sphere pressed into the wall converges to the exact force, faster on the smooth surface") {
  // A sphere of radius ρ centred at (D, 0, 0), the wall's sphere of radius R at the origin: it
  // pokes out by δ = D + ρ − R. At rest and without fluid the force on it is
  // F_x = −2πρ² ∫ E·(r(θ) − R)₊ cos θ sin θ dθ, r(θ)² = D² + ρ² + 2Dρ cos θ (θ from +x): a 1-D
  // integral, here by Simpson's rule on 200,000 intervals of the contact cap (error < 1e-9).
  const double rho = 0.02, R = 0.075, D = R - rho + 0.002, E = 7e5;
  const double theta_max = std::acos((R * R - D * D - rho * rho) / (2 * D * rho));
  const int n = 200000;
  double integral = 0;
  for (int i = 0; i <= n; ++i) {
    const double th = theta_max * i / n;
    const double r = std::sqrt(D * D + rho * rho + 2 * D * rho * std::cos(th));
    const double w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    integral += w * E * std::max(0.0, r - R) * std::cos(th) * std::sin(th);
  }
  const double exact = -2 * M_PI * rho * rho * integral * theta_max / (3.0 * n);
  PressureFieldParams p;
  p.wall.radius = R;
  p.wall.stiffness = E;
  p.fluid.density = 0;
  const Eigen::Matrix3d Rm = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();  // poles off the cap
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Rr = Rm;
  const Eigen::Vector3d o(D, 0, 0), zero = Eigen::Vector3d::Zero();
  const PartMotion m{Rr.data(), o.data(), zero.data(), zero.data()};
  auto force = [&](int around, bool smooth) {
    SkinMesh mesh = ellipsoidSkin(rho, rho, rho, around, around / 2, "ball");
    if (!smooth) {
      mesh.surface = SmoothSurface{};
      mesh.computeFaces();
    }
    PressureField field({&mesh});
    std::vector<double> pf(field.faces()), pw(field.faces());
    double f[6];
    field.calcPart(0, m, p, pf.data(), pw.data(), f);
    return f[3];
  };
  double err_smooth[3], err_flat[3];
  const int res[3] = {48, 96, 192};
  for (int k = 0; k < 3; ++k) {
    err_smooth[k] = std::abs(force(res[k], true) / exact - 1);
    err_flat[k] = std::abs(force(res[k], false) / exact - 1);
    MESSAGE("around ", res[k], ": relative error ", err_smooth[k], " on the smooth surface, ", err_flat[k], " on the facets");
  }
  // Both converge at second order (the error quarters as the faces halve); on the facets the
  // centroids sit inside the sphere by about a third of the sagitta, which shortens δ: measured
  // 3.6 %, 0.90 %, 0.23 %, against 0.37 %, 0.092 %, 0.021 % on the smooth surface.
  for (int k = 0; k < 3; ++k) CHECK(err_smooth[k] < 0.2 * err_flat[k]);
  for (int k = 0; k < 2; ++k) {
    CHECK(err_smooth[k + 1] < 0.35 * err_smooth[k]);
    CHECK(err_flat[k + 1] < 0.35 * err_flat[k]);
  }
  CHECK(err_smooth[0] < 0.005);
}

TEST_CASE("pressure field: the wall's chunk flags keep its zeros, as rewriting them would") {
  // calcWall with the caller's chunk flags (kept between calls) against calcPart (no flags: the
  // zeros rewritten every call) over random motions in and out of the wall: the same per-face
  // wall pressures bit for bit, fluid + wall the field's; a part moved inside the wall after
  // touching it reads zeros again. (calcPart itself is checked against a direct sum in ground
  // above.)
  const SkinMesh mesh = ellipsoidSkin(0.03, 0.02, 0.05, 40, 20, "limb");
  PressureField field({&mesh});
  REQUIRE(field.chunks(0) == (mesh.faces.size() + 127) / 128);
  PressureFieldParams p;
  p.wall.radius = 0.075;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<unsigned char> flags(field.totalChunks(), 0);
  std::vector<double> pw_split(field.faces(), -1.0), pf_split(field.faces());
  int touched = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(3 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
                                  .toRotationMatrix();
    const Eigen::Vector3d o(trial % 3 == 2 ? 0.0 : 0.06, 0.02 * u(rng), 0.01 * u(rng));  // every third inside
    const Eigen::Vector3d w(2 * u(rng), 2 * u(rng), 2 * u(rng)), v(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Rr = R;
    const PartMotion m{Rr.data(), o.data(), w.data(), v.data()};
    std::vector<double> pf(field.faces()), pw(field.faces());
    double force[6], fw[6], ff[6], wall_total = 0, wall_split = 0;
    field.calcPart(0, m, p, pf.data(), pw.data(), force, &wall_total);
    field.calcWall(0, m, p, pw_split.data(), fw, flags.data() + field.firstChunk(0), &wall_split);
    field.calcFluid(0, m, p, pf_split.data(), ff);
    int outside = 0;
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      CHECK(pw_split[f] == pw[f]);
      CHECK(pf_split[f] + pw_split[f] == pf[f]);
      outside += pw[f] > 0;
    }
    touched += outside > 0;
    CHECK(wall_split == doctest::Approx(wall_total).epsilon(1e-12));
    const double scale = std::abs(force[3]) + std::abs(force[4]) + std::abs(force[5]) + 1e-12;
    for (int i = 0; i < 6; ++i) CHECK(std::abs(fw[i] + ff[i] - force[i]) <= 1e-12 * scale * (i < 3 ? 0.1 : 1.0));
  }
  CHECK(touched >= 4);
}

TEST_CASE("pressure field: the wall's elastic energy is the sum of ½·E·δ²·A over the faces outside its sphere") {
  // On the facets (each face's point its centroid), at random poses pressing into the wall and
  // one inside it: calcWall's energy against the sum written out in ground (δ = |c − centre| − R).
  SkinMesh mesh = ellipsoidSkin(0.03, 0.02, 0.05, 40, 20, "limb");
  mesh.surface = SmoothSurface{};
  mesh.computeFaces();
  PressureField field({&mesh});
  PressureFieldParams p;
  p.wall.radius = 0.075;
  p.wall.stiffness = 7e5;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int pressed = 0;
  for (int trial = 0; trial < 8; ++trial) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(3 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
                                  .toRotationMatrix();
    const Eigen::Vector3d o(trial == 0 ? 0.0 : 0.06, 0.02 * u(rng), 0.01 * u(rng));
    const Eigen::Vector3d w(2 * u(rng), 2 * u(rng), 2 * u(rng)), v(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Rr = R;
    const PartMotion m{Rr.data(), o.data(), w.data(), v.data()};
    std::vector<double> pw(field.faces());
    double fw[6], energy = 0;
    field.calcWall(0, m, p, pw.data(), fw, nullptr, nullptr, &energy);
    double direct = 0;
    for (const auto& f : mesh.faces) {
      const double delta = (o + R * f.centroid - p.wall_centre).norm() - p.wall.radius;
      if (delta > 0) direct += 0.5 * p.wall.stiffness * delta * delta * f.area;
    }
    CHECK(energy == doctest::Approx(direct).epsilon(1e-12));
    if (trial == 0) CHECK(energy == 0);
    pressed += direct > 1e-9;
  }
  CHECK(pressed >= 5);
}
