#pragma once
// Skin: each segment's closed (or open, where it joins another) triangle mesh in the segment
// frame, its faces' centroids, outward normals and areas (computed once), and the tactile
// points that sample the skin's pressure field. Plain data and Eigen.

#include <string>
#include <vector>

#include <Eigen/Core>

namespace fetalsim::contact {

struct SkinFace {
  Eigen::Vector3d centroid;  ///< segment frame, m
  Eigen::Vector3d normal;    ///< outward unit normal, segment frame
  double area = 0;           ///< m²
};

struct SkinMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;  ///< counter-clockwise seen from outside
  std::vector<SkinFace> faces;             ///< one per triangle
  /// Region labels (face, scalp, palm, side, top, ...) and each triangle's index into them;
  /// empty face_region means every face is in regions[0] (or unlabelled if regions is empty).
  std::vector<std::string> regions;
  std::vector<int> face_region;
  /// Fill faces from vertices and triangles.
  void computeFaces();
  double area() const;
};

/// Side and top disc of a cylinder along +z from z = 0 to z = length (the bottom, at the
/// joint, is not skin): `around` facets around, `along` rings along the side, `rings`
/// concentric rings on the top disc.
SkinMesh cylinderSkin(double radius, double length, int around, int along, int rings);

enum class TactileRegion { Side, Top };

struct TactilePoint {
  Eigen::Vector3d position;  ///< segment frame
  int face = -1;             ///< skin face it lies on (the nearest triangle)
  TactileRegion region = TactileRegion::Side;
  int ring = 0;              ///< side: ring index from the joint; top: ring from the centre
};

/// The 109 tactile points of the one-joint model's upper link (M10 Fig. 3-4): 60 on the side
/// (5 rings × 12) and 49 on the top disc. `uniform`: evenly spread (side rings at even heights
/// and azimuths 15° + k·30°, between the muscles' lines; top disc 1 + 6 + 12 + 12 + 18 points
/// on rings at 0, 0.3, 0.55, 0.75, 0.93 of the radius). Uneven (MODEL.md CHOICE, drawn in
/// docs/tactile_layouts.md): the side points gathered into two opposite patches (azimuth
/// 0° ± 25° and 180° ± 25°; 5 rings × 6 each), the top points into two opposite 60° sectors
/// around the same azimuths (24 and 25 points).
std::vector<TactilePoint> simpleModelTactilePoints(double radius, double length, bool uniform);

/// Assign each point to the face nearest to it (the least distance to the triangle itself, so a
/// point on the skin gets the face it lies on).
void attachToFaces(const SkinMesh& mesh, std::vector<TactilePoint>& points);

}  // namespace fetalsim::contact
