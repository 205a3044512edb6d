#pragma once
// Shared by the benchmarks of an assembled model (bench_derivatives, bench_linear_algebra):
// the model read from a model.h5 with its initial state and parameters, and the median of
// repeated calls.

#include "assemble/model_h5.h"
#include "assemble/multibody.h"
#include "bench/bench_support.h"
#include "stages/multibody_ad.h"

#include <algorithm>
#include <functional>
#include <string>
#include <vector>

namespace shimmy::bench {

/// The median wall time of `repeats` calls of f, after one warm-up call (first touch of
/// the buffers).
inline double median_seconds(int repeats, const std::function<void()>& f) {
  std::vector<double> t;
  f();
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    f();
    t.push_back(seconds_since(t0));
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

/// An assembled model, its AD system, and the model's initial state and parameters.
struct BenchModel {
  explicit BenchModel(const std::string& path)
      : mb(assemble::read_model_h5(path)),
        system(mb),
        u(initial(mb.initial_state())),
        p(initial(mb.model().parameter_values())) {}
  assemble::Multibody mb;
  analyse::AutoDiffSystem<assemble::Multibody> system;
  analyse::Vector u, p;

 private:
  template <typename Values>
  static analyse::Vector initial(const Values& v) {
    return Eigen::Map<const analyse::Vector>(v.data(), Index(v.size()));
  }
};

}  // namespace shimmy::bench
