#include "scenarios/model_file.h"

#include "scenarios/input_files.h"

#include <algorithm>
#include <cctype>
#include <cfloat>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <toml++/toml.h>

#include "contact/mass_properties.h"
#include "contact/mesh_io.h"
#include "contact/shapes.h"
#include "contact/tactile_placement.h"
#include "scenarios/input_limits.h"
#include "scenarios/mjcf_reader.h"
#include "scenarios/scenario.h"

namespace fetalsim::scenarios {

namespace {

namespace fs = std::filesystem;
constexpr double kDeg = M_PI / 180.0;

// ---------------------------------------------------------------------------------------------
// Reading TOML with messages that name the file, line, table and key.

std::string placeOf(const toml::node* n, const std::string& fallback) {
  if (n && n->source().path && n->source().begin.line > 0)
    return excerpt(*n->source().path) + ":" + std::to_string(n->source().begin.line);
  return excerpt(fallback);
}

// One table of the model file being read: values are taken by key, and finish() rejects the
// keys that were not taken.
class Entry {
 public:
  Entry(const toml::table& t, std::string origin, std::string where)
      : t_(t), origin_(std::move(origin)), where_(std::move(where)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    const toml::node* n = key.empty() ? nullptr : t_.get(key);
    const std::string place = placeOf(n ? n : &t_, origin_);
    throw InputError(place + ": " + where_ + (key.empty() ? "" : ": key '" + excerpt(key) + "'") + " " + what);
  }
  const std::string& where() const { return where_; }
  /// "file:line: table" of this table, for messages about it as a whole.
  std::string here() const { return placeOf(&t_, origin_) + ": " + where_; }
  const std::string& origin() const { return origin_; }

  bool has(const std::string& key) const { return t_.get(key) != nullptr; }
  const toml::node* node(const std::string& key) {
    used_.insert(key);
    return t_.get(key);
  }

  double number(const std::string& key, double def, double lo, double hi, bool open_lo = false,
                const std::string& unit = "") {
    const toml::node* n = node(key);
    if (!n) return def;
    return numberOf(*n, key, lo, hi, open_lo, unit);
  }
  double required(const std::string& key, double lo, double hi, bool open_lo = false, const std::string& unit = "") {
    if (!has(key)) fail(key, "is required");
    return number(key, 0, lo, hi, open_lo, unit);
  }
  double numberOf(const toml::node& n, const std::string& key, double lo, double hi, bool open_lo,
                  const std::string& unit = "") const {
    double x;
    if (auto i = n.as_integer())
      x = static_cast<double>(i->get());
    else if (auto f = n.as_floating_point())
      x = f->get();
    else
      fail(key, "must be a number");
    const bool lo_ok = open_lo ? x > lo : x >= lo;
    // Subnormal numbers (nonzero, below DBL_MIN in magnitude) pass most ranges and then break
    // the arithmetic (a radius of 1e-320 has no area): refused like a value out of range.
    const bool subnormal = x != 0 && std::fabs(x) < DBL_MIN;
    if (!std::isfinite(x) || !lo_ok || x > hi || subnormal) {
      std::ostringstream os;
      os << "= " << x << " is out of range: must be in " << (open_lo ? "(" : "[") << lo << ", " << hi << "]";
      if (!unit.empty()) os << " " << unit;
      if (subnormal) os << ", and 0 or at least 2.2e-308 in magnitude (not subnormal)";
      fail(key, os.str());
    }
    return x;
  }
  long integer(const std::string& key, long def, long lo, long hi) {
    const toml::node* n = node(key);
    if (!n) return def;
    auto i = n->as_integer();
    if (!i) fail(key, "must be an integer");
    if (i->get() < lo || i->get() > hi)
      fail(key, "= " + std::to_string(i->get()) + " is out of range: must be in [" + std::to_string(lo) + ", " +
                    std::to_string(hi) + "]");
    return static_cast<long>(i->get());
  }
  bool flag(const std::string& key, bool def) {
    const toml::node* n = node(key);
    if (!n) return def;
    auto b = n->as_boolean();
    if (!b) fail(key, "must be true or false");
    return b->get();
  }
  std::string text(const std::string& key, const std::string& def, const std::vector<std::string>& choices = {}) {
    const toml::node* n = node(key);
    if (!n) return def;
    auto s = n->as_string();
    if (!s) fail(key, "must be a string");
    const std::string v = s->get();
    if (!choices.empty()) {
      for (const auto& c : choices)
        if (c == v) return v;
      std::string list;
      for (const auto& c : choices) list += (list.empty() ? "\"" : ", \"") + c + "\"";
      fail(key, "= \"" + excerpt(v) + "\" must be one of " + list);
    }
    return v;
  }
  std::string requiredText(const std::string& key, const std::vector<std::string>& choices = {}) {
    if (!has(key)) fail(key, "is required");
    return text(key, "", choices);
  }
  /// A list of strings.
  std::vector<std::string> texts(const std::string& key) {
    const toml::node* nd = node(key);
    if (!nd) return {};
    const toml::array* a = nd->as_array();
    if (!a) fail(key, "must be a list of names");
    std::vector<std::string> v;
    for (const auto& x : *a) {
      const auto* str = x.as_string();
      if (!str) fail(key, "must be a list of names");
      v.push_back(str->get());
    }
    return v;
  }
  /// A list of n numbers (n = 0: any length).
  std::vector<double> numbers(const std::string& key, std::size_t n, double lo = -1e300, double hi = 1e300) {
    const toml::node* nd = node(key);
    if (!nd) return {};
    return numbersOf(*nd, key, n, lo, hi);
  }
  std::vector<double> numbersOf(const toml::node& nd, const std::string& key, std::size_t n, double lo,
                                double hi) const {
    const toml::array* a = nd.as_array();
    if (!a || (n > 0 && a->size() != n))
      fail(key, n > 0 ? "must be a list of " + std::to_string(n) + " numbers" : "must be a list of numbers");
    std::vector<double> v;
    for (const auto& e : *a) v.push_back(numberOf(e, key, lo, hi, false));
    return v;
  }
  Eigen::Vector3d vec3(const std::string& key, const Eigen::Vector3d& def = Eigen::Vector3d::Zero()) {
    if (!has(key)) return def;
    const auto v = numbers(key, 3);
    return {v[0], v[1], v[2]};
  }
  const toml::table* table(const std::string& key) {
    const toml::node* n = node(key);
    if (!n) return nullptr;
    if (!n->as_table()) fail(key, "must be a table");
    return n->as_table();
  }
  const toml::array* tables(const std::string& key) {
    const toml::node* n = node(key);
    if (!n) return nullptr;
    const toml::array* a = n->as_array();
    if (!a || !a->is_array_of_tables()) fail(key, "must be an array of tables ([[" + key + "]])");
    return a;
  }
  Entry sub(const toml::table& t, const std::string& where) const { return Entry(t, origin_, where); }

  void finish() const {
    for (const auto& [k, n] : t_) {
      const std::string key(k.str());
      if (!used_.count(key)) {
        const std::string place = placeOf(&n, origin_);
        throw InputError(place + ": " + where_ + ": key '" + excerpt(key) + "' is unknown (README.md, \"Model files\", lists the keys)");
      }
    }
  }

 private:
  const toml::table& t_;
  std::string origin_, where_;
  std::set<std::string> used_;
};

// ---------------------------------------------------------------------------------------------
// extends: read the base and lay the file over it.

// TOML text of a model: at most kMaxModelBytes and kMaxTomlNesting deep (checked before toml++
// parses it: it recurses per level), parse errors as InputErrors naming file, line and column.
toml::table parseModelToml(const std::string& text, const std::string& origin) {
  if (text.size() > kMaxModelBytes)
    throw InputError(excerpt(origin) + ": the model file is larger than the limit of " + std::to_string(kMaxModelBytes) +
                     " bytes");
  checkTomlNesting(text, origin);
  try {
    return toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << excerpt(origin) << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": malformed TOML: " << excerpt(e.description());
    throw InputError(os.str());
  }
}

toml::table parseFile(const std::string& path) {
  recordInputFile(path);
  return parseModelToml(readInputFile(path, kMaxModelBytes, "model file"), path);
}

std::string keyOfEntry(const toml::table& t, const std::string& array) {
  const char* key = array == "skin" ? "segment" : "name";
  if (auto s = t.get_as<std::string>(key)) return s->get();
  return "";
}

void overlay(toml::table& base, toml::table& over) {
  for (auto&& [k, v] : over) {
    toml::node* b = base.get(k.str());
    if (b && b->is_table() && v.is_table()) {
      overlay(*b->as_table(), *v.as_table());
      continue;
    }
    if (b && b->is_array_of_tables() && v.is_array_of_tables()) {
      toml::array& ba = *b->as_array();
      for (auto&& e : *v.as_array()) {
        toml::table& et = *e.as_table();
        const std::string name = keyOfEntry(et, std::string(k.str()));
        toml::table* match = nullptr;
        if (!name.empty())
          for (auto&& be : ba)
            if (keyOfEntry(*be.as_table(), std::string(k.str())) == name) match = be.as_table();
        if (match)
          overlay(*match, et);
        else
          ba.push_back(std::move(et));
      }
      continue;
    }
    base.insert_or_assign(k, std::move(v));
  }
}

// Most triangles of a generated skin (the one-joint model's has 1104).
constexpr double kMaxSkinFaces = 1e6;

// Longest chain of `extends` (a file, its base, the base's base, ...).
constexpr std::size_t kMaxExtends = 32;

toml::table loadWithBases(const std::string& path, std::vector<std::string>& chain) {
  const std::string canon = fs::weakly_canonical(fs::path(path)).string();
  for (const auto& c : chain)
    if (c == canon) throw InputError(excerpt(path) + ": 'extends' forms a loop");
  if (chain.size() >= kMaxExtends)
    throw InputError(excerpt(path) + ": 'extends' chains more than " + std::to_string(kMaxExtends) + " files");
  chain.push_back(canon);
  toml::table t = parseFile(path);
  const toml::node* ext = t.get("extends");
  const toml::node* inc = t.get("include");
  if (!ext && !inc) return t;
  toml::table base;
  if (ext) {
    auto s = ext->as_string();
    if (!s) throw InputError(placeOf(ext, path) + ": key 'extends' must be a file name");
    if (s->get().empty()) throw InputError(placeOf(ext, path) + ": key 'extends' must be a file name, not empty");
    const std::string base_path = (fs::path(path).parent_path() / s->get()).string();
    base = loadWithBases(base_path, chain);
    t.erase("extends");
  }
  if (inc) {
    // include = ["a.toml", ...]: laid over the base in order, before this file itself (a
    // muscle table, a circuit, a preset's overrides; each may extend or include others).
    const toml::array* files = inc->as_array();
    if (!files) throw InputError(placeOf(inc, path) + ": key 'include' must be a list of file names");
    std::vector<std::string> paths;
    for (const auto& f : *files) {
      const auto* fs_name = f.as_string();
      if (!fs_name || fs_name->get().empty())
        throw InputError(placeOf(inc, path) + ": key 'include' must be a list of file names, not empty");
      paths.push_back((fs::path(path).parent_path() / fs_name->get()).string());
    }
    t.erase("include");
    for (const auto& p : paths) {
      std::vector<std::string> sub = chain;  // a file may be included by two branches, not by itself
      toml::table part = loadWithBases(p, sub);
      overlay(base, part);
    }
  }
  overlay(base, t);
  return base;
}

// ---------------------------------------------------------------------------------------------
// Pieces of the description.

// A rotation as exactly one of: quat = [w, x, y, z] (normalised), axis_angle_deg = [x, y, z,
// angle], rotation_vector = [x, y, z] (rad), euler_xyz_deg = [a, b, c] (about x, then the new
// y, then the new z).
Eigen::Quaterniond rotationOf(Entry& e) {
  const char* keys[] = {"quat", "axis_angle_deg", "rotation_vector", "euler_xyz_deg"};
  int given = 0;
  for (const char* k : keys) given += e.has(k) ? 1 : 0;
  if (given > 1) e.fail("", "gives more than one of quat, axis_angle_deg, rotation_vector, euler_xyz_deg");
  if (e.has("quat")) {
    const auto q = e.numbers("quat", 4);
    Eigen::Quaterniond r(q[0], q[1], q[2], q[3]);
    if (r.norm() < 1e-12) e.fail("quat", "must not be zero");
    return r.normalized();
  }
  if (e.has("axis_angle_deg")) {
    const auto a = e.numbers("axis_angle_deg", 4);
    const Eigen::Vector3d axis(a[0], a[1], a[2]);
    if (axis.norm() < 1e-12) e.fail("axis_angle_deg", "has a zero axis");
    return Eigen::Quaterniond(Eigen::AngleAxisd(a[3] * kDeg, axis.normalized()));
  }
  if (e.has("rotation_vector")) {
    const Eigen::Vector3d v = e.vec3("rotation_vector");
    if (v.norm() == 0) return Eigen::Quaterniond::Identity();
    return Eigen::Quaterniond(Eigen::AngleAxisd(v.norm(), v.normalized()));
  }
  if (e.has("euler_xyz_deg")) {
    const auto a = e.numbers("euler_xyz_deg", 3);
    return Eigen::Quaterniond(Eigen::AngleAxisd(a[0] * kDeg, Eigen::Vector3d::UnitX()) *
                              Eigen::AngleAxisd(a[1] * kDeg, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(a[2] * kDeg, Eigen::Vector3d::UnitZ()));
  }
  return Eigen::Quaterniond::Identity();
}

// A frame: position = [x, y, z] and a rotation (keys of rotationOf).
Eigen::Isometry3d frameOf(Entry& e) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rotationOf(e).toRotationMatrix();
  X.translation() = e.vec3("position");
  e.finish();
  return X;
}

// The rotation taking z to the unit vector a (the shortest one).
Eigen::Matrix3d zTo(const Eigen::Vector3d& a) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), a.normalized()).toRotationMatrix();
}

struct Names {
  std::map<std::string, int> segment;  // "ground" = -1
  int find(Entry& e, const std::string& key, const std::string& name) const {
    auto it = segment.find(name);
    if (it == segment.end()) e.fail(key, "names segment '" + name + "', which does not exist");
    return it->second;
  }
};

// Inertia about the centre of mass of solid shapes along z, mass m.
Eigen::Matrix3d cylinderInertia(double m, double r, double l) {
  const double ixx = m * (3 * r * r + l * l) / 12.0;
  return Eigen::Vector3d(ixx, ixx, m * r * r / 2).asDiagonal();
}

// solid = { shape = "cylinder" | "box" | "sphere" | "ellipsoid", sizes, centre, rotation keys,
// density or mass }: mass, centre of mass and inertia of a homogeneous solid.
// Segments whose mass properties come from their skin (solid = { shape = "skin", ... }),
// computed once the skins are read.
struct FromSkin {
  std::size_t segment;
  double density = 0, mass = 0;
  std::string place;
};

// uniform_density > 0 ([model] uniform_density, a preset such as gw20): the solid's mass from
// its volume at that density, whatever its own mass or density says.
void readSolid(Entry& e, dynamics::Segment& s, std::size_t index, std::vector<FromSkin>& from_skin, double uniform_density) {
  const std::string shape = e.requiredText("shape", {"cylinder", "box", "sphere", "ellipsoid", "skin"});
  if (shape == "skin") {
    if (e.has("density") == e.has("mass")) e.fail("", "needs exactly one of density and mass");
    FromSkin f{index, e.number("density", 0, 0, 1e6, true, "kg/m^3"), e.number("mass", 0, 0, 1e6, true, "kg"), e.here()};
    if (uniform_density > 0) {
      f.density = uniform_density;
      f.mass = 0;
    }
    from_skin.push_back(f);
    e.finish();
    return;
  }
  double r = 0, l = 0, volume = 0;
  Eigen::Matrix3d I_unit;  // inertia per unit mass about the centre, shape axes
  if (shape == "cylinder") {  // axis z
    r = e.required("radius", 0, 1e3, true, "m");
    l = e.required("length", 0, 1e3, true, "m");
    volume = M_PI * r * r * l;
  } else if (shape == "box") {
    const auto h = e.numbers("half_sizes", 3, 0, 1e3);
    if (h.empty()) e.fail("half_sizes", "is required");
    volume = 8 * h[0] * h[1] * h[2];
    I_unit = Eigen::Vector3d(h[1] * h[1] + h[2] * h[2], h[0] * h[0] + h[2] * h[2], h[0] * h[0] + h[1] * h[1]).asDiagonal();
    I_unit /= 3.0;
  } else if (shape == "sphere") {
    r = e.required("radius", 0, 1e3, true, "m");
    volume = 4.0 / 3.0 * M_PI * r * r * r;
    I_unit = Eigen::Matrix3d::Identity() * (0.4 * r * r);
  } else {
    const auto a = e.numbers("semi_axes", 3, 0, 1e3);
    if (a.empty()) e.fail("semi_axes", "is required");
    volume = 4.0 / 3.0 * M_PI * a[0] * a[1] * a[2];
    I_unit = Eigen::Vector3d(a[1] * a[1] + a[2] * a[2], a[0] * a[0] + a[2] * a[2], a[0] * a[0] + a[1] * a[1]).asDiagonal();
    I_unit /= 5.0;
  }
  if (!(volume > 0)) e.fail("", "has zero volume");
  if (e.has("density") == e.has("mass")) e.fail("", "needs exactly one of density and mass");
  const double own_mass = e.number("mass", 0, 0, 1e6, true, "kg"), own_density = e.number("density", 0, 0, 1e6, true, "kg/m^3");
  if (own_mass > 0 && !(uniform_density > 0)) {
    s.mass = own_mass;
  } else {
    const double rho = uniform_density > 0 ? uniform_density : own_density;
    // A cylinder's mass is ρ·π·r²·l in that order, as the one-joint model has always computed it.
    s.mass = shape == "cylinder" ? rho * M_PI * r * r * l : rho * volume;
  }
  const Eigen::Matrix3d R = rotationOf(e).toRotationMatrix();
  s.com = e.vec3("centre");
  s.inertia = shape == "cylinder" ? cylinderInertia(s.mass, r, l) : Eigen::Matrix3d(s.mass * I_unit);
  if (!R.isIdentity(0)) s.inertia = R * s.inertia * R.transpose();
  e.finish();
}

// limits = { stiffness, damping, and per joint type: ranges_deg = [[lo, hi], ...] (pin: 1,
// universal: 2); ball: twist_axis ("x", "y" or "z", default "z"), swing_deg (a cone, or a table
// of [lo, hi] about the two other axes: an elliptic limit per direction) and twist_deg =
// [lo, hi], or euler_xyz_deg = [[lo, hi] × 3] (independent limits on the x-y-z Euler angles of
// the joint's rotation) }.
void readLimits(Entry& e, dynamics::Segment& s) {
  dynamics::JointLimits& L = s.limits;
  L.enabled = true;
  L.stiffness = e.required("stiffness", 0, 1e12, true, "N·m/rad^2");
  L.damping = e.number("damping", 0, 0, 1e12, false, "N·m·s/rad^2");
  auto range = [&](const toml::node& n, const std::string& key, double lo, double hi) {
    const auto v = e.numbersOf(n, key, 2, lo, hi);
    if (v[0] > v[1]) e.fail(key, "has its lower bound above its upper bound");
    return std::pair<double, double>(v[0] * kDeg, v[1] * kDeg);
  };
  auto ranges = [&](const std::string& key, std::size_t n, double lo, double hi) {
    const toml::node* nd = e.node(key);
    const toml::array* a = nd ? nd->as_array() : nullptr;
    if (!a || a->size() != n) e.fail(key, "must be a list of " + std::to_string(n) + " [lower, upper] pairs in degrees");
    std::vector<std::pair<double, double>> out;
    for (const auto& r : *a) out.push_back(range(r, key, lo, hi));
    return out;
  };
  switch (s.joint) {
    case dynamics::JointType::Pin:
    case dynamics::JointType::Universal: {
      const std::size_t n = s.joint == dynamics::JointType::Pin ? 1 : 2;
      const auto r = ranges("ranges_deg", n, -360, 360);
      for (std::size_t k = 0; k < n; ++k) {
        L.lower[static_cast<int>(k)] = r[k].first;
        L.upper[static_cast<int>(k)] = r[k].second;
      }
      break;
    }
    case dynamics::JointType::Ball:
      if (e.has("euler_xyz_deg")) {
        if (e.has("swing_deg") || e.has("twist_deg") || e.has("twist_axis"))
          e.fail("euler_xyz_deg", "cannot be combined with swing_deg, twist_deg or twist_axis");
        const auto r = ranges("euler_xyz_deg", 3, -180, 180);
        if (r[1].first <= -M_PI / 2 || r[1].second >= M_PI / 2)
          e.fail("euler_xyz_deg", "must keep the middle (y) angle within (-90, 90) degrees (the x-y-z Euler angles are singular at ±90)");
        L.euler = true;
        for (int k = 0; k < 3; ++k) {
          L.euler_lower[k] = r[static_cast<std::size_t>(k)].first;
          L.euler_upper[k] = r[static_cast<std::size_t>(k)].second;
        }
      } else {
        const std::string axis = e.text("twist_axis", "z", {"x", "y", "z"});
        L.twist_axis = axis[0] - 'x';
        const toml::node* sw = e.has("swing_deg") ? e.node("swing_deg") : nullptr;
        if ((sw && sw->as_table()) || L.twist_axis != 2) {
          // An elliptic swing limit: a table of per-axis bounds, or a cone about another axis.
          L.elliptic_swing = true;
          const std::string other[2] = {std::string(1, "xyz"[(L.twist_axis + 1) % 3]),
                                        std::string(1, "xyz"[(L.twist_axis + 2) % 3])};
          if (sw && sw->as_table()) {
            Entry se = e.sub(*sw->as_table(), e.where() + ".swing_deg");
            for (int i = 0; i < 2; ++i) {
              const std::string& k = other[i];
              if (!se.has(k))
                se.fail("", "needs the swing bounds [lower, upper] (degrees) about " + other[0] + " and " + other[1] +
                                " (the axes other than the twist axis " + axis + ")");
              const auto v = se.numbers(k, 2, -180, 180);
              if (!(v[0] < 0 && v[1] > 0)) se.fail(k, "must have its lower bound below 0 and its upper bound above 0 degrees");
              L.swing_lower[i] = v[0] * kDeg;
              L.swing_upper[i] = v[1] * kDeg;
            }
            se.finish();
          } else {
            const double cone = e.number("swing_deg", 180, 0, 180, true, "deg") * kDeg;
            L.swing_lower = Eigen::Vector2d::Constant(-cone);
            L.swing_upper = Eigen::Vector2d::Constant(cone);
          }
        } else {
          L.max_swing = e.number("swing_deg", 180, 0, 180, true, "deg") * kDeg;
        }
        if (e.has("twist_deg")) {
          const toml::node* n = e.node("twist_deg");
          const auto r = range(*n, "twist_deg", -180, 180);
          L.min_twist = r.first;
          L.max_twist = r.second;
        } else {
          L.min_twist = -M_PI;
          L.max_twist = M_PI;
        }
      }
      break;
    default: e.fail("", "limits are for pin, universal and ball joints");
  }
  e.finish();
}

// initial = { angles_deg | angles (pin, universal) | rotation keys (ball, free);
// translation (free); speeds = [...] (nu values) }.
void readInitial(Entry& e, dynamics::Segment& s, std::size_t nu) {
  using dynamics::JointType;
  if (s.joint == JointType::Pin || s.joint == JointType::Universal) {
    const std::size_t n = s.joint == JointType::Pin ? 1 : 2;
    if (e.has("angles_deg") && e.has("angles")) e.fail("angles", "cannot be given with angles_deg");
    std::vector<double> a = e.has("angles_deg") ? e.numbers("angles_deg", n) : e.numbers("angles", n);
    if (e.has("angles_deg"))
      for (double& x : a) x *= kDeg;
    for (std::size_t k = 0; k < a.size(); ++k) s.initial_angles[static_cast<int>(k)] = a[k];
  } else if (s.joint == JointType::Ball || s.joint == JointType::Free) {
    const Eigen::AngleAxisd aa(rotationOf(e));
    s.initial_rotation = aa.angle() * aa.axis();
    if (s.joint == JointType::Free) s.initial_translation = e.vec3("translation");
  }
  if (e.has("speeds")) {
    const auto v = e.numbers("speeds", nu);
    for (std::size_t k = 0; k < nu; ++k) s.initial_speeds[static_cast<int>(k)] = v[k];
  }
  e.finish();
}

std::size_t speedsOf(dynamics::JointType j) {
  switch (j) {
    case dynamics::JointType::Weld: return 0;
    case dynamics::JointType::Pin: return 1;
    case dynamics::JointType::Universal: return 2;
    case dynamics::JointType::Ball: return 3;
    case dynamics::JointType::Free: return 6;
  }
  return 0;
}

void readSegment(Entry& e, ModelDescription& md, Names& names, std::vector<FromSkin>& from_skin, double uniform_density) {
  using dynamics::JointType;
  dynamics::Segment s;
  s.name = e.requiredText("name");
  if (s.name == "ground") e.fail("name", "'ground' is reserved for the fixed frame");
  if (names.segment.count(s.name)) e.fail("name", "= \"" + s.name + "\" is used by two segments");
  s.parent = names.find(e, "parent", e.text("parent", "ground"));
  const std::string jt = e.requiredText("joint", {"weld", "pin", "universal", "ball", "free"});
  s.joint = jt == "weld" ? JointType::Weld : jt == "pin" ? JointType::Pin : jt == "universal" ? JointType::Universal
          : jt == "ball" ? JointType::Ball : JointType::Free;
  if (const toml::table* t = e.table("joint_frame")) {
    Entry f = e.sub(*t, e.where() + ".joint_frame");
    s.X_PF = frameOf(f);
  }
  if (const toml::table* t = e.table("segment_frame")) {
    Entry f = e.sub(*t, e.where() + ".segment_frame");
    s.X_BM = frameOf(f);
  }
  if (e.has("axis")) {
    if (s.joint != JointType::Pin) e.fail("axis", "is for pin joints (the axis of rotation)");
    const Eigen::Vector3d a = e.vec3("axis");
    if (a.norm() < 1e-12) e.fail("axis", "must not be zero");
    // The pin turns about z of both joint frames: map z to the axis in both.
    s.X_PF.linear() = s.X_PF.linear() * zTo(a);
    s.X_BM.linear() = s.X_BM.linear() * zTo(a);
  }
  // Mass properties: solid = {...}, or mass, com and inertia.
  if (const toml::table* t = e.table("solid")) {
    if (e.has("mass") || e.has("inertia") || e.has("com")) e.fail("solid", "cannot be combined with mass, com or inertia");
    Entry so = e.sub(*t, e.where() + ".solid");
    readSolid(so, s, md.body.segments.size(), from_skin, uniform_density);
  } else {
    s.mass = e.required("mass", 0, 1e6, true, "kg");
    s.com = e.vec3("com");
    const toml::node* in = e.node("inertia");
    if (!in) e.fail("inertia", "is required (or give solid = {...})");
    const toml::array* a = in->as_array();
    if (!a || (a->size() != 3 && a->size() != 6))
      e.fail("inertia", "must be [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (kg·m², about the centre of mass)");
    const auto v = e.numbersOf(*in, "inertia", a->size(), -1e6, 1e6);
    s.inertia.setZero();
    s.inertia.diagonal() << v[0], v[1], v[2];
    if (v.size() == 6) {
      s.inertia(0, 1) = s.inertia(1, 0) = v[3];
      s.inertia(0, 2) = s.inertia(2, 0) = v[4];
      s.inertia(1, 2) = s.inertia(2, 1) = v[5];
    }
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(s.inertia).eigenvalues();
    if (ev.minCoeff() < 0) e.fail("inertia", "is not positive semi-definite (eigenvalues " + std::to_string(ev[0]) + ", ...)");
    const double tr = ev.sum();
    if (ev.maxCoeff() > 0.5 * tr * (1 + 1e-9)) e.fail("inertia", "violates the triangle inequality of a rigid body's principal moments");
  }
  if (const toml::table* t = e.table("initial")) {
    Entry in = e.sub(*t, e.where() + ".initial");
    readInitial(in, s, speedsOf(s.joint));
  }
  if (const toml::table* t = e.table("limits")) {
    Entry l = e.sub(*t, e.where() + ".limits");
    readLimits(l, s);
  }
  if (const toml::array* a = e.tables("spring")) {
    for (const auto& n : *a) {
      Entry sp = e.sub(*n.as_table(), e.where() + ".spring");
      // `rest` = "initial": the joint's initial position (a spring that holds the initial
      // posture without pulling at t = 0).
      const bool at_initial = sp.has("rest") && sp.node("rest")->as_string();
      if (at_initial) sp.text("rest", "", {"initial"});
      if (s.joint == JointType::Ball) {
        if (!s.ball_springs.empty()) sp.fail("", "a ball joint takes one spring (about its rest rotation)");
        if (sp.has("coordinate")) sp.fail("coordinate", "is for pin and universal joints: a ball's spring acts about its rest rotation");
        if (sp.has("rest_deg")) sp.fail("rest_deg", "is for pin and universal joints: a ball's rest is `rest` (\"initial\" or a rotation)");
        dynamics::BallSpring bs;
        bs.stiffness = sp.number("stiffness", 0, 0, 1e12, false, "N·m/rad");
        bs.damping = sp.number("damping", 0, 0, 1e12, false, "N·m·s/rad");
        if (at_initial) {
          const double angle = s.initial_rotation.norm();
          if (angle > 0) bs.rest = Eigen::Quaterniond(Eigen::AngleAxisd(angle, s.initial_rotation / angle));
        } else if (const toml::table* r = sp.table("rest")) {
          Entry re = sp.sub(*r, sp.where() + ".rest");
          bs.rest = rotationOf(re);
          re.finish();
        }
        sp.finish();
        s.ball_springs.push_back(bs);
        continue;
      }
      dynamics::JointSpring js;
      js.coordinate = static_cast<int>(sp.integer("coordinate", 0, 0, 1));
      if (s.joint != JointType::Pin && s.joint != JointType::Universal) sp.fail("", "joint springs are for pin, universal and ball joints");
      if (static_cast<std::size_t>(js.coordinate) >= speedsOf(s.joint)) sp.fail("coordinate", "is beyond the joint's coordinates");
      js.stiffness = sp.number("stiffness", 0, 0, 1e12, false, "N·m/rad");
      if (at_initial && sp.has("rest_deg")) sp.fail("rest_deg", "cannot be given with rest = \"initial\"");
      if (!at_initial && sp.has("rest")) sp.fail("rest", "must be \"initial\" (or give rest_deg)");
      js.rest = at_initial ? s.initial_angles[js.coordinate] : sp.number("rest_deg", 0, -360, 360) * kDeg;
      js.damping = sp.number("damping", 0, 0, 1e12, false, "N·m·s/rad");
      sp.finish();
      s.springs.push_back(js);
    }
  }
  e.finish();
  names.segment[s.name] = static_cast<int>(md.body.segments.size());
  md.body.segments.push_back(s);
}

// A muscle point: `segment` and `position` in that segment's frame, or in the frame named by
// `frame` (another segment, or "ground") with the body in the zero posture (every joint at
// zero), converted here to the segment's own frame.
MusclePointDesc readPoint(Entry& e, const ModelDescription& md, const Names& names) {
  MusclePointDesc p;
  p.segment = names.find(e, "segment", e.requiredText("segment"));
  if (!e.has("position")) e.fail("position", "is required");
  p.position = e.vec3("position");
  if (e.has("frame")) {
    const std::string f = e.requiredText("frame");
    const int fs = f == "ground" ? -1 : names.find(e, "frame", f);
    const std::vector<Eigen::Isometry3d> X = dynamics::zeroPosePoses(md.body);
    const Eigen::Isometry3d X_GF = fs < 0 ? Eigen::Isometry3d::Identity() : X[static_cast<std::size_t>(fs)];
    const Eigen::Isometry3d X_GS = p.segment < 0 ? Eigen::Isometry3d::Identity() : X[static_cast<std::size_t>(p.segment)];
    p.position = X_GS.inverse() * (X_GF * p.position);
  }
  e.finish();
  return p;
}

// The segments from a segment up to ground (the segment first).
std::vector<int> ancestry(const dynamics::BodyDescription& body, int seg) {
  std::vector<int> up;
  for (int s = seg; s >= 0; s = body.segments[static_cast<std::size_t>(s)].parent) up.push_back(s);
  up.push_back(-1);
  return up;
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() > suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The other side's name: "_right" <-> "_left" at the end; "" if neither.
std::string otherSide(const std::string& name) {
  if (endsWith(name, "_right")) return name.substr(0, name.size() - 6) + "_left";
  if (endsWith(name, "_left")) return name.substr(0, name.size() - 5) + "_right";
  return "";
}

int findWrap(const ModelDescription& md, const std::string& name) {
  for (std::size_t i = 0; i < md.wraps.size(); ++i)
    if (md.wraps[i].name == name) return static_cast<int>(i);
  return -1;
}

// The partner segment of a side-suffixed segment (itself without a suffix); -1 if missing.
int partnerSegment(const ModelDescription& md, const Names& names, int seg) {
  const std::string partner = otherSide(md.body.segments[static_cast<std::size_t>(seg)].name);
  if (partner.empty()) return seg;
  auto it = names.segment.find(partner);
  return it == names.segment.end() ? -1 : it->second;
}

// [[wrap]]: name, segment, shape (cylinder: axis along the frame's z; sphere), radius, the
// frame's position and rotation in the segment, and mirror (also the image on the partner
// segment, x -> -x, named with the other side's suffix).
void readWrap(Entry& e, ModelDescription& md, const Names& names) {
  WrapDesc w;
  w.name = e.requiredText("name");
  if (findWrap(md, w.name) >= 0) e.fail("name", "= \"" + w.name + "\" is used by two wrapping surfaces");
  w.segment = names.find(e, "segment", e.requiredText("segment"));
  w.sphere = e.text("shape", "", {"cylinder", "sphere"}) == "sphere";
  if (!e.has("shape")) e.fail("shape", "is required: \"cylinder\" or \"sphere\"");
  w.radius = e.required("radius", 0, 1, true, "m");
  w.X_BS.linear() = rotationOf(e).toRotationMatrix();
  w.X_BS.translation() = e.vec3("position");
  const bool mirror = e.flag("mirror", false);
  e.finish();
  md.wraps.push_back(w);
  if (!mirror) return;
  WrapDesc r = w;
  r.name = otherSide(w.name);
  if (r.name.empty()) e.fail("mirror", "needs a name ending in _right or _left (its image is named by swapping them)");
  if (findWrap(md, r.name) >= 0) e.fail("mirror", "makes a wrapping surface named \"" + r.name + "\", which the model already has");
  r.segment = partnerSegment(md, names, w.segment);
  if (r.segment < 0)
    e.fail("mirror", "puts the surface on the partner of segment '" + md.body.segments[static_cast<std::size_t>(w.segment)].name +
                         "', which does not exist");
  const Eigen::Matrix3d M = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  r.X_BS.linear() = M * w.X_BS.linear() * M;
  r.X_BS.translation() = M * w.X_BS.translation();
  md.wraps.push_back(r);
}

// mirror = true: the muscle's image in the body's sagittal plane. Its name and side and its
// points' segments change sides (a name ending in _right <-> _left; segments without a side
// suffix are their own partners), and every position is reflected in its segment's own frame
// (x -> -x). That is the mirror image only if the two segments' frames are mirror images of
// each other, which is checked in the zero posture: each reflected point must land on the
// reflection (x -> -x in ground) of the original, within 1e-9 m.
MuscleDesc mirrorMuscle(Entry& e, const MuscleDesc& m, const ModelDescription& md, const Names& names) {
  MuscleDesc r = m;
  r.name = otherSide(m.name);
  if (r.name.empty() || m.side == "none")
    e.fail("mirror", "needs a muscle whose name ends in _right or _left and whose side is right or left (its image "
                     "is named by swapping them)");
  r.side = m.side == "right" ? "left" : "right";
  for (int& w : r.wraps) {
    const std::string& n = md.wraps[static_cast<std::size_t>(w)].name;
    const std::string partner = otherSide(n).empty() ? n : otherSide(n);
    w = findWrap(md, partner);
    if (w < 0) e.fail("mirror", "needs the image of wrapping surface '" + n + "', '" + partner + "', which does not exist");
  }
  const std::vector<Eigen::Isometry3d> X = dynamics::zeroPosePoses(md.body);
  const Eigen::Vector3d flip(-1, 1, 1);
  for (std::size_t k = 0; k < r.path.size(); ++k) {
    MusclePointDesc& p = r.path[k];
    const MusclePointDesc& o = m.path[k];
    const std::string& seg = md.body.segments[static_cast<std::size_t>(o.segment)].name;
    const std::string partner = otherSide(seg);
    if (!partner.empty()) {
      auto it = names.segment.find(partner);
      if (it == names.segment.end())
        e.fail("mirror", "puts a point of segment '" + seg + "' on its partner '" + partner + "', which does not exist");
      p.segment = it->second;
    }
    p.position = o.position.cwiseProduct(flip);
    const Eigen::Vector3d a = X[static_cast<std::size_t>(o.segment)] * o.position;
    const Eigen::Vector3d b = X[static_cast<std::size_t>(p.segment)] * p.position;
    if ((b - a.cwiseProduct(flip)).norm() > 1e-9) {
      std::ostringstream os;
      os << "reflects a point of segment '" << seg << "' onto '" << md.body.segments[static_cast<std::size_t>(p.segment)].name
         << "', but the two segments' frames are not mirror images in the zero posture (the point lands "
         << (b - a.cwiseProduct(flip)).norm() * 1e3 << " mm from the mirror image)";
      e.fail("mirror", os.str());
    }
  }
  return r;
}

void readMuscle(Entry& e, ModelDescription& md, const Names& names, std::set<std::string>& seen) {
  MuscleDesc m;
  m.name = e.requiredText("name");
  if (!seen.insert(m.name).second) e.fail("name", "= \"" + m.name + "\" is used by two muscles");
  m.group = e.text("group", "");
  m.side = e.text("side", "none", {"left", "right", "none"});
  if (e.has("f_max") == e.has("pcsa_cm2")) e.fail("", "needs exactly one of f_max (N) and pcsa_cm2");
  m.f_max = e.has("f_max") ? e.number("f_max", 0, 0, 1e6, true, "N") : 9.8 * 6.3 * e.number("pcsa_cm2", 0, 0, 1e4, true, "cm^2");
  const toml::node* l0 = e.node("l0");
  if (l0 && l0->is_string()) {
    if (l0->as_string()->get() != "initial") e.fail("l0", "must be a length in m or \"initial\" (the path length in the initial posture)");
  } else if (l0) {
    m.l0 = e.numberOf(*l0, "l0", 0, 1e3, true, "m");
  }
  const toml::table* o = e.table("origin");
  const toml::table* ins = e.table("insertion");
  if (!o) e.fail("origin", "is required: { segment = \"...\", position = [x, y, z] }");
  if (!ins) e.fail("insertion", "is required: { segment = \"...\", position = [x, y, z] }");
  Entry oe = e.sub(*o, e.where() + ".origin");
  m.path.push_back(readPoint(oe, md, names));
  if (const toml::array* via = e.tables("via")) {
    for (const auto& n : *via) {
      Entry ve = e.sub(*n.as_table(), e.where() + ".via");
      m.path.push_back(readPoint(ve, md, names));
    }
  }
  Entry ie = e.sub(*ins, e.where() + ".insertion");
  m.path.push_back(readPoint(ie, md, names));
  // Via points must lie on the tree path between the origin's and the insertion's segments.
  const int so = m.path.front().segment, si = m.path.back().segment;
  if (so == si) e.fail("insertion", "is on the origin's segment: the muscle would cross no joint");
  const auto ao = ancestry(md.body, so), ai = ancestry(md.body, si);
  std::set<int> on_path;
  int common = -1;
  for (int s : ao)
    if (std::find(ai.begin(), ai.end(), s) != ai.end()) {
      common = s;
      break;
    }
  for (int s : ao) {
    on_path.insert(s);
    if (s == common) break;
  }
  for (int s : ai) {
    on_path.insert(s);
    if (s == common) break;
  }
  for (std::size_t k = 1; k + 1 < m.path.size(); ++k)
    if (!on_path.count(m.path[k].segment)) e.fail("via", "has a point on a segment that is not on the path from the origin's segment to the insertion's");
  if (e.has("wrap")) {
    for (const std::string& w : e.texts("wrap")) {
      const int i = findWrap(md, w);
      if (i < 0) e.fail("wrap", "names wrapping surface '" + w + "', which does not exist");
      const int ws = md.wraps[static_cast<std::size_t>(i)].segment;
      if (!on_path.count(ws))
        e.fail("wrap", "names wrapping surface '" + w + "' on segment '" + md.body.segments[static_cast<std::size_t>(ws)].name +
                           "', which is not on the path from the origin's segment to the insertion's");
      m.wraps.push_back(i);
    }
  }
  const bool mirror = e.flag("mirror", false);
  e.finish();
  md.muscles.push_back(m);
  if (mirror) {
    MuscleDesc r = mirrorMuscle(e, m, md, names);
    if (!seen.insert(r.name).second)
      e.fail("mirror", "makes a muscle named \"" + r.name + "\", which the model already has");
    md.muscles.push_back(std::move(r));
  }
}

// A mesh file must be a regular file of at most kMaxModelBytes (a directory, a device or a
// pipe named x.obj would be read forever or fail obscurely).
void checkMeshFile(Entry& e, const std::string& path) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || !fs::exists(st)) return;  // loadMesh names the missing file
  if (!fs::is_regular_file(st)) e.fail("file", "'" + excerpt(path) + "' is not a regular file");
  const auto size = fs::file_size(path, ec);
  if (!ec && size > kMaxModelBytes)
    e.fail("file", "'" + excerpt(path) + "' is larger than the limit of " + std::to_string(kMaxModelBytes) + " bytes");
}

// regions = [{ name, x_above, x_below, y_above, ..., nz_below }, ...]: region labels by rules on
// each face's centroid (x, y, z) and outward unit normal (nx, ny, nz) in the skin's own frame
// (the generated shape's, centred; a mesh file's after `scale`), before `position` and the
// rotation place the skin. A rule matches a face when every test it gives holds (`_above`:
// the coordinate is > the value, `_below`: <); the first matching rule names the face; faces
// no rule matches keep the skin's `region` (or, for a mesh file, its OBJ group). Several rules
// may give one name (a union of boxes). A rule that matches no face is refused, and regions
// left without faces are dropped.
void applyRegionRules(Entry& e, contact::SkinMesh& m, double scale) {
  const toml::node* n = e.node("regions");
  if (!n) return;
  const toml::array* a = n->as_array();
  if (!a || a->empty()) e.fail("regions", "must be a non-empty list of { name = \"...\", x_above = ..., ... } tables");
  static const char* axes[] = {"x", "y", "z", "nx", "ny", "nz"};
  struct Test {
    int component;  // 0-2 centroid, 3-5 normal
    bool above;
    double value;
  };
  struct Rule {
    int region;
    std::vector<Test> tests;
    std::string place;
    std::size_t faces = 0;
  };
  std::vector<Rule> rules;
  for (const auto& rn : *a) {
    if (!rn.as_table()) e.fail("regions", "must be a list of { name = \"...\", x_above = ..., ... } tables");
    Entry r = e.sub(*rn.as_table(), e.where() + ".regions");
    const std::string name = r.requiredText("name");
    bool ident = !name.empty() && (std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_');
    for (char c : name) ident = ident && (std::isalnum(static_cast<unsigned char>(c)) || c == '_');
    if (!ident || name.size() > 64)
      r.fail("name", "= \"" + excerpt(name) + "\" must be an identifier (letters, digits and _, not starting with a digit; at most 64)");
    Rule rule;
    auto it = std::find(m.regions.begin(), m.regions.end(), name);
    rule.region = static_cast<int>(it - m.regions.begin());
    if (it == m.regions.end()) m.regions.push_back(name);
    for (int c = 0; c < 6; ++c)
      for (int above = 0; above < 2; ++above) {
        const std::string key = std::string(axes[c]) + (above ? "_above" : "_below");
        if (!r.has(key)) continue;
        const double lim = c < 3 ? 1e3 : 1.0;
        rule.tests.push_back({c, above == 1, r.number(key, 0, -lim, lim, false, c < 3 ? "m" : "(a unit normal's component)")});
      }
    if (rule.tests.empty())
      r.fail("", "needs at least one test: x_above, x_below, y_above, y_below, z_above, z_below (centroid, m) or nx_above ... nz_below (normal)");
    rule.place = r.here();
    r.finish();
    rules.push_back(std::move(rule));
  }
  if (m.face_region.empty()) m.face_region.assign(m.triangles.size(), 0);
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const contact::SkinFace& face = m.faces[f];
    const double v[6] = {scale * face.centroid.x(), scale * face.centroid.y(), scale * face.centroid.z(),
                         face.normal.x(), face.normal.y(), face.normal.z()};
    for (Rule& rule : rules) {
      bool match = true;
      for (const Test& t : rule.tests) match = match && (t.above ? v[t.component] > t.value : v[t.component] < t.value);
      if (!match) continue;
      m.face_region[f] = rule.region;
      ++rule.faces;
      break;
    }
  }
  for (const Rule& rule : rules)
    if (rule.faces == 0) throw InputError(rule.place + ": matches no face of the skin (first match wins: an earlier rule may take them all)");
  // Drop the regions left without faces, keeping the order of the rest.
  std::vector<int> count(m.regions.size(), 0), renumber(m.regions.size(), -1);
  for (int r : m.face_region) ++count[static_cast<std::size_t>(r)];
  std::vector<std::string> kept;
  for (std::size_t r = 0; r < m.regions.size(); ++r)
    if (count[r] > 0) {
      renumber[r] = static_cast<int>(kept.size());
      kept.push_back(m.regions[r]);
    }
  for (int& r : m.face_region) r = renumber[static_cast<std::size_t>(r)];
  m.regions = kept;
}

// Face size of the self-contact's surface meshes (SkinDesc::surface): 0.7 of the default SDF
// spacing (1 mm), at most kMaxSurfaceFaces triangles per skin (a larger shape gets larger faces).
constexpr double kSurfaceFace = 0.0007;
constexpr double kMaxSurfaceFaces = 1e6;

// Resolution counts of a generated shape for faces about kSurfaceFace across: around from its
// equator's length, along from its meridian's (numerically, 2,000 chords each), rings from
// its radius. Reads only the shape's size keys (already checked by the skin's own build).
std::map<std::string, int> surfaceCounts(Entry& e, const std::string& shape) {
  auto length = [](const std::function<Eigen::Vector2d(double)>& curve) {
    double s = 0;
    Eigen::Vector2d prev = curve(0);
    for (int i = 1; i <= 2000; ++i) {
      const Eigen::Vector2d x = curve(i / 2000.0);
      s += (x - prev).norm();
      prev = x;
    }
    return s;
  };
  auto sp = [](double t, double ex) { return std::copysign(std::pow(std::abs(t), ex), t); };
  double around_len = 0, along_len = 0, ring_len = 0;
  if (shape == "cylinder" || shape == "capsule") {
    const double r = e.number("radius", 0, 0, 1e3), l = e.number("length", 0, 0, 1e3);
    around_len = 2 * M_PI * r;
    along_len = l;
    ring_len = shape == "capsule" ? 0.5 * M_PI * r : r;
  } else if (shape == "box") {
    const auto h = e.numbers("half_sizes", 3, 0, 1e3);
    around_len = 2 * std::max({h[0], h[1], h[2]});
  } else {
    const auto a = e.numbers("semi_axes", 3, 0, 1e3);
    const double e1 = shape == "ellipsoid" ? 1.0 : e.number("e1", 1, 0, 10, true);
    const double e2 = shape == "ellipsoid" ? 1.0 : e.number("e2", 1, 0, 10, true);
    around_len = length([&](double s) {
      return Eigen::Vector2d(a[0] * sp(std::cos(2 * M_PI * s), e2), a[1] * sp(std::sin(2 * M_PI * s), e2));
    });
    for (double q : {a[0], a[1]})
      along_len = std::max(along_len, length([&](double s) {
                             const double b = -0.5 * M_PI + M_PI * s;
                             return Eigen::Vector2d(q * sp(std::cos(b), e1), a[2] * sp(std::sin(b), e1));
                           }));
  }
  double h = kSurfaceFace;
  auto count = [&](double len) { return static_cast<int>(std::ceil(len / h)); };
  auto faces = [&] {
    if (shape == "box") return 12.0 * count(around_len) * count(around_len);
    return 2.0 * count(around_len) * (count(along_len) + 2.0 * count(ring_len) + 1);
  };
  while (faces() > kMaxSurfaceFaces) h *= 1.25;
  if (shape == "box") return {{"divisions", count(around_len)}};
  return {{"around", count(around_len)}, {"along", count(along_len)}, {"rings", count(ring_len)},
          {"cap_rings", count(ring_len)}};
}

// [[skin]]: a generated shape or a mesh file (OBJ, STL) in the segment frame, placed by
// position and rotation keys (and `scale` for meshes); generated shapes are closed and have one
// region (`region`), except the open cylinder (side `region`, end disc `end_region`); OBJ
// groups name a mesh's regions. `physics = { ... }` gives the physics skin (wall and
// self-contact forces, and the contact measures) another resolution (around, along, rings,
// cap_rings, divisions) or, for a mesh, another file: the same shape, placement and region
// rules; `fluid = { ... }` likewise the mesh the fluid's drag is integrated over (default: the
// physics skin). The skin itself carries the tactile points, the mass properties and the drawing.
void readSkin(Entry& e, ModelDescription& md, const Names& names, const std::string& base_dir, bool self_contact) {
  SkinDesc sk;
  sk.segment = names.find(e, "segment", e.requiredText("segment"));
  if (sk.segment < 0) e.fail("segment", "must be a moving segment, not ground");
  for (const auto& other : md.skins)
    if (other.segment == sk.segment) e.fail("segment", "already has a skin");
  const std::string shape =
      e.requiredText("shape", {"cylinder", "capsule", "ellipsoid", "superellipsoid", "box", "mesh"});
  const std::string region = e.text("region", "skin");
  // Where each face's pressure is read: on the smooth shape the mesh discretises (its centroid
  // moved onto it, with the shape's normal), or on the flat facets (their centroids, inside the
  // shape by up to their sagitta). A mesh file is its own surface.
  const bool facets = e.text("quadrature", "surface", {"surface", "facets"}) == "facets";
  // The skin from its own keys (res: e), the physics or fluid skin (res: that table, then e),
  // or the self-contact's surface mesh (res: `fixed`, counts for a face size).
  auto build = [&](Entry* phys, const std::map<std::string, int>* fixed = nullptr) {
    auto res = [&](const char* key, long def, long lo) {
      if (fixed && fixed->count(key)) return std::max(static_cast<int>(lo), fixed->at(key));
      if (phys && phys->has(key)) return static_cast<int>(phys->integer(key, def, lo, 100000));
      return static_cast<int>(e.integer(key, def, lo, 100000));
    };
    Entry& where = phys ? *phys : e;
    // A generated skin of at most kMaxSkinFaces triangles (around = along = 100000 asked for 2e10
    // and ran out of memory); `faces` is an upper estimate of the shape's count.
    auto budget = [&](double faces) {
      if (faces > kMaxSkinFaces) {
        std::ostringstream os;
        os << "asks for about " << static_cast<long long>(faces) << " triangles, more than the limit of "
           << static_cast<long long>(kMaxSkinFaces) << " (lower around, along, rings or divisions)";
        where.fail("", os.str());
      }
    };
    auto length = [&](const char* key) { return e.required(key, 0, 1e3, true, "m"); };
    contact::SkinMesh mesh;
    try {
      if (shape == "cylinder") {
        // Side and one end disc of a cylinder along +z from z = 0 to length (open at z = 0, where
        // the segment joins its parent).
        const double r = length("radius"), l = length("length");
        const int around = res("around", 24, 3), along = res("along", 6, 1), rings = res("rings", 4, 1);
        budget(2.0 * around * (along + rings));
        const std::string end_region = e.text("end_region", "top");
        mesh = contact::cylinderSkin(r, l, around, along, rings);
        const std::size_t side_faces = 2 * static_cast<std::size_t>(around) * static_cast<std::size_t>(along);
        mesh.regions = {region, end_region};
        mesh.face_region.assign(mesh.triangles.size(), 1);
        std::fill(mesh.face_region.begin(), mesh.face_region.begin() + static_cast<long>(side_faces), 0);
      } else if (shape == "capsule") {
        const double radius = length("radius"), len = length("length");
        const int around = res("around", 24, 3), along = res("along", 4, 1), cap_rings = res("cap_rings", 6, 1);
        budget(2.0 * around * (along + 2.0 * cap_rings));
        mesh = contact::capsuleSkin(radius, len, around, along, cap_rings, region);
      } else if (shape == "ellipsoid" || shape == "superellipsoid") {
        const auto a = e.numbers("semi_axes", 3, 0, 1e3);
        if (a.empty()) e.fail("semi_axes", "is required");
        const int around = res("around", 32, 3), along = res("along", 16, 2);
        budget(2.0 * around * along);
        mesh = shape == "ellipsoid"
                   ? contact::ellipsoidSkin(a[0], a[1], a[2], around, along, region)
                   : contact::superellipsoidSkin(a[0], a[1], a[2], e.required("e1", 0, 10, true), e.required("e2", 0, 10, true),
                                                 around, along, region);
      } else if (shape == "box") {
        const auto h = e.numbers("half_sizes", 3, 0, 1e3);
        if (h.empty()) e.fail("half_sizes", "is required");
        const int divisions = res("divisions", 4, 1);
        budget(12.0 * divisions * divisions);
        mesh = contact::boxSkin(h[0], h[1], h[2], divisions, region);
      } else {
        if (e.has("quadrature") && !facets) e.fail("quadrature", "= \"surface\" needs a generated shape: a mesh file is its own surface");
        const std::string file = phys ? phys->requiredText("file") : e.requiredText("file");
        const fs::path path = fs::path(file).is_absolute() ? fs::path(file) : fs::path(base_dir) / file;
        recordInputFile(path.string());
        checkMeshFile(where, path.string());
        mesh = contact::loadMesh(path.string());
        if (e.has("region")) {  // one region for the whole mesh, whatever its groups
          mesh.regions = {region};
          mesh.face_region.assign(mesh.triangles.size(), 0);
        }
      }
      if (facets) {
        mesh.surface = contact::SmoothSurface{};
        mesh.computeFaces();
      }
      const double scale = shape == "mesh" ? e.number("scale", 1.0, 0, 1e6, true) : 1.0;
      if (mesh.regions.empty()) mesh.regions = {region};
      applyRegionRules(e, mesh, scale);
      const Eigen::Matrix3d R = rotationOf(e).toRotationMatrix();
      const Eigen::Vector3d p = e.vec3("position");
      if (scale != 1.0 || p.squaredNorm() > 0 || !R.isIdentity(0)) contact::transformMesh(mesh, R, p, scale);
    } catch (const contact::MeshError& err) {
      where.fail("file", std::string("cannot be used: ") + err.what());
    } catch (const std::invalid_argument& err) {
      where.fail("", std::string("cannot be built: ") + err.what());
    }
    if (mesh.face_region.empty()) mesh.face_region.assign(mesh.triangles.size(), 0);
    if (mesh.regions.empty()) mesh.regions = {region};
    return mesh;
  };
  sk.mesh = build(nullptr);
  // physics = { ... } and fluid = { ... }: the same shape at other resolutions (or, for a mesh,
  // from other files).
  static const std::map<std::string, std::vector<std::string>> resolution_keys = {
      {"cylinder", {"around", "along", "rings"}}, {"capsule", {"around", "along", "cap_rings"}},
      {"ellipsoid", {"around", "along"}},         {"superellipsoid", {"around", "along"}},
      {"box", {"divisions"}},                     {"mesh", {"file"}}};
  for (const char* which : {"physics", "fluid"}) {
    if (!e.has(which)) continue;
    Entry sub = e.sub(*e.table(which), e.where() + "." + which);
    const std::vector<std::string>& allowed = resolution_keys.at(shape);
    bool any = false;
    for (const std::string& k : allowed) any = any || sub.has(k);
    if (!any) {
      std::string list;
      for (const std::string& k : allowed) list += (list.empty() ? "" : ", ") + k;
      sub.fail("", std::string("must give the ") + which + " skin's " + list + " (a " + shape + " skin)");
    }
    (std::string(which) == "physics" ? sk.physics : sk.fluid) = build(&sub);
    sub.finish();
  }
  // The surface the self-contact measures depths to (its signed distance grid, built once; only
  // for a model with [self_contact] on): a
  // generated shape at faces about kSurfaceFace across, whatever the skin's and the physics
  // skin's resolutions, so that the grid holds the smooth shape's distance to well below the
  // contact depths (a coarse mesh's facets lie inside the shape by their sagitta).
  if (self_contact && shape != "mesh" && !facets) {
    const std::map<std::string, int> counts = surfaceCounts(e, shape);
    sk.surface = build(nullptr, &counts);
  }
  e.finish();
  md.skins.push_back(std::move(sk));
}

// Most tactile points of a model (the one-joint layouts have 109, M10's fetus 1,542): the
// blue-noise placement of 10,000 points takes 1.5 s, of 100,000 16 s.
constexpr double kMaxTactilePoints = 20000;

void pointBudget(Entry& r, const std::string& key, double points) {
  if (points > kMaxTactilePoints) {
    std::ostringstream os;
    os << "asks for about " << static_cast<long long>(points) << " tactile points in all, more than the limit of "
       << static_cast<long long>(kMaxTactilePoints);
    r.fail(key, os.str());
  }
}

void readTactile(Entry& e, ModelDescription& md, const Names& names) {
  if (const toml::node* pn = e.node("points")) {
    const toml::array* a = pn->as_array();
    if (!a) e.fail("points", "must be a list of { segment, position, region, ring } tables");
    for (const auto& n : *a) {
      if (!n.as_table()) e.fail("points", "must be a list of { segment, position, region, ring } tables");
      Entry p = e.sub(*n.as_table(), e.where() + ".points");
      TactileDesc t;
      t.segment = names.find(p, "segment", p.requiredText("segment"));
      if (!p.has("position")) p.fail("position", "is required");
      t.position = p.vec3("position");
      t.region = p.requiredText("region");
      t.ring = static_cast<int>(p.integer("ring", 0, 0, 1000000));
      p.finish();
      md.tactile.push_back(t);
      pointBudget(e, "points", static_cast<double>(md.tactile.size()));
    }
  }
  // Placement rules, blue noise, deterministic for the rule's seed (so that runs of any seed
  // share one body): per segment, counts or densities per region of its skin, or a total split
  // over the regions by area/TPD²; or, without a segment, a total at uniform density over every
  // skin.
  if (const toml::array* rules = e.tables("rule")) {
    for (const auto& n : *rules) {
      Entry r = e.sub(*n.as_table(), e.where() + ".rule");
      const std::uint64_t seed = static_cast<std::uint64_t>(r.integer("seed", 1, 0, 1L << 62));
      auto store = [&](int seg, const contact::SkinMesh& mesh, const std::vector<contact::PlacedPoint>& placed) {
        for (const auto& pp : placed) {
          TactileDesc t;
          t.segment = seg;
          t.position = pp.position;
          t.region = mesh.regions[static_cast<std::size_t>(pp.region)];
          md.tactile.push_back(t);
        }
      };
      if (!r.has("segment")) {
        // { total = n, seed }: n points over all skins, shared by the skins by area (largest
        // remainder), each skin's share as blue noise over its whole surface.
        if (r.has("counts") || r.has("per_cm2") || r.has("tpd_mm"))
          r.fail("", "without a segment takes only total and seed (uniform density over every skin)");
        if (!r.has("total")) r.fail("", "needs a segment (with counts, per_cm2 or total and tpd_mm) or a total (over every skin)");
        const long total = r.integer("total", 0, 0, static_cast<long>(kMaxTactilePoints));
        pointBudget(r, "total", static_cast<double>(md.tactile.size()) + static_cast<double>(total));
        if (md.skins.empty()) r.fail("total", "needs at least one [[skin]]");
        std::vector<double> areas;
        for (const auto& sk : md.skins) areas.push_back(sk.mesh.area());
        try {
          const std::vector<int> share = contact::apportion(areas, static_cast<int>(total));
          for (std::size_t k = 0; k < md.skins.size(); ++k) {
            const SkinDesc& sk = md.skins[k];
            const std::string& seg = md.body.segments[static_cast<std::size_t>(sk.segment)].name;
            store(sk.segment, sk.mesh, contact::placeOverMesh(sk.mesh, share[k], seed, seg));
          }
        } catch (const std::invalid_argument& err) {
          r.fail("", std::string("cannot place the points: ") + err.what());
        }
        r.finish();
        continue;
      }
      const int seg = names.find(r, "segment", r.requiredText("segment"));
      const SkinDesc* sk = nullptr;
      for (const auto& s : md.skins)
        if (s.segment == seg) sk = &s;
      if (!sk) r.fail("segment", "has no [[skin]] to place points on");
      const int ways = (r.has("counts") ? 1 : 0) + (r.has("per_cm2") ? 1 : 0) + (r.has("total") || r.has("tpd_mm") ? 1 : 0);
      if (ways != 1)
        r.fail("", "needs exactly one of counts = { region = n, ... }, per_cm2 = { region = density, ... } and total = n with tpd_mm = { region = TPD, ... }");
      std::vector<contact::PlacedPoint> placed;
      try {
        if (r.has("counts")) {
          std::vector<std::pair<std::string, int>> counts;
          double total = static_cast<double>(md.tactile.size());
          for (const auto& [k, v] : *r.table("counts")) {
            auto i = v.as_integer();
            if (!i || i->get() < 0) r.fail("counts", "must give a count >= 0 for each region");
            total += static_cast<double>(i->get());
            pointBudget(r, "counts", total);
            counts.emplace_back(std::string(k.str()), static_cast<int>(i->get()));
          }
          placed = contact::placeByCount(sk->mesh, counts, seed);
        } else if (r.has("per_cm2")) {
          std::vector<std::pair<std::string, double>> dens;
          const std::vector<double> areas = contact::regionAreas(sk->mesh);
          double total = static_cast<double>(md.tactile.size());
          for (const auto& [k, v] : *r.table("per_cm2")) {
            const std::string region(k.str());
            dens.emplace_back(region, 1e4 * r.numberOf(v, "per_cm2", 0, 1e6, false, "points/cm^2"));
            for (std::size_t i = 0; i < sk->mesh.regions.size() && i < areas.size(); ++i)
              if (sk->mesh.regions[i] == region) total += areas[i] * dens.back().second;
            pointBudget(r, "per_cm2", total);
          }
          placed = contact::placeByDensity(sk->mesh, dens, seed);
        } else {
          // total = n, tpd_mm = { region = TPD (mm), ... } over every region of the skin: region
          // i gets its share of n by weight area_i / TPD_i² (M10 Fig. 6: density ∝ 1/TPD²),
          // largest remainder, so the shares sum to n exactly.
          if (!r.has("total")) r.fail("total", "is required with tpd_mm (the segment's number of points)");
          if (!r.has("tpd_mm")) r.fail("tpd_mm", "is required with total: { region = two-point threshold in mm, ... } for every region of the skin");
          const long total = r.integer("total", 0, 0, static_cast<long>(kMaxTactilePoints));
          pointBudget(r, "total", static_cast<double>(md.tactile.size()) + static_cast<double>(total));
          const std::vector<double> areas = contact::regionAreas(sk->mesh);
          std::vector<double> tpd(sk->mesh.regions.size(), 0.0);
          for (const auto& [k, v] : *r.table("tpd_mm")) {
            const std::string region(k.str());
            const auto it = std::find(sk->mesh.regions.begin(), sk->mesh.regions.end(), region);
            if (it == sk->mesh.regions.end()) {
              std::string known;
              for (const auto& x : sk->mesh.regions) known += (known.empty() ? "" : ", ") + x;
              r.fail("tpd_mm", "names region '" + excerpt(region) + "', which the skin of this segment does not have (it has: " + known + ")");
            }
            tpd[static_cast<std::size_t>(it - sk->mesh.regions.begin())] = r.numberOf(v, "tpd_mm", 0, 1e4, true, "mm");
          }
          std::vector<double> weight(tpd.size(), 0.0);
          for (std::size_t i = 0; i < tpd.size(); ++i) {
            if (!(tpd[i] > 0)) r.fail("tpd_mm", "has no value for region '" + sk->mesh.regions[i] + "' (every region of the skin needs one)");
            weight[i] = areas[i] / (tpd[i] * tpd[i]);
          }
          const std::vector<int> share = contact::apportion(weight, static_cast<int>(total));
          std::vector<std::pair<std::string, int>> counts;
          for (std::size_t i = 0; i < share.size(); ++i) counts.emplace_back(sk->mesh.regions[i], share[i]);
          placed = contact::placeByCount(sk->mesh, counts, seed);
        }
      } catch (const std::invalid_argument& err) {
        r.fail("", std::string("cannot place the points: ") + err.what());
      }
      r.finish();
      store(seg, sk->mesh, placed);
    }
  }
  e.finish();
}

// [self_contact]: the penalty of MODEL.md §2 between skins, its SDF grid, and the segment pairs
// that do not collide besides those joined by a joint.
void readSelfContact(Entry& e, ModelDescription& md, const Names& names) {
  SelfContactDesc& c = md.self_contact;
  c.enabled = e.flag("enabled", true);
  c.stiffness = e.number("stiffness", c.stiffness, 0, 1e12, false, "Pa/m");
  c.damping = e.number("damping", c.damping, 0, 1e3, false, "s/m");
  c.grid = e.number("grid", c.grid, 1e-5, 0.1, false, "m");
  c.margin = e.number("margin", 2 * c.grid, 0, 0.1, false, "m");
  if (c.margin < c.grid) e.fail("margin", "must be at least 'grid' (the grid needs a node outside the skin)");
  if (const toml::node* n = e.node("exclude")) {
    const std::string form = "must be a list of segment pairs, [[\"a\", \"b\"], ...]";
    const toml::array* a = n->as_array();
    if (!a) e.fail("exclude", form);
    for (const auto& pr : *a) {
      const toml::array* two = pr.as_array();
      if (!two || two->size() != 2 || !(*two)[0].as_string() || !(*two)[1].as_string()) e.fail("exclude", form);
      const int s0 = names.find(e, "exclude", (*two)[0].as_string()->get());
      const int s1 = names.find(e, "exclude", (*two)[1].as_string()->get());
      if (s0 < 0 || s1 < 0 || s0 == s1) e.fail("exclude", "pairs two different moving segments (not ground)");
      c.exclude.emplace_back(s0, s1);
    }
  }
  // The depth inside a skin is its signed distance: every skin must be closed.
  if (c.enabled)
    for (const SkinDesc& sk : md.skins) {
      std::string problem = contact::closedMeshProblem(sk.physicsMesh());
      if (!problem.empty())
        e.fail("", "needs closed skins, and segment '" + md.body.segments[static_cast<std::size_t>(sk.segment)].name +
                       "''s " + (sk.physics.triangles.empty() ? "" : "physics skin ") + "is not: " + problem);
    }
  e.finish();
}

void readCircuit(Entry& e, CircuitDesc& c) {
  c.ia_to_s0 = e.number("ia_to_s0", c.ia_to_s0, -100, 100);
  c.ia_to_alpha = e.number("ia_to_alpha", c.ia_to_alpha, -100, 100);
  c.ib_to_alpha = e.number("ib_to_alpha", c.ib_to_alpha, -100, 100);
  c.muscle_to_alpha = e.flag("muscle_to_alpha", c.muscle_to_alpha);
  c.alpha_to_gamma = e.number("alpha_to_gamma", c.alpha_to_gamma, -100, 100);
  c.alpha_fusimotor = e.number("alpha_fusimotor", c.alpha_fusimotor, -100, 100);
  c.gamma_fusimotor = e.number("gamma_fusimotor", c.gamma_fusimotor, -100, 100);
  c.s0_to_no = e.number("s0_to_no", c.s0_to_no, -1000, 1000);
  c.muscle_offset = e.number("muscle_offset", c.muscle_offset, -1000, 1000);
  c.afferent_delay = e.number("afferent_delay", c.afferent_delay, 0, 10, true, "s");
  c.efferent_delay = e.number("efferent_delay", c.efferent_delay, 0, 10, true, "s");
  e.finish();
}

ModelDescription describe(const toml::table& t, const std::string& origin, const std::string& base_dir) {
  ModelDescription md;
  md.origin = origin;
  Entry top(t, origin, "model file");
  Names names;
  names.segment["ground"] = -1;
  std::vector<FromSkin> from_skin;
  double uniform_density = 0;
  if (const toml::table* m = top.table("model")) {
    Entry me = top.sub(*m, "[model]");
    md.name = me.text("name", fs::path(origin).stem().string());
    md.body.gravity = me.vec3("gravity");
    // A preset's uniform density (gw20): every solid's mass from its volume at this density,
    // replacing the masses and densities the segments give (explicit mass/com/inertia stay).
    uniform_density = me.number("uniform_density", 0, 0, 1e6, true, "kg/m^3");
    me.finish();
  } else {
    md.name = fs::path(origin).stem().string();
  }
  if (const toml::array* a = top.tables("segment")) {
    for (const auto& n : *a) {
      const auto nm = n.as_table()->get_as<std::string>("name");
      Entry e = top.sub(*n.as_table(), "[[segment]] '" + (nm ? nm->get() : std::string("?")) + "'");
      readSegment(e, md, names, from_skin, uniform_density);
    }
  }
  if (md.body.segments.empty()) top.fail("segment", "is required: a model needs at least one [[segment]]");
  std::set<std::string> site_names;
  if (const toml::array* a = top.tables("site")) {
    for (const auto& n : *a) {
      Entry e = top.sub(*n.as_table(), "[[site]]");
      SiteDesc s;
      s.name = e.requiredText("name");
      if (!site_names.insert(s.name).second) e.fail("name", "= \"" + s.name + "\" is used by two sites");
      s.segment = names.find(e, "segment", e.requiredText("segment"));
      s.position = e.vec3("position");
      e.finish();
      md.sites.push_back(s);
    }
  }
  if (const toml::array* a = top.tables("skin")) {
    // The self-contact's surface meshes are built only for a model that has it on.
    const toml::node* scn = top.has("self_contact") ? top.node("self_contact") : nullptr;
    const toml::table* sct = scn ? scn->as_table() : nullptr;
    const toml::node* on = sct ? sct->get("enabled") : nullptr;
    const bool self_contact = sct && !(on && on->as_boolean() && !on->as_boolean()->get());
    for (const auto& n : *a) {
      Entry e = top.sub(*n.as_table(), "[[skin]]");
      readSkin(e, md, names, base_dir, self_contact);
    }
  }
  // Mass properties from closed skins: the volume at the given density (or the density that
  // gives the given mass), by the divergence theorem (contact/mass_properties.h).
  for (const FromSkin& fs_ : from_skin) {
    dynamics::Segment& seg = md.body.segments[fs_.segment];
    const SkinDesc* sk = nullptr;
    for (const auto& k : md.skins)
      if (k.segment == static_cast<int>(fs_.segment)) sk = &k;
    if (!sk) throw InputError(fs_.place + ".solid: shape \"skin\" needs a [[skin]] on segment '" + seg.name + "'");
    const std::string problem = contact::closedMeshProblem(sk->mesh);
    if (!problem.empty())
      throw InputError(fs_.place + ": shape \"skin\" needs a closed skin, and segment '" + seg.name + "''s is not: " + problem);
    try {
      const contact::MassProperties mp = fs_.density > 0 ? contact::meshMassProperties(sk->mesh, fs_.density)
                                                         : contact::massFromVolume(sk->mesh, fs_.mass);
      seg.mass = mp.mass;
      seg.com = mp.com;
      seg.inertia = mp.inertia;
    } catch (const std::invalid_argument& err) {
      throw InputError(fs_.place + ": " + err.what());
    }
  }
  if (const toml::table* u = top.table("uterus")) {
    Entry e = top.sub(*u, "[uterus]");
    md.uterus.enabled = true;
    md.uterus.radius = e.required("radius", 0, 100, true, "m");
    md.uterus.centre = e.vec3("centre");
    e.finish();
  }
  if (const toml::table* sc = top.table("self_contact")) { Entry e = top.sub(*sc, "[self_contact]"); readSelfContact(e, md, names); }
  if (const toml::table* tt = top.table("tactile")) {
    Entry e = top.sub(*tt, "[tactile]");
    readTactile(e, md, names);
  }
  if (const toml::array* a = top.tables("wrap")) {
    for (const auto& n : *a) {
      const auto nm = n.as_table()->get_as<std::string>("name");
      Entry e = top.sub(*n.as_table(), "[[wrap]] '" + (nm ? nm->get() : std::string("?")) + "'");
      readWrap(e, md, names);
    }
  }
  std::set<std::string> muscle_names;
  if (const toml::array* a = top.tables("muscle")) {
    for (const auto& n : *a) {
      const auto nm = n.as_table()->get_as<std::string>("name");
      Entry e = top.sub(*n.as_table(), "[[muscle]] '" + (nm ? nm->get() : std::string("?")) + "'");
      readMuscle(e, md, names, muscle_names);
    }
  }
  if (const toml::table* c = top.table("circuit")) {
    Entry e = top.sub(*c, "[circuit]");
    readCircuit(e, md.circuit);
  }
  top.finish();
  // Cross-checks: tactile points on skinned segments, in regions their skin has.
  for (std::size_t k = 0; k < md.tactile.size(); ++k) {
    const TactileDesc& tp = md.tactile[k];
    const SkinDesc* sk = nullptr;
    for (const auto& s : md.skins)
      if (s.segment == tp.segment) sk = &s;
    const std::string seg = md.body.segments[static_cast<std::size_t>(tp.segment)].name;
    if (!sk) throw InputError(origin + ": [tactile] point " + std::to_string(k) + " is on segment '" + seg + "', which has no [[skin]]");
    if (std::find(sk->mesh.regions.begin(), sk->mesh.regions.end(), tp.region) == sk->mesh.regions.end())
      throw InputError(origin + ": [tactile] point " + std::to_string(k) + ": region '" + tp.region +
                       "' is not a region of segment '" + seg + "''s skin");
  }
  if (!md.tactile.empty() && !md.uterus.enabled && md.skins.empty())
    throw InputError(origin + ": [tactile] points need a [[skin]]");
  return md;
}

}  // namespace

ModelDescription readModelText(const std::string& text, const std::string& origin, const std::string& base_dir) {
  const toml::table t = parseModelToml(text, origin);
  if (t.get("extends")) throw InputError(excerpt(origin) + ": 'extends' needs a model file, not text");
  return describe(t, origin, base_dir);
}

ModelDescription readModelFile(const std::string& path, const std::string& keyframe) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".xml" || ext == ".XML") return readMjcf(path, keyframe);
  if (!keyframe.empty()) throw InputError(excerpt(path) + ": 'model.keyframe' is for MJCF files");
  std::vector<std::string> chain;
  const toml::table t = loadWithBases(path, chain);
  return describe(t, path, fs::path(path).parent_path().string());
}

}  // namespace fetalsim::scenarios
