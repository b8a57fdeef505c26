#include "solver/matrix_checks.hpp"

#include "geometry/error.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace finesse {

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;
using Index = SparseMatrix::StorageIndex;

std::string entry(Eigen::Index row, Eigen::Index col)
{
    return "A(" + std::to_string(row) + ", " + std::to_string(col) + ")";
}

} // namespace

std::string format_number(double value, int digits)
{
    std::ostringstream out;
    out << std::setprecision(digits) << value;
    return out.str();
}

const SparseMatrix& compressed_square(const SparseMatrix& A, SparseMatrix& storage, const std::string& who)
{
    if (A.rows() != A.cols() || A.rows() == 0)
        throw Error(who + ": matrix is " + std::to_string(A.rows()) + " x " + std::to_string(A.cols()) +
                    ", not square with at least one row");
    if (A.isCompressed()) return A;
    storage = A;
    storage.makeCompressed();
    return storage;
}

bool SparsityPattern::same(const SparseMatrix& A) const
{
    return outer_.size() == static_cast<std::size_t>(A.outerSize()) + 1 &&
           inner_.size() == static_cast<std::size_t>(A.nonZeros()) &&
           std::equal(outer_.begin(), outer_.end(), A.outerIndexPtr()) &&
           std::equal(inner_.begin(), inner_.end(), A.innerIndexPtr());
}

void SparsityPattern::assign(const SparseMatrix& A)
{
    outer_.assign(A.outerIndexPtr(), A.outerIndexPtr() + A.outerSize() + 1);
    inner_.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
}

void SparsityPattern::clear()
{
    outer_.clear();
    inner_.clear();
}

std::vector<Index> mirror_indices(const SparseMatrix& A)
{
    std::vector<Index> mirror(static_cast<std::size_t>(A.nonZeros()), -1);
    const Index* outer = A.outerIndexPtr();
    const Index* inner = A.innerIndexPtr();
    for (Index col = 0; col < A.outerSize(); ++col)
        for (Index k = outer[col]; k < outer[col + 1]; ++k) {
            const Index row = inner[k];
            const Index* begin = inner + outer[row];
            const Index* end = inner + outer[row + 1];
            const Index* found = std::lower_bound(begin, end, col);
            if (found != end && *found == col) mirror[k] = static_cast<Index>(found - inner);
        }
    return mirror;
}

void check_finite_and_symmetric(const SparseMatrix& A, const std::vector<Index>& mirror, double relative_tolerance,
                                const std::string& who)
{
    for (Eigen::Index col = 0; col < A.outerSize(); ++col)
        for (SparseMatrix::InnerIterator it(A, col); it; ++it)
            if (!std::isfinite(it.value()))
                throw Error(who + ": " + entry(it.row(), it.col()) + " = " + format_number(it.value()) + " is not finite");

    const double* values = A.valuePtr();
    double max_abs = 0;
    for (Eigen::Index k = 0; k < A.nonZeros(); ++k) max_abs = std::max(max_abs, std::abs(values[k]));
    const double tolerance = relative_tolerance * max_abs;
    for (Eigen::Index col = 0; col < A.outerSize(); ++col)
        for (auto k = A.outerIndexPtr()[col]; k < A.outerIndexPtr()[col + 1]; ++k) {
            const double mirrored = mirror[k] < 0 ? 0.0 : values[mirror[k]];
            const double difference = std::abs(values[k] - mirrored);
            if (difference > tolerance) {
                const Eigen::Index i = A.innerIndexPtr()[k], j = col;
                throw Error(who + ": matrix not symmetric: " + entry(i, j) + " = " + format_number(values[k]) + " but " +
                            entry(j, i) + " = " + format_number(mirrored) + " (difference " + format_number(difference, 3) +
                            " > " + format_number(relative_tolerance, 3) + " * max|A| = " + format_number(tolerance, 3) + ")");
            }
        }
}

} // namespace finesse
