#include "scenarios/models.h"

#include <cmath>
#include <random>
#include <sstream>

#include "contact/skin.h"
#include "dynamics/linear_delay_block.h"
#include "dynamics/muscle_bank_block.h"
#include "dynamics/skin_block.h"
#include "dynamics/spinal_circuit_block.h"

namespace fetalsim::scenarios {

using namespace fetalsim::dynamics;

namespace {

constexpr double kDeg = M_PI / 180.0;

// Inertia about the centre of mass of a solid cylinder along z.
Eigen::Matrix3d cylinderInertia(double mass, double radius, double length) {
  const double ixx = mass * (3 * radius * radius + length * length) / 12.0;
  return Eigen::Vector3d(ixx, ixx, mass * radius * radius / 2).asDiagonal();
}

// Ball-joint limits from the keys <prefix>.limit_swing, limit_twist (deg, either way),
// limit_stiffness and limit_damping.
JointLimits ballLimits(const Scenario& sc, const std::string& prefix) {
  JointLimits L;
  L.enabled = true;
  L.max_swing = sc.number(prefix + ".limit_swing") * kDeg;
  L.max_twist = sc.number(prefix + ".limit_twist") * kDeg;
  L.min_twist = -L.max_twist;
  L.stiffness = sc.number(prefix + ".limit_stiffness");
  L.damping = sc.number(prefix + ".limit_damping");
  return L;
}

// A point mass on a massless rod of length L, hanging from a pin (axis z) under gravity -y,
// released at rest from the amplitude.
BodyDescription pendulum(const Scenario& sc) {
  BodyDescription b;
  b.gravity = {0, -sc.number("pendulum.gravity"), 0};
  Segment s;
  s.name = "pendulum";
  s.mass = sc.number("pendulum.mass");
  s.com = {0, -sc.number("pendulum.length"), 0};
  s.inertia.setZero();
  s.joint = JointType::Pin;
  s.initial_angles[0] = sc.number("pendulum.amplitude") * kDeg;
  b.segments.push_back(s);
  return b;
}

// A chain of uniform solid cylinders along -z, each on a ball joint at its parent's end,
// under gravity -z; initial tilts and spins drawn from the run's seed.
BodyDescription chain(const Scenario& sc, std::mt19937_64& rng) {
  BodyDescription b;
  b.gravity = {0, 0, -sc.number("chain.gravity")};
  const int n = static_cast<int>(sc.integer("chain.segments"));
  const double l = sc.number("chain.segment_length"), m = sc.number("chain.segment_mass"),
               r = sc.number("chain.segment_radius");
  const double tilt = sc.number("chain.initial_tilt") * kDeg, spin = sc.number("chain.initial_spin");
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    Segment s;
    s.name = "seg" + std::to_string(i);
    s.parent = i - 1;
    s.mass = m;
    s.com = {0, 0, -l / 2};
    s.inertia = cylinderInertia(m, r, l);
    s.joint = JointType::Ball;
    if (i > 0) s.X_PF.translation() = Eigen::Vector3d(0, 0, -l);
    const double az = 2 * M_PI * unit(rng), a = tilt * unit(rng);
    s.initial_rotation = a * Eigen::Vector3d(std::cos(az), std::sin(az), 0);
    for (int k = 0; k < 3; ++k) s.initial_speeds[k] = spin * (2 * unit(rng) - 1);
    if (sc.flag("chain.limits")) s.limits = ballLimits(sc, "chain");
    b.segments.push_back(s);
  }
  return b;
}

// A harmonic oscillator: a point mass m at radius r on a pin with a joint spring k, no
// gravity: angle(t) = A·sin(ωt), ω = sqrt(k / (m r²)).
BodyDescription oscillator(const Scenario& sc) {
  BodyDescription b;
  Segment s;
  s.name = "oscillator";
  s.mass = sc.number("feedback.mass");
  const double r = sc.number("feedback.radius");
  s.com = {r, 0, 0};
  s.inertia.setZero();
  s.joint = JointType::Pin;
  const double omega = std::sqrt(sc.number("feedback.stiffness") / (s.mass * r * r));
  s.initial_speeds[0] = sc.number("feedback.amplitude") * omega;
  s.springs.push_back({0, sc.number("feedback.stiffness"), 0.0, 0.0});
  b.segments.push_back(s);
  return b;
}

// The one-joint model (MODEL.md §1.1): two cylinders, the lower one ground, the upper one on a
// ball joint at the shared end face (frame origin at the joint, axis +z), 12 muscles at 30°
// around the perimeter from the lower link to the upper one, the skin of the upper link with
// 109 tactile points, the uterine sphere, the fluid, the spinal circuit and learning.
void buildSimple(const Scenario& sc, CompiledModel& cm, std::ostringstream& desc) {
  const double r = sc.number("simple.radius"), L = sc.number("simple.length");
  BodyDescription body;
  body.gravity = {0, 0, -sc.number("simple.gravity")};
  Segment up;
  up.name = "upper";
  up.mass = sc.number("simple.density") * M_PI * r * r * L;
  up.com = {0, 0, L / 2};
  up.inertia = cylinderInertia(up.mass, r, L);
  up.joint = JointType::Ball;
  up.limits = ballLimits(sc, "simple");
  body.segments.push_back(up);
  auto mb = std::make_unique<Multibody>(body);

  // Muscles: natural length = path length in the initial (upright) posture (CHOICE).
  MuscleBankParams mp;
  const double hu = sc.number("simple.attach_upper"), hl = sc.number("simple.attach_lower");
  {
    std::vector<double> q(mb->nq()), u(mb->nu());
    mb->initialState(q.data(), u.data());
    auto scratch = mb->makeScratch();
    BodyKinematics kin;
    kin.resize(mb->segments());
    std::vector<double> qdot(mb->nq());
    mb->setPositions(*scratch, 0.0, q.data(), kin);
    mb->setVelocities(*scratch, u.data(), kin, qdot.data());
    for (int j = 0; j < 12; ++j) {
      const double az = j * 30.0 * kDeg;
      MuscleSpec m;
      m.name = "m" + std::to_string(j);
      m.path.push_back({-1, Eigen::Vector3d(r * std::cos(az), r * std::sin(az), -hl)});
      m.path.push_back({0, Eigen::Vector3d(r * std::cos(az), r * std::sin(az), hu)});
      m.params.f_max = sc.number("simple.f_max");
      double len;
      pathLengthAndRate(m.path, kin, &len, nullptr);
      m.params.l0 = len;
      // KS06's heterogeneous body: three muscles 120° apart are shorter, hence stretched and
      // passively tense in the upright posture (MODEL.md §1.1).
      if (sc.flag("simple.heterogeneous") && j % 4 == 0) m.params.l0 = sc.number("simple.heterogeneous_l0");
      mp.muscles.push_back(m);
    }
  }
  mp.tendon.units = sc.text("neuro.tendon_organ_units") == "nA" ? muscles::TendonOrganUnits::NanoAmpere
                                                               : muscles::TendonOrganUnits::Normalised;

  // Skin of the upper link and its 109 tactile points.
  SkinParams skp;
  SkinPart part;
  part.segment = 0;
  part.mesh = contact::cylinderSkin(r, L, static_cast<int>(sc.integer("skin.around")),
                                    static_cast<int>(sc.integer("skin.along")), static_cast<int>(sc.integer("skin.rings")));
  part.points = contact::simpleModelTactilePoints(r, L, sc.text("simple.tactile_layout") == "uniform");
  contact::attachToFaces(part.mesh, part.points);
  const std::size_t n_tactile = part.points.size();
  StaticTable tp{"tactile_points", {"x", "y", "z", "region_top", "ring", "face"}, {}};
  for (const auto& pt : part.points)
    tp.data.insert(tp.data.end(), {pt.position.x(), pt.position.y(), pt.position.z(),
                                   pt.region == contact::TactileRegion::Top ? 1.0 : 0.0,
                                   static_cast<double>(pt.ring), static_cast<double>(pt.face)});
  cm.statics.push_back(tp);
  StaticTable mt{"muscles", {"azimuth_deg", "l0", "f_max"}, {}};
  for (std::size_t j = 0; j < mp.muscles.size(); ++j)
    mt.data.insert(mt.data.end(), {30.0 * static_cast<double>(j), mp.muscles[j].params.l0, mp.muscles[j].params.f_max});
  cm.statics.push_back(mt);
  skp.parts.push_back(std::move(part));
  skp.wall.radius = sc.number("simple.wall_radius");
  skp.wall.stiffness = sc.number("wall.stiffness");
  skp.wall.damping = sc.number("wall.damping");
  skp.wall_centre = Eigen::Vector3d(0, 0, sc.number("simple.wall_height"));
  skp.fluid.density = sc.number("fluid.density");
  skp.fluid.drag = sc.number("fluid.drag");
  skp.merkel.p_half = sc.number("merkel.p_half");
  skp.merkel.cutoff_hz = sc.number("merkel.cutoff");

  SpinalCircuitParams cp;
  cp.units = 12;
  cp.tactile = n_tactile;
  cp.oscillator.tau = sc.number("neuro.osc_tau");
  cp.oscillator.delta = sc.number("neuro.osc_delta");
  cp.oscillator.epsilon = sc.number("neuro.osc_epsilon");
  cp.oscillator.a = sc.number("neuro.osc_a");
  cp.oscillator.b = sc.number("neuro.osc_b");
  cp.oscillator.c = sc.number("neuro.osc_c");
  cp.oscillator.i_tonic = sc.number("neuro.i_tonic");
  cp.oscillator.g_no = sc.number("neuro.g_no");
  cp.g_alpha = sc.number("neuro.g_alpha");
  cp.d_alpha = sc.number("neuro.d_alpha");
  cp.d_no = sc.number("neuro.d_no");
  cp.d_lr = sc.number("neuro.d_lr");
  cp.learn = sc.flag("learning.enabled");
  cp.eta = sc.number("learning.eta");
  cp.window = sc.number("learning.window");
  cp.interval = sc.number("learning.interval");
  cp.exponential_mean = sc.text("learning.mean") == "exponential";
  if (cp.learn && cp.window < cp.interval)
    throw InputError(sc.origin() + ": key 'learning.window' must be at least 'learning.interval'");

  cm.engine = std::make_unique<Engine>(std::move(mb));
  cm.engine->addBlock(std::make_unique<MuscleBankBlock>(mp));
  cm.engine->addBlock(std::make_unique<SpinalCircuitBlock>(cp));
  cm.engine->addBlock(std::make_unique<SkinBlock>(skp));
  desc << "simple: one-joint model, 12 muscles" << (sc.flag("simple.heterogeneous") ? " (heterogeneous, KS06)" : "")
       << ", " << n_tactile << " tactile points ("
       << sc.text("simple.tactile_layout") << "), I_tonic " << cp.oscillator.i_tonic << ", Ib in "
       << sc.text("neuro.tendon_organ_units") << ", learning " << (cp.learn ? "on" : "frozen");
}

SolverOptions solverOptions(const Scenario& sc) {
  SolverOptions o;
  o.method = sc.text("solver.method") == "bdf" ? Method::Bdf : Method::Adams;
  o.linear_solver = sc.text("solver.linear_solver") == "spgmr" ? LinearSolver::Spgmr : LinearSolver::Dense;
  const std::string it = sc.text("solver.iteration");
  o.iteration = it == "newton" ? Iteration::Newton : it == "fixed_point" ? Iteration::FixedPoint : Iteration::Auto;
  o.rtol = sc.number("solver.rtol");
  o.atol = sc.number("solver.atol");
  o.max_step = sc.number("solver.max_step");
  o.initial_step = sc.number("solver.initial_step");
  o.max_num_steps = static_cast<long>(sc.integer("solver.max_steps"));
  o.max_order = static_cast<int>(sc.integer("solver.max_order"));
  if (o.max_order > 5 && o.method == Method::Bdf)
    throw InputError(sc.origin() + ": key 'solver.max_order' = " + std::to_string(o.max_order) +
                     " is out of range for BDF: must be 0..5");
  return o;
}

}  // namespace

CompiledModel compile(const Scenario& sc) {
  CompiledModel cm;
  cm.seed = static_cast<std::uint64_t>(sc.integer("run.seed"));
  std::mt19937_64 rng(cm.seed);  // the body's random draws (a separate stream from the run's)
  const std::string& kind = sc.text("model.kind");
  std::ostringstream desc;
  try {
    if (kind == "pendulum") {
      cm.engine = std::make_unique<Engine>(std::make_unique<Multibody>(pendulum(sc)));
      desc << "pendulum: point mass on a rod, pin joint, released from "
           << sc.number("pendulum.amplitude") << " deg";
    } else if (kind == "chain") {
      cm.engine = std::make_unique<Engine>(std::make_unique<Multibody>(chain(sc, rng)));
      desc << "chain: " << sc.integer("chain.segments") << " cylinders on ball joints under gravity";
    } else if (kind == "delay_equation") {
      cm.engine = std::make_unique<Engine>(nullptr);
      LinearDelayParams p;
      p.name = "dde";
      p.a = sc.number("delay.a");
      p.z0 = sc.number("delay.z0");
      p.terms.push_back({"dde.z", sc.number("delay.delay"), sc.number("delay.gain")});
      cm.engine->addBlock(std::make_unique<LinearDelayBlock>(p));
      desc << "delay equation: dz/dt = " << p.a << "·z(t) + " << p.terms[0].gain << "·z(t - "
           << p.terms[0].delay << "), z = " << p.z0 << " for t <= 0";
    } else if (kind == "simple") {
      buildSimple(sc, cm, desc);
    } else {  // delayed_feedback
      cm.engine = std::make_unique<Engine>(std::make_unique<Multibody>(oscillator(sc)));
      LinearDelayParams p;
      p.name = "dde";
      p.terms.push_back({"multibody.oscillator.angle", sc.number("feedback.delay"), sc.number("feedback.gain")});
      cm.engine->addBlock(std::make_unique<LinearDelayBlock>(p));
      desc << "delayed feedback: harmonic pin oscillator; dz/dt = " << p.terms[0].gain
           << "·angle(t - " << p.terms[0].delay << ")";
    }
    cm.engine->finalize();
  } catch (const std::invalid_argument& e) {
    throw InputError(sc.origin() + ": model '" + kind + "': " + e.what());
  }
  cm.description = desc.str();

  RunSettings& rs = cm.settings;
  rs.duration = sc.number("run.duration");
  rs.solver = solverOptions(sc);
  const double dmin = cm.engine->minDelay();
  if (dmin > 0 && rs.solver.max_step >= dmin)
    throw InputError(sc.origin() + ": key 'solver.max_step' = " + formatValue(rs.solver.max_step) +
                     " must be below the smallest delay of the model, " + formatValue(dmin) + " s");
  rs.checkpoint_interval = sc.number("output.checkpoint_interval");
  rs.breakpoint_order = static_cast<int>(sc.integer("solver.breakpoint_order"));
  rs.reinit_after_update = sc.flag("learning.reinit");
  if (rs.solver.newton() && rs.solver.linear_solver == LinearSolver::Spgmr &&
      sc.text("solver.preconditioner") == "mechanics" && cm.engine->hasMultibody())
    rs.solver.precondition_block = cm.engine->qSlice().size + cm.engine->uSlice().size;
  for (const auto& g : cm.engine->outputGroups()) {
    const KeySpec* k = findKey("output." + g.name + ".rate");
    if (!k) throw std::logic_error("output group '" + g.name + "' has no sampling keys");
    rs.sampling.push_back({sc.number("output." + g.name + ".rate"), sc.number("output." + g.name + ".window")});
  }
  return cm;
}

}  // namespace fetalsim::scenarios
