// The self-contact grid's tricubic lookup per kernel (contact/self_contact.h, TricubicKernel):
// nanoseconds per SdfGrid::queryNear of a point just inside a 10 × 8 × 16 cm ellipsoid's skin
// on a 0.7 mm grid (19 MB of float, larger than the caches), for points clustered on one patch (a pair's
// faces in cluster order: the nodes stay in cache) and scattered over the whole skin (each
// lookup's 16 rows from memory). Every kernel's sum is printed too: they must agree bit for bit.
//   usage: build/bench/bench_sdf_lookup [repetitions=2000]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "contact/self_contact.h"
#include "contact/shapes.h"

using namespace fetalsim::contact;

int main(int argc, char** argv) {
  const int reps = argc > 1 ? std::atoi(argv[1]) : 2000;
  const double a = 0.05, b = 0.04, c = 0.08;
  const SkinMesh m = ellipsoidSkin(a, b, c, 256, 128, "skin");
  const SdfGrid g(m, 0.0007, 0.004);
  std::printf("grid %d x %d x %d nodes (%.0f MB of float)\n", g.ni(), g.nj(), g.nk(),
              4e-6 * g.ni() * double(g.nj()) * g.nk());
  const TricubicKernel start = tricubicKernel();
  const char* names[] = {"scalar", "sse2", "avx"};
  for (int mode = 0; mode < 2; ++mode) {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(0, 1);
    const int N = 2000;
    std::vector<double> pts(3 * N);
    for (int i = 0; i < N; ++i) {  // 0.2-1 % inside the skin
      const double th = mode == 0 ? 0.3 + 0.2 * u(rng) : M_PI * u(rng), ph = mode == 0 ? 0.2 * u(rng) : 2 * M_PI * u(rng);
      const double s = 0.99 + 0.008 * u(rng);
      pts[3 * i] = a * s * std::sin(th) * std::cos(ph);
      pts[3 * i + 1] = b * s * std::sin(th) * std::sin(ph);
      pts[3 * i + 2] = c * s * std::cos(th);
    }
    for (int k = 0; k < 3; ++k) {
      if (!setTricubicKernel(static_cast<TricubicKernel>(k))) {
        std::printf("  %-9s %-7s not in this build or CPU\n", mode == 0 ? "clustered" : "scattered", names[k]);
        continue;
      }
      double sum = 0;
      const auto t0 = std::chrono::steady_clock::now();
      for (int r = 0; r < reps; ++r)
        for (int i = 0; i < N; ++i) {
          double grad[3];
          int tri;
          sum += g.queryNear(&pts[3 * i], grad, &tri) + grad[0] + grad[1] + grad[2];
        }
      const double ns = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps / N * 1e9;
      std::printf("  %-9s %-7s %6.1f ns per lookup (sum %.17g)\n", mode == 0 ? "clustered" : "scattered", names[k], ns,
                  sum);
    }
  }
  setTricubicKernel(start);
  return 0;
}
