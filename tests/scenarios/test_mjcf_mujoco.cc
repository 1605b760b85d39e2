// MJCF files read by fetalsim and by MuJoCo 2.2.2 (libmujoco, linked into this executable only):
// the mass properties agree to rounding, and the motion of a passive chain (joint quaternions
// or angles, an end site, the energy), integrated by MuJoCo's RK4 at a small fixed step and by
// fetalsim's CVODE Adams at rtol 1e-10, agrees to a tolerance set from each integrator's own
// measured scatter (MuJoCo dt against dt/2, fetalsim rtol 1e-10 against 1e-11).
//
// Running MuJoCo, Simbody and the static SUNDIALS in one process is also the check that their
// symbols do not clash (DESIGN.md pitfall 2): MuJoCo exports only mj*/mju* names.
#include <doctest/doctest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "dynamics/engine.h"
#include "dynamics/memory_sink.h"
#include "dynamics/multibody.h"
#include "dynamics/simulation.h"
#include "scenarios/mjcf_reader.h"

using namespace fetalsim;

#if !defined(FETALSIM_TEST_DATA) || !defined(FETALSIM_TEST_TMP)
#error "FETALSIM_TEST_DATA (tests/data) and FETALSIM_TEST_TMP (a scratch folder) must be defined"
#endif

namespace {

std::string dataFile(const std::string& name) { return std::string(FETALSIM_TEST_DATA) + "/mjcf/" + name; }

/// One trajectory sampled at 100 Hz: per sample, the joint coordinates in MuJoCo's qpos layout
/// (hinge angle; ball w x y z; free x y z, w x y z), the site's position in ground, the energy.
struct Trajectory {
  std::vector<std::vector<double>> qpos;
  std::vector<Eigen::Vector3d> site;
  std::vector<double> energy;
};

constexpr double kDuration = 1.0;
constexpr int kSamples = 101;  // 0, 0.01, ..., 1 s

struct MujocoModel {
  mjModel* m = nullptr;
  explicit MujocoModel(const std::string& path) {
    char err[1000] = "";
    m = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
    if (!m) FAIL("MuJoCo cannot load " << path << ": " << err);
  }
  ~MujocoModel() { mj_deleteModel(m); }
};

/// MuJoCo: RK4 at step dt from keyframe 0, contact disabled by the file.
Trajectory runMujoco(const std::string& path, const std::string& site, double dt) {
  MujocoModel mm(path);
  mjModel* m = mm.m;
  m->opt.timestep = dt;
  m->opt.integrator = mjINT_RK4;
  m->opt.enableflags |= mjENBL_ENERGY;
  mjData* d = mj_makeData(m);
  mj_resetDataKeyframe(m, d, 0);
  mj_normalizeQuat(m, d->qpos);
  const int s = mj_name2id(m, mjOBJ_SITE, site.c_str());
  REQUIRE(s >= 0);
  const long per_sample = std::lround(0.01 / dt);
  Trajectory tr;
  for (int k = 0; k < kSamples; ++k) {
    if (k > 0)
      for (long i = 0; i < per_sample; ++i) mj_step(m, d);
    mj_forward(m, d);
    mj_energyPos(m, d);
    mj_energyVel(m, d);
    tr.qpos.emplace_back(d->qpos, d->qpos + m->nq);
    tr.site.emplace_back(d->site_xpos[3 * s], d->site_xpos[3 * s + 1], d->site_xpos[3 * s + 2]);
    tr.energy.push_back(d->energy[0] + d->energy[1]);
  }
  mj_deleteData(d);
  return tr;
}

/// fetalsim: the description's Multibody in an Engine, CVODE Adams at rtol into memory.
Trajectory runFetalsim(const scenarios::ModelDescription& desc, const std::string& site, double rtol) {
  dynamics::Engine engine(std::make_unique<dynamics::Multibody>(desc.body));
  engine.finalize();
  dynamics::RunSettings rs;
  rs.duration = kDuration;
  rs.solver.method = dynamics::Method::Adams;
  rs.solver.rtol = rtol;
  rs.solver.atol = rtol * 1e-2;
  for (std::size_t g = 0; g < engine.outputGroups().size(); ++g) rs.sampling.push_back({100.0, 0.0});
  dynamics::Simulation sim(engine, rs, 1);
  dynamics::MemorySink sink(engine.outputGroups());
  sim.start();
  sim.run(sink, "");

  const auto& mb = engine.multibody();
  auto scratch = mb.makeScratch();
  dynamics::BodyKinematics kin;
  kin.resize(mb.segments());
  const scenarios::SiteDesc* sd = nullptr;
  for (const auto& s : desc.sites)
    if (s.name == site) sd = &s;
  REQUIRE(sd);
  const std::size_t nq = mb.nq();
  REQUIRE(sink.times(0).size() == kSamples);
  Trajectory tr;
  std::vector<double> q(nq);
  for (std::size_t r = 0; r < sink.times(0).size(); ++r) {
    for (std::size_t c = 0; c < nq; ++c) q[c] = sink.at(0, r, c);
    mb.setPositions(*scratch, sink.times(0)[r], q.data(), kin);
    const auto seg = static_cast<std::size_t>(sd->segment);
    tr.site.push_back(kin.p_WB(seg) + kin.R_WB(seg) * sd->position);
    // Simbody's order per joint (free: quaternion, then position) into MuJoCo's.
    std::vector<double> qpos;
    std::size_t i = 0;
    for (const auto& sgm : desc.body.segments) {
      switch (sgm.joint) {
        case dynamics::JointType::Pin:
          qpos.push_back(q[i]);
          i += 1;
          break;
        case dynamics::JointType::Ball:
          qpos.insert(qpos.end(), &q[i], &q[i] + 4);
          i += 4;
          break;
        case dynamics::JointType::Free:
          qpos.insert(qpos.end(), &q[i + 4], &q[i] + 7);
          qpos.insert(qpos.end(), &q[i], &q[i] + 4);
          i += 7;
          break;
        case dynamics::JointType::Universal:
          qpos.insert(qpos.end(), &q[i], &q[i] + 2);
          i += 2;
          break;
        case dynamics::JointType::Weld:
          break;
      }
    }
    tr.qpos.push_back(qpos);
    tr.energy.push_back(sink.at(2, r, 5));  // energy group: kinetic, gravity, limits, springs, contact, total
  }
  return tr;
}

/// Largest differences between two trajectories: joint coordinates (quaternions normalised and
/// compared up to sign, as rotations), site positions, energies.
struct Difference {
  double q = 0, site = 0, energy = 0;
};

Difference compare(const scenarios::ModelDescription& desc, const Trajectory& a, const Trajectory& b) {
  Difference d;
  for (std::size_t k = 0; k < a.qpos.size(); ++k) {
    std::size_t i = 0;
    for (const auto& s : desc.body.segments) {
      auto quatDiff = [&](std::size_t at) {
        Eigen::Vector4d p(&a.qpos[k][at]), r(&b.qpos[k][at]);
        p.normalize();
        r.normalize();
        return std::min((p - r).norm(), (p + r).norm());
      };
      if (s.joint == dynamics::JointType::Pin || s.joint == dynamics::JointType::Universal) {
        const std::size_t n = s.joint == dynamics::JointType::Pin ? 1 : 2;
        for (std::size_t c = 0; c < n; ++c)
          d.q = std::max(d.q, std::abs(a.qpos[k][i + c] - b.qpos[k][i + c]));
        i += n;
      } else if (s.joint == dynamics::JointType::Ball) {
        d.q = std::max(d.q, quatDiff(i));
        i += 4;
      } else if (s.joint == dynamics::JointType::Free) {
        for (int c = 0; c < 3; ++c) d.q = std::max(d.q, std::abs(a.qpos[k][i + c] - b.qpos[k][i + c]));
        d.q = std::max(d.q, quatDiff(i + 3));
        i += 7;
      }
    }
    d.site = std::max(d.site, (a.site[k] - b.site[k]).norm());
    d.energy = std::max(d.energy, std::abs(a.energy[k] - b.energy[k]));
  }
  return d;
}

double energyDrift(const Trajectory& t) {
  double e = 0;
  for (double x : t.energy) e = std::max(e, std::abs(x - t.energy.front()));
  return e;
}

/// Mass, centre of mass and inertia (about the com, body axes) of every body against MuJoCo's
/// compiled model (body_mass, body_ipos, body_iquat and the principal body_inertia).
void checkMassProperties(const std::string& file) {
  const auto desc = scenarios::readMjcf(dataFile(file));
  MujocoModel mm(dataFile(file));
  const mjModel* m = mm.m;
  double e_mass = 0, e_com = 0, e_moments = 0, e_full = 0;  // largest relative errors (com: m)
  REQUIRE(m->nbody == static_cast<int>(desc.body.segments.size()) + 1);
  for (int b = 1; b < m->nbody; ++b) {
    const auto& s = desc.body.segments[static_cast<std::size_t>(b - 1)];
    INFO(file << " body " << s.name);
    CHECK(std::string(mj_id2name(m, mjOBJ_BODY, b)) == s.name);
    CHECK(m->body_parentid[b] == s.parent + 1);
    CHECK(std::abs(m->body_mass[b] - s.mass) <= 1e-12 * s.mass);
    const Eigen::Vector3d ipos(m->body_ipos + 3 * b);
    CHECK((ipos - s.com).norm() <= 1e-12);
    const mjtNum* iq = m->body_iquat + 4 * b;
    const Eigen::Matrix3d R = Eigen::Quaterniond(iq[0], iq[1], iq[2], iq[3]).toRotationMatrix();
    const Eigen::Matrix3d I = R * Eigen::Vector3d(m->body_inertia + 3 * b).asDiagonal() * R.transpose();
    // MuJoCo keeps the principal moments and axes only (mju_eig3, Jacobi rotations that stop
    // at a tolerance): the moments agree to rounding; the axes as far as MuJoCo's
    // eigendecomposition converged (measured 7e-8 relative, on the arm whose two largest
    // moments differ by 0.5 %).
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(s.inertia);
    Eigen::Vector3d moments(m->body_inertia + 3 * b);
    std::sort(moments.data(), moments.data() + 3);
    CHECK((eig.eigenvalues() - moments).norm() <= 1e-12 * moments.norm());
    CHECK((I - s.inertia).norm() <= 1e-7 * s.inertia.norm());
    e_mass = std::max(e_mass, std::abs(m->body_mass[b] - s.mass) / s.mass);
    e_com = std::max(e_com, (ipos - s.com).norm());
    e_moments = std::max(e_moments, (eig.eigenvalues() - moments).norm() / moments.norm());
    e_full = std::max(e_full, (I - s.inertia).norm() / s.inertia.norm());
  }
  std::printf(
      "%s mass properties against MuJoCo, largest: mass %.1e (rel), com %.1e m, principal moments %.1e "
      "(rel), inertia matrix %.1e (rel)\n",
      file.c_str(), e_mass, e_com, e_moments, e_full);
}

/// The description with MuJoCo's compiled inertia (its principal moments and axes) in place of
/// the reader's: the comparison of the motion then tests kinematics and dynamics alone.
scenarios::ModelDescription withMujocoInertia(scenarios::ModelDescription desc, const std::string& file) {
  MujocoModel mm(dataFile(file));
  for (int b = 1; b < mm.m->nbody; ++b) {
    auto& s = desc.body.segments[static_cast<std::size_t>(b - 1)];
    const mjtNum* iq = mm.m->body_iquat + 4 * b;
    const Eigen::Matrix3d R = Eigen::Quaterniond(iq[0], iq[1], iq[2], iq[3]).toRotationMatrix();
    s.inertia = R * Eigen::Vector3d(mm.m->body_inertia + 3 * b).asDiagonal() * R.transpose();
  }
  return desc;
}

/// Richardson extrapolation of runs at steps h (a) and h/2 (b) of an integrator of order p:
/// b + (b − a)/(2^p − 1), quaternions renormalised.
Trajectory extrapolate(const scenarios::ModelDescription& desc, const Trajectory& a, const Trajectory& b,
                       int p) {
  const double f = 1.0 / (std::pow(2.0, p) - 1.0);
  Trajectory x = b;
  for (std::size_t k = 0; k < b.qpos.size(); ++k) {
    for (std::size_t i = 0; i < b.qpos[k].size(); ++i) x.qpos[k][i] += f * (b.qpos[k][i] - a.qpos[k][i]);
    std::size_t i = 0;
    for (const auto& s : desc.body.segments) {
      if (s.joint == dynamics::JointType::Pin) i += 1;
      if (s.joint == dynamics::JointType::Universal) i += 2;
      if (s.joint == dynamics::JointType::Ball) {
        Eigen::Map<Eigen::Vector4d>(&x.qpos[k][i]).normalize();
        i += 4;
      }
      if (s.joint == dynamics::JointType::Free) {
        Eigen::Map<Eigen::Vector4d>(&x.qpos[k][i + 3]).normalize();
        i += 7;
      }
    }
    x.site[k] += f * (b.site[k] - a.site[k]);
    x.energy[k] += f * (b.energy[k] - a.energy[k]);
  }
  return x;
}

/// The run comparison of one file. MuJoCo at dt = 1e-5, 5e-6, 2.5e-6: the ratio of successive
/// differences gives its order (`order`, checked), and Richardson extrapolation of the two
/// finest runs its reference. fetalsim at rtol 1e-10 and 1e-11 (scatter), with MuJoCo's
/// compiled inertia (`tol`) and with the reader's own (`tol_reader`, which also carries the
/// difference of MuJoCo's principal axes). The figures are printed for docs/mjcf.md.
void checkMotion(const std::string& file, const std::string& site, int order, double tol, double tol_reader) {
  const auto desc_reader = scenarios::readMjcf(dataFile(file));
  const auto desc = withMujocoInertia(desc_reader, file);
  const Trajectory mj1 = runMujoco(dataFile(file), site, 1e-5);
  const Trajectory mj2 = runMujoco(dataFile(file), site, 5e-6);
  const Trajectory mj4 = runMujoco(dataFile(file), site, 2.5e-6);
  const Trajectory ref = extrapolate(desc, mj2, mj4, order);
  const Trajectory fs = runFetalsim(desc, site, 1e-10);
  const Trajectory fs_tight = runFetalsim(desc, site, 1e-11);
  const Trajectory fs_reader = runFetalsim(desc_reader, site, 1e-11);
  const Difference mj12 = compare(desc, mj1, mj2), mj24 = compare(desc, mj2, mj4),
                   mj4x = compare(desc, mj4, ref);
  const Difference fs_scatter = compare(desc, fs, fs_tight);
  const Difference d = compare(desc, fs_tight, ref), d_reader = compare(desc, fs_reader, ref);
  std::printf(
      "%s, 1 s sampled at 100 Hz, largest differences (q: rad or quaternion units; site: m; energy: J):\n",
      file.c_str());
  std::printf("  MuJoCo RK4 dt 1e-5 vs 5e-6:             q %.2e  site %.2e  energy %.2e\n", mj12.q, mj12.site,
              mj12.energy);
  std::printf("  MuJoCo RK4 dt 5e-6 vs 2.5e-6:           q %.2e  site %.2e  energy %.2e\n", mj24.q, mj24.site,
              mj24.energy);
  std::printf("  MuJoCo 2.5e-6 vs extrapolated (order %d): q %.2e  site %.2e  energy %.2e\n", order, mj4x.q,
              mj4x.site, mj4x.energy);
  std::printf("  fetalsim Adams rtol 1e-10 vs 1e-11:     q %.2e  site %.2e  energy %.2e\n", fs_scatter.q,
              fs_scatter.site, fs_scatter.energy);
  std::printf("  fetalsim 1e-11 vs MuJoCo extrapolated:  q %.2e  site %.2e  energy %.2e\n", d.q, d.site,
              d.energy);
  std::printf("  the same, reader's own inertia:         q %.2e  site %.2e  energy %.2e\n", d_reader.q,
              d_reader.site, d_reader.energy);
  std::printf(
      "  energy at t = 0: MuJoCo %.15f J, fetalsim %.15f J; drift over 1 s: MuJoCo 2.5e-6 %.2e J, "
      "fetalsim 1e-11 %.2e J\n",
      mj4.energy.front(), fs_tight.energy.front(), energyDrift(mj4), energyDrift(fs_tight));
  // MuJoCo's convergence: the ratio of successive differences is 2^order (within 25 %), so the
  // extrapolated reference is better than the finest run. Skipped when both differences are
  // at rounding level (then the finest run is already converged).
  if (mj24.q > 1e-12) {
    const double ratio = mj12.q / mj24.q;
    CHECK(ratio > 0.75 * std::pow(2.0, order));
    CHECK(ratio < 1.25 * std::pow(2.0, order));
  }
  // fetalsim and MuJoCo agree more closely than either integrator agrees with itself one
  // setting coarser (fetalsim rtol 1e-10 against 1e-11; MuJoCo dt 2.5e-6 against its
  // extrapolation), and within the fixed tolerance (a few times the difference measured).
  CHECK(d.q < std::max(fs_scatter.q, mj4x.q));
  CHECK(d.site < std::max(fs_scatter.site, mj4x.site));
  CHECK(d.energy < std::max(fs_scatter.energy, mj4x.energy));
  CHECK(d.q < tol);
  CHECK(d.site < tol);
  CHECK(d.energy < tol);
  CHECK(d_reader.q < tol_reader);
  CHECK(d_reader.site < tol_reader);
  CHECK(std::abs(fs_tight.energy.front() - mj4.energy.front()) < 1e-12);
}

}  // namespace

/// Every geom's type, size and frame (what the skin builder gets) against MuJoCo's geom_type,
/// geom_size, geom_pos, geom_quat (primitive geoms: MuJoCo keeps their frames as written).
void checkGeoms(const std::string& file) {
  std::vector<scenarios::MjcfGeom> geoms;
  scenarios::readMjcf(dataFile(file), scenarios::MjcfOptions{}, &geoms);
  MujocoModel mm(dataFile(file));
  const mjModel* m = mm.m;
  REQUIRE(m->ngeom == static_cast<int>(geoms.size()));
  using T = scenarios::MjcfGeom::Type;
  double e_size = 0, e_pos = 0, e_rot = 0;
  for (int i = 0; i < m->ngeom; ++i) {
    const auto& g = geoms[static_cast<std::size_t>(i)];
    INFO(file << " geom " << i);
    const int types[] = {mjGEOM_SPHERE,   mjGEOM_CAPSULE, mjGEOM_ELLIPSOID,
                         mjGEOM_CYLINDER, mjGEOM_BOX,     mjGEOM_PLANE};
    REQUIRE(g.type != T::Mesh);
    CHECK(m->geom_type[i] == types[static_cast<int>(g.type)]);
    CHECK(m->geom_bodyid[i] == g.segment + 1);
    const int n = g.type == T::Sphere ? 1 : (g.type == T::Capsule || g.type == T::Cylinder) ? 2 : 3;
    for (int k = 0; k < n; ++k) e_size = std::max(e_size, std::abs(m->geom_size[3 * i + k] - g.size[k]));
    e_pos = std::max(e_pos, (Eigen::Vector3d(m->geom_pos + 3 * i) - g.X_BG.translation()).norm());
    const mjtNum* q = m->geom_quat + 4 * i;
    e_rot = std::max(
        e_rot, (Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix() - g.X_BG.linear()).norm());
  }
  std::printf("%s geoms against MuJoCo, largest: size %.1e m, position %.1e m, rotation %.1e\n", file.c_str(),
              e_size, e_pos, e_rot);
  CHECK(e_size < 1e-15);
  CHECK(e_pos < 1e-15);
  CHECK(e_rot < 1e-12);
}

TEST_CASE("MJCF geoms (type, size, frame) agree with MuJoCo's") {
  checkGeoms("chain_ball.xml");
  checkGeoms("chain_hinge.xml");
  checkGeoms("free_tumbler.xml");
  checkGeoms("chain_universal.xml");
}

TEST_CASE("MJCF mass properties agree with MuJoCo's compiler to rounding") {
  checkMassProperties("chain_ball.xml");
  checkMassProperties("chain_hinge.xml");
  checkMassProperties("free_tumbler.xml");
  checkMassProperties("chain_universal.xml");
}

TEST_CASE("MJCF initial poses and speeds agree with MuJoCo's: every keyframe, and qpos0 without one") {
  for (const char* file : {"chain_ball.xml", "chain_hinge.xml", "free_tumbler.xml", "chain_universal.xml"}) {
    INFO(file);
    // The same file without its <keyframe> section gives MuJoCo's qpos0.
    std::string text;
    {
      std::FILE* f = std::fopen(dataFile(file).c_str(), "rb");
      REQUIRE(f);
      char buf[4096];
      for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) text.append(buf, n);
      std::fclose(f);
    }
    const std::size_t a = text.find("<keyframe>"), b = text.find("</keyframe>");
    REQUIRE(a != std::string::npos);
    const std::string bare = std::string(FETALSIM_TEST_TMP) + "/mjcf_" + file;
    {
      std::FILE* f = std::fopen(bare.c_str(), "wb");
      REQUIRE(f);
      const std::string t = text.substr(0, a) + text.substr(b + 11);
      std::fwrite(t.data(), 1, t.size(), f);
      std::fclose(f);
    }
    MujocoModel with_keys(dataFile(file)), without(bare);
    for (int key = -1; key < with_keys.m->nkey; ++key) {
      const mjModel* m = key >= 0 ? with_keys.m : without.m;
      mjData* d = mj_makeData(m);
      scenarios::ModelDescription desc;
      if (key >= 0) {
        const std::string name = mj_id2name(m, mjOBJ_KEY, key);
        INFO("keyframe " << name);
        mj_resetDataKeyframe(m, d, key);
        desc = scenarios::readMjcf(dataFile(file), name);
      } else {
        desc = scenarios::readMjcf(bare);
      }
      INFO("keyframe " << key);
      mj_normalizeQuat(m, d->qpos);
      mj_forward(m, d);
      dynamics::Multibody mb(desc.body);
      std::vector<double> q(mb.nq()), u(mb.nu()), qdot(mb.nq());
      mb.initialState(q.data(), u.data());
      auto scratch = mb.makeScratch();
      dynamics::BodyKinematics kin;
      kin.resize(mb.segments());
      mb.setPositions(*scratch, 0, q.data(), kin);
      mb.setVelocities(*scratch, u.data(), kin, qdot.data());
      for (int bd = 1; bd < m->nbody; ++bd) {
        const auto s = static_cast<std::size_t>(bd - 1);
        INFO("body " << desc.body.segments[s].name);
        const Eigen::Vector3d p(d->xpos + 3 * bd);
        const Eigen::Matrix3d R =
            Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * bd);
        CHECK((kin.p_WB(s) - p).norm() < 1e-12);
        CHECK((kin.R_WB(s) - R).norm() < 1e-12);
        // MuJoCo's cvel is (w, v) in ground axes about the subtree's centre of mass.
        const Eigen::Vector3d w(d->cvel + 6 * bd);
        CHECK((kin.w_WB(s) - w).norm() < 1e-12);
      }
      mj_deleteData(d);
    }
  }
}

TEST_CASE("ball chain: fetalsim and MuJoCo agree over 1 s") {
  // MuJoCo's RK4 converges at second order on this ball chain (measured: the differences fall
  // by 4 per halving), hence the order-2 extrapolation. Measured (docs/mjcf.md): 6e-9 in q,
  // 2.5e-8 with the reader's inertia.
  checkMotion("chain_ball.xml", "tip", 2, 2e-8, 1e-7);
}

TEST_CASE("hinge chain (axes off z, ref, spring, euler frames, fromto): fetalsim and MuJoCo agree over 1 s") {
  // RK4 is fourth order on hinges: MuJoCo's runs agree to rounding. Measured: 2.3e-10 in q;
  // 1.2e-7 with the reader's inertia, whose difference from MuJoCo's principal axes (7e-8
  // relative, on the arm) the motion carries.
  checkMotion("chain_hinge.xml", "tip", 4, 2e-9, 1e-6);
}

TEST_CASE("free body with hinged and ball-jointed children: fetalsim and MuJoCo agree over 1 s") {
  // Measured: 8e-11 in q, 2e-11 m at the hand, 2.4e-10 J (of 92.7 J).
  checkMotion("free_tumbler.xml", "hand", 2, 1e-9, 1e-9);
}

TEST_CASE("mesh geoms: MuJoCo 2.2.2's mesh inertia is an approximation, fetalsim's exact (measured)") {
  // MuJoCo 2.2 computes a mesh's mass properties with its legacy algorithm (later versions
  // added an exact one); fetalsim integrates the closed polyhedron exactly
  // (contact::meshMassProperties, checked by hand in test_mjcf_reader.cc). Measured here on an
  // irregular octahedron, for docs/mjcf.md; asserted only to stay below 5 %.
  const std::string file = std::string(FETALSIM_TEST_TMP) + "/mjcf_mesh.xml";
  {
    std::FILE* f = std::fopen(file.c_str(), "wb");
    REQUIRE(f);
    std::fprintf(
        f,
        "<mujoco><compiler meshdir=\"%s/mjcf/meshes\"/><asset><mesh file=\"octahedron.obj\"/></asset>"
        "<worldbody><body><freejoint/><geom type=\"mesh\" mesh=\"octahedron\"/></body></worldbody></mujoco>",
        FETALSIM_TEST_DATA);
    std::fclose(f);
  }
  const auto desc = scenarios::readMjcf(file);
  MujocoModel mm(file);
  const auto& s = desc.body.segments.at(0);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(s.inertia);
  Eigen::Vector3d moments(mm.m->body_inertia + 3);
  std::sort(moments.data(), moments.data() + 3);
  const double e_mass = std::abs(mm.m->body_mass[1] - s.mass) / s.mass;
  const double e_com = (Eigen::Vector3d(mm.m->body_ipos + 3) - s.com).norm();
  const double e_moments = (moments - eig.eigenvalues()).norm() / eig.eigenvalues().norm();
  std::printf(
      "octahedron.obj: mass fetalsim %.9g kg, MuJoCo %.9g kg (%.2e relative); com differs by %.2e m; "
      "principal "
      "moments by %.2e (relative)\n",
      s.mass, mm.m->body_mass[1], e_mass, e_com, e_moments);
  CHECK(e_mass < 0.05);
  CHECK(e_moments < 0.05);
}

TEST_CASE("universal joints (two hinges in one body): fetalsim and MuJoCo agree over 1 s") {
  // Measured: 3.2e-10 in q, 7e-12 m at the tip, 2.9e-11 J (of 10.24 J).
  checkMotion("chain_universal.xml", "tip", 4, 1e-9, 1e-9);
}
