#pragma once
// The skin pressure field of the wall and the fluid (MODEL.md §2), as a bank over every face
// of every skin part. Per evaluation each face gets p = p_fluid + p_wall (pressure.h); its
// force −p·A·n acts at its centroid and is summed, per part, into one spatial force on the
// part's segment. Built once from the parts' meshes; evaluating it is const and allocation-free
// (the caller provides every output buffer). Self-contact (FCL) joins this field later.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "contact/pressure.h"
#include "contact/skin.h"

namespace fetalsim::contact {

struct PressureFieldParams {
  WallParams wall;
  Eigen::Vector3d wall_centre = Eigen::Vector3d::Zero();  ///< ground frame
  FluidParams fluid;
};

/// One part's segment motion, all in ground: the rotation R_WB (row-major 3×3, ground =
/// R_WB · segment), the origin p_WB, the angular velocity w_WB and the origin's velocity v_WB.
struct PartMotion {
  const double* R_WB = nullptr;  ///< 9 values
  const double* p_WB = nullptr;  ///< 3 values
  const double* w_WB = nullptr;  ///< 3 values
  const double* v_WB = nullptr;  ///< 3 values
};

class PressureField {
 public:
  /// The parts' meshes, in part order (segment frame; copied into face tables).
  explicit PressureField(const std::vector<const SkinMesh*>& parts);
  /// The parts' faces, in part order (segment frame): also points as faces of zero area
  /// (probeFaces, skin.h), whose pressure is the field's at the point.
  static PressureField ofFaces(const std::vector<std::vector<SkinFace>>& parts) { return PressureField(parts, nullptr); }

  std::size_t parts() const { return tables_.size(); }
  std::size_t faces() const { return faces_; }
  /// Global index of part `part`'s first face (faces are numbered part after part).
  std::size_t firstFace(std::size_t part) const { return first_face_[part]; }

  /// The field of one part moving with `m`: writes its faces' pressure (p_face, Pa: fluid and
  /// wall) and wall pressure (p_wall, Pa), starting at the part's first face, and the part's
  /// summed spatial force on its segment into force[6] (torque about the segment origin, then
  /// force; ground; N·m, N); with `wall_force`, p_wall·A of the faces outside the wall's sphere
  /// is added to *wall_force in face order. calcFluid and calcWall, summed.
  void calcPart(std::size_t part, const PartMotion& m, const PressureFieldParams& p, double* p_face,
                double* p_wall, double* force, double* wall_force = nullptr) const;
  /// The fluid alone (as calcPart without the wall): each face's fluid pressure into
  /// p_fluid (from the part's first face on) and the part's summed force into force[6].
  void calcFluid(std::size_t part, const PartMotion& m, const PressureFieldParams& p, double* p_fluid,
                 double* force) const;
  /// The wall alone (as calcPart without the fluid), at the cost of the faces near the wall:
  /// each face's wall pressure into p_wall (from the part's first face on), the part's summed
  /// force into force[6] (over the faces outside the wall's sphere only), and p_wall·A of those
  /// faces added to *wall_force (optional), and their elastic potential ½·E·δ²·A (δ the depth
  /// the pressure is computed from) to *wall_energy (optional). chunk_zero: the caller's flags, one per chunk of the
  /// part (chunks(part), from firstChunk(part) in a buffer of totalChunks()), true where the
  /// chunk's p_wall holds zeros from the caller's last call (then not rewritten); all false at
  /// first (null: none kept, zeros rewritten).
  void calcWall(std::size_t part, const PartMotion& m, const PressureFieldParams& p, double* p_wall, double* force,
                unsigned char* chunk_zero, double* wall_force = nullptr, double* wall_energy = nullptr) const;
  /// Faces per chunk (the last chunk of a part may hold fewer): chunk c of a part holds its
  /// faces [c·kChunkFaces, (c + 1)·kChunkFaces).
  static constexpr std::size_t kChunkFaces = 128;
  std::size_t chunks(std::size_t part) const { return (tables_[part].size + kChunk - 1) / kChunk; }
  std::size_t firstChunk(std::size_t part) const { return first_chunk_[part]; }
  std::size_t totalChunks() const { return chunks_; }
  /// The largest distance of a part's face centroids from its segment origin (m).
  double reach(std::size_t part) const { return reach_[part]; }

 private:
  PressureField(const std::vector<std::vector<SkinFace>>& parts, std::nullptr_t);
  // Per part, the faces as structure-of-arrays in the segment frame, built once: centroid c,
  // unit normal n, moment m = c × n, and area. Rows: cx cy cz nx ny nz mx my mz area.
  // Faces in runs of kChunk (in face order), each with a bounding sphere of its centroids
  // (centre x, y, z and radius), for the wall test of a part that reaches out of the uterus.
  static constexpr std::size_t kChunk = kChunkFaces;
  struct FaceTable {
    std::size_t size = 0;
    std::vector<double> data;  // 10 rows of size values
    std::vector<double> chunks;  // 4 per chunk
    const double* row(int k) const { return data.data() + static_cast<std::size_t>(k) * size; }
  };
  std::vector<FaceTable> tables_;
  std::vector<double> reach_;  // per part: max |centroid|
  std::vector<std::size_t> first_face_, first_chunk_;
  std::size_t faces_ = 0, chunks_ = 0;
};

}  // namespace fetalsim::contact
