#pragma once
// MuJoCo MJCF files read into a ModelDescription: the body tree (bodies, joints, inertials or
// mass properties from geoms), sites, gravity and a keyframe's initial state, with MuJoCo's
// own semantics (MuJoCo XML reference, version 2.2). docs/mjcf.md lists what is supported and
// what is refused; every element and attribute outside that list is an InputError ("not
// supported"), never skipped silently.
//
// Conventions mapped (details in docs/mjcf.md):
//  - Frames: a body's pos and orientation (quat w x y z, euler with compiler/eulerseq,
//    axisangle, xyaxes, zaxis) are in its parent's frame; angles in compiler/angle units
//    (degree by default). The fetalsim segment frame is the MuJoCo body frame.
//  - hinge at joint pos with axis a: X_PF and X_BM map Simbody's pin axis (F's z) onto a, and
//    X_PF is turned by -ref about a, so the fetalsim angle equals MuJoCo's qpos (qpos0 = ref).
//  - two hinges in one body (perpendicular, through one point): Simbody's universal joint,
//    the two angles equal to MuJoCo's two qpos.
//  - ball at pos: F and M are parallel to the body's reference frame, so the Simbody
//    quaternion equals MuJoCo's qpos; MuJoCo's qvel (angular velocity in the child frame) is
//    turned into F: u = R_FM·qvel.
//  - free (top-level bodies only): q = (quaternion, position) of the body in ground; qvel
//    (linear velocity in ground, angular velocity in the body) becomes Simbody's
//    u = (R_WB·w_B, v_W).
//  - Mass properties without <inertial>: MuJoCo's solid formulas per geom at its density (or
//    its mass), combined about the body's centre of mass (parallel-axis theorem). Mesh geoms
//    (<asset><mesh file>, OBJ or STL through contact::loadMesh, relative to compiler/meshdir):
//    the exact polyhedral volume and inertia of the closed mesh (contact::meshMassProperties).
//    MuJoCo 2.2's own mesh inertia is an approximation that differs (docs/mjcf.md).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "contact/skin.h"
#include "scenarios/model_description.h"

namespace fetalsim::scenarios {

/// One geom of the file, kept for the skin builder (which will tessellate it).
struct MjcfGeom {
  enum class Type { Sphere, Capsule, Ellipsoid, Cylinder, Box, Plane, Mesh };
  std::string name;  ///< may be empty
  int segment = -1;  ///< -1: worldbody (ground)
  Type type = Type::Sphere;
  /// MuJoCo's size: sphere (r), capsule and cylinder (r, half-length), ellipsoid and box
  /// (half-lengths along x, y, z), plane (half-sizes x, y, grid spacing); unused entries 0. m.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  /// Geom frame in the segment frame (capsule and cylinder axes along the geom's z). For a
  /// mesh: the geom's pos and orientation as written, in which the mesh's vertices (as in its
  /// file, times the asset's scale) are given; MuJoCo's own move of the frame to the mesh's
  /// centre and principal axes is not applied.
  Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();
  double mass = 0;  ///< kg, as used for the body's mass properties (0 in worldbody)
  /// Mesh geoms: the mesh asset's name and the closed mesh (geom frame, scaled).
  std::string mesh_name;
  contact::SkinMesh mesh;
};

/// Reader settings that MJCF does not carry.
struct MjcfOptions {
  /// Keyframe giving the initial state: "" = the first <key> if any (else MuJoCo's qpos0);
  /// a name that no key has is an InputError.
  std::string keyframe;
  /// Joint ranges become fetalsim's smooth stiff limits (dynamics::JointLimits): outside the
  /// range by δ the restoring torque is k·δ² + c·δ·δ̇. MuJoCo's limits are soft constraints
  /// (solref, solimp) instead, so motion that reaches a limit is not expected to agree
  /// closely. k in N·m/rad², c in N·m·s/rad².
  double limit_stiffness = 1e4;
  double limit_damping = 20;
  /// The skins built from the geoms (buildSkins): facets around each round geom, bands along
  /// it, latitude bands per capsule cap (rings per cylinder end disc), box edge divisions.
  int skin_around = 24, skin_along = 12, skin_cap_rings = 6, skin_box_divisions = 4;
};

/// Each segment's skin from its geoms: sphere, ellipsoid, capsule, cylinder (closed) and box
/// tessellated at the options' resolution, mesh geoms as loaded, each in its geom frame; a
/// segment with several geoms gets them all in one skin, one region per geom (the geom's
/// name, or "skin" for unnamed geoms). Worldbody geoms (ground) and planes get no skin.
void buildSkins(const std::vector<MjcfGeom>& geoms, const MjcfOptions& options, ModelDescription& md);

/// Reads an MJCF file. Throws InputError with one line naming the file, the element (its name
/// attribute and line) and the attribute: malformed XML, unknown or unsupported elements and
/// attributes, bad numbers, wrong arity, non-positive mass, inertia that is not positive
/// definite (or violates the triangle inequality, as MuJoCo checks), duplicate names, a
/// missing keyframe, a mesh file that cannot be read or is not a closed surface. `geoms`, if
/// not null, receives every geom in tree order (worldbody geoms with segment -1).
ModelDescription readMjcf(const std::string& path, const MjcfOptions& options,
                          std::vector<MjcfGeom>* geoms = nullptr);
ModelDescription readMjcf(const std::string& path, const std::string& keyframe = "");

/// The same from text in memory; `origin` names it in messages, and a relative meshdir.
ModelDescription readMjcfString(const std::string& xml, const std::string& origin,
                                const MjcfOptions& options = {}, std::vector<MjcfGeom>* geoms = nullptr);

}  // namespace fetalsim::scenarios
