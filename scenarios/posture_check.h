#pragma once
// How a model's initial posture fits: each skin's farthest vertex from the uterus centre, and
// how deep the skin of each pair of segments that no joint joins lies inside the other's
// (MODEL.md §1.3: "no skin face presses the wall or another segment by more than 1 mm").
// Check-time code (`fetalsim info`, the tests), on the skin meshes in the initial posture;
// also the world-frame dumps of the skins and tactile points that the layout figures draw.

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "dynamics/multibody.h"
#include "scenarios/model_description.h"

namespace fetalsim::scenarios {

struct SkinWallFit {
  int segment = 0;
  double farthest = 0;  ///< m, the farthest skin vertex's distance from the uterus centre
  double excess = 0;    ///< m, max(0, farthest − radius)
};

struct PairPenetration {
  int a = 0, b = 0;     ///< segment indices, a < b
  int joints = 0;       ///< joints on the tree path between them (1: joined, 2: neighbours of neighbours, ...)
  double depth = 0;     ///< m, the deepest skin vertex or face centroid of either segment inside the other's closed skin
  int points = 0;       ///< skin vertices and face centroids of either inside the other
};

struct PostureCheck {
  std::vector<SkinWallFit> wall;       ///< one per skin, in the order of md.skins (empty without a uterus)
  std::vector<PairPenetration> pairs;  ///< every pair of skinned segments with joints ≥ 2, a < b
};

/// The segments' poses in ground in the initial posture (X_WB per segment).
std::vector<Eigen::Isometry3d> initialPoses(const dynamics::Multibody& mb);

/// Wall fit and (if `self`) self-penetration in the initial posture. Penetration: a vertex or
/// face centroid of one skin inside the other's closed skin (ray parity) is `depth` = its
/// distance to that skin; the pair's depth is the largest over both skins' vertices. The self-penetration part
/// is linear in vertices × triangles of overlapping boxes (about a second on the fetus).
PostureCheck checkInitialPosture(const ModelDescription& md, const dynamics::Multibody& mb, bool self = true);

/// The check as text for `fetalsim info`: the wall fit per segment, and (if the check has
/// pairs) every pair that penetrates (joints ≥ 2).
std::string describePostureCheck(const ModelDescription& md, const PostureCheck& pc);

/// The self-penetration part of the check of a model file, as text (`fetalsim info`).
std::string selfPenetrationReport(const std::string& model_file);

/// Write the skins in ground in the initial posture as one OBJ file (a group
/// `<segment>.<region>` per run of faces) and the tactile points as CSV (index, segment,
/// region, face, x, y, z in the segment frame, X, Y, Z in ground).
/// @throws std::runtime_error if a file cannot be written.
void writeInitialSkins(const ModelDescription& md, const dynamics::Multibody& mb, const std::string& obj_path);
void writeTactilePoints(const ModelDescription& md, const dynamics::Multibody& mb, const std::string& csv_path);
/// Both, for the model file a scenario names (an empty path: that file is not written); with
/// `straight`, in the posture with every joint at zero (all segments' frames aligned) instead
/// of the initial one.
void writeInitialDump(const std::string& model_file, const std::string& obj_path, const std::string& csv_path,
                      bool straight = false);

}  // namespace fetalsim::scenarios
