// MJCF reader: tinyxml2 DOM → ModelDescription, with MuJoCo 2.2's semantics for frames, joints,
// mass properties and keyframes. Every element and attribute is either handled, listed as
// ignored (visual and contact parameters that fetalsim has no use for), or refused.
#include "scenarios/mjcf_reader.h"

#include "scenarios/input_files.h"

#include "contact/shapes.h"

#include <tinyxml2.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "contact/mass_properties.h"
#include "contact/mesh_io.h"
#include "scenarios/input_limits.h"
#include "scenarios/scenario.h"

namespace fetalsim::scenarios {
namespace {

using tinyxml2::XMLElement;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// Attribute names of one element kind: those read, and those accepted and ignored.
struct AttributeSet {
  std::set<std::string> handled;
  std::set<std::string> ignored;
};

const AttributeSet kJointAttrs = {
    {"name", "type", "pos", "axis", "range", "limited", "ref", "springref", "stiffness", "damping",
     "armature", "frictionloss", "margin"},
    {"group", "solreflimit", "solimplimit", "solreffriction", "solimpfriction"}};
const AttributeSet kGeomAttrs = {{"name", "type", "size", "fromto", "pos", "quat", "euler", "axisangle",
                                  "xyaxes", "zaxis", "density", "mass", "mesh"},
                                 {"rgba", "material", "group", "contype", "conaffinity", "condim", "friction",
                                  "solmix", "solref", "solimp", "margin", "gap", "priority"}};
const AttributeSet kSiteAttrs = {{"name", "pos", "quat", "euler", "axisangle", "xyaxes", "zaxis"},
                                 {"type", "size", "rgba", "material", "group"}};

/// What the reader carries through the tree.
struct Reader {
  std::string file;
  MjcfOptions options;
  bool degree = true;
  std::string eulerseq = "xyz";
  bool autolimits = false;
  enum class FromGeom { False, True, Auto } inertia_from_geom = FromGeom::Auto;
  std::map<std::string, const XMLElement*> defaults;  // "joint", "geom", "site"
  std::string base_dir;                               // the file's folder
  std::string meshdir;                                // compiler/meshdir
  std::map<std::string, contact::SkinMesh> meshes;    // mesh assets by name
  std::set<std::string> body_names, joint_names, geom_names, site_names, key_names;
  ModelDescription desc;
  std::vector<MjcfGeom> geoms;
  std::vector<int> joint_segments;  // per joint in tree order: its segment (keyframe order)
};

// --- messages ------------------------------------------------------------------------------

std::string where(const Reader& r, const XMLElement* e) {
  std::ostringstream s;
  s << excerpt(r.file) << ":" << e->GetLineNum() << ": <" << excerpt(e->Name());
  if (const char* n = e->Attribute("name")) s << " name=\"" << excerpt(n) << "\"";
  s << ">";
  return s.str();
}

[[noreturn]] void fail(const Reader& r, const XMLElement* e, const std::string& attr,
                       const std::string& msg) {
  throw InputError(where(r, e) + (attr.empty() ? "" : ": attribute '" + excerpt(attr) + "'") + ": " + msg);
}

// --- attributes ------------------------------------------------------------------------------

/// The element's attribute, else the top-level default's for that element kind.
const char* attr(const Reader& r, const XMLElement* e, const char* name) {
  if (const char* v = e->Attribute(name)) return v;
  auto d = r.defaults.find(e->Name());
  if (d != r.defaults.end()) return d->second->Attribute(name);
  return nullptr;
}

void checkAttributes(const Reader& r, const XMLElement* e, const AttributeSet& allowed) {
  for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a; a = a->Next()) {
    const std::string n = a->Name();
    if (allowed.handled.count(n) || allowed.ignored.count(n)) continue;
    if (n == "class" || n == "childclass")
      fail(r, e, n, "default classes are not supported (only the unnamed top-level <default>)");
    fail(r, e, n, "not supported");
  }
}

void checkAttributes(const Reader& r, const XMLElement* e, std::initializer_list<const char*> handled,
                     std::initializer_list<const char*> ignored = {}) {
  AttributeSet s;
  for (const char* h : handled) s.handled.insert(h);
  for (const char* i : ignored) s.ignored.insert(i);
  checkAttributes(r, e, s);
}

std::vector<double> parseNumbers(const Reader& r, const XMLElement* e, const char* name, const char* text) {
  std::vector<double> v;
  std::istringstream in(text);
  std::string tok;
  while (in >> tok) {
    // std::from_chars: exact and locale-independent (a leading '+' is skipped, as strtod would).
    const char* first = tok.c_str() + (tok[0] == '+' ? 1 : 0);
    const char* last = tok.c_str() + tok.size();
    double x = 0;
    const auto [end, ec] = std::from_chars(first, last, x);
    if (ec != std::errc() || end != last || !std::isfinite(x)) fail(r, e, name, "bad number '" + excerpt(tok) + "'");
    v.push_back(x);
  }
  return v;
}

/// Numbers of an attribute with between lo and hi entries; empty if absent.
std::vector<double> numbers(const Reader& r, const XMLElement* e, const char* name, std::size_t lo,
                            std::size_t hi) {
  const char* text = attr(r, e, name);
  if (!text) return {};
  std::vector<double> v = parseNumbers(r, e, name, text);
  if (v.size() < lo || v.size() > hi) {
    std::ostringstream s;
    s << "expects " << lo;
    if (hi != lo) s << " to " << hi;
    s << " numbers, got " << v.size();
    fail(r, e, name, s.str());
  }
  return v;
}

Vec3 vec3(const Reader& r, const XMLElement* e, const char* name, const Vec3& fallback) {
  const auto v = numbers(r, e, name, 3, 3);
  return v.empty() ? fallback : Vec3(v[0], v[1], v[2]);
}

bool hasAttr(const Reader& r, const XMLElement* e, const char* name) { return attr(r, e, name) != nullptr; }

double number(const Reader& r, const XMLElement* e, const char* name, double fallback) {
  const auto v = numbers(r, e, name, 1, 1);
  return v.empty() ? fallback : v[0];
}

std::string text(const Reader& r, const XMLElement* e, const char* name, const std::string& fallback) {
  const char* t = attr(r, e, name);
  return t ? std::string(t) : fallback;
}

bool flag(const Reader& r, const XMLElement* e, const char* name, bool fallback) {
  const char* t = attr(r, e, name);
  if (!t) return fallback;
  if (!std::strcmp(t, "true")) return true;
  if (!std::strcmp(t, "false")) return false;
  fail(r, e, name, std::string("expects true or false, got '") + excerpt(t) + "'");
}

double angleUnit(const Reader& r) { return r.degree ? M_PI / 180.0 : 1.0; }

// --- frames ------------------------------------------------------------------------------------

/// MuJoCo's mjuu_z2quat: the rotation taking z onto the unit vector v about the axis z × v
/// (about x when v is ±z, so that -z is a half turn about x, as in MuJoCo).
Quat zToVector(const Vec3& v) {
  Vec3 axis = Vec3::UnitZ().cross(v);
  const double s = axis.norm();
  axis = s < 1e-10 ? Vec3::UnitX() : Vec3(axis / s);
  return Quat(Eigen::AngleAxisd(std::atan2(s, v.z()), axis));
}

/// The orientation of an element from whichever of quat, axisangle, euler, xyaxes, zaxis it
/// has (at most one), as MuJoCo's compiler reads them.
Quat orientation(const Reader& r, const XMLElement* e) {
  const char* kinds[] = {"quat", "axisangle", "euler", "xyaxes", "zaxis"};
  const char* found = nullptr;
  for (const char* k : kinds)
    if (hasAttr(r, e, k)) {
      if (found) fail(r, e, k, std::string("more than one orientation (also '") + found + "')");
      found = k;
    }
  if (!found) return Quat::Identity();
  const std::string k = found;
  if (k == "quat") {
    const auto q = numbers(r, e, "quat", 4, 4);
    Quat out(q[0], q[1], q[2], q[3]);  // w x y z
    if (out.norm() < 1e-14) fail(r, e, "quat", "zero quaternion");
    return out.normalized();
  }
  if (k == "axisangle") {
    const auto a = numbers(r, e, "axisangle", 4, 4);
    const Vec3 axis(a[0], a[1], a[2]);
    if (axis.norm() < 1e-14) fail(r, e, "axisangle", "zero axis");
    return Quat(Eigen::AngleAxisd(a[3] * angleUnit(r), axis.normalized()));
  }
  if (k == "euler") {
    // MuJoCo: lowercase axes rotate about the moving frame (post-multiply), uppercase about the
    // fixed frame (pre-multiply).
    const auto a = numbers(r, e, "euler", 3, 3);
    Quat q = Quat::Identity();
    for (int i = 0; i < 3; ++i) {
      const char c = r.eulerseq[static_cast<std::size_t>(i)];
      const int axis = std::tolower(c) - 'x';
      const Quat rot(Eigen::AngleAxisd(a[static_cast<std::size_t>(i)] * angleUnit(r), Vec3::Unit(axis)));
      q = std::islower(c) ? q * rot : rot * q;
    }
    return q.normalized();
  }
  if (k == "xyaxes") {
    const auto a = numbers(r, e, "xyaxes", 6, 6);
    Vec3 x(a[0], a[1], a[2]), y(a[3], a[4], a[5]);
    if (x.norm() < 1e-14) fail(r, e, "xyaxes", "zero x axis");
    x.normalize();
    y -= x * x.dot(y);
    if (y.norm() < 1e-14) fail(r, e, "xyaxes", "y axis parallel to x");
    y.normalize();
    Mat3 R;
    R << x, y, x.cross(y);
    return Quat(R).normalized();
  }
  const Vec3 z = vec3(r, e, "zaxis", Vec3::UnitZ());
  if (z.norm() < 1e-14) fail(r, e, "zaxis", "zero axis");
  return zToVector(z.normalized());
}

Eigen::Isometry3d frame(const Reader& r, const XMLElement* e) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = orientation(r, e).toRotationMatrix();
  X.translation() = vec3(r, e, "pos", Vec3::Zero());
  return X;
}

// --- mass properties -------------------------------------------------------------------------

struct MassProperties {
  double mass = 0;
  Vec3 com = Vec3::Zero();
  Mat3 inertia = Mat3::Zero();  // about com, body axes
};

/// The inertia matrix must be positive definite and satisfy the triangle inequality of its
/// principal moments (MuJoCo's compiler checks both).
void checkInertia(const Reader& r, const XMLElement* e, const char* name, const Mat3& I) {
  Eigen::SelfAdjointEigenSolver<Mat3> eig(I);
  const Vec3 d = eig.eigenvalues();
  if (!(d.minCoeff() > 0)) fail(r, e, name, "inertia is not positive definite");
  const double tol = 1e-12 * d.maxCoeff();
  if (d[0] + d[1] < d[2] - tol)
    fail(r, e, name, "principal moments violate the triangle inequality A + B >= C");
}

MassProperties readInertial(const Reader& r, const XMLElement* e) {
  checkAttributes(
      r, e, {"pos", "quat", "euler", "axisangle", "xyaxes", "zaxis", "mass", "diaginertia", "fullinertia"});
  MassProperties mp;
  if (!hasAttr(r, e, "pos")) fail(r, e, "pos", "required");
  if (!hasAttr(r, e, "mass")) fail(r, e, "mass", "required");
  mp.com = vec3(r, e, "pos", Vec3::Zero());
  mp.mass = number(r, e, "mass", 0);
  if (!(mp.mass > 0)) fail(r, e, "mass", "must be positive");
  const bool diag = hasAttr(r, e, "diaginertia"), full = hasAttr(r, e, "fullinertia");
  if (diag == full) fail(r, e, "diaginertia", "exactly one of diaginertia and fullinertia is required");
  const Mat3 R = orientation(r, e).toRotationMatrix();
  if (diag) {
    const auto d = numbers(r, e, "diaginertia", 3, 3);
    const Mat3 D = Vec3(d[0], d[1], d[2]).asDiagonal();
    checkInertia(r, e, "diaginertia", D);
    mp.inertia = R * D * R.transpose();
  } else {
    // fullinertia is in the body frame (MuJoCo ignores the orientation then; refuse both).
    for (const char* k : {"quat", "euler", "axisangle", "xyaxes", "zaxis"})
      if (hasAttr(r, e, k)) fail(r, e, k, "an orientation together with fullinertia is not supported");
    const auto f = numbers(r, e, "fullinertia", 6, 6);  // ixx iyy izz ixy ixz iyz
    Mat3 I;
    I << f[0], f[3], f[4], f[3], f[1], f[5], f[4], f[5], f[2];
    checkInertia(r, e, "fullinertia", I);
    mp.inertia = I;
  }
  return mp;
}

/// Volume and inertia per unit mass (about the geom's centre, geom axes) of MuJoCo's solid
/// primitives (mjCGeom::GetVolume, SetInertia). Capsule: a cylinder of height 2h and two
/// hemispheres, each hemisphere's inertia shifted from its own centroid (3r/8 from the flat
/// face) to the capsule centre.
void solid(MjcfGeom::Type type, const Vec3& s, double* volume, Vec3* I_per_mass) {
  switch (type) {
    case MjcfGeom::Type::Sphere:
      *volume = 4.0 * M_PI * s[0] * s[0] * s[0] / 3.0;
      *I_per_mass = Vec3::Constant(2.0 * s[0] * s[0] / 5.0);
      return;
    case MjcfGeom::Type::Capsule: {
      const double r = s[0], h = 2.0 * s[1];
      *volume = M_PI * (r * r * h + 4.0 * r * r * r / 3.0);
      const double f_sphere = (4.0 * r / 3.0) / (4.0 * r / 3.0 + h);  // sphere share of the volume
      const double f_cyl = 1.0 - f_sphere;
      const double perp = f_cyl * (3.0 * r * r + h * h) / 12.0 +
                          f_sphere * (2.0 * r * r / 5.0 + h * (3.0 * r + 2.0 * h) / 8.0);
      const double axial = f_cyl * r * r / 2.0 + f_sphere * 2.0 * r * r / 5.0;
      *I_per_mass = Vec3(perp, perp, axial);
      return;
    }
    case MjcfGeom::Type::Cylinder: {
      const double r = s[0], h = 2.0 * s[1];
      *volume = M_PI * r * r * h;
      *I_per_mass = Vec3((3.0 * r * r + h * h) / 12.0, (3.0 * r * r + h * h) / 12.0, r * r / 2.0);
      return;
    }
    case MjcfGeom::Type::Ellipsoid:
      *volume = 4.0 * M_PI * s[0] * s[1] * s[2] / 3.0;
      *I_per_mass =
          Vec3(s[1] * s[1] + s[2] * s[2], s[0] * s[0] + s[2] * s[2], s[0] * s[0] + s[1] * s[1]) / 5.0;
      return;
    case MjcfGeom::Type::Box:
      *volume = 8.0 * s[0] * s[1] * s[2];
      *I_per_mass =
          Vec3(s[1] * s[1] + s[2] * s[2], s[0] * s[0] + s[2] * s[2], s[0] * s[0] + s[1] * s[1]) / 3.0;
      return;
    case MjcfGeom::Type::Plane:
    case MjcfGeom::Type::Mesh:  // contact::meshMassProperties instead
      *volume = 0;
      *I_per_mass = Vec3::Zero();
      return;
  }
}

/// The parts' (mass, centre and inertia about it, body axes) combined mass properties about
/// their common centre of mass.
MassProperties combine(const std::vector<MassProperties>& parts) {
  MassProperties mp;
  for (const auto& g : parts) {
    mp.mass += g.mass;
    mp.com += g.mass * g.com;
  }
  if (!(mp.mass > 0)) return mp;
  mp.com /= mp.mass;
  for (const auto& g : parts) {
    const Vec3 d = g.com - mp.com;
    mp.inertia += g.inertia + g.mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
  }
  return mp;
}

// --- elements ----------------------------------------------------------------------------------

void unique(Reader& r, const XMLElement* e, std::set<std::string>& names, const char* kind) {
  const char* n = e->Attribute("name");
  if (!n) return;
  if (!names.insert(n).second) fail(r, e, "name", std::string("duplicate ") + kind + " name '" + excerpt(n) + "'");
}

MjcfGeom readGeom(Reader& r, const XMLElement* e, int segment, MassProperties* part) {
  checkAttributes(r, e, kGeomAttrs);
  unique(r, e, r.geom_names, "geom");
  MjcfGeom g;
  g.segment = segment;
  if (const char* n = e->Attribute("name")) g.name = n;
  const std::string type = text(r, e, "type", "sphere");
  std::size_t need = 1;
  if (type == "sphere")
    g.type = MjcfGeom::Type::Sphere, need = 1;
  else if (type == "capsule")
    g.type = MjcfGeom::Type::Capsule, need = 2;
  else if (type == "cylinder")
    g.type = MjcfGeom::Type::Cylinder, need = 2;
  else if (type == "ellipsoid")
    g.type = MjcfGeom::Type::Ellipsoid, need = 3;
  else if (type == "box")
    g.type = MjcfGeom::Type::Box, need = 3;
  else if (type == "plane")
    g.type = MjcfGeom::Type::Plane, need = 3;
  else if (type == "mesh")
    g.type = MjcfGeom::Type::Mesh, need = 0;
  else
    fail(
        r, e, "type",
        "geom type '" + excerpt(type) + "' is not supported (sphere, capsule, cylinder, ellipsoid, box, plane, mesh)");
  if (g.type == MjcfGeom::Type::Plane && segment >= 0)
    fail(r, e, "type", "a plane is allowed in worldbody only");
  if (hasAttr(r, e, "mesh") != (g.type == MjcfGeom::Type::Mesh))
    fail(r, e, "mesh", "type=\"mesh\" and the mesh attribute go together");
  if (g.type == MjcfGeom::Type::Mesh) {
    if (hasAttr(r, e, "fromto")) fail(r, e, "fromto", "not allowed for a mesh geom");
    g.mesh_name = text(r, e, "mesh", "");
    const auto m = r.meshes.find(g.mesh_name);
    if (m == r.meshes.end()) fail(r, e, "mesh", "no <mesh> asset named '" + excerpt(g.mesh_name) + "'");
    g.mesh = m->second;
    g.X_BG = frame(r, e);
    // Exact polyhedral mass properties of the closed mesh, in the geom frame.
    contact::MassProperties mm;
    try {
      if (hasAttr(r, e, "mass")) {
        const double mass = number(r, e, "mass", 0);
        if (!(mass > 0)) fail(r, e, "mass", "a mesh geom's mass must be positive");
        mm = contact::massFromVolume(g.mesh, mass);
      } else {
        const double density = number(r, e, "density", 1000.0);
        if (!(density > 0)) fail(r, e, "density", "a mesh geom's density must be positive");
        mm = contact::meshMassProperties(g.mesh, density);
      }
    } catch (const std::invalid_argument& ex) {
      fail(r, e, "mesh", std::string("mesh '") + g.mesh_name + "': " + ex.what());
    }
    if (segment >= 0) {
      g.mass = mm.mass;
      const Mat3 R = g.X_BG.linear();
      part->mass = mm.mass;
      part->com = g.X_BG * mm.com;
      part->inertia = R * mm.inertia * R.transpose();
    }
    return g;
  }

  const bool fromto = hasAttr(r, e, "fromto");
  if (fromto) {
    if (g.type != MjcfGeom::Type::Capsule && g.type != MjcfGeom::Type::Cylinder)
      fail(r, e, "fromto", "fromto is supported for capsules and cylinders only");
    for (const char* k : {"pos", "quat", "euler", "axisangle", "xyaxes", "zaxis"})
      if (e->Attribute(k)) fail(r, e, k, "not allowed together with fromto");
    const auto ft = numbers(r, e, "fromto", 6, 6);
    const Vec3 a(ft[0], ft[1], ft[2]), b(ft[3], ft[4], ft[5]);
    const Vec3 axis = b - a;
    if (axis.norm() < 1e-14) fail(r, e, "fromto", "the two end points coincide");
    const auto sz = numbers(r, e, "size", 1, 3);
    if (sz.empty()) fail(r, e, "size", "required (the radius)");
    g.size = Vec3(sz[0], axis.norm() / 2.0, 0);
    g.X_BG.translation() = (a + b) / 2.0;
    // MuJoCo turns z onto from − to (the capsule is symmetric; the skin frame follows MuJoCo).
    g.X_BG.linear() = zToVector(-axis.normalized()).toRotationMatrix();
  } else {
    const auto sz = numbers(r, e, "size", need, 3);
    if (sz.empty()) fail(r, e, "size", "required");
    for (std::size_t i = 0; i < need; ++i) g.size[static_cast<int>(i)] = sz[i];
    g.X_BG = frame(r, e);
  }
  for (std::size_t i = 0; i < need; ++i)
    if (g.type != MjcfGeom::Type::Plane && !(g.size[static_cast<int>(i)] > 0))
      fail(r, e, "size", "sizes must be positive");

  double volume = 0;
  Vec3 I_per_mass;
  solid(g.type, g.size, &volume, &I_per_mass);
  if (segment >= 0) {
    if (hasAttr(r, e, "mass")) {
      g.mass = number(r, e, "mass", 0);
      if (g.mass < 0) fail(r, e, "mass", "must not be negative");
    } else {
      const double density = number(r, e, "density", 1000.0);
      if (density < 0) fail(r, e, "density", "must not be negative");
      g.mass = density * volume;
    }
    const Mat3 R = g.X_BG.linear();
    part->mass = g.mass;
    part->com = g.X_BG.translation();
    part->inertia = R * (g.mass * I_per_mass).asDiagonal() * R.transpose();
  }
  return g;
}

void readSite(Reader& r, const XMLElement* e, int segment) {
  checkAttributes(r, e, kSiteAttrs);
  unique(r, e, r.site_names, "site");
  SiteDesc s;
  s.name = e->Attribute("name") ? e->Attribute("name") : "";
  s.segment = segment;
  orientation(r, e);  // checked; a site's orientation is not kept
  s.position = vec3(r, e, "pos", Vec3::Zero());
  r.desc.sites.push_back(s);
}

struct JointRead {
  const XMLElement* element = nullptr;
  std::string type;  // hinge, ball, free
};

/// A joint of segment `seg` (whose reference pose in its parent is X_PB0).
void readJoint(Reader& r, const JointRead& j, dynamics::Segment& seg, const Eigen::Isometry3d& X_PB0,
               bool top_level) {
  const XMLElement* e = j.element;
  const double k = number(r, e, "stiffness", 0), c = number(r, e, "damping", 0);
  for (const char* a : {"armature", "frictionloss", "margin"})
    if (number(r, e, a, 0) != 0)
      fail(r, e, a, "non-zero values are not supported (fetalsim has no joint " + std::string(a) + ")");
  const auto range = numbers(r, e, "range", 2, 2);
  // MuJoCo 2.2: limited defaults to "auto", which means "limited if it has a range" only with
  // compiler autolimits="true" (default false); a range with neither is an error.
  const std::string limited = text(r, e, "limited", "auto");
  bool has_limits = false;
  if (limited == "true")
    has_limits = true;
  else if (limited == "auto") {
    if (!range.empty() && !r.autolimits)
      fail(r, e, "range", "a range but no limited=\"true\" or \"false\" (or compiler autolimits=\"true\")");
    has_limits = !range.empty();
  } else if (limited != "false")
    fail(r, e, "limited", "expects true, false or auto, got '" + excerpt(limited) + "'");
  if (has_limits && range.empty()) fail(r, e, "range", "limited=\"true\" needs a range");
  const Vec3 pos = vec3(r, e, "pos", Vec3::Zero());

  if (j.type == "hinge") {
    Vec3 axis = vec3(r, e, "axis", Vec3::UnitZ());
    if (axis.norm() < 1e-14) fail(r, e, "axis", "zero axis");
    axis.normalize();
    const double ref = number(r, e, "ref", 0) * angleUnit(r);
    // Pin turns about F's z: R_A maps z onto the axis. F = body reference frame turned by
    // -ref about the axis, so that the pin angle equals MuJoCo's qpos (= ref at qpos0).
    const Mat3 R_A = zToVector(axis).toRotationMatrix();
    seg.joint = dynamics::JointType::Pin;
    seg.X_PF.linear() = X_PB0.linear() * R_A * Eigen::AngleAxisd(-ref, Vec3::UnitZ()).toRotationMatrix();
    seg.X_PF.translation() = X_PB0 * pos;
    seg.X_BM.linear() = R_A;
    seg.X_BM.translation() = pos;
    seg.initial_angles[0] = ref;
    if (has_limits) {
      seg.limits.enabled = true;
      seg.limits.lower[0] = range[0] * angleUnit(r);
      seg.limits.upper[0] = range[1] * angleUnit(r);
      if (!(seg.limits.lower[0] < seg.limits.upper[0])) fail(r, e, "range", "lower must be below upper");
      seg.limits.stiffness = r.options.limit_stiffness;
      seg.limits.damping = r.options.limit_damping;
    }
    if (k < 0 || c < 0) fail(r, e, k < 0 ? "stiffness" : "damping", "must not be negative");
    if (k != 0 || c != 0) {
      dynamics::JointSpring s;
      s.coordinate = 0;
      s.stiffness = k;
      s.damping = c;
      s.rest = number(r, e, "springref", 0) * angleUnit(r);
      seg.springs.push_back(s);
    }
    return;
  }
  if (k != 0) fail(r, e, "stiffness", "non-zero values are supported for hinges only");
  if (c != 0) fail(r, e, "damping", "non-zero values are supported for hinges only");
  if (j.type == "ball") {
    seg.joint = dynamics::JointType::Ball;
    seg.X_PF.linear() = X_PB0.linear();
    seg.X_PF.translation() = X_PB0 * pos;
    seg.X_BM.linear().setIdentity();
    seg.X_BM.translation() = pos;
    if (has_limits) {
      // MuJoCo limits the ball's total rotation angle θ ≤ range[1] (range[0] unused, 0).
      // fetalsim limits the swing (angle between F's and M's z axes) and the twist about z
      // separately; with both bounds set to θ the allowed set contains MuJoCo's (swing ≤ θ and
      // |twist| ≤ θ whenever the total angle is ≤ θ) and agrees with it for pure swing and
      // pure twist, but admits combined swing and twist up to about 2θ in total.
      const double theta = std::max(range[0], range[1]) * angleUnit(r);
      if (!(theta > 0 && theta < M_PI)) fail(r, e, "range", "a ball limit needs 0 < range[1] < 180 degrees");
      seg.limits.enabled = true;
      seg.limits.max_swing = theta;
      seg.limits.min_twist = -theta;
      seg.limits.max_twist = theta;
      seg.limits.stiffness = r.options.limit_stiffness;
      seg.limits.damping = r.options.limit_damping;
    }
    return;
  }
  // free: the body's pose in ground is the joint position (MuJoCo ignores the joint's pos).
  if (!top_level) fail(r, e, "type", "a free joint is allowed in top-level bodies only");
  if (has_limits) fail(r, e, "range", "a free joint cannot be limited");
  seg.joint = dynamics::JointType::Free;
  seg.X_PF.setIdentity();
  seg.X_BM.setIdentity();
  const Eigen::AngleAxisd aa(X_PB0.linear());
  seg.initial_rotation = aa.angle() * aa.axis();
  seg.initial_translation = X_PB0.translation();
}

/// Two hinges in one body: MuJoCo turns the body about the first axis a1, then about the second
/// a2 (both in the body frame, so a2 moves with the first rotation), through the joint point.
/// That is Simbody's universal joint (about F's x, then the new y) when a1 ⟂ a2 and both pass
/// through one point: with R_U = [a1, a2, a1 × a2], X_PF = (R_PB0·R_U·R_x(−ref1), X_PB0·p) and
/// X_BM = (R_U·R_y(ref2), p), so that the two angles equal MuJoCo's two qpos.
void readUniversal(Reader& r, const JointRead& j1, const JointRead& j2, dynamics::Segment& seg,
                   const Eigen::Isometry3d& X_PB0) {
  dynamics::Segment h[2];
  readJoint(r, j1, h[0], X_PB0, false);
  readJoint(r, j2, h[1], X_PB0, false);
  const Vec3 a1 = h[0].X_BM.linear() * Vec3::UnitZ(), a2 = h[1].X_BM.linear() * Vec3::UnitZ();
  const Vec3 p = h[0].X_BM.translation();
  if ((h[1].X_BM.translation() - p).norm() > 1e-12)
    fail(r, j2.element, "pos", "two hinges in one body must pass through one point (a universal joint)");
  if (std::abs(a1.dot(a2)) > 1e-9)
    fail(r, j2.element, "axis", "two hinges in one body must be perpendicular (a universal joint)");
  Mat3 R_U;
  R_U << a1, a2, a1.cross(a2);
  const double ref1 = h[0].initial_angles[0], ref2 = h[1].initial_angles[0];
  seg.joint = dynamics::JointType::Universal;
  seg.X_PF.linear() = X_PB0.linear() * R_U * Eigen::AngleAxisd(-ref1, Vec3::UnitX()).toRotationMatrix();
  seg.X_PF.translation() = X_PB0 * p;
  seg.X_BM.linear() = R_U * Eigen::AngleAxisd(ref2, Vec3::UnitY()).toRotationMatrix();
  seg.X_BM.translation() = p;
  seg.initial_angles = Eigen::Vector2d(ref1, ref2);
  // Limits: one flag for both coordinates; an unlimited hinge gets an infinite range.
  if (h[0].limits.enabled || h[1].limits.enabled) {
    seg.limits.enabled = true;
    seg.limits.stiffness = r.options.limit_stiffness;
    seg.limits.damping = r.options.limit_damping;
    for (int k = 0; k < 2; ++k) {
      const double inf = std::numeric_limits<double>::infinity();
      seg.limits.lower[k] = h[k].limits.enabled ? h[k].limits.lower[0] : -inf;
      seg.limits.upper[k] = h[k].limits.enabled ? h[k].limits.upper[0] : inf;
    }
  }
  for (int k = 0; k < 2; ++k)
    for (dynamics::JointSpring s : h[k].springs) {
      s.coordinate = k;
      seg.springs.push_back(s);
    }
}

void readBody(Reader& r, const XMLElement* e, int parent) {
  checkAttributes(r, e, {"name", "pos", "quat", "euler", "axisangle", "xyaxes", "zaxis"});
  unique(r, e, r.body_names, "body");
  const int index = static_cast<int>(r.desc.body.segments.size());
  r.desc.body.segments.emplace_back();
  {
    dynamics::Segment& seg = r.desc.body.segments.back();
    seg.name = e->Attribute("name") ? e->Attribute("name") : "body" + std::to_string(index);
    seg.parent = parent;
  }
  const Eigen::Isometry3d X_PB0 = frame(r, e);

  // Children: joints first (they define the segment's mobilizer), then the rest in order.
  std::vector<JointRead> joints;
  const XMLElement* inertial = nullptr;
  std::vector<MjcfGeom> geoms;
  std::vector<MassProperties> parts;
  std::vector<const XMLElement*> bodies;
  for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
    const std::string n = c->Name();
    if (n == "joint") {
      checkAttributes(r, c, kJointAttrs);
      unique(r, c, r.joint_names, "joint");
      const std::string type = text(r, c, "type", "hinge");
      if (type != "hinge" && type != "ball" && type != "free")
        fail(r, c, "type", "'" + excerpt(type) + "' joints are not supported (hinge, ball, free)");
      joints.push_back({c, type});
    } else if (n == "freejoint") {
      checkAttributes(r, c, {"name"}, {"group"});
      unique(r, c, r.joint_names, "joint");
      joints.push_back({c, "free"});
    } else if (n == "inertial") {
      if (inertial) fail(r, c, "", "a body has at most one <inertial>");
      inertial = c;
    } else if (n == "geom") {
      MassProperties part;
      geoms.push_back(readGeom(r, c, index, &part));
      parts.push_back(part);
    } else if (n == "site") {
      readSite(r, c, index);
    } else if (n == "body") {
      bodies.push_back(c);
    } else if (n == "camera" || n == "light") {
      // visual only
    } else {
      fail(r, c, "", "element <" + excerpt(n) + "> in <body> is not supported");
    }
  }
  const std::string body_name = r.desc.body.segments[static_cast<std::size_t>(index)].name;
  if (joints.size() > 2 || (joints.size() == 2 && (joints[0].type != "hinge" || joints[1].type != "hinge")))
    fail(r, joints[1].element, "",
         "more than one joint in a body is supported only as two hinges (a universal joint; body '" +
             excerpt(body_name) + "')");

  dynamics::Segment& seg = r.desc.body.segments[static_cast<std::size_t>(index)];
  if (joints.empty()) {
    seg.joint = dynamics::JointType::Weld;
    seg.X_PF = X_PB0;
    seg.X_BM.setIdentity();
  } else if (joints.size() == 1) {
    readJoint(r, joints[0], seg, X_PB0, parent < 0);
    r.joint_segments.push_back(index);
  } else {
    readUniversal(r, joints[0], joints[1], seg, X_PB0);
    r.joint_segments.push_back(index);
  }

  // Mass properties (compiler/inertiafromgeom: auto = geoms only without <inertial>).
  MassProperties mp;
  const bool use_geoms = r.inertia_from_geom == Reader::FromGeom::True ||
                         (r.inertia_from_geom == Reader::FromGeom::Auto && !inertial);
  if (inertial) mp = readInertial(r, inertial);  // checked even when the geoms replace it
  if (use_geoms) {
    mp = combine(parts);
    if (!(mp.mass > 0)) fail(r, e, "", "no mass: the body has neither an <inertial> nor geoms with mass");
    checkInertia(r, e, "", mp.inertia);
  } else if (!inertial) {
    fail(r, e, "", "no <inertial> and compiler inertiafromgeom=\"false\"");
  }
  seg.mass = mp.mass;
  seg.com = mp.com;
  seg.inertia = mp.inertia;
  for (auto& g : geoms) r.geoms.push_back(g);

  for (const XMLElement* b : bodies) readBody(r, b, index);
}

void readWorldbody(Reader& r, const XMLElement* e) {
  checkAttributes(r, e, {});
  for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
    const std::string n = c->Name();
    if (n == "body") {
      readBody(r, c, -1);
    } else if (n == "geom") {
      MassProperties unused;
      r.geoms.push_back(readGeom(r, c, -1, &unused));
    } else if (n == "site") {
      readSite(r, c, -1);
    } else if (n == "joint" || n == "freejoint") {
      fail(r, c, "", "joints in <worldbody> are not supported");
    } else if (n == "camera" || n == "light") {
      // visual only
    } else {
      fail(r, c, "", "element <" + excerpt(n) + "> in <worldbody> is not supported");
    }
  }
}

void readCompiler(Reader& r, const XMLElement* e) {
  checkAttributes(r, e, {"angle", "eulerseq", "meshdir", "autolimits", "inertiafromgeom"},
                  {"texturedir", "discardvisual", "strippath"});
  const std::string angle = text(r, e, "angle", "degree");
  if (angle == "degree")
    r.degree = true;
  else if (angle == "radian")
    r.degree = false;
  else
    fail(r, e, "angle", "expects degree or radian, got '" + excerpt(angle) + "'");
  r.eulerseq = text(r, e, "eulerseq", "xyz");
  if (r.eulerseq.size() != 3 || r.eulerseq.find_first_not_of("xyzXYZ") != std::string::npos)
    fail(r, e, "eulerseq", "expects three of x, y, z, X, Y, Z, got '" + excerpt(r.eulerseq) + "'");
  r.autolimits = flag(r, e, "autolimits", r.autolimits);
  r.meshdir = text(r, e, "meshdir", "");
  const std::string ifg = text(r, e, "inertiafromgeom", "auto");
  if (ifg == "auto")
    r.inertia_from_geom = Reader::FromGeom::Auto;
  else if (ifg == "true")
    r.inertia_from_geom = Reader::FromGeom::True;
  else if (ifg == "false")
    r.inertia_from_geom = Reader::FromGeom::False;
  else
    fail(r, e, "inertiafromgeom", "expects true, false or auto, got '" + excerpt(ifg) + "'");
  for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement())
    fail(r, c, "", "element <" + excerpt(c->Name()) + "> in <compiler> is not supported");
}

void readOption(Reader& r, const XMLElement* e) {
  // timestep and the integrator are MuJoCo's: fetalsim's solver settings are scenario keys.
  checkAttributes(r, e, {"gravity", "density", "viscosity", "wind"},
                  {"timestep", "integrator", "iterations", "tolerance", "solver", "cone", "jacobian",
                   "impratio", "noslip_iterations", "noslip_tolerance", "mpr_iterations", "mpr_tolerance",
                   "magnetic", "collision", "o_margin", "o_solref", "o_solimp"});
  r.desc.body.gravity = vec3(r, e, "gravity", Vec3(0, 0, -9.81));
  for (const char* k : {"density", "viscosity"})
    if (number(r, e, k, 0) != 0) fail(r, e, k, "fluid forces are not supported (must be 0)");
  if (vec3(r, e, "wind", Vec3::Zero()).norm() != 0)
    fail(r, e, "wind", "fluid forces are not supported (must be 0)");
  for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
    if (std::string(c->Name()) != "flag")
      fail(r, c, "", "element <" + excerpt(c->Name()) + "> in <option> is not supported");
    // fetalsim has no geom-geom contact and no constraint solver: contact, constraint and
    // energy flags do not change what is read.
    checkAttributes(r, c, {},
                    {"contact", "constraint", "energy", "warmstart", "filterparent", "frictionloss", "limit",
                     "equality", "actuation", "refsafe", "sensor", "midphase", "clampctrl"});
    for (const char* k : {"gravity", "passive"})
      if (c->Attribute(k)) fail(r, c, k, "not supported");
  }
}

void readDefault(Reader& r, const XMLElement* e) {
  // MuJoCo names the top-level default class "main"; saying so is allowed.
  if (const char* c = e->Attribute("class"))
    if (std::strcmp(c, "main"))
      fail(r, e, "class", "default classes are not supported (only the top-level <default>)");
  checkAttributes(r, e, {"class"});
  for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
    const std::string n = c->Name();
    if (n == "default")
      fail(r, c, "", "nested default classes are not supported (only the top-level <default>)");
    if (n == "joint")
      checkAttributes(r, c, kJointAttrs);
    else if (n == "geom")
      checkAttributes(r, c, kGeomAttrs);
    else if (n == "site")
      checkAttributes(r, c, kSiteAttrs);
    else
      fail(r, c, "", "defaults for <" + excerpt(n) + "> are not supported (joint, geom, site)");
    if (c->Attribute("name")) fail(r, c, "name", "a default cannot carry a name");
    if (r.defaults.count(n)) fail(r, c, "", "a second default <" + excerpt(n) + ">");
    r.defaults[n] = c;
  }
}

/// A mesh asset: the file (relative to meshdir, itself relative to the MJCF file's folder, as
/// MuJoCo resolves it) read by contact::loadMesh, scaled, and checked closed.
void readMeshAsset(Reader& r, const XMLElement* e) {
  checkAttributes(r, e, {"name", "file", "scale"});
  const char* file = e->Attribute("file");
  if (!file) fail(r, e, "file", "required (inline vertex and face data are not supported)");
  namespace fs = std::filesystem;
  fs::path path(file);
  if (path.is_relative()) {
    fs::path dir(r.meshdir);
    if (dir.is_relative()) dir = fs::path(r.base_dir) / dir;
    path = dir / path;
  }
  const std::string name = e->Attribute("name") ? e->Attribute("name") : fs::path(file).stem().string();
  if (r.meshes.count(name)) fail(r, e, "name", "duplicate mesh name '" + excerpt(name) + "'");
  contact::SkinMesh mesh;
  {
    // A regular file of at most kMaxModelBytes (not a directory, device or pipe named x.obj).
    std::error_code ec;
    const fs::path p = path.lexically_normal();
    const auto st = fs::status(p, ec);
    if (!ec && fs::exists(st)) {
      if (!fs::is_regular_file(st)) fail(r, e, "file", "'" + excerpt(p.string()) + "' is not a regular file");
      const auto size = fs::file_size(p, ec);
      if (!ec && size > kMaxModelBytes)
        fail(r, e, "file", "'" + excerpt(p.string()) + "' is larger than the limit of " + std::to_string(kMaxModelBytes) + " bytes");
    }
  }
  try {
    recordInputFile(path.lexically_normal().string());
    mesh = contact::loadMesh(path.lexically_normal().string());
  } catch (const contact::MeshError& ex) {
    fail(r, e, "file", ex.what());
  }
  const Vec3 scale = vec3(r, e, "scale", Vec3::Ones());
  if (!(scale.minCoeff() > 0)) fail(r, e, "scale", "must be positive");
  if (scale != Vec3::Ones()) {
    for (auto& v : mesh.vertices) v = v.cwiseProduct(scale);
    mesh.computeFaces();
  }
  const std::string problem = contact::closedMeshProblem(mesh);
  if (!problem.empty())
    fail(r, e, "file", "the mesh is not a closed, consistently oriented surface: " + problem);
  r.meshes[name] = std::move(mesh);
}

void readAsset(Reader& r, const XMLElement* e) {
  checkAttributes(r, e, {});
  for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
    const std::string n = c->Name();
    if (n == "texture" || n == "material") continue;  // visual only
    if (n == "mesh") {
      readMeshAsset(r, c);
      continue;
    }
    fail(r, c, "", "element <" + excerpt(n) + "> in <asset> is not supported");
  }
}

/// The keyframe's qpos and qvel onto the segments' initial joint positions and speeds.
void readKeyframes(Reader& r, const std::vector<const XMLElement*>& keys) {
  const XMLElement* key = nullptr;
  for (const XMLElement* k : keys) {
    checkAttributes(r, k, {"name", "time", "qpos", "qvel"});
    if (number(r, k, "time", 0) != 0) fail(r, k, "time", "a keyframe time other than 0 is not supported");
    const char* n = k->Attribute("name");
    if (!key && (r.options.keyframe.empty() || (n && r.options.keyframe == n))) key = k;
  }
  if (!r.options.keyframe.empty() && !key)
    throw InputError(excerpt(r.file) + ": keyframe '" + excerpt(r.options.keyframe) + "' not found (no <key name=\"" +
                     excerpt(r.options.keyframe) + "\">)");
  if (!key) return;
  auto& segs = r.desc.body.segments;
  std::size_t nq = 0, nv = 0;
  for (int s : r.joint_segments) {
    const auto j = segs[static_cast<std::size_t>(s)].joint;
    nq += j == dynamics::JointType::Pin         ? 1
          : j == dynamics::JointType::Universal ? 2
          : j == dynamics::JointType::Ball      ? 4
                                                : 7;
    nv += j == dynamics::JointType::Pin         ? 1
          : j == dynamics::JointType::Universal ? 2
          : j == dynamics::JointType::Ball      ? 3
                                                : 6;
  }
  const auto qpos = numbers(r, key, "qpos", nq, nq);
  const auto qvel = numbers(r, key, "qvel", nv, nv);
  std::size_t iq = 0, iv = 0;
  for (int s : r.joint_segments) {
    dynamics::Segment& seg = segs[static_cast<std::size_t>(s)];
    Quat q = Quat::Identity();
    const auto quatAt = [&](std::size_t i) {
      Quat out(qpos[i], qpos[i + 1], qpos[i + 2], qpos[i + 3]);
      if (out.norm() < 1e-14) fail(r, key, "qpos", "zero quaternion for joint of body '" + excerpt(seg.name) + "'");
      return out.normalized();
    };
    switch (seg.joint) {
      case dynamics::JointType::Pin:
        if (!qpos.empty()) seg.initial_angles[0] = qpos[iq];
        if (!qvel.empty()) seg.initial_speeds[0] = qvel[iv];
        iq += 1, iv += 1;
        break;
      case dynamics::JointType::Universal:  // two hinges: angles and rates in order
        if (!qpos.empty()) seg.initial_angles = Eigen::Vector2d(qpos[iq], qpos[iq + 1]);
        if (!qvel.empty()) seg.initial_speeds.head<2>() = Eigen::Vector2d(qvel[iv], qvel[iv + 1]);
        iq += 2, iv += 2;
        break;
      case dynamics::JointType::Ball: {
        if (!qpos.empty()) {
          q = quatAt(iq);
          const Eigen::AngleAxisd aa(q);
          seg.initial_rotation = aa.angle() * aa.axis();
        }
        // MuJoCo's ball qvel is the angular velocity in the child (M) frame; Simbody's u is in F.
        if (!qvel.empty())
          seg.initial_speeds.head<3>() = q.toRotationMatrix() * Vec3(qvel[iv], qvel[iv + 1], qvel[iv + 2]);
        iq += 4, iv += 3;
        break;
      }
      case dynamics::JointType::Free: {
        if (!qpos.empty()) {
          seg.initial_translation = Vec3(qpos[iq], qpos[iq + 1], qpos[iq + 2]);
          q = quatAt(iq + 3);
          const Eigen::AngleAxisd aa(q);
          seg.initial_rotation = aa.angle() * aa.axis();
        } else {
          q = Quat(Eigen::AngleAxisd(seg.initial_rotation.norm(), seg.initial_rotation.norm() > 0
                                                                      ? seg.initial_rotation.normalized()
                                                                      : Vec3::UnitZ()));
        }
        // MuJoCo: linear velocity in ground, angular velocity in the body. Simbody: (w, v) in F = ground.
        if (!qvel.empty()) {
          seg.initial_speeds.head<3>() =
              q.toRotationMatrix() * Vec3(qvel[iv + 3], qvel[iv + 4], qvel[iv + 5]);
          seg.initial_speeds.segment<3>(3) = Vec3(qvel[iv], qvel[iv + 1], qvel[iv + 2]);
        }
        iq += 7, iv += 6;
        break;
      }
      default:
        break;
    }
  }
}

ModelDescription readDocument(Reader& r, tinyxml2::XMLDocument& doc) {
  if (doc.Error()) {
    std::ostringstream s;
    s << excerpt(r.file) << ":" << doc.ErrorLineNum() << ": malformed XML: " << doc.ErrorName();
    // tinyxml2's ErrorStr repeats the name and the line; keep only its detail after them.
    const std::string detail = doc.ErrorStr() ? doc.ErrorStr() : "";
    const std::size_t at = detail.find("Line number=");
    const std::size_t colon = at == std::string::npos ? at : detail.find(": ", at);
    if (colon != std::string::npos) s << " (" << excerpt(detail.substr(colon + 2)) << ")";
    throw InputError(s.str());
  }
  const XMLElement* root = doc.RootElement();
  if (!root || std::string(root->Name()) != "mujoco")
    throw InputError(excerpt(r.file) + ": the root element must be <mujoco>" +
                     (root ? std::string(", not <") + excerpt(root->Name()) + ">" : std::string()));
  checkAttributes(r, root, {"model"});
  r.desc.name = root->Attribute("model") ? root->Attribute("model") : "MuJoCo Model";
  r.desc.origin = r.file;
  r.desc.body.gravity = Vec3(0, 0, -9.81);

  // Settings first (compiler angle units, defaults), then the trees, then the keyframes.
  std::vector<const XMLElement*> worldbodies, keys, assets;
  for (const XMLElement* c = root->FirstChildElement(); c; c = c->NextSiblingElement()) {
    const std::string n = c->Name();
    if (n == "compiler")
      readCompiler(r, c);
    else if (n == "option")
      readOption(r, c);
    else if (n == "default")
      readDefault(r, c);
    else if (n == "asset")
      assets.push_back(c);
    else if (n == "worldbody")
      worldbodies.push_back(c);
    else if (n == "keyframe") {
      checkAttributes(r, c, {});
      for (const XMLElement* k = c->FirstChildElement(); k; k = k->NextSiblingElement()) {
        if (std::string(k->Name()) != "key")
          fail(r, k, "", "element <" + excerpt(k->Name()) + "> in <keyframe> is not supported");
        unique(r, k, r.key_names, "key");
        keys.push_back(k);
      }
    } else if (n == "size" || n == "visual" || n == "statistic") {
      // memory sizes and visualisation: nothing to read
    } else {
      fail(r, c, "", "element <" + excerpt(n) + "> is not supported");
    }
  }
  if (worldbodies.empty()) throw InputError(excerpt(r.file) + ": no <worldbody>");
  for (const XMLElement* a : assets) readAsset(r, a);
  for (const XMLElement* w : worldbodies) readWorldbody(r, w);
  readKeyframes(r, keys);
  try {
    dynamics::checkBodyDescription(r.desc.body);
  } catch (const std::invalid_argument& e) {
    throw InputError(excerpt(r.file) + ": " + e.what());
  }
  buildSkins(r.geoms, r.options, r.desc);
  return std::move(r.desc);
}

}  // namespace

void buildSkins(const std::vector<MjcfGeom>& geoms, const MjcfOptions& o, ModelDescription& md) {
  std::map<int, contact::SkinMesh> by_segment;
  std::vector<int> order;
  for (const MjcfGeom& g : geoms) {
    if (g.segment < 0) continue;  // worldbody geoms: ground has no skin
    const std::string region = g.name.empty() ? "skin" : g.name;
    contact::SkinMesh m;
    const Eigen::Vector3d& z = g.size;
    switch (g.type) {
      case MjcfGeom::Type::Sphere: m = contact::ellipsoidSkin(z[0], z[0], z[0], o.skin_around, o.skin_along, region); break;
      case MjcfGeom::Type::Ellipsoid: m = contact::ellipsoidSkin(z[0], z[1], z[2], o.skin_around, o.skin_along, region); break;
      case MjcfGeom::Type::Capsule:
        m = contact::capsuleSkin(z[0], 2 * z[1], o.skin_around, o.skin_along, o.skin_cap_rings, region);
        break;
      case MjcfGeom::Type::Cylinder:
        m = contact::closedCylinderSkin(z[0], 2 * z[1], o.skin_around, o.skin_along, o.skin_cap_rings, region);
        break;
      case MjcfGeom::Type::Box: m = contact::boxSkin(z[0], z[1], z[2], o.skin_box_divisions, region); break;
      case MjcfGeom::Type::Mesh:
        m = g.mesh;
        m.regions = {region};
        m.face_region.assign(m.triangles.size(), 0);
        break;
      case MjcfGeom::Type::Plane: continue;
    }
    contact::transformMesh(m, g.X_BG.linear(), g.X_BG.translation());
    // Merge into the segment's skin: vertices and triangles appended, regions by name.
    contact::SkinMesh& skin = by_segment[g.segment];
    if (skin.triangles.empty() && skin.vertices.empty()) order.push_back(g.segment);
    const int v0 = static_cast<int>(skin.vertices.size());
    skin.vertices.insert(skin.vertices.end(), m.vertices.begin(), m.vertices.end());
    auto rit = std::find(skin.regions.begin(), skin.regions.end(), region);
    const int ri = static_cast<int>(rit - skin.regions.begin());
    if (rit == skin.regions.end()) skin.regions.push_back(region);
    for (const Eigen::Vector3i& t : m.triangles) {
      skin.triangles.emplace_back(t[0] + v0, t[1] + v0, t[2] + v0);
      skin.face_region.push_back(ri);
    }
  }
  for (int seg : order) {
    SkinDesc sk;
    sk.segment = seg;
    sk.mesh = std::move(by_segment[seg]);
    sk.mesh.computeFaces();
    md.skins.push_back(std::move(sk));
  }
}

ModelDescription readMjcfString(const std::string& xml, const std::string& origin, const MjcfOptions& options,
                                std::vector<MjcfGeom>* geoms) {
  if (xml.size() > kMaxModelBytes)
    throw InputError(excerpt(origin) + ": the model file is larger than the limit of " + std::to_string(kMaxModelBytes) +
                     " bytes");
  Reader r;
  r.file = origin;
  r.base_dir = std::filesystem::path(origin).parent_path().string();
  r.options = options;
  tinyxml2::XMLDocument doc;
  doc.Parse(xml.c_str(), xml.size());
  ModelDescription d = readDocument(r, doc);
  if (geoms) *geoms = std::move(r.geoms);
  return d;
}

ModelDescription readMjcf(const std::string& path, const MjcfOptions& options, std::vector<MjcfGeom>* geoms) {
  Reader r;
  r.file = path;
  r.base_dir = std::filesystem::path(path).parent_path().string();
  r.options = options;
  // Read here, not by tinyxml2's LoadFile: a directory, a file too large and an unreadable file
  // are refused with an InputError naming them.
  const std::string xml = readInputFile(path, kMaxModelBytes, "model file");
  tinyxml2::XMLDocument doc;
  recordInputFile(path);
  doc.Parse(xml.c_str(), xml.size());
  ModelDescription d = readDocument(r, doc);
  if (geoms) *geoms = std::move(r.geoms);
  return d;
}

ModelDescription readMjcf(const std::string& path, const std::string& keyframe) {
  MjcfOptions o;
  o.keyframe = keyframe;
  return readMjcf(path, o, nullptr);
}

}  // namespace fetalsim::scenarios
