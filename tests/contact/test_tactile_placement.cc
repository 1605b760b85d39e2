// Tactile placement: exact counts per region, points on their faces and in their regions,
// determinism, and blue-noise spacing against hexagonal packing.

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "contact/shapes.h"
#include "contact/tactile_placement.h"

using namespace fetalsim::contact;

namespace {

// A unit sphere in two regions ("body", "cap" above z = 0.3) and a region with no faces.
SkinMesh twoRegionSphere() {
  SkinMesh m = ellipsoidSkin(1, 1, 1, 48, 24, "body");
  m.regions = {"body", "cap", "nothing"};
  for (std::size_t f = 0; f < m.faces.size(); ++f) m.face_region[f] = m.faces[f].centroid.z() > 0.3 ? 1 : 0;
  return m;
}

int countIn(const std::vector<PlacedPoint>& pts, int region) {
  return static_cast<int>(
      std::count_if(pts.begin(), pts.end(), [&](const PlacedPoint& p) { return p.region == region; }));
}

bool identical(const std::vector<PlacedPoint>& a, const std::vector<PlacedPoint>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(a[i].position.data(), b[i].position.data(), 3 * sizeof(double)) != 0 ||
        a[i].face != b[i].face || a[i].region != b[i].region)
      return false;
  return true;
}

double minDistance(const std::vector<PlacedPoint>& pts) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (std::size_t j = i + 1; j < pts.size(); ++j)
      d = std::min(d, (pts[i].position - pts[j].position).norm());
  return d;
}

// Spacing of N points in a hexagonal packing of area A: each point owns a hexagon of area
// (√3/2)·d², so d = √(2A / (√3·N)).
double hexagonalSpacing(double area, int n) { return std::sqrt(2 * area / (std::sqrt(3.0) * n)); }

std::string invalidMessage(const SkinMesh& m, const std::vector<std::pair<std::string, int>>& counts) {
  try {
    placeByCount(m, counts, 1);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

}  // namespace

TEST_CASE("tactile placement: exact counts, every point on its face and in its region") {
  const SkinMesh m = twoRegionSphere();
  const auto pts = placeByCount(m, {{"cap", 40}, {"body", 100}, {"nothing", 0}}, 7);
  REQUIRE(pts.size() == 140);
  CHECK(countIn(pts, 1) == 40);
  CHECK(countIn(pts, 0) == 100);
  CHECK(std::all_of(pts.begin(), pts.begin() + 40, [](const PlacedPoint& p) { return p.region == 1; }));
  for (const auto& p : pts) {
    REQUIRE(p.face >= 0);
    REQUIRE(p.face < static_cast<int>(m.triangles.size()));
    CHECK(m.face_region[p.face] == p.region);
    const auto& t = m.triangles[p.face];
    const Eigen::Vector3d a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
    // On the triangle's plane (the mesh is unit-sized, so 1e-12 is ~10⁴ ulps; the face's own
    // normal is the smooth shape's) ...
    const Eigen::Vector3d n = (b - a).cross(c - a);
    CHECK(std::abs(n.normalized().dot(p.position - a)) < 1e-12);
    // ... and inside the triangle: barycentric coordinates from the sub-triangle areas.
    const double wa = n.dot((b - p.position).cross(c - p.position)) / n.squaredNorm();
    const double wb = n.dot((c - p.position).cross(a - p.position)) / n.squaredNorm();
    const double wc = 1 - wa - wb;
    CHECK(std::min({wa, wb, wc}) > -1e-12);
  }
}

TEST_CASE("tactile placement: the same seed gives the same points bit for bit, another seed others") {
  const SkinMesh m = twoRegionSphere();
  const auto a = placeByCount(m, {{"cap", 30}, {"body", 60}}, 42);
  const auto b = placeByCount(m, {{"cap", 30}, {"body", 60}}, 42);
  const auto c = placeByCount(m, {{"cap", 30}, {"body", 60}}, 43);
  CHECK(identical(a, b));
  REQUIRE(c.size() == a.size());
  int same = 0;
  for (std::size_t i = 0; i < a.size(); ++i) same += a[i].position == c[i].position;
  CHECK(same == 0);
}

TEST_CASE("tactile placement: one region's points do not depend on another region's count") {
  const SkinMesh m = twoRegionSphere();
  const auto a = placeByCount(m, {{"cap", 30}, {"body", 60}}, 5);
  const auto b = placeByCount(m, {{"body", 10}, {"cap", 30}}, 5);
  CHECK(identical(std::vector<PlacedPoint>(a.begin(), a.begin() + 30),
                  std::vector<PlacedPoint>(b.begin() + 10, b.end())));
}

// Blue noise: sample elimination from 5× random candidates keeps points apart. A hexagonal
// packing (the densest arrangement) has spacing d_hex = √(2A/(√3N)); random (Poisson) points
// of the same count have a minimum distance of order d_hex/N. Measured here over seeds 1-5:
// 0.685-0.710·d_hex (Yuksel 2015 reports ~0.75-0.8 in the plane; chords on a curved surface and
// the finite 5× candidate set cost some of that). We assert ≥ 0.6·d_hex on every seed, above
// the ~0.5 asked of a usable blue-noise layout, and far above what random points give (next test).
TEST_CASE("tactile placement: minimum distance at least half that of hexagonal packing on a sphere") {
  const SkinMesh m = ellipsoidSkin(1, 1, 1, 64, 32, "skin");
  const int n = 200;
  const double d_hex = hexagonalSpacing(m.area(), n);
  double worst = std::numeric_limits<double>::infinity();
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const double ratio = minDistance(placeByCount(m, {{"skin", n}}, seed)) / d_hex;
    MESSAGE("seed ", seed, ": minimum distance / hexagonal spacing = ", ratio);
    worst = std::min(worst, ratio);
  }
  CHECK(worst >= 0.6);
  CHECK(worst < 1.0);  // above 1 would mean the hexagonal bound or the distance code is wrong
}

// The same bound fails for uniformly random points (what sample elimination starts from), so
// the spacing test above measures the elimination. Random points: uniform on the unit sphere
// (z uniform in [−1, 1] and azimuth uniform: Archimedes' hat-box theorem).
TEST_CASE("tactile placement: random points of the same count are far closer than hexagonal packing") {
  const int n = 200;
  std::mt19937_64 rng(1);
  auto u01 = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::vector<PlacedPoint> random(n);
  for (auto& p : random) {
    const double z = 2 * u01() - 1, phi = 2 * M_PI * u01(), r = std::sqrt(1 - z * z);
    p.position = Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z);
  }
  const double ratio = minDistance(random) / hexagonalSpacing(4 * M_PI, n);
  MESSAGE("random points: minimum distance / hexagonal spacing = ", ratio);
  CHECK(ratio < 0.3);
}

TEST_CASE("tactile placement: placeByDensity places round(area · density) per region") {
  const SkinMesh m = twoRegionSphere();
  const auto area = regionAreas(m);
  REQUIRE(area.size() == 3);
  CHECK(area[0] + area[1] == doctest::Approx(m.area()).epsilon(1e-14));
  CHECK(area[2] == 0.0);
  const auto pts = placeByDensity(m, {{"body", 8.3}, {"cap", 20.0}, {"nothing", 5.0}}, 3);
  CHECK(countIn(pts, 0) == std::lround(area[0] * 8.3));
  CHECK(countIn(pts, 1) == std::lround(area[1] * 20.0));
  CHECK(countIn(pts, 2) == 0);
  CHECK_THROWS_AS(placeByDensity(m, {{"cap", -1.0}}, 3), std::invalid_argument);
  CHECK_THROWS_AS(placeByDensity(m, {{"cap", NAN}}, 3), std::invalid_argument);
}

TEST_CASE("tactile placement: bad requests are rejected, naming the region") {
  const SkinMesh m = twoRegionSphere();
  CHECK(invalidMessage(m, {{"palm", 3}}).find("no region 'palm' (it has: body, cap, nothing)") !=
        std::string::npos);
  CHECK(invalidMessage(m, {{"nothing", 1}}).find("region 'nothing' has zero area") != std::string::npos);
  CHECK(invalidMessage(m, {{"cap", -2}}).find("region 'cap': count must be") != std::string::npos);
  CHECK(invalidMessage(m, {{"cap", 1}, {"cap", 2}}).find("'cap' is listed twice") != std::string::npos);
  SkinMesh stale = m;
  stale.faces.clear();
  CHECK(invalidMessage(stale, {{"cap", 1}}).find("computeFaces") != std::string::npos);
}

TEST_CASE("tactile placement: an unlabelled mesh (empty face_region) is all in regions[0]") {
  SkinMesh m = boxSkin(1, 1, 1, 2, "torso");
  m.face_region.clear();
  const auto pts = placeByCount(m, {{"torso", 12}}, 9);
  CHECK(pts.size() == 12);
  CHECK(countIn(pts, 0) == 12);
}

TEST_CASE("apportion: largest remainder, exact totals, ties to the lower index") {
  using fetalsim::contact::apportion;
  CHECK(apportion({1, 1, 1}, 10) == std::vector<int>{4, 3, 3});
  CHECK(apportion({0.5, 0.25, 0.25}, 7) == std::vector<int>{3, 2, 2});
  CHECK(apportion({3, 0, 1}, 0) == std::vector<int>{0, 0, 0});
  CHECK(apportion({2.0 / 3, 1.0 / 3}, 730) == std::vector<int>{487, 243});
  int sum = 0;
  for (int n : apportion({0.013, 0.2, 1e-9, 7.5, 0.33}, 1542)) sum += n;
  CHECK(sum == 1542);
  CHECK_THROWS_AS(apportion({0, 0}, 3), std::invalid_argument);
  CHECK_THROWS_AS(apportion({-1, 2}, 3), std::invalid_argument);
}

TEST_CASE("placeOverMesh: the count over the whole mesh, each point labelled by its face's region") {
  auto m = fetalsim::contact::ellipsoidSkin(0.02, 0.03, 0.025, 64, 32, "back");
  m.regions.push_back("front");
  for (std::size_t f = 0; f < m.faces.size(); ++f) m.face_region[f] = m.faces[f].centroid.y() > 0 ? 1 : 0;
  const auto a = fetalsim::contact::placeOverMesh(m, 60, 5, "s"), b = fetalsim::contact::placeOverMesh(m, 60, 5, "s");
  REQUIRE(a.size() == 60);
  int front = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    CHECK(a[k].position == b[k].position);
    CHECK(a[k].region == m.face_region[static_cast<std::size_t>(a[k].face)]);
    front += a[k].region == 1;
  }
  CHECK(front > 20);
  CHECK(front < 40);
}
