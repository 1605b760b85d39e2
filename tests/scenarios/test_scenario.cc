// Scenario parsing: every kind of bad input is an InputError whose message names the file, the
// key and what is allowed; overrides go through the same checks; the resolved scenario reads
// back to the same values.
#include <doctest/doctest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "scenarios/models.h"
#include "scenarios/scenario.h"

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
  CHECK(contains(errorOf("[run]\nduration = 0.0\n"), "(0, 1e+07]"));  // open lower bound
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

TEST_CASE("output groups: rates their owners declare unless set; a key naming no group of the model is refused") {
  const std::string chain = "[model]\nfile = \"" + std::string(FETALSIM_MODEL_DIR) + "/simple/uniform.toml\"\n";
  Scenario sc = Scenario::fromString(chain + "[output.circuit]\nrate = 3.0\n", "g.toml");
  auto cm = compile(sc);
  const auto& groups = cm.engine->outputGroups();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    CAPTURE(groups[g].name);
    const double want = groups[g].name == "circuit" ? 3.0 : groups[g].name == "muscles" ? 10.0 : groups[g].name == "skin" ? 0.0
                      : groups[g].name == "circuit_params" ? 0.01 : 100.0;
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
      compile(Scenario::fromString(chain + "[output.contact]\nrate = 1.0\n", "g.toml"));
    } catch (const InputError& err) {
      return std::string(err.what());
    }
    return std::string();
  }();
  CHECK(contains(e, "'output.contact.rate'"));
  CHECK(contains(e, "no output group 'contact'"));
  CHECK(contains(e, "q, u, energy, sites, muscles, circuit, skin, circuit_params"));
  CHECK(contains(errorOf("[output.q]\nrate = -1.0\n"), "'output.q.rate' = -1.0 is out of range"));
}
