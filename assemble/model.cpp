#include "assemble/model.h"

#include "assemble/flexible_inertia.h"
#include "assemble/joints/registry.h"
#include "io/check.h"

namespace shimmy::assemble {

int Joint::equations() const { return joint_equations(kind); }

int Joint::coordinates() const { return joint_coordinates(kind); }

void FlexibleData::prepare_inertia_forms() {
  const int m = modes();
  SHIMMY_CHECK(j1.size() == static_cast<std::size_t>(m) && j2.size() == static_cast<std::size_t>(m * m),
               "prepare_inertia_forms: {} has {} J1 and {} J2 for {} modes", file, j1.size(), j2.size(), m);
  j1_forms.assign(static_cast<std::size_t>(6 * m), 0.0);
  j2_forms.assign(static_cast<std::size_t>(6 * m * m), 0.0);
  for (int t = 0; t < 6; ++t) {
    const auto [r, c] = k_inertia_entries[t];
    j0_forms[static_cast<std::size_t>(t)] = 0.5 * (inertia(r, c) + inertia(c, r));
    for (int k = 0; k < m; ++k) {
      const Matrix3& a = j1[static_cast<std::size_t>(k)];
      j1_forms[static_cast<std::size_t>(t * m + k)] = 0.5 * (a(r, c) + a(c, r));
      for (int l = 0; l < m; ++l) {
        const Matrix3& kl = j2[static_cast<std::size_t>(k * m + l)];
        const Matrix3& lk = j2[static_cast<std::size_t>(l * m + k)];
        j2_forms[static_cast<std::size_t>((t * m + k) * m + l)] = 0.25 * (kl(r, c) + kl(c, r) + lk(r, c) + lk(c, r));
      }
    }
  }
}

std::vector<std::string> Model::parameter_names() const {
  std::vector<std::string> r;
  for (const auto& p : parameters) r.push_back(p.name);
  return r;
}

std::vector<double> Model::parameter_values() const {
  std::vector<double> r;
  for (const auto& p : parameters) r.push_back(p.value);
  return r;
}

}  // namespace shimmy::assemble
