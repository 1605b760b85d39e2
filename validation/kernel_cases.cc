// Validation cases for the muscle, neural and contact kernels (MODEL.md §2-5), each against an
// independent reference with a stated tolerance. Integrations use the engine's CVODE driver.
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "contact/merkel.h"
#include "dynamics/cvode_driver.h"
#include "dynamics/skin_block.h"
#include "muscles/muscle.h"
#include "muscles/spindle.h"
#include "neuro/oscillator.h"
#include "neuro/spinal_neuron.h"
#include "validation/cases.h"
#include "validation/support.h"

namespace fetalsim::validation {

namespace {
using dynamics::CvodeDriver;
using dynamics::SolverOptions;

// Integrate y' = f(t, y) from y0 over [0, T] at tight tolerance, calling `obs` after each step.
void integrate(std::size_t n, std::vector<double> y0, double T,
               const std::function<void(double, const double*, double*)>& f,
               const std::function<void(const CvodeDriver&)>& obs, double rtol = 1e-10, double max_step = 0) {
  SolverOptions o;
  o.rtol = rtol;
  o.atol = 1e-12;
  o.max_step = max_step;
  o.max_num_steps = 100000000;
  CvodeDriver d(n, o, [&](double t, const double* y, double* yd) {
    f(t, y, yd);
    return 0;
  });
  d.reinit(0.0, y0.data());
  while (!d.reachedStop()) {
    d.step(T);
    if (obs) obs(d);
  }
}

std::vector<CheckResult> merkelGain() {
  // Drive s(t) = sin(2π·50·t); the output's amplitude after the transient is |H(j·2π·50)|.
  contact::MerkelParams m;
  const double w = 2 * M_PI * 50;
  double amp = 0;
  integrate(1, {0.0}, 0.4,
            [&](double t, const double* y, double* yd) { yd[0] = contact::merkelDot(m, std::sin(w * t), y[0]); },
            [&](const CvodeDriver& d) {
              if (d.t() > 0.2) amp = std::max(amp, std::abs(d.y()[0]));
            },
            1e-10, 1e-4);
  return {check("merkel_50hz", "|H(j·2π·50 Hz)|", amp, 1 / std::sqrt(2.0), 0.01, true,
                "first-order low-pass, τ = 1/(2π·50) s; peak of the steady response to a unit 50 Hz sine (steps <= 0.1 ms)")};
}

std::vector<CheckResult> spinalDcGain() {
  const double u = 0.4;
  std::vector<double> s(2, 0.0);
  integrate(2, {0.0, 0.0}, 2.0, [&](double, const double* y, double* yd) { neuro::spinalNeuronDot(u, y, yd); },
            [&](const CvodeDriver& d) { s.assign(d.y(), d.y() + 2); });
  return {check("spinal_dc_gain", "output / constant input", neuro::spinalNeuronRaw(u, s.data()) / u, 1.0, 1e-8,
                true, "spinal-neuron filter driven by 0.4 for 2 s (poles at 58 rad/s, settled to e^-116)")};
}

// An isolated oscillator at constant I_muscle: frequency from the upward crossings of v through
// 0 after 100 s, or its y_NO range if it rests.
void oscillator(double i_muscle, double* freq, double* range) {
  neuro::OscillatorParams p;
  std::vector<double> ups;
  double lo = 1e9, hi = -1e9, v_prev = 0, t_prev = 0;
  integrate(2, {-0.05, 0.0}, 200.0,
            [&](double, const double* y, double* yd) { neuro::oscillatorDot(p, y[0], y[1], 0.0, i_muscle, yd, yd + 1); },
            [&](const CvodeDriver& d) {
              const double v = d.y()[0], t = d.t();
              if (t > 100) {
                const double yno = neuro::oscillatorOutput(v);
                lo = std::min(lo, yno);
                hi = std::max(hi, yno);
                if (v_prev < 0 && v >= 0) {  // bisection on the interpolant
                  double a = t_prev, b = t, yy[2];
                  for (int k = 0; k < 60; ++k) {
                    const double m = 0.5 * (a + b);
                    d.interpolate(m, 0, yy);
                    (yy[0] < 0 ? a : b) = m;
                  }
                  ups.push_back(0.5 * (a + b));
                }
              }
              v_prev = v;
              t_prev = t;
            });
  *freq = ups.size() >= 2 ? (ups.size() - 1) / (ups.back() - ups.front()) : 0.0;
  *range = hi - lo;
}

std::vector<CheckResult> oscillatorCases() {
  std::vector<CheckResult> out;
  for (double im : {20.0, 10.0}) {
    double f, range;
    oscillator(im, &f, &range);
    CheckResult r = check("oscillator_silent", "y_NO range at I_muscle = " + fmt("%g", im), range, 0.0, 1e-3, false,
                          "isolated BVP oscillator (M10 Table II), 100-200 s: it rests (MODEL.md §5.2)");
    out.push_back(r);
  }
  const std::pair<double, double> ref[] = {{4.0, 0.340}, {0.0, 0.395}, {-10.0, 0.424}};
  for (const auto& [im, fr] : ref) {
    double f, range;
    oscillator(im, &f, &range);
    out.push_back(check("oscillator_frequency", "frequency [Hz] at I_muscle = " + fmt("%g", im), f, fr, 0.005, true,
                        "MODEL.md §5.2 reference (independent integration at rtol 1e-10); y_NO range " +
                            fmt("%.3f", range)));
  }
  return out;
}

std::vector<CheckResult> muscleRest() {
  muscles::MuscleParams p;
  p.f_max = 100.0;
  const double a = 0.37;
  const double fp1 = 0.1663 * (std::exp(208.2 * 0.014) - 1.0);
  return {check("muscle_force_rest", "F(a = 0.37, l = 1, v = 0) [N]", muscles::muscleForce(p, a, 1.0, 0.0),
                p.f_max * (a + fp1 / 100.0), 1e-12, true,
                "Fmax·(a + fp(1)/100), fp(1) = 0.1663·(e^(208.2·0.014) − 1) = " + fmt("%.4f", fp1))};
}

// A ramp stretch from l = 1 by `stretch` in 0.5 s, then held: the peak normalised Ia (no
// fusimotor drive), as in KS06 Fig. 5.
double spindlePeak(double stretch) {
  muscles::SpindleParams sp;
  const double x0 = 0.05, z0 = muscles::spindleRestingZ(x0, 0.0);
  auto x_of = [&](double t) { return 0.05 * (1.0 + stretch * std::min(t / 0.5, 1.0)); };
  double peak = 0;
  integrate(4, {x0 - z0, z0, z0, z0}, 2.0,
            [&](double t, const double* y, double* yd) {
              const double x = x_of(t);
              yd[0] = muscles::intrafusalVelocity(sp, x, y[0], 0.0);
              muscles::iaFilterDot(sp, x - y[0], y + 1, yd + 1);
            },
            [&](const CvodeDriver& d) { peak = std::max(peak, muscles::iaRate(sp, d.y() + 1) / 150.0); }, 1e-8, 1e-3);
  return peak;
}

std::vector<CheckResult> spindleStretch() {
  const double p20 = spindlePeak(0.2), p30 = spindlePeak(0.3), p40 = spindlePeak(0.4);
  CheckResult r;
  r.name = "spindle_stretch";
  r.quantity = "peak Ia/150 at 20/30/40 % stretch";
  r.measured = p40;
  r.expected = 2.5;
  r.tolerance = 1.5;
  r.comparison = "in (0.3, 4) rising";
  r.pass = p20 > 0.32 && p20 < p30 && p30 < p40 && p40 < 4.0;
  r.detail = "ramp stretches over 0.5 s from rest: peaks " + fmt("%.2f", p20) + ", " + fmt("%.2f", p30) + ", " +
             fmt("%.2f", p40) + " (KS06 Fig. 5: rising to about 0-2.5; a shape check, not a fit)";
  return {r};
}

// One square face (two triangles, normal +z, area A) on a segment moving at (0, 0, v): the
// skin block's force against ½ρC_d·A·v², and its wall force against E·δ·A.
std::vector<CheckResult> skinForces() {
  using namespace dynamics;
  const double side = 0.02, A = side * side;
  SkinParams sp;
  SkinPart part;
  part.segment = 0;
  part.mesh.vertices = {{0, 0, 0}, {side, 0, 0}, {side, side, 0}, {0, side, 0}};
  part.mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  part.mesh.computeFaces();
  sp.parts.push_back(part);
  sp.wall.radius = 10.0;
  sp.wall_centre = Eigen::Vector3d(0, 0, -10.0);  // the face sits on the sphere at rest
  SkinBlock block(sp);
  BodyKinematics kin;
  kin.resize(1);
  kin.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const std::unique_ptr<BlockWorkspace> ws = block.makeWorkspace();  // the same sizes for both blocks
  ForceBuffer fb("skin", 0, 1);
  EvalContext ctx;
  ctx.kinematics = &kin;
  ctx.workspace = ws.get();
  // Fluid: moving along +z at 0.3 m/s, deep inside a large uterus (no wall contact).
  const double v = 0.3;
  kin.v = {0, 0, v};
  SkinParams sp2 = sp;
  sp2.wall_centre = Eigen::Vector3d::Zero();
  sp2.wall.radius = 100.0;
  SkinBlock fluid_only(sp2);
  fluid_only.sense(ctx, nullptr);
  fluid_only.forces(ctx, nullptr, fb);
  const double f_fluid = -fb.body[5];
  // Wall: at rest, pushed beyond the sphere by δ = 2 mm (centroids at r = R + δ, nearly; the
  // exact distance of each centroid is used for the reference).
  kin.v = {0, 0, 0};
  const double delta = 0.002;
  kin.p = {0, 0, delta};
  fb.clear();
  block.sense(ctx, nullptr);
  block.forces(ctx, nullptr, fb);
  double expect_wall = 0;
  for (const auto& f : part.mesh.faces) {
    const Eigen::Vector3d c = f.centroid + Eigen::Vector3d(0, 0, delta) - sp.wall_centre;
    expect_wall += sp.wall.stiffness * (c.norm() - sp.wall.radius) * f.area;
  }
  return {check("fluid_force", "drag on a 2 cm face at 0.3 m/s [N]", f_fluid, 0.5 * 1005.0 * 1.0 * A * v * v, 1e-12,
                true, "½·ρ·C_d·A·v², ρ = 1005, C_d = 1"),
          check("wall_force", "wall reaction, face 2 mm beyond R [N]", -fb.body[5], expect_wall, 1e-12, true,
                "Σ E·δ·A over the faces, E = 7e5 Pa/m (δ per face centroid: " + fmt("%.6f m", delta) + " nominal)")};
}

}  // namespace

std::vector<Case> kernelCases() {
  return {
      {"merkel_50hz", "Merkel low-pass gain at 50 Hz = 1/√2", merkelGain},
      {"spinal_dc_gain", "spinal-neuron filter DC gain 1", spinalDcGain},
      {"oscillator", "isolated BVP oscillator: silent at I_muscle 20 and 10; frequencies at 4, 0, −10", oscillatorCases},
      {"muscle_force_rest", "muscle force at l = 1, v = 0", muscleRest},
      {"spindle_stretch", "spindle Ia under 20-40 % ramp stretches (KS06 Fig. 5 shape)", spindleStretch},
      {"skin_forces", "fluid drag and wall reaction of a skin face", skinForces},
  };
}

}  // namespace fetalsim::validation
