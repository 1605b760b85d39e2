#include "scenarios/scenario.h"

#include <cctype>
#include <cfloat>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <toml++/toml.h>

#include "scenarios/input_limits.h"

namespace fetalsim::scenarios {

namespace {

// The smallest value of a number key whose range is open at 0 (a duration, a delay, a time
// constant): (0, max] would let 1e-320 through, which passes every check and then fails deep in
// the solver. docs/choices.md, "bad input".
constexpr double kSmallestPositive = 1e-9;

KeySpec num(std::string key, double def, double lo, double hi, std::string unit, std::string doc,
            bool open_low = false) {
  KeySpec k;
  k.key = std::move(key);
  k.default_value = def;
  if (open_low && lo == 0) {
    lo = kSmallestPositive;
    open_low = false;
  }
  k.min = lo;
  k.max = hi;
  k.min_open = open_low;
  k.unit = std::move(unit);
  k.doc = std::move(doc);
  return k;
}
KeySpec integer(std::string key, std::int64_t def, double lo, double hi, std::string doc) {
  KeySpec k = num(std::move(key), 0, lo, hi, "", std::move(doc));
  k.default_value = def;
  return k;
}
KeySpec choice(std::string key, std::string def, std::vector<std::string> choices, std::string doc) {
  KeySpec k;
  k.key = std::move(key);
  k.default_value = std::move(def);
  k.choices = std::move(choices);
  k.doc = std::move(doc);
  return k;
}
KeySpec text(std::string key, std::string def, std::string doc) {
  KeySpec k;
  k.key = std::move(key);
  k.default_value = std::move(def);
  k.doc = std::move(doc);
  return k;
}
KeySpec boolean(std::string key, bool def, std::string doc) {
  KeySpec k;
  k.key = std::move(key);
  k.default_value = def;
  k.doc = std::move(doc);
  return k;
}

std::vector<KeySpec> buildSchema() {
  std::vector<KeySpec> s;
  // --- run
  s.push_back(choice("model.kind", "body", {"body", "delay_equation", "delayed_feedback"},
                     "body: the model of model.file; delay_equation: the validation DDE (no body); "
                     "delayed_feedback: model.file's body with its first joint's angle fed back through a delay"));
  s.push_back(text("model.file", "", "the model description: a model file (TOML, README \"Model files\") or an MJCF "
                                     "file (.xml), relative to the scenario file"));
  s.push_back(text("model.keyframe", "", "MJCF: the key whose qpos and qvel are the initial state (empty: the first key)"));
  s.push_back(num("run.duration", 10.0, 0, 1e7, "s", "simulated time to run", true));
  s.push_back(integer("run.seed", 1, 0, 9.0e15, "seed of the run's random generator (never the clock)"));
  // --- solver
  s.push_back(choice("solver.method", "adams",
                     {"adams", "bdf", "rk_merson", "cpodes_bdf", "cpodes_adams", "semi_implicit_euler"},
                     "the integrator: CVODE's Adams-Moulton or BDF (see solver.iteration); Simbody's "
                     "Runge-Kutta-Merson, CPodes BDF + Newton or CPodes Adams + functional iteration; "
                     "semi-implicit Euler at solver.fixed_step"));
  s.push_back(choice("solver.iteration", "auto", {"auto", "fixed_point", "newton"},
                     "the corrector's iteration: auto = fixed point for Adams, Newton for BDF"));
  s.push_back(choice("solver.linear_solver", "dense", {"dense", "spgmr", "block", "structured"},
                     "Newton's linear solver: dense direct on the whole state (small models), matrix-free "
                     "SPGMR (preconditioned by solver.preconditioner), block: a direct solve with the "
                     "mechanics block's Jacobian (q, u; by finite differences), the rest taken as "
                     "non-stiff, or structured: block plus the mechanics' effect on the muscles and each "
                     "muscle's and circuit unit's own 9×9 / 8×8 block (coloured finite differences; "
                     "docs/integrators.md)"));
  s.push_back(choice("solver.preconditioner", "mechanics", {"mechanics", "structured", "none"},
                     "SPGMR's preconditioner: I - γ·J of the mechanical states (q, u) by finite differences, "
                     "structured (the structured solver's Jacobian, see solver.linear_solver), or none"));
  s.push_back(num("solver.rtol", 1e-8, 1e-14, 0.1, "", "relative tolerance"));
  s.push_back(num("solver.atol", 1e-10, 1e-16, 1.0, "", "absolute tolerance (every state, unless solver.atol_scale > 0)"));
  s.push_back(num("solver.atol_scale", 0.0, 0.0, 1.0, "",
                  "if > 0: each state's absolute tolerance is this times the state's typical magnitude, which "
                  "its block declares (docs/integrators.md); 0 = solver.atol for every state"));
  s.push_back(text("solver.block_atol", "",
                   "absolute tolerances that replace those of whole blocks, \"name=value, ...\" (names: q, u and "
                   "the model's blocks, `fetalsim info`); e.g. \"skin=1e-4, muscles=1e-6\""));
  s.push_back(num("solver.max_step", 0.0, 0.0, 1e3, "s",
                  "largest step; 0 = half the smallest delay (no limit without delays); must be "
                  "below the smallest delay"));
  s.push_back(num("solver.fixed_step", 1e-4, 0, 1e3, "s",
                  "semi_implicit_euler's step; must be > 0 and below the smallest delay", true));
  s.push_back(num("solver.initial_step", 0.0, 0.0, 1e3, "s", "first step; 0 = CVODE's estimate"));
  s.push_back(integer("solver.max_steps", 10000000, 10, 1e12, "most integrator steps between two stops (checkpoints, breakpoints, the end) before the run fails"));
  s.push_back(integer("solver.max_order", 0, 0, 12, "largest method order; 0 = method default (Adams 12, BDF 5)"));
  s.push_back(num("solver.history_step", 1e-4, 0.0, 1.0, "s",
                  "shortest simulated time between two samples of the delay lines' history: an accepted "
                  "step that ends closer than this to the last sample is not recorded (stops always are); "
                  "0 = every accepted step; with the largest step it must stay below the smallest delay"));
  s.push_back(integer("solver.jacobian_max_age", 0, 0, 1000000,
                      "Newton: most steps between two Jacobian evaluations (the block and structured solves' "
                      "and SPGMR's preconditioner); 0 = CVODE's default, 51"));
  s.push_back(choice("solver.jacobian_columns", "linearised", {"linearised", "full"},
                     "Newton's block Jacobian: linearised: each difference-quotient column keeps the self-contact "
                     "faces inside at the evaluation it starts from and moves their depths to first order (no grid "
                     "lookup); full: every column an ordinary evaluation"));
  s.push_back(integer("solver.breakpoint_order", 3, 0, 20,
                      "restart the integrator at t = k·D for k = 1..this and every delay D"));
  // --- output
  s.push_back(num("output.checkpoint_interval", 1.0, 0, 1e7, "s",
                  "simulated time between checkpoints (results are flushed at each); 0 = at the end only"));
  s.push_back(choice("output.measures_from", "steps", {"steps", "samples"},
                     "steps: the contact and segment-force measures from the integrator's own evaluations at "
                     "the accepted steps (linear between them) and the sites' accelerations from its "
                     "interpolant, where the integrator allows (CVODE, except Newton with the dense solver); "
                     "samples: a fresh sense or RHS evaluation at every sample time"));
  // Output groups (output.<group>.rate and .window) are pattern keys: the groups and their
  // default rates come from the model (outputGroupKey), checked against it when it is built.
  // --- delay equation dz/dt = a·z(t) + gain·z(t − delay), z = z0 for t <= 0
  s.push_back(num("delay.delay", 1.0, 0, 1e4, "s", "delay D", true));
  s.push_back(num("delay.gain", -1.0, -1e6, 1e6, "1/s", "gain on z(t − D)"));
  s.push_back(num("delay.a", 0.0, -1e6, 1e6, "1/s", "gain on z(t)"));
  s.push_back(num("delay.z0", 1.0, -1e12, 1e12, "", "initial value and constant history"));
  // --- delayed feedback: a harmonic pin oscillator; dz/dt = gain·angle(t − delay)
  s.push_back(num("feedback.delay", 0.05, 0, 1e4, "s", "delay of the fed-back angle", true));
  s.push_back(num("feedback.gain", 1.0, -1e6, 1e6, "1/s", "gain on the delayed angle"));
  // --- uterus and fluid (MODEL.md §2)
  s.push_back(num("wall.stiffness", 7e5, 0, 1e12, "Pa/m", "E_wall: p = E·δ·(1 + d·δ̇)"));
  s.push_back(num("wall.damping", 0.5, 0, 1e6, "s/m", "d_wall"));
  s.push_back(num("fluid.density", 1005.0, 0, 1e5, "kg/m^3", "amniotic fluid density"));
  s.push_back(num("fluid.drag", 1.0, 0, 100, "", "C_d of the face drag p = ½ρC_d·v_n²"));
  // --- touch (MODEL.md §3.2)
  s.push_back(num("merkel.p_half", 20.0, 0, 1e9, "Pa", "pressure of half-maximal Merkel drive", true));
  s.push_back(num("merkel.cutoff", 50.0, 0, 1e6, "Hz", "Merkel low-pass cut-off", true));
  // --- measures of the fetal experiment (MODEL.md §1.3, §7.2)
  s.push_back(text("measures.head", "head", "the segment whose skin's face region the hand-face contact looks for"));
  s.push_back(text("measures.face_region", "face", "the head skin's region of the face"));
  s.push_back(text("measures.hands", "hand_left,hand_right", "the hand segments, comma-separated (hand-face contact per hand)"));
  s.push_back(num("measures.threshold", 1.0, 0, 1e9, "Pa", "contact: a face pressed above this (hand-face, wall)"));
  s.push_back(num("measures.event_min", 1.0, 0, 1e6, "s", "a contact event lasts longer than this [M12: 1 s]"));
  s.push_back(choice("skin.sensors", "solver", {"solver", "between_steps"},
                     "where the Merkel cells and tactile interneurons are integrated: solver = in CVODE's "
                     "vector, under its error control (their layout then steers the step size); "
                     "between_steps = outside CVODE, advanced exactly after each accepted step for a drive "
                     "linear over the step, so the physics does not depend on the sensor layout, bit for "
                     "bit (docs/choices.md)"));
  s.push_back(num("skin.sensor_tol", 1e-3, 0, 1, "",
                  "between_steps: a step's Merkel drive is held linear over pieces, halved while some "
                  "point's drive at a piece's midpoint is farther than this from the mean of its ends",
                  true));
  s.push_back(integer("skin.sensor_refine", 10, 0, 30,
                      "between_steps: most halvings of a step for skin.sensor_tol (0: the whole step one "
                      "piece, no drive sensed inside it)"));
  // --- spinal circuit (MODEL.md §4.4, §5)
  s.push_back(num("neuro.i_tonic", 0.6, -10, 10, "",
                  "tonic input of the oscillators [M10 Table II: 0.6; the simple_*.toml scenarios use 1.0, see docs/results/regime_map.md]"));
  s.push_back(choice("neuro.tendon_organ_units", "nA", {"nA", "normalised"},
                     "Ib read in nA (Ib/100) or as already normalised (MODEL.md §4.4)"));
  s.push_back(choice("neuro.muscle_to_alpha", "model", {"model", "on", "off"},
                     "the muscle -> alpha paths (Ia -> alpha, Ib -> alpha; MODEL.md §1.3): model = the model file's "
                     "[circuit] muscle_to_alpha, on = KS06's, off = M10 §III-D's reading (none)"));
  s.push_back(num("neuro.g_alpha", 0.1, 0, 100, "", "G_α, tactile gain into α [M10 Table III: 0.1 simple, 0.04 fetal]"));
  s.push_back(num("neuro.g_no", 0.1, 0, 100, "", "G_NO, tactile gain into the oscillators [0.1 simple, 0.02 fetal]"));
  s.push_back(choice("neuro.tactile_precision", "single", {"single", "double"},
                     "arithmetic of the tactile drives W_alpha·x and W_NO·IN, formed at each recorded step: single = "
                     "float products on a float copy of W (about 1e-6 of the sums' magnitude; a third of double's time), "
                     "double = as W is stored (docs/choices.md, \"The tactile drive in single precision\")"));
  s.push_back(num("neuro.d_alpha", 0.010, 0, 10, "s", "D_α, Merkel → α delay", true));
  s.push_back(num("neuro.d_no", 0.050, 0, 10, "s", "D_NO, IN → NO delay", true));
  s.push_back(num("neuro.d_lr", 0.050, 0, 10, "s", "D_LR, long-root delay S0 → NO and NO → α (CHOICE)", true));
  s.push_back(choice("neuro.osc_start", "uniform", {"uniform", "rest", "quiescent"},
                     "the circuit's initial state: uniform = v ~ U[-0.1, 0], u = 0, the neurons silent (MODEL.md §5.2); rest = "
                     "each oscillator at its fixed point for the inputs at t = 0 (no touch, S0 = 0), v jittered by "
                     "U[-osc_jitter, osc_jitter]; quiescent = every unit and its muscle (neurons, oscillator, activation, spindle, "
                     "tendon organ) at the circuit's quiescent fixed point for the body held in its initial posture "
                     "(docs/choices.md), v jittered likewise"));
  s.push_back(num("neuro.osc_jitter", 0.005, 0, 1, "",
                  "half-width of the uniform jitter of each oscillator's v about its fixed point (osc_start = rest or "
                  "quiescent): it breaks the body's left-right symmetry, seeded by run.seed"));
  s.push_back(num("neuro.osc_tau", 0.3, 0, 100, "s", "τ of the oscillators [M10 Table II]", true));
  s.push_back(num("neuro.osc_delta", 0.013, 0, 10, "", "δ"));
  s.push_back(num("neuro.osc_epsilon", 0.022, 0, 10, "", "ε"));
  s.push_back(num("neuro.osc_a", 0.7, -10, 10, "", "a"));
  s.push_back(num("neuro.osc_b", 0.675, -10, 10, "", "b"));
  s.push_back(num("neuro.osc_c", 1.75, 0, 100, "", "c", true));
  s.push_back(choice("muscles.spindles", "solver", {"solver", "between_steps"},
                     "where the spindles (intrafusal length and Ia filter, 4 states per muscle) are integrated: solver = in "
                     "CVODE's vector; between_steps = outside it, after each accepted step, by an L-stable SDIRK method "
                     "with its own error control (muscles.spindle_tol): their stiffness at short lengths then no longer "
                     "sets the step (docs/choices.md)"));
  s.push_back(num("muscles.spindle_tol", 1e-8, 1e-15, 1e-3, "m",
                  "largest local error per between-step spindle step, on the intrafusal length and each Ia filter state "
                  "(Ia = 320e3 pulses/s per m: 1e-8 m is 3.2e-3 pulses/s)"));
  s.push_back(num("muscles.fmax_scale", 1.0, 0, 10, "",
                  "factor on every muscle's Fmax (MODEL.md §4.2's 9.8·6.3·PCSA and the model's PCSA kept; a documented "
                  "choice of the regime map, docs/choices.md)", true));
  s.push_back(choice("muscles.natural_length", "initial", {"initial", "slack", "balanced"},
                     "the natural length of the muscles whose model gives l0 = \"initial\": initial = the path length in "
                     "the initial posture (2.9 % of Fmax passive there, MODEL.md §4.2); slack = that length / 0.72, where "
                     "the passive force fp begins (x = 0.05·l = 0.036): no passive force in the initial posture; balanced "
                     "= slack, then changed per muscle so that the quiescent tone's generalized forces vanish in the "
                     "initial posture (needs neuro.osc_start = quiescent; docs/choices.md)"));
  // --- learning (MODEL.md §6)
  s.push_back(boolean("learning.enabled", true, "learn the tactile weights (false: frozen at their initial values)"));
  s.push_back(num("learning.eta", 0.001, 0, 1e3, "1/s", "η per second of simulated time [M10 Table III: 0.001 simple, 0.05 fetal]"));
  s.push_back(num("learning.window", 10.0, 0, 1e5, "s", "T of the means", true));
  s.push_back(choice("learning.mean", "boxcar", {"boxcar", "exponential"},
                     "means over the previous T seconds (M10) or exponential running means with time constant T"));
  s.push_back(num("learning.interval", 0.01, 0, 100, "s", "simulated time between weight updates (CHOICE)", true));
  s.push_back(boolean("learning.reinit", false, "restart the integrator after each weight update"));
  return s;
}

std::string where(const std::string& origin, const std::string& key) {
  return excerpt(origin) + ": key '" + excerpt(key) + "'";
}

std::string unknown(const std::string& origin, const std::string& key) {
  return where(origin, key) + " is unknown (`fetalsim keys` lists the keys)";
}

std::string tomlString(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04X", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

// A value quoted in a message.
std::string echo(const Value& v) { return excerpt(formatValue(v)); }

// Does `text` look like a decimal integer (that TOML refused as too large)? (No std::regex on
// user text: libstdc++'s matcher recurses once per character.)
bool integerLiteral(const std::string& text) {
  std::size_t i = !text.empty() && (text[0] == '+' || text[0] == '-') ? 1 : 0;
  if (i >= text.size() || !std::isdigit(static_cast<unsigned char>(text[i]))) return false;
  for (; i < text.size(); ++i)
    if (!std::isdigit(static_cast<unsigned char>(text[i])) && text[i] != '_') return false;
  return true;
}

// <prefix><name> with a name [a-z][a-z0-9_]* (prefix "output." or "torque.").
bool isNamedTable(const std::string& key, const std::string& prefix) {
  if (key.size() <= prefix.size() || key.compare(0, prefix.size(), prefix) != 0) return false;
  if (!(key[prefix.size()] >= 'a' && key[prefix.size()] <= 'z')) return false;
  for (std::size_t i = prefix.size(); i < key.size(); ++i) {
    const char c = key[i];
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  }
  return true;
}

// output.<group> and torque.<name>.
bool isGroupTable(const std::string& key) { return isNamedTable(key, "output."); }
bool isTorqueTable(const std::string& key) { return isNamedTable(key, "torque."); }

std::string allowed(const KeySpec& k) {
  std::ostringstream os;
  if (!k.choices.empty()) {
    os << "one of";
    for (std::size_t i = 0; i < k.choices.size(); ++i) os << (i ? ", " : " ") << '"' << k.choices[i] << '"';
  } else if (std::holds_alternative<std::int64_t>(k.default_value)) {
    os << "an integer in [" << static_cast<long long>(k.min) << ", " << static_cast<long long>(k.max) << "]";
  } else if (std::holds_alternative<bool>(k.default_value)) {
    os << "true or false";
  } else if (std::holds_alternative<std::string>(k.default_value)) {
    os << "a string";
  } else {
    os << "a number in " << (k.min_open ? "(" : "[") << k.min << ", " << k.max << "]";
    if (!k.unit.empty()) os << " " << k.unit;
  }
  return os.str();
}

// Checks and converts a value for key k (integers are accepted for numbers).
Value checked(const KeySpec& k, const Value& v, const std::string& origin) {
  const std::string w = where(origin, k.key);
  if (std::holds_alternative<bool>(k.default_value)) {
    if (!std::holds_alternative<bool>(v)) throw InputError(w + " must be " + allowed(k) + ", got " + echo(v));
    return v;
  }
  if (std::holds_alternative<std::string>(k.default_value)) {
    if (!std::holds_alternative<std::string>(v))
      throw InputError(w + " must be " + allowed(k) + ", got " + echo(v));
    const auto& s = std::get<std::string>(v);
    if (k.choices.empty()) return v;
    for (const auto& c : k.choices)
      if (c == s) return v;
    throw InputError(w + " must be " + allowed(k) + ", got " + echo(v));
  }
  double x;
  if (std::holds_alternative<std::int64_t>(v))
    x = static_cast<double>(std::get<std::int64_t>(v));
  else if (std::holds_alternative<double>(v))
    x = std::get<double>(v);
  else
    throw InputError(w + " must be " + allowed(k) + ", got " + echo(v));
  const bool is_int = std::holds_alternative<std::int64_t>(k.default_value);
  if (is_int && !std::holds_alternative<std::int64_t>(v))
    throw InputError(w + " must be " + allowed(k) + ", got " + echo(v));
  if (is_int) {  // compared as integers: exact for every int64
    const std::int64_t i = std::get<std::int64_t>(v);
    if (i < static_cast<std::int64_t>(k.min) || i > static_cast<std::int64_t>(k.max))
      throw InputError(w + " = " + echo(v) + " is out of range: must be " + allowed(k));
    return i;
  }
  const bool low_ok = k.min_open ? x > k.min : x >= k.min;
  if (!std::isfinite(x) || !low_ok || x > k.max)
    throw InputError(w + " = " + echo(v) + " is out of range: must be " + allowed(k));
  // A subnormal number passes [0, max] (solver.max_step = 1e-320) and then breaks the solver.
  if (x != 0 && std::fabs(x) < DBL_MIN)
    throw InputError(w + " = " + echo(v) + " is out of range: must be " + allowed(k) +
                     ", and 0 or at least 2.2e-308 in magnitude (not subnormal)");
  return x;
}

std::string nodeKind(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    default: return "an unsupported value";
  }
}

// The value of key `spec` (named `key`): booleans, integers, floats and strings; a table, an
// array, a date or a time is refused naming what the key expects.
Value fromNode(const toml::node& n, const std::string& origin, const std::string& key, const KeySpec& spec) {
  if (auto b = n.as_boolean()) return b->get();
  if (auto i = n.as_integer()) return static_cast<std::int64_t>(i->get());
  if (auto f = n.as_floating_point()) return f->get();
  if (auto s = n.as_string()) return s->get();
  KeySpec named = spec;
  named.key = key;
  throw InputError(where(origin, key) + " expects a value, " + allowed(named) + ", not " + nodeKind(n));
}

// Is `key` a table that holds keys (solver, output, output.q)?
bool isTablePrefix(const std::string& key) {
  const std::string dotted = key + ".";
  for (const auto& k : keySchema())
    if (k.key.compare(0, dotted.size(), dotted) == 0) return true;
  return isGroupTable(key) || isTorqueTable(key) || key == "torque";
}

void collect(const toml::table& t, const std::string& prefix, const std::string& origin,
             std::vector<std::pair<std::string, Value>>& out) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const KeySpec* spec = findKey(key);
    if (const toml::table* sub = node.as_table()) {
      if (spec) fromNode(node, origin, key, *spec);  // throws: a value is expected
      if (sub->is_inline() && sub->empty())
        throw InputError(where(origin, key) + " = {} is an empty table: a value is expected (`fetalsim keys` lists the keys)");
      if (!isTablePrefix(key)) throw InputError(unknown(origin, key));
      collect(*sub, key, origin, out);
    } else {
      if (!spec) throw InputError(unknown(origin, key));
      out.emplace_back(key, fromNode(node, origin, key, *spec));
    }
  }
}


}  // namespace

const std::vector<KeySpec>& keySchema() {
  static const std::vector<KeySpec> schema = buildSchema();
  return schema;
}

const KeySpec* outputGroupKey(const std::string& key) {
  static const KeySpec rate = num("output.<group>.rate", 0.0, 0, 1e6, "Hz",
                                  "sampling rate of an output group (0 = not stored); default: the group's own "
                                  "(q, u, energy, sites 100; dde 100; muscles, circuit 10; skin 0; circuit_params 0.01)");
  static const KeySpec window = num("output.<group>.window", 0.0, 0, 1e7, "s",
                                    "if > 0, store per-window means of the group's samples instead of the samples");
  const auto dot = key.rfind('.');
  if (dot == std::string::npos || !isGroupTable(key.substr(0, dot))) return nullptr;
  const std::string leaf = key.substr(dot + 1);
  if (leaf == "rate") return &rate;
  if (leaf == "window") return &window;
  return nullptr;
}

const std::vector<KeySpec>& torqueKeySchema() {
  static const std::vector<KeySpec> keys = {
      text("torque.<name>.joint", "", "the segment whose joint (to its parent) the torque drives (required)"),
      integer("torque.<name>.axis", 0, 0, 5,
              "the joint's coordinate: pin 0; universal 0 (angle_x), 1 (angle_y); ball 0, 1, 2 (x, y, z of the joint's F frame)"),
      choice("torque.<name>.shape", "step", {"step", "sine", "ramp", "pulse"},
             "step A·e(t); sine A·e(t)·sin(2πf(t-start)+phase); ramp A·e(t)·(t-start)/(stop-start); pulse: raised-cosine "
             "bumps of length width every 1/frequency (0: one bump at start); e(t): raised-cosine on at start, off at stop"),
      num("torque.<name>.amplitude", 0.0, -100, 100, "N·m", "A"),
      num("torque.<name>.frequency", 1.0, 0, 1e4, "Hz", "sine and pulse frequency"),
      num("torque.<name>.phase", 0.0, -1e4, 1e4, "rad", "sine and pulse phase"),
      num("torque.<name>.start", 0.0, 0, 1e7, "s", "switched on at"),
      num("torque.<name>.stop", 0.0, 0, 1e7, "s", "switched off at (0: never)"),
      num("torque.<name>.rise", 0.05, 0, 1e4, "s", "length of the raised-cosine on and off edges (0: jumps)"),
      num("torque.<name>.width", 0.2, 0, 1e4, "s", "pulse: length of one bump", true),
  };
  return keys;
}

const KeySpec* torqueKey(const std::string& key) {
  const auto dot = key.rfind('.');
  if (dot == std::string::npos || !isTorqueTable(key.substr(0, dot))) return nullptr;
  const std::string leaf = key.substr(dot + 1);
  for (const KeySpec& k : torqueKeySchema())
    if (k.key.substr(k.key.rfind('.') + 1) == leaf) return &k;
  return nullptr;
}

const KeySpec* findKey(const std::string& key) {
  for (const auto& k : keySchema())
    if (k.key == key) return &k;
  if (const KeySpec* t = torqueKey(key)) return t;
  return outputGroupKey(key);
}

std::string formatValue(const Value& v) {
  std::ostringstream os;
  if (std::holds_alternative<bool>(v)) {
    os << (std::get<bool>(v) ? "true" : "false");
  } else if (std::holds_alternative<std::int64_t>(v)) {
    os << std::get<std::int64_t>(v);
  } else if (std::holds_alternative<double>(v)) {
    // Shortest text that reads back to the same double, always with a '.' or exponent so
    // that TOML reads it as a float.
    char buf[40];
    for (int prec = 1; prec <= 17; ++prec) {
      std::snprintf(buf, sizeof buf, "%.*g", prec, std::get<double>(v));
      if (std::strtod(buf, nullptr) == std::get<double>(v)) break;
    }
    std::string s = buf;
    if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
    os << s;
  } else {
    os << tomlString(std::get<std::string>(v));  // TOML: quotes, backslashes and controls escaped
  }
  return os.str();
}

Scenario::Scenario() {
  for (const auto& k : keySchema()) {
    values_[k.key] = k.default_value;
    explicit_[k.key] = false;
  }
}

Scenario Scenario::fromString(const std::string& text, const std::string& origin) {
  Scenario sc;
  sc.origin_ = origin;
  if (text.size() > kMaxScenarioBytes)
    throw InputError(excerpt(origin) + ": the scenario is larger than the limit of " + std::to_string(kMaxScenarioBytes) +
                     " bytes");
  checkTomlNesting(text, origin);
  toml::table tbl;
  try {
    tbl = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << excerpt(origin) << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": malformed TOML: " << excerpt(e.description());
    throw InputError(os.str());
  }
  // Paths in a scenario file are relative to it; the resolved scenario holds them absolute, so
  // that `resume` finds them from the run folder.
  std::error_code ec;
  const std::filesystem::path base =
      std::filesystem::is_regular_file(origin, ec) ? std::filesystem::path(origin).parent_path() : std::filesystem::path();
  // `extends = "other.toml"`: that scenario's keys first (its paths resolved against it), this
  // file's on top. A chain at most kMaxExtends deep (a cycle ends there).
  if (const toml::node* ext = tbl.get("extends")) {
    constexpr int kMaxExtends = 32;  // as the model files' chains
    static thread_local int depth = 0;
    const auto* name = ext->as_string();
    if (!name || name->get().empty())
      throw InputError(where(origin, "extends") + " must be the path of another scenario file (a string)");
    if (depth >= kMaxExtends)
      throw InputError(where(origin, "extends") + ": more than " + std::to_string(kMaxExtends) +
                       " scenarios extend one another (a cycle?)");
    const std::filesystem::path file = std::filesystem::path(name->get()).is_absolute()
                                           ? std::filesystem::path(name->get())
                                           : (base / name->get()).lexically_normal();
    struct Depth {
      int& d;
      explicit Depth(int& x) : d(++x) {}
      ~Depth() { --d; }
    } guard(depth);
    try {
      sc = fromFile(file.string());
    } catch (const InputError& e) {
      throw InputError(where(origin, "extends") + " = \"" + excerpt(name->get()) + "\": " + e.what());
    }
    sc.origin_ = origin;
    tbl.erase("extends");
  }
  std::vector<std::pair<std::string, Value>> entries;
  collect(tbl, "", origin, entries);
  for (const auto& [key, v] : entries) sc.setValue(key, v, origin);
  sc.resolvePaths(base);
  return sc;
}

Scenario Scenario::fromFile(const std::string& path) {
  return fromString(readInputFile(path, kMaxScenarioBytes, "scenario file"), path);
}

void Scenario::setValue(const std::string& key, const Value& v, const std::string& origin) {
  const KeySpec* k = findKey(key);
  if (!k) throw InputError(unknown(origin, key));
  KeySpec named = *k;  // a pattern key's messages name the key as written
  named.key = key;
  values_[key] = checked(named, v, origin);
  explicit_[key] = true;
}

void Scenario::set(const std::string& assignment) {
  const std::string quoted = "--set '" + excerpt(assignment) + "'";
  if (assignment.size() > kMaxSetBytes)
    throw InputError(quoted + ": longer than the limit of " + std::to_string(kMaxSetBytes) + " bytes");
  // TOML would read a second line as a second key, which the override would silently drop.
  if (assignment.find_first_of("\n\r") != std::string::npos)
    throw InputError(quoted + ": holds a line break; one --set sets one key (repeat --set for more)");
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) throw InputError(quoted + ": expected key=value");
  setText(assignment.substr(0, eq), assignment.substr(eq + 1), "--set");
  resolvePaths({});  // relative to the working directory
}

void Scenario::setText(const std::string& key, const std::string& text, const std::string& origin) {
  const KeySpec* spec = findKey(key);
  if (!spec) throw InputError(unknown(origin, key));
  const std::string toml_text = "v = " + text;
  checkTomlNesting(toml_text, origin);
  Value v;
  toml::table t;
  bool parsed = true;
  try {
    t = toml::parse(toml_text, origin);
  } catch (const toml::parse_error&) {
    parsed = false;
  }
  if (parsed) {
    if (t.size() != 1 || !t.get("v"))
      throw InputError(where(origin, key) + " = '" + excerpt(text) + "' is more than one value");
    v = fromNode(*t.get("v"), origin, key, *spec);
  } else if (integerLiteral(text) && !std::holds_alternative<std::string>(spec->default_value)) {
    KeySpec named = *spec;  // an integer TOML cannot hold (beyond int64): out of range, as written
    named.key = key;
    throw InputError(where(origin, key) + " = " + excerpt(text) + " is out of range: must be " + allowed(named));
  } else {
    v = text;  // a bare word: a string
  }
  setValue(key, v, origin);
}

void Scenario::resolvePaths(const std::filesystem::path& base) {
  std::string& file = std::get<std::string>(values_.at("model.file"));
  if (file.empty() || std::filesystem::path(file).is_absolute()) return;
  file = std::filesystem::absolute(base / file).lexically_normal().string();
}

double Scenario::number(const std::string& key) const {
  const Value& v = values_.at(key);
  if (std::holds_alternative<std::int64_t>(v)) return static_cast<double>(std::get<std::int64_t>(v));
  return std::get<double>(v);
}
std::int64_t Scenario::integer(const std::string& key) const { return std::get<std::int64_t>(values_.at(key)); }
bool Scenario::flag(const std::string& key) const { return std::get<bool>(values_.at(key)); }
const std::string& Scenario::text(const std::string& key) const { return std::get<std::string>(values_.at(key)); }
bool Scenario::isDefault(const std::string& key) const {
  auto it = explicit_.find(key);
  return it == explicit_.end() || !it->second;
}

std::vector<std::string> Scenario::torqueNames() const {
  std::vector<std::string> names;
  for (const auto& [k, v] : values_) {
    if (!torqueKey(k)) continue;
    const std::string name = k.substr(7, k.rfind('.') - 7);
    if (names.empty() || names.back() != name) names.push_back(name);
  }
  return names;
}

bool Scenario::has(const std::string& key) const { return values_.count(key) > 0; }

std::vector<std::string> Scenario::outputGroupKeys() const {
  std::vector<std::string> keys;
  for (const auto& [k, v] : values_)
    if (outputGroupKey(k)) keys.push_back(k);
  return keys;
}

std::string Scenario::toToml() const {
  std::ostringstream os;
  os << "# fetalsim resolved scenario: every key, defaults filled in. Source: " << origin_ << "\n";
  std::string table;
  for (const auto& k : keySchema()) {
    const auto dot = k.key.rfind('.');
    const std::string t = k.key.substr(0, dot), leaf = k.key.substr(dot + 1);
    if (t != table) {
      os << "\n[" << t << "]\n";
      table = t;
    }
    os << leaf << " = " << formatValue(values_.at(k.key)) << "  # " << k.doc;
    if (!k.unit.empty()) os << " [" << k.unit << "]";
    os << "\n";
  }
  // The output groups' keys (set by the file, or filled in with the model's defaults).
  for (const std::string& key : outputGroupKeys()) {
    const auto dot = key.rfind('.');
    const std::string t = key.substr(0, dot), leaf = key.substr(dot + 1);
    if (t != table) {
      os << "\n[" << t << "]\n";
      table = t;
    }
    const KeySpec* k = outputGroupKey(key);
    os << leaf << " = " << formatValue(values_.at(key)) << "  # " << (leaf == "rate" ? "sampling rate (0 = not stored)" : "per-window means if > 0")
       << " [" << k->unit << "]\n";
  }
  // The scripted torques (torque.<name>.<field>), as set.
  for (const auto& [key, v] : values_) {
    const KeySpec* k = torqueKey(key);
    if (!k) continue;
    const auto dot = key.rfind('.');
    const std::string t = key.substr(0, dot), leaf = key.substr(dot + 1);
    if (t != table) {
      os << "\n[" << t << "]\n";
      table = t;
    }
    os << leaf << " = " << formatValue(v) << "  # " << k->doc << (k->unit.empty() ? "" : " [" + k->unit + "]") << "\n";
  }
  return os.str();
}

}  // namespace fetalsim::scenarios
