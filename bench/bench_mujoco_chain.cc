// MuJoCo's side of the passive-chain comparison (prints figures; not a test): loads an MJCF file
// with MuJoCo 2.2 (libmujoco, linked into this benchmark only, never into the engine), starts
// from a keyframe, integrates with MuJoCo's RK4 at a fixed step dt to the horizon T and prints
// the end site's position at T and the wall time of the stepping (the minimum over repeats).
// bench/bench_chain_speed.cc is fetalsim's side; bench/chain_vs_mujoco.sh runs both.
//
// Contact is disabled (mjDSBL_CONTACT): fetalsim has no geom-geom contact, and the chain's
// non-adjacent cylinders could touch. Constraints are disabled too (mjDSBL_CONSTRAINT): the
// chain has no limits or equalities, so this changes no result and only skips the constraint
// solver's setup (MuJoCo at its fastest for this model). Gravity, the inertia and everything else
// are the file's. The file must have no fluid (density and viscosity 0), which is checked.
//
// usage: bench_mujoco_chain [--model chain.xml] [--site end] [--keyframe NAME] [--horizon T]
//                           [--repeats N] [--dt dt1,dt2,...] [--keep-constraints]
// One output line per dt:  mujoco dt=... steps=... px=... py=... pz=... wall=... cpu=...
// (wall and the thread's CPU time in s, each the minimum over the repeats; steps = T/dt, which
// must be a whole number to 1e-9.)
#include <mujoco/mujoco.h>

#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double cpuSeconds() {  // this thread's CPU time: less sensitive than wall time to a loaded machine
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double parseNumber(const std::string& key, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v) || v <= 0)
    throw BadInput(key + ": '" + text + "' is not a positive number");
  return v;
}

}  // namespace

int main(int argc, char** argv) try {
  std::string model = FETALSIM_MODEL_DIR "/examples/chain.xml", site = "end", key;
  double horizon = 2.0;
  int repeats = 3;
  bool keep_constraints = false;
  std::vector<double> dts = {1e-3};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw BadInput(a + ": needs a value");
      return argv[++i];
    };
    if (a == "--model") {
      model = value();
    } else if (a == "--site") {
      site = value();
    } else if (a == "--keyframe") {
      key = value();
    } else if (a == "--horizon") {
      horizon = parseNumber(a, value());
    } else if (a == "--repeats") {
      const std::string v = value();
      repeats = static_cast<int>(parseNumber(a, v));
      if (repeats < 1 || repeats != parseNumber(a, v)) throw BadInput("--repeats: '" + v + "' is not a whole number >= 1");
    } else if (a == "--dt") {
      dts.clear();
      std::stringstream ss(value());
      for (std::string item; std::getline(ss, item, ',');) dts.push_back(parseNumber("--dt", item));
    } else if (a == "--keep-constraints") {
      keep_constraints = true;
    } else {
      throw BadInput("unknown argument '" + a + "'");
    }
  }

  char err[1000] = "";
  mjModel* m = mj_loadXML(model.c_str(), nullptr, err, sizeof err);
  if (!m) throw BadInput("--model: '" + model + "': MuJoCo cannot load it: " + err);
  if (m->opt.density != 0 || m->opt.viscosity != 0)
    throw BadInput("--model: '" + model + "': has a fluid (option density or viscosity not 0), fetalsim's chain has none");
  const int s = mj_name2id(m, mjOBJ_SITE, site.c_str());
  if (s < 0) throw BadInput("--site: '" + site + "': no such site in " + model);
  int k = 0;
  if (!key.empty()) {
    k = mj_name2id(m, mjOBJ_KEY, key.c_str());
    if (k < 0) throw BadInput("--keyframe: '" + key + "': no such key in " + model);
  } else if (m->nkey == 0) {
    k = -1;  // qpos0 at rest
  }
  m->opt.integrator = mjINT_RK4;
  m->opt.disableflags |= mjDSBL_CONTACT;
  if (!keep_constraints) m->opt.disableflags |= mjDSBL_CONSTRAINT;
  mjData* d = mj_makeData(m);
  std::printf("# model %s, site %s, horizon %g s, RK4, contact off%s, min of %d repeats\n", model.c_str(),
              site.c_str(), horizon, keep_constraints ? "" : ", constraints off", repeats);

  for (double dt : dts) {
    const double n_real = horizon / dt;
    const long n = std::lround(n_real);
    if (n < 1 || std::abs(n_real - n) > 1e-9 * n_real) {
      std::ostringstream os;
      os << "--dt: '" << dt << "': the horizon " << horizon << " s is not a whole number of steps";
      throw BadInput(os.str());
    }
    m->opt.timestep = horizon / n;  // exactly n steps to T
    double best = INFINITY, best_cpu = INFINITY;
    double p[3] = {0, 0, 0};
    for (int r = 0; r < repeats; ++r) {
      if (k >= 0)
        mj_resetDataKeyframe(m, d, k);
      else
        mj_resetData(m, d);
      mj_normalizeQuat(m, d->qpos);
      const auto t0 = Clock::now();
      const double c0 = cpuSeconds();
      for (long i = 0; i < n; ++i) mj_step(m, d);
      mj_kinematics(m, d);  // site_xpos after mj_step is the pose at the start of the last step
      best_cpu = std::min(best_cpu, cpuSeconds() - c0);
      best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count());
      for (int c = 0; c < 3; ++c) p[c] = d->site_xpos[3 * s + c];
    }
    if (std::abs(d->time - horizon) > 1e-9 * horizon) {
      std::fprintf(stderr, "bench_mujoco_chain: reached t = %.17g, not %.17g\n", d->time, horizon);
      return 1;
    }
    std::printf("mujoco dt=%.6g steps=%ld px=%.17g py=%.17g pz=%.17g wall=%.6g cpu=%.6g\n", m->opt.timestep, n, p[0], p[1], p[2],
                best, best_cpu);
    std::fflush(stdout);
  }
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
} catch (const BadInput& e) {
  std::fprintf(stderr, "bench_mujoco_chain: %s\n", e.what());
  return 2;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_mujoco_chain: %s\n", e.what());
  return 1;
}
