#pragma once
// The adaptive normalized Gaussian basis (the paper's eq. (4)) shared by critic and actor.

#include <array>
#include <cstddef>
#include <new>
#include <vector>

namespace vrl::learning {

inline constexpr int kStateDim = 4;

/// The learner's state (theta rad, theta_dot rad/s, x m, x_dot m/s).
using State = std::array<double, kStateDim>;

/// Every array the basis and the learner compute on, aligned to the widest vector register
/// (AVX-512) so that vectorised loops over them need no scalar peel. Results do not depend on
/// it: every sum runs in a fixed order (core/portable_math.h).
template <class T>
struct Aligned64 {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};  // one AVX-512 register
  Aligned64() = default;
  template <class U>
  Aligned64(const Aligned64<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, std::size_t) { ::operator delete(p, kAlign); }
  friend bool operator==(const Aligned64&, const Aligned64&) { return true; }
};
using AlignedVector = std::vector<double, Aligned64<double>>;

/// Basis centres with the diagonal metric M = diag(mu) common to every unit.
/// Centres are stored per dimension (structure of arrays), pre-scaled by mu, so that one
/// evaluation is a few vectorised passes over K contiguous doubles.
class GaussianBasis {
 public:
  GaussianBasis() = default;
  explicit GaussianBasis(const State& mu) : mu_(mu) {}

  /// Reserves room for `capacity` units so that adding units later does not allocate.
  void reserve(int capacity);

  int size() const { return static_cast<int>(scaled_[0].size()); }
  int capacity() const { return static_cast<int>(scaled_[0].capacity()); }
  const State& mu() const { return mu_; }

  /// Adds a unit centred at `centre` (state units).
  void add(const State& centre);

  /// The centre of unit k in state units.
  State centre(int k) const;

  /// Raw activations a_k are exp(-|M (s - c_k)|^2 / 2); the basis b_k = a_k / sum_l a_l.
  struct Eval {
    double max_activation = 0.0;  ///< max_k a_k(s); 0 when there are no units
    double activation_sum = 0.0;  ///< sum_k a_k(s); may underflow to 0 far from all units
  };

  /// Writes the normalized basis b(s) into b[0..size()); `b` must be 64-byte aligned, such
  /// as the data of an AlignedVector. Safe far from every centre: the normalization is computed relative to the
  /// largest activation, so it never divides 0 by 0.
  Eval evaluate(const State& s, double* b) const;

 private:
  State mu_{};
  std::array<AlignedVector, kStateDim> scaled_;  // mu_j * c_kj
  std::array<std::vector<double>, kStateDim> raw_;     // c_kj, so saving is exact
};

}  // namespace vrl::learning
