#include "scenarios/posture_check.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "contact/mesh_query.h"
#include "dynamics/kinematics.h"
#include "scenarios/model_file.h"

namespace fetalsim::scenarios {
namespace {

// Joints on the tree path between segments a and b.
int jointsBetween(const dynamics::BodyDescription& body, int a, int b) {
  auto up = [&](int s) {
    std::vector<int> chain;
    for (; s >= 0; s = body.segments[static_cast<std::size_t>(s)].parent) chain.push_back(s);
    chain.push_back(-1);
    return chain;
  };
  const auto ua = up(a), ub = up(b);
  for (std::size_t i = 0; i < ua.size(); ++i)
    for (std::size_t j = 0; j < ub.size(); ++j)
      if (ua[i] == ub[j]) return static_cast<int>(i + j);
  return static_cast<int>(ua.size() + ub.size());
}

// The axis-aligned box of a mesh's vertices (its frame).
struct Box {
  Eigen::Vector3d lo, hi;
  bool contains(const Eigen::Vector3d& p) const {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
};
Box boxOf(const contact::SkinMesh& m) {
  Box b{Eigen::Vector3d::Constant(1e300), Eigen::Vector3d::Constant(-1e300)};
  for (const auto& v : m.vertices) {
    b.lo = b.lo.cwiseMin(v);
    b.hi = b.hi.cwiseMax(v);
  }
  return b;
}

// The vertices and face centroids (where the pressure field samples the skin) of skin `from`
// (pose X_from) inside skin `into` (pose X_into): the deepest one's distance to `into`'s
// surface, and how many.
void penetrate(const contact::SkinMesh& from, const Eigen::Isometry3d& X_from, const contact::SkinMesh& into,
               const Eigen::Isometry3d& X_into, const Box& box_into, PairPenetration& out) {
  const Eigen::Isometry3d X = X_into.inverse() * X_from;  // from's frame to into's
  auto test = [&](const Eigen::Vector3d& v) {
    const Eigen::Vector3d p = X * v;
    if (!box_into.contains(p) || !contact::insideClosedMesh(into, p)) return;
    out.depth = std::max(out.depth, contact::distanceToMesh(into, p));
    ++out.points;
  };
  for (const auto& v : from.vertices) test(v);
  for (const auto& f : from.faces) test(f.centroid);
}

const std::string& segName(const ModelDescription& md, int s) {
  return md.body.segments[static_cast<std::size_t>(s)].name;
}

}  // namespace

std::vector<Eigen::Isometry3d> initialPoses(const dynamics::Multibody& mb) {
  auto scratch = mb.makeScratch();
  std::vector<double> q(mb.nq()), u(mb.nu());
  mb.initialState(q.data(), u.data());
  dynamics::BodyKinematics kin;
  kin.resize(mb.segments());
  mb.setPositions(*scratch, 0.0, q.data(), kin);
  std::vector<Eigen::Isometry3d> X(mb.segments(), Eigen::Isometry3d::Identity());
  for (std::size_t s = 0; s < mb.segments(); ++s) {
    X[s].linear() = kin.R_WB(s);
    X[s].translation() = kin.p_WB(s);
  }
  return X;
}

PostureCheck checkInitialPosture(const ModelDescription& md, const dynamics::Multibody& mb, bool self) {
  const auto X = initialPoses(mb);
  PostureCheck pc;
  if (md.uterus.enabled)
    for (const SkinDesc& sk : md.skins) {
      SkinWallFit f;
      f.segment = sk.segment;
      for (const auto& v : sk.mesh.vertices)
        f.farthest = std::max(f.farthest, (X[static_cast<std::size_t>(sk.segment)] * v - md.uterus.centre).norm());
      f.excess = std::max(0.0, f.farthest - md.uterus.radius);
      pc.wall.push_back(f);
    }
  if (!self) return pc;
  std::vector<Box> boxes;
  for (const SkinDesc& sk : md.skins) boxes.push_back(boxOf(sk.mesh));
  for (std::size_t i = 0; i < md.skins.size(); ++i)
    for (std::size_t j = 0; j < md.skins.size(); ++j) {
      const SkinDesc &A = md.skins[i], &B = md.skins[j];
      if (A.segment >= B.segment) continue;
      PairPenetration p;
      p.a = A.segment;
      p.b = B.segment;
      p.joints = jointsBetween(md.body, p.a, p.b);
      if (p.joints < 2) continue;
      const auto &XA = X[static_cast<std::size_t>(p.a)], &XB = X[static_cast<std::size_t>(p.b)];
      penetrate(A.mesh, XA, B.mesh, XB, boxes[j], p);
      penetrate(B.mesh, XB, A.mesh, XA, boxes[i], p);
      pc.pairs.push_back(p);
    }
  return pc;
}

std::string describePostureCheck(const ModelDescription& md, const PostureCheck& pc) {
  std::ostringstream os;
  char line[256];
  if (!pc.wall.empty()) {
    std::snprintf(line, sizeof line,
                  "fit in the uterus (radius %.4g m) in the initial posture: farthest skin point per segment\n",
                  md.uterus.radius);
    os << line;
    double worst = 0;
    for (const SkinWallFit& f : pc.wall) {
      worst = std::max(worst, f.excess);
      std::snprintf(line, sizeof line, "  %-16s %.4f m", segName(md, f.segment).c_str(), f.farthest);
      os << line;
      if (f.excess > 0) {
        std::snprintf(line, sizeof line, "  outside the wall by %.2f mm", 1e3 * f.excess);
        os << line;
      }
      os << "\n";
    }
    std::snprintf(line, sizeof line, "  deepest: %.2f mm outside the wall\n", 1e3 * worst);
    os << line;
  }
  if (pc.pairs.empty()) return os.str();
  os << "self-penetration in the initial posture (skin vertices and face centroids inside another segment's skin; pairs not joined by a joint):\n";
  int shown = 0;
  for (const PairPenetration& p : pc.pairs) {
    if (p.points == 0) continue;
    std::snprintf(line, sizeof line, "  %-16s %-16s %d joints apart  %.2f mm deep (%d vertices and face centroids)\n",
                  segName(md, p.a).c_str(), segName(md, p.b).c_str(), p.joints, 1e3 * p.depth, p.points);
    os << line;
    ++shown;
  }
  if (shown == 0) os << "  none\n";
  return os.str();
}

void writeInitialSkins(const ModelDescription& md, const dynamics::Multibody& mb, const std::string& obj_path) {
  const auto X = initialPoses(mb);
  std::ofstream out(obj_path);
  if (!out) throw std::runtime_error("cannot write '" + obj_path + "'");
  char line[128];
  std::size_t base = 1;
  for (const SkinDesc& sk : md.skins) {
    const auto& Xs = X[static_cast<std::size_t>(sk.segment)];
    for (const auto& v : sk.mesh.vertices) {
      const Eigen::Vector3d w = Xs * v;
      std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", w.x(), w.y(), w.z());
      out << line;
    }
    int current = -2;
    for (std::size_t f = 0; f < sk.mesh.triangles.size(); ++f) {
      const int r = sk.mesh.face_region.empty() ? 0 : sk.mesh.face_region[f];
      if (r != current) {
        out << "g " << segName(md, sk.segment) << "." << (sk.mesh.regions.empty() ? "skin" : sk.mesh.regions[static_cast<std::size_t>(r)])
            << "\n";
        current = r;
      }
      const auto& t = sk.mesh.triangles[f];
      out << "f " << base + static_cast<std::size_t>(t[0]) << " " << base + static_cast<std::size_t>(t[1]) << " "
          << base + static_cast<std::size_t>(t[2]) << "\n";
    }
    base += sk.mesh.vertices.size();
  }
  if (!out.flush()) throw std::runtime_error("cannot write '" + obj_path + "'");
}

void writeTactilePoints(const ModelDescription& md, const dynamics::Multibody& mb, const std::string& csv_path) {
  const auto X = initialPoses(mb);
  std::ofstream out(csv_path);
  if (!out) throw std::runtime_error("cannot write '" + csv_path + "'");
  out << "index,segment,region,face,x,y,z,X,Y,Z\n";
  char line[256];
  std::size_t index = 0;
  for (const SkinDesc& sk : md.skins) {
    std::vector<contact::TactilePoint> pts;
    std::vector<const TactileDesc*> descs;
    for (const TactileDesc& t : md.tactile)
      if (t.segment == sk.segment) {
        contact::TactilePoint p;
        p.position = t.position;
        pts.push_back(p);
        descs.push_back(&t);
      }
    contact::attachToFaces(sk.mesh, pts);
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const Eigen::Vector3d w = X[static_cast<std::size_t>(sk.segment)] * pts[k].position;
      std::snprintf(line, sizeof line, "%zu,%s,%s,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", index++, segName(md, sk.segment).c_str(),
                    descs[k]->region.c_str(), pts[k].face, pts[k].position.x(), pts[k].position.y(), pts[k].position.z(), w.x(),
                    w.y(), w.z());
      out << line;
    }
  }
  if (!out.flush()) throw std::runtime_error("cannot write '" + csv_path + "'");
}

std::string selfPenetrationReport(const std::string& model_file) {
  const ModelDescription md = readModelFile(model_file);
  const dynamics::Multibody mb(md.body);
  PostureCheck pc = checkInitialPosture(md, mb, true);
  pc.wall.clear();
  return describePostureCheck(md, pc);
}

void writeInitialDump(const std::string& model_file, const std::string& obj_path, const std::string& csv_path,
                      bool straight) {
  ModelDescription md = readModelFile(model_file);
  if (straight)
    for (auto& s : md.body.segments) {
      s.initial_rotation.setZero();
      s.initial_angles.setZero();
      s.initial_translation.setZero();
    }
  const dynamics::Multibody mb(md.body);
  if (!obj_path.empty()) writeInitialSkins(md, mb, obj_path);
  if (!csv_path.empty()) writeTactilePoints(md, mb, csv_path);
}

}  // namespace fetalsim::scenarios
