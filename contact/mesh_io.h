#pragma once
// Skin mesh files: Wavefront OBJ and STL (ASCII and binary) in, OBJ out, and the check that a
// mesh is a closed, consistently oriented surface (what the volume integrals and the signed
// distance of self-contact need). Build-time code: meshes are read once, when the model is built.

#include <stdexcept>
#include <string>

#include "contact/skin.h"

namespace fetalsim::contact {

/// Bad mesh input. The message names the file and, for text formats, the line:
/// "path:line: what" (OBJ, ASCII STL) or "path: what".
class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Read a skin mesh, choosing the format by the file's extension (case-insensitive):
/// - `.obj`: `v x y z` vertices; `f` faces with index forms `i`, `i/t`, `i//n`, `i/t/n`, and
///   negative indices counted back from the last vertex read; polygons are fan-triangulated
///   (v0, vk, vk+1). The current `g` name (the rest of the line; or the `o` name while no `g`
///   has been seen) labels the faces that follow; faces before any label are in region "skin".
///   Regions are listed in order of their first face. `#` comments, `vt`, `vn`, `vp`, `s`,
///   `l`, `mtllib`, `usemtl` and other statements are ignored.
/// - `.stl`: binary if the size is 84 + 50·n bytes for the triangle count n in its header;
///   otherwise ASCII (`solid`, `facet`, `outer loop`, `vertex`, ...) if the file is text
///   starting with `solid`, else a binary file of the wrong size (an error). Vertices with
///   identical coordinates are merged; the facet normals are ignored (the orientation comes from
///   the vertex order, counter-clockwise from outside); one region "skin".
/// Coordinates are read with std::from_chars (exact, locale-independent; a leading '+' is
/// accepted) and taken as they are (the file's units; fetalsim expects metres). face_region is
/// filled for every triangle, and computeFaces() is called on the result.
/// @throws MeshError naming the file (and line) for: an unknown extension, a file that cannot
///   be opened, a missing, non-numeric, out-of-range or non-finite coordinate, a vertex index
///   that is 0 or out of range, a face with fewer than 3 vertices, a binary STL shorter or
///   longer than its triangle count, an unknown ASCII STL keyword, a degenerate triangle
///   (|(b − a) × (c − a)| ≤ 1e-14·|b − a|·|c − a|: zero area to rounding), no faces at all.
SkinMesh loadMesh(const std::string& path);

/// Write `mesh` as OBJ: `v` lines with %.17g coordinates (by std::to_chars, so no locale puts
/// commas in them; reading them back gives the same doubles), then the triangles in order as
/// 1-based `f a b c` lines, with a `g region` line wherever the region changes (none if the mesh
/// has no region names). loadMesh() of the file gives back the same vertices, triangles and
/// labels, bit for bit, when every region has faces and the regions are listed in order of
/// their first face (as in every generated mesh).
/// @throws MeshError if the file cannot be written.
void writeObj(const SkinMesh& mesh, const std::string& path);

/// Empty if `mesh` is a closed, consistently oriented surface: every edge is shared by exactly
/// two triangles that traverse it in opposite directions. Otherwise a short description of the
/// first problem in edge order, e.g. "edge (3, 7) is used by 1 triangle". Edges only: two
/// closed sheets touching at a single vertex pass.
std::string closedMeshProblem(const SkinMesh& mesh);

}  // namespace fetalsim::contact
