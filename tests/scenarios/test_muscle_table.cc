// The fetus's muscle table (models/fetus/muscles.toml, written by tools/opensim_muscles.py from
// adult OpenSim models; docs/muscle_table/): MODEL.md §4.5's 198 muscles in its groups, the
// mirrored sides alike, every attachment inside its segment's skin, and the moment arms' signs
// against the adult models' (an independent source: models/fetus/opensim/adult_moment_arms.csv).
#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "contact/mesh_query.h"
#include "dynamics/kinematics.h"
#include "dynamics/multibody.h"
#include "scenarios/model_file.h"
#include "scenarios/muscle_geometry.h"
#include "scenarios/models.h"
#include "scenarios/scenario.h"
#include "dynamics/muscle_bank_block.h"
#include "dynamics/simulation.h"

using namespace fetalsim;

namespace {
const std::string kFetus = std::string(FETALSIM_MODEL_DIR) + "/fetus/";

int segmentIndex(const scenarios::ModelDescription& md, const std::string& name) {
  for (std::size_t i = 0; i < md.body.segments.size(); ++i)
    if (md.body.segments[i].name == name) return static_cast<int>(i);
  return -1;
}
// models/fetus/opensim/adult_moment_arms.csv: per (muscle, joint's child segment) the adult
// moment-arm vector in our axes.
struct AdultArm {
  std::string muscle, child;
  Eigen::Vector3d arm;
};
std::vector<AdultArm> adultArms() {
  std::ifstream in(kFetus + "opensim/adult_moment_arms.csv");
  REQUIRE(in.good());
  std::vector<AdultArm> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("muscle,", 0) == 0) continue;
    std::stringstream ss(line);
    std::string name, child, cell;
    std::getline(ss, name, ',');
    std::getline(ss, child, ',');
    Eigen::Vector3d adult;
    for (int k = 0; k < 3; ++k) {
      std::getline(ss, cell, ',');
      adult[k] = std::stod(cell);
    }
    out.push_back({name, child, adult});
  }
  return out;
}
}  // namespace

TEST_CASE("muscle table: MODEL.md §4.5's 198 muscles, 99 per side in its nine groups, both presets") {
  const scenarios::ModelDescription md = scenarios::readModelFile(kFetus + "alive_tpd.toml");
  REQUIRE(md.muscles.size() == 198);
  std::map<std::string, int> right, left;
  for (const auto& m : md.muscles) {
    CHECK(m.f_max > 0);
    (m.side == "right" ? right : left)[m.group] += 1;
    CHECK(m.side != "none");
  }
  const std::map<std::string, int> groups = {{"neck", 11}, {"trunk", 9}, {"shoulder_girdle", 10},
                                             {"glenohumeral", 12}, {"elbow_forearm", 11}, {"wrist", 6},
                                             {"hip", 20}, {"knee", 9}, {"ankle", 11}};
  CHECK(right == groups);
  CHECK(left == groups);
  // The gw20 preset: the same paths, the PCSA of its own (lighter) segments, by name.
  const std::string gw20 = (std::filesystem::temp_directory_path() / "fetalsim_gw20_muscles.toml").string();
  std::ofstream(gw20) << "extends = \"" << kFetus << "gw20.toml\"\ninclude = [\"" << kFetus << "muscles.toml\", \"" << kFetus
                      << "muscles_gw20.toml\"]\n";
  const scenarios::ModelDescription mg = scenarios::readModelFile(gw20);
  std::filesystem::remove(gw20);
  REQUIRE(mg.muscles.size() == 198);
  for (std::size_t j = 0; j < 198; ++j) {
    CHECK(mg.muscles[j].name == md.muscles[j].name);
    CHECK(mg.muscles[j].path.back().position == md.muscles[j].path.back().position);
    CHECK(mg.muscles[j].f_max < md.muscles[j].f_max);
  }
}

TEST_CASE("muscle table: the sides alike in the symmetric initial posture, every attachment inside its skin") {
  const scenarios::ModelDescription md = scenarios::readModelFile(kFetus + "alive_tpd.toml");
  const dynamics::Multibody mb(md.body);
  std::vector<double> q(mb.nq()), u(mb.nu());
  mb.initialState(q.data(), u.data());
  const std::vector<double> L = scenarios::musclePathLengths(md, mb, q);
  for (std::size_t j = 0; j + 1 < md.muscles.size(); j += 2) {
    REQUIRE(md.muscles[j + 1].side == "left");
    INFO(md.muscles[j].name);
    CHECK(L[j + 1] == doctest::Approx(L[j]).epsilon(1e-9));
  }
  // Attachment and via points inside (or within 0.1 mm of) their segment's skin.
  double worst = 0;
  std::string where;
  for (const auto& m : md.muscles)
    for (const auto& p : m.path) {
      const scenarios::SkinDesc* sk = nullptr;
      for (const auto& s : md.skins)
        if (s.segment == p.segment) sk = &s;
      REQUIRE(sk);
      const double out = contact::insideClosedMesh(sk->mesh, p.position) ? 0.0 : contact::distanceToMesh(sk->mesh, p.position);
      if (out > worst) worst = out, where = m.name;
    }
  INFO("deepest outside: " << worst * 1e3 << " mm (" << where << ")");
  CHECK(worst <= 1e-4);
}

// A path "leaves the body" where a point of it lies outside every segment's skin. The capsule
// skins leave gaps at the joints' creases and do not fill the neck-shoulder contour, which in
// the body the muscles themselves fill: straight pieces across them lie outside by a few mm
// (docs/muscle_table/README.md lists them). The deepest is stated here, and the muscles beyond
// 2 mm are listed exactly, so that a change of the table or the skins that moves a path out of
// the body fails until the docs say so.
TEST_CASE("muscle table: no path leaves the body in the initial posture by more than a stated depth") {
  const scenarios::ModelDescription md = scenarios::readModelFile(kFetus + "alive_tpd.toml");
  const dynamics::Multibody mb(md.body);
  std::vector<double> q(mb.nq()), u(mb.nu());
  mb.initialState(q.data(), u.data());
  const auto ex = scenarios::musclePathExcursions(md, mb, q);
  REQUIRE(ex.size() == md.muscles.size());
  double deepest = 0;
  std::string where;
  std::set<std::string> beyond_2mm;
  int beyond_1mm = 0;
  for (std::size_t j = 0; j < ex.size(); ++j) {
    if (ex[j].outside > deepest) deepest = ex[j].outside, where = md.muscles[j].name;
    if (ex[j].outside > 1e-3) ++beyond_1mm;
    if (ex[j].outside > 2e-3) beyond_2mm.insert(md.muscles[j].name);
  }
  MESSAGE("deepest outside the body: " << deepest * 1e3 << " mm (" << where << "); beyond 1 mm: " << beyond_1mm
                                         << " muscles; beyond 2 mm: " << beyond_2mm.size());
  CHECK(deepest <= 5e-3);
  CHECK(beyond_1mm <= 20);
  const std::set<std::string> expected = {"spinalis_right",         "spinalis_left",        "trapezius_superior_right",
                                          "trapezius_superior_left", "rectus_abdominis_right", "rectus_abdominis_left",
                                          "longissimus_right",      "longissimus_left"};
  CHECK(beyond_2mm == expected);
  // The measure itself: a via point put 80 mm out from the first muscle's origin (along the
  // first of ±x, ±y, ±z of its segment's frame that ends outside every skin) lies outside by
  // its distance to the nearest skin (a vertex of the polyline, so sampled exactly), and the
  // path's deepest point is there.
  auto scratch = mb.makeScratch();
  dynamics::BodyKinematics kin;
  kin.resize(mb.segments());
  mb.setPositions(*scratch, 0.0, q.data(), kin);
  const scenarios::MusclePointDesc origin = md.muscles[0].path.front();
  const auto seg = static_cast<std::size_t>(origin.segment);
  scenarios::MusclePointDesc via = origin;
  double d = 0;
  for (int axis = 0; axis < 6 && d == 0; ++axis) {
    via.position = origin.position + Eigen::Vector3d::Unit(axis / 2) * (axis % 2 ? -0.08 : 0.08);
    const Eigen::Vector3d p_W = kin.R_WB(seg) * via.position + kin.p_WB(seg);
    d = 1e300;
    for (const auto& sk : md.skins) {
      const auto s2 = static_cast<std::size_t>(sk.segment);
      const Eigen::Vector3d p = kin.R_WB(s2).transpose() * (p_W - kin.p_WB(s2));
      if (contact::insideClosedMesh(sk.mesh, p)) {
        d = 0;
        break;
      }
      d = std::min(d, contact::distanceToMesh(sk.mesh, p));
    }
  }
  scenarios::ModelDescription moved = md;
  moved.muscles[0].path.insert(moved.muscles[0].path.begin() + 1, via);
  const auto ex2 = scenarios::musclePathExcursions(moved, mb, q);
  REQUIRE(d > 5e-3);
  CHECK(ex2[0].outside == doctest::Approx(d).epsilon(1e-12));
  CHECK(ex2[0].piece + ex2[0].at == doctest::Approx(1.0));  // the end of piece 0 or the start of piece 1
  CHECK(ex2[1].outside == ex[1].outside);
}

namespace {
// docs/muscle_table/ranges.md's table: per (speed, end) the muscles that flip or lose their
// action, with their arms (mm) in the initial posture and at the end.
struct RangeRow {
  std::string speed, end;
  int muscles = 0;
  std::map<std::string, std::pair<double, double>> flips;
};
std::vector<RangeRow> rangesDoc(int* kept, int* total) {
  std::ifstream in(std::string(FETALSIM_MODEL_DIR) + "/../docs/muscle_table/ranges.md");
  REQUIRE(in.good());
  std::vector<RangeRow> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("Kept: ", 0) == 0) std::sscanf(line.c_str(), "Kept: %d of %d", kept, total);
    if (line.rfind("| ", 0) != 0 || line.rfind("| speed", 0) == 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(2));
    std::string c;
    while (std::getline(ss, c, '|')) cells.push_back(c.substr(c.find_first_not_of(' '), c.find_last_not_of(' ') - c.find_first_not_of(' ') + 1));
    REQUIRE(cells.size() >= 4);
    RangeRow r{cells[0], cells[1], std::stoi(cells[2]), {}};
    if (cells[3] != "—") {
      std::stringstream fs(cells[3]);
      std::string f;
      while (std::getline(fs, f, ';')) {
        std::stringstream one(f);
        std::string name, arrow;
        double a = 0, b = 0;
        one >> name >> a >> arrow >> b;
        r.flips[name] = {a, b};
      }
    }
    rows.push_back(r);
  }
  return rows;
}
double euler(const Eigen::Matrix3d& R, int k) {  // R = Rx(a)·Ry(b)·Rz(c), b in (−π/2, π/2)
  if (k == 0) return std::atan2(-R(1, 2), R(2, 2));
  if (k == 1) return std::asin(std::clamp(R(0, 2), -1.0, 1.0));
  return std::atan2(-R(0, 1), R(0, 0));
}
}  // namespace

// Issue 18 item 2's range ends, recomputed here (tools/muscle_ranges.py wrote the table through
// `fetalsim info`): every right-side (and midline) coordinate moved alone to each end of its
// range, the rest of the body as it starts; a muscle with an arm of at least 0.2 mm about the
// coordinate's speed in the initial posture keeps its action if the arm at the end has its sign
// and at least 0.05 mm. The flips are known problems (docs/muscle_table/README.md); this test
// holds the table to the model, so that a path that gains a via point or a wrap must update it.
TEST_CASE("muscle table: the actions kept and lost at the joints' range ends are docs/muscle_table/ranges.md's") {
  const scenarios::ModelDescription md = scenarios::readModelFile(kFetus + "alive_tpd.toml");
  int kept_doc = 0, total_doc = 0;
  const std::vector<RangeRow> doc = rangesDoc(&kept_doc, &total_doc);
  REQUIRE(doc.size() > 40);
  auto armsAt = [&](const dynamics::BodyDescription& body) {
    const dynamics::Multibody mb(body);
    std::vector<double> q(mb.nq()), u(mb.nu());
    mb.initialState(q.data(), u.data());
    std::map<std::pair<std::string, std::string>, double> out;  // (muscle, speed) -> mm
    const auto names = mb.speedNames();
    const auto arms = scenarios::muscleMomentArms(md, mb, q);
    for (std::size_t j = 0; j < arms.size(); ++j)
      for (const auto& a : arms[j]) out[{md.muscles[j].name, names[a.speed]}] = a.arm * 1e3;
    return out;
  };
  const auto base = armsAt(md.body);
  std::size_t row = 0;
  int kept = 0, total = 0;
  for (std::size_t s = 0; s < md.body.segments.size(); ++s) {
    const dynamics::Segment& seg = md.body.segments[s];
    const std::string& name = seg.name;
    const bool right = name.size() > 6 && name.compare(name.size() - 6, 6, "_right") == 0;
    if (!seg.limits.enabled || !(right || name == "neck" || name == "head" || name == "chest" || name == "hip")) continue;
    std::vector<std::pair<std::string, std::pair<double, double>>> coords;  // speed suffix, range (rad)
    if (seg.joint == dynamics::JointType::Pin) coords.push_back({"rate", {seg.limits.lower[0], seg.limits.upper[0]}});
    if (seg.joint == dynamics::JointType::Universal)
      for (int k = 0; k < 2; ++k) coords.push_back({k ? "rate_y" : "rate_x", {seg.limits.lower[k], seg.limits.upper[k]}});
    if (seg.joint == dynamics::JointType::Ball && seg.limits.euler)
      for (int k = 0; k < 3; ++k)
        coords.push_back({std::string("w") + "xyz"[k], {seg.limits.euler_lower[k], seg.limits.euler_upper[k]}});
    if (seg.joint == dynamics::JointType::Ball && seg.limits.elliptic_swing)  // the bounds about each axis
      for (int k = 0; k < 3; ++k) {
        const int t = seg.limits.twist_axis, i = (k - t + 2) % 3;  // axis t + 1 + i is k
        coords.push_back({std::string("w") + "xyz"[k], k == t ? std::make_pair(seg.limits.min_twist, seg.limits.max_twist)
                                                             : std::make_pair(seg.limits.swing_lower[i], seg.limits.swing_upper[i])});
      }
    for (std::size_t k = 0; k < coords.size(); ++k) {
      const std::string speed = name + "." + coords[k].first;
      for (double end : {coords[k].second.first, coords[k].second.second}) {
        dynamics::BodyDescription body = md.body;
        dynamics::Segment& moved = body.segments[s];
        if (seg.joint == dynamics::JointType::Ball) {
          const double rv = seg.initial_rotation.norm();
          const Eigen::Matrix3d R =
              rv > 0 ? Eigen::AngleAxisd(rv, seg.initial_rotation / rv).toRotationMatrix() : Eigen::Matrix3d::Identity();
          double e[3] = {euler(R, 0), euler(R, 1), euler(R, 2)};
          e[k] = end;
          const Eigen::AngleAxisd aa(Eigen::AngleAxisd(e[0], Eigen::Vector3d::UnitX()) *
                                     Eigen::AngleAxisd(e[1], Eigen::Vector3d::UnitY()) *
                                     Eigen::AngleAxisd(e[2], Eigen::Vector3d::UnitZ()));
          moved.initial_rotation = aa.angle() * aa.axis();
        } else {
          moved.initial_angles[static_cast<int>(k)] = end;
        }
        const auto got = armsAt(body);
        REQUIRE(row < doc.size());
        const RangeRow& d = doc[row++];
        INFO(speed << " at " << end * 180 / M_PI << "°");
        CHECK(d.speed == speed);
        int n = 0;
        std::map<std::string, std::pair<double, double>> flips;
        for (const auto& [key, a] : base) {
          const std::string& mus = key.first;
          if (key.second != speed || std::abs(a) < 0.2 || mus.compare(mus.size() - 5, 5, "_left") == 0) continue;
          ++n;
          const auto it = got.find(key);
          const double b = it == got.end() ? 0.0 : it->second;
          if (a * b < 0 || std::abs(b) < 0.05) flips[mus.substr(0, mus.size() - 6)] = {a, b};
        }
        total += n;
        kept += n - static_cast<int>(flips.size());
        CHECK(d.muscles == n);
        REQUIRE(d.flips.size() == flips.size());
        for (const auto& [mus, ab] : flips) {
          const auto it = d.flips.find(mus);
          REQUIRE_MESSAGE(it != d.flips.end(), mus << " flips, the table does not say so");
          // The table prints the arms to 0.01 mm.
          CHECK(std::abs(it->second.first - ab.first) <= 0.006);
          CHECK(std::abs(it->second.second - ab.second) <= 0.006);
        }
      }
    }
  }
  CHECK(row == doc.size());
  CHECK(kept == kept_doc);
  CHECK(total == total_doc);
}

TEST_CASE("muscle table: the moment arms' signs are the adult models' (zero posture)") {
  const scenarios::ModelDescription md = scenarios::readModelFile(kFetus + "alive_tpd.toml");
  const dynamics::Multibody mb(md.body);
  std::vector<double> q(mb.nq(), 0.0);
  const auto qn = mb.coordinateNames();
  for (std::size_t i = 0; i < qn.size(); ++i)
    if (qn[i].size() > 3 && qn[i].compare(qn[i].size() - 3, 3, ".qw") == 0) q[i] = 1.0;  // identity rotations
  const auto arms = scenarios::muscleMomentArms(md, mb, q, 0.0);
  const auto un = mb.speedNames();
  const std::vector<Eigen::Isometry3d> X = dynamics::zeroPosePoses(md.body);
  std::map<std::string, std::size_t> index;
  for (std::size_t j = 0; j < md.muscles.size(); ++j) index[md.muscles[j].name] = j;
  // The fetal arm about a speed of the joint of child segment c.
  auto arm = [&](std::size_t j, const std::string& speed) {
    for (const auto& a : arms[j])
      if (un[a.speed] == speed) return a.arm;
    return 0.0;
  };
  int compared = 0, flips = 0, lost = 0;
  std::string flipped, lost_names;
  for (const auto& [name, child, adult] : adultArms()) {
    REQUIRE(index.count(name));
    const int c = segmentIndex(md, child);
    REQUIRE(c >= 0);
    const auto& seg = md.body.segments[static_cast<std::size_t>(c)];
    const Eigen::Matrix3d R_GF =
        (seg.parent < 0 ? Eigen::Matrix3d::Identity() : Eigen::Matrix3d(X[static_cast<std::size_t>(seg.parent)].linear())) *
        seg.X_PF.linear();
    // The joint's axes in ground and the fetal arm about each.
    std::vector<std::pair<Eigen::Vector3d, double>> axes;
    const std::size_t j = index[name];
    if (seg.joint == dynamics::JointType::Ball) {
      for (int k = 0; k < 3; ++k) axes.push_back({R_GF.col(k), arm(j, child + (k == 0 ? ".wx" : k == 1 ? ".wy" : ".wz"))});
    } else if (seg.joint == dynamics::JointType::Universal) {
      axes.push_back({R_GF.col(0), arm(j, child + ".rate_x")});
      axes.push_back({R_GF.col(1), arm(j, child + ".rate_y")});
    } else if (seg.joint == dynamics::JointType::Pin) {
      axes.push_back({R_GF.col(2), arm(j, child + ".rate")});
    }
    for (const auto& [axis, fetal] : axes) {
      const double a = adult.dot(axis);
      if (std::abs(a) < 0.3 * adult.cwiseAbs().maxCoeff()) continue;  // a component that matters
      ++compared;
      if (std::abs(fetal) < 1e-5) {  // below 0.01 mm: the action is lost
        ++lost;
        lost_names += " " + name + "@" + child;
        continue;
      }
      if (a * fetal < 0) {
        ++flips;
        flipped += " " + name + "@" + child;
      }
    }
  }
  CHECK(compared >= 150);
  MESSAGE("components compared " << compared << ", other sign:" << flipped << "; below 0.01 mm:" << lost_names);
  CHECK(flips == 0);
  CHECK(lost == 0);
}

TEST_CASE("muscle table: each muscle alone turns its joints the adult models' way (initial posture)") {
  // Every muscle at full activation alone, from the initial posture at rest (slack natural
  // lengths: no passive force; touch off), against the same body with no muscle active: the
  // change in the joints' accelerations about each joint axis the muscle acts on (the adult
  // models' components that matter, as above) should have the adult moment arm's sign.
  // Not yet for all (issue 18, item 2, open; docs/muscle_table/README.md "Activation check"):
  // - "geom": the fetal moment arm itself has the other sign in the flexed initial posture.
  //   These are listed exactly, so that a change either way shows: the hip adductors, pectineus,
  //   gracilis and sartorius at 100° of hip flexion (where the adductors' flexion action turns
  //   to extension, also in adults), gastrocnemius at the flexed knee, two shoulder flexors and
  //   semispinalis capitis (they need wraps or via points);
  // - "dyn": the torque has the adult sign but the acceleration at that joint has not, by the
  //   free-floating body's inertial coupling (a muscle over two joints, or one that also turns
  //   the trunk); bounded by the count measured.
  scenarios::Scenario sc = scenarios::Scenario::fromString("[model]\nfile = \"" + kFetus + "alive_tpd.toml\"\n", "test");
  for (const char* s : {"muscles.natural_length=slack", "neuro.g_alpha=0", "neuro.g_no=0"}) sc.set(s);
  const scenarios::CompiledModel cm = scenarios::compile(sc);
  const dynamics::Engine& e = *cm.engine;
  const scenarios::ModelDescription md = scenarios::readModelFile(kFetus + "alive_tpd.toml");
  dynamics::Simulation sim(e, cm.settings, 1);
  sim.start();
  std::vector<double> y = sim.y(), base(y.size()), ydot(y.size());
  dynamics::Workspace ws = e.makeWorkspace();
  e.evaluate(0.0, y.data(), sim.history(), sim.discrete().data(), ws, base.data());
  const auto* bank = dynamic_cast<const dynamics::MuscleBankBlock*>(&e.block(0));
  REQUIRE(bank);
  const std::size_t ns = bank->statesPerMuscle(), off = e.blockSlice(0).offset, u0 = e.uSlice().offset;
  const auto un = e.multibody().speedNames();
  const std::vector<Eigen::Isometry3d> X = dynamics::zeroPosePoses(md.body);
  std::map<std::string, std::size_t> index;
  for (std::size_t j = 0; j < md.muscles.size(); ++j) index[md.muscles[j].name] = j;
  auto speed = [&](const std::string& n) {
    for (std::size_t k = 0; k < un.size(); ++k)
      if (un[k] == n) return static_cast<long>(k);
    return -1L;
  };
  std::string wrong;
  int compared = 0, flips = 0;
  std::map<std::size_t, std::vector<double>> response;  // muscle → Δu̇
  std::vector<double> q0(e.multibody().nq()), uu(e.multibody().nu());
  e.multibody().initialState(q0.data(), uu.data());
  const auto arms0 = scenarios::muscleMomentArms(md, e.multibody(), q0, 0.0);
  for (const auto& [name, child, adult] : adultArms()) {
    const std::size_t j = index.at(name);
    if (!response.count(j)) {
      std::vector<double> yj = y, dj(y.size());
      yj[off + ns * j + 1] = 1.0;  // activation
      e.evaluate(0.0, yj.data(), sim.history(), sim.discrete().data(), ws, dj.data());
      for (std::size_t k = 0; k < dj.size(); ++k) dj[k] -= base[k];
      response[j] = dj;
    }
    const int c = segmentIndex(md, child);
    const auto& seg = md.body.segments[static_cast<std::size_t>(c)];
    const Eigen::Matrix3d R_GF =
        (seg.parent < 0 ? Eigen::Matrix3d::Identity() : Eigen::Matrix3d(X[static_cast<std::size_t>(seg.parent)].linear())) *
        seg.X_PF.linear();
    std::vector<std::pair<Eigen::Vector3d, std::string>> axes;
    if (seg.joint == dynamics::JointType::Ball)
      for (const char* k : {".wx", ".wy", ".wz"}) axes.push_back({R_GF.col(axes.size()), child + k});
    else if (seg.joint == dynamics::JointType::Universal)
      for (const char* k : {".rate_x", ".rate_y"}) axes.push_back({R_GF.col(axes.size()), child + k});
    else if (seg.joint == dynamics::JointType::Pin)
      axes.push_back({R_GF.col(2), child + ".rate"});
    for (const auto& [axis, sp] : axes) {
      const double a = adult.dot(axis);
      if (std::abs(a) < 0.3 * adult.cwiseAbs().maxCoeff()) continue;
      const long k = speed(sp);
      REQUIRE(k >= 0);
      ++compared;
      if (a * response[j][u0 + static_cast<std::size_t>(k)] <= 0) {
        ++flips;
        double r = 0;
        for (const auto& m : arms0[j]) if (static_cast<long>(m.speed) == k) r = m.arm;
        wrong += " " + name + "@" + sp + (a * r > 0 ? "(dyn)" : "(geom)");
      }
    }
  }
  MESSAGE("components compared " << compared << ", turned the other way:" << wrong);
  CHECK(compared >= 150);
  std::set<std::string> geom, expected_geom = {
      "semispinalis_capitis_right@neck.wz", "pectoralis_major_clavicular_right@upper_arm_right.wx",
      "coracobrachialis_right@upper_arm_right.wx", "pectineus_right@thigh_right.wx", "adductor_longus_right@thigh_right.wx",
      "adductor_longus_right@thigh_right.wy", "adductor_brevis_right@thigh_right.wx", "adductor_brevis_right@thigh_right.wy",
      "adductor_magnus_2_right@thigh_right.wy", "gracilis_right@thigh_right.wy", "sartorius_right@thigh_right.wy",
      "gastrocnemius_medial_right@shank_right.rate"};
  int dyn = 0;
  std::stringstream ws_(wrong);
  for (std::string w; ws_ >> w;) {
    if (w.size() > 6 && w.compare(w.size() - 6, 6, "(geom)") == 0) geom.insert(w.substr(0, w.size() - 6));
    else ++dyn;
  }
  CHECK(geom == expected_geom);
  CHECK(dyn <= 11);
  CHECK(flips == static_cast<int>(geom.size()) + dyn);
}
