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

// One pass over the faces: position, normal and velocity in ground, wall and fluid pressure,
// and the face's force −p·A·n summed into the part's spatial force about the segment origin.
void SkinBlock::sense(const EvalContext& ctx, const double*) const {
  const BodyKinematics& kin = *ctx.kinematics;
  double* p_face = ctx.scratch;
  double* p_wall = ctx.scratch + faces_;
  double* p_point = ctx.scratch + 2 * faces_;
  double* part_force = ctx.scratch + 2 * faces_ + points_;
  const double radius2 = p_.wall.radius * p_.wall.radius;
  std::size_t f = 0;
  for (std::size_t pi = 0; pi < p_.parts.size(); ++pi) {
    const SkinPart& part = p_.parts[pi];
    // Local copies: the scratch written below is a double* that could alias the kinematics,
    // which would make the compiler reload them for every face.
    double R[9], o[3], w[3], vo[3], centre[3];
    std::copy_n(&kin.R[9 * part.segment], 9, R);
    std::copy_n(&kin.p[3 * part.segment], 3, o);
    std::copy_n(&kin.w[3 * part.segment], 3, w);
    std::copy_n(&kin.v[3 * part.segment], 3, vo);
    std::copy_n(p_.wall_centre.data(), 3, centre);
    double T[3] = {0, 0, 0}, F[3] = {0, 0, 0};
    for (const contact::SkinFace& face : part.mesh.faces) {
      const double* cb = face.centroid.data();
      const double* nb = face.normal.data();
      double r[3], n[3], v[3], d[3];
      for (int i = 0; i < 3; ++i) {
        r[i] = R[3 * i] * cb[0] + R[3 * i + 1] * cb[1] + R[3 * i + 2] * cb[2];  // centroid − origin
        n[i] = R[3 * i] * nb[0] + R[3 * i + 1] * nb[1] + R[3 * i + 2] * nb[2];
      }
      v[0] = vo[0] + w[1] * r[2] - w[2] * r[1];
      v[1] = vo[1] + w[2] * r[0] - w[0] * r[2];
      v[2] = vo[2] + w[0] * r[1] - w[1] * r[0];
      for (int i = 0; i < 3; ++i) d[i] = o[i] + r[i] - centre[i];
      // Inside the sphere (most faces) the wall does nothing: no square root or division.
      const double dist2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      double wall = 0.0;
      if (dist2 > radius2) {
        const double dist = std::sqrt(dist2);
        wall = contact::wallPressure(p_.wall, dist, (d[0] * v[0] + d[1] * v[1] + d[2] * v[2]) / dist);
      }
      const double p = wall + contact::fluidPressure(p_.fluid, v[0] * n[0] + v[1] * n[1] + v[2] * n[2]);
      p_wall[f] = wall;
      p_face[f] = p;
      ++f;
      if (p <= 0) continue;
      const double k = -p * face.area;
      const double fx = k * n[0], fy = k * n[1], fz = k * n[2];
      F[0] += fx;
      F[1] += fy;
      F[2] += fz;
      T[0] += r[1] * fz - r[2] * fy;
      T[1] += r[2] * fx - r[0] * fz;
      T[2] += r[0] * fy - r[1] * fx;
    }
    double* pf = part_force + 6 * pi;
    for (int i = 0; i < 3; ++i) {
      pf[i] = T[i];
      pf[3 + i] = F[i];
    }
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
