#include "analyse/branch_file.h"

#include "io/atomic_output.h"
#include "io/error.h"

#include <fmt/ostream.h>

#include <algorithm>
#include <fstream>

namespace shimmy::analyse {
namespace {

constexpr const char* kSchema = "shimmy.branch";
constexpr std::int64_t kVersion = 1;

Matrix rows_of(const std::vector<Vector>& v, int cols) {
  Matrix m(v.size(), cols);
  for (std::size_t i = 0; i < v.size(); ++i) m.row(i) = v[i].transpose();
  return m;
}

PointType type_from_label(const std::string& s) {
  for (PointType t : {PointType::hopf, PointType::fold, PointType::branch_point, PointType::bogdanov_takens,
                      PointType::bautin, PointType::zero_hopf, PointType::cusp_or_unclassified})
    if (s == label(t)) return t;
  throw input_error("branch file: unknown special point label '{}'", s);
}

void write_one(io::h5::Group& g, const Branch& b) {
  const int n = b.u.empty() ? 0 : static_cast<int>(b.u.front().size());
  const int np = static_cast<int>(b.parameter_names.size());
  g.set_attribute("kind", b.kind);
  std::vector<std::string> free;
  for (int k : b.free_parameters) free.push_back(b.parameter_names[k]);
  g.set_attribute("free_parameters", free);
  g.set_attribute("stop_reason", std::string(describe(b.stop_reason)));
  g.set_attribute("seconds", b.seconds);
  g.write_strings("parameter_names", b.parameter_names);
  g.write_matrix("u", rows_of(b.u, n), "(n_points, n_states)", "state at each point");
  g.write_matrix("p", rows_of(b.p, np), "(n_points, n_parameters)", "all parameters at each point");
  std::vector<std::int64_t> unstable(b.unstable.begin(), b.unstable.end());
  g.write("unstable", std::span<const std::int64_t>(unstable), {unstable.size()}, "(n_points,)",
          "number of finite eigenvalues with positive real part (-1: not computed)");
  std::vector<std::uint8_t> stable;
  for (int k : b.unstable) stable.push_back(k == 0 ? 1 : 0);
  g.write("stable", std::span<const std::uint8_t>(stable), {stable.size()}, "(n_points,)",
          "1 if asymptotically stable");
  g.write_vector("step", Eigen::Map<const Vector>(b.step.data(), b.step.size()), "(n_points,)", "arclength step");
  if (!b.omega.empty()) {
    g.write_vector("omega", Eigen::Map<const Vector>(b.omega.data(), b.omega.size()), "(n_points,)",
                   "Hopf angular frequency, rad/s");
    g.write_vector("l1", Eigen::Map<const Vector>(b.l1.data(), b.l1.size()), "(n_points,)",
                   "first Lyapunov coefficient");
  }
  if (!b.eigenvalues.empty()) {
    Eigen::Index k = 0;
    for (const auto& e : b.eigenvalues) k = std::max(k, e.size());
    Matrix re = Matrix::Constant(b.eigenvalues.size(), k, NAN), im = re;
    for (std::size_t i = 0; i < b.eigenvalues.size(); ++i)
      for (Eigen::Index j = 0; j < b.eigenvalues[i].size(); ++j) {
        re(i, j) = b.eigenvalues[i][j].real();
        im(i, j) = b.eigenvalues[i][j].imag();
      }
    g.write_matrix("eigenvalues_real", re, "(n_points, n_eigenvalues)", "sorted by decreasing real part; NaN pads");
    g.write_matrix("eigenvalues_imag", im, "(n_points, n_eigenvalues)", "imaginary parts");
  }
  if (!b.critical_modes.empty()) {
    Matrix re(b.critical_modes.size(), n), im(b.critical_modes.size(), n);
    for (std::size_t i = 0; i < b.critical_modes.size(); ++i) {
      re.row(i) = b.critical_modes[i].real().transpose();
      im.row(i) = b.critical_modes[i].imag().transpose();
    }
    g.write_matrix("critical_mode_real", re, "(n_points, n_states)", "eigenvector of the rightmost eigenvalue");
    g.write_matrix("critical_mode_imag", im, "(n_points, n_states)", "imaginary part");
  }
  if (!b.monitor_names.empty()) {
    Matrix m(b.monitors.size(), b.monitor_names.size());
    for (std::size_t i = 0; i < b.monitors.size(); ++i)
      for (std::size_t j = 0; j < b.monitor_names.size(); ++j) m(i, j) = b.monitors[i][j];
    g.write_strings("monitor_names", b.monitor_names);
    g.write_matrix("monitors", m, "(n_points, n_monitors)", "user monitor functions");
  }
  io::h5::Group s = g.create_group("special");
  std::vector<std::string> labels, notes;
  std::vector<std::int64_t> index;
  std::vector<std::uint8_t> located;
  std::vector<Vector> su, sp;
  Vector omega(b.special.size()), l1(b.special.size());
  Matrix bracket(b.special.size(), 2);
  Matrix mode_re = Matrix::Zero(b.special.size(), n), mode_im = mode_re;
  for (std::size_t i = 0; i < b.special.size(); ++i) {
    const SpecialPoint& x = b.special[i];
    labels.emplace_back(label(x.type));
    notes.push_back(x.note);
    index.push_back(x.index);
    located.push_back(x.located ? 1 : 0);
    su.push_back(x.u);
    sp.push_back(x.p);
    omega[i] = x.omega;
    l1[i] = x.l1;
    bracket(i, 0) = x.bracket_lo;
    bracket(i, 1) = x.bracket_hi;
    if (x.mode.size() == n) {
      mode_re.row(i) = x.mode.real().transpose();
      mode_im.row(i) = x.mode.imag().transpose();
    }
  }
  s.write_strings("label", labels, "HB Hopf, LP fold, BP branch point, BT, GH Bautin, ZH zero-Hopf");
  s.write_strings("note", notes);
  s.write("index", std::span<const std::int64_t>(index), {index.size()}, "(n_special,)", "preceding branch point");
  s.write("located", std::span<const std::uint8_t>(located), {located.size()}, "(n_special,)",
          "1 if refined on the augmented system");
  s.write_matrix("u", rows_of(su, n), "(n_special, n_states)");
  s.write_matrix("p", rows_of(sp, np), "(n_special, n_parameters)");
  s.write_vector("omega", omega, "(n_special,)", "Hopf angular frequency, rad/s (NaN otherwise)");
  s.write_vector("l1", l1, "(n_special,)", "first Lyapunov coefficient: < 0 supercritical, > 0 subcritical");
  s.write_matrix("bracket", bracket, "(n_special, 2)",
                 "continued parameter's interval of the detecting step (NaN on curves); an unlocated point is only "
                 "known to lie in it");
  s.write_matrix("mode_real", mode_re, "(n_special, n_states)", "critical eigenvector, real part");
  s.write_matrix("mode_imag", mode_im, "(n_special, n_states)", "critical eigenvector, imaginary part");
}

}  // namespace

void write_branch_file(const std::filesystem::path& path, const std::vector<NamedBranch>& branches,
                       io::Provenance provenance, const BranchLabels& labels) {
  io::OutputSet outputs;
  write_branch_file(outputs, path, branches, std::move(provenance), labels);
  outputs.commit();
}

void write_branch_file(io::OutputSet& outputs, const std::filesystem::path& path,
                       const std::vector<NamedBranch>& branches, io::Provenance provenance,
                       const BranchLabels& labels) {
  io::h5::write_file(outputs.add(path), [&](io::h5::Group& root) {
    provenance.schema = kSchema;
    provenance.schema_version = kVersion;
    io::write_provenance(root, provenance);
    if (!labels.state_names.empty()) root.write_strings("state_names", labels.state_names);
    if (!labels.parameter_units.empty()) root.write_strings("parameter_units", labels.parameter_units);
    io::h5::Group all = root.create_group("branches");
    std::vector<std::string> names;
    for (const auto& nb : branches) {
      io::h5::Group g = all.create_group(nb.name);
      write_one(g, *nb.branch);
      names.push_back(nb.name);
    }
    all.set_attribute("order", names);
  });
}

void write_special_points_csv(const std::filesystem::path& path, const std::vector<NamedBranch>& branches) {
  io::OutputSet outputs;
  write_special_points_csv(outputs, path, branches);
  outputs.commit();
}

void write_special_points_csv(io::OutputSet& outputs, const std::filesystem::path& path,
                              const std::vector<NamedBranch>& branches) {
  io::write_text_file(outputs.add(path), [&](std::ostream& f) {
    std::vector<std::string> names =
        branches.empty() ? std::vector<std::string>{} : branches[0].branch->parameter_names;
    f << "branch,label,type";
    for (const auto& n : names) f << ',' << n;
    f << ",omega,frequency_hz,l1,criticality,located,bracket_lo,bracket_hi,note\n";
    for (const auto& nb : branches)
      for (const SpecialPoint& s : nb.branch->special) {
        f << nb.name << ',' << label(s.type) << ',' << describe(s.type);
        // An unlocated point has no value for its free parameters, only its bracket.
        const auto& free = nb.branch->free_parameters;
        for (int k = 0; k < s.p.size(); ++k) {
          const bool is_free = std::find(free.begin(), free.end(), k) != free.end();
          f << ',' << (s.located || !is_free ? fmt::format("{:.12g}", s.p[k]) : std::string());
        }
        f << ',' << fmt::format("{:.12g}", s.omega) << ',' << fmt::format("{:.12g}", s.omega / (2 * M_PI)) << ','
          << fmt::format("{:.6g}", s.l1) << ','
          << (std::isnan(s.l1) ? "" : (s.l1 < 0 ? "supercritical" : "subcritical")) << ',' << (s.located ? 1 : 0) << ','
          << fmt::format("{:.12g}", s.bracket_lo) << ',' << fmt::format("{:.12g}", s.bracket_hi) << ",\"" << s.note
          << "\"\n";
      }
  });
}

Branch read_branch(const std::filesystem::path& path, const std::string& name) {
  io::h5::File file = io::h5::File::open(path);
  const io::h5::Group root = file.root();
  io::check_schema(root, kSchema, kVersion);
  const io::h5::Group all = root.open_group("branches");
  if (!all.contains(name)) throw input_error("{}: no branch '{}'", path.string(), name);
  const io::h5::Group g = all.open_group(name);
  Branch b;
  b.kind = g.string_attribute("kind");
  b.parameter_names = g.read_strings("parameter_names");
  b.stop_reason = stop_reason_from(g.string_attribute("stop_reason"));
  const Matrix u = g.read_matrix("u"), p = g.read_matrix("p");
  for (Eigen::Index i = 0; i < u.rows(); ++i) {
    b.u.push_back(u.row(i).transpose());
    b.p.push_back(p.row(i).transpose());
  }
  for (auto k : g.read_ints("unstable")) b.unstable.push_back(static_cast<int>(k));
  if (g.contains("eigenvalues_real")) {
    const Matrix re = g.read_matrix("eigenvalues_real"), im = g.read_matrix("eigenvalues_imag");
    for (Eigen::Index i = 0; i < re.rows(); ++i) {
      std::vector<Complex> e;
      for (Eigen::Index j = 0; j < re.cols(); ++j)
        if (!std::isnan(re(i, j))) e.emplace_back(re(i, j), im(i, j));
      b.eigenvalues.push_back(Eigen::Map<CVector>(e.data(), e.size()));
    }
  }
  const io::h5::Group s = g.open_group("special");
  const auto labels = s.read_strings("label");
  const Matrix su = s.read_matrix("u"), sp = s.read_matrix("p");
  const Vector om = s.read_vector("omega"), l1 = s.read_vector("l1");
  for (std::size_t i = 0; i < labels.size(); ++i) {
    SpecialPoint x;
    x.type = type_from_label(labels[i]);
    x.u = su.row(i).transpose();
    x.p = sp.row(i).transpose();
    x.omega = om[i];
    x.l1 = l1[i];
    b.special.push_back(std::move(x));
  }
  if (s.contains("bracket")) {
    const Matrix br = s.read_matrix("bracket");
    if (br.rows() != static_cast<Eigen::Index>(b.special.size()) || br.cols() != 2)
      throw input_error("{}: branch '{}': special/bracket has shape ({}, {}), expected ({}, 2)", path.string(), name,
                        br.rows(), br.cols(), b.special.size());
    for (std::size_t i = 0; i < b.special.size(); ++i) {
      b.special[i].bracket_lo = br(static_cast<Eigen::Index>(i), 0);
      b.special[i].bracket_hi = br(static_cast<Eigen::Index>(i), 1);
    }
  }
  return b;
}

}  // namespace shimmy::analyse
