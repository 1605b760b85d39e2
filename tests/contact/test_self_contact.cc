// Self-contact: the signed distance grid against analytic distances, a sphere pressed into a
// flat skin patch against the penalty integral, equal and opposite forces, and the pairs that
// must not collide.

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <vector>

#include <Eigen/Geometry>

#include "contact/self_contact.h"
#include "contact/shapes.h"

using namespace fetalsim::contact;

namespace {

// One rigid pose and motion, in the plain arrays PartMotion points to.
struct Motion {
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  PartMotion view() const { return {R.data(), p.data(), w.data(), v.data()}; }
};

// Three random poses and motions within a few cm and rad of the origin (the draws in a fixed
// order from rng, so a seed gives the same motions).
void randomMotions(std::mt19937_64& rng, std::uniform_real_distribution<double>& u, Motion* m) {
  for (int k = 0; k < 3; ++k) {
    m[k].R = Eigen::AngleAxisd(3 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    m[k].p = Eigen::Vector3d(0.02 * u(rng), 0.02 * u(rng), 0.02 * u(rng));
    m[k].w = Eigen::Vector3d(3 * u(rng), 3 * u(rng), 3 * u(rng));
    m[k].v = Eigen::Vector3d(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));
  }
}

struct Out {
  std::vector<double> p_self, force;
  std::vector<int> other, region;
  Out(std::size_t faces, std::size_t parts) : p_self(faces), force(6 * parts, 0.0), other(faces), region(faces) {}
  SelfContactOutput view() { return {p_self.data(), other.data(), region.data(), force.data()}; }
};

// sc.calc with the kept scratch s into out (its forces zeroed first), and with a fresh scratch
// into fresh outputs: every output and total must agree bit for bit. Returns the kept totals.
SelfContactTotals calcAgainstFresh(const SelfContact& sc, const PartMotion* mo, std::size_t parts,
                                   SelfContactScratch& s, Out& out) {
  std::fill(out.force.begin(), out.force.end(), 0.0);
  const SelfContactTotals tot = sc.calc(mo, SelfContactParams{}, s, out.view());
  SelfContactScratch fresh_s = sc.makeScratch();
  Out fresh(sc.faces(), parts);
  const SelfContactTotals fresh_tot = sc.calc(mo, SelfContactParams{}, fresh_s, fresh.view());
  CHECK(out.p_self == fresh.p_self);
  CHECK(out.other == fresh.other);
  CHECK(out.region == fresh.region);
  CHECK(out.force == fresh.force);
  CHECK(tot.faces == fresh_tot.faces);
  CHECK(tot.energy == fresh_tot.energy);
  CHECK(tot.force == fresh_tot.force);
  CHECK(tot.tested == fresh_tot.tested);
  CHECK(tot.in_box == fresh_tot.in_box);
  return tot;
}

// Distance from x to a capsule along z (cap centres at ±l/2, radius r).
double capsuleDistance(const Eigen::Vector3d& x, double r, double l) {
  const double z = std::clamp(x.z(), -l / 2, l / 2);
  return (x - Eigen::Vector3d(0, 0, z)).norm() - r;
}

}  // namespace

TEST_CASE("self-contact SDF: the interpolated signed distance against a sphere and a capsule") {
  // The mesh is inscribed in the analytic shape (its vertices on it): between vertices its
  // faces lie inside by at most the sagitta r·(1 − cos(π/around)) (about 2e-5 m here), and the
  // grid's trilinear interpolation of the mesh's distance adds, away from the medial axis,
  // about h²·κ/8 (6e-6 m at h = 1 mm, r = 2 cm). Measured: sphere max 3.0e-5 m, capsule
  // 2.4e-5 m within 6 mm of the surface (both < 5e-5 m).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double h = 0.001;
  {
    const double r = 0.02;
    const SkinMesh m = ellipsoidSkin(r, r, r, 96, 48, "skin");
    const SdfGrid sdf(m, h, 2 * h);
    double worst = 0, worst_cos = 1;
    int inside = 0;
    for (int s = 0; s < 20000; ++s) {
      const Eigen::Vector3d x(0.0215 * u(rng), 0.0215 * u(rng), 0.0215 * u(rng));  // in the grid
      const double exact = x.norm() - r;
      if (std::fabs(exact) > 0.006) continue;
      double g[3];
      const double phi = sdf.query(x.data(), g);
      REQUIRE(std::isfinite(phi));
      worst = std::max(worst, std::fabs(phi - exact));
      inside += phi < 0;
      // The gradient near the surface is the outward normal (to the grid's resolution).
      if (std::fabs(exact) < 0.003) worst_cos = std::min(worst_cos, Eigen::Vector3d(g[0], g[1], g[2]).normalized().dot(x.normalized()));
    }
    MESSAGE("sphere r = 2 cm, h = 1 mm: max |phi - exact| = " << worst << " m, gradient within "
                                                                 << std::acos(worst_cos) * 180 / M_PI << " deg of the normal");
    CHECK(worst < 5e-5);
    CHECK(worst_cos > std::cos(20 * M_PI / 180));
    CHECK(inside > 1000);
    // Deep inside and outside the box.
    double g[3];
    const double c[3] = {0, 0, 0}, far[3] = {1, 0, 0};
    CHECK(sdf.query(c, g) == doctest::Approx(-r).epsilon(0.01));
    CHECK(std::isinf(sdf.query(far, g)));
  }
  {
    const double r = 0.012, l = 0.03;
    const SkinMesh m = capsuleSkin(r, l, 64, 8, 16, "skin");
    const SdfGrid sdf(m, h, 2 * h);
    double worst = 0;
    for (int s = 0; s < 20000; ++s) {
      const Eigen::Vector3d x(0.0135 * u(rng), 0.0135 * u(rng), 0.0285 * u(rng));
      const double exact = capsuleDistance(x, r, l);
      if (std::fabs(exact) > 0.006) continue;
      double g[3];
      worst = std::max(worst, std::fabs(sdf.query(x.data(), g) - exact));
    }
    MESSAGE("capsule r = 12 mm, h = 1 mm: max |phi - exact| = " << worst << " m");
    CHECK(worst < 1e-4);
  }
}

TEST_CASE("SDF grid: queryNear gives query's value everywhere, and its gradient and triangle near the surface, bit for bit") {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double h = 0.001, r = 0.012, l = 0.03;
  const SkinMesh m = capsuleSkin(r, l, 64, 8, 16, "skin");
  const SdfGrid sdf(m, h, 2 * h);
  int near = 0, far = 0;
  for (int s = 0; s < 20000; ++s) {
    const Eigen::Vector3d x(0.016 * u(rng), 0.016 * u(rng), 0.031 * u(rng));  // beyond the grid too
    double g[3] = {7, 7, 7}, gn[3] = {7, 7, 7};
    int tri = -7, tri_n = -7;
    const double phi = sdf.query(x.data(), g, &tri), phi_n = sdf.queryNear(x.data(), gn, &tri_n);
    CHECK(std::memcmp(&phi, &phi_n, sizeof phi) == 0);
    if (std::isfinite(phi) && phi <= 0.5 * h) {
      ++near;
      CHECK(std::memcmp(g, gn, sizeof g) == 0);
      CHECK(tri == tri_n);
    } else {
      ++far;
      CHECK(gn[0] == 7.0);  // untouched
      CHECK(tri_n == -7);
    }
  }
  CHECK(near > 1000);
  CHECK(far > 1000);
}

TEST_CASE("self-contact: a sphere pressed into a flat skin patch gives E times the integral of the depth") {
  // A box skin (top face z = 0 after the shift) and a sphere of radius R whose bottom is d
  // below it. The patch is seen from both skins, each carrying half the force:
  //   sphere faces in the box: depth below the plane over the cap, F1 = E·∫δ dA = π·E·R·d²;
  //   box faces in the sphere: radial depth R − ρ over the disc r < a, its vertical part
  //   F2 = E·∫(R − ρ)·(R − d)/ρ dA (quadrature);
  // the sphere feels F = (F1 + F2)/2 upwards, the box the opposite.
  const double R = 0.02, d = 0.003, E = 2e6;
  SkinMesh box = boxSkin(0.03, 0.03, 0.01, 60, "patch");
  transformMesh(box, Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -0.01));
  const SkinMesh sphere = ellipsoidSkin(R, R, R, 128, 64, "ball");
  SelfContact sc({&box, &sphere}, {0, 1}, {}, 0.001, 0.002);
  REQUIRE(sc.allowedPairs().size() == 1);
  Motion mb, ms;
  ms.p = Eigen::Vector3d(0.0013, -0.0007, R - d);  // off the grid's symmetry
  const PartMotion mo[2] = {mb.view(), ms.view()};
  SelfContactScratch s = sc.makeScratch();
  Out out(sc.faces(), 2);
  SelfContactParams prm;
  prm.stiffness = E;
  const SelfContactTotals tot = sc.calc(mo, prm, s, out.view());
  REQUIRE(s.candidates == 1);
  const double F1 = M_PI * E * R * d * d;
  const double a = std::sqrt(2 * R * d - d * d);
  double F2 = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const double r = a * (k + 0.5) / n, rho = std::hypot(r, R - d);
    F2 += E * (R - rho) * (R - d) / rho * 2 * M_PI * r * (a / n);
  }
  const double expected = 0.5 * (F1 + F2);
  MESSAGE("F1 = " << F1 << " N, F2 = " << F2 << " N, sphere force z = " << out.force[11] << " N against " << expected);
  CHECK(out.force[11] == doctest::Approx(expected).epsilon(0.02));  // part 1: torque 6-8, force 9-11
  CHECK(out.force[5] == doctest::Approx(-expected).epsilon(0.02));
  CHECK(std::fabs(out.force[9]) < 1e-2 * expected);
  CHECK(std::fabs(out.force[10]) < 1e-2 * expected);
  // Both skins feel it, on their own faces, naming the other segment and its region.
  int on_box = 0, on_sphere = 0;
  for (std::size_t f = 0; f < sc.faces(); ++f) {
    if (out.p_self[f] <= 0) continue;
    const bool box_face = f < box.faces.size();
    (box_face ? on_box : on_sphere)++;
    CHECK(out.other[f] == (box_face ? 1 : 0));
    CHECK(out.region[f] == 0);
    CHECK(out.p_self[f] <= E * d * 1.01);
  }
  CHECK(on_box > 100);
  CHECK(on_sphere > 100);
  CHECK(tot.faces == static_cast<std::size_t>(on_box + on_sphere));
  // Σ p·A is the two skins' integrals: F1 plus the disc's radial integral (> F2).
  CHECK(tot.force == doctest::Approx(F1 + F2).epsilon(0.03));
  // The elastic energy ¼·E·Σ A·δ² grows as d³: at d/2 about one eighth.
  ms.p.z() = R - d / 2;
  const PartMotion mo2[2] = {mb.view(), ms.view()};
  Out out2(sc.faces(), 2);
  const SelfContactTotals tot2 = sc.calc(mo2, prm, s, out2.view());
  CHECK(tot2.energy / tot.energy == doctest::Approx(0.125).epsilon(0.1));
}

TEST_CASE("self-contact: each pair's forces are equal and opposite (net force and torque zero)") {
  const SkinMesh e = ellipsoidSkin(0.03, 0.02, 0.025, 48, 24, "a");
  const SkinMesh c = capsuleSkin(0.01, 0.04, 32, 6, 8, "b");
  const SkinMesh s3 = ellipsoidSkin(0.015, 0.015, 0.015, 32, 16, "c");
  SelfContact sc({&e, &c, &s3}, {0, 1, 2}, {}, 0.001, 0.002);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int touching = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Motion m[3];
    randomMotions(rng, u, m);
    const PartMotion mo[3] = {m[0].view(), m[1].view(), m[2].view()};
    SelfContactScratch s = sc.makeScratch();
    Out out(sc.faces(), 3);
    const SelfContactTotals tot = sc.calc(mo, SelfContactParams{}, s, out.view());
    if (tot.force <= 0) continue;
    ++touching;
    const Eigen::Vector3d o(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));  // any point
    Eigen::Vector3d F = Eigen::Vector3d::Zero(), T = Eigen::Vector3d::Zero();
    double scale = 0;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d tk(out.force[6 * k], out.force[6 * k + 1], out.force[6 * k + 2]);
      const Eigen::Vector3d fk(out.force[6 * k + 3], out.force[6 * k + 4], out.force[6 * k + 5]);
      F += fk;
      T += tk + (m[k].p - o).cross(fk);
      scale = std::max(scale, fk.norm());
    }
    CHECK(F.norm() < 1e-12 * scale);
    CHECK(T.norm() < 1e-12 * scale * 0.5);  // lever arms below 0.5 m
  }
  CHECK(touching >= 10);
}

TEST_CASE("self-contact: the probes of the flagged parts and points alone are those of all, bit for bit") {
  // Three overlapping skins with probe points on their surfaces (their vertices); the probes of
  // the parts flagged give what an unflagged call gives there, the others' are zero.
  const SkinMesh e = ellipsoidSkin(0.03, 0.02, 0.025, 48, 24, "a");
  const SkinMesh c = capsuleSkin(0.01, 0.04, 32, 6, 8, "b");
  const SkinMesh s3 = ellipsoidSkin(0.015, 0.015, 0.015, 32, 16, "c");
  std::vector<std::vector<Eigen::Vector3d>> probes = {e.vertices, c.vertices, s3.vertices};
  SelfContact sc({&e, &c, &s3}, {0, 1, 2}, {}, 0.001, 0.002, probes);
  const std::size_t first[4] = {0, e.vertices.size(), e.vertices.size() + c.vertices.size(), sc.probes()};
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int touching[3] = {0, 0, 0}, flagged_touching = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Motion m[3];
    randomMotions(rng, u, m);
    const PartMotion mo[3] = {m[0].view(), m[1].view(), m[2].view()};
    SelfContactScratch s = sc.makeScratch();
    std::vector<double> all(sc.probes()), some(sc.probes(), -1.0);
    sc.calcProbes(mo, SelfContactParams{}, s, all.data());
    const unsigned char flags[3] = {static_cast<unsigned char>(trial % 2), 1, static_cast<unsigned char>(trial % 3 == 0)};
    sc.calcProbes(mo, SelfContactParams{}, s, some.data(), flags);
    for (int k = 0; k < 3; ++k)
      for (std::size_t i = first[k]; i < first[k + 1]; ++i) {
        CHECK(some[i] == (flags[k] ? all[i] : 0.0));
        if (flags[k] && all[i] > 0) ++touching[k];
      }
    // Probes flagged one by one (a few per part): theirs are all's; the others of the flagged
    // parts are all's (their cluster computed) or 0, of the others 0.
    std::vector<unsigned char> pf(sc.probes(), 0);
    for (std::size_t i = static_cast<std::size_t>(trial); i < sc.probes(); i += 37) pf[i] = 1;
    std::fill(some.begin(), some.end(), -1.0);
    sc.calcProbes(mo, SelfContactParams{}, s, some.data(), flags, pf.data());
    for (int k = 0; k < 3; ++k)
      for (std::size_t i = first[k]; i < first[k + 1]; ++i) {
        if (flags[k] && pf[i]) {
          CHECK(some[i] == all[i]);
          if (all[i] > 0) ++flagged_touching;
        } else if (flags[k]) {
          CHECK((some[i] == all[i] || some[i] == 0.0));
        } else {
          CHECK(some[i] == 0.0);
        }
      }
  }
  CHECK(flagged_touching > 0);
  CHECK(touching[0] > 0);
  CHECK(touching[1] > 0);
  CHECK(touching[2] > 0);
}

TEST_CASE("self-contact: joined and excluded segment pairs do not collide") {
  // Three balls all overlapping: segments 0-1 joined, 1-2 excluded; only 0-2 collides.
  const SkinMesh b = ellipsoidSkin(0.02, 0.02, 0.02, 32, 16, "ball");
  SelfContact sc({&b, &b, &b}, {0, 1, 2}, {{1, 0}, {1, 2}}, 0.001, 0.002);
  REQUIRE(sc.allowedPairs().size() == 1);
  CHECK(sc.allowedPairs()[0] == std::pair<int, int>(0, 2));
  Motion m[3];
  m[1].p = Eigen::Vector3d(0.01, 0, 0);
  m[2].p = Eigen::Vector3d(0.02, 0.01, 0);
  const PartMotion mo[3] = {m[0].view(), m[1].view(), m[2].view()};
  SelfContactScratch s = sc.makeScratch();
  Out out(sc.faces(), 3);
  sc.calc(mo, SelfContactParams{}, s, out.view());
  const std::size_t nf = b.faces.size();
  for (std::size_t f = 0; f < sc.faces(); ++f) {
    if (f >= nf && f < 2 * nf) CHECK(out.p_self[f] == 0);  // the middle ball touches nobody
    if (out.p_self[f] > 0) CHECK(out.other[f] == (f < nf ? 2 : 0));
  }
  for (int i = 0; i < 6; ++i) CHECK(out.force[6 + i] == 0);
  CHECK(out.force[3] < 0);  // ball 0 pushed away from ball 2 (at +x)
  // Apart: no candidates at all.
  m[2].p = Eigen::Vector3d(0.2, 0, 0);
  const PartMotion apart[3] = {m[0].view(), m[1].view(), m[2].view()};
  sc.findCandidates(apart, s);
  CHECK(s.candidates == 0);
}

TEST_CASE("self-contact: the other skin's region comes from the closest triangle") {
  // A ball whose upper half is region 1: a small ball touching it from above reads region 1,
  // from below region 0.
  SkinMesh big = ellipsoidSkin(0.02, 0.02, 0.02, 48, 24, "lower");
  big.regions = {"lower", "upper"};
  big.face_region.assign(big.triangles.size(), 0);
  for (std::size_t t = 0; t < big.triangles.size(); ++t)
    if (big.faces[t].centroid.z() > 0) big.face_region[t] = 1;
  const SkinMesh small = ellipsoidSkin(0.005, 0.005, 0.005, 24, 12, "tip");
  SelfContact sc({&big, &small}, {3, 7}, {}, 0.001, 0.002);
  for (double side : {+1.0, -1.0}) {
    Motion m[2];
    m[1].p = Eigen::Vector3d(0, 0, side * 0.024);
    const PartMotion mo[2] = {m[0].view(), m[1].view()};
    SelfContactScratch s = sc.makeScratch();
    Out out(sc.faces(), 2);
    sc.calc(mo, SelfContactParams{}, s, out.view());
    int n = 0;
    for (std::size_t f = big.faces.size(); f < sc.faces(); ++f)
      if (out.p_self[f] > 0) {
        ++n;
        CHECK(out.other[f] == 3);
        CHECK(out.region[f] == (side > 0 ? 1 : 0));
      }
    CHECK(n > 0);
  }
}

TEST_CASE("self-contact: reusing outputs and scratch gives what fresh ones give, bit for bit") {
  // calcDepths resets only the faces its scratch's last call touched when given the same
  // outputs: a deep contact, then a shallower one (fewer faces, some touched before and not
  // now), then none, each against fresh outputs and a fresh scratch.
  const SkinMesh box = boxSkin(0.03, 0.03, 0.01, 40, "patch");
  const SkinMesh sphere = ellipsoidSkin(0.02, 0.02, 0.02, 64, 32, "ball");
  SelfContact sc({&box, &sphere}, {0, 1}, {}, 0.001, 0.002);
  Motion mb, ms;
  SelfContactScratch s = sc.makeScratch();
  Out out(sc.faces(), 2);
  for (const double z : {0.005 + 0.02 - 0.004, 0.005 + 0.02 - 0.001, 0.005 + 0.03}) {
    INFO("sphere centre at z = " << z);
    ms.p = Eigen::Vector3d(0.0011, -0.0004, z);
    ms.v = Eigen::Vector3d(0.0, 0.0, -0.01);
    const PartMotion mo[2] = {mb.view(), ms.view()};
    const SelfContactTotals tot = calcAgainstFresh(sc, mo, 2, s, out);
    std::size_t n = 0;
    SelfContact::touchedFaces(s, &n);
    CHECK(n == tot.faces);
    if (z < 0.03) CHECK(tot.faces > 10);
  }
}

namespace {
// Three skins for the kept-geometry tests: an ellipsoid (part 0), a capsule turned 0.3 rad about
// x at x = x1 (part 1) and a ball at x = x2 (part 2), each touching part 0 by how far in they
// sit; their motions in m (velocities zero).
struct ThreeSkins {
  SkinMesh e = ellipsoidSkin(0.03, 0.02, 0.025, 48, 24, "a");
  SkinMesh c = capsuleSkin(0.01, 0.04, 32, 6, 8, "b");
  SkinMesh s3 = ellipsoidSkin(0.015, 0.015, 0.015, 32, 16, "c");
  SelfContact sc{{&e, &c, &s3}, {0, 1, 2}, {}, 0.001, 0.002};
  Motion m[3];
  ThreeSkins(double x1, double x2) {
    m[1].p = Eigen::Vector3d(x1, 0.003, 0.001);
    m[1].R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 0, 0)).toRotationMatrix();
    m[2].p = Eigen::Vector3d(x2, 0.004, -0.002);
  }
};
}  // namespace

TEST_CASE("self-contact: the geometry kept from the last evaluation gives what a fresh one gives, bit for bit") {
  // Three skins, the first touching both others. A sequence as a Newton Jacobian's difference quotients
  // makes it: the same poses with other velocities (every pair's geometry replayed), one part
  // moved (its pairs found afresh, the third pair replayed), the poses back, a pair's boxes
  // apart and together again. Each evaluation against a fresh scratch at the same motion.
  ThreeSkins three(0.025, -0.03);
  const SkinMesh &e = three.e, &c = three.c;
  const SelfContact& sc = three.sc;
  Motion* m = three.m;
  SelfContactScratch s = sc.makeScratch();
  Out out(sc.faces(), 3);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d p1 = m[1].p;
  int step = 0;
  for (const double dx : {0.0, 0.0, 1e-7, 0.0, 0.0, 0.05, 0.0, 0.0}) {
    INFO("evaluation " << step++ << ", part 1 moved by " << dx);
    m[1].p = p1 + Eigen::Vector3d(dx, 0, 0);
    for (Motion& k : three.m) {
      k.w = Eigen::Vector3d(3 * u(rng), 3 * u(rng), 3 * u(rng));
      k.v = Eigen::Vector3d(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));
    }
    const PartMotion mo[3] = {m[0].view(), m[1].view(), m[2].view()};
    calcAgainstFresh(sc, mo, 3, s, out);
    if (dx == 0.0) {  // part 0 touches part 1 (moved) and part 2 (not)
      std::set<std::pair<int, int>> touching;
      for (std::size_t f = 0; f < sc.faces(); ++f) {
        const int part = f < e.faces.size() ? 0 : f < e.faces.size() + c.faces.size() ? 1 : 2;
        if (out.p_self[f] > 0) touching.insert({std::min(part, out.other[f]), std::max(part, out.other[f])});
      }
      CHECK(touching.count({0, 1}) == 1);
      CHECK(touching.count({0, 2}) == 1);
    }
  }
}

TEST_CASE("self-contact: a Jacobian column's linearised depths give the full evaluation's depth changes") {
  // Part 0 (an ellipsoid) pressed about 1 mm into by a capsule (part 1) and a ball (part 2), at
  // rest (no damping term). An ordinary evaluation (the base), then columns as Newton's
  // difference quotients make them: one part turned by 1e-7 rad or moved by 1e-8 m. Against a
  // full evaluation (a fresh scratch) at the same poses:
  // - each face's pressure change E·Δδ agrees to second order in the increment (measured within
  //   1e-6 of the largest change; asserted 1e-4);
  // - each part's force and torque change misses what the turn of the gradient adds, p·A·Δg:
  //   on these grids of the skins' own faceted meshes the interpolant's curvature is that of
  //   its cells (1 mm) more than of the shapes, and in the net changes of a column (which
  //   cancel over the patch) that term is of their size: measured up to 4 times the change
  //   (printed; not asserted: Newton's convergence is what it affects, docs/integrators.md).
  // After the columns, an ordinary evaluation at the base's poses is the fresh scratch's bit for
  // bit (the base's geometry was left as it was).
  ThreeSkins three(0.039, -0.044);  // each about 1 mm into part 0
  const SelfContact& sc = three.sc;
  Motion* m = three.m;
  SelfContactScratch s = sc.makeScratch();
  Out base(sc.faces(), 3);
  const SelfContactParams prm;
  {
    const PartMotion mo[3] = {m[0].view(), m[1].view(), m[2].view()};
    const SelfContactTotals tot = sc.calc(mo, prm, s, base.view());
    REQUIRE(tot.faces > 20);
  }
  REQUIRE(*std::max_element(base.p_self.begin(), base.p_self.end()) / prm.stiffness < 0.002);  // δ < 2 mm
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst_p = 0, worst_f = 0;
  Out lin(sc.faces(), 3), full(sc.faces(), 3), after(sc.faces(), 3);  // alive together: distinct outputs
  for (int col = 0; col < 12; ++col) {
    INFO("column " << col);
    Motion p[3] = {m[0], m[1], m[2]};
    Motion& moved = p[col % 3];
    if (col % 2 == 0)
      moved.R = Eigen::AngleAxisd(1e-7, Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix() * moved.R;
    else
      moved.p += 1e-8 * Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const PartMotion mo[3] = {p[0].view(), p[1].view(), p[2].view()};
    std::fill(lin.force.begin(), lin.force.end(), 0.0);
    std::fill(full.force.begin(), full.force.end(), 0.0);
    sc.calc(mo, prm, s, lin.view(), true);
    SelfContactScratch fresh = sc.makeScratch();
    sc.calc(mo, prm, fresh, full.view());
    double dp = 0, dp_err = 0, df = 0, df_err = 0;
    for (std::size_t f = 0; f < sc.faces(); ++f) {
      if ((full.p_self[f] > 0) != (base.p_self[f] > 0)) continue;  // crossing φ = 0 in the increment
      dp = std::max(dp, std::abs(full.p_self[f] - base.p_self[f]));
      dp_err = std::max(dp_err, std::abs(lin.p_self[f] - full.p_self[f]));
    }
    for (std::size_t i = 0; i < base.force.size(); ++i) {
      df = std::max(df, std::abs(full.force[i] - base.force[i]));
      df_err = std::max(df_err, std::abs(lin.force[i] - full.force[i]));
    }
    REQUIRE(dp > 0);
    REQUIRE(df > 0);
    worst_p = std::max(worst_p, dp_err / dp);
    worst_f = std::max(worst_f, df_err / df);
    CHECK(dp_err <= 1e-4 * dp);
  }
  MESSAGE("largest errors: pressure change " << worst_p << ", force change " << worst_f);
  // The base's geometry is kept: an ordinary evaluation at its poses replays it, and gives the
  // fresh scratch's outputs bit for bit.
  for (Motion& k : three.m) k.w = Eigen::Vector3d(3 * u(rng), 3 * u(rng), 3 * u(rng));
  const PartMotion mo[3] = {m[0].view(), m[1].view(), m[2].view()};
  calcAgainstFresh(sc, mo, 3, s, after);
}

TEST_CASE("self-contact SDF: near the surface the distance is C1 (its gradient does not jump at cell faces) and the gradient is exact") {
  // Near and inside the surface the grid is interpolated tricubically (Catmull-Rom): the
  // gradient is continuous across the faces of the grid's cells (the trilinear one jumps there
  // by up to the node differences' change, of order h·κ; the contact force's direction with it),
  // and it is the exact derivative of the interpolated distance (finite differences).
  const double r = 0.02, h = 0.001;
  const SkinMesh m = ellipsoidSkin(r, r, r, 96, 48, "skin");
  const SdfGrid sdf(m, h, 2 * h);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double jump = 0, fd_err = 0;
  int tested = 0;
  for (int s = 0; s < 3000 && tested < 400; ++s) {
    Eigen::Vector3d x = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized() * (r - 0.0003 * (1 + u(rng)));  // 0-0.6 mm inside
    // Move x onto a cell face along x: fx integral.
    const double fx = std::round((x.x() - sdf.origin().x()) / h);
    x.x() = sdf.origin().x() + fx * h;
    double g_lo[3], g_hi[3];
    const Eigen::Vector3d lo = x - Eigen::Vector3d(1e-9, 0, 0), hi = x + Eigen::Vector3d(1e-9, 0, 0);
    const double p_lo = sdf.query(lo.data(), g_lo), p_hi = sdf.query(hi.data(), g_hi);
    if (!(p_lo < 0 && p_hi < 0)) continue;
    ++tested;
    for (int k = 0; k < 3; ++k) jump = std::max(jump, std::abs(g_hi[k] - g_lo[k]));
    // The gradient against central differences of the interpolant (inside a cell).
    const Eigen::Vector3d y = x + Eigen::Vector3d(0.37 * h, 0, 0);
    double g[3];
    sdf.query(y.data(), g);
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[k] = 1e-7;
      double gd[3];
      const Eigen::Vector3d yp = y + d, ym = y - d;
      const double fd = (sdf.query(yp.data(), gd) - sdf.query(ym.data(), gd)) / 2e-7;
      fd_err = std::max(fd_err, std::abs(fd - g[k]));
    }
  }
  MESSAGE("gradient jump across cell faces: ", jump, ", against finite differences: ", fd_err);
  REQUIRE(tested >= 100);
  CHECK(jump < 1e-5);   // continuous, to the 2e-9 m step's change
  CHECK(fd_err < 1e-5);  // exact, to the differences' truncation and the float nodes' rounding
}

TEST_CASE("self-contact SDF: the tricubic lookup is the Catmull-Rom sum over the nodes, bit for bit, inside and at the border") {
  // The lookup's packed fast paths (cells whose 4 × 4 × 4 nodes lie in the grid: every kernel
  // this CPU has) and its scalar path at the border against the interpolant written out from
  // node() in the same order of operations: equal bit for bit, value and gradient.
  const TricubicKernel fastest = tricubicKernel();
  for (const TricubicKernel kernel : {TricubicKernel::scalar, TricubicKernel::sse2, TricubicKernel::avx}) {
  if (!setTricubicKernel(kernel)) {
    MESSAGE("tricubic kernel ", static_cast<int>(kernel), " not in this build or CPU: not compared");
    continue;
  }
  CAPTURE(static_cast<int>(kernel));
  const double r = 0.02, h = 0.001;
  const SkinMesh m = ellipsoidSkin(r, r, 0.8 * r, 64, 32, "skin");
  const SdfGrid sdf(m, h, 1.2 * h);  // a thin margin: some cells near the surface touch the border
  auto weights = [](double t, double* w, double* dw) {
    const double t2 = t * t, t3 = t2 * t;
    w[0] = 0.5 * (-t3 + 2 * t2 - t);
    w[1] = 0.5 * (3 * t3 - 5 * t2 + 2);
    w[2] = 0.5 * (-3 * t3 + 4 * t2 + t);
    w[3] = 0.5 * (t3 - t2);
    dw[0] = 0.5 * (-3 * t2 + 4 * t - 1);
    dw[1] = 0.5 * (9 * t2 - 10 * t);
    dw[2] = 0.5 * (-9 * t2 + 8 * t + 1);
    dw[3] = 0.5 * (3 * t2 - 2 * t);
  };
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int inner = 0, border = 0;
  const Eigen::Vector3d half(r, r, 0.8 * r);
  for (int s = 0; s < 20000; ++s) {
    // Half anywhere in the box, half near the skin's six extreme points (the cells at the border).
    Eigen::Vector3d x(u(rng) * (r + 1.5 * h), u(rng) * (r + 1.5 * h), u(rng) * (0.8 * r + 1.5 * h));
    if (s % 2) {
      const int axis = s % 3;
      x = Eigen::Vector3d(3 * h * u(rng), 3 * h * u(rng), 3 * h * u(rng));
      x[axis] = (u(rng) < 0 ? -1 : 1) * (half[axis] + 0.6 * h * u(rng));
    }
    double g[3];
    const double phi = sdf.query(x.data(), g);
    if (!(phi <= 0.5 * h)) continue;  // the tricubic region
    const double inv_h = 1.0 / sdf.spacing();  // as the grid scales
    const double f[3] = {(x.x() - sdf.origin().x()) * inv_h, (x.y() - sdf.origin().y()) * inv_h,
                         (x.z() - sdf.origin().z()) * inv_h};
    const int n[3] = {sdf.ni(), sdf.nj(), sdf.nk()};
    int c[3];
    double w[3][4], dw[3][4];
    bool at_border = false;
    for (int a = 0; a < 3; ++a) {
      c[a] = std::min(static_cast<int>(f[a]), n[a] - 2);
      weights(f[a] - c[a], w[a], dw[a]);
      at_border = at_border || c[a] < 1 || c[a] + 2 > n[a] - 1;
    }
    double P = 0, Gx = 0, Gy = 0, Gz = 0;
    for (int kz = 0; kz < 4; ++kz) {
      double pz = 0, gxz = 0, gyz = 0;
      for (int ky = 0; ky < 4; ++ky) {
        double v = 0, dv = 0;
        for (int kx = 0; kx < 4; ++kx) {
          const double node = sdf.node(std::clamp(c[0] - 1 + kx, 0, n[0] - 1), std::clamp(c[1] - 1 + ky, 0, n[1] - 1),
                                       std::clamp(c[2] - 1 + kz, 0, n[2] - 1));
          v += w[0][kx] * node;
          dv += dw[0][kx] * node;
        }
        pz += w[1][ky] * v;
        gxz += w[1][ky] * dv;
        gyz += dw[1][ky] * v;
      }
      P += w[2][kz] * pz;
      Gx += w[2][kz] * gxz;
      Gy += w[2][kz] * gyz;
      Gz += dw[2][kz] * pz;
    }
    CHECK(phi == P);
    CHECK(g[0] == Gx * inv_h);
    CHECK(g[1] == Gy * inv_h);
    CHECK(g[2] == Gz * inv_h);
    ++(at_border ? border : inner);
  }
  MESSAGE("tricubic lookups compared (kernel ", static_cast<int>(kernel), "): ", inner, " inside, ", border,
          " at the border");
  CHECK(inner > 1000);
  CHECK(border > 10);
  }
  CHECK(setTricubicKernel(fastest));
  CHECK(fastest != TricubicKernel::scalar);  // x86-64 has SSE2 at least
}
