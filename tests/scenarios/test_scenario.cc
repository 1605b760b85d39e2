// Scenario parsing: every kind of bad input is an InputError whose message names the file, the
// key and what is allowed; overrides go through the same checks; the resolved scenario reads
// back to the same values.
#include <doctest/doctest.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <string>

#include "scenarios/input_limits.h"
#include "scenarios/models.h"
#include "scenarios/scenario.h"
#include "dynamics/spinal_circuit_block.h"
#include "dynamics/muscle_bank_block.h"
#include "neuro/oscillator.h"
#include "dynamics/rest_state.h"
#include "dynamics/simulation.h"
#include <random>
#include "tests/temp_dir.h"

using namespace fetalsim::scenarios;

namespace {
std::string errorOf(const std::string& toml) {
  try {
    Scenario::fromString(toml, "bad.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }
}  // namespace

TEST_CASE("malformed TOML names the file, line and column") {
  const std::string e = errorOf("[solver]\nrtol = = 3\n");
  CHECK(contains(e, "bad.toml:2:"));
  CHECK(contains(e, "malformed TOML"));
}

TEST_CASE("an unknown key is rejected with its full name") {
  const std::string e = errorOf("[solver]\nrtoll = 1e-6\n");
  CHECK(contains(e, "bad.toml"));
  CHECK(contains(e, "'solver.rtoll'"));
  CHECK(contains(e, "unknown"));
}

TEST_CASE("an out-of-range value names the key and the allowed range") {
  const std::string e = errorOf("[solver]\nrtol = 2.0\n");
  CHECK(contains(e, "'solver.rtol'"));
  CHECK(contains(e, "out of range"));
  CHECK(contains(e, "[1e-14, 0.1]"));
  // Ranges open at 0 start at 1e-9 (docs/choices.md): 0, 1e-320 and 1e-10 are all refused.
  CHECK(contains(errorOf("[run]\nduration = 0.0\n"), "[1e-09, 1e+07]"));
  CHECK(contains(errorOf("[run]\nduration = 1e-320\n"), "[1e-09, 1e+07]"));
  CHECK(contains(errorOf("[run]\nduration = 1e-10\n"), "out of range"));
  CHECK(errorOf("[run]\nduration = 1e-9\n").empty());
  CHECK(contains(errorOf("[model]\nkind = \"fetus\"\n"), "one of \"body\""));
  CHECK(contains(errorOf("[solver]\nmax_steps = 2.5\n"), "an integer"));
  CHECK(contains(errorOf("[learning]\nenabled = 1\n"), "true or false"));
}

TEST_CASE("a missing scenario file is an InputError naming the path") {
  try {
    Scenario::fromFile("/nonexistent/scenario.toml");
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(contains(e.what(), "/nonexistent/scenario.toml"));
  }
}

TEST_CASE("--set overrides with TOML values or bare words, checked like the file") {
  Scenario sc = Scenario::fromString("[solver]\nrtol = 1e-6\n", "s.toml");
  sc.set("solver.rtol=1e-9");
  CHECK(sc.number("solver.rtol") == 1e-9);
  sc.set("solver.method=bdf");  // a bare word is a string
  CHECK(sc.text("solver.method") == "bdf");
  sc.set("solver.max_order=3");
  CHECK(sc.integer("solver.max_order") == 3);
  CHECK_THROWS_AS(sc.set("solver.rtol=7"), InputError);
  CHECK_THROWS_AS(sc.set("nonsense=1"), InputError);
  CHECK_THROWS_AS(sc.set("novalue"), InputError);
  CHECK(sc.isDefault("solver.atol"));
  CHECK_FALSE(sc.isDefault("solver.rtol"));
}

TEST_CASE("the resolved scenario reads back to identical values") {
  Scenario a = Scenario::fromString("[model]\nkind = \"delay_equation\"\n[delay]\ndelay = 0.3\n", "a.toml");
  a.set("solver.rtol=1.2345678901234567e-7");
  a.set("run.seed=42");
  Scenario b = Scenario::fromString(a.toToml(), "resolved");
  // Every key, in the text after the header line (which names the source).
  CHECK(b.toToml().substr(b.toToml().find('\n')) == a.toToml().substr(a.toToml().find('\n')));
  CHECK(b.number("solver.rtol") == a.number("solver.rtol"));
  CHECK(b.integer("run.seed") == 42);
}

TEST_CASE("a model that cannot be built is an InputError naming the key") {
  Scenario sc = Scenario::fromString("[model]\nkind = \"delay_equation\"\n[solver]\nmax_step = 2.0\n", "d.toml");
  try {
    compile(sc);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(contains(e.what(), "'solver.max_step'"));
    CHECK(contains(e.what(), "smallest delay"));
  }
}

TEST_CASE("output groups: rates their owners declare unless set, a key naming no group of the model is refused") {
  const std::string chain = "[model]\nfile = \"" + std::string(FETALSIM_MODEL_DIR) + "/simple/uniform.toml\"\n";
  Scenario sc = Scenario::fromString(chain + "[output.circuit]\nrate = 3.0\n", "g.toml");
  auto cm = compile(sc);
  const auto& groups = cm.engine->outputGroups();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    CAPTURE(groups[g].name);
    // The owners' declared defaults (README "Output groups"): the measures' grids and the
    // low-rate groups, and 100 Hz for the rest.
    const std::map<std::string, double> declared = {
        {"circuit", 3.0},        {"muscles", 10.0},      {"skin", 0.0},           {"circuit_params", 0.01},
        {"jerk_windows", 0.0},   {"contact_windows", 1000.0}, {"segment_forces", 10.0}, {"touch", 0.0},
        {"touch_regions", 10.0}, {"poses", 10.0}};
    const double want = declared.count(groups[g].name) ? declared.at(groups[g].name) : 100.0;
    CHECK(cm.settings.sampling[g].rate == want);
  }
  // The resolved scenario lists every group's rate, and reads back to the same sampling.
  resolveOutputKeys(sc, cm);
  const Scenario back = Scenario::fromString(sc.toToml(), "resolved");
  CHECK(back.number("output.skin.rate") == 0.0);
  CHECK(back.number("output.circuit.rate") == 3.0);
  CHECK(back.number("output.circuit_params.rate") == 0.01);
  const std::string e = [&] {
    try {
      compile(Scenario::fromString(chain + "[output.contacts]\nrate = 1.0\n", "g.toml"));
    } catch (const InputError& err) {
      return std::string(err.what());
    }
    return std::string();
  }();
  CHECK(contains(e, "'output.contacts.rate'"));
  CHECK(contains(e, "no output group 'contacts'"));
  CHECK(contains(e, "q, u, energy, sites, jerk_windows, muscles, circuit, skin, circuit_params, contact"));
  CHECK(contains(errorOf("[output.q]\nrate = -1.0\n"), "'output.q.rate' = -1.0 is out of range"));
}

TEST_CASE("subnormal numbers are refused for every number key") {
  CHECK(contains(errorOf("[solver]\nmax_step = 1e-320\n"), "not subnormal"));
  CHECK(contains(errorOf("[delay]\ngain = -4e-310\n"), "not subnormal"));
  CHECK(errorOf("[solver]\nmax_step = 0.0\n").empty());
  CHECK(errorOf("[delay]\ngain = 2.3e-308\n").empty());
}

TEST_CASE("a table, an array or a date where a value is expected is refused naming the key") {
  CHECK(contains(errorOf("[solver]\nrtol = {}\n"), "'solver.rtol' expects a value"));
  CHECK(contains(errorOf("[solver.rtol]\n"), "'solver.rtol' expects a value"));
  CHECK(contains(errorOf("solver = {}\n"), "empty table"));
  CHECK(contains(errorOf("[solver]\nrtol = [1e-6]\n"), "not an array"));
  CHECK(contains(errorOf("[run]\nduration = 07:32:00\n"), "not a time"));
  CHECK(contains(errorOf("[nosuch]\n"), "'nosuch' is unknown"));
  CHECK(contains(errorOf("[output.q.x]\n"), "'output.q.x' is unknown"));
  // Tables that hold keys, inline or not, are fine, empty or not.
  CHECK(errorOf("[solver]\n[output.q]\n").empty());
  CHECK(errorOf("solver = { rtol = 1e-6 }\noutput.q.rate = 10\n").empty());
}

TEST_CASE("one --set is one line and one key") {
  Scenario sc;
  CHECK_THROWS_WITH_AS(sc.set("run.duration=1\nrun.seed=2"), doctest::Contains("holds a line break"), InputError);
  CHECK_THROWS_WITH_AS(sc.set("run.duration=1\r"), doctest::Contains("holds a line break"), InputError);
  CHECK_THROWS_WITH_AS(sc.set("run.seed=" + std::string(70000, '1')), doctest::Contains("longer than the limit"), InputError);
  CHECK(sc.number("run.duration") == 10.0);
}

TEST_CASE("integer keys: exact up to int64, beyond it out of range as written") {
  Scenario sc;
  sc.setText("run.seed", "8999999999999999", "--seed");
  CHECK(sc.integer("run.seed") == 8999999999999999);
  CHECK(contains(sc.toToml(), "seed = 8999999999999999 "));
  CHECK_THROWS_WITH_AS(sc.setText("run.seed", "99999999999999999999", "--seed"),
                       doctest::Contains("= 99999999999999999999 is out of range: must be an integer in [0, 9000000000000000]"),
                       InputError);
  CHECK_THROWS_WITH_AS(sc.setText("run.seed", "9000000000000001", "--seed"), doctest::Contains("out of range"), InputError);
  CHECK_THROWS_WITH_AS(sc.setText("run.seed", "-1", "--seed"), doctest::Contains("= -1 is out of range"), InputError);
}

TEST_CASE("strings are written to the resolved scenario as TOML strings") {
  Scenario a;
  a.set("model.file=/tmp/a \"quoted\" \\ name.toml");  // a bare word with quotes and a backslash
  a.set("model.keyframe=\"tab\\there\"");
  Scenario b = Scenario::fromString(a.toToml(), "resolved");
  CHECK(b.text("model.file") == a.text("model.file"));
  CHECK(b.text("model.keyframe") == "tab\there");
}

TEST_CASE("too deep or too large TOML is refused before it is parsed") {
  std::string deep;
  for (int i = 0; i < 50000; ++i) deep += "a.";
  CHECK(contains(errorOf(deep + "a = 1\n"), "bad.toml:1: nested deeper than 64"));
  std::string ok_key;  // 64 levels: the limit
  for (int i = 0; i < 63; ++i) ok_key += "a.";
  CHECK(contains(errorOf(ok_key + "a = 1\n"), "is unknown"));
  CHECK(contains(errorOf(ok_key + "a.a = 1\n"), "nested deeper"));
  // Dots and brackets in strings, comments and values do not count.
  const std::string text = "# a.b.c.d [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\n"
                           "[model]\nfile = \"" + std::string(100, '.') + std::string(100, '[') + "\"\n" +
                           "keyframe = '''\n" + std::string(100, '{') + "'''\n" + "[delay]\nz0 = 1.5\n";
  CHECK(errorOf(text).empty());
  CHECK(contains(errorOf("[run]\nx = " + std::string(65, '[') + "\n"), "bad.toml:2: nested deeper"));
  CHECK(contains(errorOf("a = " + std::string(40, '[') + "{b." + std::string(30, '[')), "nested deeper"));
  CHECK(contains(errorOf(std::string((1 << 20) + 1, '#')), "larger than the limit"));
}

TEST_CASE("user text in messages is cut to 200 bytes and kept on one line") {
  CHECK(excerpt("a\nb\t\x01") == "a\\nb\\t\\x01");
  CHECK(excerpt(std::string(1000, 'x')) == std::string(200, 'x') + "… (1000 bytes in all)");
  // Not inside a UTF-8 character: "é" is two bytes; byte 200 starts one.
  std::string accents = "x";
  for (int i = 0; i < 150; ++i) accents += "é";
  CHECK(excerpt(accents) == accents.substr(0, 199) + "… (301 bytes in all)");
  const std::string e = errorOf("[model]\nkind = \"" + std::string(100000, 'y') + "\"\n");
  CHECK(e.size() < 500);
  CHECK(contains(e, "… (100002 bytes in all)"));
}

TEST_CASE("solver.atol_scale and solver.block_atol: per-state absolute tolerances from the blocks' magnitudes") {
  const std::string model = "[model]\nfile = \"" + std::string(FETALSIM_MODEL_DIR) + "/simple/uniform.toml\"\n";
  // Unset: one scalar atol (CVODE's scalar tolerance).
  CHECK(compile(Scenario::fromString(model, "a.toml")).settings.solver.atol_per_state.empty());
  Scenario sc = Scenario::fromString(model + "[solver]\natol_scale = 1e-6\nblock_atol = \"skin = 1e-4, q=2e-7\"\n", "a.toml");
  auto cm = compile(sc);
  const auto& e = *cm.engine;
  const auto& atol = cm.settings.solver.atol_per_state;
  REQUIRE(atol.size() == e.stateSize());
  const auto scales = e.stateScales();
  for (std::size_t i = 0; i < e.numBlocks(); ++i) {
    const fetalsim::dynamics::Slice s = e.blockSlice(i);
    CAPTURE(e.block(i).name());
    for (std::size_t k = s.offset; k < s.offset + s.size; ++k)
      CHECK(atol[k] == doctest::Approx(e.block(i).name() == "skin" ? 1e-4 : 1e-6 * scales[k]).epsilon(1e-15));
  }
  CHECK(atol[e.qSlice().offset] == 2e-7);
  CHECK(atol[e.uSlice().offset] == doctest::Approx(1e-6));
  // The muscles' activation rates (pulses/s, up to 150) get a larger atol than their
  // activations: the magnitudes differ.
  const std::size_t m = [&] {
    for (std::size_t i = 0; i < e.numBlocks(); ++i)
      if (e.block(i).name() == "muscles") return i;
    return std::size_t(0);
  }();
  REQUIRE(e.block(m).name() == "muscles");
  CHECK(atol[e.blockSlice(m).offset] > 10 * atol[e.blockSlice(m).offset + 1]);
  // Bad entries name the key and what is wrong.
  for (const auto& [spec, what] : std::vector<std::pair<std::string, std::string>>{
           {"nerves=1e-6", "no block 'nerves'"}, {"skin", "not name=value"}, {"skin=abc", "must be a number"},
           {"skin=2", "must be a number"}, {"skin=1e-6x", "must be a number"}}) {
    CAPTURE(spec);
    try {
      compile(Scenario::fromString(model + "[solver]\nblock_atol = \"" + spec + "\"\n", "b.toml"));
      FAIL("no error");
    } catch (const InputError& err) {
      CHECK(contains(err.what(), "'solver.block_atol'"));
      CHECK(contains(err.what(), what));
    }
  }
}

TEST_CASE("solver.linear_solver = block needs a body") {
  try {
    compile(Scenario::fromString("[model]\nkind = \"delay_equation\"\n[solver]\nmethod = \"bdf\"\nlinear_solver = \"block\"\n", "d.toml"));
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(contains(e.what(), "'solver.linear_solver'"));
  }
}

TEST_CASE("solver.linear_solver = structured: needs a body, and a bad solver name is refused naming the key") {
  for (const char* ls : {"block", "structured"}) {
    CAPTURE(ls);
    try {
      compile(Scenario::fromString(std::string("[model]\nkind = \"delay_equation\"\n[solver]\nmethod = \"bdf\"\n"
                                               "linear_solver = \"") + ls + "\"\n", "d.toml"));
      FAIL("no error");
    } catch (const InputError& e) {
      CHECK(contains(e.what(), "'solver.linear_solver'"));
      CHECK(contains(e.what(), ls));
    }
  }
  for (const char* key : {"linear_solver", "preconditioner"}) {
    CAPTURE(key);
    try {
      Scenario::fromString(std::string("[model]\nkind = \"delay_equation\"\n[solver]\n") + key + " = \"structurd\"\n",
                           "d.toml");
      FAIL("no error");
    } catch (const InputError& e) {
      CHECK(contains(e.what(), std::string("'solver.") + key + "'"));
      CHECK(contains(e.what(), "structured"));  // the message lists the choices
    }
  }
}

TEST_CASE("neuro.muscle_to_alpha: the model file's reading unless the scenario chooses one") {
  const std::string model = std::string(FETALSIM_MODEL_DIR) + "/examples/arm.toml";  // [circuit] muscle_to_alpha = false
  auto gains = [&](const std::string& value) {
    Scenario sc = Scenario::fromString("[model]\nfile = \"" + model + "\"\n", "test");
    if (!value.empty()) sc.set("neuro.muscle_to_alpha=" + value);
    const CompiledModel cm = compile(sc);
    for (std::size_t i = 0; i < cm.engine->numBlocks(); ++i)
      if (const auto* c = dynamic_cast<const fetalsim::dynamics::SpinalCircuitBlock*>(&cm.engine->block(i)))
        return std::make_pair(c->params().gains.ia_to_alpha, c->params().gains.ib_to_alpha);
    FAIL("no circuit");
    return std::make_pair(0.0, 0.0);
  };
  CHECK(gains("") == std::make_pair(0.0, 0.0));
  CHECK(gains("model") == std::make_pair(0.0, 0.0));
  CHECK(gains("off") == std::make_pair(0.0, 0.0));
  CHECK(gains("on") == std::make_pair(0.04, -1.0));  // KS06's, MODEL.md §5.3
  Scenario bad = Scenario::fromString("[model]\nfile = \"" + model + "\"\n", "test");
  CHECK_THROWS_AS(bad.set("neuro.muscle_to_alpha=yes"), InputError);
}

TEST_CASE("a start at rest: slack natural lengths and the oscillators at their fixed point") {
  const std::string model = std::string(FETALSIM_MODEL_DIR) + "/examples/arm.toml";
  auto build = [&](const std::vector<std::string>& sets) {
    Scenario sc = Scenario::fromString("[model]\nfile = \"" + model + "\"\n", "test");
    for (const auto& s : sets) sc.set(s);
    return compile(sc);
  };
  const CompiledModel a = build({}), b = build({"muscles.natural_length=slack", "neuro.osc_start=rest"});
  const auto* ma = dynamic_cast<const fetalsim::dynamics::MuscleBankBlock*>(&a.engine->block(0));
  const auto* mb = dynamic_cast<const fetalsim::dynamics::MuscleBankBlock*>(&b.engine->block(0));
  REQUIRE(ma);
  REQUIRE(mb);
  for (std::size_t j = 0; j < ma->params().muscles.size(); ++j) {
    const double l0 = ma->params().muscles[j].params.l0, slack = mb->params().muscles[j].params.l0;
    CHECK(slack == doctest::Approx(l0 / 0.72).epsilon(1e-15));
    // In the initial posture the slack muscle sits at x = 0.05·l = 0.036: no passive force.
    CHECK(fetalsim::muscles::muscleForce(mb->params().muscles[j].params, 0.0, l0 / slack, 0.0) == doctest::Approx(0.0).scale(1.0));
    CHECK(fetalsim::muscles::muscleForce(ma->params().muscles[j].params, 0.0, 1.0, 0.0) > 0.02 * ma->params().muscles[j].params.f_max);
  }
  // The oscillators start at the fixed point for I_muscle = 20 (y_NO about 0.008), v within the jitter.
  std::mt19937_64 rng(3);
  const auto& circuit = b.engine->block(1);
  std::vector<double> y(circuit.stateSize());
  circuit.initialState(rng, y.data());
  fetalsim::neuro::OscillatorParams op = dynamic_cast<const fetalsim::dynamics::SpinalCircuitBlock&>(circuit).params().oscillator;
  double v = 0, u = 0;
  fetalsim::neuro::oscillatorRest(op, 0.0, 20.0, &v, &u);
  const std::size_t n = y.size() / fetalsim::dynamics::SpinalCircuitBlock::kStates;
  for (std::size_t j = 0; j < n; ++j) {
    const double* s = y.data() + fetalsim::dynamics::SpinalCircuitBlock::kStates * j;
    CHECK(std::abs(s[6] - v) <= 0.005);  // v, u: the unit's last two states
    CHECK(s[7] == u);
  }
}

TEST_CASE("the quiescent unit: MODEL.md §5.2's resting spindle, S0 and silent oscillator") {
  // MODEL.md §4.3 and §5.2: at l = 1 with no drive Ia ≈ 48 pulses/s (0.32 normalised), S0 ≈
  // 0.08, I_muscle ≈ 17, and the oscillator rests there (no fusimotor drive).
  fetalsim::dynamics::UnitRestInputs in;
  in.gains.ia_to_alpha = 0.04;
  in.gains.ib_to_alpha = -1.0;
  in.alpha_fusimotor = in.gamma_fusimotor = 0.0;
  const fetalsim::dynamics::UnitRest r0 = fetalsim::dynamics::quiescentUnit(in);
  CHECK(r0.ia == doctest::Approx(0.32).epsilon(0.05));
  CHECK(r0.y_s0 == doctest::Approx(0.25 * r0.ia).epsilon(1e-12));
  CHECK(r0.i_muscle == doctest::Approx(17.0).epsilon(0.03));
  CHECK(r0.oscillator_stable);
  // With the unit's own fusimotor drive (MODEL.md §4.3) the spindle is more sensitive: a higher
  // Ia, a lower I_muscle, still above the onset of oscillation (about 4.5).
  in.alpha_fusimotor = 0.5;
  in.gamma_fusimotor = 1.0;
  const fetalsim::dynamics::UnitRest r = fetalsim::dynamics::quiescentUnit(in);
  CHECK(r.ia > r0.ia);
  CHECK(r.i_muscle > 5.0);
  CHECK(r.oscillator_stable);
  // A fixed point: α's input from the oscillator, Ia and Ib is α's rate (to the bisection's 1e-14).
  const double alpha_in = fetalsim::neuro::oscillatorOutput(r.v) + 0.04 * r.ia - r.ib;
  CHECK(r.y_alpha == doctest::Approx(alpha_in).epsilon(1e-10));
  CHECK(r.y_gamma == doctest::Approx(0.5 * r.y_alpha).epsilon(1e-15));
  // Slack (l = 0.72): the spindle is nearly silent, and so is the unit.
  in.length = 0.72;
  const fetalsim::dynamics::UnitRest s = fetalsim::dynamics::quiescentUnit(in);
  CHECK(s.ia < 0.1 * r.ia);
  CHECK(s.activation < r.activation);
  CHECK(s.f_norm == doctest::Approx(s.activation * fetalsim::muscles::forceLength(0.72)).epsilon(1e-12));
}

TEST_CASE("neuro.osc_start = quiescent: every muscle's and unit's derivative vanishes at t = 0") {
  const std::string model = std::string(FETALSIM_MODEL_DIR) + "/examples/arm.toml";
  for (const char* length : {"initial", "slack"}) {
    INFO(length);
    Scenario sc = Scenario::fromString("[model]\nfile = \"" + model + "\"\n", "test");
    sc.set("neuro.osc_start=quiescent");
    sc.set("neuro.muscle_to_alpha=on");
    sc.set("neuro.osc_jitter=0");
    sc.set(std::string("muscles.natural_length=") + length);
    const CompiledModel cm = compile(sc);
    CHECK(cm.report.find("start: quiescent") != std::string::npos);
    fetalsim::dynamics::Simulation sim(*cm.engine, cm.settings, 1);
    sim.start();
    const fetalsim::dynamics::Engine& e = *cm.engine;
    fetalsim::dynamics::Workspace ws = e.makeWorkspace();
    std::vector<double> y = sim.y(), ydot(y.size());
    e.evaluate(0.0, y.data(), sim.history(), sim.discrete().data(), ws, ydot.data());
    std::size_t checked = 0;
    for (std::size_t b = 0; b < e.numBlocks(); ++b) {
      const fetalsim::dynamics::Slice sl = e.blockSlice(b);
      const auto names = e.block(b).stateNames();
      const auto* circuit = dynamic_cast<const fetalsim::dynamics::SpinalCircuitBlock*>(&e.block(b));
      if (!circuit && !dynamic_cast<const fetalsim::dynamics::MuscleBankBlock*>(&e.block(b))) continue;
      for (std::size_t i = 0; i < sl.size; ++i) {
        INFO(names[i]);
        const std::size_t k = i % (circuit ? 8 : 9);
        const double d = ydot[sl.offset + i];
        CHECK(std::abs(d) <= 1e-9 * (k == 0 && !circuit ? 100.0 : 1.0));
        ++checked;
      }
    }
    CHECK(checked == 17 * cm.engine->block(0).stateSize() / 9);
  }
}

TEST_CASE("scenario files: extends") {
  fetalsim::testing::TempDir dir("fetalsim_extends");
  std::filesystem::create_directories(dir.path / "sub");
  dir.write("base.toml", "[model]\nfile = \"m/body.toml\"\n[run]\nduration = 3.0\nseed = 4\n[neuro]\ng_alpha = 0.04\n");
  const std::string child = dir.write("sub/child.toml", "extends = \"../base.toml\"\n[run]\nseed = 9\n");
  const Scenario sc = Scenario::fromFile(child);
  CHECK(sc.number("run.duration") == 3.0);  // inherited
  CHECK(sc.integer("run.seed") == 9);        // overridden
  CHECK(sc.number("neuro.g_alpha") == 0.04);
  CHECK_FALSE(sc.isDefault("neuro.g_alpha"));
  CHECK(sc.text("model.file") == (dir.path / "m/body.toml").lexically_normal().string());  // against the base
  CHECK(sc.origin() == child);
  // A missing base, a cycle and a non-string name: errors naming the file and the key.
  const auto error = [](const std::string& file) {
    try {
      Scenario::fromFile(file);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string missing = error(dir.write("missing.toml", "extends = \"nowhere.toml\"\n"));
  CHECK(missing.find("missing.toml") != std::string::npos);
  CHECK(missing.find("nowhere.toml") != std::string::npos);
  dir.write("a.toml", "extends = \"b.toml\"\n");
  CHECK(error(dir.write("b.toml", "extends = \"a.toml\"\n")).find("cycle") != std::string::npos);
  CHECK_THROWS_AS(Scenario::fromFile(dir.write("n.toml", "extends = 3\n")), InputError);
  CHECK_THROWS_AS(Scenario::fromFile(dir.write("k.toml", "extends = \"../base.toml\"\n[run]\nnot_a_key = 1\n")), InputError);
}

TEST_CASE("the alive fetus's named variants differ from their scenario in their own keys only") {
  const std::string dir = std::string(FETALSIM_MODEL_DIR) + "/../scenarios/";
  const std::map<std::string, std::map<std::string, std::string>> variants = {
      {"m12_low", {{"neuro.g_alpha", "0.02"}, {"neuro.g_no", "0.01"}}},
      {"m12_high", {{"neuro.g_alpha", "0.06"}, {"neuro.g_no", "0.03"}}},
      {"m10_tone", {{"neuro.i_tonic", "0.6"}, {"model.file", "LAYOUT_m10_tone"}}},
      {"m10_start",
       {{"neuro.i_tonic", "0.6"}, {"model.file", "LAYOUT_m10_tone"}, {"neuro.osc_start", "uniform"},
        {"muscles.natural_length", "initial"}, {"muscles.spindles", "solver"}}},
      {"free_joints", {{"model.file", "LAYOUT_free_joints"}}}};
  for (const char* layout : {"tpd", "uniform"}) {
    const Scenario base = Scenario::fromFile(dir + "fetus_alive_" + layout + ".toml");
    for (const auto& [name, keys] : variants) {
      const std::string what = std::string(layout) + " " + name;
      INFO(what);
      const Scenario v = Scenario::fromFile(dir + "fetus_alive_" + layout + "_" + name + ".toml");
      Scenario expect = base;
      for (const auto& [key, value] : keys) {
        // The model file, as the variant's own relative path resolves it.
        const std::string resolved = value.rfind("LAYOUT_", 0) == 0
                                         ? std::string(FETALSIM_MODEL_DIR) + "/fetus/alive_" + layout + "_" +
                                               value.substr(7) + ".toml"
                                         : value;
        expect.set(key + "=" + resolved);  // a bare word is a string
      }
      // Equal but for the first line, which names the source file.
      const auto body = [](const std::string& t) { return t.substr(t.find('\n')); };
      CHECK(body(v.toToml()) == body(expect.toToml()));
      CHECK(body(v.toToml()) != body(base.toToml()));
    }
  }
}
