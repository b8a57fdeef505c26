#pragma once
// Cloth-like symmetric positive definite systems for the linear solvers'
// tests: a grid's weighted Laplacian over 3 coupled coordinates per node
// plus a mass-like diagonal, and what the tests do with them.

#include <Eigen/SparseCore>

#include <random>
#include <vector>

namespace finesse::test {

using SparseMatrix = Eigen::SparseMatrix<double>;


/// A cloth-like SPD matrix: a mass-like diagonal `mass` plus `stiffness`
/// times the weighted Laplacian of a rows x cols grid, with 3 coupled
/// coordinates per node (3x3 blocks, both triangles stored). `weights`
/// perturbs each edge's weight by a factor in [1 - weights, 1 + weights].
inline SparseMatrix grid_system(int rows, int cols, double mass, double stiffness, double weights, std::mt19937& rng)
{
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Eigen::Triplet<double>> t;
    const int n = rows * cols;
    auto node = [&](int r, int c) { return r * cols + c; };
    auto add = [&](int i, int j, double w) {
        for (int d = 0; d < 3; ++d) {
            // A little coupling between coordinates keeps the blocks full.
            for (int e = 0; e < 3; ++e) {
                const double k = w * (d == e ? 1.0 : 0.1);
                t.emplace_back(3 * i + d, 3 * i + e, k);
                t.emplace_back(3 * j + d, 3 * j + e, k);
                t.emplace_back(3 * i + d, 3 * j + e, -k);
                t.emplace_back(3 * j + d, 3 * i + e, -k);
            }
        }
    };
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            if (c + 1 < cols) add(node(r, c), node(r, c + 1), stiffness * (1 + weights * u(rng)));
            if (r + 1 < rows) add(node(r, c), node(r + 1, c), stiffness * (1 + weights * u(rng)));
        }
    for (int i = 0; i < 3 * n; ++i) t.emplace_back(i, i, mass);
    SparseMatrix A(3 * n, 3 * n);
    A.setFromTriplets(t.begin(), t.end());
    A.makeCompressed();
    return A;
}

/// D A D with D diagonal, entries in [1 - spread, 1 + spread]: SPD like A,
/// the same pattern, a relative change of about `spread`.
inline SparseMatrix perturbed(const SparseMatrix& A, double spread, std::mt19937& rng)
{
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Eigen::VectorXd d(A.rows());
    for (Eigen::Index i = 0; i < d.size(); ++i) d[i] = 1 + spread * u(rng);
    SparseMatrix B = A;
    for (int col = 0; col < B.outerSize(); ++col)
        for (SparseMatrix::InnerIterator it(B, col); it; ++it) it.valueRef() *= d[it.row()] * d[it.col()];
    return B;
}

inline Eigen::VectorXd random_vector(Eigen::Index n, std::mt19937& rng)
{
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Eigen::VectorXd b(n);
    for (Eigen::Index i = 0; i < n; ++i) b[i] = u(rng);
    return b;
}

inline double relative_residual(const SparseMatrix& A, const Eigen::VectorXd& x, const Eigen::VectorXd& b)
{
    return (A * x - b).norm() / b.norm();
}

} // namespace finesse::test
