#pragma once
// Exact rational 3-vectors for test oracles (every double is a rational).

#include <gmpxx.h>

#include <Eigen/Core>

#include <array>

namespace finesse::test {

struct Q3 {
    std::array<mpq_class, 3> x;
};

inline Q3 rational(const Eigen::Vector3d& v) { return {{mpq_class(v.x()), mpq_class(v.y()), mpq_class(v.z())}}; }
inline Q3 operator-(const Q3& a, const Q3& b) { return {{a.x[0] - b.x[0], a.x[1] - b.x[1], a.x[2] - b.x[2]}}; }
inline Q3 operator+(const Q3& a, const Q3& b) { return {{a.x[0] + b.x[0], a.x[1] + b.x[1], a.x[2] + b.x[2]}}; }
inline Q3 operator*(const mpq_class& s, const Q3& a) { return {{s * a.x[0], s * a.x[1], s * a.x[2]}}; }
inline mpq_class dot(const Q3& a, const Q3& b) { return a.x[0] * b.x[0] + a.x[1] * b.x[1] + a.x[2] * b.x[2]; }
inline Q3 cross(const Q3& a, const Q3& b)
{
    return {{a.x[1] * b.x[2] - a.x[2] * b.x[1], a.x[2] * b.x[0] - a.x[0] * b.x[2], a.x[0] * b.x[1] - a.x[1] * b.x[0]}};
}

} // namespace finesse::test
