#include "geometry/predicates.hpp"
#include "geometry/random.hpp"
#include "tests/support.hpp"

#include <gmpxx.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace finesse;

namespace {

using finesse::test::show;

std::string show(const Vec2& v)
{
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "(%a, %a)", v.x(), v.y());
    return buffer;
}

/// Sign of the determinant of a square rational matrix by exact Gaussian
/// elimination (a different algorithm from the predicates' cofactor
/// expansion of differences).
int exact_determinant_sign(std::vector<std::vector<mpq_class>> m)
{
    const size_t n = m.size();
    int sign = 1;
    for (size_t col = 0; col < n; ++col) {
        size_t pivot = col;
        while (pivot < n && sgn(m[pivot][col]) == 0) ++pivot;
        if (pivot == n)
            return 0;
        if (pivot != col) {
            std::swap(m[pivot], m[col]);
            sign = -sign;
        }
        if (sgn(m[col][col]) < 0)
            sign = -sign;
        for (size_t row = col + 1; row < n; ++row) {
            const mpq_class factor = m[row][col] / m[col][col];
            for (size_t k = col; k < n; ++k) m[row][k] -= factor * m[col][k];
        }
    }
    return sign;
}

/// det[b - a, c - a, d - a] = -det [a 1; b 1; c 1; d 1] (subtract the first
/// row from the others and expand along the last column).
Sign oracle_orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d)
{
    std::vector<std::vector<mpq_class>> m;
    for (const Vec3* p : {&a, &b, &c, &d})
        m.push_back({mpq_class(p->x()), mpq_class(p->y()), mpq_class(p->z()), mpq_class(1)});
    return static_cast<Sign>(-exact_determinant_sign(m));
}

/// det[b - a, c - a] = det [a 1; b 1; c 1].
Sign oracle_orient2d(const Vec2& a, const Vec2& b, const Vec2& c)
{
    std::vector<std::vector<mpq_class>> m;
    for (const Vec2* p : {&a, &b, &c}) m.push_back({mpq_class(p->x()), mpq_class(p->y()), mpq_class(1)});
    return static_cast<Sign>(exact_determinant_sign(m));
}

void check_orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d)
{
    CAPTURE(show(a));
    CAPTURE(show(b));
    CAPTURE(show(c));
    CAPTURE(show(d));
    const Sign expected = oracle_orient3d(a, b, c, d);
    REQUIRE(orient3d(a, b, c, d) == expected);
    // Even permutations keep the sign, odd ones flip it.
    const Sign flipped = static_cast<Sign>(-static_cast<int>(expected));
    CHECK(orient3d(b, c, a, d) == expected);
    CHECK(orient3d(a, c, b, d) == flipped);
    CHECK(orient3d(d, b, c, a) == flipped);
}

void check_orient2d(const Vec2& a, const Vec2& b, const Vec2& c)
{
    CAPTURE(show(a));
    CAPTURE(show(b));
    CAPTURE(show(c));
    const Sign expected = oracle_orient2d(a, b, c);
    REQUIRE(orient2d(a, b, c) == expected);
    CHECK(orient2d(b, c, a) == expected);
    CHECK(orient2d(b, a, c) == static_cast<Sign>(-static_cast<int>(expected)));
}

Vec3 nudge(const Vec3& v, int axis, double direction)
{
    Vec3 w = v;
    w[axis] = std::nextafter(w[axis], direction * INFINITY);
    return w;
}

/// Powers of two to scale configurations by: tiny (products underflow),
/// ordinary, and huge (products overflow).
constexpr std::array<int, 7> SCALE_EXPONENTS{-1000, -400, -60, 0, 60, 400, 1000};

} // namespace

TEST_CASE("orient3d and orient2d: hand-made signs")
{
    const Vec3 o(0, 0, 0), x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
    CHECK(orient3d(o, x, y, z) == Sign::POSITIVE);
    CHECK(orient3d(o, x, y, -z) == Sign::NEGATIVE);
    CHECK(orient3d(o, x, y, Vec3(5, -7, 0)) == Sign::ZERO);
    CHECK(orient3d(o, o, y, z) == Sign::ZERO);
    CHECK(orient3d(o, x, 2 * x, z) == Sign::ZERO);
    CHECK(orient2d(Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)) == Sign::POSITIVE);
    CHECK(orient2d(Vec2(0, 0), Vec2(0, 1), Vec2(1, 0)) == Sign::NEGATIVE);
    CHECK(orient2d(Vec2(0, 0), Vec2(1, 1), Vec2(3, 3)) == Sign::ZERO);
    // The classic failure of a naive evaluation (Kettner et al. 2008 style):
    // points on a line through nearly-equal coordinates.
    CHECK(orient2d(Vec2(0.5, 0.5), Vec2(12, 12), Vec2(24, 24)) == Sign::ZERO);
    const Vec2 p(0.5 + 0x1p-52, 0.5);
    CHECK(orient2d(p, Vec2(12, 12), Vec2(24, 24)) == oracle_orient2d(p, Vec2(12, 12), Vec2(24, 24)));
    CHECK(orient2d(p, Vec2(12, 12), Vec2(24, 24)) == Sign::NEGATIVE);
}

TEST_CASE("orient3d and orient2d: random points match exact rationals, filter decides")
{
    Random random(7);
    const int64_t fallbacks3 = orient3d_exact_fallbacks(), fallbacks2 = orient2d_exact_fallbacks();
    for (int i = 0; i < 5000; ++i) {
        CAPTURE(i);
        check_orient3d(random.vec3(-1, 1), random.vec3(-1, 1), random.vec3(-1, 1), random.vec3(-1, 1));
        const Vec3 u = random.vec3(-1, 1), v = random.vec3(-1, 1), w = random.vec3(-1, 1);
        check_orient2d(u.head<2>(), v.head<2>(), w.head<2>());
    }
    // Random points are far from degenerate: the filter should decide nearly
    // all (the probability of a determinant below ~1e-15 is tiny).
    CHECK(orient3d_exact_fallbacks() - fallbacks3 < 10);
    CHECK(orient2d_exact_fallbacks() - fallbacks2 < 10);
}

TEST_CASE("orient3d: near-degenerate points match exact rationals and use the exact fallback")
{
    Random random(11);
    const int64_t before = orient3d_exact_fallbacks();
    for (int i = 0; i < 400; ++i) {
        const int exponent = SCALE_EXPONENTS[static_cast<size_t>(i) % SCALE_EXPONENTS.size()];
        const double scale = std::ldexp(1.0, exponent);
        // A translation far from the origin makes the differences cancel.
        const Vec3 offset = (i % 3 == 0) ? Vec3(scale * 1e3, -scale * 7e2, scale * 3e2) : Vec3::Zero();
        const Vec3 a = offset + scale * random.vec3(-1, 1), b = offset + scale * random.vec3(-1, 1),
                   c = offset + scale * random.vec3(-1, 1);
        const double s = random.uniform(-2, 2), t = random.uniform(-2, 2);
        // Coplanar up to the rounding of this expression.
        const Vec3 d = a + s * (b - a) + t * (c - a);
        CAPTURE(i);
        CAPTURE(exponent);
        check_orient3d(a, b, c, d);
        for (int axis = 0; axis < 3; ++axis)
            for (double direction : {-1.0, 1.0}) check_orient3d(a, b, c, nudge(d, axis, direction));
        // Collinear up to rounding, and exactly repeated points.
        check_orient3d(a, b, a + s * (b - a), d);
        check_orient3d(a, b, b, d);
        // A point on an edge's line (exactly, when s is a power of two).
        check_orient3d(a, b, c, a + 0.5 * (b - a));
    }
    CHECK(orient3d_exact_fallbacks() > before + 400);
}

TEST_CASE("orient2d: near-degenerate points match exact rationals")
{
    Random random(13);
    const int64_t before = orient2d_exact_fallbacks();
    for (int i = 0; i < 400; ++i) {
        const int exponent = SCALE_EXPONENTS[static_cast<size_t>(i) % SCALE_EXPONENTS.size()];
        const double scale = std::ldexp(1.0, exponent);
        const Vec2 offset = (i % 3 == 0) ? Vec2(scale * 1e3, -scale * 7e2) : Vec2::Zero();
        const Vec3 r0 = random.vec3(-1, 1), r1 = random.vec3(-1, 1);
        const Vec2 a = offset + scale * r0.head<2>(), b = offset + scale * r1.head<2>();
        const Vec2 c = a + random.uniform(-2, 2) * (b - a);
        CAPTURE(i);
        CAPTURE(exponent);
        check_orient2d(a, b, c);
        for (int axis = 0; axis < 2; ++axis)
            for (double direction : {-1.0, 1.0}) {
                Vec2 e = c;
                e[axis] = std::nextafter(e[axis], direction * INFINITY);
                check_orient2d(a, b, e);
            }
        check_orient2d(a, a, c);
    }
    CHECK(orient2d_exact_fallbacks() > before + 400);
}

TEST_CASE("orient3d: extreme magnitudes")
{
    const double huge = 0x1.fffffffffffffp1023, tiny = 0x1p-1074;
    // Differences overflow: b - a = +inf in floating point.
    check_orient3d(Vec3(-huge, 0, 0), Vec3(huge, 0, 0), Vec3(0, huge, 0), Vec3(0, 0, huge));
    check_orient3d(Vec3(-huge, 0, 0), Vec3(huge, 0, 0), Vec3(0, huge, 0), Vec3(0, huge, 0));
    // Products underflow to zero in floating point.
    check_orient3d(Vec3(0, 0, 0), Vec3(tiny, 0, 0), Vec3(0, tiny, 0), Vec3(0, 0, tiny));
    check_orient3d(Vec3(0, 0, 0), Vec3(tiny, 0, 0), Vec3(0, tiny, 0), Vec3(0, 0, -tiny));
    check_orient3d(Vec3(0, 0, 0), Vec3(tiny, 0, 0), Vec3(0, tiny, 0), Vec3(tiny, tiny, 0));
    // Mixed: a huge lever arm times an underflowing cross product.
    check_orient3d(Vec3(0, 0, 0), Vec3(0, 0, 0x1p1000), Vec3(0x1p-600, 0, 0), Vec3(0, 0x1p-600, 0));
    check_orient3d(Vec3(0, 0, 0), Vec3(0x1p-600, 0x1p-600, 0x1p1000), Vec3(0x1p-600, 0, 0), Vec3(0, 0x1p-600, 0));
    // Regression for the underflow guard: the dominant term 2^1000 * 2^-1200
    // (positive) underflows to zero in floating point and leaves a
    // representable -2^-600, whose sign a purely relative bound would trust.
    check_orient3d(Vec3(0, 0, 0), Vec3(-1, 0, 0x1p1000), Vec3(0x1p-600, 0x1p-300, 0), Vec3(0, 0x1p-600, 0x1p-300));
    CHECK(orient3d(Vec3(0, 0, 0), Vec3(-1, 0, 0x1p1000), Vec3(0x1p-600, 0x1p-300, 0), Vec3(0, 0x1p-600, 0x1p-300)) ==
          Sign::POSITIVE);
    check_orient2d(Vec2(0, 0), Vec2(tiny, 0), Vec2(0, tiny));
    check_orient2d(Vec2(-huge, -huge), Vec2(huge, huge), Vec2(huge, -huge));
    CHECK(orient3d(Vec3(0, 0, 0), Vec3(tiny, 0, 0), Vec3(0, tiny, 0), Vec3(0, 0, tiny)) == Sign::POSITIVE);
}

TEST_CASE("orient3d and orient2d: points in an axis plane or on an axis line are zero without the exact fallback")
{
    // A flat sheet at z = c asks orient3d of coplanar neighbours all the time;
    // this must neither cost rationals nor give anything but ZERO.
    Random random(17);
    const int64_t before3 = orient3d_exact_fallbacks(), before2 = orient2d_exact_fallbacks();
    for (int i = 0; i < 2000; ++i) {
        const int axis = i % 3;
        const double c = random.uniform(-1, 1);
        std::array<Vec3, 4> p;
        for (Vec3& q : p) {
            q = random.vec3(-1, 1);
            q[axis] = c;
        }
        CAPTURE(axis);
        CHECK(orient3d(p[0], p[1], p[2], p[3]) == Sign::ZERO);
        const Vec2 a(c, random.uniform(-1, 1)), b(c, random.uniform(-1, 1)), d(c, random.uniform(-1, 1));
        CHECK(orient2d(a, b, d) == Sign::ZERO);
        const Vec2 e(random.uniform(-1, 1), c), f(random.uniform(-1, 1), c), g(random.uniform(-1, 1), c);
        CHECK(orient2d(e, f, g) == Sign::ZERO);
    }
    CHECK(orient3d_exact_fallbacks() == before3);
    CHECK(orient2d_exact_fallbacks() == before2);
    // Three of the four in the plane is not enough: decided as usual.
    CHECK(orient3d(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0.3, 0.3, 1e-300)) == Sign::POSITIVE);
}
