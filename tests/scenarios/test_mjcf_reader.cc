// The MJCF reader: every kind of bad input is an InputError whose one-line message names the
// file, the element (its name or line) and the attribute; a small model's mass properties and
// joint frames against values computed by hand. The comparison with MuJoCo itself is in
// test_mjcf_mujoco.cc (a separate executable).
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "dynamics/memory_sink.h"
#include "dynamics/multibody.h"
#include "dynamics/simulation.h"
#include "scenarios/mjcf_reader.h"
#include "scenarios/models.h"
#include "scenarios/scenario.h"

using namespace fetalsim;
using scenarios::InputError;
using scenarios::readMjcfString;

namespace {
std::string errorOf(const std::string& xml, const std::string& keyframe = "") {
  scenarios::MjcfOptions o;
  o.keyframe = keyframe;
  try {
    readMjcfString(xml, "bad.xml", o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

/// A valid one-body model with `body` as the body's content and `extra` after the worldbody.
std::string model(const std::string& body, const std::string& extra = "",
                  const std::string& body_attrs = "") {
  return "<mujoco model=\"m\">\n<worldbody>\n<body name=\"b\"" + body_attrs + ">\n" + body +
         "\n</body>\n</worldbody>\n" + extra + "</mujoco>\n";
}
const std::string kGeom = "<geom type=\"sphere\" size=\"0.1\"/>";
}  // namespace

TEST_CASE("MJCF: a valid model reads") {
  const auto d = readMjcfString(model("<joint name=\"j\" type=\"ball\"/>" + kGeom), "ok.xml");
  REQUIRE(d.body.segments.size() == 1);
  CHECK(d.body.segments[0].joint == dynamics::JointType::Ball);
  CHECK(d.body.gravity.isApprox(Eigen::Vector3d(0, 0, -9.81)));
  CHECK(d.name == "m");
}

TEST_CASE("MJCF: malformed XML names the file and the line") {
  const std::string e = errorOf("<mujoco>\n<worldbody>\n<body name=\"b\">\n</worldbody>\n</mujoco>\n");
  CHECK(contains(e, "bad.xml:"));
  CHECK(contains(e, "malformed XML"));
  // Through a file: the path is named.
  const std::string path = std::string(FETALSIM_TEST_DATA) + "/mjcf/../mjcf/does_not_exist.xml";
  try {
    scenarios::readMjcf(path);
    FAIL("no error");
  } catch (const InputError& ex) {
    CHECK(contains(ex.what(), path));
  }
}

TEST_CASE("MJCF: an unknown element is refused, naming it") {
  std::string e = errorOf(model(kGeom, "<tendon/>\n"));
  CHECK(contains(e, "bad.xml:7: <tendon>"));
  CHECK(contains(e, "not supported"));
  e = errorOf(model(kGeom + "<composite/>"));
  CHECK(contains(e, "bad.xml:4: <composite>"));
  CHECK(contains(e, "in <body> is not supported"));
}

TEST_CASE("MJCF: an unknown attribute is refused, naming the element and the attribute") {
  const std::string e = errorOf(model(kGeom, "", " gravcomp=\"1\""));
  CHECK(contains(e, "bad.xml:3: <body name=\"b\">: attribute 'gravcomp': not supported"));
  const std::string c = errorOf(model("<geom class=\"arm\" size=\"0.1\"/>"));
  CHECK(contains(c, "<geom>: attribute 'class'"));
  CHECK(contains(c, "default classes are not supported"));
}

TEST_CASE("MJCF: an unsupported joint type (slide) is refused") {
  const std::string e = errorOf(model("<joint name=\"j\" type=\"slide\"/>" + kGeom));
  CHECK(contains(e, "bad.xml:4: <joint name=\"j\">: attribute 'type'"));
  CHECK(contains(e, "'slide' joints are not supported"));
}

TEST_CASE("MJCF: joints in one body other than two perpendicular hinges through one point are refused") {
  std::string e = errorOf(model("<joint name=\"j1\"/>\n<joint name=\"j2\" type=\"ball\"/>" + kGeom));
  CHECK(contains(e, "bad.xml:5: <joint name=\"j2\">"));
  CHECK(contains(e, "more than one joint in a body is supported only as two hinges"));
  e = errorOf(model("<joint name=\"j1\"/>\n<joint name=\"j2\" axis=\"1 0 1\"/>" + kGeom));
  CHECK(contains(
      e, "bad.xml:5: <joint name=\"j2\">: attribute 'axis': two hinges in one body must be perpendicular"));
  e = errorOf(model("<joint name=\"j1\"/>\n<joint name=\"j2\" axis=\"1 0 0\" pos=\"0 0 0.1\"/>" + kGeom));
  CHECK(contains(e,
                 "<joint name=\"j2\">: attribute 'pos': two hinges in one body must pass through one point"));
  e = errorOf(
      model("<joint name=\"j1\"/>\n<joint name=\"j2\" axis=\"1 0 0\"/><joint name=\"j3\" axis=\"0 1 0\"/>" +
            kGeom));
  CHECK(contains(e, "more than one joint in a body is supported only as two hinges"));
  // Two perpendicular hinges through one point: a universal joint.
  const auto d = readMjcfString(
      model("<joint name=\"j1\" axis=\"0 0 1\"/><joint name=\"j2\" axis=\"1 0 0\"/>" + kGeom), "u.xml");
  CHECK(d.body.segments[0].joint == dynamics::JointType::Universal);
}

TEST_CASE("MJCF: joints in worldbody, unknown meshes, ball damping and a range without limited are refused") {
  CHECK(contains(errorOf("<mujoco><worldbody><joint name=\"w\"/></worldbody></mujoco>"),
                 "<joint name=\"w\">: joints in <worldbody> are not supported"));
  CHECK(contains(errorOf(model("<geom type=\"mesh\" mesh=\"m\"/>")),
                 "<geom>: attribute 'mesh': no <mesh> asset named 'm'"));
  CHECK(contains(errorOf(model("<joint name=\"j\" type=\"ball\" damping=\"0.1\"/>" + kGeom)),
                 "<joint name=\"j\">: attribute 'damping'"));
  CHECK(contains(errorOf(model("<joint name=\"j\" range=\"-10 10\"/>" + kGeom)),
                 "<joint name=\"j\">: attribute 'range': a range but no limited"));
  CHECK(contains(errorOf(model("<joint name=\"j\" armature=\"0.01\"/>" + kGeom)), "attribute 'armature'"));
}

TEST_CASE("MJCF: a keyframe name that no key has is refused, naming it") {
  const std::string keys = "<keyframe><key name=\"a\" qpos=\"1 0 0 0\"/></keyframe>\n";
  const std::string e = errorOf(model("<joint type=\"ball\"/>" + kGeom, keys), "b");
  CHECK(contains(e, "bad.xml"));
  CHECK(contains(e, "keyframe 'b' not found"));
  CHECK(errorOf(model("<joint type=\"ball\"/>" + kGeom, keys), "a").empty());
  // A key of the wrong size.
  const std::string w = errorOf(
      model("<joint type=\"ball\"/>" + kGeom, "<keyframe><key name=\"a\" qpos=\"1 0 0\"/></keyframe>"));
  CHECK(contains(w, "<key name=\"a\">: attribute 'qpos': expects 4 numbers, got 3"));
}

TEST_CASE("MJCF: a bad number is refused, naming the attribute and the token") {
  const std::string e = errorOf(model(kGeom, "", " pos=\"0 x 0\""));
  CHECK(contains(e, "bad.xml:3: <body name=\"b\">: attribute 'pos': bad number 'x'"));
  CHECK(contains(errorOf(model(kGeom, "", " pos=\"0 1e999 0\"")), "bad number '1e999'"));
}

TEST_CASE("MJCF: the wrong number of values is refused") {
  const std::string e = errorOf(model(kGeom, "", " pos=\"0 0\""));
  CHECK(contains(e, "<body name=\"b\">: attribute 'pos': expects 3 numbers, got 2"));
  CHECK(contains(errorOf(model("<geom type=\"box\" size=\"0.1 0.2\"/>")),
                 "attribute 'size': expects 3 numbers, got 2"));
}

TEST_CASE("MJCF: a non-positive mass is refused") {
  const std::string e = errorOf(model("<inertial pos=\"0 0 0\" mass=\"0\" diaginertia=\"1 1 1\"/>"));
  CHECK(contains(e, "bad.xml:4: <inertial>: attribute 'mass': must be positive"));
  CHECK(contains(errorOf(model("<geom size=\"0.1\" mass=\"0\"/>")), "<body name=\"b\">: no mass"));
}

TEST_CASE("MJCF: an inertia that is not positive definite is refused") {
  CHECK(contains(errorOf(model("<inertial pos=\"0 0 0\" mass=\"1\" diaginertia=\"1 1 -1\"/>")),
                 "<inertial>: attribute 'diaginertia': inertia is not positive definite"));
  CHECK(contains(errorOf(model("<inertial pos=\"0 0 0\" mass=\"1\" fullinertia=\"1 1 1 2 0 0\"/>")),
                 "<inertial>: attribute 'fullinertia': inertia is not positive definite"));
  CHECK(contains(errorOf(model("<inertial pos=\"0 0 0\" mass=\"1\" diaginertia=\"1 1 3\"/>")),
                 "triangle inequality"));
}

TEST_CASE("MJCF: a duplicate name is refused") {
  const std::string xml = "<mujoco>\n<worldbody>\n<body name=\"b\">" + kGeom + "</body>\n<body name=\"b\">" +
                          kGeom + "</body>\n</worldbody>\n</mujoco>\n";
  const std::string e = errorOf(xml);
  CHECK(contains(e, "bad.xml:4: <body name=\"b\">: attribute 'name': duplicate body name 'b'"));
}

TEST_CASE("MJCF: the top-level default applies to elements that do not set the attribute") {
  const std::string xml =
      "<mujoco><default><geom density=\"500\"/><joint axis=\"1 0 0\"/></default>\n"
      "<worldbody><body><joint/><geom size=\"0.1\"/></body>"
      "<body><geom size=\"0.1\" density=\"1000\"/></body></worldbody></mujoco>";
  const auto d = readMjcfString(xml, "default.xml");
  const double v = 4.0 / 3.0 * M_PI * 1e-3;
  CHECK(d.body.segments[0].mass == doctest::Approx(500 * v).epsilon(1e-14));
  CHECK(d.body.segments[1].mass == doctest::Approx(1000 * v).epsilon(1e-14));
  CHECK((d.body.segments[0].X_PF.linear() * Eigen::Vector3d::UnitZ())
            .isApprox(Eigen::Vector3d::UnitX(), 1e-15));
  CHECK(contains(errorOf("<mujoco><default><default class=\"a\"/></default><worldbody/></mujoco>"),
                 "nested default classes are not supported"));
}

TEST_CASE("MJCF: mass properties and hinge frames of a small model, against values computed by hand") {
  // A body at (1, 2, 3) turned 90° about z; a hinge about the body's x axis through (0, 0, 0.1)
  // with ref 30°; a sphere (r 0.1, density 1000) at (0.2, 0, 0) and a box (half sizes 0.1, 0.2,
  // 0.3, mass 2) at the origin.
  const std::string xml =
      "<mujoco><worldbody><body name=\"b\" pos=\"1 2 3\" euler=\"0 0 90\">"
      "<joint name=\"h\" axis=\"1 0 0\" pos=\"0 0 0.1\" ref=\"30\"/>"
      "<geom type=\"sphere\" size=\"0.1\" pos=\"0.2 0 0\"/>"
      "<geom type=\"box\" size=\"0.1 0.2 0.3\" mass=\"2\"/>"
      "<site name=\"s\" pos=\"0 0 0.5\"/></body></worldbody></mujoco>";
  std::vector<scenarios::MjcfGeom> geoms;
  const auto d = readMjcfString(xml, "hand.xml", {}, &geoms);
  const auto& s = d.body.segments.at(0);
  const double ms = 1000 * 4.0 / 3.0 * M_PI * 0.001, mb = 2, M = ms + mb;
  const double cx = ms * 0.2 / M;
  const double Is = 0.4 * ms * 0.01;  // 2/5 m r²
  const Eigen::Vector3d Ib = mb / 3.0 * Eigen::Vector3d(0.04 + 0.09, 0.01 + 0.09, 0.01 + 0.04);
  const double ds = 0.2 - cx, db = -cx;
  CHECK(s.mass == doctest::Approx(M).epsilon(1e-15));
  CHECK((s.com - Eigen::Vector3d(cx, 0, 0)).norm() < 1e-15);
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  I(0, 0) = Is + Ib[0];
  I(1, 1) = Is + ms * ds * ds + Ib[1] + mb * db * db;
  I(2, 2) = Is + ms * ds * ds + Ib[2] + mb * db * db;
  CHECK((s.inertia - I).norm() < 1e-15);
  REQUIRE(geoms.size() == 2);
  CHECK(geoms[0].mass == doctest::Approx(ms).epsilon(1e-15));
  CHECK(geoms[1].type == scenarios::MjcfGeom::Type::Box);
  CHECK(geoms[1].segment == 0);
  REQUIRE(d.sites.size() == 1);
  CHECK(d.sites[0].segment == 0);

  // Joint: the pin axis (F's z) is the hinge axis, the joint point is fixed, q = ref at qpos0.
  CHECK(s.joint == dynamics::JointType::Pin);
  CHECK((s.X_PF.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitY()).norm() < 1e-15);
  CHECK((s.X_BM.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm() < 1e-15);
  CHECK((s.X_PF.translation() - Eigen::Vector3d(1, 2, 3.1)).norm() < 1e-15);
  CHECK((s.X_BM.translation() - Eigen::Vector3d(0, 0, 0.1)).norm() < 1e-15);
  CHECK(s.initial_angles[0] == doctest::Approx(M_PI / 6).epsilon(1e-15));

  // Through Simbody: at q = ref the body is at its reference pose; at q = ref + 90° it has
  // turned 90° about its own x axis, about the joint point.
  dynamics::Multibody mb_(d.body);
  auto scratch = mb_.makeScratch();
  dynamics::BodyKinematics kin;
  kin.resize(1);
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  double q = M_PI / 6;
  mb_.setPositions(*scratch, 0, &q, kin);
  CHECK((kin.R_WB(0) - Rz).norm() < 1e-15);
  CHECK((kin.p_WB(0) - Eigen::Vector3d(1, 2, 3)).norm() < 1e-15);
  q = M_PI / 6 + M_PI / 2;
  mb_.setPositions(*scratch, 0, &q, kin);
  const Eigen::Matrix3d R = Rz * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  CHECK((kin.R_WB(0) - R).norm() < 1e-15);
  const Eigen::Vector3d joint_W(1, 2, 3.1);
  CHECK((kin.p_WB(0) + kin.R_WB(0) * Eigen::Vector3d(0, 0, 0.1) - joint_W).norm() < 1e-15);
}

TEST_CASE("MJCF: orientations as MuJoCo composes them") {
  auto pose = [](const std::string& compiler, const std::string& attrs) {
    const std::string xml = "<mujoco>" + compiler + "<worldbody><body " + attrs +
                            "><geom size=\"0.1\"/></body></worldbody></mujoco>";
    const auto d = readMjcfString(xml, "frames.xml");
    CHECK(d.body.segments[0].joint == dynamics::JointType::Weld);  // no joint: welded
    return Eigen::Matrix3d(d.body.segments[0].X_PF.linear());
  };
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  const double deg = M_PI / 180;
  const Eigen::Matrix3d R =
      (AngleAxisd(30 * deg, Vector3d::UnitZ()) * AngleAxisd(20 * deg, Vector3d::UnitY()) *
       AngleAxisd(10 * deg, Vector3d::UnitX()))
          .toRotationMatrix();
  // Moving axes z, y', x'' and fixed axes X, Y, Z with the angles reversed: the same rotation.
  CHECK((pose("<compiler eulerseq=\"zyx\"/>", "euler=\"30 20 10\"") - R).norm() < 1e-15);
  CHECK((pose("<compiler eulerseq=\"XYZ\"/>", "euler=\"10 20 30\"") - R).norm() < 1e-15);
  CHECK((pose("<compiler angle=\"radian\" eulerseq=\"XYZ\"/>",
              "euler=\"" + std::to_string(10 * deg) + " " + std::to_string(20 * deg) + " " +
                  std::to_string(30 * deg) + "\"") -
         R)
            .norm() < 1e-6);  // to_string keeps 6 decimals
  CHECK((pose("", "axisangle=\"0 0 2 90\"") - AngleAxisd(M_PI / 2, Vector3d::UnitZ()).toRotationMatrix())
            .norm() < 1e-15);
  CHECK((pose("", "xyaxes=\"0 2 0 -1 0.5 0\"") - AngleAxisd(M_PI / 2, Vector3d::UnitZ()).toRotationMatrix())
            .norm() < 1e-15);
  // zaxis: the rotation about z × v; -z is a half turn about x (MuJoCo's mjuu_z2quat).
  CHECK((pose("", "zaxis=\"0 0 -1\"") - AngleAxisd(M_PI, Vector3d::UnitX()).toRotationMatrix()).norm() <
        1e-15);
  CHECK((pose("", "zaxis=\"1 0 0\"") - AngleAxisd(M_PI / 2, Vector3d::UnitY()).toRotationMatrix()).norm() <
        1e-15);
  CHECK((pose("", "quat=\"2 0 0 2\"") - AngleAxisd(M_PI / 2, Vector3d::UnitZ()).toRotationMatrix()).norm() <
        1e-15);
  CHECK(contains(errorOf("<mujoco><worldbody><body quat=\"1 0 0 0\" euler=\"0 0 0\"><geom "
                         "size=\"1\"/></body></worldbody></mujoco>"),
                 "attribute 'euler': more than one orientation"));
}

TEST_CASE("MJCF: hinge and ball ranges become smooth limits, and hinge stiffness a joint spring") {
  scenarios::MjcfOptions o;
  o.limit_stiffness = 500;
  o.limit_damping = 3;
  const std::string xml =
      "<mujoco><compiler autolimits=\"true\"/><worldbody>"
      "<body><joint name=\"h\" range=\"-30 60\" stiffness=\"2\" damping=\"0.5\" springref=\"10\"/><geom "
      "size=\"0.1\"/>"
      "<body><joint type=\"ball\" range=\"0 45\" limited=\"true\"/><geom size=\"0.1\"/></body></body>"
      "<body><joint range=\"-1 1\" limited=\"false\"/><geom size=\"0.1\"/></body>"
      "</worldbody></mujoco>";
  const auto d = readMjcfString(xml, "limits.xml", o);
  const double deg = M_PI / 180;
  const auto& h = d.body.segments[0].limits;
  CHECK(h.enabled);
  CHECK(h.lower[0] == doctest::Approx(-30 * deg).epsilon(1e-15));
  CHECK(h.upper[0] == doctest::Approx(60 * deg).epsilon(1e-15));
  CHECK(h.stiffness == 500);
  CHECK(h.damping == 3);
  REQUIRE(d.body.segments[0].springs.size() == 1);
  CHECK(d.body.segments[0].springs[0].stiffness == 2);
  CHECK(d.body.segments[0].springs[0].damping == 0.5);
  CHECK(d.body.segments[0].springs[0].rest == doctest::Approx(10 * deg).epsilon(1e-15));
  const auto& b = d.body.segments[1].limits;
  CHECK(b.enabled);
  CHECK(b.max_swing == doctest::Approx(45 * deg).epsilon(1e-15));
  CHECK(b.max_twist == doctest::Approx(45 * deg).epsilon(1e-15));
  CHECK(b.min_twist == doctest::Approx(-45 * deg).epsilon(1e-15));
  CHECK_FALSE(d.body.segments[2].limits.enabled);
}

TEST_CASE(
    "MJCF: inertiafromgeom chooses between <inertial> and the geoms, and the default class may be called "
    "main") {
  const std::string body =
      "<worldbody><body><inertial pos=\"0 0 0\" mass=\"3\" diaginertia=\"1 1 1\"/>"
      "<geom size=\"0.1\" mass=\"2\"/></body></worldbody></mujoco>";
  CHECK(readMjcfString("<mujoco>" + body, "a.xml").body.segments[0].mass == 3);
  CHECK(
      readMjcfString("<mujoco><compiler inertiafromgeom=\"true\"/>" + body, "t.xml").body.segments[0].mass ==
      2);
  CHECK(
      readMjcfString("<mujoco><compiler inertiafromgeom=\"false\"/>" + body, "f.xml").body.segments[0].mass ==
      3);
  CHECK(contains(errorOf("<mujoco><compiler inertiafromgeom=\"false\"/><worldbody><body><geom "
                         "size=\"0.1\"/></body></worldbody></mujoco>"),
                 "no <inertial> and compiler inertiafromgeom=\"false\""));
  CHECK(
      readMjcfString(
          "<mujoco><default class=\"main\"><geom mass=\"4\"/></default><worldbody><body><geom size=\"0.1\"/>"
          "</body></worldbody></mujoco>",
          "main.xml")
          .body.segments[0]
          .mass == 4);
  CHECK(contains(errorOf("<mujoco><default class=\"arm\"/><worldbody/></mujoco>"), "attribute 'class'"));
}

TEST_CASE("MJCF: a scenario's model.file may be an MJCF file, and model.keyframe picks the key") {
  // chain_hinge.xml; the geoms become skins, which the amniotic fluid would brake: off here.
  const std::string file = std::string(FETALSIM_TEST_DATA) + "/mjcf/chain_hinge.xml";
  auto sc = scenarios::Scenario::fromString(
      "[model]\nfile = \"" + file +
          "\"\nkeyframe = \"start\"\n[run]\nduration = 0.2\n[solver]\nrtol = 1e-9\natol = 1e-11\n[fluid]\ndensity = 0.0\n",
      "mjcf.toml");
  auto cm = scenarios::compile(sc);
  // The engine starts from the key's state.
  const auto desc = scenarios::readMjcf(file, "start");
  dynamics::Multibody mb(desc.body);
  std::vector<double> q(mb.nq()), u(mb.nu());
  mb.initialState(q.data(), u.data());
  std::mt19937_64 rng(1);
  std::vector<double> y0(cm.engine->stateSize());
  cm.engine->initialState(rng, y0.data());
  for (std::size_t i = 0; i < q.size(); ++i) CHECK(y0[i] == q[i]);
  for (std::size_t i = 0; i < u.size(); ++i) CHECK(y0[q.size() + i] == u[i]);
  // It runs, and the passive chain keeps its energy.
  dynamics::Simulation sim(*cm.engine, cm.settings, cm.seed);
  dynamics::MemorySink sink(cm.engine->outputGroups());
  sim.start();
  sim.run(sink, "");
  std::size_t g = 0;
  while (cm.engine->outputGroups()[g].name != "energy") ++g;
  const std::size_t rows = sink.times(g).size();
  REQUIRE(rows > 1);
  // MuJoCo's energy of the key; the sample at t = 0 comes from CVODE's interpolant (rtol 1e-9).
  const std::size_t total = cm.engine->outputGroups()[g].findColumn("total");
  CHECK(sink.at(g, 0, total) == doctest::Approx(3.794027452359826).epsilon(1e-9));
  CHECK(std::abs(sink.at(g, rows - 1, total) - sink.at(g, 0, total)) < 1e-6);
  CHECK_THROWS_AS(scenarios::compile(scenarios::Scenario::fromString(
                      "[model]\nfile = \"" + file + "\"\nkeyframe = \"nope\"\n", "mjcf.toml")),
                  InputError);
}

TEST_CASE("MJCF: a mesh geom's mass properties are the closed mesh's, exactly (an octahedron by hand)") {
  // tests/data/mjcf/meshes/octahedron.obj: vertices c + (0.06, 0, 0), c + (-0.04, 0, 0),
  // c + (0, 0.05, 0), c + (0, -0.03, 0), c + (0, 0, 0.08), c + (0, 0, -0.05), c = (0.01, -0.005,
  // 0.02). Each octant is the corner tetrahedron (0, a e1, b e2, c e3) of volume abc/6, with
  // ∫x² dV = a³bc/60 and ∫xy dV = a²b²c/120 (signs by octant) about c.
  const std::string xml =
      "<mujoco><compiler meshdir=\"meshes\"/><asset><mesh file=\"octahedron.obj\" scale=\"1 1 1\"/></asset>"
      "<worldbody><body><freejoint/>"
      "<geom type=\"mesh\" mesh=\"octahedron\" density=\"1200\" pos=\"0.1 0 0\" euler=\"0 0 90\"/>"
      "</body></worldbody></mujoco>";
  std::vector<scenarios::MjcfGeom> geoms;
  const auto d = readMjcfString(xml, std::string(FETALSIM_TEST_DATA) + "/mjcf/inline.xml", {}, &geoms);
  const double ax[2] = {0.06, -0.04}, by[2] = {0.05, -0.03}, cz[2] = {0.08, -0.05};
  double V = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // ∫ r rᵀ dV about c
  for (double a : ax)
    for (double b : by)
      for (double c : cz) {
        const double v = std::abs(a * b * c) / 6;
        V += v;
        first += v * Eigen::Vector3d(a, b, c) / 4;
        const double s = v * 6;  // |abc|
        Eigen::Matrix3d m;
        m << a * a * s / 60, a * b * s / 120, a * c * s / 120, a * b * s / 120, b * b * s / 60,
            b * c * s / 120, a * c * s / 120, b * c * s / 120, c * c * s / 60;
        second += m;
      }
  const double rho = 1200, mass = rho * V;
  const Eigen::Vector3d c0(0.01, -0.005, 0.02), com_c = first / V;
  const Eigen::Matrix3d S = rho * (second - V * com_c * com_c.transpose());  // about the com
  const Eigen::Matrix3d I_G = S.trace() * Eigen::Matrix3d::Identity() - S;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const auto& s = d.body.segments.at(0);
  CHECK(s.joint == dynamics::JointType::Free);
  CHECK(s.mass == doctest::Approx(mass).epsilon(1e-13));
  CHECK((s.com - (Eigen::Vector3d(0.1, 0, 0) + R * (c0 + com_c))).norm() < 1e-15);
  CHECK((s.inertia - R * I_G * R.transpose()).norm() < 1e-13 * I_G.norm());
  REQUIRE(geoms.size() == 1);
  CHECK(geoms[0].type == scenarios::MjcfGeom::Type::Mesh);
  CHECK(geoms[0].mesh_name == "octahedron");
  CHECK(geoms[0].mesh.triangles.size() == 8);
  CHECK((geoms[0].X_BG.linear() - R).norm() < 1e-15);
  // Refusals: a missing file (named), an open mesh.
  const std::string missing =
      errorOf("<mujoco><asset><mesh name=\"m\" file=\"nope.obj\"/></asset><worldbody/></mujoco>");
  CHECK(contains(missing, "bad.xml:1: <mesh name=\"m\">: attribute 'file'"));
  CHECK(contains(missing, "nope.obj"));
  scenarios::MjcfOptions o;
  try {
    readMjcfString(
        "<mujoco><compiler meshdir=\"meshes\"/><asset><mesh "
        "file=\"open_triangle.obj\"/></asset><worldbody/></mujoco>",
        std::string(FETALSIM_TEST_DATA) + "/mjcf/open.xml", o);
    FAIL("an open mesh was accepted");
  } catch (const InputError& e) {
    CHECK(contains(e.what(), "open.xml:1: <mesh>: attribute 'file': the mesh is not a closed"));
  }
}

TEST_CASE("MJCF: geoms become each segment's skin, one region per geom, ground sites stay put, fluid brakes") {
  const std::string file = std::string(FETALSIM_TEST_DATA) + "/mjcf/chain_ball.xml";
  const auto md = scenarios::readMjcf(file);
  REQUIRE(md.skins.size() == 5);
  for (const auto& sk : md.skins) CHECK(sk.mesh.face_region.size() == sk.mesh.triangles.size());
  CHECK(md.skins[0].mesh.regions == std::vector<std::string>{"g_upper"});  // a named geom
  CHECK(md.skins[1].mesh.regions == std::vector<std::string>{"skin"});     // two unnamed geoms
  // The upper capsule (r 0.03, half-length 0.06): its skin's area within 1 % of 2πr·2h + 4πr².
  CHECK(md.skins[0].mesh.area() == doctest::Approx(2 * M_PI * 0.03 * 0.12 + 4 * M_PI * 0.03 * 0.03).epsilon(0.01));
  auto sc = scenarios::Scenario::fromString("[model]\nfile = \"" + file + "\"\n[run]\nduration = 0.3\n", "mjcf.toml");
  auto cm = scenarios::compile(sc);
  dynamics::Simulation sim(*cm.engine, cm.settings, cm.seed);
  dynamics::MemorySink sink(cm.engine->outputGroups());
  sim.start();
  sim.run(sink, "");
  std::size_t gs = 0, ge = 0;
  while (cm.engine->outputGroups()[gs].name != "sites") ++gs;
  while (cm.engine->outputGroups()[ge].name != "energy") ++ge;
  const std::size_t rows = sink.times(gs).size();
  REQUIRE(rows == 31);
  CHECK(cm.engine->outputGroups()[gs].columns[0] == "anchor.px");
  for (std::size_t r = 0; r < rows; ++r) {
    CHECK(sink.at(gs, r, 2) == 1.0);  // the ground site at (0, 0, 1)
    CHECK(sink.at(gs, r, 5) == 0.0);
  }
  // The fluid on the skins only takes energy out.
  const std::size_t total = cm.engine->outputGroups()[ge].findColumn("total");
  for (std::size_t r = 1; r < rows; ++r) CHECK(sink.at(ge, r, total) <= sink.at(ge, r - 1, total) + 1e-9);
  CHECK(sink.at(ge, rows - 1, total) < sink.at(ge, 0, total) - 1e-4);
}
