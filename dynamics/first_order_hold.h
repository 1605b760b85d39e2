#pragma once
// Exact discretisation of a linear time-invariant system ż = A·z + B·s over a step of length h
// when the drive s is linear over the step (a first-order hold through its values at the two
// ends):
//   z(h) = Φ·z(0) + Γ0·s(0) + Γ1·(s(h) − s(0)),
//   Φ = e^{A·h},  Γ0 = ∫₀ʰ e^{A·σ} dσ · B,  Γ1 = ∫₀ʰ e^{A·(h − σ)}·(σ/h) dσ · B.
// All three come from one matrix exponential of the augmented matrix (Van Loan 1978)
//   [[A·h, B·h, 0], [0, 0, 1], [0, 0, 0]]  →  [[Φ, Γ0, Γ1], [0, 1, 1], [0, 0, 1]]
// (Eigen's scaling-and-squaring Padé exponential, relative error near the unit roundoff). For a
// drive that is not linear over the step the error is that of the hold: for a smooth drive at
// most (h²/8)·max|s''| times the system's peak gain.
//
// Used by the skin to advance its Merkel cells and tactile interneurons between accepted steps
// (dynamics/skin_block.h); fixed sizes, so nothing allocates.

#include <Eigen/Core>

namespace fetalsim::dynamics {

template <int N>
struct FirstOrderHold {
  Eigen::Matrix<double, N, N> Phi;  ///< e^{A·h}
  Eigen::Matrix<double, N, 1> G0;   ///< response to s(0) held
  Eigen::Matrix<double, N, 1> G1;   ///< response to the ramp from 0 to s(h) − s(0)
};

/// The hold's matrices for step h >= 0 (h = 0: Φ = I, Γ0 = Γ1 = 0).
template <int N>
FirstOrderHold<N> firstOrderHold(const Eigen::Matrix<double, N, N>& A, const Eigen::Matrix<double, N, 1>& B,
                                 double h);

}  // namespace fetalsim::dynamics
