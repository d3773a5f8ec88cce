// Gains of the AFTC (spec section 11.2) and of the FTC baseline (spec section 11.3), with the
// constraints of spec section 12. Plain structs: the config loader fills them, control reads them.
#pragma once

#include "teleop/core/validation.hpp"

namespace teleop::control {

/// AFTC gains of one side (eqs. 22-29). Defaults are spec section 11.2 (CHOICE: Table 1 is lost).
struct AftcParams {
  double a1 = 0.3;            ///< surface gain on e, eq. (22), > 0
  double a2 = 0.3;            ///< surface gain on S_wzw, eq. (22), > 0
  double b1 = 1.0;            ///< eq. (23), > 0
  double b2 = 1.0;            ///< eq. (23), > 0
  double p1 = 0.5;            ///< eq. (23), k1 p1 < 1
  double p2 = 1.5;            ///< eq. (23), k1 p2 > 1, p2 > p1
  double k1 = 1.2;            ///< eq. (23), 0 < k1 < 2
  double delta = 0.01;        ///< switch radius of eq. (23) [rad], > 0
  double c1 = 10.0;           ///< reaching gain, eq. (27), > 0
  double c2 = 10.0;           ///< reaching gain, eq. (27), > 0
  double p3 = 0.5;            ///< reaching exponent, 0 < p3 < 1
  double p4 = 1.5;            ///< reaching exponent, p4 > 1
  double phi = 0.01;          ///< tanh smoothing width of sig(S), section 5.5, > 0
  double gamma = 20.0;        ///< adaptation rate, eq. (29), > 0
  double mu = 0.1;            ///< sigma-modification leakage, eq. (29), > 0
  int cheb_order = 3;         ///< Chebyshev order N_c, section 7, 1..kMaxChebOrder
  double input_scale = 2.0;   ///< ChNN input squashing x -> tanh(x / x_s), > 0
  bool gravity_ff = false;    ///< add nominal g0(q) to F (section 5.7); off = paper-literal
  double torque_limit = 0.0;  ///< |F_l| <= limit per joint [N m]; 0 = off (paper has none)

  /// Records every violated constraint of spec section 12 (paths relative to this struct).
  void validate(Problems& problems) const;
};

/// Largest Chebyshev order the fixed-capacity workspace holds.
inline constexpr int kMaxChebOrder = 8;

/// How the FTC forms e-dot (spec section 6).
enum class FtcEdot { kTransmitted, kDirect };

/// FTC baseline gains (spec section 11.3, CHOICE; eqs. 54-56 reconstructed).
struct FtcParams {
  double beta = 1.0;   ///< eq. (56), > 0
  double gamma = 1.5;  ///< eq. (56), 1 < gamma < 2
  double K = 5.0;      ///< linear reaching gain, > 0
  double eta = 5.0;    ///< switching gain, > 0
  double phi = 0.01;   ///< tanh smoothing width, > 0
  FtcEdot edot = FtcEdot::kTransmitted;
  double torque_limit = 0.0;  ///< 0 = off

  void validate(Problems& problems) const;
};

}  // namespace teleop::control
