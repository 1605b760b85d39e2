#include "dynamics/skin_block.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "neuro/spinal_neuron.h"

namespace fetalsim::dynamics {

SkinBlock::SkinBlock(SkinParams p) : p_(std::move(p)) {
  for (const SkinPart& part : p_.parts) {
    for (const auto& pt : part.points) {
      if (pt.face < 0 || static_cast<std::size_t>(pt.face) >= part.mesh.faces.size())
        throw std::invalid_argument("skin: a tactile point is not attached to a face");
      point_face_.push_back(faces_ + static_cast<std::size_t>(pt.face));
    }
    faces_ += part.mesh.faces.size();
    points_ += part.points.size();
    FaceTable t;
    t.size = part.mesh.faces.size();
    t.data.resize(10 * t.size);
    for (std::size_t f = 0; f < t.size; ++f) {
      const contact::SkinFace& face = part.mesh.faces[f];
      const Eigen::Vector3d m = face.centroid.cross(face.normal);
      const double row[10] = {face.centroid.x(), face.centroid.y(), face.centroid.z(), face.normal.x(),
                              face.normal.y(),   face.normal.z(),   m.x(),             m.y(),
                              m.z(),             face.area};
      for (int k = 0; k < 10; ++k) t.data[k * t.size + f] = row[k];
    }
    tables_.push_back(std::move(t));
  }
}

std::vector<std::string> SkinBlock::stateNames() const {
  std::vector<std::string> n;
  for (std::size_t k = 0; k < points_; ++k) {
    const std::string i = std::to_string(k);
    n.push_back("merkel" + i);
    n.push_back("in" + i + "_w1");
    n.push_back("in" + i + "_w2");
  }
  return n;
}

void SkinBlock::initialState(std::mt19937_64&, double* y0) const {
  for (std::size_t i = 0; i < stateSize(); ++i) y0[i] = 0.0;
}

// The faces of a part ride one rigid segment, so the work is done in the segment's frame:
// with the segment's velocity v_o and angular velocity ω expressed there, a face's normal
// speed is v_o·n + ω·(c × n), and its force −p·A·n adds −p·A·n to the force and −p·A·(c × n)
// to the torque about the segment origin; the two sums are turned into ground once per part.
// Three passes over structure-of-arrays data: the fluid pressure and the squared distance to
// the wall's centre (vectorised), the wall for the few faces outside the sphere, and the
// force sums (vectorised; -fopenmp-simd fixes their order for a given build).
void SkinBlock::sense(const EvalContext& ctx, const double*) const {
  const BodyKinematics& kin = *ctx.kinematics;
  double* p_face = ctx.scratch;
  double* p_wall = ctx.scratch + faces_;
  double* p_point = ctx.scratch + 2 * faces_;
  double* part_force = ctx.scratch + 2 * faces_ + points_;
  const double radius2 = p_.wall.radius * p_.wall.radius;
  const double q = 0.5 * p_.fluid.density * p_.fluid.drag;  // p = q·v_n² for v_n > 0
  std::size_t f0 = 0;
  for (std::size_t pi = 0; pi < p_.parts.size(); ++pi) {
    const SkinPart& part = p_.parts[pi];
    const FaceTable& t = tables_[pi];
    const double* R = &kin.R[9 * part.segment];  // ground = R · segment (row-major)
    const double* o = &kin.p[3 * part.segment];
    const double* w = &kin.w[3 * part.segment];
    const double* vo = &kin.v[3 * part.segment];
    double vb[3], wb[3], eb[3];  // Rᵀ·v_o, Rᵀ·ω, Rᵀ·(o − wall centre)
    for (int j = 0; j < 3; ++j) {
      vb[j] = R[j] * vo[0] + R[3 + j] * vo[1] + R[6 + j] * vo[2];
      wb[j] = R[j] * w[0] + R[3 + j] * w[1] + R[6 + j] * w[2];
      eb[j] = R[j] * (o[0] - p_.wall_centre[0]) + R[3 + j] * (o[1] - p_.wall_centre[1]) +
              R[6 + j] * (o[2] - p_.wall_centre[2]);
    }
    const std::size_t n = t.size;
    const double *cx = t.row(0), *cy = t.row(1), *cz = t.row(2), *nx = t.row(3), *ny = t.row(4),
                 *nz = t.row(5), *mx = t.row(6), *my = t.row(7), *mz = t.row(8), *area = t.row(9);
    double* __restrict pf = p_face + f0;
    double* __restrict d2 = p_wall + f0;  // squared distances first, wall pressures after pass 2
    for (std::size_t f = 0; f < n; ++f) {
      const double vn = vb[0] * nx[f] + vb[1] * ny[f] + vb[2] * nz[f] + wb[0] * mx[f] + wb[1] * my[f] +
                        wb[2] * mz[f];
      pf[f] = vn > 0 ? q * vn * vn : 0.0;
      const double dx = cx[f] + eb[0], dy = cy[f] + eb[1], dz = cz[f] + eb[2];
      d2[f] = dx * dx + dy * dy + dz * dz;
    }
    // Inside the sphere (most faces) the wall does nothing.
    for (std::size_t f = 0; f < n; ++f) {
      if (d2[f] <= radius2) {
        d2[f] = 0.0;
        continue;
      }
      const double c[3] = {cx[f], cy[f], cz[f]};
      const double d[3] = {c[0] + eb[0], c[1] + eb[1], c[2] + eb[2]};
      const double v[3] = {vb[0] + wb[1] * c[2] - wb[2] * c[1], vb[1] + wb[2] * c[0] - wb[0] * c[2],
                           vb[2] + wb[0] * c[1] - wb[1] * c[0]};
      const double dist = std::sqrt(d2[f]);
      const double wall = contact::wallPressure(p_.wall, dist, (d[0] * v[0] + d[1] * v[1] + d[2] * v[2]) / dist);
      d2[f] = wall;
      pf[f] += wall;
    }
    double Fx = 0, Fy = 0, Fz = 0, Tx = 0, Ty = 0, Tz = 0;  // segment frame
#pragma omp simd reduction(+ : Fx, Fy, Fz, Tx, Ty, Tz)
    for (std::size_t f = 0; f < n; ++f) {
      const double k = -pf[f] * area[f];
      Fx += k * nx[f];
      Fy += k * ny[f];
      Fz += k * nz[f];
      Tx += k * mx[f];
      Ty += k * my[f];
      Tz += k * mz[f];
    }
    double* out = part_force + 6 * pi;
    for (int i = 0; i < 3; ++i) {
      out[i] = R[3 * i] * Tx + R[3 * i + 1] * Ty + R[3 * i + 2] * Tz;
      out[3 + i] = R[3 * i] * Fx + R[3 * i + 1] * Fy + R[3 * i + 2] * Fz;
    }
    f0 += n;
  }
  for (std::size_t k = 0; k < points_; ++k) p_point[k] = p_face[point_face_[k]];
}

std::vector<std::string> SkinBlock::signalNames() const {
  std::vector<std::string> n;
  for (std::size_t k = 0; k < points_; ++k) n.push_back("merkel" + std::to_string(k));
  for (std::size_t k = 0; k < points_; ++k) n.push_back("in" + std::to_string(k));
  return n;
}

void SkinBlock::signals(const EvalContext& ctx, const double* y, const double* ydot, double* values,
                        double* slopes) const {
  for (std::size_t k = 0; k < points_; ++k) {
    const double* yk = y + kStates * k;
    values[k] = yk[0];
    values[points_ + k] = neuro::spinalNeuronOutput(neuro::clip01(yk[0]), yk + 1);  // Merkel → IN, gain 1
    if (slopes) {
      slopes[k] = ydot ? ydot[kStates * k] : 0.0;
      slopes[points_ + k] = std::numeric_limits<double>::quiet_NaN();
    }
  }
}

void SkinBlock::derivatives(const EvalContext& ctx, const double* y, double* ydot) const {
  const double* p_point = ctx.scratch + 2 * faces_;
  for (std::size_t k = 0; k < points_; ++k) {
    const double* yk = y + kStates * k;
    double* dk = ydot + kStates * k;
    dk[0] = contact::merkelDot(p_.merkel, contact::merkelDrive(p_.merkel, p_point[k]), yk[0]);
    neuro::spinalNeuronDot(neuro::clip01(yk[0]), yk + 1, dk + 1);
  }
}

void SkinBlock::forces(const EvalContext& ctx, const double*, ForceBuffer& out) const {
  const double* part_force = ctx.scratch + 2 * faces_ + points_;
  for (std::size_t pi = 0; pi < p_.parts.size(); ++pi) {
    double* b = &out.body[6 * p_.parts[pi].segment];
    for (int i = 0; i < 6; ++i) b[i] += part_force[6 * pi + i];
  }
}

}  // namespace fetalsim::dynamics
