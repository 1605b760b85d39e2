#pragma once
// Volume, mass, centre of mass and inertia of a closed skin mesh taken as a uniform solid
// (MODEL.md §2: "Inertia: from the mesh volume at the density that gives the segment's mass").

#include <Eigen/Core>

#include "contact/skin.h"

namespace fetalsim::contact {

struct MassProperties {
  double volume = 0;        ///< m³
  double mass = 0;          ///< kg
  Eigen::Vector3d com;      ///< centre of mass, mesh frame, m
  Eigen::Matrix3d inertia;  ///< about the com, mesh axes, kg·m² (I = ∫ρ(|r|²𝟙 − r rᵀ)dV)
};

/// Mass properties of the solid bounded by a closed, outward-oriented mesh at uniform
/// `density` (kg/m³): the volume integrals of 1, x, y, z, x², y², z², xy, yz, zx turned into
/// sums over the triangles by the divergence theorem (D. Eberly, "Polyhedral Mass Properties
/// (Revisited)", Geometric Tools, 2002, after B. Mirtich, "Fast and accurate computation of
/// polyhedral mass properties", J. Graphics Tools 1(2), 1996). Exact for the polyhedron up to
/// rounding; the integrals are taken about the vertex mean to keep a mesh far from its origin
/// accurate. An open mesh is not detected (check closedMeshProblem() first).
/// @throws std::invalid_argument if density ≤ 0 or the volume is not positive (an inward or
///   degenerate mesh).
MassProperties meshMassProperties(const SkinMesh& m, double density);

/// The same with the density that gives `mass` (kg): density = mass / volume.
/// @throws std::invalid_argument if mass ≤ 0 or the volume is not positive.
MassProperties massFromVolume(const SkinMesh& m, double mass);

}  // namespace fetalsim::contact
