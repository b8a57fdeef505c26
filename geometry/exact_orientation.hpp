#pragma once
// Internal to finesse::geometry (not installed): the pieces of orient3d that
// other exact predicates build on, the filter's estimate with its error
// bound and the exact rational value. predicates.cpp defines them.
#include "geometry/types.hpp"

#include <gmpxx.h>

namespace finesse {

/// det[b - a, c - a, d - a] in floating point and a bound on its error
/// (predicates.cpp explains the bound). Not finite on overflow.
struct Orient3dEstimate {
    double value = 0.0, error = 0.0;
};
Orient3dEstimate orient3d_estimate(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

/// The same determinant, exactly (every double is a rational).
mpq_class orient3d_rational(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

} // namespace finesse
