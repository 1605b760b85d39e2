// Model files: what a description builds (frames, mass properties, initial rotations, sites),
// `extends`, and every kind of bad input as an InputError naming the file, the place and the
// key. The sites output group against forward kinematics and finite differences.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include <Eigen/Geometry>

#include "tests/temp_dir.h"
#include "dynamics/memory_sink.h"
#include "dynamics/multibody.h"
#include "dynamics/simulation.h"
#include "dynamics/skin_block.h"
#include "scenarios/model_file.h"
#include "scenarios/models.h"

using namespace fetalsim;
using scenarios::InputError;
using scenarios::readModelFile;
using scenarios::readModelText;

namespace {

const std::string kModels = FETALSIM_MODEL_DIR;

std::string errorOfText(const std::string& toml) {
  try {
    readModelText(toml, "bad_model.toml", ".");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// A one-segment model with the given segment keys.
std::string oneSegment(const std::string& keys) {
  return "[[segment]]\nname = \"a\"\njoint = \"ball\"\n" + keys + "\n";
}

const char* kSegment = "mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n";

using fetalsim::testing::TempDir;

// An undamped run of 3 s of the model `text` that bounces off its limits: the limits' energy
// reaches a tenth of the total, and kinetic + limit energy is conserved to 1e-7.
void checkLimitEnergy(const std::string& text, const std::string& name) {
  TempDir dir;
  const std::string file = dir.write(name, text);
  auto sc = scenarios::Scenario::fromString("[model]\nfile = \"" + file + "\"\n", "test");
  for (const char* s : {"run.duration=3", "solver.rtol=1e-11", "solver.atol=1e-13", "output.checkpoint_interval=0",
                        "output.energy.rate=100"})
    sc.set(s);
  auto cm = scenarios::compile(sc);
  dynamics::Simulation sim(*cm.engine, cm.settings, cm.seed);
  dynamics::MemorySink sink(cm.engine->outputGroups());
  sim.start();
  sim.run(sink, "");
  const std::size_t g = cm.engine->findGroup("energy");
  const std::size_t c_total = cm.engine->outputGroups()[g].findColumn("total");
  const std::size_t c_limits = cm.engine->outputGroups()[g].findColumn("limits");
  const double E0 = sink.at(g, 0, c_total);
  double drift = 0, limit_max = 0;
  for (std::size_t r = 0; r < sink.times(g).size(); ++r) {
    drift = std::max(drift, std::abs(sink.at(g, r, c_total) - E0));
    limit_max = std::max(limit_max, sink.at(g, r, c_limits));
  }
  CHECK(limit_max > 0.1 * E0);  // the limits are hit
  CHECK(drift < 1e-7 * E0);
}

}  // namespace

TEST_CASE("model file errors name the file, the line, the table and the key") {
  // Unknown key.
  std::string e = errorOfText(oneSegment(std::string(kSegment) + "colour = \"red\""));
  CHECK(contains(e, "bad_model.toml:6"));
  CHECK(contains(e, "[[segment]] 'a'"));
  CHECK(contains(e, "'colour' is unknown"));
  // Unknown segment (a parent, a muscle's point).
  e = errorOfText(oneSegment(std::string(kSegment) + "parent = \"torso\""));
  CHECK(contains(e, "'parent' names segment 'torso', which does not exist"));
  e = errorOfText(oneSegment(kSegment) +
                  "[[muscle]]\nname = \"m\"\nf_max = 1.0\norigin = { segment = \"ground\", position = [0, 0, 0] }\n"
                  "insertion = { segment = \"b\", position = [0, 0, 1] }\n");
  CHECK(contains(e, "[[muscle]] 'm'.insertion"));
  CHECK(contains(e, "segment 'b', which does not exist"));
  // Duplicate names.
  e = errorOfText(oneSegment(kSegment) + "[[segment]]\nname = \"a\"\njoint = \"pin\"\n" + kSegment);
  CHECK(contains(e, "used by two segments"));
  e = errorOfText(oneSegment(kSegment) + "[[site]]\nname = \"s\"\nsegment = \"a\"\n[[site]]\nname = \"s\"\nsegment = \"a\"\n");
  CHECK(contains(e, "used by two sites"));
  // Out-of-range and ill-formed values.
  e = errorOfText(oneSegment("mass = -1.0\ninertia = [0.1, 0.1, 0.1]"));
  CHECK(contains(e, "bad_model.toml:4"));
  CHECK(contains(e, "'mass' = -1 is out of range"));
  e = errorOfText(oneSegment("mass = 1.0\ninertia = [1.0, 1.0, -0.5]"));
  CHECK(contains(e, "'inertia' is not positive semi-definite"));
  e = errorOfText(oneSegment("mass = 1.0\ninertia = [1.0, 1.0, 5.0]"));
  CHECK(contains(e, "triangle inequality"));
  e = errorOfText(oneSegment("mass = 1.0\ninertia = [0.1, 0.1]"));
  CHECK(contains(e, "'inertia' must be [Ixx, Iyy, Izz]"));
  e = errorOfText(oneSegment(std::string(kSegment) + "limits = { stiffness = 10.0, twist_deg = [30.0, -30.0] }"));
  CHECK(contains(e, "lower bound above its upper bound"));
  e = errorOfText(oneSegment(std::string(kSegment) + "limits = { stiffness = 10.0, euler_xyz_deg = [[-10, 10], [-95, 10], [-10, 10]] }"));
  CHECK(contains(e, "(-90, 90)"));
  // Elliptic swing limits: both other axes, bounds on both sides of 0, no twist axis's own key.
  const std::string lim = std::string(kSegment) + "limits = { stiffness = 10.0, twist_axis = \"y\", ";
  e = errorOfText(oneSegment(lim + "swing_deg = { x = [-50, 170] } }"));
  CHECK(contains(e, "limits.swing_deg"));
  CHECK(contains(e, "about z and x"));
  e = errorOfText(oneSegment(lim + "swing_deg = { x = [-50, 170], z = [-10, 20], y = [-5, 5] } }"));
  CHECK(contains(e, "key 'y' is unknown"));
  e = errorOfText(oneSegment(lim + "swing_deg = { x = [10, 170], z = [-10, 20] } }"));
  CHECK(contains(e, "key 'x' must have its lower bound below 0"));
  e = errorOfText(oneSegment(lim + "swing_deg = { x = [-50, 190], z = [-10, 20] } }"));
  CHECK(contains(e, "out of range"));
  e = errorOfText(oneSegment(lim + "swing_deg = { x = [-50, 170], z = [-10, 20] }, euler_xyz_deg = [[-1, 1], [-1, 1], [-1, 1]] }"));
  CHECK(contains(e, "cannot be combined with swing_deg, twist_deg or twist_axis"));
  e = errorOfText(oneSegment(std::string(kSegment) + "limits = { stiffness = 10.0, twist_axis = \"w\" }"));
  CHECK(contains(e, "'twist_axis' = \"w\" must be one of"));
  e = errorOfText("[[segment]]\nname = \"a\"\njoint = \"hinge\"\n");
  CHECK(contains(e, "'joint' = \"hinge\" must be one of"));
  e = errorOfText(oneSegment(std::string(kSegment) + "initial = { quat = [0, 0, 0, 0] }"));
  CHECK(contains(e, "'quat' must not be zero"));
  e = errorOfText("[model]\ngravity = [0, 0]\n" + oneSegment(kSegment));
  CHECK(contains(e, "[model]: key 'gravity' must be a list of 3 numbers"));
  CHECK(contains(errorOfText("[model]\nname = \"x\"\n"), "needs at least one [[segment]]"));
  CHECK(contains(errorOfText("[[segment]\nname = 1\n"), "bad_model.toml:1:"));  // malformed TOML
}

TEST_CASE("a muscle's via point must lie on a segment between its origin and insertion") {
  const std::string tree = "[[segment]]\nname = \"a\"\njoint = \"pin\"\nmass = 1.0\ninertia = [0.1, 0.1, 0.1]\n"
                           "[[segment]]\nname = \"b\"\nparent = \"a\"\njoint = \"pin\"\nmass = 1.0\ninertia = [0.1, 0.1, 0.1]\n"
                           "[[segment]]\nname = \"c\"\njoint = \"pin\"\nmass = 1.0\ninertia = [0.1, 0.1, 0.1]\n";
  auto muscle = [&](const std::string& via) {
    return tree + "[[muscle]]\nname = \"m\"\nf_max = 10.0\norigin = { segment = \"ground\", position = [0, 0, 0] }\n" + via +
           "insertion = { segment = \"b\", position = [0, 0, 1] }\n";
  };
  CHECK(errorOfText(muscle("via = [{ segment = \"a\", position = [0, 0, 0.5] }]\n")).empty());
  CHECK(contains(errorOfText(muscle("via = [{ segment = \"c\", position = [0, 0, 0.5] }]\n")),
                 "not on the path from the origin's segment"));
  CHECK(contains(errorOfText(tree + "[[muscle]]\nname = \"m\"\nf_max = 10.0\norigin = { segment = \"b\", position = [0, 0, 0] }\n"
                                    "insertion = { segment = \"b\", position = [0, 0, 1] }\n"),
                 "would cross no joint"));
}

TEST_CASE("extends lays a file over its base: tables by key, named entries by name") {
  TempDir dir;
  dir.write("base.toml", "[model]\nname = \"base\"\ngravity = [0, 0, -9.81]\n" + oneSegment(kSegment) +
                             "[[site]]\nname = \"tip\"\nsegment = \"a\"\nposition = [0, 0, 1]\n");
  const std::string child = dir.write("child.toml", "extends = \"base.toml\"\n[model]\nname = \"child\"\n"
                                                    "[[segment]]\nname = \"a\"\nmass = 2.0\n"
                                                    "[[site]]\nname = \"mid\"\nsegment = \"a\"\nposition = [0, 0, 0.5]\n");
  const auto md = readModelFile(child);
  CHECK(md.name == "child");
  CHECK(md.body.gravity.z() == -9.81);
  REQUIRE(md.body.segments.size() == 1);
  CHECK(md.body.segments[0].mass == 2.0);               // changed by the child
  CHECK(md.body.segments[0].inertia(0, 0) == 0.1);      // kept from the base
  REQUIRE(md.sites.size() == 2);
  CHECK(md.sites[0].name == "tip");
  CHECK(md.sites[1].name == "mid");
  // A child's error names the child's file and line.
  const std::string bad = dir.write("bad.toml", "extends = \"base.toml\"\n[[segment]]\nname = \"a\"\nmas = 2.0\n");
  try {
    readModelFile(bad);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(contains(e.what(), "bad.toml:4"));
    CHECK(contains(e.what(), "'mas' is unknown"));
  }
  dir.write("loop_a.toml", "extends = \"loop_b.toml\"\n");
  const std::string loop = dir.write("loop_b.toml", "extends = \"loop_a.toml\"\n");
  CHECK_THROWS_WITH_AS(readModelFile(loop), doctest::Contains("'extends' forms a loop"), InputError);
  CHECK_THROWS_WITH_AS(readModelFile((dir.path / "missing.toml").string()), doctest::Contains("cannot open the model file"),
                       InputError);
}

TEST_CASE("a user's chain: given masses, inertias and initial rotations build that tree") {
  const auto md = readModelFile(kModels + "/validation/chain_free.toml");
  REQUIRE(md.body.segments.size() == 5);
  for (const auto& s : md.body.segments) {
    CHECK(s.mass == 0.1);
    CHECK(s.inertia(0, 0) == doctest::Approx(0.1 * (3 * 0.01 * 0.01 + 0.1 * 0.1) / 12).epsilon(1e-15));
    CHECK(s.inertia(2, 2) == doctest::Approx(0.1 * 0.01 * 0.01 / 2).epsilon(1e-15));
  }
  // The initial quaternions are those of the files' axis-angle rotations.
  dynamics::Multibody mb(md.body);
  std::vector<double> q(mb.nq()), u(mb.nu());
  mb.initialState(q.data(), u.data());
  const double tilts[5] = {20, 35, 15, 40, 25}, azimuths[5] = {30, 110, 200, 290, 45};
  Eigen::Matrix3d R_W = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  for (int i = 0; i < 5; ++i) {
    CAPTURE(i);
    const double az = azimuths[i] * M_PI / 180;
    const Eigen::Vector3d axis = Eigen::Vector3d(std::round(std::cos(az) * 1e6) / 1e6, std::round(std::sin(az) * 1e6) / 1e6, 0).normalized();
    const Eigen::Quaterniond expect(Eigen::AngleAxisd(tilts[i] * M_PI / 180, axis));
    const Eigen::Quaterniond got(q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]);
    CHECK(std::abs(std::abs(got.dot(expect)) - 1.0) < 1e-14);
    if (i > 0) p_W += R_W * Eigen::Vector3d(0, 0, -0.1);
    R_W = R_W * expect.toRotationMatrix();
  }
  const Eigen::Vector3d end_W = p_W + R_W * Eigen::Vector3d(0, 0, -0.1);
  // The end site's sampled position is that forward kinematics.
  auto sc = scenarios::Scenario::fromString("[model]\nfile = \"" + kModels + "/validation/chain_free.toml\"\n", "test");
  sc.set("run.duration=0.2");
  sc.set("output.sites.rate=2000");
  sc.set("solver.rtol=1e-11");
  sc.set("solver.atol=1e-13");
  sc.set("output.checkpoint_interval=0");
  auto cm = scenarios::compile(sc);
  dynamics::Simulation sim(*cm.engine, cm.settings, cm.seed);
  dynamics::MemorySink sink(cm.engine->outputGroups());
  sim.start();
  sim.run(sink, "");
  const std::size_t g = cm.engine->findGroup("sites");
  REQUIRE(cm.engine->outputGroups()[g].columns.size() == 9);
  CHECK(cm.engine->outputGroups()[g].columns[0] == "end.px");
  for (int k = 0; k < 3; ++k) CHECK(sink.at(g, 0, static_cast<std::size_t>(k)) == doctest::Approx(end_W[k]).epsilon(1e-14));
  // Velocity and acceleration against central differences of the samples: the differences'
  // error is h²/6·|d³/dt³| (second order), so halving h (1 ms → 0.5 ms) must cut it about 4×;
  // a wrong velocity or acceleration would leave an error that does not fall.
  const std::size_t n = sink.times(g).size();
  REQUIRE(n == 401);
  auto worst = [&](std::size_t stride, std::size_t col) {
    const double h = 0.5e-3 * static_cast<double>(stride);
    double err = 0, scale = 0;
    for (std::size_t r = 2; r + 2 < n; r += 2)
      for (std::size_t k = 0; k < 3; ++k) {
        const double d = (sink.at(g, r + stride, col + k) - sink.at(g, r - stride, col + k)) / (2 * h);
        err = std::max(err, std::abs(d - sink.at(g, r, col + 3 + k)));
        scale = std::max(scale, std::abs(sink.at(g, r, col + 3 + k)));
      }
    return std::make_pair(err, scale);
  };
  for (std::size_t col : {0, 3}) {  // position → velocity, velocity → acceleration
    CAPTURE(col);
    const auto coarse = worst(2, col), fine = worst(1, col);
    CHECK(coarse.second > 0.1);
    CHECK(fine.first < 1e-3 * fine.second);
    CHECK(coarse.first / fine.first == doctest::Approx(4.0).epsilon(0.1));
  }
}

TEST_CASE("elliptic swing-twist limits of a ball joint from a model file: what they read, energy is conserved") {
  // A segment along y twisted about y, swung past the bounds about z and x; undamped, it
  // bounces off them with kinetic + limit energy conserved.
  const std::string text = oneSegment("mass = 1.0\ncom = [0.0, 0.3, 0.0]\ninertia = [0.03, 0.01, 0.02]\n"
                                      "initial = { euler_xyz_deg = [40.0, 70.0, -10.0], speeds = [0.3, -0.4, 0.5] }\n"
                                      "limits = { stiffness = 30.0, damping = 0.0, twist_axis = \"y\", twist_deg = [-60, 60], "
                                      "swing_deg = { z = [-15, 30], x = [-10, 20] } }");
  const auto md = readModelText(text, "swing.toml", ".");
  const dynamics::JointLimits& L = md.body.segments[0].limits;
  CHECK(L.elliptic_swing);
  CHECK(L.twist_axis == 1);
  const double deg = M_PI / 180;
  CHECK(L.swing_lower[0] == doctest::Approx(-15 * deg));  // about z (the axis after y)
  CHECK(L.swing_upper[1] == doctest::Approx(20 * deg));   // about x
  CHECK(L.max_twist == doctest::Approx(60 * deg));
  checkLimitEnergy(text, "swing.toml");
}

TEST_CASE("Euler-angle limits of a ball joint: the force is the potential's gradient, energy is conserved") {
  // One segment on a ball joint with tight x-y-z limits, rotated past all three.
  const std::string text = oneSegment("mass = 1.0\ncom = [0.0, 0.0, 0.3]\ninertia = [0.02, 0.03, 0.01]\n"
                                      "initial = { euler_xyz_deg = [25.0, -20.0, 40.0], speeds = [0.3, -0.2, 0.5] }\n"
                                      "limits = { stiffness = 30.0, damping = 0.0, euler_xyz_deg = [[-10, 10], [-15, 30], [-20, 20]] }");
  const auto md = readModelText(text, "euler.toml", ".");
  dynamics::Multibody mb(md.body);
  std::vector<double> q(mb.nq()), u(mb.nu(), 0.0);
  mb.initialState(q.data(), u.data());
  dynamics::ForceBuffer fb("limits", mb.nu(), mb.segments());
  mb.limitForces(q.data(), u.data(), fb);
  // Generalized force τ (in F) against −dV/dθ for small rotations dθ about each axis of F.
  for (int k = 0; k < 3; ++k) {
    CAPTURE(k);
    const double h = 1e-6;
    auto rotated = [&](double s) {
      const Eigen::Quaterniond q0(q[0], q[1], q[2], q[3]);
      const Eigen::Quaterniond q1 = Eigen::Quaterniond(Eigen::AngleAxisd(s, Eigen::Vector3d::Unit(k))) * q0;
      std::vector<double> v = {q1.w(), q1.x(), q1.y(), q1.z()};
      return mb.limitPotential(v.data());
    };
    const double dVdtheta = (rotated(h) - rotated(-h)) / (2 * h);
    CHECK(std::abs(fb.mobility[static_cast<std::size_t>(k)]) > 0.01);
    CHECK(fb.mobility[static_cast<std::size_t>(k)] == doctest::Approx(-dVdtheta).epsilon(1e-6));
  }
  // Undamped limits conserve kinetic + limit energy over a run that bounces off them.
  checkLimitEnergy(text, "euler.toml");
}

TEST_CASE("the one-joint model from its files: 12 muscles, 109 points, the skin regions") {
  for (const char* layout : {"uniform", "uneven"}) {
    CAPTURE(layout);
    const auto md = readModelFile(kModels + "/simple/" + layout + ".toml");
    CHECK(md.muscles.size() == 12);
    CHECK(md.tactile.size() == 109);
    int top = 0;
    for (const auto& t : md.tactile) top += t.region == "top" ? 1 : 0;
    CHECK(top == 49);
    REQUIRE(md.skins.size() == 1);
    CHECK(md.skins[0].mesh.regions == std::vector<std::string>{"side", "top"});
    CHECK(md.uterus.enabled);
    CHECK(md.uterus.radius == 0.065);
  }
  const auto het = readModelFile(kModels + "/simple/heterogeneous_uneven.toml");
  for (std::size_t j = 0; j < het.muscles.size(); ++j) CHECK(het.muscles[j].l0 == (j % 4 == 0 ? 0.07 : 0.0));
}

TEST_CASE("a skin's physics table gives the forces their own mesh, and the tactile points stay where they were") {
  TempDir dir;
  // The one-joint model's former skin (24 x 6 x 4 facets) as its physics skin: the uneven
  // layout's 109 points then share 81 of its faces, which is no longer refused (each point
  // reads the pressure at its own position).
  const std::string coarse = dir.write("coarse.toml", "extends = \"" + kModels + "/simple/uneven.toml\"\n"
                                                      "[[skin]]\nsegment = \"upper\"\nphysics = { around = 24, along = 6, rings = 4 }\n");
  auto compileModel = [](const std::string& file) {
    auto sc = scenarios::Scenario::fromString("[model]\nfile = \"" + file + "\"\n", "test");
    return scenarios::compile(sc);
  };
  auto skinOf = [](const scenarios::CompiledModel& cm) -> const dynamics::SkinBlock& {
    for (std::size_t i = 0; i < cm.engine->numBlocks(); ++i)
      if (auto* s = dynamic_cast<const dynamics::SkinBlock*>(&cm.engine->block(i))) return *s;
    throw std::runtime_error("no skin block");
  };
  const auto fine = compileModel(kModels + "/simple/uneven.toml"), cm = compileModel(coarse);
  CHECK(skinOf(fine).faces() == 2 * 48 * 6 + 48 * (2 * 6 - 1));  // side, then the top disc (one triangle per sector at the centre)
  CHECK(skinOf(cm).faces() == 2 * 24 * 6 + 24 * (2 * 4 - 1));
  // The points, their normals and the drawn skin are the skin's, not the physics skin's.
  for (const char* table : {"tactile_points", "skin_vertices", "skin_faces"}) {
    CAPTURE(table);
    auto find = [&](const scenarios::CompiledModel& m) {
      for (const auto& st : m.statics)
        if (st.name == table) return st.data;
      throw std::runtime_error("no table");
    };
    CHECK(find(cm) == find(fine));
  }
  const auto& pa = skinOf(cm).params().parts.at(0).points;
  const auto& pb = skinOf(fine).params().parts.at(0).points;
  REQUIRE(pa.size() == 109);
  for (std::size_t k = 0; k < pa.size(); ++k) {
    CHECK(pa[k].position == pb[k].position);
    CHECK(pa[k].normal == pb[k].normal);
  }
  // Keys: the shape's resolution keys only, at least one; the usual ranges.
  auto variant = [&](const std::string& phys) {
    return dir.write("v.toml", "extends = \"" + kModels + "/simple/uneven.toml\"\n[[skin]]\nsegment = \"upper\"\nphysics = " +
                                   phys + "\n");
  };
  CHECK_THROWS_WITH_AS(compileModel(variant("{ divisions = 3 }")), doctest::Contains("physics"), InputError);
  CHECK_THROWS_WITH_AS(compileModel(variant("{ divisions = 3 }")), doctest::Contains("around, along, rings"), InputError);
  CHECK_THROWS_WITH_AS(compileModel(variant("{ }")), doctest::Contains("around, along, rings"), InputError);
  CHECK_THROWS_WITH_AS(compileModel(variant("{ around = 2 }")), doctest::Contains("around"), InputError);
  CHECK_THROWS_WITH_AS(compileModel(variant("3")), doctest::Contains("must be a table"), InputError);
  // The self-contact's fine surface mesh is built only for a model with [self_contact] on.
  {
    const std::string base = "[model]\nname = \"b\"\n[[segment]]\nname = \"a\"\njoint = \"free\"\nmass = 0.01\ninertia = [1e-6, 1e-6, 1e-6]\n"
                             "[[skin]]\nsegment = \"a\"\nshape = \"ellipsoid\"\nsemi_axes = [0.01, 0.01, 0.01]\n";
    CHECK(readModelText(base, "m.toml", ".").skins.at(0).surface.triangles.empty());
    CHECK(!readModelText(base + "[self_contact]\n", "m.toml", ".").skins.at(0).surface.triangles.empty());
    CHECK(readModelText(base + "[self_contact]\nenabled = false\n", "m.toml", ".").skins.at(0).surface.triangles.empty());
  }
  // The fluid's own mesh (default: the physics skin's).
  CHECK(skinOf(cm).fluidFaces() == skinOf(cm).faces());
  const std::string fluid = dir.write("fluid.toml", "extends = \"" + kModels + "/simple/uneven.toml\"\n[[skin]]\nsegment = \"upper\"\n"
                                                    "physics = { around = 24, along = 6, rings = 4 }\nfluid = { around = 12, along = 3, rings = 2 }\n");
  const auto cf = compileModel(fluid);
  CHECK(skinOf(cf).faces() == 2 * 24 * 6 + 24 * (2 * 4 - 1));
  CHECK(skinOf(cf).fluidFaces() == 2 * 12 * 3 + 12 * (2 * 2 - 1));
  CHECK_THROWS_WITH_AS(compileModel(dir.write("f2.toml", "extends = \"" + kModels + "/simple/uneven.toml\"\n[[skin]]\nsegment = \"upper\"\nfluid = { cap_rings = 3 }\n")),
                       doctest::Contains("fluid skin's around, along, rings"), InputError);
}

TEST_CASE("skins from shapes and mesh files, mass from the skin, tactile points placed by rule") {
  TempDir dir;
  // A capsule arm whose mass properties come from its closed skin at 1000 kg/m³, and a hand
  // whose skin is an OBJ file with two groups (regions), with points placed by count.
  dir.write("hand.obj",
            "v -0.01 -0.01 -0.01\nv 0.01 -0.01 -0.01\nv 0.01 0.01 -0.01\nv -0.01 0.01 -0.01\n"
            "v -0.01 -0.01 0.01\nv 0.01 -0.01 0.01\nv 0.01 0.01 0.01\nv -0.01 0.01 0.01\n"
            "g palm\nf 1 4 3 2\nf 5 6 7 8\ng back\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n");
  const std::string file = dir.write(
      "arm.toml",
      "[[segment]]\nname = \"arm\"\njoint = \"ball\"\nsolid = { shape = \"skin\", density = 1000.0 }\n"
      "[[segment]]\nname = \"hand\"\nparent = \"arm\"\njoint = \"pin\"\njoint_frame = { position = [0.0, 0.0, 0.1] }\n"
      "solid = { shape = \"skin\", mass = 0.008 }\n"
      "[[skin]]\nsegment = \"arm\"\nshape = \"capsule\"\nradius = 0.01\nlength = 0.08\naround = 64\nalong = 8\ncap_rings = 16\n"
      "position = [0.0, 0.0, 0.05]\nregion = \"forearm\"\n"
      "[[skin]]\nsegment = \"hand\"\nshape = \"mesh\"\nfile = \"hand.obj\"\n"
      "[tactile]\nrule = [{ segment = \"hand\", counts = { palm = 5, back = 3 }, seed = 7 },\n"
      "        { segment = \"arm\", per_cm2 = { forearm = 0.5 } }]\n");
  const auto md = readModelFile(file);
  const auto& arm = md.body.segments[0];
  // The capsule's volume is π r² l + 4/3 π r³; its mesh is within 1 % at this resolution.
  const double V = M_PI * 0.01 * 0.01 * 0.08 + 4.0 / 3.0 * M_PI * 1e-6;
  CHECK(arm.mass == doctest::Approx(1000 * V).epsilon(0.01));
  CHECK(arm.com.z() == doctest::Approx(0.05).epsilon(1e-9));
  CHECK(std::abs(arm.com.x()) < 1e-12);
  const auto& hand = md.body.segments[1];
  CHECK(hand.mass == doctest::Approx(0.008).epsilon(1e-12));
  CHECK(hand.inertia(0, 0) == doctest::Approx(0.008 * (0.02 * 0.02 + 0.02 * 0.02) / 12).epsilon(1e-9));  // a cube
  REQUIRE(md.skins.size() == 2);
  CHECK(md.skins[1].mesh.regions == std::vector<std::string>{"palm", "back"});
  CHECK(md.skins[1].mesh.triangles.size() == 12);
  int palm = 0, back = 0, forearm = 0;
  for (const auto& t : md.tactile) {
    palm += t.region == "palm";
    back += t.region == "back";
    forearm += t.region == "forearm";
  }
  CHECK(palm == 5);
  CHECK(back == 3);
  // The capsule's area is 2π r l + 4π r²: 0.5 points per cm² gives round(0.5 · 62.8) = 31.
  CHECK(forearm == doctest::Approx(0.5 * (2 * M_PI * 1.0 * 8.0 + 4 * M_PI * 1.0)).epsilon(0.03));
  // Deterministic: the same file gives the same points, bit for bit.
  const auto again = readModelFile(file);
  REQUIRE(again.tactile.size() == md.tactile.size());
  for (std::size_t k = 0; k < md.tactile.size(); ++k) CHECK(again.tactile[k].position == md.tactile[k].position);
  // A missing or malformed mesh names the model file, the table and the mesh file.
  const std::string missing = dir.write("missing.toml", "[[segment]]\nname = \"a\"\njoint = \"ball\"\nmass = 1.0\n"
                                                        "inertia = [0.1, 0.1, 0.1]\n[[skin]]\nsegment = \"a\"\nshape = \"mesh\"\nfile = \"nope.stl\"\n");
  CHECK_THROWS_WITH_AS(readModelFile(missing), doctest::Contains("missing.toml:9: [[skin]]: key 'file' cannot be used"), InputError);
  dir.write("bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n");
  const std::string malformed = dir.write("malformed.toml", "[[segment]]\nname = \"a\"\njoint = \"ball\"\nmass = 1.0\n"
                                                            "inertia = [0.1, 0.1, 0.1]\n[[skin]]\nsegment = \"a\"\nshape = \"mesh\"\nfile = \"bad.obj\"\n");
  CHECK_THROWS_WITH_AS(readModelFile(malformed), doctest::Contains("bad.obj:3"), InputError);
  // A mass from an open skin is refused.
  const std::string open = dir.write("open.toml", "[[segment]]\nname = \"a\"\njoint = \"ball\"\nsolid = { shape = \"skin\", density = 1.0 }\n"
                                                  "[[skin]]\nsegment = \"a\"\nshape = \"cylinder\"\nradius = 0.01\nlength = 0.1\n");
  CHECK_THROWS_WITH_AS(readModelFile(open), doctest::Contains("needs a closed skin"), InputError);
}

TEST_CASE("skins loaded from STL and OBJ files (tests/data/meshes) into segments, regions by rules and groups") {
  // A cube from ASCII STL (one region, split by rules on the face centroids and normals) and
  // an octahedron from OBJ (one `o` name: its label, then rules over it).
  const std::string text =
      "[[segment]]\nname = \"box\"\njoint = \"ball\"\nsolid = { shape = \"skin\", density = 1000.0 }\n"
      "[[segment]]\nname = \"oct\"\nparent = \"box\"\njoint = \"pin\"\nsolid = { shape = \"skin\", mass = 0.01 }\n"
      "[[skin]]\nsegment = \"box\"\nshape = \"mesh\"\nfile = \"meshes/cube.stl\"\nregion = \"side\"\n"
      "position = [0.0, 0.0, 0.5]\nregions = [{ name = \"top\", nz_above = 0.5 }, { name = \"front\", y_above = 0.009 }]\n"
      "[[skin]]\nsegment = \"oct\"\nshape = \"mesh\"\nfile = \"../data/mjcf/meshes/octahedron.obj\"\nscale = 2.0\n"
      "regions = [{ name = \"upper\", z_above = 0.08 }]\n";
  const auto md = readModelText(text, "meshes.toml", FETALSIM_TEST_DATA);
  REQUIRE(md.skins.size() == 2);
  const auto& cube = md.skins[0].mesh;
  CHECK(cube.triangles.size() == 12);
  CHECK(cube.regions == std::vector<std::string>{"side", "top", "front"});
  std::vector<int> n(3, 0);
  for (int r : cube.face_region) ++n[static_cast<std::size_t>(r)];
  CHECK(n == std::vector<int>{8, 2, 2});
  // The rules saw the mesh's own frame (before `position`): the top faces lie at z = 0.51 now.
  for (std::size_t f = 0; f < cube.faces.size(); ++f)
    if (cube.face_region[f] == 1) CHECK(cube.faces[f].centroid.z() == doctest::Approx(0.51));
  CHECK(md.body.segments[0].mass == doctest::Approx(1000 * 8e-6).epsilon(1e-12));
  CHECK(md.body.segments[0].com.z() == doctest::Approx(0.5).epsilon(1e-12));
  // The OBJ's `o` name labels its faces; the rule tests the scaled coordinates (the top
  // vertex at z = 0.2, the others at z = 0.04 and -0.06: only the four upper faces match).
  const auto& oct = md.skins[1].mesh;
  CHECK(oct.regions == std::vector<std::string>{"octahedron", "upper"});
  int upper = 0;
  for (int r : oct.face_region) upper += r == 1;
  CHECK(upper == 4);
  CHECK(md.body.segments[1].mass == doctest::Approx(0.01));
}

TEST_CASE("region rules: first match wins, the default keeps the rest, bad rules are refused") {
  const std::string seg = "[[segment]]\nname = \"a\"\njoint = \"ball\"\nmass = 1.0\ninertia = [0.1, 0.1, 0.1]\n"
                          "[[skin]]\nsegment = \"a\"\nshape = \"ellipsoid\"\nsemi_axes = [0.02, 0.03, 0.025]\naround = 32\nalong = 16\n"
                          "region = \"scalp\"\n";
  {
    const auto md = readModelText(seg + "regions = [{ name = \"face\", y_above = 0.0099, z_below = 0.00957 },"
                                        " { name = \"front\", y_above = 0.0 }]\n",
                                  "ok.toml", ".");
    const auto& m = md.skins[0].mesh;
    CHECK(m.regions == std::vector<std::string>{"scalp", "face", "front"});
    for (std::size_t f = 0; f < m.faces.size(); ++f) {
      const auto& c = m.faces[f].centroid;
      const int want = (c.y() > 0.0099 && c.z() < 0.00957) ? 1 : c.y() > 0 ? 2 : 0;
      CHECK(m.face_region[f] == want);
    }
  }
  {  // every face taken by rules: the skin's own region, left without faces, is dropped
    const auto md = readModelText(seg + "regions = [{ name = \"front\", y_above = 0.0 }, { name = \"back\", y_below = 0.0 }]\n", "ok.toml", ".");
    CHECK(md.skins[0].mesh.regions == std::vector<std::string>{"front", "back"});
  }
  CHECK(contains(errorOfText(seg + "regions = [{ name = \"face\", y_above = 0.1 }]\n"), "matches no face"));
  CHECK(contains(errorOfText(seg + "regions = [{ name = \"face\" }]\n"), "needs at least one test"));
  CHECK(contains(errorOfText(seg + "regions = [{ name = \"back of hand\", y_above = 0.0 }]\n"), "must be an identifier"));
  CHECK(contains(errorOfText(seg + "regions = [{ name = \"face\", y_above = 0.0, w_above = 0.0 }]\n"), "key 'w_above' is unknown"));
  CHECK(contains(errorOfText(seg + "regions = [{ name = \"face\", ny_above = 2.0 }]\n"), "key 'ny_above'"));
  CHECK(contains(errorOfText(seg + "regions = []\n"), "must be a non-empty list"));
}

TEST_CASE("tactile rules: a segment total by area/TPD^2 and a body-wide uniform total, exact counts") {
  const std::string body =
      "[[segment]]\nname = \"a\"\njoint = \"ball\"\nmass = 1.0\ninertia = [0.1, 0.1, 0.1]\n"
      "[[segment]]\nname = \"b\"\nparent = \"a\"\njoint = \"ball\"\nmass = 1.0\ninertia = [0.1, 0.1, 0.1]\n"
      "[[skin]]\nsegment = \"a\"\nshape = \"ellipsoid\"\nsemi_axes = [0.02, 0.03, 0.025]\naround = 96\nalong = 48\n"
      "region = \"back\"\nregions = [{ name = \"front\", y_above = 0.0 }]\n"
      "[[skin]]\nsegment = \"b\"\nshape = \"capsule\"\nradius = 0.01\nlength = 0.03\naround = 48\nalong = 12\ncap_rings = 12\nregion = \"arm\"\n";
  {
    const auto md = readModelText(body + "[tactile]\nrule = [{ segment = \"a\", total = 101, tpd_mm = { front = 10.0, back = 20.0 } }]\n", "t.toml", ".");
    int front = 0, back = 0;
    for (const auto& t : md.tactile) (t.region == "front" ? front : back)++;
    // The halves have equal areas: weights 1/100 and 1/400, quotas 80.8 and 20.2.
    CHECK(front == 81);
    CHECK(back == 20);
  }
  {
    const auto md = readModelText(body + "[tactile]\nrule = [{ total = 57, seed = 3 }]\n", "u.toml", ".");
    CHECK(md.tactile.size() == 57);
    const double area_a = md.skins[0].mesh.area(), area_b = md.skins[1].mesh.area();
    int on_a = 0;
    for (const auto& t : md.tactile) on_a += t.segment == 0;
    CHECK(std::abs(on_a - 57 * area_a / (area_a + area_b)) <= 1.0);
  }
  CHECK(contains(errorOfText(body + "[tactile]\nrule = [{ segment = \"a\", total = 10, tpd_mm = { front = 10.0 } }]\n"),
                 "has no value for region 'back'"));
  CHECK(contains(errorOfText(body + "[tactile]\nrule = [{ segment = \"a\", total = 10, tpd_mm = { front = 1.0, back = 1.0, side = 2.0 } }]\n"),
                 "names region 'side'"));
  CHECK(contains(errorOfText(body + "[tactile]\nrule = [{ segment = \"a\", total = 10, counts = { front = 1 } }]\n"), "needs exactly one of"));
  CHECK(contains(errorOfText(body + "[tactile]\nrule = [{ total = 10, tpd_mm = { front = 1.0 } }]\n"), "without a segment takes only total"));
  CHECK(contains(errorOfText(body + "[tactile]\nrule = [{ segment = \"a\", tpd_mm = { front = 1.0, back = 1.0 } }]\n"), "'total' is required"));
}

TEST_CASE("joint springs: a ball's rotational spring and rest = initial, read from the file, bad entries refused") {
  const std::string seg = std::string(kSegment) + "initial = { axis_angle_deg = [0.0, 0.0, 1.0, 30.0] }\n";
  // A ball spring at the initial rotation, with damping.
  auto md = readModelText(oneSegment(seg + "spring = [{ stiffness = 0.2, damping = 0.01, rest = \"initial\" }]"),
                          "m.toml", ".");
  REQUIRE(md.body.segments[0].ball_springs.size() == 1);
  const dynamics::BallSpring& bs = md.body.segments[0].ball_springs[0];
  CHECK(bs.stiffness == 0.2);
  CHECK(bs.damping == 0.01);
  const Eigen::Quaterniond z30(Eigen::AngleAxisd(30 * M_PI / 180, Eigen::Vector3d::UnitZ()));
  CHECK(std::abs(std::abs(bs.rest.dot(z30)) - 1) < 1e-14);
  // At the initial rotation it pulls nothing; a rest given as a rotation does.
  dynamics::Multibody mb(md.body);
  CHECK(contains(mb.summary(), "; springs on 1 joint, k 0.2 N·m/rad"));
  std::vector<double> q(mb.nq()), u(mb.nu(), 0.0);
  mb.initialState(q.data(), u.data());
  dynamics::ForceBuffer f("springs", 3, 1);
  mb.springForces(q.data(), u.data(), f);
  for (int k = 0; k < 3; ++k) CHECK(std::abs(f.mobility[k]) < 1e-15);
  md = readModelText(oneSegment(seg + "spring = [{ stiffness = 0.2, rest = { axis_angle_deg = [0.0, 0.0, 1.0, 10.0] } }]"),
                     "m.toml", ".");
  dynamics::Multibody mb2(md.body);
  f.clear();
  mb2.springForces(q.data(), u.data(), f);
  // 20° past its rest about z: τ_z = −k·20° exactly (a torsion spring about a fixed axis).
  CHECK(f.mobility[2] == doctest::Approx(-0.2 * 20 * M_PI / 180).epsilon(1e-12));
  // A pin spring at its initial angle.
  const std::string pin = "[[segment]]\nname = \"p\"\njoint = \"pin\"\n" + std::string(kSegment) +
                          "initial = { angles_deg = [12.0] }\nspring = [{ coordinate = 0, stiffness = 1.0, rest = \"initial\" }]\n";
  md = readModelText(pin, "m.toml", ".");
  CHECK(md.body.segments[0].springs[0].rest == doctest::Approx(12 * M_PI / 180).epsilon(1e-15));
  // Refused, each naming the key.
  CHECK(contains(errorOfText(oneSegment(seg + "spring = [{ stiffness = 1.0, coordinate = 0 }]")), "'coordinate'"));
  CHECK(contains(errorOfText(oneSegment(seg + "spring = [{ stiffness = 1.0, rest_deg = 5.0 }]")), "'rest_deg'"));
  CHECK(contains(errorOfText(oneSegment(seg + "spring = [{ stiffness = 1.0 }, { stiffness = 2.0 }]")), "one spring"));
  CHECK(contains(errorOfText(oneSegment(seg + "spring = [{ stiffness = 1.0, rest = \"start\" }]")), "'rest'"));
  CHECK(contains(errorOfText(oneSegment(seg + "spring = [{ stiffness = -1.0 }]")), "'stiffness'"));
  const std::string pin_rotation_rest = "[[segment]]\nname = \"p\"\njoint = \"pin\"\n" + std::string(kSegment) +
                                        "spring = [{ coordinate = 0, rest = { axis_angle_deg = [0.0, 0.0, 1.0, 1.0] } }]\n";
  CHECK(contains(errorOfText(pin_rotation_rest), "'rest'"));
}
