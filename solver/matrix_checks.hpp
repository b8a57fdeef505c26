#pragma once
// The checks a sparse symmetric positive definite solver makes of its matrix
// before a factorization: every entry finite, and the two triangles equal to
// a tolerance relative to the largest entry. The errors name the caller and
// the first offending entry.

#include <Eigen/SparseCore>

#include <limits>
#include <string>
#include <vector>

namespace finesse {

/// For each stored entry k = (i, j) of a compressed pattern, the index of
/// its mirror (j, i), or -1 when the pattern does not store it. Computed once
/// per pattern, so the symmetry check of every factorization is one pass over
/// the values.
std::vector<Eigen::SparseMatrix<double>::StorageIndex> mirror_indices(const Eigen::SparseMatrix<double>& A);

/// Throws finesse::Error "WHO: A(i, j) = nan is not finite" for the first
/// entry that is not finite, or "WHO: matrix not symmetric: A(i, j) = ... but
/// A(j, i) = ..." for the first entry that differs from its mirror by more
/// than `relative_tolerance` * max|A|. A is compressed and `mirror` is
/// mirror_indices of its pattern.
void check_finite_and_symmetric(const Eigen::SparseMatrix<double>& A,
                                const std::vector<Eigen::SparseMatrix<double>::StorageIndex>& mirror,
                                double relative_tolerance, const std::string& who);

/// A itself when it is compressed, else a compressed copy of it in
/// `storage` (a pattern is compared by its compressed index arrays). Throws
/// finesse::Error "WHO: matrix is r x c, not square with at least one row".
const Eigen::SparseMatrix<double>& compressed_square(const Eigen::SparseMatrix<double>& A,
                                                     Eigen::SparseMatrix<double>& storage, const std::string& who);

/// The index arrays of a compressed sparsity pattern: what a solver
/// analyzed, to tell a new pattern from it.
class SparsityPattern {
public:
    /// Whether compressed A has this pattern.
    bool same(const Eigen::SparseMatrix<double>& A) const;
    void assign(const Eigen::SparseMatrix<double>& A);
    void clear();
    /// Rows (and columns) of the pattern; 0 when empty.
    Eigen::Index rows() const { return outer_.empty() ? 0 : static_cast<Eigen::Index>(outer_.size()) - 1; }

private:
    std::vector<Eigen::SparseMatrix<double>::StorageIndex> outer_, inner_;
};

/// `value` with all the digits that identify it (default) or with `digits`.
std::string format_number(double value, int digits = std::numeric_limits<double>::max_digits10);

} // namespace finesse
