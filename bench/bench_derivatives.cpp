// Benchmark of the derivatives the continuation engine asks of an assembled model (a
// model.h5 from shimmy-assemble, e.g. data/nose_gear/out/model.h5), each the median of
// repeated calls in the same run: the residual, F_u and F_p by forward mode at several
// chunk widths (lanes per pass over the colouring), the mass matrix, and the rows of the
// minimally augmented Newton matrix two ways: the whole second derivatives d(F_u x)/du by
// nested forward mode then contracted, and the same rows by one reverse sweep (tape.h).
//
//   bench_derivatives MODEL.h5 [REPEATS]      (default 30)

#include "analyse/system.h"
#include "bench/model_bench.h"

#include <fmt/format.h>

#include <algorithm>
#include <functional>
#include <random>
#include <vector>

using namespace shimmy;
using analyse::AutoDiffSystem;
using analyse::System;
using Vec = analyse::Vector;

namespace {

template <int Chunk>
double jacobian_seconds(const assemble::Multibody& mb, const Vec& u, const Vec& p, int repeats) {
  const AutoDiffSystem<assemble::Multibody, Chunk> s(mb);
  SparseMatrix fu;
  Matrix fp;
  return bench::median_seconds(repeats, [&] { s.jacobian(u, p, fu, &fp); });
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    fmt::print(stderr, "usage: bench_derivatives MODEL.h5 [REPEATS]\n");
    return 2;
  }
  const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 30;
  const bench::BenchModel model(argv[1]);
  const assemble::Multibody& mb = model.mb;
  const AutoDiffSystem<assemble::Multibody>& s = model.system;
  const int n = s.dimension();
  const Vec &u = model.u, &p = model.p;
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  Vec x1(n), x2(n), y1(n), y2(n);
  for (int i = 0; i < n; ++i) x1[i] = d(gen), x2[i] = d(gen), y1[i] = d(gen), y2[i] = d(gen);

  SparseMatrix pattern;
  {
    Matrix fp;
    s.jacobian(u, p, pattern, &fp);
  }
  fmt::print("{}: {} states, {} parameters, F_u {:.0f} % full, {} colours; median of {} calls\n", argv[1], n, p.size(),
             100.0 * double(pattern.nonZeros()) / (double(n) * n), s.colors(), repeats);
  Vec f;
  const double t_res = bench::median_seconds(repeats, [&] { s.residual(u, p, f); });
  fmt::print("{:<52} {:9.3f} ms\n", "residual F", 1e3 * t_res);
  const double t12 = jacobian_seconds<12>(mb, u, p, repeats);  // the stages' width (analyse/system.h)
  // Three widths only: each is one more instantiation of the model's residual to compile.
  for (const auto& [chunk, t] :
       {std::pair{4, jacobian_seconds<4>(mb, u, p, repeats)}, {8, jacobian_seconds<8>(mb, u, p, repeats)}, {12, t12}})
    fmt::print("{:<52} {:9.3f} ms {:6.2f} x chunk 12, {:5.1f} residuals\n",
               fmt::format("F_u and F_p, forward mode, chunk {} ({} passes)", chunk, (s.colors() + chunk - 1) / chunk),
               1e3 * t, t / t12, t / t_res);
  // The product an iterative refinement takes at each sweep (the Hopf residual's), F and
  // F_u [x y] in one pass.
  Vec fx, fy;
  const double t_times = bench::median_seconds(repeats, [&] { s.jacobian_times(u, p, x1, x2, f, fx, fy); });
  fmt::print("{:<52} {:9.3f} ms {:6.2f} x F_u, {:5.1f} residuals\n", "F and F_u [x y] (jacobian_times)", 1e3 * t_times,
             t_times / t12, t_times / t_res);
  const double t_mass = bench::median_seconds(repeats, [&] { (void)s.mass(u, p); });
  fmt::print("{:<52} {:9.3f} ms {:6.2f} x F_u\n", "mass matrix B", 1e3 * t_mass, t_mass / t12);
  System::SecondDerivatives h;
  System::SecondDerivativeRows rows;
  const double t_forward = bench::median_seconds(repeats, [&] {
    s.second_derivatives(u, p, x1, x2, h);
    for (int k = 0; k < 2; ++k) {
      rows.fu[0][k] = h.hf_u[k].transpose() * y1;
      rows.fu[1][k] = h.hf_u[k].transpose() * y2;
    }
  });
  const double t_reverse =
      bench::median_seconds(repeats, [&] { s.second_derivative_rows(u, p, x1, x2, y1, y2, rows); });
  fmt::print("{:<52} {:9.3f} ms {:6.2f} x F_u\n", "Newton rows: d(F_u x)/du by forward mode, contracted",
             1e3 * t_forward, t_forward / t12);
  fmt::print("{:<52} {:9.3f} ms {:6.2f} x F_u ({:.1f} x faster)\n", "Newton rows: one reverse sweep", 1e3 * t_reverse,
             t_reverse / t12, t_forward / t_reverse);
  return 0;
}
