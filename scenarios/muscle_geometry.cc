#include "scenarios/muscle_geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "contact/mesh_query.h"
#include "dynamics/kinematics.h"

namespace fetalsim::scenarios {

dynamics::MuscleSpec muscleSpec(const ModelDescription& md, const MuscleDesc& m) {
  dynamics::MuscleSpec ms;
  ms.name = m.name;
  for (const MusclePointDesc& p : m.path) ms.path.push_back({p.segment, p.position});
  for (int w : m.wraps) {
    const WrapDesc& wd = md.wraps[static_cast<std::size_t>(w)];
    ms.wraps.push_back({wd.segment, wd.X_BS, wd.sphere ? muscles::WrapShape::Sphere : muscles::WrapShape::Cylinder, wd.radius});
  }
  ms.params.f_max = m.f_max;
  return ms;
}


namespace {
// The segments' poses at q, with the scratch that holds them (for velocities after).
struct Posed {
  decltype(std::declval<const dynamics::Multibody&>().makeScratch()) scratch;
  dynamics::BodyKinematics kin;
};
Posed posedAt(const dynamics::Multibody& mb, const std::vector<double>& q) {
  Posed p{mb.makeScratch(), {}};
  p.kin.resize(mb.segments());
  mb.setPositions(*p.scratch, 0.0, q.data(), p.kin);
  return p;
}
}  // namespace

std::vector<double> musclePathLengths(const ModelDescription& md, const dynamics::Multibody& mb, const std::vector<double>& q) {
  Posed posed = posedAt(mb, q);
  dynamics::BodyKinematics& kin = posed.kin;
  std::vector<double> L;
  for (const MuscleDesc& m : md.muscles) {
    double len = 0;
    dynamics::pathLengthAndRate(muscleSpec(md, m), kin, &len, nullptr);
    L.push_back(len);
  }
  return L;
}

std::vector<std::vector<MomentArm>> muscleMomentArms(const ModelDescription& md, const dynamics::Multibody& mb,
                                                     const std::vector<double>& q, double min_arm) {
  Posed posed = posedAt(mb, q);
  dynamics::BodyKinematics& kin = posed.kin;
  std::vector<double> u(mb.nu(), 0.0), qdot(mb.nq(), 0.0);
  std::vector<std::vector<MomentArm>> out(md.muscles.size());
  std::vector<dynamics::MuscleSpec> specs;
  for (const MuscleDesc& m : md.muscles) specs.push_back(muscleSpec(md, m));
  for (std::size_t k = 0; k < mb.nu(); ++k) {
    std::fill(u.begin(), u.end(), 0.0);
    u[k] = 1.0;
    mb.setVelocities(*posed.scratch, u.data(), kin, qdot.data());
    for (std::size_t j = 0; j < md.muscles.size(); ++j) {
      double len = 0, rate = 0;  // dL/dt at unit speed k
      dynamics::pathLengthAndRate(specs[j], kin, &len, &rate);
      if (std::abs(rate) > min_arm) out[j].push_back({k, -rate});
    }
  }
  return out;
}

std::vector<PathExcursion> musclePathExcursions(const ModelDescription& md, const dynamics::Multibody& mb,
                                                const std::vector<double>& q, double spacing) {
  Posed posed = posedAt(mb, q);
  dynamics::BodyKinematics& kin = posed.kin;
  // Each skin's bounding box in its segment's frame: a point outside it is not inside that skin.
  struct Box {
    Eigen::Vector3d lo, hi;
  };
  std::vector<Box> boxes;
  for (const SkinDesc& sk : md.skins) {
    Box b{Eigen::Vector3d::Constant(1e300), Eigen::Vector3d::Constant(-1e300)};
    for (const auto& v : sk.mesh.vertices) {
      b.lo = b.lo.cwiseMin(v);
      b.hi = b.hi.cwiseMax(v);
    }
    boxes.push_back(b);
  }
  auto local = [&](const SkinDesc& sk, const Eigen::Vector3d& p_W) {
    const auto s = static_cast<std::size_t>(sk.segment);
    return Eigen::Vector3d(kin.R_WB(s).transpose() * (p_W - kin.p_WB(s)));
  };
  auto outside = [&](const Eigen::Vector3d& p_W) {
    for (std::size_t i = 0; i < md.skins.size(); ++i) {
      const Eigen::Vector3d p = local(md.skins[i], p_W);
      if ((p.array() >= boxes[i].lo.array()).all() && (p.array() <= boxes[i].hi.array()).all() &&
          contact::insideClosedMesh(md.skins[i].mesh, p))
        return 0.0;
    }
    double d = std::numeric_limits<double>::infinity();
    for (const SkinDesc& sk : md.skins) d = std::min(d, contact::distanceToMesh(sk.mesh, local(sk, p_W)));
    return d;
  };
  std::vector<PathExcursion> out;
  for (const MuscleDesc& m : md.muscles) {
    const std::vector<Eigen::Vector3d> line = dynamics::pathPolyline(muscleSpec(md, m), kin);
    PathExcursion worst;
    for (std::size_t k = 0; k + 1 < line.size(); ++k) {
      const int n = std::max(1, static_cast<int>(std::ceil((line[k + 1] - line[k]).norm() / spacing)));
      for (int i = 0; i <= n; ++i) {
        const double f = static_cast<double>(i) / n;
        const double d = outside(line[k] + f * (line[k + 1] - line[k]));
        if (d > worst.outside) worst = {d, k, f};
      }
    }
    out.push_back(worst);
  }
  return out;
}

}  // namespace fetalsim::scenarios
