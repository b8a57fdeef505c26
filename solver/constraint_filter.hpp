#pragma once
// The constraint filter of Baraff and Witkin 1998 (section 5.3), for a
// direct solve: a vertex with a unit direction n may move only across it,
// S = I - n n^T (S = I for a vertex without one). For a symmetric positive
// definite A the filtered matrix S A S + (I - S) is symmetric positive
// definite with A's block pattern, and the solution y of
// (S A S + (I - S)) y = S b is dx = S y, the minimiser of
// 1/2 dx^T A dx - b^T dx over the motions the filter allows.

#include "geometry/types.hpp"

#include <Eigen/SparseCore>

#include <span>

namespace finesse {

/// Writes S A S + (I - S) into `filtered`, which must have A's pattern. A:
/// 3n x 3n, symmetric, both triangles stored, made of 3x3 blocks (each
/// column 3j + d holds whole blocks, 3 consecutive rows 3i..3i+2 each);
/// `directions`: n unit vectors or zeros, one per block row and column.
void filter_block_system(const Eigen::SparseMatrix<double>& A, std::span<const Vec3> directions,
                         Eigen::SparseMatrix<double>& filtered);

/// v = S v (v: 3n entries, one 3-vector per direction).
void filter_vector(std::span<const Vec3> directions, Eigen::VectorXd& v);

} // namespace finesse
