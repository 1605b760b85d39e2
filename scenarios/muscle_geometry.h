#pragma once
// A model's muscle paths as geometry, outside the simulation: path lengths and moment arms at
// a posture (`fetalsim info`, the anatomical checks of the muscle table).
//
// Moment arm about generalized speed k: r_k = −∂L/∂θ_k = −(dL/dt)/u_k with u = e_k (unit speed
// in k, every other speed zero), from the points' velocities: exact, no finite differences.
// Positive: the muscle shortens when the coordinate moves in its positive direction (for a
// ball joint, a rotation about that axis of the joint's parent-side frame F).

#include <cstddef>
#include <vector>

#include "dynamics/multibody.h"
#include "dynamics/muscle_bank_block.h"
#include "scenarios/model_description.h"

namespace fetalsim::scenarios {

/// The engine's muscle (path points and wrapping surfaces, Fmax; l0 left 0) of a description.
dynamics::MuscleSpec muscleSpec(const ModelDescription& md, const MuscleDesc& m);

struct MomentArm {
  std::size_t speed = 0;  ///< generalized speed (Multibody::speedNames())
  double arm = 0;         ///< m
};

/// Each muscle's path length (m) at the generalized positions q.
std::vector<double> musclePathLengths(const ModelDescription& md, const dynamics::Multibody& mb, const std::vector<double>& q);

/// Each muscle's moment arms at q about every generalized speed whose |arm| exceeds min_arm (m),
/// in speed order.
std::vector<std::vector<MomentArm>> muscleMomentArms(const ModelDescription& md, const dynamics::Multibody& mb,
                                                     const std::vector<double>& q, double min_arm = 1e-7);

/// Where a muscle's path leaves the body: the largest distance (m) of a point of the path
/// outside every segment's skin (0: the path lies inside the body throughout), and the
/// polyline piece and the fraction along it where that is.
struct PathExcursion {
  double outside = 0;
  std::size_t piece = 0;
  double at = 0;
};
/// Each muscle's excursion at q, its path sampled at most `spacing` (m) apart (the points of
/// dynamics::pathPolyline, their pieces' straight lines between them). Brute force over the
/// skins' triangles: check-time code.
std::vector<PathExcursion> musclePathExcursions(const ModelDescription& md, const dynamics::Multibody& mb,
                                                const std::vector<double>& q, double spacing = 5e-4);

}  // namespace fetalsim::scenarios
