// The test actuator's torque shapes and the skin's hand-face contact measure (issue 9). The
// reducers against an offline computation from a stored fine series, and their checkpoints,
// are tests/cli/measures.sh.
#include <doctest/doctest.h>

#include <cmath>

#include "contact/shapes.h"
#include "dynamics/skin_block.h"
#include "dynamics/torque_actuator_block.h"

using namespace fetalsim;
using namespace fetalsim::dynamics;

namespace {
ScriptedTorque torque(TorqueShape shape) {
  ScriptedTorque s;
  s.name = "t";
  s.shape = shape;
  s.amplitude = 2.0;
  s.frequency = 2.0;
  s.start = 1.0;
  s.stop = 3.0;
  s.rise = 0.2;
  s.width = 0.1;
  return s;
}
}  // namespace

TEST_CASE("scripted torques: zero outside [start, stop], the shape inside, C1 at the edges") {
  for (TorqueShape shape : {TorqueShape::Step, TorqueShape::Sine, TorqueShape::Ramp, TorqueShape::Pulse}) {
    const ScriptedTorque s = torque(shape);
    CHECK(scriptedTorque(s, 0.99) == 0.0);
    CHECK(scriptedTorque(s, 3.0) == 0.0);
    CHECK(scriptedTorque(s, 5.0) == 0.0);
    // Value and slope continuous at the four edges of the envelope: central differences
    // across each edge agree with one-sided ones to O(h).
    const double h = 1e-6;
    for (double te : {1.0, 1.2, 2.8, 3.0}) {
      const double f0 = scriptedTorque(s, te - h), f1 = scriptedTorque(s, te + h);
      CHECK(std::fabs(f1 - f0) < 1e-4);
      const double left = (scriptedTorque(s, te - h) - scriptedTorque(s, te - 2 * h)) / h;
      const double right = (scriptedTorque(s, te + 2 * h) - scriptedTorque(s, te + h)) / h;
      CHECK(std::fabs(left - right) < 1e-3 * (1 + std::fabs(left)) + 1e-3);
    }
  }
  // Inside the plateau: the shapes themselves.
  CHECK(scriptedTorque(torque(TorqueShape::Step), 2.0) == doctest::Approx(2.0));
  CHECK(scriptedTorque(torque(TorqueShape::Sine), 1.5) == doctest::Approx(2.0 * std::sin(2 * M_PI * 2.0 * 0.5)).epsilon(1e-12));
  CHECK(scriptedTorque(torque(TorqueShape::Ramp), 2.0) == doctest::Approx(1.0));
  // Pulses: bumps of width 0.1 every 0.5 s, peak A at the middle (inside the envelope).
  CHECK(scriptedTorque(torque(TorqueShape::Pulse), 1.55) == doctest::Approx(2.0));
  CHECK(scriptedTorque(torque(TorqueShape::Pulse), 2.05) == doctest::Approx(2.0));
  CHECK(scriptedTorque(torque(TorqueShape::Pulse), 1.75) == 0.0);
  // rise = 0: a plain step at start; stop = 0: on to the end.
  ScriptedTorque s = torque(TorqueShape::Step);
  s.rise = 0;
  s.stop = 0;
  CHECK(scriptedTorque(s, 1.0) == 2.0);
  CHECK(scriptedTorque(s, 1e6) == 2.0);
}

TEST_CASE("the actuator adds its torques to the mobility forces, inconsistent times are refused") {
  ScriptedTorque a = torque(TorqueShape::Step), b = torque(TorqueShape::Step);
  a.mobility = 1;
  b.mobility = 1;
  b.amplitude = -0.5;
  TorqueActuatorBlock block({a, b});
  ForceBuffer out("actuator", 3, 2);
  EvalContext ctx;
  ctx.t = 2.0;
  block.forces(ctx, nullptr, out);
  CHECK(out.mobility[0] == 0.0);
  CHECK(out.mobility[1] == doctest::Approx(1.5));
  CHECK(out.mobility[2] == 0.0);
  for (double v : out.body) CHECK(v == 0.0);
  ScriptedTorque bad = torque(TorqueShape::Step);
  bad.stop = 1.3;  // before start + 2·rise
  CHECK_THROWS_WITH_AS(TorqueActuatorBlock({bad}), doctest::Contains("torque 't': stop"), std::invalid_argument);
  bad = torque(TorqueShape::Ramp);
  bad.stop = 0;
  CHECK_THROWS_WITH_AS(TorqueActuatorBlock({bad}), doctest::Contains("a ramp needs a stop"), std::invalid_argument);
}

TEST_CASE("hand-face contact: a hand face pressed by the head's face region, or a face-region face pressed by the hand") {
  // Segment 0 the head (regions face, scalp: the lower half of its faces is "face"), 1 and 2
  // the hands.
  SkinParams p;
  SkinPart head{0, contact::ellipsoidSkin(0.02, 0.02, 0.02, 12, 6, "face"), {}};
  head.mesh.regions = {"face", "scalp"};
  head.mesh.face_region.assign(head.mesh.faces.size(), 0);
  for (std::size_t f = head.mesh.faces.size() / 2; f < head.mesh.faces.size(); ++f) head.mesh.face_region[f] = 1;
  SkinPart left{1, contact::ellipsoidSkin(0.005, 0.002, 0.01, 8, 4, "palm"), {}};
  SkinPart right{2, contact::ellipsoidSkin(0.005, 0.002, 0.01, 8, 4, "palm"), {}};
  const std::size_t nh = head.mesh.faces.size(), nl = left.mesh.faces.size();
  p.parts = {head, left, right};
  p.measures.head = 0;
  p.measures.face_region = 0;
  p.measures.hands = {{"hand_left", 1}, {"hand_right", 2}};
  p.measures.segment_names = {"head", "hand_left", "hand_right"};
  p.self_contact = true;  // the measures read p_self on the faces the self-contact touched
  SkinBlock block(p);
  const auto groups = block.measureGroups();
  REQUIRE(groups[0].name == "contact");
  REQUIRE(groups[0].columns.size() == 9);
  CHECK(groups[0].columns[5] == "hfc_hand_left");
  CHECK(groups[0].columns[8] == "hfc_hand_right_force");
  auto wsb = block.makeWorkspace();
  auto& ws = static_cast<SkinWorkspace&>(*wsb);
  EvalContext ctx;
  ctx.workspace = wsb.get();
  std::vector<double> row(9);
  // p_self is set by hand below: the faces holding it are the self-contact's touched faces.
  auto eval = [&] {
    ws.self_scratch.n_touched = 0;
    for (std::size_t f = 0; f < ws.p_self.size(); ++f)
      if (ws.p_self[f] > 0) ws.self_scratch.touched[ws.self_scratch.n_touched++] = f;
    block.measure(0, ctx, nullptr, row.data());
    return row;
  };
  CHECK(eval() == std::vector<double>(9, 0.0));
  // A left-hand face pressed by the head's face region at 5 Pa: the left hand touches, with
  // force p·A; the threshold is 1 Pa, so 0.5 Pa would not count.
  const std::size_t f_left = nh + 3;
  ws.p_self[f_left] = 5.0;
  ws.self_other[f_left] = 0;
  ws.self_other_region[f_left] = 0;
  eval();
  CHECK(row[5] == 1.0);
  CHECK(row[6] == doctest::Approx(5.0 * p.parts[1].mesh.faces[3].area).scale(0));
  CHECK(row[7] == 0.0);
  CHECK(row[1] == doctest::Approx(0.5 * 5.0 * p.parts[1].mesh.faces[3].area).scale(0));
  CHECK(row[3] == 0.0);                                                  // no wall contact area
  CHECK(row[4] == doctest::Approx(0.5 * p.parts[1].mesh.faces[3].area).scale(0));  // the patch once
  // The same face pressed by the scalp instead: no hand-face contact (self-contact force stays).
  ws.self_other_region[f_left] = 1;
  eval();
  CHECK(row[5] == 0.0);
  CHECK(row[6] == 0.0);
  ws.p_self[f_left] = 0.5;
  ws.self_other_region[f_left] = 0;
  eval();
  CHECK(row[5] == 0.0);
  ws.p_self[f_left] = 0;
  // A face-region face of the head pressed by the right hand; a scalp face pressed by it does
  // not count.
  ws.p_self[nh - 1] = 3.0;  // a scalp face
  ws.self_other[nh - 1] = 2;
  eval();
  CHECK(row[7] == 0.0);
  ws.p_self[0] = 3.0;  // a face-region face
  ws.self_other[0] = 2;
  eval();
  CHECK(row[7] == 1.0);
  CHECK(row[5] == 0.0);
  CHECK(row[8] == 0.0);  // the force is counted on the hand's faces
  (void)nl;
}
