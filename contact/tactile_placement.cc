#include "contact/tactile_placement.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <queue>
#include <random>
#include <set>
#include <stdexcept>

namespace fetalsim::contact {
namespace {

// ---- random numbers: fully specified by the standard (mt19937_64) plus our own mappings ----

std::uint64_t splitmix64(std::uint64_t x) {  // Steele, Lea & Flood 2014 (SplitMix64 finaliser)
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

std::uint64_t regionSeed(std::uint64_t seed, const std::string& region) {
  return splitmix64(splitmix64(seed) ^ fnv1a(region));
}

constexpr int kMaxPointsPerRegion = 10'000'000;  // 5× candidates must fit an int

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }  // [0, 1)

// ---- the mesh's regions ----

void checkMesh(const SkinMesh& m) {
  if (m.faces.size() != m.triangles.size())
    throw std::invalid_argument("tactile placement: the mesh has " + std::to_string(m.faces.size()) +
                                " faces for " + std::to_string(m.triangles.size()) +
                                " triangles (call computeFaces())");
  if (!m.face_region.empty() && m.face_region.size() != m.triangles.size())
    throw std::invalid_argument("tactile placement: face_region has " + std::to_string(m.face_region.size()) +
                                " labels for " + std::to_string(m.triangles.size()) + " triangles");
  for (int r : m.face_region)
    if (r < 0 || r >= static_cast<int>(m.regions.size()))
      throw std::invalid_argument("tactile placement: face_region label " + std::to_string(r) +
                                  " out of range");
}

int faceRegion(const SkinMesh& m, std::size_t f) { return m.face_region.empty() ? 0 : m.face_region[f]; }

int findRegion(const SkinMesh& m, const std::string& name) {
  const auto it = std::find(m.regions.begin(), m.regions.end(), name);
  if (it == m.regions.end()) {
    std::string known;
    for (const auto& r : m.regions) known += (known.empty() ? "" : ", ") + r;
    throw std::invalid_argument("tactile placement: the mesh has no region '" + name + "' (it has: " + known +
                                ")");
  }
  return static_cast<int>(it - m.regions.begin());
}

// ---- 1. candidates, uniform by area ----

std::vector<PlacedPoint> areaCandidates(const SkinMesh& m, int region, int n, std::mt19937_64& rng) {
  std::vector<int> faces;
  std::vector<double> cumulative;  // cumulative area over `faces`
  double total = 0;
  for (std::size_t f = 0; f < m.faces.size(); ++f)
    if (faceRegion(m, f) == region) {
      total += m.faces[f].area;
      faces.push_back(static_cast<int>(f));
      cumulative.push_back(total);
    }
  std::vector<PlacedPoint> out;
  for (int i = 0; i < n; ++i) {
    const double u = uniform01(rng) * total;
    const auto k = std::min<std::size_t>(
        std::upper_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin(), faces.size() - 1);
    const double s = std::sqrt(uniform01(rng)), r2 = uniform01(rng);
    const auto& t = m.triangles[faces[k]];
    PlacedPoint p;
    p.position = (1 - s) * m.vertices[t[0]] + s * (1 - r2) * m.vertices[t[1]] + s * r2 * m.vertices[t[2]];
    p.face = faces[k];
    p.region = region;
    out.push_back(p);
  }
  return out;
}

// ---- 2. neighbours within d_max, through a uniform grid of cell size d_max ----

using Cell = std::array<long long, 3>;

Cell cellOf(const Eigen::Vector3d& p, double size) {
  return {static_cast<long long>(std::floor(p.x() / size)), static_cast<long long>(std::floor(p.y() / size)),
          static_cast<long long>(std::floor(p.z() / size))};
}

// Yuksel (2015) §3-4: w = (1 − d̂/d_max)^α with α = 8 and d̂ = max(d, d_min) (weight
// limiting); the power by multiplication, so it does not depend on the library's pow.
double weight(double d, double d_min, double d_max) {
  const double x = 1 - std::max(d, d_min) / d_max, x2 = x * x, x4 = x2 * x2;
  return x4 * x4;
}

struct Neighbour {
  int index;
  double weight;
};

std::vector<std::vector<Neighbour>> neighbourWeights(const std::vector<PlacedPoint>& c, double d_max,
                                                     double d_min) {
  std::vector<std::pair<Cell, int>> grid;
  for (int i = 0; i < static_cast<int>(c.size()); ++i) grid.emplace_back(cellOf(c[i].position, d_max), i);
  std::sort(grid.begin(), grid.end());
  std::vector<std::vector<Neighbour>> out(c.size());
  for (int i = 0; i < static_cast<int>(c.size()); ++i) {
    const Cell home = cellOf(c[i].position, d_max);
    for (long long dx = -1; dx <= 1; ++dx)
      for (long long dy = -1; dy <= 1; ++dy)
        for (long long dz = -1; dz <= 1; ++dz) {
          const Cell cell{home[0] + dx, home[1] + dy, home[2] + dz};
          auto it = std::lower_bound(grid.begin(), grid.end(), std::make_pair(cell, -1));
          for (; it != grid.end() && it->first == cell; ++it) {
            const int j = it->second;
            const double d = (c[i].position - c[j].position).norm();
            if (j == i || d >= d_max) continue;
            out[i].push_back({j, weight(d, d_min, d_max)});
          }
        }
    std::sort(out[i].begin(), out[i].end(),
              [](const Neighbour& a, const Neighbour& b) { return a.index < b.index; });
  }
  return out;
}

// ---- 3. elimination of the heaviest candidate until `keep` remain ----

std::vector<int> eliminate(const std::vector<PlacedPoint>& c, int keep, double area) {
  const int n = static_cast<int>(c.size());
  const double r_max = std::sqrt(area / (2 * std::sqrt(3.0) * keep));
  const double d_max = 2 * r_max;
  const double d_min = d_max * 0.65 * (1 - std::pow(static_cast<double>(keep) / n, 1.5));  // weight limiting
  const auto nb = neighbourWeights(c, d_max, d_min);
  std::vector<double> w(n, 0.0);
  for (int i = 0; i < n; ++i)
    for (const auto& e : nb[i]) w[i] += e.weight;
  std::priority_queue<std::pair<double, int>> heap;  // ties: the higher index goes first
  for (int i = 0; i < n; ++i) heap.emplace(w[i], i);
  std::vector<bool> removed(n, false);
  for (int left = n; left > keep;) {
    const auto [wi, i] = heap.top();
    heap.pop();
    if (removed[i] || wi != w[i]) continue;  // a stale entry
    removed[i] = true;
    --left;
    for (const auto& e : nb[i])
      if (!removed[e.index]) {
        w[e.index] -= e.weight;
        heap.emplace(w[e.index], e.index);
      }
  }
  std::vector<int> kept;
  for (int i = 0; i < n; ++i)
    if (!removed[i]) kept.push_back(i);
  return kept;
}

}  // namespace

std::vector<double> regionAreas(const SkinMesh& m) {
  checkMesh(m);
  std::vector<double> area(std::max<std::size_t>(m.regions.size(), 1), 0.0);
  for (std::size_t f = 0; f < m.faces.size(); ++f) area[faceRegion(m, f)] += m.faces[f].area;
  area.resize(m.regions.size());
  return area;
}

std::vector<PlacedPoint> placeByCount(const SkinMesh& m,
                                      const std::vector<std::pair<std::string, int>>& counts,
                                      std::uint64_t seed) {
  const auto area = regionAreas(m);
  std::set<std::string> seen;
  std::vector<PlacedPoint> out;
  for (const auto& [name, count] : counts) {
    const int r = findRegion(m, name);
    if (!seen.insert(name).second)
      throw std::invalid_argument("tactile placement: region '" + name + "' is listed twice");
    if (count < 0)
      throw std::invalid_argument("tactile placement: region '" + name + "': count must be ≥ 0, got " +
                                  std::to_string(count));
    if (count > kMaxPointsPerRegion)
      throw std::invalid_argument("tactile placement: region '" + name + "': count " + std::to_string(count) +
                                  " is above the limit of " + std::to_string(kMaxPointsPerRegion));
    if (count == 0) continue;
    if (!(area[r] > 0))
      throw std::invalid_argument("tactile placement: region '" + name + "' has zero area, cannot hold " +
                                  std::to_string(count) + " points");
    std::mt19937_64 rng(regionSeed(seed, name));
    const auto candidates = areaCandidates(m, r, 5 * count, rng);
    for (int i : eliminate(candidates, count, area[r])) out.push_back(candidates[i]);
  }
  return out;
}

std::vector<PlacedPoint> placeByDensity(const SkinMesh& m,
                                        const std::vector<std::pair<std::string, double>>& per_m2,
                                        std::uint64_t seed) {
  const auto area = regionAreas(m);
  std::vector<std::pair<std::string, int>> counts;
  for (const auto& [name, density] : per_m2) {
    if (!(density >= 0) || !std::isfinite(density))
      throw std::invalid_argument("tactile placement: region '" + name +
                                  "': density must be ≥ 0 and finite, got " + std::to_string(density));
    const double n = std::round(area[findRegion(m, name)] * density);
    counts.emplace_back(name, n > kMaxPointsPerRegion ? kMaxPointsPerRegion + 1 : static_cast<int>(n));
  }
  return placeByCount(m, counts, seed);
}

std::vector<PlacedPoint> placeOverMesh(const SkinMesh& m, int count, std::uint64_t seed, const std::string& stream) {
  checkMesh(m);
  SkinMesh one = m;  // every face in one region named `stream`
  one.regions = {stream};
  one.face_region.assign(m.triangles.size(), 0);
  std::vector<PlacedPoint> out = placeByCount(one, {{stream, count}}, seed);
  for (auto& p : out) p.region = faceRegion(m, static_cast<std::size_t>(p.face));
  return out;
}

std::vector<int> apportion(const std::vector<double>& weights, int total) {
  if (total < 0) throw std::invalid_argument("apportion: total must be >= 0, got " + std::to_string(total));
  double sum = 0;
  for (double w : weights) {
    if (!(w >= 0) || !std::isfinite(w))
      throw std::invalid_argument("apportion: weights must be >= 0 and finite, got " + std::to_string(w));
    sum += w;
  }
  std::vector<int> share(weights.size(), 0);
  if (total == 0) return share;
  if (!(sum > 0)) throw std::invalid_argument("apportion: " + std::to_string(total) + " points over zero weight");
  std::vector<std::pair<double, std::size_t>> rest;  // (−fraction, index): sorted, largest fraction first
  int given = 0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    const double quota = total * (weights[i] / sum);
    share[i] = static_cast<int>(std::floor(quota));
    given += share[i];
    rest.emplace_back(-(quota - std::floor(quota)), i);
  }
  std::sort(rest.begin(), rest.end());
  for (std::size_t k = 0; given < total; ++k, ++given) ++share[rest[k % rest.size()].second];
  return share;
}

}  // namespace fetalsim::contact
