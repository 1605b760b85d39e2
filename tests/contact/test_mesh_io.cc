// Mesh files: OBJ round trip, OBJ index forms and groups, ASCII and binary STL, one test per
// kind of bad input (the message names the file and line), and the closed-mesh check.

#include <doctest/doctest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "contact/mass_properties.h"
#include "contact/mesh_io.h"
#include "contact/shapes.h"

using namespace fetalsim::contact;

namespace {

// A fresh directory under the system temp dir, removed at the end of the test.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "fetalsim_mesh_io_XXXXXX").string();
    REQUIRE(mkdtemp(pattern.data()) != nullptr);
    path = pattern;
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string file(const std::string& name, const std::string& content) const {
    const std::string p = (path / name).string();
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
};

std::string loadError(const std::string& path) {
  try {
    loadMesh(path);
  } catch (const MeshError& e) {
    return e.what();
  }
  return "no error";
}

// Write `content` to `name` in a fresh directory; loading it must fail with "path" + `expected`.
void checkLoadError(const std::string& name, const std::string& content, const std::string& expected) {
  TempDir dir;
  const std::string path = dir.file(name, content);
  CHECK(loadError(path) == path + expected);
}

bool sameBits(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(Eigen::Vector3d)) == 0);
}

const char* kTetraAsciiStl =
    "solid tetra\n"
    "facet normal 0 0 -1\n outer loop\n  vertex 0 0 0\n  vertex 0 1 0\n  vertex 1 0 0\n endloop\nendfacet\n"
    "facet normal 0 -1 0\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 0 0 1\n endloop\nendfacet\n"
    "facet normal -1 0 0\n outer loop\n  vertex 0 0 0\n  vertex 0 0 1\n  vertex 0 1 0\n endloop\nendfacet\n"
    "facet normal 1 1 1\n outer loop\n  vertex 1 0 0\n  vertex 0 1 0\n  vertex 0 0 1\n endloop\nendfacet\n"
    "endsolid tetra\n";

// The same tetrahedron as binary STL, little-endian; the header starts with "solid" as some
// exporters write it, which must not make it look like ASCII.
std::string tetraBinaryStl() {
  const float tri[4][9] = {{0, 0, 0, 0, 1, 0, 1, 0, 0},
                           {0, 0, 0, 1, 0, 0, 0, 0, 1},
                           {0, 0, 0, 0, 0, 1, 0, 1, 0},
                           {1, 0, 0, 0, 1, 0, 0, 0, 1}};
  std::string s = "solid binary tetrahedron";
  s.resize(80, ' ');
  auto put32 = [&](std::uint32_t x) {
    for (int k = 0; k < 4; ++k) s.push_back(static_cast<char>((x >> (8 * k)) & 0xff));
  };
  auto putFloat = [&](float f) {
    std::uint32_t x;
    std::memcpy(&x, &f, 4);
    put32(x);
  };
  put32(4);
  for (const auto& t : tri) {
    for (int k = 0; k < 3; ++k) putFloat(0);  // normal: ignored
    for (float x : t) putFloat(x);
    s.append(2, '\0');  // attribute byte count
  }
  return s;
}

void checkTetrahedron(const SkinMesh& m) {
  CHECK(m.vertices.size() == 4);  // the 12 STL corners merged
  CHECK(m.triangles.size() == 4);
  CHECK(m.regions == std::vector<std::string>{"skin"});
  CHECK(m.face_region == std::vector<int>(4, 0));
  CHECK(closedMeshProblem(m) == "");
  CHECK(meshMassProperties(m, 1).volume == doctest::Approx(1.0 / 6.0).epsilon(1e-15));
  CHECK(m.faces.size() == 4);
}

}  // namespace

TEST_CASE("mesh io: OBJ write then read gives the same mesh bit for bit") {
  TempDir dir;
  SkinMesh m = capsuleSkin(0.031, 0.107, 11, 3, 4, "lower");
  m.regions.push_back("upper arm");  // a name with a space: g takes the rest of the line
  for (std::size_t f = 0; f < m.triangles.size(); ++f)
    m.face_region[f] = m.faces[f].centroid.z() > 0.02 ? 1 : 0;
  const std::string path = (dir.path / "capsule.obj").string();
  writeObj(m, path);
  const SkinMesh r = loadMesh(path);
  CHECK(sameBits(r.vertices, m.vertices));
  CHECK(r.triangles == m.triangles);
  CHECK(r.regions == m.regions);
  CHECK(r.face_region == m.face_region);
  CHECK(r.faces.size() == m.faces.size());
}

TEST_CASE("mesh io: OBJ index forms, negative indices, quads, groups and ignored statements") {
  TempDir dir;
  const std::string path = dir.file("small.obj",
                                    "# two unit squares\n"
                                    "mtllib skin.mtl\n"
                                    "o body\n"
                                    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                    "vt 0 0\nvn 0 0 1\n"
                                    "g palm\n"
                                    "usemtl skin\ns 1\n"
                                    "f 1/1 2/1/1 3//1 4\r\n"  // a quad in four index forms, CRLF
                                    "v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                                    "g back of hand\n"
                                    "f -4 -3 -2 -1 # relative: vertices 5..8\n"
                                    "g palm\n"
                                    "f 1 3 4\n");
  const SkinMesh m = loadMesh(path);
  REQUIRE(m.vertices.size() == 8);
  CHECK(m.vertices[6] == Eigen::Vector3d(1, 1, 1));
  CHECK(loadMesh(dir.file("plus.obj", "v +0.5 -0 1e-3\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")).vertices[0] ==
        Eigen::Vector3d(0.5, 0, 0.001));
  const std::vector<Eigen::Vector3i> tris = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}, {0, 2, 3}};
  CHECK(m.triangles == tris);
  CHECK(m.regions == std::vector<std::string>{"palm", "back of hand"});
  CHECK(m.face_region == std::vector<int>{0, 0, 1, 1, 0});
  CHECK(m.faces[0].normal == Eigen::Vector3d(0, 0, 1));
}

TEST_CASE("mesh io: OBJ faces before any group are 'skin', o names regions only without g") {
  TempDir dir;
  const std::string v = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  const SkinMesh a = loadMesh(dir.file("a.obj", v + "f 1 2 3\no head\nf 1 2 3\n"));
  CHECK(a.regions == std::vector<std::string>{"skin", "head"});
  const SkinMesh b = loadMesh(dir.file("b.obj", v + "g face\nf 1 2 3\no other\nf 1 2 3\n"));
  CHECK(b.regions == std::vector<std::string>{"face"});
  CHECK(b.face_region == std::vector<int>{0, 0});
}

TEST_CASE("mesh io: ASCII and binary STL of a tetrahedron, extension case-insensitive") {
  TempDir dir;
  checkTetrahedron(loadMesh(dir.file("tetra.stl", kTetraAsciiStl)));
  checkTetrahedron(loadMesh(dir.file("tetra_bin.STL", tetraBinaryStl())));
  checkTetrahedron(loadMesh(dir.file("tetra.Stl", kTetraAsciiStl)));
}

TEST_CASE("mesh io: unknown extension and unreadable file name the file") {
  TempDir dir;
  const std::string ply = dir.file("mesh.ply", "ply\n");
  CHECK(loadError(ply) == ply + ": unknown mesh format '.ply' (expected .obj or .stl)");
  const std::string none = (dir.path / "missing.obj").string();
  CHECK(loadError(none) == none + ": cannot open");
  CHECK(loadError((dir.path / "missing.stl").string()) ==
        (dir.path / "missing.stl").string() + ": cannot open");
}

TEST_CASE("mesh io: OBJ non-numeric coordinate: the message names the file and line") {
  checkLoadError("coord.obj", "v 0 0 0\nv 1 x 0\n", ":2: non-numeric coordinate 'x'");
}

TEST_CASE("mesh io: OBJ vertex with 2 coordinates: the message names the file and line") {
  checkLoadError("short.obj", "v 0 0\n", ":1: a vertex needs 3 coordinates");
}

TEST_CASE("mesh io: OBJ non-finite coordinate: the message names the file and line") {
  checkLoadError("nan.obj", "v nan 0 0\n", ":1: non-finite coordinate 'nan'");
}

TEST_CASE("mesh io: OBJ out-of-range coordinate: the message names the file and line") {
  checkLoadError("huge.obj", "v 1e999 0 0\n", ":1: coordinate out of range '1e999'");
}

TEST_CASE("mesh io: OBJ decimal comma: the message names the file and line") {
  checkLoadError("comma.obj", "v 0,5 0 0\n", ":1: non-numeric coordinate '0,5'");
}

TEST_CASE("mesh io: OBJ index out of range: the message names the file and line") {
  checkLoadError("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 5\n",
                 ":4: vertex index 5 out of range (3 vertices so far)");
}

TEST_CASE("mesh io: OBJ relative index out of range: the message names the file and line") {
  checkLoadError("relative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n",
                 ":4: vertex index -4 out of range (3 vertices so far)");
}

TEST_CASE("mesh io: OBJ index 0: the message names the file and line") {
  checkLoadError("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
                 ":4: vertex index 0 (OBJ indices start at 1)");
}

TEST_CASE("mesh io: OBJ non-numeric index: the message names the file and line") {
  checkLoadError("word.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 three\n", ":4: bad vertex index 'three'");
}

TEST_CASE("mesh io: OBJ face with 2 vertices: the message names the file and line") {
  checkLoadError("two.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n\n# comment\nf 1 2\n",
                 ":6: a face needs at least 3 vertices, this one has 2");
}

TEST_CASE("mesh io: OBJ without faces: the message names the file and line") {
  checkLoadError("noface.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", ": no faces");
}

TEST_CASE("mesh io: OBJ collinear triangle: the message names the file and line") {
  checkLoadError("degenerate.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n",
                 ":4: degenerate (zero-area) triangle");
}

TEST_CASE("mesh io: OBJ triangle repeating a vertex: the message names the file and line") {
  checkLoadError("repeated.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2\n",
                 ":4: degenerate (zero-area) triangle");
}

TEST_CASE("mesh io: ASCII STL non-numeric coordinate: the message names the file and line") {
  std::string bad = kTetraAsciiStl;
  bad.replace(bad.find("vertex 0 1 0"), 12, "vertex 0 one 0");
  checkLoadError("coord.stl", bad, ":5: non-numeric coordinate 'one'");
}

TEST_CASE("mesh io: ASCII STL facet with 2 vertices: the message names the file and line") {
  checkLoadError(
      "two.stl",
      "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n",
      ":7: a face needs at least 3 vertices, this one has 2");
}

TEST_CASE("mesh io: ASCII STL collinear facet: the message names the file and line") {
  checkLoadError("degenerate.stl",
                 "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 2 0 "
                 "0\nendloop\nendfacet\n",
                 ":8: degenerate (zero-area) triangle");
}

TEST_CASE("mesh io: ASCII STL without facets: the message names the file") {
  checkLoadError("empty.stl", "solid nothing\nendsolid nothing\n", ": no faces");
}

TEST_CASE("mesh io: ASCII STL unknown keyword: the message names the file and line") {
  checkLoadError("typo.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertx 0 0 0\n",
                 ":4: unexpected 'vertx' in an ASCII STL");
}

TEST_CASE("mesh io: truncated binary STL: the message names the file and the sizes") {
  const std::string bin = tetraBinaryStl();
  checkLoadError("truncated.stl", bin.substr(0, bin.size() - 10),
                 ": truncated binary STL: 4 triangles need 284 bytes, the file has 274");
  checkLoadError("header.stl", bin.substr(0, 83),  // the count's bytes are not text, so binary
                 ": truncated binary STL (83 bytes, the header alone is 84)");
}

TEST_CASE("mesh io: binary STL longer than its triangle count: the message names the file") {
  checkLoadError("long.stl", tetraBinaryStl() + std::string(7, '\0'),
                 ": binary STL too long: 4 triangles need 284 bytes, the file has 291");
}

TEST_CASE("mesh io: writeObj to an unwritable path throws MeshError naming it") {
  TempDir dir;
  const std::string p = (dir.path / "no_such_dir" / "m.obj").string();
  CHECK_THROWS_WITH_AS(writeObj(boxSkin(1, 1, 1, 1, "a"), p), (p + ": cannot open for writing").c_str(),
                       MeshError);
}

TEST_CASE("mesh io: closedMeshProblem finds holes, inconsistent orientation and extra sheets") {
  const SkinMesh box = boxSkin(1, 1, 1, 1, "a");
  REQUIRE(closedMeshProblem(box) == "");
  SkinMesh hole = box;
  hole.triangles.pop_back();
  CHECK(closedMeshProblem(hole).find("is used by 1 triangle") != std::string::npos);
  SkinMesh flipped = box;
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
  CHECK(closedMeshProblem(flipped).find("same direction (inconsistent orientation)") != std::string::npos);
  SkinMesh fin = box;  // a third triangle on an existing edge
  fin.vertices.emplace_back(3, 3, 3);
  fin.triangles.emplace_back(fin.triangles[0][0], fin.triangles[0][1], 8);
  CHECK(closedMeshProblem(fin) == "edge (0, 3) is used by 3 triangles");  // box triangle 0 is (0, 3, 2)
  // The exact wording on a single triangle: its first edge in edge order.
  SkinMesh one;
  one.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  one.triangles = {{0, 1, 2}};
  CHECK(closedMeshProblem(one) == "edge (0, 1) is used by 1 triangle");
  CHECK(closedMeshProblem(SkinMesh{}) == "no triangles");
}
