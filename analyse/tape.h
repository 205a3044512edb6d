#pragma once
/// \file Reverse-mode automatic differentiation: a number recorded on a tape.
///
/// `Taped<V>` carries a value of type V (double, or a `Dual` for forward-over-reverse) and
/// the index of the tape node that made it. Every operation on recorded numbers appends one
/// node with the partial derivatives of its result with respect to its (at most two)
/// operands; a reverse sweep then gives the gradients of any combinations y^T F of the
/// outputs with respect to every input at once, at the cost of a few residuals. With
/// V = Dual<double, 2>, inputs whose lanes hold two directions x_1, x_2, the gradients' lanes
/// are (d/du)(y^T F_u x_k): the rows the minimally augmented Newton matrices need, which
/// forward mode can only get by building the whole second derivative d(F_u x_k)/du.
///
/// Residuals are written once as templates over the scalar type (see dual.h): the same code
/// runs on Taped numbers. Numbers that do not depend on an input (parameters of the model's
/// data, constants) are not recorded. One tape is recorded at a time on each thread:
///
///     Tape<V> tape;
///     {
///       TapeRecording<V> recording(tape);
///       std::vector<Taped<V>> x = {tape.input(1.0), tape.input(2.0)};
///       Taped<V> f = x[0] * sin(x[1]);
///       auto adjoints = tape.sweep<1>({{f.index, {V(1.0)}}});  // adjoints[input k][0] = df/dx_k
///     }

#include "analyse/dual.h"
#include "io/memory.h"

#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace shimmy::analyse {

/// An allocator for the tape and its adjoints, whose first use on a thread fills megabytes:
/// blocks of 2 MiB and more are mapped on their own, aligned and marked for transparent
/// huge pages, so that filling them faults a few huge pages in instead of thousands of
/// small ones. On the nose gear the first reverse sweep on a thread took 19 ms where the
/// next take 0.8 ms: 1,500 page faults for the 6 MB of the tape, at about 12 us each in a
/// virtual machine. Smaller blocks come from the heap.
template <typename T>
struct HugePageAllocator {
  using value_type = T;
  static constexpr std::size_t k_huge = io::k_huge_page_bytes;
  HugePageAllocator() = default;
  template <typename U>
  constexpr HugePageAllocator(const HugePageAllocator<U>& /*other*/) noexcept {}  // NOLINT(google-explicit-constructor)
  [[nodiscard]] T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= k_huge) return static_cast<T*>(io::map_huge_pages(rounded(bytes)));
    return static_cast<T*>(::operator new (bytes, std::align_val_t{alignof(T)}));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= k_huge)
      io::unmap_huge_pages(p, rounded(bytes));
    else
      ::operator delete (p, std::align_val_t{alignof(T)});
  }
  friend bool operator==(const HugePageAllocator&, const HugePageAllocator&) { return true; }

 private:
  static std::size_t rounded(std::size_t bytes) { return (bytes + k_huge - 1) / k_huge * k_huge; }
};

template <typename V>
class Tape;

/// The tape that operations on Taped<V> numbers record on, on this thread (null: none).
template <typename V>
inline thread_local Tape<V>* active_tape = nullptr;

template <typename V>
struct Taped {
  V v{};
  int index = -1;  // tape node that made it; -1: a constant (depends on no input)

  constexpr Taped() = default;
  constexpr Taped(double value) : v(value) {}  // NOLINT(google-explicit-constructor): constants mix freely
  template <typename U>
  requires(!std::is_same_v<U, double> && std::is_convertible_v<U, V>) constexpr Taped(const U& value)
      : v(value) {}  // NOLINT(google-explicit-constructor)

  Taped& operator+=(const Taped& o) { return *this = *this + o; }
  Taped& operator-=(const Taped& o) { return *this = *this - o; }
  Taped& operator*=(const Taped& o) { return *this = *this * o; }
  Taped& operator/=(const Taped& o) { return *this = *this / o; }
};

/// The operations recorded since the last `clear`: node k made the number of index k from
/// operands a and b (-1: none) with partial derivatives da, db.
template <typename V>
class Tape {
 public:
  struct Node {
    int a, b;
    V da, db;
  };

  void clear() {
    nodes_.clear();
    inputs_ = 0;
    // As long as the longest tape any thread has swept: a thread's first recording then
    // does not copy its nodes over again at each doubling.
    if (const std::size_t longest = longest_.load(std::memory_order_relaxed); nodes_.capacity() < longest)
      nodes_.reserve(longest);
  }
  /// A new independent variable (inputs are numbered 0, 1, ... in the order they are made,
  /// before any operation).
  Taped<V> input(const V& value) {
    Taped<V> x;
    x.v = value;
    x.index = push(-1, V(0.0), -1, V(0.0));
    ++inputs_;
    return x;
  }
  int push(int a, const V& da, int b, const V& db) {
    nodes_.push_back({a, b, da, db});
    return static_cast<int>(nodes_.size()) - 1;
  }
  [[nodiscard]] int size() const { return static_cast<int>(nodes_.size()); }
  [[nodiscard]] int inputs() const { return inputs_; }

  /// Reverse sweep with S seeds: `seeds` lists (node, adjoints) pairs (an output's index and
  /// its weights y_s; repeated nodes add up, constants (-1) are skipped). Returns the
  /// adjoints of the inputs, sum_i y_s,i dF_i/dx_k in entry [k][s].
  template <int S>
  std::vector<std::array<V, S>> sweep(const std::vector<std::pair<int, std::array<V, S>>>& seeds) const {
    // The adjoints of every node live in one buffer per thread, kept from sweep to sweep:
    // allocated afresh, its megabytes were faulted in again each time, and threads sweeping
    // at once spent more time in the kernel than in the sweep.
    thread_local std::vector<std::array<V, S>, HugePageAllocator<std::array<V, S>>> adj;
    adj.assign(nodes_.size(), std::array<V, S>{});
    for (std::size_t longest = longest_.load(std::memory_order_relaxed);
         longest < nodes_.size() &&
         !longest_.compare_exchange_weak(longest, nodes_.size(), std::memory_order_relaxed);) {
    }
    for (const auto& [node, y] : seeds)
      if (node >= 0)
        for (int s = 0; s < S; ++s) adj[node][s] += y[s];
    for (int k = size() - 1; k >= inputs_; --k) {
      const Node& n = nodes_[k];
      const std::array<V, S>& ak = adj[k];
      if (n.a >= 0)
        for (int s = 0; s < S; ++s) adj[n.a][s] += n.da * ak[s];
      if (n.b >= 0)
        for (int s = 0; s < S; ++s) adj[n.b][s] += n.db * ak[s];
    }
    return {adj.begin(), adj.begin() + inputs_};
  }

 private:
  std::vector<Node, HugePageAllocator<Node>> nodes_;
  int inputs_ = 0;
  static inline std::atomic<std::size_t> longest_{0};
};

/// Makes `tape` (cleared) the one Taped<V> operations record on, for the scope's lifetime.
template <typename V>
class TapeRecording {
 public:
  explicit TapeRecording(Tape<V>& tape) : previous_(active_tape<V>) {
    tape.clear();
    active_tape<V> = &tape;
  }
  ~TapeRecording() { active_tape<V> = previous_; }
  TapeRecording(const TapeRecording&) = delete;
  TapeRecording& operator=(const TapeRecording&) = delete;

 private:
  Tape<V>* previous_;
};

template <typename V>
double value_of(const Taped<V>& x) {
  return value_of(x.v);
}

namespace detail {
/// The result `value` of an operation on a and b with partials da, db (a node only when an
/// operand is recorded).
template <typename V>
Taped<V> record(const V& value, const Taped<V>& a, const V& da, const Taped<V>& b, const V& db) {
  Taped<V> r;
  r.v = value;
  if (a.index >= 0 || b.index >= 0) r.index = active_tape<V>->push(a.index, da, b.index, db);
  return r;
}
template <typename V>
Taped<V> record(const V& value, const Taped<V>& a, const V& da) {
  Taped<V> r;
  r.v = value;
  if (a.index >= 0) r.index = active_tape<V>->push(a.index, da, -1, V(0.0));
  return r;
}
}  // namespace detail

template <typename V>
Taped<V> operator+(const Taped<V>& a, const Taped<V>& b) {
  return detail::record(V(a.v + b.v), a, V(1.0), b, V(1.0));
}
template <typename V>
Taped<V> operator-(const Taped<V>& a, const Taped<V>& b) {
  return detail::record(V(a.v - b.v), a, V(1.0), b, V(-1.0));
}
template <typename V>
Taped<V> operator*(const Taped<V>& a, const Taped<V>& b) {
  return detail::record(V(a.v * b.v), a, b.v, b, a.v);
}
template <typename V>
Taped<V> operator/(const Taped<V>& a, const Taped<V>& b) {
  const V inv = V(1.0) / b.v;
  const V r = a.v * inv;
  return detail::record(r, a, inv, b, V(-r * inv));
}
template <typename V>
Taped<V> operator-(const Taped<V>& a) {
  return detail::record(V(-a.v), a, V(-1.0));
}
template <typename V>
Taped<V> operator+(const Taped<V>& a) {
  return a;
}

// With a double: one operand, one partial.
template <typename V>
Taped<V> operator+(const Taped<V>& a, double b) {
  return detail::record(V(a.v + b), a, V(1.0));
}
template <typename V>
Taped<V> operator+(double a, const Taped<V>& b) {
  return b + a;
}
template <typename V>
Taped<V> operator-(const Taped<V>& a, double b) {
  return detail::record(V(a.v - b), a, V(1.0));
}
template <typename V>
Taped<V> operator-(double a, const Taped<V>& b) {
  return detail::record(V(a - b.v), b, V(-1.0));
}
template <typename V>
Taped<V> operator*(const Taped<V>& a, double b) {
  return detail::record(V(a.v * b), a, V(b));
}
template <typename V>
Taped<V> operator*(double a, const Taped<V>& b) {
  return b * a;
}
template <typename V>
Taped<V> operator/(const Taped<V>& a, double b) {
  return a * (1.0 / b);
}
template <typename V>
Taped<V> operator/(double a, const Taped<V>& b) {
  const V inv = V(1.0) / b.v;
  const V r = a * inv;
  return detail::record(r, b, V(-r * inv));
}

// Comparisons act on the value (branches in residuals pick a smooth piece).
template <typename V>
bool operator<(const Taped<V>& a, const Taped<V>& b) {
  return value_of(a) < value_of(b);
}
template <typename V>
bool operator>(const Taped<V>& a, const Taped<V>& b) {
  return value_of(a) > value_of(b);
}
template <typename V>
bool operator<(const Taped<V>& a, double b) {
  return value_of(a) < b;
}
template <typename V>
bool operator>(const Taped<V>& a, double b) {
  return value_of(a) > b;
}
template <typename V>
bool operator<(double a, const Taped<V>& b) {
  return a < value_of(b);
}
template <typename V>
bool operator>(double a, const Taped<V>& b) {
  return a > value_of(b);
}

// Elementary functions: value and derivative of V, found by argument-dependent lookup.
template <typename V>
Taped<V> exp(const Taped<V>& x) {
  using std::exp;
  const V e = exp(x.v);
  return detail::record(e, x, e);
}
template <typename V>
Taped<V> log(const Taped<V>& x) {
  using std::log;
  return detail::record(V(log(x.v)), x, V(V(1.0) / x.v));
}
template <typename V>
Taped<V> sqrt(const Taped<V>& x) {
  using std::sqrt;
  const V s = sqrt(x.v);
  return detail::record(s, x, V(V(0.5) / s));
}
template <typename V>
Taped<V> sin(const Taped<V>& x) {
  using std::cos;
  using std::sin;
  return detail::record(V(sin(x.v)), x, V(cos(x.v)));
}
template <typename V>
Taped<V> cos(const Taped<V>& x) {
  using std::cos;
  using std::sin;
  return detail::record(V(cos(x.v)), x, V(-sin(x.v)));
}
template <typename V>
Taped<V> tanh(const Taped<V>& x) {
  using std::tanh;
  const V t = tanh(x.v);
  return detail::record(t, x, V(V(1.0) - t * t));
}
template <typename V>
Taped<V> atan(const Taped<V>& x) {
  using std::atan;
  return detail::record(V(atan(x.v)), x, V(V(1.0) / (V(1.0) + x.v * x.v)));
}
template <typename V>
Taped<V> atan2(const Taped<V>& y, const Taped<V>& x) {
  using std::atan2;
  const V r2 = x.v * x.v + y.v * y.v;
  return detail::record(V(atan2(y.v, x.v)), y, V(x.v / r2), x, V(-y.v / r2));
}
template <typename V>
Taped<V> pow(const Taped<V>& x, double a) {
  using std::pow;
  return detail::record(V(pow(x.v, a)), x, V(a * pow(x.v, a - 1.0)));
}
/// |x| has a kink at 0; residuals that need smoothness should use a smooth absolute value.
template <typename V>
Taped<V> abs(const Taped<V>& x) {
  return value_of(x) < 0.0 ? -x : x;
}

}  // namespace shimmy::analyse
