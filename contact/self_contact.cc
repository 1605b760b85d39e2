#include "contact/self_contact.h"

#include "contact/triangle_distance.h"

#include <algorithm>
#ifdef __SSE2__
#include <emmintrin.h>
#include <xmmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#define FETALSIM_SDF_AVX 1
#include <immintrin.h>
#else
#define FETALSIM_SDF_AVX 0
#endif
#include <cstring>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace fetalsim::contact {

// ---------------------------------------------------------------------------------------------
// Point-triangle distance (contact/triangle_distance.h).
double pointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c) {
  return std::sqrt(squaredDistanceToTriangle(p, a, b, c));
}

namespace {

// SDFGen's robust 2-D orientation with a consistent tie-break (Bridson, makelevelset3.cpp): the
// sign of the doubled signed area of (0, p1, p2), never 0 unless p1 == p2, so that a ray
// through an edge or a vertex is counted by exactly one of the triangles sharing it.
int orientation(double x1, double y1, double x2, double y2, double& twice_signed_area) {
  twice_signed_area = y1 * x2 - x1 * y2;
  if (twice_signed_area > 0) return 1;
  if (twice_signed_area < 0) return -1;
  if (y2 > y1) return 1;
  if (y2 < y1) return -1;
  if (x1 > x2) return 1;
  if (x1 < x2) return -1;
  return 0;
}

// Is (x0, y0) in the triangle (x1, y1), (x2, y2), (x3, y3)? Barycentric weights into a, b, c.
bool pointInTriangle2d(double x0, double y0, double x1, double y1, double x2, double y2, double x3, double y3,
                       double& a, double& b, double& c) {
  x1 -= x0, x2 -= x0, x3 -= x0;
  y1 -= y0, y2 -= y0, y3 -= y0;
  const int sa = orientation(x2, y2, x3, y3, a);
  if (sa == 0) return false;
  if (orientation(x3, y3, x1, y1, b) != sa) return false;
  if (orientation(x1, y1, x2, y2, c) != sa) return false;
  const double sum = a + b + c;
  a /= sum, b /= sum, c /= sum;
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The signed distance grid (Bridson's makelevelset3): (1) exact distances at the nodes within
// one cell of each triangle's box, (2) ray-crossing counts along +x per (j, k) row, (3) fast
// sweeping in the 8 diagonal orders, each node trying its neighbours' closest
// triangles, (4) the sign from the parity of crossings left of each node.
SdfGrid::SdfGrid(const SkinMesh& mesh, double h, double margin) {
  if (!(h > 0) || !std::isfinite(h)) throw std::invalid_argument("SDF grid spacing must be > 0");
  if (!(margin >= 0) || !std::isfinite(margin)) throw std::invalid_argument("SDF grid margin must be >= 0");
  if (mesh.triangles.empty() || mesh.vertices.empty()) throw std::invalid_argument("SDF of a mesh without triangles");
  Eigen::Vector3d lo = mesh.vertices[0], hi = lo;
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  h_ = h;
  inv_h_ = 1.0 / h;
  origin_ = lo - Eigen::Vector3d::Constant(margin);
  const Eigen::Vector3d ext = (hi - lo) + Eigen::Vector3d::Constant(2 * margin);
  const double n_i = std::ceil(ext.x() / h) + 1, n_j = std::ceil(ext.y() / h) + 1, n_k = std::ceil(ext.z() / h) + 1;
  if (n_i * n_j * n_k > 64e6)
    throw std::invalid_argument("SDF grid of " + std::to_string(static_cast<long long>(n_i * n_j * n_k)) +
                                " nodes is above the limit of 64 million (raise the spacing)");
  ni_ = std::max(2, static_cast<int>(n_i));
  nj_ = std::max(2, static_cast<int>(n_j));
  nk_ = std::max(2, static_cast<int>(n_k));
  const std::size_t n = static_cast<std::size_t>(ni_) * nj_ * nk_;
  std::vector<double> phi(n, (ni_ + nj_ + nk_) * h);
  tri_.assign(n, -1);
  std::vector<int> crossings(n, 0);
  auto node = [&](int i, int j, int k) -> Eigen::Vector3d { return origin_ + h * Eigen::Vector3d(i, j, k); };
  const auto& V = mesh.vertices;
  const int nt = static_cast<int>(mesh.triangles.size());
  constexpr int kBand = 1;
  for (int t = 0; t < nt; ++t) {
    const Eigen::Vector3i& tr = mesh.triangles[t];
    const Eigen::Vector3d fp = (V[tr[0]] - origin_) * inv_h_, fq = (V[tr[1]] - origin_) * inv_h_,
                          fr = (V[tr[2]] - origin_) * inv_h_;
    const Eigen::Vector3d flo = fp.cwiseMin(fq).cwiseMin(fr), fhi = fp.cwiseMax(fq).cwiseMax(fr);
    // (1) exact distances near the triangle
    auto clampi = [](int x, int n_) { return std::min(std::max(x, 0), n_ - 1); };
    const int i0 = clampi(static_cast<int>(flo.x()) - kBand, ni_), i1 = clampi(static_cast<int>(fhi.x()) + kBand + 1, ni_);
    const int j0 = clampi(static_cast<int>(flo.y()) - kBand, nj_), j1 = clampi(static_cast<int>(fhi.y()) + kBand + 1, nj_);
    const int k0 = clampi(static_cast<int>(flo.z()) - kBand, nk_), k1 = clampi(static_cast<int>(fhi.z()) + kBand + 1, nk_);
    for (int k = k0; k <= k1; ++k)
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          const double d = pointTriangleDistance(node(i, j, k), V[tr[0]], V[tr[1]], V[tr[2]]);
          const std::size_t id = index(i, j, k);
          if (d < phi[id]) {
            phi[id] = d;
            tri_[id] = t;
          }
        }
    // (2) crossings of the rows (j, k) along +x: the crossing lies in (i − 1, i], counted at i
    const int cj0 = clampi(static_cast<int>(std::ceil(flo.y())), nj_), cj1 = clampi(static_cast<int>(std::floor(fhi.y())), nj_);
    const int ck0 = clampi(static_cast<int>(std::ceil(flo.z())), nk_), ck1 = clampi(static_cast<int>(std::floor(fhi.z())), nk_);
    for (int k = ck0; k <= ck1; ++k)
      for (int j = cj0; j <= cj1; ++j) {
        double a, b, c;
        if (pointInTriangle2d(j, k, fp.y(), fp.z(), fq.y(), fq.z(), fr.y(), fr.z(), a, b, c)) {
          const double fi = a * fp.x() + b * fq.x() + c * fr.x();
          const int ii = static_cast<int>(std::ceil(fi));
          if (ii < 0)
            ++crossings[index(0, j, k)];
          else if (ii < ni_)
            ++crossings[index(ii, j, k)];
        }
      }
  }
  // (3) fast sweeping: a node takes a neighbour's closest triangle if it is closer (only
  // when the neighbour's differs from its own: the distance would be the same).
  auto check = [&](const Eigen::Vector3d& x, std::size_t id, std::size_t nb) {
    const int t = tri_[nb];
    if (t < 0 || t == tri_[id]) return;
    const Eigen::Vector3i& tr = mesh.triangles[t];
    const double d = pointTriangleDistance(x, V[tr[0]], V[tr[1]], V[tr[2]]);
    if (d < phi[id]) {
      phi[id] = d;
      tri_[id] = t;
    }
  };
  auto sweep = [&](int di, int dj, int dk) {
    const int ia = di > 0 ? 1 : ni_ - 2, ib = di > 0 ? ni_ : -1;
    const int ja = dj > 0 ? 1 : nj_ - 2, jb = dj > 0 ? nj_ : -1;
    const int ka = dk > 0 ? 1 : nk_ - 2, kb = dk > 0 ? nk_ : -1;
    for (int k = ka; k != kb; k += dk)
      for (int j = ja; j != jb; j += dj)
        for (int i = ia; i != ib; i += di) {
          const Eigen::Vector3d x = node(i, j, k);
          const std::size_t id = index(i, j, k);
          check(x, id, index(i - di, j, k));
          check(x, id, index(i, j - dj, k));
          check(x, id, index(i - di, j - dj, k));
          check(x, id, index(i, j, k - dk));
          check(x, id, index(i - di, j, k - dk));
          check(x, id, index(i, j - dj, k - dk));
          check(x, id, index(i - di, j - dj, k - dk));
        }
  };
  // One pass of the 8 orders (SDFGen makes two): measured on a sphere, a capsule and a
  // superellipsoid skin at 1 mm, the second pass changed no node and doubled the build time.
  sweep(+1, +1, +1);
  sweep(-1, -1, -1);
  sweep(+1, +1, -1);
  sweep(-1, -1, +1);
  sweep(+1, -1, +1);
  sweep(-1, +1, -1);
  sweep(+1, -1, -1);
  sweep(-1, +1, +1);
  // (4) sign: inside where an odd number of crossings lie at or left of the node
  for (int k = 0; k < nk_; ++k)
    for (int j = 0; j < nj_; ++j) {
      int total = 0;
      for (int i = 0; i < ni_; ++i) {
        const std::size_t id = index(i, j, k);
        total += crossings[id];
        if (total % 2 == 1) phi[id] = -phi[id];
      }
    }
  phi_.assign(phi.begin(), phi.end());
}

namespace {

TricubicKernel fastestTricubicKernel() {
#if FETALSIM_SDF_AVX
  if (__builtin_cpu_supports("avx")) return TricubicKernel::avx;
#endif
#ifdef __SSE2__
  return TricubicKernel::sse2;
#else
  return TricubicKernel::scalar;
#endif
}

TricubicKernel g_tricubic_kernel = fastestTricubicKernel();

#if FETALSIM_SDF_AVX
// The tricubic sum of an inner cell (its 4 × 4 × 4 nodes from `base`, rows sj and layers sk
// apart) four z layers at a time: for each y row b the four layers' rows are loaded and
// transposed, so that lane c holds layer c's node a; the contraction along x (value and
// d/dx), then along y (the layers' value, d/dx and d/dy) runs in the lanes, and the last one
// along z adds the lanes in the scalar loop's order (0 + layer 0 + layer 1 + ...). AVX without
// fused multiply-add rounds each product and sum as the scalar code does: the same value and
// gradient bit for bit.
__attribute__((target("avx"))) double tricubicAvx(const float* base, std::size_t sj, std::size_t sk, const double* wx,
                                                  const double* dwx, const double* wy, const double* dwy,
                                                  const double* wz, const double* dwz, double inv_h, double* grad) {
  __m256d PZ = _mm256_setzero_pd(), GXZ = _mm256_setzero_pd(), GYZ = _mm256_setzero_pd();
  for (std::size_t b = 0; b < 4; ++b) {
    const float* row = base + sj * b;
    __m128 r0 = _mm_loadu_ps(row), r1 = _mm_loadu_ps(row + sk), r2 = _mm_loadu_ps(row + 2 * sk),
           r3 = _mm_loadu_ps(row + 3 * sk);
    _MM_TRANSPOSE4_PS(r0, r1, r2, r3);  // r_a: node a of the four layers
    const __m256d c0 = _mm256_cvtps_pd(r0), c1 = _mm256_cvtps_pd(r1), c2 = _mm256_cvtps_pd(r2),
                  c3 = _mm256_cvtps_pd(r3);
    __m256d V = _mm256_setzero_pd(), DV = _mm256_setzero_pd();
    V = _mm256_add_pd(V, _mm256_mul_pd(_mm256_set1_pd(wx[0]), c0));
    DV = _mm256_add_pd(DV, _mm256_mul_pd(_mm256_set1_pd(dwx[0]), c0));
    V = _mm256_add_pd(V, _mm256_mul_pd(_mm256_set1_pd(wx[1]), c1));
    DV = _mm256_add_pd(DV, _mm256_mul_pd(_mm256_set1_pd(dwx[1]), c1));
    V = _mm256_add_pd(V, _mm256_mul_pd(_mm256_set1_pd(wx[2]), c2));
    DV = _mm256_add_pd(DV, _mm256_mul_pd(_mm256_set1_pd(dwx[2]), c2));
    V = _mm256_add_pd(V, _mm256_mul_pd(_mm256_set1_pd(wx[3]), c3));
    DV = _mm256_add_pd(DV, _mm256_mul_pd(_mm256_set1_pd(dwx[3]), c3));
    const __m256d w = _mm256_set1_pd(wy[b]);
    PZ = _mm256_add_pd(PZ, _mm256_mul_pd(w, V));
    GXZ = _mm256_add_pd(GXZ, _mm256_mul_pd(w, DV));
    GYZ = _mm256_add_pd(GYZ, _mm256_mul_pd(_mm256_set1_pd(dwy[b]), V));
  }
  const __m256d Wz = _mm256_loadu_pd(wz), dWz = _mm256_loadu_pd(dwz);
  // Rows (lanes: the layers) of the z sums' terms: P, Gx, Gy, Gz; transposed so that each
  // vector holds one layer's four terms, then summed layer by layer.
  const __m256d mP = _mm256_mul_pd(Wz, PZ), mGx = _mm256_mul_pd(Wz, GXZ), mGy = _mm256_mul_pd(Wz, GYZ),
                mGz = _mm256_mul_pd(dWz, PZ);
  const __m256d t0 = _mm256_unpacklo_pd(mP, mGx), t1 = _mm256_unpackhi_pd(mP, mGx);  // (P0 Gx0 P2 Gx2), (P1 Gx1 P3 Gx3)
  const __m256d t2 = _mm256_unpacklo_pd(mGy, mGz), t3 = _mm256_unpackhi_pd(mGy, mGz);
  const __m256d l0 = _mm256_permute2f128_pd(t0, t2, 0x20), l1 = _mm256_permute2f128_pd(t1, t3, 0x20);
  const __m256d l2 = _mm256_permute2f128_pd(t0, t2, 0x31), l3 = _mm256_permute2f128_pd(t1, t3, 0x31);
  __m256d acc = _mm256_setzero_pd();
  acc = _mm256_add_pd(acc, l0);
  acc = _mm256_add_pd(acc, l1);
  acc = _mm256_add_pd(acc, l2);
  acc = _mm256_add_pd(acc, l3);
  double r[4];
  _mm256_storeu_pd(r, acc);
  grad[0] = r[1] * inv_h;
  grad[1] = r[2] * inv_h;
  grad[2] = r[3] * inv_h;
  return r[0];
}
#endif

}  // namespace

TricubicKernel tricubicKernel() { return g_tricubic_kernel; }

bool setTricubicKernel(TricubicKernel k) {
  switch (k) {
    case TricubicKernel::scalar: break;
    case TricubicKernel::sse2:
#ifndef __SSE2__
      return false;
#endif
      break;
    case TricubicKernel::avx:
#if FETALSIM_SDF_AVX
      if (!__builtin_cpu_supports("avx")) return false;
#else
      return false;
#endif
      break;
  }
  g_tricubic_kernel = k;
  return true;
}

// kFarGradient: whether the trilinear gradient and the triangle are wanted where the value is
// above half a spacing (query) or not (queryNear: the self-contact's candidates, most of which
// lie there, skip their arithmetic).
template <bool kFarGradient>
double SdfGrid::lookup(const double* p, double* grad, int* tri) const {
  const double fx = (p[0] - origin_[0]) * inv_h_, fy = (p[1] - origin_[1]) * inv_h_, fz = (p[2] - origin_[2]) * inv_h_;
  if (!(fx >= 0 && fy >= 0 && fz >= 0 && fx <= ni_ - 1 && fy <= nj_ - 1 && fz <= nk_ - 1))
    return std::numeric_limits<double>::infinity();
  const int i = std::min(static_cast<int>(fx), ni_ - 2), j = std::min(static_cast<int>(fy), nj_ - 2),
            k = std::min(static_cast<int>(fz), nk_ - 2);
  const double tx = fx - i, ty = fy - j, tz = fz - k;
  const std::size_t sj = static_cast<std::size_t>(ni_), sk = sj * static_cast<std::size_t>(nj_);
  const float* c = phi_.data() + index(i, j, k);
  const double v000 = c[0], v100 = c[1], v010 = c[sj], v110 = c[sj + 1];
  const double v001 = c[sk], v101 = c[sk + 1], v011 = c[sk + sj], v111 = c[sk + sj + 1];
  // Along x on the four edges, then y, then z.
  const double e00 = v000 + tx * (v100 - v000), e10 = v010 + tx * (v110 - v010);
  const double e01 = v001 + tx * (v101 - v001), e11 = v011 + tx * (v111 - v011);
  const double f0 = e00 + ty * (e10 - e00), f1 = e01 + ty * (e11 - e01);
  const double phi = f0 + tz * (f1 - f0);
  if (!kFarGradient && phi > 0.5 * h_) return phi;
  const double dx00 = v100 - v000, dx10 = v110 - v010, dx01 = v101 - v001, dx11 = v111 - v011;
  const double gx0 = dx00 + ty * (dx10 - dx00), gx1 = dx01 + ty * (dx11 - dx01);
  grad[0] = (gx0 + tz * (gx1 - gx0)) * inv_h_;
  grad[1] = ((e10 - e00) + tz * ((e11 - e01) - (e10 - e00))) * inv_h_;
  grad[2] = (f1 - f0) * inv_h_;
  if (tri) tri[0] = tri_[index(i + (tx > 0.5), j + (ty > 0.5), k + (tz > 0.5))];
  if (phi > 0.5 * h_) return phi;  // away from the surface: no contact with either interpolant
  // Near and inside the surface: Catmull-Rom tricubic interpolation of the 4 × 4 × 4 nodes around
  // the cell (C¹: the distance's gradient, hence the contact force's direction, does not jump
  // where a point crosses a cell face, as the trilinear one does), and its exact gradient.
  // Contracted along x, then y, then z. Nodes beyond the grid are clamped to its border (the
  // margin keeps the surface at least one cell inside it).
  auto weights = [](double t, double* w, double* dw) {
    const double t2 = t * t, t3 = t2 * t;
    w[0] = 0.5 * (-t3 + 2 * t2 - t);
    w[1] = 0.5 * (3 * t3 - 5 * t2 + 2);
    w[2] = 0.5 * (-3 * t3 + 4 * t2 + t);
    w[3] = 0.5 * (t3 - t2);
    dw[0] = 0.5 * (-3 * t2 + 4 * t - 1);
    dw[1] = 0.5 * (9 * t2 - 10 * t);
    dw[2] = 0.5 * (-9 * t2 + 8 * t + 1);
    dw[3] = 0.5 * (3 * t2 - 2 * t);
  };
  double wx[4], dwx[4], wy[4], dwy[4], wz[4], dwz[4];
  weights(tx, wx, dwx);
  weights(ty, wy, dwy);
  weights(tz, wz, dwz);
#ifdef __SSE2__
  const bool packed = i >= 1 && j >= 1 && k >= 1 && i + 2 <= ni_ - 1 && j + 2 <= nj_ - 1 && k + 2 <= nk_ - 1;
#if FETALSIM_SDF_AVX
  if (packed && g_tricubic_kernel == TricubicKernel::avx)
    return tricubicAvx(phi_.data() + index(i - 1, j - 1, k - 1), sj, sk, wx, dwx, wy, dwy, wz, dwz, inv_h_, grad);
#endif
  if (packed && g_tricubic_kernel != TricubicKernel::scalar) {
    // Inside the grid (no node clamped): the same sums in the same order, two lanes at a time
    // ((value, d/dx) along x, (value, d/dx) along y, (value, d/dx) and (d/dy, d/dz) along z);
    // SSE2's packed products and sums round as the scalar ones do, so the result is the
    // scalar loop's below bit for bit (tests/contact/test_self_contact.cc).
    __m128d wdx[4];
    for (int a = 0; a < 4; ++a) wdx[a] = _mm_set_pd(dwx[a], wx[a]);
    const float* base = phi_.data() + index(i - 1, j - 1, k - 1);
    __m128d PGx = _mm_setzero_pd(), GyGz = _mm_setzero_pd();
    for (int c3 = 0; c3 < 4; ++c3) {
      __m128d pg = _mm_setzero_pd();  // (pz, gxz)
      double gyz = 0;
      for (int b = 0; b < 4; ++b) {
        const __m128 f = _mm_loadu_ps(base + sj * static_cast<std::size_t>(b) + sk * static_cast<std::size_t>(c3));
        const __m128d lo = _mm_cvtps_pd(f), hi = _mm_cvtps_pd(_mm_movehl_ps(f, f));
        __m128d x = _mm_setzero_pd();  // (v, dv)
        x = _mm_add_pd(x, _mm_mul_pd(wdx[0], _mm_unpacklo_pd(lo, lo)));
        x = _mm_add_pd(x, _mm_mul_pd(wdx[1], _mm_unpackhi_pd(lo, lo)));
        x = _mm_add_pd(x, _mm_mul_pd(wdx[2], _mm_unpacklo_pd(hi, hi)));
        x = _mm_add_pd(x, _mm_mul_pd(wdx[3], _mm_unpackhi_pd(hi, hi)));
        pg = _mm_add_pd(pg, _mm_mul_pd(_mm_set1_pd(wy[b]), x));
        gyz += dwy[b] * _mm_cvtsd_f64(x);
      }
      PGx = _mm_add_pd(PGx, _mm_mul_pd(_mm_set1_pd(wz[c3]), pg));
      GyGz = _mm_add_pd(GyGz, _mm_mul_pd(_mm_set_pd(dwz[c3], wz[c3]), _mm_set_pd(_mm_cvtsd_f64(pg), gyz)));
    }
    double pgx[2], gygz[2];
    _mm_storeu_pd(pgx, PGx);
    _mm_storeu_pd(gygz, GyGz);
    grad[0] = pgx[1] * inv_h_;
    grad[1] = gygz[0] * inv_h_;
    grad[2] = gygz[1] * inv_h_;
    return pgx[0];
  }
#endif
  int ii[4], jj[4], kk[4];
  for (int a = 0; a < 4; ++a) {
    ii[a] = std::clamp(i - 1 + a, 0, ni_ - 1);
    jj[a] = std::clamp(j - 1 + a, 0, nj_ - 1);
    kk[a] = std::clamp(k - 1 + a, 0, nk_ - 1);
  }
  double P = 0, Gx = 0, Gy = 0, Gz = 0;
  for (int c3 = 0; c3 < 4; ++c3) {
    double pz = 0, gxz = 0, gyz = 0;  // this z layer: value, d/dx, d/dy
    for (int b = 0; b < 4; ++b) {
      const float* row = phi_.data() + index(0, jj[b], kk[c3]);
      double v = 0, dv = 0;  // along x
      for (int a = 0; a < 4; ++a) {
        const double n = row[ii[a]];
        v += wx[a] * n;
        dv += dwx[a] * n;
      }
      pz += wy[b] * v;
      gxz += wy[b] * dv;
      gyz += dwy[b] * v;
    }
    P += wz[c3] * pz;
    Gx += wz[c3] * gxz;
    Gy += wz[c3] * gyz;
    Gz += dwz[c3] * pz;
  }
  grad[0] = Gx * inv_h_;
  grad[1] = Gy * inv_h_;
  grad[2] = Gz * inv_h_;
  return P;
}

double SdfGrid::query(const double* p, double* grad, int* tri) const { return lookup<true>(p, grad, tri); }
double SdfGrid::queryNear(const double* p, double* grad, int* tri) const { return lookup<false>(p, grad, tri); }

// ---------------------------------------------------------------------------------------------

namespace {
constexpr std::size_t kClusterPoints = 32;

// Split the points order[begin, end) by the median along the longest axis of their box until
// at most kClusterPoints remain; leaves in depth-first order.
template <class Leaf>
void splitPoints(const std::vector<Eigen::Vector3d>& x, std::vector<std::size_t>& order, std::size_t begin,
                 std::size_t end, Leaf&& leaf) {
  Eigen::Vector3d lo = x[order[begin]], hi = lo;
  for (std::size_t k = begin; k < end; ++k) {
    lo = lo.cwiseMin(x[order[k]]);
    hi = hi.cwiseMax(x[order[k]]);
  }
  if (end - begin <= kClusterPoints) {
    leaf(begin, end, lo, hi);
    return;
  }
  int axis;
  (hi - lo).maxCoeff(&axis);
  const std::size_t mid = begin + (end - begin) / 2;
  std::nth_element(order.begin() + static_cast<long>(begin), order.begin() + static_cast<long>(mid),
                   order.begin() + static_cast<long>(end),
                   [&](std::size_t a, std::size_t b) { return x[a][axis] < x[b][axis]; });
  splitPoints(x, order, begin, mid, leaf);
  splitPoints(x, order, mid, end, leaf);
}
}  // namespace

ContactPointSet::ContactPointSet(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& w) {
  if (x.size() != w.size()) throw std::invalid_argument("self-contact: one weight per point");
  size = x.size();
  rows.resize(4 * size);
  index.resize(size);
  for (std::size_t f = 0; f < size; ++f) index[f] = f;
  if (size > 0)
    splitPoints(x, index, 0, size, [&](std::size_t b, std::size_t e, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
      Cluster c;
      for (int r = 0; r < 3; ++r) {
        c.c[r] = 0.5 * (lo[r] + hi[r]);
        c.e[r] = 0.5 * (hi[r] - lo[r]);
      }
      c.radius = 0.5 * (hi - lo).norm();
      c.begin = b;
      c.end = e;
      clusters.push_back(c);
    });
  for (std::size_t k = 0; k < size; ++k) {
    for (int r = 0; r < 3; ++r) rows[r * size + k] = x[index[k]][r];
    rows[3 * size + k] = w[index[k]];
  }
  if (size > 0) {
    Eigen::Vector3d lo = x[0], hi = lo;
    for (const Eigen::Vector3d& p : x) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    for (int r = 0; r < 3; ++r) {
      box_c[r] = 0.5 * (lo[r] + hi[r]);
      box_e[r] = 0.5 * (hi[r] - lo[r]);
    }
  }
}

SelfContact::SelfContact(const std::vector<const SkinMesh*>& parts, const std::vector<int>& segments,
                         const std::vector<std::pair<int, int>>& ignore, double grid, double margin,
                         const std::vector<std::vector<Eigen::Vector3d>>& probes,
                         const std::vector<const SkinMesh*>& surfaces) {
  if (parts.size() != segments.size()) throw std::invalid_argument("self-contact: one segment per skin part");
  if (!probes.empty() && probes.size() != parts.size())
    throw std::invalid_argument("self-contact: one list of probe points per skin part");
  if (!surfaces.empty() && surfaces.size() != parts.size())
    throw std::invalid_argument("self-contact: one surface mesh per skin part");
  for (std::size_t pi = 0; pi < parts.size(); ++pi) {
    const SkinMesh& m = *parts[pi];
    const SkinMesh& surface = surfaces.empty() ? m : *surfaces[pi];
    Part p;
    p.sdf = SdfGrid(surface, grid, margin);
    p.segment = segments[pi];
    p.first_face = faces_;
    std::vector<Eigen::Vector3d> c;
    std::vector<double> area;
    for (const SkinFace& f : m.faces) {
      c.push_back(f.centroid);
      area.push_back(f.area);
    }
    p.faces = ContactPointSet(c, area);
    faces_ += p.faces.size;
    // The region of each of the grid's triangles (the surface mesh's), as an index into the
    // part's own regions (by name; −1 for a region the part's mesh does not have).
    p.face_region.assign(surface.triangles.size(), 0);
    for (std::size_t t = 0; t < surface.face_region.size() && t < surface.triangles.size(); ++t) {
      const int r = surface.face_region[t];
      if (&surface == &m || r < 0 || static_cast<std::size_t>(r) >= surface.regions.size()) {
        p.face_region[t] = r;
        continue;
      }
      const auto it = std::find(m.regions.begin(), m.regions.end(), surface.regions[static_cast<std::size_t>(r)]);
      p.face_region[t] = it == m.regions.end() ? -1 : static_cast<int>(it - m.regions.begin());
    }
    p.box_lo = p.box_hi = m.vertices[0];
    for (const SkinMesh* mesh : {&m, &surface})
      for (const auto& v : mesh->vertices) {
        p.box_lo = p.box_lo.cwiseMin(v);
        p.box_hi = p.box_hi.cwiseMax(v);
      }
    for (const SkinFace& f : m.faces) {  // the faces' quadrature points may lie outside the vertices' box
      p.box_lo = p.box_lo.cwiseMin(f.centroid);
      p.box_hi = p.box_hi.cwiseMax(f.centroid);
    }
    if (!probes.empty()) {
      p.probes = ContactPointSet(probes[pi], std::vector<double>(probes[pi].size(), 0.0));
      for (std::size_t& i : p.probes.index) i += probes_;
      probes_ += p.probes.size;
      p.first_probe_cluster = probe_clusters_;
      probe_cluster_.resize(probes_);
      for (std::size_t c = 0; c < p.probes.clusters.size(); ++c)
        for (std::size_t f = p.probes.clusters[c].begin; f < p.probes.clusters[c].end; ++f)
          probe_cluster_[p.probes.index[f]] = static_cast<std::uint32_t>(probe_clusters_ + c);
      probe_clusters_ += p.probes.clusters.size();
      for (const auto& v : probes[pi]) {  // the broad phase's box holds the probes too
        p.box_lo = p.box_lo.cwiseMin(v);
        p.box_hi = p.box_hi.cwiseMax(v);
      }
    }
    p.box_c = 0.5 * (p.box_lo + p.box_hi);
    p.box_e = 0.5 * (p.box_hi - p.box_lo);
    parts_.push_back(std::move(p));
  }
  auto ignored = [&](int sa, int sb) {
    for (const auto& [x, y] : ignore)
      if ((x == sa && y == sb) || (x == sb && y == sa)) return true;
    return sa == sb;
  };
  for (std::size_t a = 0; a < parts_.size(); ++a)
    for (std::size_t b = a + 1; b < parts_.size(); ++b)
      if (!ignored(parts_[a].segment, parts_[b].segment)) allowed_.emplace_back(static_cast<int>(a), static_cast<int>(b));
}

SelfContactScratch SelfContact::makeScratch() const {
  SelfContactScratch s;
  s.box_W.assign(6 * parts_.size(), 0.0);
  s.pairs.assign(2 * allowed_.size(), 0);
  s.candidates = 0;
  s.touched.assign(faces_, 0);
  s.n_touched = 0;
  s.last_p_self = nullptr;
  s.pair_index.assign(allowed_.size(), 0);
  s.geometry.assign(2 * allowed_.size(), SelfContactScratch::PairGeometry{});
  // One entry per face: a face inside two skins at once is rare; a pool that overflows only
  // leaves the pairs beyond it uncached.
  for (auto& pool : s.pool) pool.assign(faces_, SelfContactScratch::InsideFace{});
  s.probe_cluster_on.assign(probe_clusters_, 1);
  return s;
}

// Broad phase: each skin's box turned into ground (centre R·c + p, half extents |R|·e), then
// the allowed pairs whose ground boxes overlap. With at most 171 pairs for 19 segments this
// brute force costs well under a microsecond (docs/choices.md compares FCL's managers).
void SelfContact::findCandidates(const PartMotion* motion, SelfContactScratch& s) const {
  for (std::size_t pi = 0; pi < parts_.size(); ++pi) {
    const Part& p = parts_[pi];
    const double* R = motion[pi].R_WB;
    const double* o = motion[pi].p_WB;
    double* box = &s.box_W[6 * pi];
    for (int r = 0; r < 3; ++r) {
      const double c = o[r] + R[3 * r] * p.box_c[0] + R[3 * r + 1] * p.box_c[1] + R[3 * r + 2] * p.box_c[2];
      const double e = std::fabs(R[3 * r]) * p.box_e[0] + std::fabs(R[3 * r + 1]) * p.box_e[1] +
                       std::fabs(R[3 * r + 2]) * p.box_e[2];
      box[r] = c - e;
      box[3 + r] = c + e;
    }
  }
  std::size_t n = 0;
  for (std::size_t k = 0; k < allowed_.size(); ++k) {
    const auto [a, b] = allowed_[k];
    const double* ba = &s.box_W[6 * a];
    const double* bb = &s.box_W[6 * b];
    if (ba[0] <= bb[3] && bb[0] <= ba[3] && ba[1] <= bb[4] && bb[1] <= ba[4] && ba[2] <= bb[5] && bb[2] <= ba[5]) {
      s.pairs[2 * n] = a;
      s.pairs[2 * n + 1] = b;
      s.pair_index[n] = static_cast<int>(k);
      ++n;
    }
  }
  s.candidates = n;
}

SelfContactTotals SelfContact::calcDepths(const PartMotion* motion, const SelfContactParams& p,
                                          SelfContactScratch& s, const SelfContactOutput& out, bool linearised) const {
  // Without an ordinary call before it, a linearised one has no base: it is an ordinary one.
  if (s.epoch == 0) linearised = false;
  // Reset: the faces the last call touched (the others hold 0 and −1 already), or all of them
  // for outputs this scratch has not written.
  if (s.last_p_self == out.p_self) {
    for (std::size_t i = 0; i < s.n_touched; ++i) {
      const std::size_t f = s.touched[i];
      out.p_self[f] = 0.0;
      out.other_segment[f] = -1;
      out.other_region[f] = -1;
    }
  } else {
    std::fill(out.p_self, out.p_self + faces_, 0.0);
    std::fill(out.other_segment, out.other_segment + faces_, -1);
    std::fill(out.other_region, out.other_region + faces_, -1);
    s.last_p_self = out.p_self;
  }
  s.n_touched = 0;
  if (!linearised) {
    ++s.epoch;
    s.pool_used[1 - s.pool_last] = 0;
  }
  SelfContactTotals tot;
  for (std::size_t c = 0; c < s.candidates; ++c) {
    const std::size_t a = static_cast<std::size_t>(s.pairs[2 * c]), b = static_cast<std::size_t>(s.pairs[2 * c + 1]);
    const std::size_t k = static_cast<std::size_t>(s.pair_index[c]);
    oneWay(a, b, motion, p, out, tot, s, s.geometry[2 * k], linearised);
    oneWay(b, a, motion, p, out, tot, s, s.geometry[2 * k + 1], linearised);
  }
  if (!linearised) s.pool_last = 1 - s.pool_last;
  return tot;
}

// Faces of A inside B. A's centroid c_A (A's frame) is x = R_BA·c_A + t_BA in B's frame, with
// R_BA = R_Bᵀ·R_A and t_BA = R_Bᵀ·(p_A − p_B). Inside B (φ < 0): δ = −φ, the gradient g in
// ground, the penetration rate δ̇ = −g·(v_A(c) − v_B(c)) from both segments' velocities at the
// point c (ground), p = E·δ·(1 + d·δ̇)₊, and f = ½·p·A·g on A at c, −f on B at c.
// B's frame from A's (R_BA row-major, t_BA), and whether A's box, seen in B's frame, overlaps
// B's box (if not, the pair has nothing to do).
void SelfContact::relativeTransform(const double* RA, const double* pA, const double* RB, const double* pB, double* R,
                                    double* t) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R[3 * i + j] = RB[i] * RA[j] + RB[3 + i] * RA[3 + j] + RB[6 + i] * RA[6 + j];
    t[i] = RB[i] * (pA[0] - pB[0]) + RB[3 + i] * (pA[1] - pB[1]) + RB[6 + i] * (pA[2] - pB[2]);
  }
}

bool SelfContact::relativePose(const ContactPointSet& S, const Part& B, const PartMotion& ma, const PartMotion& mb,
                               double* R, double* t) {
  relativeTransform(ma.R_WB, ma.p_WB, mb.R_WB, mb.p_WB, R, t);
  for (int i = 0; i < 3; ++i) {
    const double c = t[i] + R[3 * i] * S.box_c[0] + R[3 * i + 1] * S.box_c[1] + R[3 * i + 2] * S.box_c[2];
    const double e = std::fabs(R[3 * i]) * S.box_e[0] + std::fabs(R[3 * i + 1]) * S.box_e[1] +
                     std::fabs(R[3 * i + 2]) * S.box_e[2];
    if (c - e > B.box_hi[i] || c + e < B.box_lo[i]) return false;
  }
  return true;
}

// The points of S on A inside B. A cluster is skipped if its box (in B's frame) misses B's box,
// or if B's distance at its centre exceeds what any of its points can be closer by: the
// trilinear interpolant is √3-Lipschitz (each gradient component is a mean of node differences
// ≤ h), plus one spacing for the swept (not exact) node distances away from the surface and one
// for the tricubic interpolant used near it (it stays within a fraction of a spacing of the
// trilinear one there).
template <class Inside>
void SelfContact::insidePoints(const ContactPointSet& S, std::size_t a, std::size_t b, const PartMotion* motion,
                               SelfContactTotals* counters, Inside&& inside, const unsigned char* cluster_on) const {
  const Part& B = parts_[b];
  double R[9], t[3];  // R_BA (row-major), t_BA
  if (S.size == 0 || !relativePose(S, B, motion[a], motion[b], R, t)) return;
  const double* cx = S.rows.data();
  const double* cy = cx + S.size;
  const double* cz = cy + S.size;
  const double lo0 = B.box_lo[0], lo1 = B.box_lo[1], lo2 = B.box_lo[2], hi0 = B.box_hi[0], hi1 = B.box_hi[1],
               hi2 = B.box_hi[2];
  const double slack = 2.0 * B.sdf.spacing();
  for (std::size_t ci = 0; ci < S.clusters.size(); ++ci) {
    if (cluster_on && !cluster_on[ci]) continue;
    const ContactPointSet::Cluster& cl = S.clusters[ci];
    const double xc[3] = {t[0] + R[0] * cl.c[0] + R[1] * cl.c[1] + R[2] * cl.c[2],
                          t[1] + R[3] * cl.c[0] + R[4] * cl.c[1] + R[5] * cl.c[2],
                          t[2] + R[6] * cl.c[0] + R[7] * cl.c[1] + R[8] * cl.c[2]};
    bool apart = false;
    for (int i = 0; i < 3 && !apart; ++i) {
      const double e = std::fabs(R[3 * i]) * cl.e[0] + std::fabs(R[3 * i + 1]) * cl.e[1] + std::fabs(R[3 * i + 2]) * cl.e[2];
      apart = xc[i] - e > B.box_hi[i] || xc[i] + e < B.box_lo[i];
    }
    if (apart) continue;
    double gc[3];
    const double phi_c = B.sdf.queryNear(xc, gc);  // +inf outside B's grid: not a reason to skip
    if (std::isfinite(phi_c) && phi_c > 1.7320508075688772 * cl.radius + slack) continue;
    if (counters) counters->tested += cl.end - cl.begin;
    for (std::size_t f = cl.begin; f < cl.end; ++f) {
      const double x[3] = {t[0] + R[0] * cx[f] + R[1] * cy[f] + R[2] * cz[f],
                           t[1] + R[3] * cx[f] + R[4] * cy[f] + R[5] * cz[f],
                           t[2] + R[6] * cx[f] + R[7] * cy[f] + R[8] * cz[f]};
      if (x[0] < lo0 || x[0] > hi0 || x[1] < lo1 || x[1] > hi1 || x[2] < lo2 || x[2] > hi2) continue;
      if (counters) ++counters->in_box;
      double g[3];
      int tri;
      const double phi = B.sdf.queryNear(x, g, &tri);
      if (!(phi < 0)) continue;
      inside(f, phi, g, tri);
    }
  }
}

template <class Visit>
void SelfContact::contactAt(const ContactPointSet& S, std::size_t f, double phi, const double* g, int tri,
                            const PartMotion& ma, const PartMotion& mb, const SelfContactParams& prm, Visit&& visit) {
  const double *RA = ma.R_WB, *RB = mb.R_WB, *pA = ma.p_WB, *pB = mb.p_WB;
  const double *wA = ma.w_WB, *wB = mb.w_WB, *vA = ma.v_WB, *vB = mb.v_WB;
  const double* cx = S.rows.data();
  const double* cy = cx + S.size;
  const double* cz = cy + S.size;
  const double delta = -phi;
  // Ground: the gradient, the point, and the velocities of the point on A and on B.
  double gw[3], c[3], rA[3], rB[3];
  for (int i = 0; i < 3; ++i) {
    gw[i] = RB[3 * i] * g[0] + RB[3 * i + 1] * g[1] + RB[3 * i + 2] * g[2];
    rA[i] = RA[3 * i] * cx[f] + RA[3 * i + 1] * cy[f] + RA[3 * i + 2] * cz[f];
    c[i] = pA[i] + rA[i];
    rB[i] = c[i] - pB[i];
  }
  const double dv[3] = {vA[0] + wA[1] * rA[2] - wA[2] * rA[1] - (vB[0] + wB[1] * rB[2] - wB[2] * rB[1]),
                        vA[1] + wA[2] * rA[0] - wA[0] * rA[2] - (vB[1] + wB[2] * rB[0] - wB[0] * rB[2]),
                        vA[2] + wA[0] * rA[1] - wA[1] * rA[0] - (vB[2] + wB[0] * rB[1] - wB[1] * rB[0])};
  const double delta_dot = -(gw[0] * dv[0] + gw[1] * dv[1] + gw[2] * dv[2]);
  const double pr = prm.stiffness * delta * std::max(0.0, 1.0 + prm.damping * delta_dot);
  visit(f, delta, pr, gw, rA, rB, tri);
}

template <class Visit>
void SelfContact::narrowPhase(const ContactPointSet& S, std::size_t a, std::size_t b, const PartMotion* motion,
                              const SelfContactParams& prm, SelfContactTotals* counters, Visit&& visit,
                              const unsigned char* cluster_on) const {
  insidePoints(
      S, a, b, motion, counters,
      [&](std::size_t f, double phi, const double* g, int tri) { contactAt(S, f, phi, g, tri, motion[a], motion[b], prm, visit); },
      cluster_on);
}

// Faces of A inside B: a face at centroid c (ground) with depth δ gets f = ½·p·A·∇φ_B on A at
// c and −f on B at c.
void SelfContact::oneWay(std::size_t a, std::size_t b, const PartMotion* motion, const SelfContactParams& prm,
                         const SelfContactOutput& out, SelfContactTotals& tot, SelfContactScratch& s,
                         SelfContactScratch::PairGeometry& cache, bool linearised) const {
  const Part& A = parts_[a];
  const Part& B = parts_[b];
  const double* area = A.faces.rows.data() + 3 * A.faces.size;
  double F[3] = {0, 0, 0}, TA[3] = {0, 0, 0}, TB[3] = {0, 0, 0};  // force on A; torques about p_A, p_B
  bool touched_pair = false;
  const auto visit = [&](std::size_t f, double delta, double pr, const double* gw, const double* rA, const double* rB,
                         int tri) {
    const double Af = area[f];
    tot.energy += 0.25 * prm.stiffness * Af * delta * delta;
    if (!(pr > 0)) return;
    touched_pair = true;
    const std::size_t gf = A.first_face + A.faces.index[f];
    if (pr > out.p_self[gf]) {  // the deeper contact names the other skin
      out.other_segment[gf] = B.segment;
      out.other_region[gf] = tri >= 0 && static_cast<std::size_t>(tri) < B.face_region.size()
                                 ? B.face_region[static_cast<std::size_t>(tri)]
                                 : -1;
    }
    if (out.p_self[gf] == 0) {
      ++tot.faces;
      s.touched[s.n_touched++] = gf;
    }
    out.p_self[gf] += pr;
    tot.force += pr * Af;
    const double k = 0.5 * pr * Af;
    const double fw[3] = {k * gw[0], k * gw[1], k * gw[2]};
    F[0] += fw[0], F[1] += fw[1], F[2] += fw[2];
    TA[0] += rA[1] * fw[2] - rA[2] * fw[1];
    TA[1] += rA[2] * fw[0] - rA[0] * fw[2];
    TA[2] += rA[0] * fw[1] - rA[1] * fw[0];
    TB[0] += rB[1] * fw[2] - rB[2] * fw[1];
    TB[1] += rB[2] * fw[0] - rB[0] * fw[2];
    TB[2] += rB[0] * fw[1] - rB[1] * fw[0];
  };
  const PartMotion &ma = motion[a], &mb = motion[b];
  if (linearised && cache.epoch != 0 && cache.epoch == s.epoch) {
    // A Jacobian column (calcDepths): the base's faces inside, their depths moved to first
    // order, x − x_base = (R − R₀)·c + (t − t₀) in B's frame (R, t now; R₀, t₀ at the base).
    double R[9], t[3], R0[9], t0[3], dR[9], dt[3];
    relativeTransform(ma.R_WB, ma.p_WB, mb.R_WB, mb.p_WB, R, t);
    relativeTransform(cache.pose, cache.pose + 9, cache.pose + 12, cache.pose + 21, R0, t0);
    for (int i = 0; i < 9; ++i) dR[i] = R[i] - R0[i];
    for (int i = 0; i < 3; ++i) dt[i] = t[i] - t0[i];
    const double* cx = A.faces.rows.data();
    const double* cy = cx + A.faces.size;
    const double* cz = cy + A.faces.size;
    tot.tested += cache.tested;
    tot.in_box += cache.in_box;
    const SelfContactScratch::InsideFace* kept = s.pool[s.pool_last].data() + cache.begin;
    for (std::size_t i = 0; i < cache.count; ++i) {
      const SelfContactScratch::InsideFace& e = kept[i];
      const double c0 = cx[e.f], c1 = cy[e.f], c2 = cz[e.f];
      const double d0 = dR[0] * c0 + dR[1] * c1 + dR[2] * c2 + dt[0];
      const double d1 = dR[3] * c0 + dR[4] * c1 + dR[5] * c2 + dt[1];
      const double d2 = dR[6] * c0 + dR[7] * c1 + dR[8] * c2 + dt[2];
      const double phi = e.phi + e.g[0] * d0 + e.g[1] * d1 + e.g[2] * d2;
      if (phi < 0) contactAt(A.faces, e.f, phi, e.g, e.tri, ma, mb, prm, visit);
    }
  } else if (linearised) {
    // A pair the base did not compute: in full, its geometry not kept.
    insidePoints(A.faces, a, b, motion, &tot, [&](std::size_t f, double phi, const double* g, int tri) {
      contactAt(A.faces, f, phi, g, tri, ma, mb, prm, visit);
    });
  } else {
    // The geometry: replayed if both parts are where they were at the last evaluation, else
    // found afresh (and kept for the next one). Either way the same faces, in the same order,
    // with the same depths and gradients: the same arithmetic follows, bit for bit.
    double pose[24];
    std::copy(ma.R_WB, ma.R_WB + 9, pose);
    std::copy(ma.p_WB, ma.p_WB + 3, pose + 9);
    std::copy(mb.R_WB, mb.R_WB + 9, pose + 12);
    std::copy(mb.p_WB, mb.p_WB + 3, pose + 21);
    const int cur = 1 - s.pool_last;
    std::vector<SelfContactScratch::InsideFace>& pool = s.pool[cur];
    std::size_t& used = s.pool_used[cur];
    const std::size_t begin = used;
    if (cache.epoch != 0 && cache.epoch + 1 == s.epoch && std::memcmp(cache.pose, pose, sizeof pose) == 0) {
      tot.tested += cache.tested;
      tot.in_box += cache.in_box;
      const bool fits = used + cache.count <= pool.size();
      const SelfContactScratch::InsideFace* kept = s.pool[s.pool_last].data() + cache.begin;
      for (std::size_t i = 0; i < cache.count; ++i) {
        const SelfContactScratch::InsideFace& e = kept[i];
        if (fits) pool[used++] = e;
        contactAt(A.faces, e.f, e.phi, e.g, e.tri, ma, mb, prm, visit);
      }
      cache.epoch = fits ? s.epoch : 0;
      cache.begin = begin;
    } else {
      const std::size_t tested = tot.tested, in_box = tot.in_box;
      bool fits = true;
      insidePoints(A.faces, a, b, motion, &tot, [&](std::size_t f, double phi, const double* g, int tri) {
        if (fits && used < pool.size())
          pool[used++] = {static_cast<std::uint32_t>(f), static_cast<std::int32_t>(tri), phi, {g[0], g[1], g[2]}};
        else
          fits = false;
        contactAt(A.faces, f, phi, g, tri, ma, mb, prm, visit);
      });
      if (fits) {
        std::copy(pose, pose + 24, cache.pose);
        cache.epoch = s.epoch;
        cache.begin = begin;
        cache.count = used - begin;
        cache.tested = tot.tested - tested;
        cache.in_box = tot.in_box - in_box;
      } else {
        cache.epoch = 0;
        used = begin;
      }
    }
  }
  if (!touched_pair) return;
  double* fa = out.part_force + 6 * a;
  double* fb = out.part_force + 6 * b;
  for (int i = 0; i < 3; ++i) {
    fa[i] += TA[i];
    fa[3 + i] += F[i];
    fb[i] -= TB[i];
    fb[3 + i] -= F[i];
  }
}

// ---------------------------------------------------------------------------------------------
// Probe points (the tactile points): the pressure law at the points themselves.

void SelfContact::calcProbes(const PartMotion* motion, const SelfContactParams& p, SelfContactScratch& s,
                             double* p_self, const unsigned char* parts, const unsigned char* probes) const {
  std::fill(p_self, p_self + probes_, 0.0);
  if (probes) {  // the clusters of the probes asked for
    std::fill(s.probe_cluster_on.begin(), s.probe_cluster_on.end(), 0);
    for (std::size_t k = 0; k < probes_; ++k)
      if (probes[k]) s.probe_cluster_on[probe_cluster_[k]] = 1;
  }
  findCandidates(motion, s);
  for (std::size_t c = 0; c < s.candidates; ++c) {
    const std::size_t a = static_cast<std::size_t>(s.pairs[2 * c]), b = static_cast<std::size_t>(s.pairs[2 * c + 1]);
    for (int dir = 0; dir < 2; ++dir) {
      const std::size_t x = dir == 0 ? a : b, y = dir == 0 ? b : a;
      const ContactPointSet& S = parts_[x].probes;
      if (S.size == 0 || (parts && !parts[x])) continue;
      narrowPhase(
          S, x, y, motion, p, nullptr,
          [&](std::size_t f, double, double pr, const double*, const double*, const double*, int) {
            if (pr > 0) p_self[S.index[f]] += pr;
          },
          probes ? s.probe_cluster_on.data() + parts_[x].first_probe_cluster : nullptr);
    }
  }
}

}  // namespace fetalsim::contact
