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

/// The smooth surface a generated skin discretises (its vertices lie on it; its flat faces lie
/// inside it by up to their sagitta): Barr's superellipsoid (the ellipsoid at e1 = e2 = 1),
/// a capsule along z (cap centres at z = ±half_length) or a cylinder's side about z, in its own
/// frame, placed in the mesh frame by x_mesh = R·(scale·x) + p. Kind None: the mesh is the
/// surface (mesh files, boxes, merged meshes).
struct SmoothSurface {
  enum class Kind { None, Superellipsoid, Capsule, CylinderSide };
  Kind kind = Kind::None;
  double a = 0, b = 0, c = 0, e1 = 1, e2 = 1;  ///< superellipsoid
  double radius = 0, half_length = 0;          ///< capsule, cylinder side
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  double scale = 1;
  /// Move x (mesh frame) onto the surface along the shape's own projection (from the centre for
  /// a superellipsoid, whose inside-outside function is homogeneous; from the axis on a
  /// capsule's or cylinder's side, from a cap's centre on a cap) and set n to the surface's
  /// outward unit normal there. `n` on entry is the flat face's normal: a cylinder's end-disc
  /// faces (|n·axis| > 0.5) are flat and stay. Returns false (x, n unchanged) for Kind None, at
  /// the shape's centre or axis, or where the normal is not finite (a superellipsoid's edge at
  /// exponents above 2).
  bool project(Eigen::Vector3d& x, Eigen::Vector3d& n) const;
};

struct SkinMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;  ///< counter-clockwise seen from outside
  std::vector<SkinFace> faces;             ///< one per triangle
  /// Region labels (face, scalp, palm, side, top, ...) and each triangle's index into them;
  /// empty face_region means every face is in regions[0] (or unlabelled if regions is empty).
  std::vector<std::string> regions;
  std::vector<int> face_region;
  /// The smooth surface the mesh discretises (None: the mesh itself).
  SmoothSurface surface;
  /// Fill faces from vertices and triangles: area from the flat triangle; centroid and normal
  /// the flat triangle's, or with a smooth surface the centroid moved onto it and its normal
  /// there (each face's pressure is then read on the skin itself, not up to a sagitta inside).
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
