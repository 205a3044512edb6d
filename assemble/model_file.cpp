#include "assemble/model_file.h"

#include "assemble/curve.h"
#include "assemble/element_reader.h"
#include "assemble/forces/registry.h"
#include "assemble/joints/registry.h"
#include "assemble/tires/registry.h"

#include "io/error.h"
#include "io/provenance.h"
#include "io/spelling.h"
#include "io/toml_reader.h"
#include "reduce/invariants.h"
#include "reduce/modes_file.h"

#include <fmt/ranges.h>

#include <limits>
#include <map>
#include <set>

namespace shimmy::assemble {
namespace {

/// The farthest from the origin a position in a model file may be [m]: 10 km, past any
/// gear and airframe; farther is a unit mistake (and overflows the kinematics' squares).
constexpr double k_max_length = 1e4;

/// Units a parameter may declare, and the unit every model key expects.
const std::vector<std::string> kUnits = {"1",   "m",     "m/s",     "s",         "kg",        "kg m^2", "N",   "N m",
                                         "N/m", "N s/m", "N m/rad", "N m s/rad", "N m^2/rad", "N/rad",  "rad", "m/s^2"};

/// The kept modes (0-based) of a full set.
std::shared_ptr<FlexibleData> subset(const FlexibleData& all, const std::vector<int>& keep) {
  auto d = std::make_shared<FlexibleData>();
  const int m = static_cast<int>(keep.size()), n = all.modes();
  d->file = all.file;
  d->sha256 = all.sha256;
  d->mass = all.mass;
  d->first_moment = all.first_moment;
  d->inertia = all.inertia;
  d->interfaces = all.interfaces;
  d->master_positions = all.master_positions;
  d->s_psi.resize(3, m);
  d->i_psi.resize(3, m);
  d->m_ee.resize(m, m);
  d->omega2.resize(m);
  d->psi_masters.resize(all.psi_masters.rows(), m);
  for (int a = 0; a < m; ++a) {
    const int k = keep[a];
    d->s_psi.col(a) = all.s_psi.col(k);
    d->i_psi.col(a) = all.i_psi.col(k);
    d->omega2[a] = all.omega2[k];
    d->psi_masters.col(a) = all.psi_masters.col(k);
    d->j1.push_back(all.j1[k]);
    Matrix g(3, m);
    for (int b = 0; b < m; ++b) {
      d->m_ee(a, b) = all.m_ee(k, keep[b]);
      g.col(b) = all.g[k].col(keep[b]);
    }
    d->g.push_back(g);
  }
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b) d->j2.push_back(all.j2[keep[a] * n + keep[b]]);
  d->prepare_inertia_forms();
  return d;
}

template <typename K>
std::vector<std::string> kind_names() {
  return {K::names.begin(), K::names.end()};
}

class Reader;

/// An element kind's view of its table (element_reader.h).
class KeysOf final : public ElementReader {
 public:
  KeysOf(Reader& reader, io::TomlTable& table) : reader_(reader), table_(table) {}
  [[nodiscard]] bool has(const std::string& key) const override { return table_.has(key); }
  [[nodiscard]] std::string where(const std::string& key) const override { return table_.where(key); }
  int marker(const std::string& key) override;
  [[nodiscard]] int body_of(int marker) const override;
  Value value(const std::string& key, const std::string& unit, double lo, double hi) override;
  Value value_or(const std::string& key, double fallback, const std::string& unit, double lo, double hi) override;
  Value3 value3_or_zero(const std::string& key, const std::string& unit) override;
  Curve curve(const std::string& key) override;

 private:
  Reader& reader_;
  io::TomlTable& table_;
};

/// Records the keys an element kind's `read` asks for, reading nothing (dummy values): which
/// keys belong to the other kinds, for a key given to an element of the wrong kind.
class KeyRecorder final : public ElementReader {
 public:
  [[nodiscard]] bool has(const std::string& key) const override {
    keys.insert(key);
    return false;
  }
  [[nodiscard]] std::string where(const std::string& key) const override { return key; }
  int marker(const std::string& key) override {
    keys.insert(key);
    return 0;
  }
  [[nodiscard]] int body_of(int) const override { return -1; }
  Value value(const std::string& key, const std::string&, double, double) override {
    keys.insert(key);
    return Value::of(1.0);
  }
  Value value_or(const std::string& key, double fallback, const std::string&, double, double) override {
    keys.insert(key);
    return Value::of(fallback);
  }
  Value3 value3_or_zero(const std::string& key, const std::string&) override {
    keys.insert(key);
    return {Value::of(0.0), Value::of(0.0), Value::of(0.0)};
  }
  Curve curve(const std::string& key) override {
    keys.insert(key);
    return {};
  }
  mutable std::set<std::string> keys;
};

/// InputError for a key of table `t` that no one asked for but another kind of the same
/// element takes ("contact_half_length" on a tire of model "relaxation": it had been
/// "unknown key", listing the keys of the kind given). `read(kind, recorder)` runs a kind's
/// reader; `selector` is the key that chooses the kind ("type", "model").
template <typename KindSet, typename Read>
void refuse_keys_of_other_kinds(const io::TomlTable& t, const char* element, const char* selector, int chosen,
                                Read read) {
  const std::vector<std::string> unknown = t.unasked();
  if (unknown.empty()) return;
  std::vector<std::set<std::string>> keys(static_cast<std::size_t>(KindSet::size));
  for (int kind = 0; kind < KindSet::size; ++kind) {
    if (kind == chosen) continue;
    KeyRecorder recorder;
    try {
      read(kind, recorder);
    } catch (...) {  // a kind's own checks on the dummy values: the keys asked so far are recorded
    }
    keys[static_cast<std::size_t>(kind)] = std::move(recorder.keys);
  }
  auto name_of = [](int kind) { return KindSet::names[static_cast<std::size_t>(kind)]; };
  for (const std::string& key : unknown)
    for (int kind = 0; kind < KindSet::size; ++kind)
      if (keys[static_cast<std::size_t>(kind)].count(key) > 0)
        throw input_error("{}: '{}' is a key of {} {} '{}'; this one's {} is '{}' (expected its keys, or {} = \"{}\")",
                          t.where(key), key, element, selector, name_of(kind), selector, name_of(chosen), selector,
                          name_of(kind));
  // A misspelling of another kind's key, near none of this kind's ('free_lenght' on a
  // rotational spring had been an unknown key with no hint: free_length is a translational
  // one's). Where it is near a key of this kind, finish() names that one.
  for (const std::string& key : unknown) {
    if (!io::nearest_name(key, t.asked()).empty()) continue;
    // The nearest over all the other kinds (the first kind with a near key need not hold the
    // nearest one).
    int kind = -1;
    std::string hint;
    for (int k = 0; k < KindSet::size; ++k) {
      const std::string near = io::nearest_name(key, keys[static_cast<std::size_t>(k)]);
      if (!near.empty() && (hint.empty() || io::edit_distance(key, near) < io::edit_distance(key, hint))) {
        kind = k;
        hint = near;
      }
    }
    if (kind >= 0) {
      throw input_error(
          "{}: unknown (did you mean '{}'? a key of {} {} '{}'; this one's {} is '{}', whose keys are: {})",
          t.where(key), hint, element, selector, name_of(kind), selector, name_of(chosen), fmt::join(t.asked(), ", "));
    }
  }
}

class Reader {
 public:
  Reader(const toml::table& root, std::string file, ModesLoader loader)
      : root_(root), file_(std::move(file)), loader_(std::move(loader)) {}

  Model read() {
    io::TomlTable top(root_, file_, "");
    model_.file = file_;
    model_.name = top.string_or("name", "model");
    if (top.has("gravity")) model_.gravity = top.vector3("gravity");
    if (auto pt = top.optional_table("parameters")) read_parameters(*pt);
    for (auto& [name, t] : top.named_tables("bodies")) read_body(name, t);
    for (auto& [name, t] : top.named_tables("markers")) read_marker(name, t);
    for (auto& [name, t] : top.named_tables("joints")) read_joint(name, t);
    for (auto& [name, t] : top.named_tables("forces")) read_force(name, t);
    for (auto& [name, t] : top.named_tables("tires")) read_tire(name, t);
    top.finish();
    if (model_.bodies.empty()) throw input_error("{}: the model has no [bodies]", file_);
    return std::move(model_);
  }

 private:
  void read_parameters(io::TomlTable& t) {
    // Already read by read_parameter_table(); mark the keys as known.
    for (const Parameter& p : model_.parameters) (void)t.table(p.name);
    t.finish();
  }

  Value value(io::TomlTable& t, const std::string& key, const std::string& unit, double lo, double hi) {
    if (t.is_string(key)) return bound(t, key, t.string(key), unit, lo, hi);
    return Value::of(t.number(key, lo, hi));
  }
  Value value_or(io::TomlTable& t, const std::string& key, double fallback, const std::string& unit, double lo,
                 double hi) {
    if (!t.has(key)) return Value::of(fallback);
    return value(t, key, unit, lo, hi);
  }
  /// A parameter's name, or its name with a minus sign ("-Fz": the parameter negated).
  Value bound(io::TomlTable& t, const std::string& key, const std::string& text, const std::string& unit, double lo,
              double hi) {
    const bool negated = text.size() > 1 && text[0] == '-';
    const std::string name = negated ? text.substr(1) : text;
    const auto it = index_.find(name);
    if (it == index_.end())
      throw input_error(
          "{}: '{}' is neither a number nor a declared parameter, with or without a minus sign "
          "(declared: {})",
          t.where(key), text, fmt::join(model_.parameter_names(), ", "));
    Parameter& p = model_.parameters[it->second];
    if (p.unit != unit)
      throw input_error("{}: expects a value in {}, but parameter '{}' has unit '{}'", t.where(key), unit, name,
                        p.unit);
    const double sign = negated ? -1.0 : 1.0;
    if (sign * p.value < lo || sign * p.value > hi)
      throw input_error("{}: '{}' = {} is outside [{}, {}]", t.where(key), text, sign * p.value, lo, hi);
    // The key's range narrows the parameter's (bounds of +-1e300 or more stand for none).
    const std::string reason = fmt::format("{} takes {:g} .. {:g}", t.where(key), lo, hi);
    const double at_least = negated ? -hi : lo, at_most = negated ? -lo : hi;
    if (std::abs(at_least) < 1e300 && at_least > p.min) {
      p.min = at_least;
      p.min_reason = reason;
    }
    if (std::abs(at_most) < 1e300 && at_most < p.max) {
      p.max = at_most;
      p.max_reason = reason;
    }
    return Value{0.0, it->second, sign};
  }
  Value3 value3(io::TomlTable& t, const std::string& key, const std::string& unit, double lo, double hi) {
    std::vector<std::string> names;
    const auto v = t.numbers_or_names(key, names, lo, hi);
    if (v.size() != 3) throw input_error("{}: expected 3 entries, found {}", t.where(key), v.size());
    Value3 r;
    for (int k = 0; k < 3; ++k) r[k] = names[k].empty() ? Value::of(v[k]) : bound(t, key, names[k], unit, lo, hi);
    return r;
  }
  Value3 value3_or_zero(io::TomlTable& t, const std::string& key, const std::string& unit) {
    if (!t.has(key)) return {Value::of(0), Value::of(0), Value::of(0)};
    return value3(t, key, unit, -1e300, 1e300);
  }
  /// Principal moments of inertia that some rigid body has: each at most the sum of the
  /// other two (where all three are numbers; a parameter's value is checked by its range).
  static void check_principal_moments(io::TomlTable& t, const Value3& inertia) {
    if (inertia[0].parameter >= 0 || inertia[1].parameter >= 0 || inertia[2].parameter >= 0) return;
    const double a = inertia[0].constant, b = inertia[1].constant, c = inertia[2].constant;
    if (!reduce::possible_principal_moments(a, b, c))
      throw input_error(
          "{}: principal moments {:g}, {:g}, {:g} kg m^2: expected each at most the sum of the other two (the "
          "triangle inequality every rigid body's inertia satisfies)",
          t.where("inertia"), a, b, c);
  }
  /// A position [m] within k_max_length of the origin, with its parameters bounded so.
  Value3 position_or_zero(io::TomlTable& t, const std::string& key) {
    if (!t.has(key)) return {Value::of(0), Value::of(0), Value::of(0)};
    return value3(t, key, "m", -k_max_length, k_max_length);
  }
  Matrix3 axes(io::TomlTable& t, const std::string& x_key, const std::string& z_key) {
    Vector3 x = Vector3::UnitX(), z = Vector3::UnitZ();
    if (t.has(z_key)) z = t.vector3(z_key);
    if (t.has(x_key)) {
      x = t.vector3(x_key);
    } else if (std::abs(z.normalized().dot(Vector3::UnitX())) > 0.9) {
      x = Vector3::UnitY();
    }
    if (z.norm() == 0) throw input_error("{}: the z axis is zero", t.where(z_key));
    if (x.norm() == 0) throw input_error("{}: the x axis is zero", t.where(x_key));
    z.normalize();
    x -= x.dot(z) * z;  // make x perpendicular to z
    if (x.norm() < 1e-9) throw input_error("{}: the x axis is parallel to z", t.where(x_key));
    x.normalize();
    Matrix3 a;
    a.col(0) = x;
    a.col(2) = z;
    a.col(1) = z.cross(x);
    return a;
  }
  int marker_index(io::TomlTable& t, const std::string& key) {
    const std::string name = t.string(key);
    for (std::size_t k = 0; k < model_.markers.size(); ++k)
      if (model_.markers[k].name == name) return static_cast<int>(k);
    std::vector<std::string> names;
    for (const auto& m : model_.markers) names.push_back(m.name);
    throw input_error("{}: no marker '{}' (markers: {})", t.where(key), name, fmt::join(names, ", "));
  }

  void read_body(const std::string& name, io::TomlTable& t) {
    if (name == "ground") throw input_error("{}: 'ground' is reserved for the fixed frame", t.where());
    io::check_name(name, t.where(), "body name");  // /flexible/<body> in model.h5
    Body b;
    b.name = name;
    b.source = t.where();
    if (t.has("modes")) {
      const std::string modes = t.string("modes");
      if (!loader_) throw input_error("{}: a flexible body needs its modes file", t.where("modes"));
      std::shared_ptr<FlexibleData> all;
      try {
        all = loader_(name, modes);
      } catch (const InputError& e) {
        throw input_error("{}: {}", t.where("modes"), e.what());
      }
      std::vector<int> keep;
      if (t.has("keep")) {
        const auto k = t.numbers("keep");
        for (double x : k) {
          if (x != std::floor(x) || x < 1 || x > all->modes())
            throw input_error("{}: mode numbers run from 1 to {}, found {}", t.where("keep"), all->modes(), x);
          if (std::find(keep.begin(), keep.end(), static_cast<int>(x) - 1) != keep.end())
            throw input_error(
                "{}: mode {} is listed twice; expected each mode once (a repeated mode makes the "
                "modal mass matrix singular)",
                t.where("keep"), x);
          keep.push_back(static_cast<int>(x) - 1);
        }
        if (keep.empty())
          model_.warnings.push_back(
              fmt::format("{}: keep = []: body '{}' keeps no elastic mode of {}; it moves as a rigid body with the "
                          "part's mass properties",
                          t.where("keep"), name, modes));
      } else {
        for (int k = 0; k < all->modes(); ++k) keep.push_back(k);
      }
      auto d = subset(*all, keep);
      // The mode set's own damping (shimmy-reduce --damping) unless the model gives one.
      const double given = all->damping_ratio;
      if (t.has("modal_damping")) {
        d->damping_ratio = t.number("modal_damping", 0.0, 1.0);
        if (given != d->damping_ratio && !(given == 0.0))
          model_.warnings.push_back(
              fmt::format("{}: modal_damping = {:g} replaces the damping ratio {:g} of the mode set {} (shimmy-reduce "
                          "--damping)",
                          t.where("modal_damping"), d->damping_ratio, given, modes));
      } else if (std::isnan(given)) {
        throw input_error(
            "{}: the modes of {} have different damping ratios; expected one modal_damping for the body: set "
            "modal_damping in its table",
            t.where(), modes);
      } else {
        d->damping_ratio = given;
      }
      b.flexible = d;
      b.mass = Value::of(d->mass);
      b.inertia = {Value::of(d->inertia(0, 0)), Value::of(d->inertia(1, 1)), Value::of(d->inertia(2, 2))};
      for (const char* key : {"mass", "inertia"})
        if (t.contains(key))
          throw input_error(
              "{}: a flexible body's mass and inertia come from its mode set ({:g} kg from {}); expected no '{}' key "
              "(change the part's density or geometry in its part file instead)",
              t.where(key), d->mass, modes, key);
    } else {
      if (t.contains("keep") || t.contains("modal_damping"))
        throw input_error("{}: '{}' is for a flexible body (one with 'modes'); body '{}' is rigid",
                          t.where(t.contains("keep") ? "keep" : "modal_damping"),
                          t.contains("keep") ? "keep" : "modal_damping", name);
      b.mass = value(t, "mass", "kg", 1e-300, 1e300);
      b.inertia = value3(t, "inertia", "kg m^2", 1e-300, 1e300);
      check_principal_moments(t, b.inertia);
    }
    if (t.has("position")) {
      b.position = t.vector3("position");
      if (!(b.position.cwiseAbs().maxCoeff() <= k_max_length))
        throw input_error("{}: ({:g}, {:g}, {:g}) m; expected a position within {:g} m of the origin",
                          t.where("position"), b.position[0], b.position[1], b.position[2], k_max_length);
    }
    b.orientation = axes(t, "x", "z");
    t.finish();
    model_.bodies.push_back(std::move(b));
  }

  void read_marker(const std::string& name, io::TomlTable& t) {
    Marker m;
    m.name = name;
    m.source = t.where();
    const std::string body = t.string("body");
    if (body == "ground") {
      m.body = -1;
    } else {
      m.body = -2;
      for (std::size_t k = 0; k < model_.bodies.size(); ++k)
        if (model_.bodies[k].name == body) m.body = static_cast<int>(k);
      if (m.body == -2) {
        std::vector<std::string> names{"ground"};
        for (const auto& b : model_.bodies) names.push_back(b.name);
        throw input_error("{}: no body '{}' (bodies: {})", t.where("body"), body, fmt::join(names, ", "));
      }
    }
    const bool flexible = m.body >= 0 && model_.bodies[m.body].flexible;
    if (flexible) {
      const auto& names = model_.bodies[m.body].flexible->interfaces;
      if (t.contains("position"))
        throw input_error(
            "{}: a marker on flexible body '{}' sits at one of its interfaces: expected 'interface' (one of: {}), not "
            "'position'",
            t.where("position"), body, fmt::join(names, ", "));
      const std::string iface = t.string("interface");
      const auto it = std::find(names.begin(), names.end(), iface);
      if (it == names.end())
        throw input_error("{}: body '{}' has no interface '{}' (interfaces: {})", t.where("interface"), body, iface,
                          fmt::join(names, ", "));
      m.interface = static_cast<int>(it - names.begin());
    } else {
      if (t.contains("interface"))
        throw input_error(
            "{}: 'interface' places a marker on a flexible body; body '{}' is {}: expected 'position' [m] in its "
            "frame",
            t.where("interface"), body, m.body < 0 ? "the ground" : "rigid");
      m.position = position_or_zero(t, "position");
    }
    m.axes = axes(t, "x", "z");
    t.finish();
    model_.markers.push_back(std::move(m));
  }

  void read_joint(const std::string& name, io::TomlTable& t) {
    Joint j;
    j.name = name;
    j.source = t.where();
    j.kind = JointKinds::index(t.choice("type", kind_names<JointKinds>()));
    j.marker_i = marker_index(t, "i");
    j.marker_j = marker_index(t, "j");
    KeysOf keys(*this, t);
    JointKinds::visit(j.kind, [&](auto kind) {
      using Kind = typename decltype(kind)::type;
      if constexpr (requires { Kind::read(keys, j); }) Kind::read(keys, j);
    });
    if (model_.markers[j.marker_i].body == model_.markers[j.marker_j].body)
      throw input_error("{}: both markers are on the same body", t.where("j"));
    refuse_keys_of_other_kinds<JointKinds>(t, "joint", "type", j.kind, [](int kind, ElementReader& r) {
      Joint dummy;
      JointKinds::visit(kind, [&](auto k) {
        using Kind = typename decltype(k)::type;
        if constexpr (requires { Kind::read(r, dummy); }) Kind::read(r, dummy);
      });
    });
    t.finish();
    model_.joints.push_back(std::move(j));
  }

  Curve curve(io::TomlTable& t, const std::string& key) {
    io::TomlTable c = t.table(key);
    Curve r;
    r.x = c.numbers("x");
    r.y = c.numbers("y");
    c.finish();
    if (r.x.size() != r.y.size() || r.x.size() < 2)
      throw input_error("{}: x and y need the same number of points, at least 2", t.where(key));
    try {
      fit(r);
    } catch (const std::invalid_argument& e) {
      throw input_error("{}: {}", t.where(key), e.what());
    }
    return r;
  }

  void read_force(const std::string& name, io::TomlTable& t) {
    ForceElement f;
    f.name = name;
    f.source = t.where();
    f.kind = ForceKinds::index(t.choice("type", kind_names<ForceKinds>()));
    f.marker_i = marker_index(t, "i");
    KeysOf keys(*this, t);
    ForceKinds::visit(f.kind, [&](auto kind) { decltype(kind)::type::read(keys, f); });
    // A damper curve is force against rate: where it falls, the damper feeds energy in (a
    // negative damping, which `damping` refuses as a number and a falling curve slipped
    // past).
    for (std::size_t k = 1; k < f.damper.x.size(); ++k)
      if (f.damper.y[k] < f.damper.y[k - 1])
        throw input_error(
            "{}: the force falls from {:g} to {:g} between rates {:g} and {:g}: a negative damping; expected a force "
            "that does not fall as the rate rises",
            t.where("damper_curve"), f.damper.y[k - 1], f.damper.y[k], f.damper.x[k - 1], f.damper.x[k]);
    // ... and where the points rise but the spline through them falls between two of them
    // (x = [-1, -0.05, 0.05, 1], y = [-10, 0, 0, 10]: a slope of -0.26 at rate 0, and a
    // passive damper made the model unstable, exit 0).
    if (!f.damper.empty()) {
      double steepest = 0.0;
      for (std::size_t k = 1; k < f.damper.x.size(); ++k)
        steepest = std::max(steepest, (f.damper.y[k] - f.damper.y[k - 1]) / (f.damper.x[k] - f.damper.x[k - 1]));
      if (const SlopeAt s = smallest_slope(f.damper); s.slope < -1e-12 * steepest)
        throw input_error(
            "{}: the spline through the points falls (slope {:.3g} at rate {:.4g}) although the points do not: a "
            "negative damping there; expected points the spline rises through (add points where the curve bends, "
            "or make the bend less abrupt)",
            t.where("damper_curve"), s.slope, s.x);
    }
    // Keys that change nothing without their curve, and a force element on one body.
    for (const auto& [scale, curve] : {std::pair{"spring_scale", "spring_curve"}, {"damper_scale", "damper_curve"}})
      if (t.contains(scale) && !t.contains(curve))
        model_.warnings.push_back(fmt::format("{}: {} scales {}, which force '{}' does not have: it changes nothing",
                                              t.where(scale), scale, curve, name));
    if (f.marker_j >= 0) {
      const int body = model_.markers[static_cast<std::size_t>(f.marker_i)].body;
      if (body == model_.markers[static_cast<std::size_t>(f.marker_j)].body)
        model_.warnings.push_back(fmt::format(
            "{}: force '{}' acts between two markers of one body ({}): its forces cancel, it changes nothing",
            t.where(), name, body < 0 ? std::string("ground") : model_.bodies[static_cast<std::size_t>(body)].name));
    }
    refuse_keys_of_other_kinds<ForceKinds>(t, "force", "type", f.kind, [](int kind, ElementReader& r) {
      ForceElement dummy;
      ForceKinds::visit(kind, [&](auto k) { decltype(k)::type::read(r, dummy); });
    });
    t.finish();
    model_.forces.push_back(std::move(f));
  }

  void read_tire(const std::string& name, io::TomlTable& t) {
    Tire ty;
    ty.name = name;
    ty.source = t.where();
    ty.marker = marker_index(t, "marker");
    if (model_.markers[ty.marker].body < 0)
      throw input_error("{}: a tire's marker must be on a body", t.where("marker"));
    ty.cornering_stiffness = value(t, "cornering_stiffness", "N/rad", 1e-300, 1e300);
    ty.friction = value(t, "friction", "1", 1e-300, 10.0);
    ty.relaxation_length = value(t, "relaxation_length", "m", 1e-300, 1e300);
    ty.pneumatic_trail = value_or(t, "pneumatic_trail", 0.0, "m", -1e300, 1e300);
    ty.speed = value(t, "speed", "m/s", -1e300, 1e300);
    if (t.contains("load") && (t.contains("radial_stiffness") || t.contains("radial_damping")))
      throw input_error(
          "{}: a tire either carries a prescribed 'load' or deflects on 'radial_stiffness' (and 'radial_damping'); "
          "expected one of the two, not both",
          t.where(t.contains("radial_stiffness") ? "radial_stiffness" : "radial_damping"));
    if (t.has("load")) {
      ty.prescribed_load = true;
      ty.load = value(t, "load", "N", 1e-300, 1e300);
    } else {
      ty.prescribed_load = false;
      ty.radial_stiffness = value(t, "radial_stiffness", "N/m", 1e-300, 1e300);
      ty.radial_damping = value_or(t, "radial_damping", 0.0, "N s/m", 0.0, 1e300);
    }
    ty.runway_height = value_or(t, "runway_height", 0.0, "m", -1e300, 1e300);
    KeysOf keys(*this, t);
    const int model_kind = TireModels::index(t.choice("model", kind_names<TireModels>(), std::string("relaxation")));
    ty.model = read_tire_model(model_kind, keys);
    if (t.has("runway_direction")) {
      ty.runway_direction = t.vector3("runway_direction");
      if (std::abs(ty.runway_direction.z()) > 1e-12 || ty.runway_direction.norm() == 0)
        throw input_error("{}: expected a horizontal direction", t.where("runway_direction"));
      ty.runway_direction.normalize();
    }
    refuse_keys_of_other_kinds<TireModels>(t, "tire", "model", model_kind,
                                           [](int kind, ElementReader& r) { (void)read_tire_model(kind, r); });
    t.finish();
    model_.tires.push_back(std::move(ty));
  }

  friend class KeysOf;
  const toml::table& root_;
  std::string file_;
  ModesLoader loader_;
  Model model_;
  std::map<std::string, int> index_;

 public:
  /// Parameters are read first so that values anywhere may name them.
  void read_parameter_table() {
    const toml::node* node = root_.get("parameters");
    if (!node) return;
    const auto* tab = node->as_table();
    if (!tab) throw input_error("{}: [parameters] must be a table", file_);
    // In file order (toml++ keeps keys sorted): parameters are indexed as written.
    std::vector<std::pair<std::size_t, std::string>> order;
    for (const auto& [key, item] : *tab) order.emplace_back(item.source().begin.line, std::string(key.str()));
    std::sort(order.begin(), order.end());
    for (const auto& [line, name] : order) {
      const toml::node& item = *tab->get(name);
      const auto* pt = item.as_table();
      io::TomlTable root(root_, file_, "");
      if (!pt)
        throw input_error("{}: parameter '{}' must be {{ value = ..., unit = \"...\" }}", root.where("parameters"),
                          name);
      io::TomlTable t(*pt, file_, "parameters." + name);
      Parameter p;
      p.name = name;
      p.value = t.number("value");
      p.unit = t.string_or("unit", "1");
      if (std::find(kUnits.begin(), kUnits.end(), p.unit) == kUnits.end())
        throw input_error("{}: unknown unit '{}' (known: {})", t.where("unit"), p.unit, fmt::join(kUnits, ", "));
      // Its own range, optional: what the model is meant for (a load that stays positive).
      if (t.has("min")) {
        p.min = t.number("min");
        p.min_reason = fmt::format("{}", t.where("min"));
      }
      if (t.has("max")) {
        p.max = t.number("max");
        p.max_reason = fmt::format("{}", t.where("max"));
      }
      if (p.min > p.max) throw input_error("{}: {} is above max = {}", t.where("min"), p.min, p.max);
      if (p.value < p.min || p.value > p.max)
        throw input_error("{}: {} is outside the parameter's range [{}, {}]", t.where("value"), p.value, p.min, p.max);
      t.finish();
      index_[name] = static_cast<int>(model_.parameters.size());
      model_.parameters.push_back(std::move(p));
    }
  }
};

int KeysOf::marker(const std::string& key) { return reader_.marker_index(table_, key); }
int KeysOf::body_of(int marker) const { return reader_.model_.markers[marker].body; }
Value KeysOf::value(const std::string& key, const std::string& unit, double lo, double hi) {
  return reader_.value(table_, key, unit, lo, hi);
}
Value KeysOf::value_or(const std::string& key, double fallback, const std::string& unit, double lo, double hi) {
  return reader_.value_or(table_, key, fallback, unit, lo, hi);
}
Value3 KeysOf::value3_or_zero(const std::string& key, const std::string& unit) {
  return reader_.value3_or_zero(table_, key, unit);
}
Curve KeysOf::curve(const std::string& key) { return reader_.curve(table_, key); }

}  // namespace

ModesLoader file_modes_loader(const std::filesystem::path& base) {
  return [base](const std::string& /*body*/, const std::string& modes) {
    std::filesystem::path path(modes);
    if (path.is_relative()) path = base / path;
    const reduce::ModesFile f = reduce::read_modes_file(path);
    auto d = std::make_shared<FlexibleData>();
    d->file = path.string();
    d->sha256 = io::hashed_input(path).sha256;
    const reduce::Invariants& inv = f.invariants;
    d->mass = inv.mass;
    d->first_moment = inv.first_moment;
    d->inertia = inv.inertia;
    d->s_psi = inv.s_psi;
    d->i_psi = inv.i_psi;
    d->m_ee = inv.m_ee;  // consistent-mass invariants (reduce/invariants.h): M_ee = I
    d->j1 = inv.j1;
    d->j2 = inv.j2;
    d->g = inv.g;
    d->omega2 = f.omega2;
    // One ratio for the whole set (as shimmy-reduce --damping writes it), NaN where they differ.
    d->damping_ratio = f.modal_damping.size() == 0 ? 0.0 : f.modal_damping[0];
    if (f.modal_damping.size() > 0 && f.modal_damping.maxCoeff() != f.modal_damping.minCoeff())
      d->damping_ratio = std::numeric_limits<double>::quiet_NaN();
    d->interfaces = f.interface_names;
    d->master_positions = f.master_positions;
    d->psi_masters = f.psi_masters;
    d->prepare_inertia_forms();
    return d;
  };
}

std::vector<int> unheld_bodies(const Model& model) {
  std::vector<bool> held(model.bodies.size(), false);
  auto hold = [&](int marker) {
    if (marker < 0) return;
    const int body = model.markers[static_cast<std::size_t>(marker)].body;
    if (body >= 0) held[static_cast<std::size_t>(body)] = true;
  };
  for (const Joint& j : model.joints) {
    hold(j.marker_i);
    hold(j.marker_j);
    hold(j.marker_i2);
  }
  for (const ForceElement& f : model.forces) {
    hold(f.marker_i);
    hold(f.marker_j);
  }
  for (const Tire& t : model.tires) hold(t.marker);
  std::vector<int> out;
  for (std::size_t b = 0; b < held.size(); ++b)
    if (!held[b]) out.push_back(static_cast<int>(b));
  return out;
}

namespace {
/// A part file given for a model file: said so (its keys had been "unknown key 'geometry'").
void refuse_part_file(const toml::table& root, const std::string& source) {
  if (root.contains("geometry") && !root.contains("bodies"))
    throw input_error(
        "{}: a part file (it has [geometry]), not a model file; expected [bodies], [markers], [joints], ... "
        "(docs/model-file.md); a part file is read by shimmy-mesh",
        source);
}
}  // namespace

Model read_model_text(std::string_view text, const std::string& source, const ModesLoader& loader) {
  const toml::table root = io::parse_toml_text(text, source);
  refuse_part_file(root, source);
  Reader r(root, source, loader);
  r.read_parameter_table();
  return r.read();
}

Model read_model_file(const std::filesystem::path& path) {
  const toml::table root = io::parse_toml_file(path);
  refuse_part_file(root, path.string());
  Reader r(root, path.string(), file_modes_loader(path.parent_path()));
  r.read_parameter_table();
  return r.read();
}

}  // namespace shimmy::assemble
