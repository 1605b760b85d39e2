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

/// A tactile point on a skin: where it is and the face whose pressure it reads.
struct TactilePoint {
  Eigen::Vector3d position;  ///< segment frame
  int face = -1;             ///< skin face it lies on (the nearest triangle)
};

/// Assign each point to the face nearest to it (the least distance to the triangle itself, so a
/// point on the skin gets the face it lies on).
void attachToFaces(const SkinMesh& mesh, std::vector<TactilePoint>& points);

}  // namespace fetalsim::contact
