#pragma once
// Procedural skin meshes for segments (MODEL.md §2: "segment meshes may be generated
// procedurally (ellipsoids, capsules, ...)"): closed, consistently outward-oriented triangle
// meshes (counter-clockwise seen from outside), centred at the origin of their frame, with one
// region label each. Sizes in metres (or any unit: nothing here assumes one).

#include <string>

#include <Eigen/Core>

#include "contact/skin.h"

namespace fetalsim::contact {

/// Capsule along z: a cylinder of `radius` between z = −length/2 and z = +length/2 (the two cap
/// centres) closed by hemispheres. `around` ≥ 3 vertices per ring, `along` ≥ 1 bands on the
/// cylinder, `cap_rings` ≥ 1 latitude bands per cap (equal polar-angle steps); the poles are
/// single vertices. Vertex rings lie on the exact surface (the mesh is inscribed).
/// @throws std::invalid_argument if radius or length ≤ 0 or a resolution is below its minimum.
SkinMesh capsuleSkin(double radius, double length, int around, int along, int cap_rings,
                     const std::string& region);

/// Closed cylinder along z between z = −length/2 and +length/2: `around` ≥ 3 vertices per
/// ring, `along` ≥ 1 bands on the side, `disc_rings` ≥ 1 annuli on each end disc (a sharp rim).
/// @throws std::invalid_argument if radius or length ≤ 0 or a resolution is below its minimum.
SkinMesh closedCylinderSkin(double radius, double length, int around, int along, int disc_rings,
                            const std::string& region);

/// Ellipsoid x²/a² + y²/b² + z²/c² = 1: `around` ≥ 3 longitudes at equal steps, `along` ≥ 2
/// latitude bands at equal steps of the parametric latitude β (x = a cosβ cosω,
/// y = b cosβ sinω, z = c sinβ), the poles (0, 0, ±c) as single vertices.
/// @throws std::invalid_argument if a, b or c ≤ 0 or a resolution is below its minimum.
SkinMesh ellipsoidSkin(double a, double b, double c, int around, int along, const std::string& region);

/// Barr's superquadric ellipsoid (A. H. Barr, "Superquadrics and angle-preserving
/// transformations", IEEE CG&A 1(1), 1981): x = a·C(β)^e1·C(ω)^e2, y = b·C(β)^e1·S(ω)^e2,
/// z = c·S(β)^e1, with C(θ)^e = sign(cos θ)|cos θ|^e, S likewise with sin, on the grid of
/// ellipsoidSkin(). e1 shapes the north-south profile, e2 the east-west cross-section;
/// e1 = e2 = 1 gives exactly ellipsoidSkin(); towards 0 the shape tends to a box, at 2 a
/// double pyramid (octahedron-like); above 2 it is concave (still closed).
/// @throws std::invalid_argument if a, b, c, e1 or e2 ≤ 0 or a resolution is below its minimum.
SkinMesh superellipsoidSkin(double a, double b, double c, double e1, double e2, int around, int along,
                            const std::string& region);

/// Box [−hx, hx] × [−hy, hy] × [−hz, hz] (half-extents), each face an n × n grid of squares
/// split into two triangles (n ≥ 1 subdivisions per edge).
/// @throws std::invalid_argument if hx, hy or hz ≤ 0 or n < 1.
SkinMesh boxSkin(double hx, double hy, double hz, int n, const std::string& region);

/// Move a mesh into another frame: v ← R·(scale·v) + p for every vertex, then computeFaces().
/// R must be a rotation (orthonormal, det +1, to 1e-9) so that the orientation stays outward.
/// @throws std::invalid_argument if R is not a rotation or scale ≤ 0.
void transformMesh(SkinMesh& m, const Eigen::Matrix3d& R, const Eigen::Vector3d& p, double scale = 1.0);

}  // namespace fetalsim::contact
