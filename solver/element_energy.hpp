#pragma once
// The value, gradient and Hessian of one element's energy, and the
// projections that make an element Hessian positive semi-definite.

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace finesse {

/// Value (J), gradient (J/m) and Hessian (J/m^2) of an element with N / 3
/// vertices; gradient and Hessian ordered vertex by vertex, each x, y, z.
template <int N>
struct ElementEnergy {
    double value = 0;
    Eigen::Matrix<double, N, 1> gradient = Eigen::Matrix<double, N, 1>::Zero();
    Eigen::Matrix<double, N, N> hessian = Eigen::Matrix<double, N, N>::Zero();
};

/// Which Hessian an element returns. Value and gradient are the same bits
/// whichever is asked for.
enum class HessianProjection {
    /// The exact Hessian; indefinite where the energy is not convex.
    NONE,
    /// The nearest positive semi-definite matrix (Frobenius norm): the
    /// element Hessian's eigen-decomposition (9x9, 12x12) with negative
    /// eigenvalues clamped to 0 (project_to_psd). The reference the
    /// closed forms are measured against; about 3x the cost of assembly.
    EIGEN,
    /// The engine's: projected in a reduced space, without the element's
    /// 9x9 / 12x12 eigen-decomposition (see each element's header). The
    /// membrane's Hessian over its deformation gradient (6x6) splits into
    /// invariant 4x4 (in-plane) and 2x2 (out-of-plane) blocks, the 2x2
    /// projected in closed form, the 4x4 by a numerical eigen-decomposition
    /// only where a Cholesky test finds it indefinite; bending is
    /// Gauss-Newton. Equal to the exact Hessian where that is PSD in the
    /// deformation gradient's space (membrane) or at the rest angle (bending).
    REDUCED,
    /// Every term projected on its own, all in closed form: the membrane's
    /// stretch and shear terms separately over the deformation gradient,
    /// bending Gauss-Newton. The cheapest, and never below the exact
    /// Hessian in the PSD order, but stiffer than REDUCED wherever one term's
    /// negative curvature was offset by another's: on ESEF's exploded demo it
    /// left the sheet tangled (docs/benchmarks.md). Kept for measurement.
    PER_TERM,
};

/// "none", "eigen", "reduced" or "per-term".
inline const char* to_string(HessianProjection p)
{
    switch (p) {
    case HessianProjection::NONE: return "none";
    case HessianProjection::EIGEN: return "eigen";
    case HessianProjection::REDUCED: return "reduced";
    case HessianProjection::PER_TERM: return "per-term";
    }
    return "?";
}

/// Replaces a symmetric matrix by its nearest positive semi-definite one
/// (negative eigenvalues clamped to 0), exactly symmetric. Leaves a matrix
/// that is already PSD, or whose eigen-decomposition fails, unchanged.
template <int N>
void project_to_psd(Eigen::Matrix<double, N, N>& hessian)
{
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eigen(hessian);
    if (eigen.info() != Eigen::Success || eigen.eigenvalues().minCoeff() >= 0) return;
    const Eigen::Matrix<double, N, 1> clamped = eigen.eigenvalues().cwiseMax(0.0);
    const Eigen::Matrix<double, N, N> projected =
        eigen.eigenvectors() * clamped.asDiagonal() * eigen.eigenvectors().transpose();
    hessian = 0.5 * (projected + projected.transpose());
}

} // namespace finesse
