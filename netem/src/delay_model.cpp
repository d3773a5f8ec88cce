// Delay models: validation, counter-based random numbers and the per-sample delay.
#include "teleop/netem/delay_model.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

namespace teleop::netem {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ULL;  // splitmix64 increment

// The splitmix64 finalizer (Steele, Lea and Flood 2014; the constants of Vigna's reference code).
constexpr std::uint64_t mix64(std::uint64_t z) noexcept {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// The top 53 bits, centred in their cell: (k + 0.5) 2^-53 lies strictly inside (0, 1), so the
// logarithm and the negative power taken of it are always finite.
double open_unit(std::uint64_t bits) noexcept {
  return (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53;
}

bool finite(double v) { return std::isfinite(v); }

void require_finite(Problems& problems, const char* path, double value) {
  if (!finite(value)) problems.add(path, value, "must be finite");
}

}  // namespace

// --- names ---------------------------------------------------------------------------------------

const char* to_string(DelayModelConfig::Kind kind) noexcept {
  switch (kind) {
    case DelayModelConfig::Kind::kConstant:
      return "constant";
    case DelayModelConfig::Kind::kPaperJitter:
      return "paper_jitter";
    case DelayModelConfig::Kind::kUniform:
      return "uniform";
    case DelayModelConfig::Kind::kNormal:
      return "normal";
    case DelayModelConfig::Kind::kPareto:
      return "pareto";
  }
  return "unknown";
}

std::optional<DelayModelConfig::Kind> kind_from_string(std::string_view name) noexcept {
  using Kind = DelayModelConfig::Kind;
  for (Kind k :
       {Kind::kConstant, Kind::kPaperJitter, Kind::kUniform, Kind::kNormal, Kind::kPareto}) {
    if (name == to_string(k)) return k;
  }
  return std::nullopt;
}

// --- config --------------------------------------------------------------------------------------

DelayModelConfig DelayModelConfig::paper_forward() {
  DelayModelConfig c;
  c.kind = Kind::kPaperJitter;
  c.base_s = 0.4;
  c.amplitude_s = 0.3;
  c.omega_rad_s = 2.0;
  c.phase_rad = 0.0;
  c.noise_mean_s = 0.3;
  c.noise_variance_s2 = 0.02;
  c.hold_s = 0.1;
  c.min_s = 0.001;
  c.max_s = 2.0;
  c.seed = 1;
  return c;
}

DelayModelConfig DelayModelConfig::paper_backward() {
  DelayModelConfig c = paper_forward();
  c.base_s = 0.3;
  c.amplitude_s = 0.2;
  c.omega_rad_s = 3.0;
  c.seed = 2;
  return c;
}

void DelayModelConfig::validate(Problems& problems) const {
  problems.require_at_least("min_s", min_s, 0.0);
  problems.require_at_least("max_s", max_s, 0.0);
  if (finite(min_s) && finite(max_s) && max_s < min_s) {
    problems.add("max_s", max_s, "must be >= min_s = " + format_double(min_s));
  }

  switch (kind) {
    case Kind::kConstant:
      problems.require_at_least("constant_s", constant_s, 0.0);
      break;
    case Kind::kPaperJitter:
      problems.require_at_least("base_s", base_s, 0.0);
      problems.require_at_least("amplitude_s", amplitude_s, 0.0);
      problems.require_at_least("omega_rad_s", omega_rad_s, 0.0);
      require_finite(problems, "phase_rad", phase_rad);
      require_finite(problems, "noise_mean_s", noise_mean_s);
      problems.require_at_least("noise_variance_s2", noise_variance_s2, 0.0);
      problems.require_at_least("hold_s", hold_s, 0.0);
      break;
    case Kind::kUniform:
      problems.require_at_least("uniform_lo_s", uniform_lo_s, 0.0);
      problems.require_at_least("uniform_hi_s", uniform_hi_s, 0.0);
      if (finite(uniform_lo_s) && finite(uniform_hi_s) && uniform_hi_s < uniform_lo_s) {
        problems.add("uniform_hi_s", uniform_hi_s,
                     "must be >= uniform_lo_s = " + format_double(uniform_lo_s));
      }
      break;
    case Kind::kNormal:
      problems.require_at_least("normal_mean_s", normal_mean_s, 0.0);
      problems.require_at_least("normal_stddev_s", normal_stddev_s, 0.0);
      break;
    case Kind::kPareto:
      problems.require_positive("pareto_scale_s", pareto_scale_s);
      problems.require_positive("pareto_shape", pareto_shape);
      problems.require_at_least("offset_s", offset_s, 0.0);
      break;
    default:
      problems.add("kind", std::to_string(static_cast<int>(kind)),
                   "must be one of constant, paper_jitter, uniform, normal, pareto");
      break;
  }
}

// --- randomness ----------------------------------------------------------------------------------

std::uint64_t counter_bits(std::uint64_t seed, std::uint64_t counter) noexcept {
  // splitmix64 is "state += golden; return mix(state)", so output n is mix(state0 + (n+1) golden):
  // random access for free. Mixing the seed first keeps seeds that differ by a multiple of the
  // increment from giving shifted copies of one stream.
  return mix64(mix64(seed) + (counter + 1) * kGolden);
}

double counter_uniform(std::uint64_t seed, std::uint64_t counter) noexcept {
  return open_unit(counter_bits(seed, 2 * counter));
}

double counter_normal(std::uint64_t seed, std::uint64_t counter) noexcept {
  // Box-Muller by hand: std::normal_distribution's algorithm differs between standard libraries,
  // and the same seed must give the same delays in every build.
  const double u1 = open_unit(counter_bits(seed, 2 * counter));
  const double u2 = open_unit(counter_bits(seed, 2 * counter + 1));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

// --- model ---------------------------------------------------------------------------------------

DelayModel::DelayModel(const DelayModelConfig& config) : config_(config) {
  Problems problems;
  config_.validate(problems);
  problems.throw_if_any("delay model");
  noise_stddev_s_ = std::sqrt(config_.noise_variance_s2);
  inv_neg_shape_ = -1.0 / config_.pareto_shape;
}

double DelayModel::clamp(double delay_s) const noexcept {
  // Written so that NaN ends at min_s and +-inf at the matching bound.
  if (!(delay_s >= config_.min_s)) return config_.min_s;
  if (!(delay_s <= config_.max_s)) return config_.max_s;
  return delay_s;
}

double DelayModel::jitter_deterministic_unclamped(double t_s) const noexcept {
  return config_.base_s +
         config_.amplitude_s * std::sin(config_.omega_rad_s * t_s + config_.phase_rad) +
         config_.noise_mean_s;
}

std::uint64_t DelayModel::window(std::uint64_t index, double t_s) const noexcept {
  if (config_.hold_s == 0.0) return index;
  const double w = std::floor(t_s / config_.hold_s);
  // Saturate instead of the undefined conversion of an out-of-range double; NaN maps to window 0.
  // 2^63 is exact as a double, so the comparisons are exact.
  constexpr double kLimit = 9223372036854775808.0;
  std::int64_t n = 0;
  if (w >= kLimit) {
    n = std::numeric_limits<std::int64_t>::max();
  } else if (w < -kLimit) {
    n = std::numeric_limits<std::int64_t>::min();
  } else if (!std::isnan(w)) {
    n = static_cast<std::int64_t>(w);
  }
  return static_cast<std::uint64_t>(n);  // negative windows wrap, which is well defined
}

double DelayModel::delay_s(std::uint64_t index, double t_s) const noexcept {
  switch (config_.kind) {
    case DelayModelConfig::Kind::kConstant:
      return clamp(config_.constant_s);
    case DelayModelConfig::Kind::kPaperJitter: {
      const double det = jitter_deterministic_unclamped(t_s);
      // Zero variance skips the generator so the result is exactly the deterministic part.
      if (noise_stddev_s_ == 0.0) return clamp(det);
      return clamp(det + noise_stddev_s_ * counter_normal(config_.seed, window(index, t_s)));
    }
    case DelayModelConfig::Kind::kUniform: {
      const double u = counter_uniform(config_.seed, index);
      return clamp(config_.uniform_lo_s + (config_.uniform_hi_s - config_.uniform_lo_s) * u);
    }
    case DelayModelConfig::Kind::kNormal:
      if (config_.normal_stddev_s == 0.0) return clamp(config_.normal_mean_s);
      return clamp(config_.normal_mean_s +
                   config_.normal_stddev_s * counter_normal(config_.seed, index));
    case DelayModelConfig::Kind::kPareto: {
      // Inverse CDF: u^(-1/alpha) >= 1 for u in (0, 1), so the sample is >= x_m.
      const double u = counter_uniform(config_.seed, index);
      return clamp(config_.offset_s + config_.pareto_scale_s * std::pow(u, inv_neg_shape_));
    }
  }
  return config_.min_s;  // unreachable: the constructor rejects an invalid kind
}

double DelayModel::deterministic_s(double t_s) const noexcept {
  switch (config_.kind) {
    case DelayModelConfig::Kind::kConstant:
      return clamp(config_.constant_s);
    case DelayModelConfig::Kind::kPaperJitter:
      return clamp(jitter_deterministic_unclamped(t_s));
    case DelayModelConfig::Kind::kUniform:
      return clamp(0.5 * (config_.uniform_lo_s + config_.uniform_hi_s));
    case DelayModelConfig::Kind::kNormal:
      return clamp(config_.normal_mean_s);
    case DelayModelConfig::Kind::kPareto: {
      const double alpha = config_.pareto_shape;
      if (alpha <= 1.0) return config_.max_s;  // infinite mean
      return clamp(config_.offset_s + alpha * config_.pareto_scale_s / (alpha - 1.0));
    }
  }
  return config_.min_s;
}

}  // namespace teleop::netem
