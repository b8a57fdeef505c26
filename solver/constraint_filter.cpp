#include "solver/constraint_filter.hpp"

#include "geometry/error.hpp"

#include <Eigen/Dense>

#include <cstdint>

namespace finesse {
namespace {

Eigen::Matrix3d filter_of(const Vec3& n) { return Eigen::Matrix3d::Identity() - n * n.transpose(); }

} // namespace

void filter_block_system(const Eigen::SparseMatrix<double>& A, std::span<const Vec3> directions,
                         Eigen::SparseMatrix<double>& filtered)
{
    const int64_t n = static_cast<int64_t>(directions.size());
    if (A.rows() != 3 * n || A.cols() != 3 * n || filtered.rows() != A.rows() || filtered.cols() != A.cols() ||
        filtered.nonZeros() != A.nonZeros() || !A.isCompressed() || !filtered.isCompressed())
        throw Error("filter_block_system: the matrices do not have the pattern of " + std::to_string(n) +
                    " blocks of 3");
    const int* outer = A.outerIndexPtr();
    const int* inner = A.innerIndexPtr();
    const double* a = A.valuePtr();
    double* f = filtered.valuePtr();
    std::copy(a, a + A.nonZeros(), f);
    for (int64_t j = 0; j < n; ++j) {
        const int64_t blocks = (outer[3 * j + 1] - outer[3 * j]) / 3;
        for (int64_t p = 0; p < blocks; ++p) {
            const int64_t i = inner[outer[3 * j] + 3 * p] / 3;
            const bool held_i = directions[i].squaredNorm() > 0, held_j = directions[j].squaredNorm() > 0;
            if (!held_i && !held_j) continue;
            Eigen::Matrix3d block;
            for (int d = 0; d < 3; ++d)
                for (int r = 0; r < 3; ++r) block(r, d) = a[outer[3 * j + d] + 3 * p + r];
            if (held_i) block = filter_of(directions[i]) * block;
            if (held_j) block = block * filter_of(directions[j]);
            if (i == j) block += directions[i] * directions[i].transpose();  // I - S
            for (int d = 0; d < 3; ++d)
                for (int r = 0; r < 3; ++r) f[outer[3 * j + d] + 3 * p + r] = block(r, d);
        }
    }
}

void filter_vector(std::span<const Vec3> directions, Eigen::VectorXd& v)
{
    for (std::size_t i = 0; i < directions.size(); ++i) {
        const Vec3& n = directions[i];
        if (n.squaredNorm() == 0) continue;
        const Vec3 part = v.segment<3>(3 * static_cast<Eigen::Index>(i));
        v.segment<3>(3 * static_cast<Eigen::Index>(i)) = part - n * n.dot(part);
    }
}

} // namespace finesse
