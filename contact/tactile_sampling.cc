#include "contact/tactile_sampling.h"

#include <stdexcept>

namespace fetalsim::contact {

TactileSampling::TactileSampling(const std::vector<SampledPart>& parts) {
  std::size_t faces = 0;
  for (const SampledPart& part : parts) {
    for (const TactilePoint& pt : *part.points) {
      if (pt.face < 0 || static_cast<std::size_t>(pt.face) >= part.mesh->faces.size())
        throw std::invalid_argument("skin: a tactile point is not attached to a face");
      point_face_.push_back(faces + static_cast<std::size_t>(pt.face));
    }
    faces += part.mesh->faces.size();
  }
}

}  // namespace fetalsim::contact
