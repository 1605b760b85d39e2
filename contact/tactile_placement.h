#pragma once
// Deterministic placement of tactile points on a skin mesh by region (MODEL.md §3: "place
// points by region ... with blue-noise (Poisson-disk) sampling"). Build-time code.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "contact/skin.h"

namespace fetalsim::contact {

struct PlacedPoint {
  Eigen::Vector3d position;  ///< mesh frame, on the face (a barycentric combination of its vertices)
  int face = -1;             ///< index of the triangle it lies on
  int region = -1;           ///< index into SkinMesh::regions
};

/// Exactly `count` points in each named region, spread as blue noise (Poisson-disk-like) over
/// the region's surface, by weighted sample elimination (C. Yuksel, "Sample Elimination for
/// Generating Poisson Disk Sample Sets", Computer Graphics Forum 34(2), 2015):
/// 1. M = 5·count candidates, uniform by area over the region's faces (face by cumulative area,
///    point by barycentric (1 − √r₁, √r₁(1 − r₂), √r₁·r₂));
/// 2. each candidate gets the weight w_i = Σ_j (1 − d̂_ij/d_max)^8 over the candidates j within
///    d_max = 2·r_max, r_max = √(A / (2√3·count)) (the radius of hexagonal packing of count
///    discs on area A), d̂ = max(d, d_min) with d_min = 0.65·(1 − (count/M)^1.5)·d_max (weight
///    limiting, Yuksel §4);
/// 3. the heaviest candidate is removed and its neighbours' weights lowered, until count remain.
/// Distances are Euclidean in the mesh frame (not geodesic: points on the two sides of a part
/// thinner than d_max repel each other), and each region is placed on its own (points of two
/// neighbouring regions can be closer than that spacing along their common border).
/// Each region draws from its own std::mt19937_64 seeded by (seed, region name), with the
/// uniform mapping (x >> 11)·2⁻⁵³, so the same mesh, counts and seed give the same points, bit
/// for bit, whatever the standard library's distributions, and one region's points do not change
/// when another region's count does. Output: the regions in the order of `counts`, each
/// region's points in the order of their candidates.
/// @throws std::invalid_argument for a region name the mesh does not have, a region listed
///   twice, a negative count or one above 10⁷, a count > 0 on a region of zero area, or a mesh
///   whose faces or labels are inconsistent (call computeFaces(); face_region empty or one per
///   triangle).
std::vector<PlacedPoint> placeByCount(const SkinMesh& m,
                                      const std::vector<std::pair<std::string, int>>& counts,
                                      std::uint64_t seed);

/// As placeByCount() with count = round(area · density) per region (density in points per m²,
/// area in m² if the mesh is in metres).
/// @throws std::invalid_argument for a negative or non-finite density, and as placeByCount().
std::vector<PlacedPoint> placeByDensity(const SkinMesh& m,
                                        const std::vector<std::pair<std::string, double>>& per_m2,
                                        std::uint64_t seed);

/// `count` points spread as blue noise over the whole mesh, whatever its regions (as
/// placeByCount() on one region of all faces, the random stream named `stream` instead of a
/// region name); each point's region is the label of the face it lies on.
/// @throws std::invalid_argument as placeByCount().
std::vector<PlacedPoint> placeOverMesh(const SkinMesh& m, int count, std::uint64_t seed, const std::string& stream);

/// Split `total` into whole shares proportional to `weights` (≥ 0, finite, not all 0 unless
/// total is 0) by the largest-remainder (Hamilton) method: each share is the floor of its quota
/// total·w/Σw, and the points left go one each to the largest fractional parts (ties: the
/// lower index). The shares sum to `total` exactly.
/// @throws std::invalid_argument for a negative or non-finite weight, total < 0, or total > 0
///   with all weights 0.
std::vector<int> apportion(const std::vector<double>& weights, int total);

/// The area of each region (m²), in the order of m.regions.
/// @throws std::invalid_argument for inconsistent faces or labels, as placeByCount().
std::vector<double> regionAreas(const SkinMesh& m);

}  // namespace fetalsim::contact
