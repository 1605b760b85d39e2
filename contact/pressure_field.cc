#include "contact/pressure_field.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace fetalsim::contact {

namespace {
std::vector<std::vector<SkinFace>> facesOf(const std::vector<const SkinMesh*>& parts) {
  std::vector<std::vector<SkinFace>> f;
  for (const SkinMesh* mesh : parts) f.push_back(mesh->faces);
  return f;
}
}  // namespace

PressureField::PressureField(const std::vector<const SkinMesh*>& parts) : PressureField(facesOf(parts), nullptr) {}

PressureField::PressureField(const std::vector<std::vector<SkinFace>>& parts, std::nullptr_t) {
  for (const std::vector<SkinFace>& faces : parts) {
    first_face_.push_back(faces_);
    faces_ += faces.size();
    first_chunk_.push_back(chunks_);
    chunks_ += (faces.size() + kChunk - 1) / kChunk;
    FaceTable t;
    t.size = faces.size();
    t.data.resize(10 * t.size);
    for (std::size_t f = 0; f < t.size; ++f) {
      const SkinFace& face = faces[f];
      const Eigen::Vector3d m = face.centroid.cross(face.normal);
      const double row[10] = {face.centroid.x(), face.centroid.y(), face.centroid.z(), face.normal.x(),
                              face.normal.y(),   face.normal.z(),   m.x(),             m.y(),
                              m.z(),             face.area};
      for (int k = 0; k < 10; ++k) t.data[k * t.size + f] = row[k];
    }
    for (std::size_t c0 = 0; c0 < t.size; c0 += kChunk) {
      const std::size_t c1 = std::min(t.size, c0 + kChunk);
      Eigen::Vector3d lo = faces[c0].centroid, hi = lo;
      for (std::size_t f = c0; f < c1; ++f) {
        lo = lo.cwiseMin(faces[f].centroid);
        hi = hi.cwiseMax(faces[f].centroid);
      }
      const Eigen::Vector3d c = 0.5 * (lo + hi);
      double r = 0;
      for (std::size_t f = c0; f < c1; ++f) r = std::max(r, (faces[f].centroid - c).norm());
      t.chunks.insert(t.chunks.end(), {c.x(), c.y(), c.z(), r});
    }
    double reach = 0;
    for (const SkinFace& face : faces) reach = std::max(reach, face.centroid.norm());
    reach_.push_back(reach);
    tables_.push_back(std::move(t));
  }
}

namespace {
// The segment's velocity, angular velocity and offset from the wall's centre in its own frame:
// Rᵀ·v_o, Rᵀ·ω, Rᵀ·(o − wall centre) (one function for calcFluid and calcWall).
inline void segmentFrame(const PartMotion& mo, const PressureFieldParams& p, double* vb, double* wb, double* eb) {
  const double* R = mo.R_WB;
  const double* o = mo.p_WB;
  const double* w = mo.w_WB;
  const double* vo = mo.v_WB;
  for (int j = 0; j < 3; ++j) {
    vb[j] = R[j] * vo[0] + R[3 + j] * vo[1] + R[6 + j] * vo[2];
    wb[j] = R[j] * w[0] + R[3 + j] * w[1] + R[6 + j] * w[2];
    eb[j] = R[j] * (o[0] - p.wall_centre[0]) + R[3 + j] * (o[1] - p.wall_centre[1]) +
            R[6 + j] * (o[2] - p.wall_centre[2]);
  }
}
}  // namespace

// The faces of a part ride one rigid segment, so the work is done in the segment's frame:
// with the segment's velocity v_o and angular velocity ω expressed there, a face's normal
// speed is v_o·n + ω·(c × n), and its force −p·A·n adds −p·A·n to the force and −p·A·(c × n)
// to the torque about the segment origin; the two sums are turned into ground once per part.
// Passes over structure-of-arrays data: the fluid (calcFluid: pressures and force sums in one
// vectorised pass; -fopenmp-simd fixes the sums' order for a given build); the wall (calcWall),
// in runs of kChunk faces: a run whose bounding sphere lies inside the wall's sphere has no wall
// pressure (nor does a part whose bounding sphere lies inside it: most of the small ones, most
// of the time), in the others the squared distances to the wall's centre (vectorised) and the
// wall and its force for the few faces outside the sphere. calcPart is the two summed.
//
// The bounding-sphere tests are exact: a centroid c (segment frame) is at |c + e| ≤ |c| + |e| ≤
// reach + |e| from the wall's centre (e the segment origin's offset from it; for a run,
// |c + e| ≤ |c_run + e| + |c − c_run| ≤ |c_run + e| + r_run), and the test
// keeps a relative margin of 1e-9 over that bound, far above the rounding of the squared
// distances the full pass compares with R², so every face it skips is one the full pass finds
// inside (wall pressure exactly 0).
//
// The fluid pressure is q·max(v_n, 0)², not v_n > 0 ? q·v_n² : 0: the same value for every
// finite v_n (bit for bit; −0 and 0 give +0), but branch-free, so that the loop vectorises (GCC
// does not turn the conditional into a select: computing q·v_n² for every face could raise a
// floating-point exception the branch avoids, and -ftrapping-math is on by default).
void PressureField::calcPart(std::size_t part, const PartMotion& mo, const PressureFieldParams& p,
                             double* p_face, double* p_wall, double* force, double* wall_force) const {
  calcFluid(part, mo, p, p_face, force);
  double fw[6];
  calcWall(part, mo, p, p_wall, fw, nullptr, wall_force);
  const std::size_t f0 = first_face_[part], n = tables_[part].size;
  for (std::size_t f = f0; f < f0 + n; ++f) p_face[f] += p_wall[f];
  for (int i = 0; i < 6; ++i) force[i] += fw[i];
}

void PressureField::calcFluid(std::size_t part, const PartMotion& mo, const PressureFieldParams& p, double* p_fluid,
                              double* force) const {
  const FaceTable& t = tables_[part];
  const double q = 0.5 * p.fluid.density * p.fluid.drag;
  const double* R = mo.R_WB;
  double vb[3], wb[3], eb[3];
  segmentFrame(mo, p, vb, wb, eb);
  const std::size_t n = t.size;
  const double *nx = t.row(3), *ny = t.row(4), *nz = t.row(5), *mx = t.row(6), *my = t.row(7), *mz = t.row(8),
               *area = t.row(9);
  double* __restrict pf = p_fluid + first_face_[part];
  const double v0 = vb[0], v1 = vb[1], v2 = vb[2], w0 = wb[0], w1 = wb[1], w2 = wb[2];
  double Fx = 0, Fy = 0, Fz = 0, Tx = 0, Ty = 0, Tz = 0;  // segment frame
#pragma omp simd reduction(+ : Fx, Fy, Fz, Tx, Ty, Tz)
  for (std::size_t f = 0; f < n; ++f) {
    const double vn = v0 * nx[f] + v1 * ny[f] + v2 * nz[f] + w0 * mx[f] + w1 * my[f] + w2 * mz[f];
    const double vp = std::max(vn, 0.0);
    const double pr = q * vp * vp;
    pf[f] = pr;
    const double k = -pr * area[f];
    Fx += k * nx[f];
    Fy += k * ny[f];
    Fz += k * nz[f];
    Tx += k * mx[f];
    Ty += k * my[f];
    Tz += k * mz[f];
  }
  for (int i = 0; i < 3; ++i) {
    force[i] = R[3 * i] * Tx + R[3 * i + 1] * Ty + R[3 * i + 2] * Tz;
    force[3 + i] = R[3 * i] * Fx + R[3 * i + 1] * Fy + R[3 * i + 2] * Fz;
  }
}

// The wall pass of calcPart alone: a chunk whose bounding sphere lies inside the wall's sphere
// (the same exact test) has no wall pressure and adds nothing; in the others, the faces outside
// the sphere get E·δ·(1 + d·δ̇)₊ and their forces are summed (in face order).
void PressureField::calcWall(std::size_t part, const PartMotion& mo, const PressureFieldParams& p, double* p_wall,
                             double* force, unsigned char* chunk_zero, double* wall_force, double* wall_energy) const {
  const FaceTable& t = tables_[part];
  const double radius2 = p.wall.radius * p.wall.radius;
  const double* R = mo.R_WB;
  double vb[3], wb[3], eb[3];
  segmentFrame(mo, p, vb, wb, eb);
  const std::size_t n = t.size;
  const double *cx = t.row(0), *cy = t.row(1), *cz = t.row(2), *nx = t.row(3), *ny = t.row(4),
               *nz = t.row(5), *mx = t.row(6), *my = t.row(7), *mz = t.row(8), *area = t.row(9);
  double* __restrict d2 = p_wall + first_face_[part];  // squared distances first, wall pressures after
  double Fx = 0, Fy = 0, Fz = 0, Tx = 0, Ty = 0, Tz = 0;
  const double e0 = eb[0], e1 = eb[1], e2 = eb[2];
  const double e = std::sqrt(e0 * e0 + e1 * e1 + e2 * e2);
  const bool inside = (e + reach_[part]) * (1.0 + 1e-9) <= p.wall.radius;
  double wf = wall_force ? *wall_force : 0.0;
  double we = wall_energy ? *wall_energy : 0.0;
  for (std::size_t c0 = 0, ci = 0; c0 < n; c0 += kChunk, ++ci) {
    const std::size_t c1 = std::min(n, c0 + kChunk);
    const double* ch = &t.chunks[4 * ci];
    const double gx = ch[0] + e0, gy = ch[1] + e1, gz = ch[2] + e2;
    if (inside || (std::sqrt(gx * gx + gy * gy + gz * gz) + ch[3]) * (1.0 + 1e-9) <= p.wall.radius) {
      if (!(chunk_zero && chunk_zero[ci])) std::fill(d2 + c0, d2 + c1, 0.0);
      if (chunk_zero) chunk_zero[ci] = 1;
      continue;
    }
    if (chunk_zero) chunk_zero[ci] = 0;
#pragma omp simd
    for (std::size_t f = c0; f < c1; ++f) {
      const double dx = cx[f] + e0, dy = cy[f] + e1, dz = cz[f] + e2;
      d2[f] = dx * dx + dy * dy + dz * dz;
    }
    for (std::size_t f = c0; f < c1; ++f) {
      if (d2[f] <= radius2) {
        d2[f] = 0.0;
        continue;
      }
      const double c[3] = {cx[f], cy[f], cz[f]};
      const double d[3] = {c[0] + e0, c[1] + e1, c[2] + e2};
      const double v[3] = {vb[0] + wb[1] * c[2] - wb[2] * c[1], vb[1] + wb[2] * c[0] - wb[0] * c[2],
                           vb[2] + wb[0] * c[1] - wb[1] * c[0]};
      const double dist = std::sqrt(d2[f]);
      const double wall = wallPressure(p.wall, dist, (d[0] * v[0] + d[1] * v[1] + d[2] * v[2]) / dist);
      d2[f] = wall;
      wf += wall * area[f];
      const double delta = dist - p.wall.radius;
      if (delta > 0) we += 0.5 * p.wall.stiffness * delta * delta * area[f];
      const double k = -wall * area[f];
      Fx += k * nx[f];
      Fy += k * ny[f];
      Fz += k * nz[f];
      Tx += k * mx[f];
      Ty += k * my[f];
      Tz += k * mz[f];
    }
  }
  if (wall_force) *wall_force = wf;
  if (wall_energy) *wall_energy = we;
  for (int i = 0; i < 3; ++i) {
    force[i] = R[3 * i] * Tx + R[3 * i + 1] * Ty + R[3 * i + 2] * Tz;
    force[3 + i] = R[3 * i] * Fx + R[3 * i + 1] * Fy + R[3 * i + 2] * Fz;
  }
}

}  // namespace fetalsim::contact
