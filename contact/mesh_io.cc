#include "contact/mesh_io.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <system_error>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

namespace fetalsim::contact {
namespace {

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw MeshError(where + ": " + what);
}

std::string at(const std::string& path, int line) { return path + ":" + std::to_string(line); }

std::string lowerExtension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::vector<std::string> tokens(const std::string& line) {
  std::istringstream s(line);
  return std::vector<std::string>(std::istream_iterator<std::string>(s),
                                  std::istream_iterator<std::string>());
}

// std::from_chars: exact and independent of the C locale (strtod would read "0,5" in a German
// LC_NUMERIC). It takes no leading '+', which OBJ writers sometimes emit.
double parseCoordinate(const std::string& token, const std::string& where) {
  const char* first = token.data();
  const char* const last = first + token.size();
  if (last - first > 1 && first[0] == '+' && first[1] != '-') ++first;
  double x = 0;
  const auto [end, ec] = std::from_chars(first, last, x);
  if (ec == std::errc::result_out_of_range) fail(where, "coordinate out of range '" + token + "'");
  if (ec != std::errc() || end != last) fail(where, "non-numeric coordinate '" + token + "'");
  if (!std::isfinite(x)) fail(where, "non-finite coordinate '" + token + "'");
  return x;
}

Eigen::Vector3d parsePoint(const std::vector<std::string>& tok, std::size_t first, const std::string& where) {
  if (tok.size() < first + 3) fail(where, "a vertex needs 3 coordinates");
  return {parseCoordinate(tok[first], where), parseCoordinate(tok[first + 1], where),
          parseCoordinate(tok[first + 2], where)};
}

// Zero area to rounding: the sine of the corner angle at a is below 1e-14.
bool isDegenerate(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const double cross = (b - a).cross(c - a).norm();
  return !(cross > 1e-14 * (b - a).norm() * (c - a).norm());
}

// Collects triangles with their region names; regions are numbered in order of first use.
struct MeshBuilder {
  SkinMesh mesh;
  std::map<std::string, int> region_index;

  void addPolygon(const std::vector<int>& v, const std::string& region, const std::string& where) {
    if (v.size() < 3)
      fail(where, "a face needs at least 3 vertices, this one has " + std::to_string(v.size()));
    auto [it, added] = region_index.emplace(region, static_cast<int>(mesh.regions.size()));
    if (added) mesh.regions.push_back(region);
    for (std::size_t k = 1; k + 1 < v.size(); ++k) {
      const auto& p = mesh.vertices;
      if (isDegenerate(p[v[0]], p[v[k]], p[v[k + 1]])) fail(where, "degenerate (zero-area) triangle");
      mesh.triangles.emplace_back(v[0], v[k], v[k + 1]);
      mesh.face_region.push_back(it->second);
    }
  }

  SkinMesh finish(const std::string& path) {
    if (mesh.triangles.empty()) fail(path, "no faces");
    mesh.computeFaces();
    return std::move(mesh);
  }
};

// ---- OBJ ----

// One index of an `f` statement (`i`, `i/t`, `i//n`, `i/t/n`), 1-based or negative (relative).
int parseObjIndex(const std::string& token, int vertex_count, const std::string& where) {
  const std::string head = token.substr(0, token.find('/'));
  char* end = nullptr;
  const long i = std::strtol(head.c_str(), &end, 10);
  if (head.empty() || *end != '\0') fail(where, "bad vertex index '" + token + "'");
  if (i == 0) fail(where, "vertex index 0 (OBJ indices start at 1)");
  const long k = i > 0 ? i - 1 : vertex_count + i;
  if (k < 0 || k >= vertex_count)
    fail(where, "vertex index " + std::to_string(i) + " out of range (" + std::to_string(vertex_count) +
                    " vertices so far)");
  return static_cast<int>(k);
}

std::string restOfLine(const std::string& line, const std::string& keyword) {
  const auto start = line.find(keyword) + keyword.size();
  const auto first = line.find_first_not_of(" \t", start);
  if (first == std::string::npos) return "";
  return line.substr(first, line.find_last_not_of(" \t") + 1 - first);
}

SkinMesh readObj(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, "cannot open");
  MeshBuilder b;
  std::string line, region = "skin";
  bool seen_g = false;
  for (int n = 1; std::getline(in, line); ++n) {
    line = line.substr(0, line.find('#'));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto tok = tokens(line);
    if (tok.empty()) continue;
    const std::string where = at(path, n);
    if (tok[0] == "v") {
      b.mesh.vertices.push_back(parsePoint(tok, 1, where));
    } else if (tok[0] == "f") {
      std::vector<int> v;
      const int count = static_cast<int>(b.mesh.vertices.size());
      for (std::size_t k = 1; k < tok.size(); ++k) v.push_back(parseObjIndex(tok[k], count, where));
      b.addPolygon(v, region, where);
    } else if (tok[0] == "g" || (tok[0] == "o" && !seen_g)) {
      seen_g = seen_g || tok[0] == "g";
      region = restOfLine(line, tok[0]);
      if (region.empty()) region = "skin";
    }
  }
  return b.finish(path);
}

// ---- STL ----

std::uint32_t littleEndian32(const std::string& bytes, std::size_t at) {
  std::uint32_t x = 0;
  for (int k = 3; k >= 0; --k) x = (x << 8) | static_cast<unsigned char>(bytes[at + k]);
  return x;
}

float littleEndianFloat(const std::string& bytes, std::size_t at) {
  const std::uint32_t bits = littleEndian32(bytes, at);
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

// STL stores each triangle's own vertices: merge identical coordinates into shared vertices.
struct VertexMerger {
  std::map<std::array<double, 3>, int> index;
  int add(SkinMesh& m, const Eigen::Vector3d& p) {
    auto [it, added] =
        index.emplace(std::array<double, 3>{p.x(), p.y(), p.z()}, static_cast<int>(m.vertices.size()));
    if (added) m.vertices.push_back(p);
    return it->second;
  }
};

bool looksLikeAsciiStl(const std::string& bytes) {
  const auto first = bytes.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || bytes.compare(first, 5, "solid") != 0) return false;
  return std::all_of(bytes.begin(), bytes.end(),
                     [](unsigned char c) { return (c >= 9 && c <= 13) || (c >= 32 && c < 127); });
}

SkinMesh readBinaryStl(const std::string& path, const std::string& bytes) {
  if (bytes.size() < 84)
    fail(path, "truncated binary STL (" + std::to_string(bytes.size()) + " bytes, the header alone is 84)");
  const std::uint64_t n = littleEndian32(bytes, 80), expected = 84 + 50 * n;
  if (bytes.size() != expected)
    fail(path, std::string(bytes.size() < expected ? "truncated binary STL" : "binary STL too long") + ": " +
                   std::to_string(n) + " triangles need " + std::to_string(expected) +
                   " bytes, the file has " + std::to_string(bytes.size()));
  MeshBuilder b;
  VertexMerger merge;
  for (std::uint64_t t = 0; t < n; ++t) {
    const std::string where = path + ": triangle " + std::to_string(t);
    std::vector<int> v;
    for (int k = 0; k < 3; ++k) {
      const std::size_t o = 84 + 50 * t + 12 + 12 * k;  // after the facet normal
      const Eigen::Vector3d p(littleEndianFloat(bytes, o), littleEndianFloat(bytes, o + 4),
                              littleEndianFloat(bytes, o + 8));
      if (!p.allFinite()) fail(where, "non-finite coordinate");
      v.push_back(merge.add(b.mesh, p));
    }
    b.addPolygon(v, "skin", where);
  }
  return b.finish(path);
}

SkinMesh readAsciiStl(const std::string& path, const std::string& text) {
  std::istringstream in(text);
  MeshBuilder b;
  VertexMerger merge;
  std::vector<int> loop;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const auto tok = tokens(line);
    if (tok.empty()) continue;
    const std::string& key = tok[0];
    if (key == "vertex") {
      loop.push_back(merge.add(b.mesh, parsePoint(tok, 1, at(path, n))));
    } else if (key == "facet") {
      loop.clear();
    } else if (key == "endfacet") {
      b.addPolygon(loop, "skin", at(path, n));
    } else if (key != "solid" && key != "outer" && key != "endloop" && key != "endsolid") {
      fail(at(path, n), "unexpected '" + key + "' in an ASCII STL");
    }
  }
  return b.finish(path);
}

// Binary when the size matches the header's triangle count (an ASCII file's bytes 80-83 are
// text, a count above 500 million); else ASCII when it is text starting with "solid"; else a
// binary file of the wrong size, reported as such (binary headers often start with "solid").
SkinMesh readStl(const std::string& path) {
  const std::string bytes = readFile(path);
  const bool binary_size =
      bytes.size() >= 84 && bytes.size() == 84 + 50 * std::uint64_t{littleEndian32(bytes, 80)};
  if (!binary_size && looksLikeAsciiStl(bytes)) return readAsciiStl(path, bytes);
  return readBinaryStl(path, bytes);
}

// %.17g without the C locale: 17 significant digits read back to the same double.
std::string g17(double x) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 17);
  return std::string(buf, end);
}

}  // namespace

SkinMesh loadMesh(const std::string& path) {
  const std::string ext = lowerExtension(path);
  if (ext == "obj") return readObj(path);
  if (ext == "stl") return readStl(path);
  fail(path, "unknown mesh format '." + ext + "' (expected .obj or .stl)");
}

void writeObj(const SkinMesh& mesh, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) fail(path, "cannot open for writing");
  std::fprintf(f, "# fetalsim skin mesh: %zu vertices, %zu triangles\n", mesh.vertices.size(),
               mesh.triangles.size());
  for (const auto& v : mesh.vertices)
    std::fprintf(f, "v %s %s %s\n", g17(v.x()).c_str(), g17(v.y()).c_str(), g17(v.z()).c_str());
  int current = -1;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const int r = mesh.face_region.empty() ? 0 : mesh.face_region[t];
    if (!mesh.regions.empty() && r != current) std::fprintf(f, "g %s\n", mesh.regions.at(r).c_str());
    current = r;
    const auto& tri = mesh.triangles[t];
    std::fprintf(f, "f %d %d %d\n", tri[0] + 1, tri[1] + 1, tri[2] + 1);
  }
  const bool write_error = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || write_error) fail(path, "write failed");
}

std::string closedMeshProblem(const SkinMesh& mesh) {
  if (mesh.triangles.empty()) return "no triangles";
  // For each undirected edge (lo, hi): how many triangles traverse it lo→hi and hi→lo.
  std::map<std::pair<int, int>, std::pair<int, int>> uses;
  const int nv = static_cast<int>(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      const int a = tri[k], b = tri[(k + 1) % 3];
      if (a < 0 || a >= nv)
        return "triangle " + std::to_string(t) + " has vertex index " + std::to_string(a) + " out of range";
      if (a == b) return "triangle " + std::to_string(t) + " repeats vertex " + std::to_string(a);
      auto& u = uses[{std::min(a, b), std::max(a, b)}];
      (a < b ? u.first : u.second) += 1;
    }
  }
  for (const auto& [edge, u] : uses) {
    const std::string name = "edge (" + std::to_string(edge.first) + ", " + std::to_string(edge.second) + ")";
    const int n = u.first + u.second;
    if (n != 2) return name + " is used by " + std::to_string(n) + (n == 1 ? " triangle" : " triangles");
    if (u.first != 1) return name + " is traversed twice in the same direction (inconsistent orientation)";
  }
  return "";
}

}  // namespace fetalsim::contact
