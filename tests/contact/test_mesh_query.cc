// Point queries on closed meshes: inside by ray parity, distance to the surface.
#include <doctest/doctest.h>

#include "contact/mesh_query.h"
#include "contact/shapes.h"

using namespace fetalsim::contact;

TEST_CASE("insideClosedMesh and distanceToMesh on an ellipsoid and a capsule") {
  const SkinMesh e = ellipsoidSkin(0.02, 0.03, 0.025, 48, 24, "s");
  CHECK(insideClosedMesh(e, {0, 0, 0}));
  CHECK(insideClosedMesh(e, {0.019, 0, 0}));
  CHECK_FALSE(insideClosedMesh(e, {0.021, 0, 0}));
  CHECK_FALSE(insideClosedMesh(e, {0, 0, 0.03}));
  CHECK(insideClosedMesh(e, {0.0, 0.0, 0.024}));
  // Vertices of the mesh lie on the surface; the poles exactly.
  CHECK(distanceToMesh(e, {0, 0, 0.035}) == doctest::Approx(0.010).epsilon(1e-9));
  CHECK(distanceToMesh(e, {0, 0, 0.0}) == doctest::Approx(0.02).epsilon(0.01));
  const SkinMesh c = capsuleSkin(0.01, 0.04, 32, 4, 8, "s");
  CHECK(insideClosedMesh(c, {0, 0, 0.028}));
  CHECK_FALSE(insideClosedMesh(c, {0, 0, 0.031}));
  CHECK_FALSE(insideClosedMesh(c, {0.0099, 0.0099, 0}));
  CHECK(distanceToMesh(c, {0, 0, 0.05}) == doctest::Approx(0.02).epsilon(1e-9));
}
