#include "scenarios/models.h"

#include "scenarios/input_files.h"

#include <algorithm>
#include <initializer_list>
#include <iomanip>
#include <utility>
#include <cmath>
#include <random>
#include <sstream>

#include <limits>

#include <Eigen/Eigenvalues>

#include "contact/skin.h"
#include "dynamics/kinematics.h"
#include "dynamics/linear_delay_block.h"
#include "dynamics/muscle_bank_block.h"
#include "dynamics/rest_state.h"
#include "dynamics/root_finding.h"
#include "scenarios/muscle_geometry.h"
#include "dynamics/skin_block.h"
#include "dynamics/spinal_circuit_block.h"
#include "dynamics/torque_actuator_block.h"
#include "scenarios/model_file.h"
#include "scenarios/posture_check.h"

namespace fetalsim::scenarios {

using namespace fetalsim::dynamics;

namespace {

// The index of a region name in the model's list (in order of first use).
std::size_t regionIndex(std::vector<std::string>& names, const std::string& region) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == region) return i;
  names.push_back(region);
  return names.size() - 1;
}

std::string segmentName(const ModelDescription& md, int s) {
  return s < 0 ? "ground" : md.body.segments[static_cast<std::size_t>(s)].name;
}

// What a model description built, for `fetalsim info`: its segments, sites, skins, tactile
// points and muscles (with the natural lengths taken from the initial posture).
// neuro.osc_start = "quiescent": every unit and its muscle at the circuit's quiescent fixed point
// for the body held in its initial posture (dynamics/rest_state.h), reported in one line.
UnitRestInputs unitRestInputs(const MuscleBankParams& mp, const SpinalCircuitParams& cp, std::size_t j, double l) {
  UnitRestInputs in;
  in.muscle = mp.muscles[j].params;
  in.spindle = mp.spindle;
  in.tendon = mp.tendon;
  in.alpha_fusimotor = mp.alpha_fusimotor;
  in.gamma_fusimotor = mp.gamma_fusimotor;
  in.gains = cp.gains;
  in.oscillator = cp.oscillator;
  in.length = l;
  return in;
}

// muscles.natural_length = "balanced": from the slack lengths, the natural lengths change per
// muscle so that the quiescent tone's generalized forces τ_k = Σ_j r_jk·F_j vanish in the
// initial posture. In the tensions: F = the least change in Σ_j ((F_j − F̂_j)/F̂_j)² with R·F = 0,
// F̂ the slack tone (an equality-constrained least-squares step, F = F̂ − D·Rᵀ·(R·D·Rᵀ)⁺·R·F̂,
// D = diag(F̂²)); tensions below the lowest the unit can hold (its tone at l = l_lo) are fixed
// there and the step repeated on the others. Then each muscle's l solves F_j(l) = F_j (the
// quiescent tension rises with l; Brent's method on [l_lo, l_hi]), and L0 = L_initial / l.
// Returns the largest |τ_k| left (N·m) and counts the muscles held at a bound.
double balanceTone(const ModelDescription& md, const Multibody& mb, MuscleBankParams& mp, const SpinalCircuitParams& cp,
                   std::size_t* at_bound) {
  constexpr double l_lo = 0.55, l_hi = 1.0;
  const std::size_t n = mp.muscles.size(), nu = mb.nu();
  std::vector<double> q(mb.nq()), u(nu);
  mb.initialState(q.data(), u.data());
  const auto arms = muscleMomentArms(md, mb, q, 0.0);
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(nu), static_cast<Eigen::Index>(n));
  for (std::size_t j = 0; j < n; ++j)
    for (const MomentArm& a : arms[j]) R(static_cast<Eigen::Index>(a.speed), static_cast<Eigen::Index>(j)) = a.arm;
  const auto tension = [&](std::size_t j, double l) {
    const UnitRest r = quiescentUnit(unitRestInputs(mp, cp, j, l));
    return r.f_norm * mp.muscles[j].params.f_max;
  };
  Eigen::VectorXd F0(static_cast<Eigen::Index>(n)), Fmin(static_cast<Eigen::Index>(n)), Fmax(static_cast<Eigen::Index>(n));
  for (std::size_t j = 0; j < n; ++j) {
    const auto k = static_cast<Eigen::Index>(j);
    F0(k) = tension(j, mp.muscles[j].l_init);
    Fmin(k) = tension(j, l_lo);
    Fmax(k) = tension(j, l_hi);
  }
  Eigen::VectorXd F = F0;
  // Muscles whose model file gives L0 keep it.
  std::vector<bool> fixed(n, false), own_l0(n, false);
  for (std::size_t j = 0; j < n; ++j) fixed[j] = own_l0[j] = md.muscles[j].l0 > 0;
  for (int pass = 0; pass < 50; ++pass) {
    // The free muscles take the whole correction of the residual left by all.
    Eigen::VectorXd d2(static_cast<Eigen::Index>(n));
    for (std::size_t j = 0; j < n; ++j) d2(static_cast<Eigen::Index>(j)) = fixed[j] ? 0.0 : F0(static_cast<Eigen::Index>(j)) * F0(static_cast<Eigen::Index>(j));
    const Eigen::MatrixXd M = R * d2.asDiagonal() * R.transpose();
    const Eigen::VectorXd tau = R * F;
    const Eigen::VectorXd lambda = M.completeOrthogonalDecomposition().solve(tau);
    F -= d2.asDiagonal() * (R.transpose() * lambda);
    bool changed = false;
    for (std::size_t j = 0; j < n; ++j) {
      const auto k = static_cast<Eigen::Index>(j);
      if (F(k) < Fmin(k)) { F(k) = Fmin(k); fixed[j] = true; changed = true; }
      if (F(k) > Fmax(k)) { F(k) = Fmax(k); fixed[j] = true; changed = true; }
    }
    if (!changed) break;
  }
  *at_bound = static_cast<std::size_t>(std::count(fixed.begin(), fixed.end(), true) -
                                       std::count(own_l0.begin(), own_l0.end(), true));
  for (std::size_t j = 0; j < n; ++j) {
    if (own_l0[j]) continue;
    const double target = F(static_cast<Eigen::Index>(j));
    const auto excess = [&](double l) { return tension(j, l) - target; };
    const double l = bracketedRoot(excess, l_lo, l_hi, Fmin(static_cast<Eigen::Index>(j)) - target,
                                   Fmax(static_cast<Eigen::Index>(j)) - target, 1e-15);
    MuscleSpec& ms = mp.muscles[j];
    ms.params.l0 *= ms.l_init / l;  // L_initial / l
    ms.l_init = l;
  }
  Eigen::VectorXd Fl(static_cast<Eigen::Index>(n));
  for (std::size_t j = 0; j < n; ++j) Fl(static_cast<Eigen::Index>(j)) = tension(j, mp.muscles[j].l_init);
  return (R * Fl).cwiseAbs().maxCoeff();
}

void quiescentStart(const ModelDescription& md, const Multibody& mb, bool balanced, MuscleBankParams& mp,
                    SpinalCircuitParams& cp, std::string& report) {
  cp.start.clear();
  std::size_t at_bound = 0;
  double residual = -1;
  if (balanced) residual = balanceTone(md, mb, mp, cp, &at_bound);
  double a_min = 1, a_max = 0, a_sum = 0;
  std::size_t unstable = 0;
  for (std::size_t j = 0; j < mp.muscles.size(); ++j) {
    const UnitRest r = quiescentUnit(unitRestInputs(mp, cp, j, mp.muscles[j].l_init));
    mp.muscles[j].rest_alpha = r.y_alpha;
    mp.muscles[j].rest_gamma = r.y_gamma;
    cp.start.push_back({r.y_alpha, r.y_gamma, r.y_s0, r.v, r.u});
    a_min = std::min(a_min, r.activation);
    a_max = std::max(a_max, r.activation);
    a_sum += r.activation;
    if (!r.oscillator_stable) ++unstable;
  }
  std::ostringstream o;
  o << std::setprecision(3) << "start: quiescent (body held in the initial posture): activation " << a_min;
  if (a_max > a_min)
    o << " to " << a_max << ", mean " << a_sum / static_cast<double>(mp.muscles.size());
  else
    o << " in every muscle";
  if (unstable > 0) o << "; " << unstable << " oscillators unstable at rest (they start to swing)";
  if (balanced)
    o << "; natural lengths balanced: largest generalized force left " << residual << " N·m, " << at_bound
      << " muscles at a length bound (l = 0.55 or 1)";
  o << "\n";
  report += o.str();
}

std::string describeBuilt(const ModelDescription& md, const MuscleBankParams& mp, const Multibody& mb) {
  static const char* joints[] = {"weld", "pin", "universal", "ball", "free"};
  std::ostringstream os;
  char line[512];
  os << "segments (mass kg, centre of mass and principal moments in the segment frame):\n";
  for (const auto& s : md.body.segments) {
    const Eigen::Vector3d I = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(s.inertia).eigenvalues();
    const double angle = s.initial_rotation.norm() * 180 / M_PI;
    std::snprintf(line, sizeof line, "  %-14s on %-14s %-9s m %-9.4g com (%.4g, %.4g, %.4g)  I (%.3g, %.3g, %.3g)%s%s\n",
                  s.name.c_str(), segmentName(md, s.parent).c_str(), joints[static_cast<int>(s.joint)], s.mass, s.com.x(),
                  s.com.y(), s.com.z(), I[0], I[1], I[2], s.limits.enabled ? "  limits" : "",
                  angle > 0 ? ("  initial rotation " + std::to_string(angle) + " deg").c_str() : "");
    os << line;
  }
  os << "gravity: (" << md.body.gravity.x() << ", " << md.body.gravity.y() << ", " << md.body.gravity.z() << ") m/s^2\n";
  for (const auto& st : md.sites) {
    std::snprintf(line, sizeof line, "site %-12s on %-14s at (%.4g, %.4g, %.4g)\n", st.name.c_str(),
                  segmentName(md, st.segment).c_str(), st.position.x(), st.position.y(), st.position.z());
    os << line;
  }
  for (const auto& sk : md.skins) {
    os << "skin of " << segmentName(md, sk.segment) << ": " << sk.mesh.triangles.size() << " faces";
    if (!sk.physics.triangles.empty()) os << " (physics skin " << sk.physics.triangles.size() << " faces)";
    if (!sk.fluid.triangles.empty()) os << " (fluid " << sk.fluid.triangles.size() << " faces)";
    os << ", " << sk.mesh.area() * 1e4 << " cm^2; regions";
    for (std::size_t r = 0; r < sk.mesh.regions.size(); ++r) {
      std::size_t faces = 0;
      int points = 0;
      for (int fr : sk.mesh.face_region) faces += fr == static_cast<int>(r) ? 1 : 0;
      for (const auto& t : md.tactile) points += (t.segment == sk.segment && t.region == sk.mesh.regions[r]) ? 1 : 0;
      os << " " << sk.mesh.regions[r] << " (" << faces << " faces, " << points << " tactile points)";
    }
    os << "\n";
  }
  // Per segment: joint DOF, skin faces, tactile points; per region: tactile points.
  {
    static const int dof[] = {0, 1, 2, 3, 6};
    os << "per segment:    segment          joint      DOF  skin faces  physics faces  fluid faces  tactile points\n";
    std::size_t tot_dof = 0, tot_faces = 0, tot_physics = 0, tot_fluid = 0, tot_points = 0;
    for (std::size_t i = 0; i < md.body.segments.size(); ++i) {
      const auto& sgm = md.body.segments[i];
      std::size_t faces = 0, physics = 0, fluid = 0, points = 0;
      for (const auto& sk : md.skins)
        if (sk.segment == static_cast<int>(i)) {
          faces += sk.mesh.triangles.size();
          physics += sk.physicsMesh().triangles.size();
          fluid += sk.fluidMesh().triangles.size();
        }
      for (const auto& t : md.tactile) points += t.segment == static_cast<int>(i) ? 1 : 0;
      const int d = dof[static_cast<int>(sgm.joint)];
      tot_dof += static_cast<std::size_t>(d);
      tot_faces += faces;
      tot_physics += physics;
      tot_fluid += fluid;
      tot_points += points;
      std::snprintf(line, sizeof line, "                %-16s %-9s %4d  %10zu  %13zu  %11zu  %14zu\n", sgm.name.c_str(),
                    joints[static_cast<int>(sgm.joint)], d, faces, physics, fluid, points);
      os << line;
    }
    std::snprintf(line, sizeof line, "                %-16s %-9s %4zu  %10zu  %13zu  %11zu  %14zu\n", "total", "", tot_dof, tot_faces,
                  tot_physics, tot_fluid, tot_points);
    os << line;
    if (!md.tactile.empty()) {
      std::vector<std::string> names;
      std::vector<std::size_t> counts;
      for (const auto& t : md.tactile) {
        const std::size_t r = regionIndex(names, t.region);
        counts.resize(names.size(), 0);
        ++counts[r];
      }
      os << "tactile points per region:";
      for (std::size_t r = 0; r < names.size(); ++r) os << " " << names[r] << " " << counts[r] << (r + 1 < names.size() ? "," : "");
      os << "\n";
    }
  }
  if (md.uterus.enabled)
    os << "uterus: sphere of radius " << md.uterus.radius << " m at (" << md.uterus.centre.x() << ", "
       << md.uterus.centre.y() << ", " << md.uterus.centre.z() << ")\n";
  if (md.muscles.empty()) return os.str();
  // Muscles per group (in order of first appearance), each with its natural length, path and
  // moment arms in the initial posture (muscle_geometry.h: mm, positive where the muscle
  // shortens as the coordinate increases).
  std::vector<std::string> groups;
  for (const auto& m : md.muscles)
    if (std::find(groups.begin(), groups.end(), m.group) == groups.end()) groups.push_back(m.group);
  std::vector<double> q(mb.nq()), u(mb.nu());
  mb.initialState(q.data(), u.data());
  const auto arms = muscleMomentArms(md, mb, q, 1e-6);
  const std::vector<std::string> speeds = mb.speedNames();
  os << "muscles (" << md.muscles.size() << "; moment arms in the initial posture, mm, + = shortens as the coordinate increases):\n";
  for (const std::string& g : groups) {
    std::size_t n = 0;
    for (const auto& m : md.muscles) n += m.group == g;
    os << "  group " << (g.empty() ? "(none)" : g) << ": " << n << " muscles\n";
    for (std::size_t j = 0; j < md.muscles.size(); ++j) {
      const MuscleDesc& m = md.muscles[j];
      if (m.group != g) continue;
      std::string path = segmentName(md, m.path.front().segment);
      for (std::size_t k = 1; k < m.path.size(); ++k) path += " -> " + segmentName(md, m.path[k].segment);
      std::snprintf(line, sizeof line, "    muscle %-10s %-5s Fmax %-8.4g N  L0 %.5g m%s  %s\n", m.name.c_str(), m.side.c_str(),
                    m.f_max, mp.muscles[j].params.l0, m.l0 > 0 ? "" : " (initial posture)", path.c_str());
      os << line << "      moment arms:";
      if (arms[j].empty()) os << " none";
      for (const MomentArm& a : arms[j]) {
        std::snprintf(line, sizeof line, " %s %+.2f", speeds[a.speed].c_str(), 1e3 * a.arm);
        os << line;
      }
      os << "\n";
    }
  }
  return os.str();
}

// The hand-face contact measures' segments and region (MODEL.md §1.3) from the measures.*
// keys. A default that the model lacks (the one-joint model has no head) turns the hand-face
// columns off, with a note; a key set explicitly must name what the model has.
void measureParams(const ModelDescription& md, const Scenario& sc, SkinMeasureParams& mp, std::string& report) {
  for (const auto& s : md.body.segments) mp.segment_names.push_back(s.name);
  mp.threshold = sc.number("measures.threshold");
  mp.event_min = sc.number("measures.event_min");
  auto segment = [&](const std::string& name) -> long {
    for (std::size_t i = 0; i < md.body.segments.size(); ++i)
      if (md.body.segments[i].name == name) return static_cast<long>(i);
    return -1;
  };
  auto skinOf = [&](long seg) -> const SkinDesc* {
    for (const SkinDesc& sk : md.skins)
      if (sk.segment == seg) return &sk;
    return nullptr;
  };
  // (Compared with the default value, not isDefault(): a resolved scenario read back by
  // `resume` holds every key explicitly.)
  auto off = [&](const std::string& key, const std::string& why) {
    if (sc.text(key) != std::get<std::string>(findKey(key)->default_value))
      throw InputError(sc.origin() + ": key '" + key + "': " + why);
    report += "hand-face contact: not measured (" + why + ")\n";
  };
  const std::string head = sc.text("measures.head"), face = sc.text("measures.face_region");
  const long h = segment(head);
  const SkinDesc* hs = h >= 0 ? skinOf(h) : nullptr;
  if (!hs) return off("measures.head", "the model has no skinned segment '" + head + "'");
  const auto& regions = hs->physicsMesh().regions;
  const auto r = std::find(regions.begin(), regions.end(), face);
  if (r == regions.end()) return off("measures.face_region", "the skin of '" + head + "' has no region '" + face + "'");
  std::vector<std::pair<std::string, std::size_t>> hands;
  std::stringstream list(sc.text("measures.hands"));
  for (std::string name; std::getline(list, name, ',');) {
    name.erase(0, name.find_first_not_of(' '));
    name.erase(name.find_last_not_of(' ') + 1);
    if (name.empty()) continue;
    const long s = segment(name);
    if (s < 0 || !skinOf(s)) return off("measures.hands", "the model has no skinned segment '" + name + "'");
    hands.emplace_back(name, static_cast<std::size_t>(s));
  }
  if (hands.empty()) return off("measures.hands", "no hands named");
  mp.head = h;
  mp.face_region = static_cast<int>(r - regions.begin());
  mp.hands = hands;
  report += "hand-face contact: " + std::to_string(hands.size()) + " hands against region '" + face + "' of '" + head + "'\n";
}

// The scripted torques of the test actuator (torque.<name>.* keys) on the joints of `mb`.
std::vector<ScriptedTorque> scriptedTorques(const Scenario& sc, const Multibody& mb) {
  std::vector<ScriptedTorque> out;
  const std::vector<std::string> speeds = mb.speedNames();
  for (const std::string& name : sc.torqueNames()) {
    const std::string k = "torque." + name + ".";
    auto num = [&](const char* field) {
      const std::string key = k + field;
      if (sc.has(key)) return sc.number(key);
      return std::get<double>(torqueKey(key)->default_value);
    };
    const std::string joint = sc.has(k + "joint") ? sc.text(k + "joint") : "";
    if (joint.empty()) throw InputError(sc.origin() + ": key '" + k + "joint' is required: the segment whose joint the torque drives");
    std::vector<std::size_t> dofs;
    for (std::size_t i = 0; i < speeds.size(); ++i)
      if (speeds[i].compare(0, joint.size() + 1, joint + ".") == 0) dofs.push_back(i);
    if (dofs.empty()) {
      std::string there;
      for (const auto& s : mb.description().segments) there += (there.empty() ? "" : ", ") + s.name;
      throw InputError(sc.origin() + ": key '" + k + "joint' = \"" + joint + "\": no segment of that name with a moving joint (the segments: " + there + ")");
    }
    const std::int64_t axis = sc.has(k + "axis") ? sc.integer(k + "axis") : 0;
    if (axis >= static_cast<std::int64_t>(dofs.size()))
      throw InputError(sc.origin() + ": key '" + k + "axis' = " + std::to_string(axis) + " is out of range: the joint of '" + joint +
                       "' has " + std::to_string(dofs.size()) + " coordinate(s), axis 0.." + std::to_string(dofs.size() - 1));
    ScriptedTorque t;
    t.name = name;
    t.mobility = dofs[static_cast<std::size_t>(axis)];
    const std::string shape = sc.has(k + "shape") ? sc.text(k + "shape") : "step";
    t.shape = shape == "sine" ? TorqueShape::Sine : shape == "ramp" ? TorqueShape::Ramp : shape == "pulse" ? TorqueShape::Pulse : TorqueShape::Step;
    t.amplitude = num("amplitude");
    t.frequency = num("frequency");
    t.phase = num("phase");
    t.start = num("start");
    t.stop = num("stop");
    t.rise = num("rise");
    t.width = num("width");
    out.push_back(t);
  }
  return out;
}

// Self-contact: the model file's penalty and grid, and the segment pairs that never collide:
// every segment with its parent (joined by a joint), and the model's exclusions.
void compileSelfContact(const ModelDescription& md, SkinParams& skp) {
  const SelfContactDesc& c = md.self_contact;
  skp.self_contact = c.enabled;
  if (!c.enabled) return;
  skp.self_contact_params.stiffness = c.stiffness;
  skp.self_contact_params.damping = c.damping;
  skp.self_contact_grid = c.grid;
  skp.self_contact_margin = c.margin;
  skp.self_contact_ignore = c.exclude;
  for (std::size_t s = 0; s < md.body.segments.size(); ++s)
    if (md.body.segments[s].parent >= 0) skp.self_contact_ignore.emplace_back(static_cast<int>(s), md.body.segments[s].parent);
}

// For `fetalsim info`: the self-contact's penalty, grid and the pairs that may collide.
std::string describeSelfContact(const ModelDescription& md, const SkinBlock& skin) {
  const contact::SelfContact* sc = skin.selfContact();
  if (!sc) return "";
  std::ostringstream os;
  os << "self-contact: E_body " << md.self_contact.stiffness << " Pa/m, d_body " << md.self_contact.damping << " s/m, grid "
     << md.self_contact.grid << " m; " << sc->allowedPairs().size() << " skin pairs may collide (joined segments never do";
  for (const auto& [a, b] : md.self_contact.exclude) os << "; excluded " << segmentName(md, a) << "-" << segmentName(md, b);
  os << ")\n";
  return os.str();
}

// A model description compiled into the engine: the Simbody tree and its sites, then (as the
// description has them) the muscle bank, the spinal circuit and the skin, in that order.
void buildFromDescription(const ModelDescription& md, const Scenario& sc, CompiledModel& cm, std::ostringstream& desc) {
  auto mb = std::make_unique<Multibody>(md.body);
  if (mb->nu() == 0 && md.muscles.empty() && md.tactile.empty())
    throw InputError(md.origin + ": the body has no degrees of freedom (every segment is welded) and nothing else to integrate");
  const std::size_t n_muscles = md.muscles.size(), n_tactile = md.tactile.size();

  // Muscles: a natural length of 0 means the path length in the initial posture (CHOICE,
  // MODEL.md §1.1 and §4.5).
  MuscleBankParams mp;
  if (n_muscles > 0) {
    std::vector<double> q(mb->nq()), u(mb->nu()), qdot(mb->nq());
    mb->initialState(q.data(), u.data());
    auto scratch = mb->makeScratch();
    BodyKinematics kin;
    kin.resize(mb->segments());
    mb->setPositions(*scratch, 0.0, q.data(), kin);
    mb->setVelocities(*scratch, u.data(), kin, qdot.data());
    const bool slack = sc.text("muscles.natural_length") != "initial";  // slack, or balanced from slack
    const double fmax_scale = sc.number("muscles.fmax_scale");
    for (const MuscleDesc& m : md.muscles) {
      MuscleSpec ms = muscleSpec(md, m);
      ms.params.f_max *= fmax_scale;
      double len;
      pathLengthAndRate(ms, kin, &len, nullptr);
      // "slack": the passive force's onset (x = 0.05·l = 0.036, MODEL.md §4.2) in the initial posture.
      ms.params.l0 = m.l0 > 0 ? m.l0 : (slack ? len / 0.72 : len);
      // The sensors start at rest at this length: exactly 1 (or 0.72) where L0 comes from it.
      ms.l_init = m.l0 > 0 ? len / m.l0 : (slack ? 0.72 : 1.0);
      mp.muscles.push_back(ms);
    }
    mp.tendon.units = sc.text("neuro.tendon_organ_units") == "nA" ? muscles::TendonOrganUnits::NanoAmpere
                                                                 : muscles::TendonOrganUnits::Normalised;
    mp.efferent_delay = md.circuit.efferent_delay;
    mp.alpha_fusimotor = md.circuit.alpha_fusimotor;
    mp.gamma_fusimotor = md.circuit.gamma_fusimotor;
    mp.spindles_between_steps = sc.text("muscles.spindles") == "between_steps";
    mp.spindle_tol = sc.number("muscles.spindle_tol");
  }

  // Skin: each skinned segment's mesh with the tactile points on it (each reads its nearest
  // face), the uterine wall and the fluid.
  SkinParams skp;
  // Region indices refer to the regions of all skins, in the order the skins list them.
  std::vector<std::string> region_names;
  for (const SkinDesc& sk : md.skins)
    for (const auto& r : sk.mesh.regions) regionIndex(region_names, r);
  StaticTable tp{"tactile_points", {"x", "y", "z", "region", "ring", "face", "segment"}, {}, {}};
  for (const SkinDesc& sk : md.skins) {
    SkinPart part;
    part.segment = static_cast<std::size_t>(sk.segment);
    part.mesh = sk.physicsMesh();
    for (const TactileDesc& t : md.tactile) {
      if (t.segment != sk.segment) continue;
      contact::TactilePoint pt;
      pt.position = t.position;
      part.points.push_back(pt);
    }
    // Each point reads the pressure at its own position, with the normal of the skin face it
    // lies on; its region is that face's, as a region of the physics skin (added there, without
    // faces, if the physics skin has none of it).
    contact::attachToFaces(sk.mesh, part.points);
    part.fluid_mesh = sk.fluid;
    if (md.self_contact.enabled) part.surface = sk.surface;
    for (contact::TactilePoint& pt : part.points) {
      sk.mesh.surface.project(pt.position, pt.normal);  // onto the smooth skin, as the faces' quadrature points
      const std::string& name = sk.mesh.regions[static_cast<std::size_t>(pt.region)];
      auto it = std::find(part.mesh.regions.begin(), part.mesh.regions.end(), name);
      if (it == part.mesh.regions.end()) it = part.mesh.regions.insert(part.mesh.regions.end(), name);
      pt.region = static_cast<int>(it - part.mesh.regions.begin());
    }
    std::size_t k = 0;
    for (const TactileDesc& t : md.tactile) {
      if (t.segment != sk.segment) continue;
      const contact::TactilePoint& pt = part.points[k++];
      const double region = static_cast<double>(regionIndex(region_names, t.region));
      tp.data.insert(tp.data.end(), {pt.position.x(), pt.position.y(), pt.position.z(), region, static_cast<double>(t.ring),
                                     static_cast<double>(pt.face), static_cast<double>(sk.segment)});
    }
    skp.parts.push_back(std::move(part));
  }
  tp.labels = region_names;
  if (n_tactile > 0) cm.statics.push_back(tp);
  // The skins themselves, for drawing the body (analyze): vertices in their segment's frame,
  // and triangles (indices into skin_vertices' rows) with their region (index into labels).
  if (!md.skins.empty()) {
    StaticTable sv{"skin_vertices", {"segment", "x", "y", "z"}, {}, {}};
    StaticTable sf{"skin_faces", {"segment", "v0", "v1", "v2", "region"}, {}, {}};
    for (const SkinDesc& sk : md.skins) {
      const double v0 = static_cast<double>(sv.data.size() / 4);
      for (const Eigen::Vector3d& v : sk.mesh.vertices) sv.data.insert(sv.data.end(), {static_cast<double>(sk.segment), v.x(), v.y(), v.z()});
      for (std::size_t f = 0; f < sk.mesh.triangles.size(); ++f) {
        const Eigen::Vector3i& tr = sk.mesh.triangles[f];
        const int r = sk.mesh.face_region.empty() ? 0 : sk.mesh.face_region[f];
        const double region = sk.mesh.regions.empty() ? -1.0 : static_cast<double>(regionIndex(region_names, sk.mesh.regions[static_cast<std::size_t>(r)]));
        sf.data.insert(sf.data.end(), {static_cast<double>(sk.segment), v0 + tr[0], v0 + tr[1], v0 + tr[2], region});
      }
    }
    sf.labels = region_names;
    cm.statics.push_back(sv);
    cm.statics.push_back(sf);
    if (md.uterus.enabled)
      cm.statics.push_back({"uterus", {"radius", "cx", "cy", "cz"}, {md.uterus.radius, md.uterus.centre.x(), md.uterus.centre.y(), md.uterus.centre.z()}, {}});
    StaticTable segs{"segments", {"index", "parent"}, {}, {}};
    for (std::size_t i = 0; i < md.body.segments.size(); ++i) {
      segs.data.insert(segs.data.end(), {static_cast<double>(i), static_cast<double>(md.body.segments[i].parent)});
      segs.labels.push_back(md.body.segments[i].name);
    }
    cm.statics.push_back(segs);
  }
  skp.wall.radius = md.uterus.enabled ? md.uterus.radius : std::numeric_limits<double>::infinity();
  skp.wall.stiffness = sc.number("wall.stiffness");
  skp.wall.damping = sc.number("wall.damping");
  skp.wall_centre = md.uterus.centre;
  skp.fluid.density = sc.number("fluid.density");
  skp.fluid.drag = sc.number("fluid.drag");
  skp.merkel.p_half = sc.number("merkel.p_half");
  skp.merkel.cutoff_hz = sc.number("merkel.cutoff");
  measureParams(md, sc, skp.measures, cm.report);
  compileSelfContact(md, skp);
  skp.sensors = sc.text("skin.sensors") == "between_steps" ? SensorIntegration::BetweenSteps : SensorIntegration::Solver;
  skp.sensor_tol = sc.number("skin.sensor_tol");
  skp.sensor_refine = static_cast<int>(sc.integer("skin.sensor_refine"));

  // The spinal circuit: one unit per muscle (MODEL.md §5), the wiring from the model file, the
  // experiment's parameters from the scenario.
  SpinalCircuitParams cp;
  if (n_muscles > 0) {
    const CircuitDesc& c = md.circuit;
    cp.units = n_muscles;
    cp.tactile = n_tactile;
    cp.oscillator.tau = sc.number("neuro.osc_tau");
    cp.oscillator.delta = sc.number("neuro.osc_delta");
    cp.oscillator.epsilon = sc.number("neuro.osc_epsilon");
    cp.oscillator.a = sc.number("neuro.osc_a");
    cp.oscillator.b = sc.number("neuro.osc_b");
    cp.oscillator.c = sc.number("neuro.osc_c");
    cp.oscillator.i_tonic = sc.number("neuro.i_tonic");
    cp.oscillators_at_rest = sc.text("neuro.osc_start") == "rest";
    const bool quiescent = sc.text("neuro.osc_start") == "quiescent";
    cp.rest_jitter = sc.number("neuro.osc_jitter");
    cp.oscillator.g_no = sc.number("neuro.g_no");
    cp.gains.g_alpha = sc.number("neuro.g_alpha");
    cp.d_alpha = sc.number("neuro.d_alpha");
    cp.single_precision_drives = sc.text("neuro.tactile_precision") == "single";
    cp.d_no = sc.number("neuro.d_no");
    cp.d_lr = sc.number("neuro.d_lr");
    cp.afferent_delay = c.afferent_delay;
    const std::string m2a = sc.text("neuro.muscle_to_alpha");
    const bool muscle_to_alpha = m2a == "model" ? c.muscle_to_alpha : m2a == "on";
    cp.gains.ia_to_alpha = muscle_to_alpha ? c.ia_to_alpha : 0.0;
    cp.gains.ib_to_alpha = muscle_to_alpha ? c.ib_to_alpha : 0.0;
    cp.gains.alpha_to_gamma = c.alpha_to_gamma;
    cp.gains.ia_to_s0 = c.ia_to_s0;
    cp.gains.s0_to_no = c.s0_to_no;
    cp.gains.muscle_offset = c.muscle_offset;
    cp.learn = sc.flag("learning.enabled");
    cp.learning.eta = sc.number("learning.eta");
    cp.learning.window = sc.number("learning.window");
    cp.learning.interval = sc.number("learning.interval");
    cp.learning.exponential_mean = sc.text("learning.mean") == "exponential";
    if (cp.learn && cp.learning.window < cp.learning.interval)
      throw InputError(sc.origin() + ": key 'learning.window' must be at least 'learning.interval'");
    const bool balanced = sc.text("muscles.natural_length") == "balanced";
    if (balanced && !quiescent)
      throw InputError(sc.origin() + ": key 'muscles.natural_length' = \"balanced\" needs 'neuro.osc_start' = \"quiescent\"");
    if (quiescent) quiescentStart(md, *mb, balanced, mp, cp, cm.report);
  }
  if (n_muscles > 0) {
    // `group`: an index into the table's labels, the model's muscle groups in order of appearance.
    StaticTable mt{"muscles", {"azimuth_deg", "l0", "f_max", "insertion_segment", "insertion_x", "insertion_y", "insertion_z", "group"}, {}, {}};
    for (std::size_t j = 0; j < n_muscles; ++j) {
      const MusclePointDesc& ins = md.muscles[j].path.back();
      double az = std::atan2(ins.position.y(), ins.position.x()) * 180.0 / M_PI;
      if (az < 0) az += 360.0;
      const std::string& g = md.muscles[j].group;
      auto it = std::find(mt.labels.begin(), mt.labels.end(), g);
      if (it == mt.labels.end()) it = mt.labels.insert(mt.labels.end(), g);
      mt.data.insert(mt.data.end(), {az, mp.muscles[j].params.l0, mp.muscles[j].params.f_max, static_cast<double>(ins.segment),
                                     ins.position.x(), ins.position.y(), ins.position.z(),
                                     static_cast<double>(it - mt.labels.begin())});
    }
    cm.statics.push_back(mt);
  }

  std::vector<Site> sites;
  for (const SiteDesc& s : md.sites)
    sites.push_back({s.name, s.segment < 0 ? Site::kGround : static_cast<std::size_t>(s.segment), s.position});
  cm.engine = std::make_unique<Engine>(std::move(mb));
  cm.engine->setSites(std::move(sites));
  if (n_muscles > 0) {
    cm.engine->addBlock(std::make_unique<MuscleBankBlock>(mp));
    cm.engine->addBlock(std::make_unique<SpinalCircuitBlock>(cp));
  }
  // A skin with nothing to feel (no wall, no fluid, no sensors) would cost an RHS stage for zero
  // forces: left out.
  const bool skin_acts = md.uterus.enabled || skp.fluid.density * skp.fluid.drag > 0 || n_tactile > 0 || skp.self_contact;
  const SkinBlock* skin = nullptr;
  if (!md.skins.empty() && skin_acts) {
    auto block = std::make_unique<SkinBlock>(skp);
    skin = block.get();
    cm.engine->addBlock(std::move(block));
  }
  std::vector<ScriptedTorque> torques = scriptedTorques(sc, cm.engine->multibody());
  if (!torques.empty()) {
    std::ostringstream tr;
    for (const ScriptedTorque& t : torques)
      tr << "torque " << t.name << ": " << cm.engine->multibody().speedNames()[t.mobility] << ", "
         << sc.text("torque." + t.name + ".shape") << ", amplitude " << t.amplitude << " N·m, from " << t.start << " s"
         << (t.stop > 0 ? " to " + formatValue(t.stop) + " s" : std::string(" on")) << "\n";
    cm.engine->addBlock(std::make_unique<TorqueActuatorBlock>(std::move(torques)));
    cm.report += tr.str();
  }
  cm.report = describeBuilt(md, mp, cm.engine->multibody()) + cm.report;
  if (skin) cm.report += describeSelfContact(md, *skin);
  // How the initial posture fits the uterus (the self-penetration check is `fetalsim info`'s:
  // it costs seconds on the fetus, too much for every run).
  if (md.uterus.enabled && !md.skins.empty())
    cm.report += describePostureCheck(md, checkInitialPosture(md, cm.engine->multibody(), false));
  desc << "model '" << md.name << "' (" << md.origin << "): " << md.body.segments.size() << " segments, " << n_muscles
       << " muscles, " << md.skins.size() << " skins (" << (skin ? skin->faces() : 0) << " physics faces, "
       << (skin ? skin->fluidFaces() : 0) << " fluid faces), " << n_tactile
       << " tactile points, " << md.sites.size() << " sites";
  if (n_muscles > 0) {  // the circuit's settings: only a model with muscles has one
    desc << "; I_tonic " << cp.oscillator.i_tonic;
    if (n_tactile > 0) desc << ", G_alpha " << cp.gains.g_alpha << ", G_NO " << cp.oscillator.g_no;
    desc << ", Ib in " << sc.text("neuro.tendon_organ_units") << ", learning "
         << (cp.learn ? "on" : "frozen") << (cp.gains.ia_to_alpha == 0.0 && cp.gains.ib_to_alpha == 0.0 ? ", no muscle-to-alpha paths (M10 III-D)" : "");
  }
}

// Per-state absolute tolerances (solver.atol_scale, solver.block_atol); empty: the scalar
// solver.atol for every state, as CVODE's scalar tolerance.
std::vector<double> absoluteTolerances(const Scenario& sc, const Engine& engine) {
  const double scale = sc.number("solver.atol_scale");
  const std::string& spec = sc.text("solver.block_atol");
  if (!(scale > 0) && spec.find_first_not_of(" \t") == std::string::npos) return {};
  std::vector<double> atol = engine.stateScales();
  for (double& a : atol) a = scale > 0 ? scale * a : sc.number("solver.atol");
  // The blocks that can be named, with their slices.
  std::vector<std::pair<std::string, Slice>> names;
  if (engine.hasMultibody()) {
    names.emplace_back("q", engine.qSlice());
    names.emplace_back("u", engine.uSlice());
  }
  for (std::size_t i = 0; i < engine.numBlocks(); ++i) names.emplace_back(engine.block(i).name(), engine.blockSlice(i));
  const std::string where = sc.origin() + ": key 'solver.block_atol' = \"" + spec + "\"";
  std::size_t pos = 0;
  while (pos < spec.size()) {
    std::size_t end = spec.find(',', pos);
    if (end == std::string::npos) end = spec.size();
    const std::string item = spec.substr(pos, end - pos);
    pos = end + 1;
    const auto b = item.find_first_not_of(" \t");
    if (b == std::string::npos) continue;
    const auto e = item.find_last_not_of(" \t");
    const std::string entry = item.substr(b, e - b + 1);
    const auto eq = entry.find('=');
    if (eq == std::string::npos) throw InputError(where + ": '" + entry + "' is not name=value");
    std::string name = entry.substr(0, eq), value = entry.substr(eq + 1);
    name.erase(name.find_last_not_of(" \t") + 1);
    value.erase(0, value.find_first_not_of(" \t"));
    double v = 0;
    std::size_t used = 0;
    try {
      v = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != value.size() || !(v >= 1e-16 && v <= 1.0))
      throw InputError(where + ": the value of '" + name + "' must be a number in [1e-16, 1], not '" + value + "'");
    bool found = false;
    std::string known;
    for (const auto& [n, slice] : names) {
      known += (known.empty() ? "" : ", ") + n;
      if (n != name) continue;
      found = true;
      std::fill(atol.begin() + static_cast<long>(slice.offset), atol.begin() + static_cast<long>(slice.offset + slice.size), v);
    }
    if (!found) throw InputError(where + ": this model has no block '" + name + "' (its blocks: " + known + ")");
  }
  return atol;
}

// A choice key's value as its enum: every name the schema allows has its entry here, and a
// name without one is refused (naming the key), never mapped to a default.
template <class E>
E choiceOf(const Scenario& sc, const std::string& key, std::initializer_list<std::pair<const char*, E>> names) {
  const std::string& v = sc.text(key);
  std::string known;
  for (const auto& [name, e] : names) {
    if (v == name) return e;
    known += (known.empty() ? "" : ", ") + std::string(name);
  }
  throw InputError(sc.origin() + ": key '" + key + "' = \"" + v + "\" is not one of " + known);
}

SolverOptions solverOptions(const Scenario& sc) {
  SolverOptions o;
  o.method = choiceOf<Method>(sc, "solver.method",
                              {{"adams", Method::Adams},
                               {"bdf", Method::Bdf},
                               {"rk_merson", Method::RkMerson},
                               {"cpodes_bdf", Method::CpodesBdf},
                               {"cpodes_adams", Method::CpodesAdams},
                               {"semi_implicit_euler", Method::SemiImplicitEuler}});
  o.fixed_step = sc.number("solver.fixed_step");
  o.linear_solver = choiceOf<LinearSolver>(sc, "solver.linear_solver",
                                           {{"dense", LinearSolver::Dense},
                                            {"spgmr", LinearSolver::Spgmr},
                                            {"block", LinearSolver::Block},
                                            {"structured", LinearSolver::Structured}});
  o.iteration = choiceOf<Iteration>(
      sc, "solver.iteration",
      {{"auto", Iteration::Auto}, {"fixed_point", Iteration::FixedPoint}, {"newton", Iteration::Newton}});
  o.rtol = sc.number("solver.rtol");
  o.atol = sc.number("solver.atol");
  o.max_step = sc.number("solver.max_step");
  o.initial_step = sc.number("solver.initial_step");
  o.max_num_steps = static_cast<long>(sc.integer("solver.max_steps"));
  o.max_order = static_cast<int>(sc.integer("solver.max_order"));
  o.jacobian_max_age = static_cast<long>(sc.integer("solver.jacobian_max_age"));
  o.linearised_jacobian_columns = sc.text("solver.jacobian_columns") == "linearised";
  if (o.max_order > 5 && o.method == Method::Bdf)
    throw InputError(sc.origin() + ": key 'solver.max_order' = " + std::to_string(o.max_order) +
                     " is out of range for BDF: must be 0..5");
  return o;
}

}  // namespace

namespace {
CompiledModel compileModel(const Scenario& sc);
}  // namespace

CompiledModel compile(const Scenario& sc) {
  InputFileScope inputs;
  CompiledModel cm = compileModel(sc);
  cm.input_files = inputs.files();
  return cm;
}

namespace {
CompiledModel compileModel(const Scenario& sc) {
  CompiledModel cm;
  cm.seed = static_cast<std::uint64_t>(sc.integer("run.seed"));
  const std::string& kind = sc.text("model.kind");
  std::ostringstream desc;
  try {
    if (kind == "delay_equation") {
      if (!sc.torqueNames().empty())
        throw InputError(sc.origin() + ": key 'torque." + sc.torqueNames().front() + ".*': the delay equation has no body to drive");
      cm.engine = std::make_unique<Engine>(nullptr);
      LinearDelayParams p;
      p.name = "dde";
      p.a = sc.number("delay.a");
      p.z0 = sc.number("delay.z0");
      p.terms.push_back({"dde.z", sc.number("delay.delay"), sc.number("delay.gain")});
      cm.engine->addBlock(std::make_unique<LinearDelayBlock>(p));
      desc << "delay equation: dz/dt = " << p.a << "·z(t) + " << p.terms[0].gain << "·z(t - "
           << p.terms[0].delay << "), z = " << p.z0 << " for t <= 0";
    } else {
      const std::string& file = sc.text("model.file");
      if (file.empty())
        throw InputError(sc.origin() + ": key 'model.file' is required: the model description (a model file or MJCF)");
      const ModelDescription md = readModelFile(file, sc.text("model.keyframe"));
      buildFromDescription(md, sc, cm, desc);
      if (kind == "delayed_feedback") {
        // The body's first segment's angle, delayed, drives dz/dt = gain·angle(t − delay).
        LinearDelayParams p;
        p.name = "dde";
        p.terms.push_back({"multibody." + md.body.segments[0].name + ".angle", sc.number("feedback.delay"), sc.number("feedback.gain")});
        cm.engine->addBlock(std::make_unique<LinearDelayBlock>(p));
        desc << "; delayed feedback dz/dt = " << p.terms[0].gain << "·angle(t - " << p.terms[0].delay << ")";
      }
    }
    cm.engine->finalize();
  } catch (const std::invalid_argument& e) {
    throw InputError(sc.origin() + ": model '" + kind + "': " + e.what());
  }
  cm.description = desc.str();

  RunSettings& rs = cm.settings;
  rs.duration = sc.number("run.duration");
  rs.solver = solverOptions(sc);
  rs.solver.atol_per_state = absoluteTolerances(sc, *cm.engine);
  const double dmin = cm.engine->minDelay();
  if (dmin > 0 && rs.solver.max_step >= dmin)
    throw InputError(sc.origin() + ": key 'solver.max_step' = " + formatValue(rs.solver.max_step) +
                     " must be below the smallest delay of the model, " + formatValue(dmin) + " s");
  if (rs.solver.method == Method::SemiImplicitEuler && dmin > 0 && rs.solver.fixed_step >= dmin)
    throw InputError(sc.origin() + ": key 'solver.fixed_step' = " + formatValue(rs.solver.fixed_step) +
                     " must be below the smallest delay of the model, " + formatValue(dmin) + " s");
  rs.checkpoint_interval = sc.number("output.checkpoint_interval");
  rs.measures_from_steps = sc.text("output.measures_from") == "steps";
  rs.breakpoint_order = static_cast<int>(sc.integer("solver.breakpoint_order"));
  rs.history_step = sc.number("solver.history_step");
  if (dmin > 0 && rs.history_step > 0) {
    // A read at t − D must fall inside the recorded history: the newest sample is at most
    // history_step + one step old.
    const double h_max = rs.solver.max_step > 0 ? rs.solver.max_step : 0.5 * dmin;
    if (rs.history_step + h_max >= dmin)
      throw InputError(sc.origin() + ": key 'solver.history_step' = " + formatValue(rs.history_step) +
                       " plus the largest step " + formatValue(h_max) + " s must stay below the smallest delay " +
                       formatValue(dmin) + " s");
  }
  rs.reinit_after_update = sc.flag("learning.reinit");
  enum class Prec { Mechanics, Structured, None };
  const Prec prec = choiceOf<Prec>(sc, "solver.preconditioner",
                                   {{"mechanics", Prec::Mechanics}, {"structured", Prec::Structured}, {"none", Prec::None}});
  auto structure = [&] {
    for (const GroupedSlice& g : cm.engine->jacobianGroups())
      rs.solver.jacobian_groups.push_back({g.slice.offset, g.slice.size, g.group_size});
  };
  if (rs.solver.newton() && rs.solver.linear_solver == LinearSolver::Spgmr && prec != Prec::None &&
      cm.engine->hasMultibody()) {
    rs.solver.precondition_block = cm.engine->qSlice().size + cm.engine->uSlice().size;
    if (prec == Prec::Structured) {
      rs.solver.structured_preconditioner = true;
      structure();
    }
  }
  const LinearSolver ls = rs.solver.linear_solver;
  if (rs.solver.newton() && (ls == LinearSolver::Block || ls == LinearSolver::Structured)) {
    const char* name = ls == LinearSolver::Block ? "block" : "structured";
    if (!cm.engine->hasMultibody())
      throw InputError(sc.origin() + ": key 'solver.linear_solver' = \"" + name +
                       "\" needs a model with a body (its block is the mechanics, q and u); this model has none: "
                       "use dense or spgmr");
    rs.solver.precondition_block = cm.engine->qSlice().size + cm.engine->uSlice().size;
    if (ls == LinearSolver::Structured) structure();
  }
  // Sampling: each group at the rate its owner declares unless the scenario sets one; a key
  // that names a group the model does not have is refused.
  std::string names;
  for (const auto& g : cm.engine->outputGroups()) {
    const std::string rate = "output." + g.name + ".rate", window = "output." + g.name + ".window";
    rs.sampling.push_back({sc.isDefault(rate) ? g.default_rate : sc.number(rate), sc.isDefault(window) ? g.default_window : sc.number(window)});
    if (g.isReducer() && rs.sampling.back().rate > 0 && !(rs.sampling.back().window > 0))
      throw InputError(sc.origin() + ": key '" + window + "' must be > 0: the group '" + g.name + "' is a window reducer");
    names += (names.empty() ? "" : ", ") + g.name;
  }
  for (const std::string& key : sc.outputGroupKeys()) {
    const std::string group = key.substr(7, key.rfind('.') - 7);
    bool found = false;
    for (const auto& g : cm.engine->outputGroups()) found = found || g.name == group;
    if (!found)
      throw InputError(sc.origin() + ": key '" + key + "': this model has no output group '" + group + "' (its groups: " + names + ")");
  }
  return cm;
}
}  // namespace

void resolveOutputKeys(Scenario& sc, const CompiledModel& cm) {
  // The scripted torques' fields that the scenario leaves at their defaults, written out.
  for (const std::string& name : sc.torqueNames())
    for (const KeySpec& k : torqueKeySchema()) {
      const std::string key = "torque." + name + k.key.substr(k.key.rfind('.'));
      if (!sc.has(key)) sc.setValue(key, k.default_value, "default");
    }
  const auto& groups = cm.engine->outputGroups();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const std::string rate = "output." + groups[g].name + ".rate", window = "output." + groups[g].name + ".window";
    if (sc.isDefault(rate)) sc.setValue(rate, cm.settings.sampling[g].rate, "model");
    if (sc.isDefault(window)) sc.setValue(window, cm.settings.sampling[g].window, "model");
  }
}

}  // namespace fetalsim::scenarios
