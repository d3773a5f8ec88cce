// The paper's channel semantics (docs/controller.md#the-jittering-delay): the receiver reads the
// sender's history at t - dT(t), interpolating linearly between the samples of step h.
#pragma once

#include <cmath>
#include <vector>

#include "teleop/core/types.hpp"
#include "teleop/side/side_step.hpp"

namespace teleop::sim {

/// What one side sends each step.
template <int N>
using Sample = side::Sample<N>;

/// Ring buffer of one sender's samples at t_k = k h. Capacity is fixed at construction (config
/// time); push() and read() do not allocate.
template <int N>
class PaperChannel {
 public:
  /// `max_delay_s` bounds the delays that will be read; for t - dT < 0 the receiver sees
  /// `initial` (q(0), 0, 0) (docs/controller.md#the-cases).
  PaperChannel(double step_s, double max_delay_s, const Sample<N>& initial)
      : h_(step_s),
        capacity_(static_cast<long>(std::ceil((max_delay_s + 0.1) / step_s)) + 4),
        ring_(static_cast<size_t>(capacity_)),
        initial_(initial) {}

  /// Stores the sample of step k (k = 0, 1, 2, ... in order).
  void push(const Sample<N>& s) noexcept { ring_[static_cast<size_t>(pushed_++ % capacity_)] = s; }

  /// The sample at time t - delay, read at step `now_k` (only steps < now_k are used). Before
  /// anything was pushed, and for a NaN delay (which validation keeps out), `initial`.
  Sample<N> read(long now_k, double delay_s) const noexcept {
    const double tau = (static_cast<double>(now_k) * h_ - delay_s) / h_;  // in steps
    if (!(tau > 0.0) || pushed_ == 0) return initial_;
    const long newest_k = pushed_ - 1;
    // Compared as doubles before the conversion, which is only defined for tau in range.
    if (tau >= static_cast<double>(newest_k)) return newest();  // never read the future
    long k0 = static_cast<long>(std::floor(tau));
    double frac = tau - static_cast<double>(k0);
    const long oldest_k = pushed_ > capacity_ ? pushed_ - capacity_ : 0;
    if (k0 < oldest_k) {
      k0 = oldest_k;
      frac = 0.0;
    }
    const Sample<N>& a = at(k0);
    const Sample<N>& b = at(k0 + 1);
    Sample<N> out;
    out.q = a.q + frac * (b.q - a.q);
    out.dq = a.dq + frac * (b.dq - a.dq);
    out.ddq = a.ddq + frac * (b.ddq - a.ddq);
    out.wave = a.wave + frac * (b.wave - a.wave);
    out.energy = a.energy + frac * (b.energy - a.energy);
    out.t = a.t + frac * (b.t - a.t);
    out.stop = frac > 0.0 ? b.stop : a.stop;  // a flag: the newer sample's once it has begun
    return out;
  }

 private:
  const Sample<N>& at(long k) const noexcept { return ring_[static_cast<size_t>(k % capacity_)]; }
  const Sample<N>& newest() const noexcept { return at(pushed_ - 1); }

  double h_;
  long capacity_;
  std::vector<Sample<N>> ring_;
  Sample<N> initial_;
  long pushed_ = 0;
};

}  // namespace teleop::sim
