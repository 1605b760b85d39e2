// The fetal body file (models/fetus/body.toml, MODEL.md §1.2): the masses of M10 Table I, the
// DOF of the joint table plus the navel ball, and inertias from the skin meshes against the
// closed-form ellipsoid and capsule values.
#include <doctest/doctest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>

#include "scenarios/model_file.h"
#include "scenarios/models.h"
#include "scenarios/scenario.h"

using namespace fetalsim::scenarios;

namespace {
const std::string kBody = std::string(FETALSIM_MODEL_DIR) + "/fetus/body.toml";

const fetalsim::dynamics::Segment& segment(const ModelDescription& md, const std::string& name) {
  for (const auto& s : md.body.segments)
    if (s.name == name) return s;
  FAIL("no segment " << name);
  return md.body.segments.front();
}

// Principal moments, ascending.
Eigen::Vector3d principal(const Eigen::Matrix3d& I) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I);
  return es.eigenvalues();
}
}  // namespace

TEST_CASE("fetal body: 19 segments, M10 Table I's 1143 g, 44 DOF in the tree plus the navel ball") {
  const ModelDescription md = readModelFile(kBody);
  REQUIRE(md.body.segments.size() == 19);
  double total = 0;
  for (const auto& s : md.body.segments) total += s.mass;
  CHECK(total == doctest::Approx(1.143).epsilon(1e-12));
  CHECK(segment(md, "head").mass == doctest::Approx(0.302));
  CHECK(segment(md, "hand_left").mass == doctest::Approx(0.003));
  Scenario sc = Scenario::fromString("[model]\nfile = \"" + kBody + "\"\n", "test");
  const CompiledModel cm = compile(sc);
  CHECK(cm.engine->multibody().nu() == 47);
  // The compiler reports how the initial posture fits the uterus, segment by segment.
  CHECK(cm.report.find("fit in the uterus (radius 0.075 m)") != std::string::npos);
  CHECK(cm.report.find("  head ") != std::string::npos);
}

TEST_CASE("fetal body: inertia from the skin meshes within 1 % of the closed-form ellipsoid and capsule") {
  const ModelDescription md = readModelFile(kBody);
  {  // the head: an ellipsoid of semi-axes a, b, c
    const auto& s = segment(md, "head");
    const double a = 0.023, b = 0.033, c = 0.029, m = s.mass;
    Eigen::Vector3d exact(m * (b * b + c * c) / 5, m * (a * a + c * c) / 5, m * (a * a + b * b) / 5);
    std::sort(exact.data(), exact.data() + 3);
    const Eigen::Vector3d got = principal(s.inertia);
    for (int k = 0; k < 3; ++k) CHECK(std::abs(got[k] / exact[k] - 1) < 0.01);
  }
  {  // an upper arm: a capsule of radius r and length L between its cap centres
    const auto& s = segment(md, "upper_arm_left");
    const double r = 0.006, L = 0.034, m = s.mass;
    const double v_cyl = M_PI * r * r * L, v_sph = 4.0 / 3.0 * M_PI * r * r * r;
    const double mc = m * v_cyl / (v_cyl + v_sph), ms = m * v_sph / (v_cyl + v_sph);
    const double axial = mc * r * r / 2 + ms * 2 * r * r / 5;
    const double transverse = mc * (r * r / 4 + L * L / 12) + ms * (2 * r * r / 5 + L * L / 4 + 3 * L * r / 8);
    const Eigen::Vector3d got = principal(s.inertia);
    CHECK(std::abs(got[0] / axial - 1) < 0.01);
    CHECK(std::abs(got[1] / transverse - 1) < 0.01);
    CHECK(std::abs(got[2] / transverse - 1) < 0.01);
  }
}
