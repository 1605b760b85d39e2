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

/// A tactile point on a skin: where it is and which way its skin faces. It reads the pressure
/// at its own position (contact/pressure_field.h, contact/self_contact.h), not a face's.
struct TactilePoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< segment frame
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();    ///< outward unit normal, segment frame
  int face = -1;    ///< the face of the mesh it was attached to (attachToFaces)
  int region = -1;  ///< a region index (of the mesh its owner says; -1: none)
};

/// Attach each point to the face nearest to it (the least distance to the triangle itself, so a
/// point on the skin gets the face it lies on): its face, that face's outward normal and region.
void attachToFaces(const SkinMesh& mesh, std::vector<TactilePoint>& points);

/// The points as faces of zero area for a pressure field (contact/pressure_field.h): centroid
/// the point's position, normal the point's; the field's pressure there is the point's.
std::vector<SkinFace> probeFaces(const std::vector<TactilePoint>& points);

}  // namespace fetalsim::contact
