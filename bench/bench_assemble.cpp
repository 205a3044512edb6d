// Benchmark of the assembled equations: residual and exact (AD) Jacobian evaluation, the
// same Jacobian by finite differences, and one continuation step (corrector, spectrum,
// detection), for models of growing size built from N castering wheels (one body, one
// revolute joint, one yaw damper and one relaxation tire each: 21 descriptor states and 4
// independent states per wheel), rigid and with flexible forks (4 modes each, synthetic
// invariants: the cost, not the physics, is measured), all in the same run.
//
//   bench_assemble [N ...]     (default: 3 16 19 50)

#include "analyse/bifurcation.h"
#include "assemble/model_file.h"
#include "assemble/multibody.h"
#include "bench/bench_support.h"
#include "stages/multibody_ad.h"

#include <fmt/format.h>

using namespace shimmy;
using shimmy::Matrix;
using shimmy::Matrix3;

namespace {

std::string wheels(int n) {
  std::string s = "name = \"wheels\"\ngravity = [0, 0, -9.81]\n[parameters]\nV = { value = 10.0, unit = \"m/s\" }\n";
  for (int k = 0; k < n; ++k) {
    const double y = 2.0 * k, c = 15.0 + k % 7, e = 0.08 + 0.005 * (k % 5);
    s += fmt::format(R"(
[bodies.fork{0}]
mass = 10.0
inertia = [0.5, 0.5, 1.0]
position = [0.0, {1}, 0.0]
[markers.pivot_ground{0}]
body = "ground"
position = [0.0, {1}, 0.0]
[markers.pivot_fork{0}]
body = "fork{0}"
[markers.contact{0}]
body = "fork{0}"
position = [{3}, 0.0, -0.3]
[joints.steering{0}]
type = "revolute"
i = "pivot_ground{0}"
j = "pivot_fork{0}"
[forces.damper{0}]
type = "rotational"
i = "pivot_ground{0}"
j = "pivot_fork{0}"
damping = {2}
[tires.wheel{0}]
marker = "contact{0}"
cornering_stiffness = 2.0e4
friction = 0.8
relaxation_length = 0.5
speed = "V"
load = 1000.0
)",
                     k, y, c, e);
  }
  return s;
}

/// Makes every fork flexible with `modes` synthetic modes and its markers interface masters.
assemble::Model flexible_forks(assemble::Model m, int modes) {
  for (std::size_t b = 0; b < m.bodies.size(); ++b) {
    auto d = std::make_shared<assemble::FlexibleData>();
    d->mass = 10.0;
    d->inertia = Eigen::Vector3d(0.5, 0.5, 1.0).asDiagonal();
    d->s_psi = Matrix::Zero(3, modes);
    d->i_psi = Matrix::Zero(3, modes);
    d->m_ee = Matrix::Identity(modes, modes);
    d->omega2.resize(modes);
    for (int k = 0; k < modes; ++k) {
      d->omega2[k] = std::pow(2 * M_PI * (40.0 + 25.0 * k), 2);
      Matrix3 a = Matrix3::Zero();
      a(0, 0) = a(1, 1) = 0.01 * (k + 1);
      d->j1.push_back(a);
      Matrix g = Matrix::Zero(3, modes);
      g(2, (k + 1) % modes) = 0.001;
      d->g.push_back(g);
    }
    for (int k = 0; k < modes * modes; ++k) d->j2.push_back(1e-4 * Matrix3::Identity());
    std::vector<int> on_body;
    for (std::size_t mk = 0; mk < m.markers.size(); ++mk)
      if (m.markers[mk].body == static_cast<int>(b)) on_body.push_back(static_cast<int>(mk));
    d->master_positions.resize(3, on_body.size());
    d->psi_masters = Matrix::Zero(6 * on_body.size(), modes);
    for (std::size_t i = 0; i < on_body.size(); ++i) {
      assemble::Marker& mk = m.markers[on_body[i]];
      for (int c = 0; c < 3; ++c) d->master_positions(c, i) = mk.position[c].constant;
      d->interfaces.push_back(mk.name);
      mk.interface = static_cast<int>(i);
      for (int k = 0; k < modes; ++k) {
        d->psi_masters(6 * i + 1, k) = 0.05 * std::cos(1.0 + k + i);  // lateral
        d->psi_masters(6 * i + 5, k) = 0.2 * std::sin(2.0 + k - i);   // twist
      }
    }
    d->prepare_inertia_forms();
    m.bodies[b].flexible = d;
  }
  return m;
}

template <typename F>
double time_per_call(F&& f, double min_seconds = 0.3) {
  int calls = 0;
  const auto t0 = bench::Clock::now();
  do {
    f();
    ++calls;
  } while (bench::seconds_since(t0) < min_seconds);
  return bench::seconds_since(t0) / calls;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {3, 16, 19, 50, -2, -14};  // negative: flexible forks
  if (argc > 1) {
    sizes.clear();
    for (int i = 1; i < argc; ++i) sizes.push_back(std::atoi(argv[i]));
  }
  fmt::print("{:>6} {:>7} {:>6} | {:>11} {:>11} {:>11} {:>8} | {:>10} {:>10}\n", "wheels", "states", "indep", "F [us]",
             "AD F_u [us]", "FD F_u [us]", "FD/AD", "step [ms]", "AD err");
  for (int signed_n : sizes) {
    const int n = std::abs(signed_n);
    assemble::Model model = assemble::read_model_text(wheels(n), "wheels");
    if (signed_n < 0) model = flexible_forks(std::move(model), 4);
    analyse::AutoDiffSystem<assemble::Multibody> s(assemble::Multibody(std::move(model)));
    const auto u0 = s.model().initial_state();
    const auto pv = s.model().model().parameter_values();
    analyse::Vector u = Eigen::Map<const analyse::Vector>(u0.data(), u0.size());
    const analyse::Vector p = Eigen::Map<const analyse::Vector>(pv.data(), pv.size());
    for (int i = 0; i < u.size(); ++i) u[i] += 1e-3 * std::sin(0.37 * i);  // a general state
    analyse::Vector f;
    analyse::SparseMatrix j;
    const double t_f = time_per_call([&] { s.residual(u, p, f); });
    const double t_ad = time_per_call([&] { s.jacobian(u, p, j, nullptr); });
    analyse::Matrix fd(u.size(), u.size());
    const double t_fd = time_per_call([&] {
      analyse::Vector f0, f1;
      s.residual(u, p, f0);
      for (int k = 0; k < u.size(); ++k) {
        analyse::Vector x = u;
        const double h = 1e-7 * (1 + std::abs(u[k]));
        x[k] += h;
        s.residual(x, p, f1);
        fd.col(k) = (f1 - f0) / h;
      }
    });
    const double err = (analyse::Matrix(j) - fd).norm() / fd.norm();
    // One continuation step in V at the equilibrium (corrector + spectrum + tests).
    analyse::Vector ue = Eigen::Map<const analyse::Vector>(u0.data(), u0.size());
    analyse::BranchOptions o;
    o.continuation.max_points = 6;
    o.continuation.initial_step = o.continuation.max_step = 0.5;
    o.detect_hopf = false;  // the cost of a plain step
    const auto t0 = bench::Clock::now();
    const analyse::Branch b = analyse::continue_equilibria(s, ue, p, 0, o);
    const double t_step = bench::seconds_since(t0) / std::max<std::size_t>(1, b.u.size() - 1);
    fmt::print("{:>6} {:7d} {:6d} | {:11.1f} {:11.1f} {:11.1f} {:8.1f} | {:10.2f} {:10.1e}\n",
               signed_n < 0 ? fmt::format("{}f", n) : fmt::format("{}", n), s.dimension(), s.finite_eigenvalue_count(),
               1e6 * t_f, 1e6 * t_ad, 1e6 * t_fd, t_fd / t_ad, 1e3 * t_step, err);
    std::fflush(stdout);
  }
  fmt::print(
      "\nNf: N wheels with flexible forks (4 modes each).\n"
      "states: descriptor dimension; indep: independent states (finite eigenvalues).\n"
      "FD: one-sided differences, n + 1 residuals. AD err: |J_AD - J_FD| / |J_FD| (the FD error).\n");
  return 0;
}
