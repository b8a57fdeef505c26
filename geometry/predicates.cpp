#include "geometry/predicates.hpp"

#include "geometry/exact_orientation.hpp"

#include <gmpxx.h>

#include <array>
#include <atomic>
#include <cmath>

namespace finesse {

namespace {

/// Unit roundoff of IEEE double rounding to nearest, 2^-53.
constexpr double UNIT_ROUNDOFF = 0x1p-53;

/// Relative filter bounds, in units of the permanent. Shewchuk (1997,
/// section 6) proves |det - fl(det)| <= fl(errboundA * permanent) with
/// errboundA = (7 + 56 u) u for orient3d and (3 + 16 u) u for orient2d when no
/// intermediate under- or overflows. We round them up to 8 u and 4 u: the
/// slack (at least u * permanent) covers the one extra rounding of adding the
/// underflow guard below.
constexpr double ORIENT3D_RELATIVE_BOUND = 8.0 * UNIT_ROUNDOFF;
constexpr double ORIENT2D_RELATIVE_BOUND = 4.0 * UNIT_ROUNDOFF;

/// Absolute error allowance for gradual underflow. A product that lands
/// below the normal range carries an absolute error of up to 2^-1075 on top of
/// its relative one (sums and differences of doubles are exact there). In
/// orient3d two such products are differenced and multiplied by a difference
/// u_i, and the three terms add, so the extra error is below
/// (2 sum|u_i| + 3) 2^-1075 (1 + u)^4; orient2d has two products, 2^-1074.
/// The guard 2^-1020 (times sum|u_i| + 1 for orient3d) exceeds both by a
/// factor of 2^50 and is itself a normal number, so its own rounding is
/// harmless; it matters only for determinants below ~1e-300, which then go
/// to the exact path.
constexpr double UNDERFLOW_GUARD = 0x1p-1020;

std::atomic<int64_t> orient3d_fallbacks{0};
std::atomic<int64_t> orient2d_fallbacks{0};

Sign sign_of(int s) { return s > 0 ? Sign::POSITIVE : (s < 0 ? Sign::NEGATIVE : Sign::ZERO); }
Sign sign_of(double s) { return s > 0 ? Sign::POSITIVE : (s < 0 ? Sign::NEGATIVE : Sign::ZERO); }

Sign orient2d_exact(const Vec2& a, const Vec2& b, const Vec2& c)
{
    const mpq_class ax(a.x()), ay(a.y());
    const mpq_class det = (mpq_class(b.x()) - ax) * (mpq_class(c.y()) - ay) - (mpq_class(b.y()) - ay) * (mpq_class(c.x()) - ax);
    return sign_of(sgn(det));
}

/// a + b = s + e exactly (Knuth's TwoSum; round to nearest, no overflow).
void two_sum(double a, double b, double& s, double& e)
{
    s = a + b;
    const double bv = s - a, av = s - bv;
    e = (a - av) + (b - bv);
}

/// The exact sign of det[b - a, c - a] from floating-point expansions
/// (Shewchuk 1997, sections 2-3): each difference as a value and its
/// rounding error (TwoSum), each product of two such pairs as four products
/// with their errors (an FMA gives a product's error exactly), and the
/// sixteen terms summed into a nonoverlapping expansion (Grow-Expansion),
/// whose most significant nonzero component has the sign of the sum. The
/// errors are exact only away from overflow and underflow: there (a
/// non-finite term, or a product of nonzero factors below 2^-900) rationals
/// decide.
Sign orient2d_expansion(const Vec2& a, const Vec2& b, const Vec2& c)
{
    std::array<double, 2> ux, uy, vx, vy;  // value, error
    two_sum(b.x(), -a.x(), ux[0], ux[1]);
    two_sum(b.y(), -a.y(), uy[0], uy[1]);
    two_sum(c.x(), -a.x(), vx[0], vx[1]);
    two_sum(c.y(), -a.y(), vy[0], vy[1]);
    std::array<double, 16> terms;
    int n = 0;
    bool exact = true;
    const auto add_products = [&](const std::array<double, 2>& p, const std::array<double, 2>& q, double sign) {
        for (const double x : p)
            for (const double y : q) {
                const double product = x * y;
                exact &= std::isfinite(product) && (x == 0 || y == 0 || std::abs(product) >= 0x1p-900);
                terms[n++] = sign * product;
                terms[n++] = sign * std::fma(x, y, -product);
            }
    };
    add_products(ux, vy, 1.0);
    add_products(uy, vx, -1.0);
    if (!exact)
        return orient2d_exact(a, b, c);
    std::array<double, 17> expansion;
    int m = 0;
    for (const double term : terms) {
        double q = term;
        for (int i = 0; i < m; ++i)
            two_sum(q, expansion[i], q, expansion[i]);
        expansion[m++] = q;
    }
    for (int i = m - 1; i >= 0; --i)
        if (expansion[i] != 0)
            return sign_of(expansion[i]);
    return Sign::ZERO;
}

} // namespace

Orient3dEstimate orient3d_estimate(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d)
{
    const double ux = b.x() - a.x(), uy = b.y() - a.y(), uz = b.z() - a.z();
    const double vx = c.x() - a.x(), vy = c.y() - a.y(), vz = c.z() - a.z();
    const double wx = d.x() - a.x(), wy = d.y() - a.y(), wz = d.z() - a.z();
    const double vywz = vy * wz, vzwy = vz * wy;
    const double vzwx = vz * wx, vxwz = vx * wz;
    const double vxwy = vx * wy, vywx = vy * wx;
    const double det = ux * (vywz - vzwy) + uy * (vzwx - vxwz) + uz * (vxwy - vywx);
    const double permanent = std::abs(ux) * (std::abs(vywz) + std::abs(vzwy)) +
                             std::abs(uy) * (std::abs(vzwx) + std::abs(vxwz)) +
                             std::abs(uz) * (std::abs(vxwy) + std::abs(vywx));
    const double guard = UNDERFLOW_GUARD * (std::abs(ux) + std::abs(uy) + std::abs(uz) + 1.0);
    return {det, ORIENT3D_RELATIVE_BOUND * permanent + guard};
}

mpq_class orient3d_rational(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d)
{
    // Every double converts to mpq_class exactly (mpq_set_d).
    mpq_class u[3], v[3], w[3];
    for (int i = 0; i < 3; ++i) {
        const mpq_class ai(a[i]);
        u[i] = mpq_class(b[i]) - ai;
        v[i] = mpq_class(c[i]) - ai;
        w[i] = mpq_class(d[i]) - ai;
    }
    return u[0] * (v[1] * w[2] - v[2] * w[1]) + u[1] * (v[2] * w[0] - v[0] * w[2]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

Sign orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d)
{
    // Written so that NaN or infinite estimates (overflow: every
    // intermediate of det is bounded by the matching one of the permanent)
    // fail the test and go exact.
    const Orient3dEstimate e = orient3d_estimate(a, b, c, d);
    if (std::abs(e.value) > e.error)
        return sign_of(e.value);
    // Four points with one coordinate equal lie in an axis plane: exactly
    // coplanar, no rationals needed. (A flat sheet in z = 0 asks this for
    // every pair of neighbouring triangles.)
    for (int k = 0; k < 3; ++k)
        if (a[k] == b[k] && b[k] == c[k] && c[k] == d[k])
            return Sign::ZERO;
    orient3d_fallbacks.fetch_add(1, std::memory_order_relaxed);
    return sign_of(sgn(orient3d_rational(a, b, c, d)));
}

Sign orient2d(const Vec2& a, const Vec2& b, const Vec2& c)
{
    const double left = (b.x() - a.x()) * (c.y() - a.y());
    const double right = (b.y() - a.y()) * (c.x() - a.x());
    const double det = left - right;
    const double bound = ORIENT2D_RELATIVE_BOUND * (std::abs(left) + std::abs(right)) + UNDERFLOW_GUARD;
    if (std::abs(det) > bound)
        return sign_of(det);
    // Three points on one axis-parallel line: exactly collinear.
    if ((a.x() == b.x() && b.x() == c.x()) || (a.y() == b.y() && b.y() == c.y()))
        return Sign::ZERO;
    orient2d_fallbacks.fetch_add(1, std::memory_order_relaxed);
    return orient2d_expansion(a, b, c);
}

int64_t orient3d_exact_fallbacks() { return orient3d_fallbacks.load(std::memory_order_relaxed); }
int64_t orient2d_exact_fallbacks() { return orient2d_fallbacks.load(std::memory_order_relaxed); }

} // namespace finesse
