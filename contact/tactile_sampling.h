#pragma once
// Tactile sampling (MODEL.md §3): each tactile point reads the pressure of the skin face it
// lies on. The point → face table is built once from the parts; sampling is a gather.

#include <cstddef>
#include <vector>

#include "contact/skin.h"

namespace fetalsim::contact {

/// One skin part for sampling: its mesh and its tactile points (each attached to a face).
struct SampledPart {
  const SkinMesh* mesh = nullptr;
  const std::vector<TactilePoint>* points = nullptr;
};

class TactileSampling {
 public:
  /// Points are numbered part after part, faces too (as in PressureField). Throws
  /// std::invalid_argument if a point is attached to no face of its part's mesh.
  explicit TactileSampling(const std::vector<SampledPart>& parts);

  std::size_t points() const { return point_face_.size(); }
  /// Global face index of point k.
  std::size_t face(std::size_t k) const { return point_face_[k]; }
  /// p_point[k] = p_face[face(k)] for every point.
  void sample(const double* p_face, double* p_point) const {
    for (std::size_t k = 0; k < point_face_.size(); ++k) p_point[k] = p_face[point_face_[k]];
  }

 private:
  std::vector<std::size_t> point_face_;
};

}  // namespace fetalsim::contact
