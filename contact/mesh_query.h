#pragma once
// Point queries on a closed skin mesh: is a point inside, and how far is it from the surface.
// Build-time and check-time code (the initial posture's self-penetration check, tools); not
// for the RHS (linear in the number of triangles, no acceleration structure).

#include <Eigen/Core>

#include "contact/skin.h"

namespace fetalsim::contact {

/// True if p lies inside the closed mesh m (its frame): the parity of the crossings of three
/// rays from p in fixed, skewed directions with the triangles (Möller-Trumbore), by majority,
/// so that a ray grazing an edge or a vertex does not decide alone. Meaningful for closed,
/// consistently oriented meshes (contact::closedMeshProblem() empty).
bool insideClosedMesh(const SkinMesh& m, const Eigen::Vector3d& p);

/// The least distance from p to the triangles of m (Ericson's closest point on a triangle).
double distanceToMesh(const SkinMesh& m, const Eigen::Vector3d& p);

}  // namespace fetalsim::contact
