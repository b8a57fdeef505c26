#include "geometry/error.hpp"
#include "geometry/random.hpp"
#include "solver/membrane.hpp"
#include "tests/support.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

using namespace finesse;

namespace {

using Mat3 = Eigen::Matrix3d;

using Rng = finesse::Random;

struct Triangle {
    std::string name;
    Vec2 u0, u1, u2;
    Vec3 x0, x1, x2;
};

Vec3 embed(const Vec2& u) { return {u.x(), u.y(), 0.0}; }

Vec9 stack(const Vec3& x0, const Vec3& x1, const Vec3& x2)
{
    Vec9 x;
    x << x0, x1, x2;
    return x;
}

constexpr HessianProjection NONE = HessianProjection::NONE;
constexpr HessianProjection EIGEN = HessianProjection::EIGEN;
constexpr HessianProjection REDUCED = HessianProjection::REDUCED;
constexpr HessianProjection PER_TERM = HessianProjection::PER_TERM;
constexpr HessianProjection ALL_PROJECTIONS[] = {NONE, EIGEN, REDUCED, PER_TERM};

ElementEnergy9 energy_at(const Vec9& x, const TriangleRest& rest, const Material& m, HessianProjection projection)
{
    return membrane_energy(x.segment<3>(0), x.segment<3>(3), x.segment<3>(6), rest, m, projection);
}

/// |w_u| and |w_v| of a configuration.
std::array<double, 2> stretch_ratios(const Vec9& x, const TriangleRest& rest)
{
    Eigen::Matrix<double, 3, 2> ds;
    ds.col(0) = x.segment<3>(3) - x.segment<3>(0);
    ds.col(1) = x.segment<3>(6) - x.segment<3>(0);
    const Eigen::Matrix<double, 3, 2> f = ds * rest.dm_inverse;
    return {f.col(0).norm(), f.col(1).norm()};
}

/// Relative step of the central differences in units of the smallest
/// curvature length of the energy in w: 1 (the rest stretch) or the shortest
/// |w| (the 1/|w| of the stretch Hessian). The central differences at h and
/// h/2 are Richardson-extrapolated, so the truncation error is ~ step^4
/// ~ 1e-10 and the rounding error of the energy differences, ~ machine
/// epsilon / (step * min(1, |w|)), stays below ~1e-7 down to |w| ~ 1e-6.
constexpr double FD_RELATIVE_STEP = 3e-3;
/// Pass mark of the finite-difference checks, relative to the analytic norm.
constexpr double FD_TOLERANCE = 1e-6;

struct FdErrors {
    double gradient = 0;  ///< |g_fd - g| / |g|, g_fd from energy values
    double hessian = 0;   ///< |H_fd - H|_F / |H|_F, H_fd from analytic gradients
    double step = 0;      ///< metres
};

/// Central difference quotients of value and gradient along coordinate k, step h.
struct Central {
    double value = 0;
    Vec9 gradient = Vec9::Zero();
};
Central central(const Vec9& x, int k, double h, const TriangleRest& rest, const Material& m)
{
    Vec9 xp = x, xm = x;
    xp[k] += h;
    xm[k] -= h;
    const double span = xp[k] - xm[k];  // the step actually taken
    const ElementEnergy9 ep = energy_at(xp, rest, m, NONE);
    const ElementEnergy9 em = energy_at(xm, rest, m, NONE);
    return {(ep.value - em.value) / span, (ep.gradient - em.gradient) / span};
}

/// Finite differences of the exact energy (values for the gradient,
/// gradients for the Hessian) against membrane_energy with `projection`'s
/// Hessian (its gradient is the same for every projection).
FdErrors finite_difference_errors(const Triangle& t, const Material& m, HessianProjection projection = NONE)
{
    const TriangleRest rest = triangle_rest(t.u0, t.u1, t.u2);
    const Vec9 x = stack(t.x0, t.x1, t.x2);
    const ElementEnergy9 e = energy_at(x, rest, m, projection);
    const auto r = stretch_ratios(x, rest);
    // A coordinate step h moves w by at most h * 2 max|Dm^-1|.
    const double w_per_metre = 2 * rest.dm_inverse.cwiseAbs().maxCoeff();
    const double h = FD_RELATIVE_STEP * std::min({1.0, r[0], r[1]}) / w_per_metre;
    Vec9 g_fd;
    Mat9 h_fd;
    for (int k = 0; k < 9; ++k) {
        const Central coarse = central(x, k, h, rest, m);
        const Central fine = central(x, k, h / 2, rest, m);
        g_fd[k] = (4 * fine.value - coarse.value) / 3;
        h_fd.col(k) = (4 * fine.gradient - coarse.gradient) / 3;
    }
    // The gradient is checked relative to its own norm, with a floor at the
    // scale area * stiffness * |Dm^-1| of a unit strain, so a configuration
    // near rest does not divide by ~0.
    const double gradient_scale = rest.area * (m.stretch + m.shear) * rest.dm_inverse.norm();
    FdErrors out;
    out.gradient = (g_fd - e.gradient).norm() / std::max(e.gradient.norm(), 1e-6 * gradient_scale);
    out.hessian = (h_fd - e.hessian).norm() / e.hessian.norm();
    out.step = h;
    return out;
}

double min_eigenvalue(const Mat9& h) { return Eigen::SelfAdjointEigenSolver<Mat9>(h).eigenvalues().minCoeff(); }
double max_abs_eigenvalue(const Mat9& h)
{
    return Eigen::SelfAdjointEigenSolver<Mat9>(h).eigenvalues().cwiseAbs().maxCoeff();
}

/// A random non-degenerate uv triangle of size ~scale (area >= 2% of the
/// longest edge squared).
void random_uv(Rng& rng, double scale, Vec2& u0, Vec2& u1, Vec2& u2)
{
    for (;;) {
        u0 = scale * Vec2(rng.uniform(-1, 1), rng.uniform(-1, 1));
        u1 = scale * Vec2(rng.uniform(-1, 1), rng.uniform(-1, 1));
        u2 = scale * Vec2(rng.uniform(-1, 1), rng.uniform(-1, 1));
        Eigen::Matrix2d dm;
        dm << u1 - u0, u2 - u0;
        const double longest = std::max({(u1 - u0).norm(), (u2 - u1).norm(), (u0 - u2).norm()});
        if (std::abs(dm.determinant()) / 2 >= 0.02 * longest * longest) return;
    }
}

/// Random triangles: random uv of a random size from 1 mm to 1 m, world =
/// a random 3x2 map of the uv (entries in [-2, 2], so stretched, compressed,
/// sheared, flipped) plus a random translation and per-corner noise.
std::vector<Triangle> random_triangles(int count, uint64_t seed)
{
    Rng rng(seed);
    std::vector<Triangle> out;
    for (int i = 0; i < count; ++i) {
        Triangle t;
        t.name = "random " + std::to_string(i);
        const double scale = std::pow(10.0, rng.uniform(-3, 0));
        random_uv(rng, scale, t.u0, t.u1, t.u2);
        Eigen::Matrix<double, 3, 2> f;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 2; ++c) f(r, c) = rng.uniform(-2, 2);
        const Vec3 shift = rng.vec3(-scale, scale);
        t.x0 = f * t.u0 + shift + rng.vec3(-0.1, 0.1) * scale;
        t.x1 = f * t.u1 + shift + rng.vec3(-0.1, 0.1) * scale;
        t.x2 = f * t.u2 + shift + rng.vec3(-0.1, 0.1) * scale;
        out.push_back(t);
    }
    return out;
}

/// Named near-degenerate configurations on a 2 cm right uv triangle (and a
/// thin uv sliver), each turned by a fixed rotation.
std::vector<Triangle> near_degenerate_triangles()
{
    const double l = 0.02;
    const Vec2 u0(0, 0), u1(l, 0), u2(0, l);
    Rng rng(7);
    const Mat3 q = rng.rotation();
    auto make = [&](const std::string& name, const Vec3& x0, const Vec3& x1, const Vec3& x2) {
        return Triangle{name, u0, u1, u2, q * x0, q * x1, q * x2};
    };
    std::vector<Triangle> out;
    out.push_back(make("world sliver", Vec3(0, 0, 0), Vec3(l, 0, 0), Vec3(0.5 * l, 1e-7 * l, 0)));
    out.push_back(make("world sliver, obtuse", Vec3(0, 0, 0), Vec3(l, 0, 0), Vec3(2 * l, 1e-6 * l, 1e-7 * l)));
    out.push_back(make("world needle (all corners near a line)", Vec3(0, 0, 0), Vec3(1e-6 * l, 2e-7 * l, 0),
                       Vec3(l, 3e-7 * l, -1e-7 * l)));
    out.push_back(make("nearly collapsed edge x0 x1", Vec3(0, 0, 0), Vec3(1e-5 * l, -3e-6 * l, 2e-6 * l),
                       Vec3(0.1 * l, 0.9 * l, 0.2 * l)));
    out.push_back(make("nearly collapsed edge x1 x2 (w_u ~ w_v)", Vec3(0, 0, 0), Vec3(l, 0.2 * l, 0),
                       Vec3(l + 1e-5 * l, 0.2 * l - 2e-6 * l, 1e-6 * l)));
    out.push_back(make("nearly collapsed triangle", Vec3(0, 0, 0), Vec3(3e-5 * l, 1e-5 * l, 0),
                       Vec3(-1e-5 * l, 4e-5 * l, 2e-5 * l)));
    out.push_back(make("strongly stretched", Vec3(0, 0, 0), Vec3(20 * l, 0, 0), Vec3(3 * l, 15 * l, 0)));
    out.push_back(make("stretched along u only", Vec3(0, 0, 0), Vec3(5 * l, 0, 0), Vec3(0, l, 0)));
    out.push_back(make("compressed", Vec3(0, 0, 0), Vec3(0.05 * l, 0, 0), Vec3(0.01 * l, 0.04 * l, 0)));
    out.push_back(make("compressed and folded out of plane", Vec3(0, 0, 0), Vec3(0.2 * l, 0, 0.1 * l),
                       Vec3(0, 0.1 * l, -0.3 * l)));
    out.push_back(make("inverted", Vec3(0, 0, 0), Vec3(l, 0, 0), Vec3(0.1 * l, -0.8 * l, 0)));
    out.push_back(make("strong shear", Vec3(0, 0, 0), Vec3(l, 0, 0), Vec3(0.95 * l, 0.3 * l, 0)));
    // Thin rest shape: Dm^-1 has a 1e4 / l entry.
    const Vec2 s2(0.5 * l, 1e-4 * l);
    out.push_back(Triangle{"thin uv sliver, generic world", u0, u1, s2, q * Vec3(0, 0, 0), q * Vec3(1.1 * l, 0, 0),
                           q * Vec3(0.4 * l, 1e-4 * l, 2e-5 * l)});
    out.push_back(Triangle{"thin uv sliver, 10% stretched", u0, u1, s2, q * (1.1 * embed(u0)), q * (1.1 * embed(u1)),
                           q * (1.1 * embed(s2))});
    return out;
}

} // namespace

TEST_CASE("membrane: triangle_rest, and throws on degenerate uv")
{
    const Vec2 u0(0.1, 0.2), u1(0.4, 0.25), u2(0.15, 0.6);
    const TriangleRest rest = triangle_rest(u0, u1, u2);
    Eigen::Matrix2d dm;
    dm << u1 - u0, u2 - u0;
    CHECK(rest.area == doctest::Approx(std::abs(dm.determinant()) / 2).epsilon(1e-14));
    CHECK((rest.dm_inverse * dm - Eigen::Matrix2d::Identity()).norm() < 1e-14);
    // Clockwise uv: same area, valid inverse.
    const TriangleRest flipped = triangle_rest(u0, u2, u1);
    CHECK(flipped.area == doctest::Approx(rest.area).epsilon(1e-14));

    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    CHECK_THROWS_AS(triangle_rest(u0, u0, u2), Error);                                  // repeated corner
    CHECK_THROWS_AS(triangle_rest(u0, u0, u0), Error);                                  // a point
    CHECK_THROWS_AS(triangle_rest(Vec2(0, 0), Vec2(1, 1), Vec2(2, 2)), Error);          // collinear
    CHECK_THROWS_AS(triangle_rest(Vec2(0, 0), Vec2(0.5, 0), Vec2(0.25, 0)), Error);     // collinear, inside
    CHECK_THROWS_AS(triangle_rest(Vec2(nan, 0), u1, u2), Error);
    CHECK_THROWS_AS(triangle_rest(u0, Vec2(inf, 0), u2), Error);
    CHECK_THROWS_AS(triangle_rest(Vec2(0, 0), Vec2(1e-200, 0), Vec2(0, 1e-200)), Error);  // area underflows
    CHECK_THROWS_AS(triangle_rest(Vec2(0, 0), Vec2(1e200, 0), Vec2(0, 1e200)), Error);    // area overflows
    CHECK_THROWS_WITH_AS(triangle_rest(u0, u0, u2),
                         "degenerate uv triangle: rest area 0 must be a positive finite number", Error);
}

TEST_CASE("membrane: gradient and Hessian match central differences on random triangles")
{
    const Material m;
    test::WorstErrors worst;
    for (const Triangle& t : random_triangles(200, 20240601)) {
        CAPTURE(t.name);
        CAPTURE(t.u0.transpose());
        CAPTURE(t.u1.transpose());
        CAPTURE(t.u2.transpose());
        CAPTURE(t.x0.transpose());
        CAPTURE(t.x1.transpose());
        CAPTURE(t.x2.transpose());
        const FdErrors e = finite_difference_errors(t, m);
        CAPTURE(e.step);
        worst.check(e.gradient, e.hessian, FD_TOLERANCE);
    }
    MESSAGE("worst relative error: gradient " << worst.gradient << ", Hessian " << worst.hessian);
}

TEST_CASE("membrane: gradient and Hessian match central differences on near-degenerate triangles")
{
    Material m;
    test::WorstErrors worst;
    for (const double shear : {m.shear, 10 * m.stretch}) {  // weak and dominant shear
        m.shear = shear;
        for (const Triangle& t : near_degenerate_triangles()) {
            CAPTURE(t.name);
            CAPTURE(shear);
            const FdErrors e = finite_difference_errors(t, m);
            CAPTURE(e.step);
            CAPTURE(e.gradient);
            CAPTURE(e.hessian);
            worst.check(e.gradient, e.hessian, FD_TOLERANCE);
        }
    }
    MESSAGE("worst relative error: gradient " << worst.gradient << ", Hessian " << worst.hessian);
}

TEST_CASE("membrane: zero energy and gradient at rest, under any rigid motion")
{
    const Material m;
    Rng rng(11);
    for (int i = 0; i < 50; ++i) {
        CAPTURE(i);
        Vec2 u0, u1, u2;
        const double scale = std::pow(10.0, rng.uniform(-3, 0));
        random_uv(rng, scale, u0, u1, u2);
        const TriangleRest rest = triangle_rest(u0, u1, u2);
        // i == 0: world = uv embedded in z = 0, no motion.
        const Mat3 q = i == 0 ? Mat3::Identity() : rng.rotation();
        const Vec3 shift = i == 0 ? Vec3::Zero() : rng.vec3(-1, 1);
        const ElementEnergy9 e = membrane_energy(q * embed(u0) + shift, q * embed(u1) + shift,
                                                 q * embed(u2) + shift, rest, m, NONE);
        // A unit strain costs about area * stiffness (J) and pulls with about
        // area * stiffness * |Dm^-1| (N); rounding of x ~ 1 m leaves strains
        // of ~1e-16 m / scale.
        const double energy_scale = rest.area * (m.stretch + m.shear);
        const double gradient_scale = energy_scale * rest.dm_inverse.norm();
        const double strain_noise = 1e-13 * (1 + shift.norm()) / scale;
        CAPTURE(scale);
        CHECK(std::abs(e.value) <= energy_scale * strain_noise * strain_noise);
        CHECK(e.gradient.norm() <= gradient_scale * strain_noise);
        // At rest the Hessian is a Gauss-Newton J^T J: PSD, and kept by both projections.
        CHECK(min_eigenvalue(e.hessian) >= -1e-12 * max_abs_eigenvalue(e.hessian));
        for (const HessianProjection projection : {EIGEN, REDUCED, PER_TERM}) {
            CAPTURE(to_string(projection));
            const ElementEnergy9 p = membrane_energy(q * embed(u0) + shift, q * embed(u1) + shift,
                                                     q * embed(u2) + shift, rest, m, projection);
            CHECK((p.hessian - e.hessian).norm() <= 1e-12 * e.hessian.norm());
        }
    }
}

TEST_CASE("membrane: energy, gradient and Hessian invariant under rigid motions")
{
    const Material m;
    Rng rng(13);
    std::vector<Triangle> triangles = random_triangles(100, 99);
    for (const Triangle& t : near_degenerate_triangles()) triangles.push_back(t);
    for (const Triangle& t : triangles) {
        CAPTURE(t.name);
        const TriangleRest rest = triangle_rest(t.u0, t.u1, t.u2);
        const Mat3 q = rng.rotation();
        const Vec3 shift = rng.vec3(-0.5, 0.5);
        for (const HessianProjection projection : {NONE, REDUCED, PER_TERM}) {
            CAPTURE(to_string(projection));
            const ElementEnergy9 e = membrane_energy(t.x0, t.x1, t.x2, rest, m, projection);
            const ElementEnergy9 moved =
                membrane_energy(q * t.x0 + shift, q * t.x1 + shift, q * t.x2 + shift, rest, m, projection);
            Mat9 big_q = Mat9::Zero();
            for (int i = 0; i < 3; ++i) big_q.block<3, 3>(3 * i, 3 * i) = q;
            // Tolerance: rounding of the moved positions (coordinates up to ~1 m)
            // perturbs w by ~ machine epsilon * max|Dm^-1|, which matters relative
            // to min(1, |w_u|, |w_v|) (the curvature length of the energy in w).
            const auto r = stretch_ratios(stack(t.x0, t.x1, t.x2), rest);
            const double coordinates = 1.0;  // m, bound on |x| + |shift|
            const double tol =
                1e-13 * (1 + rest.dm_inverse.cwiseAbs().maxCoeff() * coordinates) / std::min({1.0, r[0], r[1]});
            CAPTURE(r[0]);
            CAPTURE(r[1]);
            CHECK(std::abs(moved.value - e.value) <= tol * std::abs(e.value));
            CHECK((moved.gradient - big_q * e.gradient).norm() <= tol * e.gradient.norm());
            CHECK((moved.hessian - big_q * e.hessian * big_q.transpose()).norm() <= tol * e.hessian.norm());
        }
    }
}

TEST_CASE("membrane: the EIGEN Hessian is the PSD projection")
{
    const Material m;
    std::vector<Triangle> triangles = random_triangles(200, 5);
    for (const Triangle& t : near_degenerate_triangles()) triangles.push_back(t);
    int indefinite = 0, definite = 0;
    for (const Triangle& t : triangles) {
        CAPTURE(t.name);
        const TriangleRest rest = triangle_rest(t.u0, t.u1, t.u2);
        const ElementEnergy9 raw = membrane_energy(t.x0, t.x1, t.x2, rest, m, NONE);
        const ElementEnergy9 proj = membrane_energy(t.x0, t.x1, t.x2, rest, m, EIGEN);
        CHECK(proj.value == raw.value);
        CHECK(proj.gradient == raw.gradient);
        CHECK(proj.hessian == proj.hessian.transpose());
        const double scale = max_abs_eigenvalue(raw.hessian);
        CHECK(min_eigenvalue(proj.hessian) >= -1e-12 * scale);
        if (min_eigenvalue(raw.hessian) >= -1e-12 * scale) {
            ++definite;
            CHECK((proj.hessian - raw.hessian).norm() <= 1e-12 * scale);
        } else {
            ++indefinite;
            // The projection P of H: P PSD, P - H PSD, and P (P - H) = 0 (they
            // share eigenvectors, on complementary eigenvalues).
            const Mat9 removed = proj.hessian - raw.hessian;
            CHECK(min_eigenvalue(removed) >= -1e-12 * scale);
            CHECK((proj.hessian * removed).norm() <= 1e-11 * scale * scale);
        }
    }
    MESSAGE(definite << " PSD, " << indefinite << " indefinite Hessians");
    CHECK(definite > 0);
    CHECK(indefinite > 0);

    // Pure stretch along u and v (no shear, |w| > 1): PSD, returned unchanged
    // by both projections (every term convex).
    const Vec2 u0(0, 0), u1(0.02, 0), u2(0, 0.02);
    const TriangleRest rest = triangle_rest(u0, u1, u2);
    const Mat3 q = Rng(3).rotation();
    const Vec3 x0 = Vec3::Zero(), x1 = q * Vec3(0.03, 0, 0), x2 = q * Vec3(0, 0.025, 0);
    const ElementEnergy9 raw = membrane_energy(x0, x1, x2, rest, m, NONE);
    CHECK(min_eigenvalue(raw.hessian) >= -1e-12 * max_abs_eigenvalue(raw.hessian));
    for (const HessianProjection projection : {EIGEN, REDUCED, PER_TERM}) {
        CAPTURE(to_string(projection));
        CHECK((membrane_energy(x0, x1, x2, rest, m, projection).hessian - raw.hessian).norm() <=
              1e-12 * raw.hessian.norm());
    }
    // Compressed: the stretch term is concave across w, the Hessian indefinite.
    const ElementEnergy9 squeezed = membrane_energy(x0, 0.3 * x1, 0.3 * x2, rest, m, NONE);
    CHECK(min_eigenvalue(squeezed.hessian) < -0.1 * max_abs_eigenvalue(squeezed.hessian));
}

TEST_CASE("membrane: collapsed directions give finite, documented results")
{
    const Material m;
    const double l = 0.02;
    const Vec2 u0(0, 0), u1(l, 0), u2(0, l);
    const TriangleRest rest = triangle_rest(u0, u1, u2);  // Dm^-1 = I / l: w_u = (x1 - x0) / l exactly
    const double ks = rest.area * m.stretch;
    const Vec3 x0(0.1, -0.2, 0.3);
    const Vec3 x2 = x0 + Vec3(0, 1.5 * l, 0);  // |w_v| = 1.5, w_u . w_v = 0 below

    SUBCASE("w_u = 0 exactly")
    {
        for (const HessianProjection projection : ALL_PROJECTIONS) {
            CAPTURE(to_string(projection));
            const ElementEnergy9 e = membrane_energy(x0, x0, x2, rest, m, projection);
            CHECK(e.gradient.allFinite());
            CHECK(e.hessian.allFinite());
            CHECK(e.value == doctest::Approx(ks / 2 * (1 + 0.25)).epsilon(1e-14));
            // Only the w_v stretch pulls: (|w_v| - 1) n_v on x2, minus it on x0; x1 gets 0.
            const Vec3 pull = ks * 0.5 * Vec3(0, 1, 0) / l;
            CHECK((e.gradient.segment<3>(6) - pull).norm() <= 1e-12 * pull.norm());
            CHECK((e.gradient.segment<3>(0) + pull).norm() <= 1e-12 * pull.norm());
            CHECK(e.gradient.segment<3>(3).norm() <= 1e-12 * pull.norm());
            // The w_u stretch Hessian is ks * I in w_u; with the shear term
            // kh w_v w_v^T, x1's block is (ks I + kh w_v w_v^T) / l^2.
            const Vec3 wv = (x2 - x0) / l;
            const Mat3 expected = (ks * Mat3::Identity() + rest.area * m.shear * wv * wv.transpose()) / (l * l);
            if (projection == NONE) CHECK((e.hessian.block<3, 3>(3, 3) - expected).norm() <= 1e-12 * expected.norm());
            CHECK(min_eigenvalue(e.hessian) >= -1e-12 * max_abs_eigenvalue(e.hessian));
        }
    }
    SUBCASE("all three corners coincide")
    {
        for (const HessianProjection projection : ALL_PROJECTIONS) {
            CAPTURE(to_string(projection));
            const ElementEnergy9 e = membrane_energy(x0, x0, x0, rest, m, projection);
            CHECK(e.value == doctest::Approx(ks).epsilon(1e-14));
            CHECK(e.gradient == Vec9::Zero());
            CHECK(e.hessian.allFinite());
            if (projection != NONE) CHECK(min_eigenvalue(e.hessian) >= -1e-12 * max_abs_eigenvalue(e.hessian));
        }
    }
    SUBCASE("w_u below MEMBRANE_COLLAPSED_STRETCH: exact gradient, bounded Hessian")
    {
        // x0 at the origin, so x1 - x0 keeps the tiny offset.
        const Vec3 o = Vec3::Zero(), x2o = x2 - x0;
        for (const double r : {1e-9, 1e-30, 1e-200, 1e-310}) {  // r * l = 2e-312 is subnormal
            CAPTURE(r);
            const Vec3 x1 = r * l * Vec3(0.6, 0, 0.8);
            REQUIRE(x1 != o);
            for (const HessianProjection projection : ALL_PROJECTIONS) {
                CAPTURE(to_string(projection));
                const ElementEnergy9 e = membrane_energy(o, x1, x2o, rest, m, projection);
                REQUIRE(e.gradient.allFinite());
                REQUIRE(e.hessian.allFinite());
                // ks (|w_u| - 1) n_u / l on x1, |w_u| = r, n_u = (0.6, 0, 0.8); no shear (w_u . w_v = 0).
                const Vec3 pull = ks * (r - 1) * Vec3(0.6, 0, 0.8) / l;
                CHECK((e.gradient.segment<3>(3) - pull).norm() <= 1e-14 * pull.norm());
                const double bound = 2 * ks / (l * l) / MEMBRANE_COLLAPSED_STRETCH;
                CHECK(e.hessian.cwiseAbs().maxCoeff() <= bound);
                if (projection != NONE) CHECK(min_eigenvalue(e.hessian) >= -1e-12 * max_abs_eigenvalue(e.hessian));
            }
        }
    }
}

TEST_CASE("membrane: membrane_energy_value gives the same bits as membrane_energy")
{
    Material m;
    std::vector<Triangle> cases = random_triangles(100, 23);
    const std::vector<Triangle> thin = near_degenerate_triangles();
    cases.insert(cases.end(), thin.begin(), thin.end());
    Triangle collapsed = cases.front();
    collapsed.x1 = collapsed.x2 = collapsed.x0;  // both directions collapsed
    cases.push_back(collapsed);
    for (const Triangle& t : cases) {
        CAPTURE(t.name);
        const TriangleRest rest = triangle_rest(t.u0, t.u1, t.u2);
        for (const HessianProjection projection : ALL_PROJECTIONS) {
            CAPTURE(to_string(projection));
            const ElementEnergy9 e = membrane_energy(t.x0, t.x1, t.x2, rest, m, projection);
            CHECK(membrane_energy_value(t.x0, t.x1, t.x2, rest, m) == e.value);
            CHECK(e.gradient == membrane_energy(t.x0, t.x1, t.x2, rest, m, NONE).gradient);
        }
    }
}

namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;

Mat6 eigen_projection(const Mat6& h)
{
    const Eigen::SelfAdjointEigenSolver<Mat6> e(h);
    return e.eigenvectors() * e.eigenvalues().cwiseMax(0.0).asDiagonal() * e.eigenvectors().transpose();
}

/// The PER_TERM Hessian rebuilt the slow way, as the header defines it: each
/// term's exact Hessian over w = (w_u, w_v) (6x6), projected by a numerical
/// eigen-decomposition, summed with its stiffness and mapped by J = dw/dx.
/// Both directions must be non-zero.
Mat9 per_term_projection(const Triangle& t, const Material& m)
{
    const TriangleRest rest = triangle_rest(t.u0, t.u1, t.u2);
    const Eigen::Matrix2d& d = rest.dm_inverse;
    Eigen::Matrix<double, 3, 2> ds;
    ds.col(0) = t.x1 - t.x0;
    ds.col(1) = t.x2 - t.x0;
    const Eigen::Matrix<double, 3, 2> f = ds * d;
    const Vec3 wu = f.col(0), wv = f.col(1);
    auto stretch = [](const Vec3& w) {
        const Vec3 n = w.normalized();
        const Mat3 nn = n * n.transpose();
        return Mat3(nn + (1 - 1 / std::max(w.norm(), MEMBRANE_COLLAPSED_STRETCH)) * (Mat3::Identity() - nn));
    };
    Mat6 su = Mat6::Zero(), sv = Mat6::Zero(), k = Mat6::Zero();
    su.block<3, 3>(0, 0) = stretch(wu);
    sv.block<3, 3>(3, 3) = stretch(wv);
    k.block<3, 3>(0, 3) = k.block<3, 3>(3, 0) = Mat3::Identity();
    Eigen::Matrix<double, 6, 1> g;
    g << wv, wu;
    const Mat6 shear = g * g.transpose() + wu.dot(wv) * k;
    const Mat6 hw = rest.area * m.stretch * (eigen_projection(su) + eigen_projection(sv)) +
                    rest.area * m.shear * eigen_projection(shear);
    Eigen::Matrix<double, 6, 9> j = Eigen::Matrix<double, 6, 9>::Zero();
    const double a[3] = {-(d(0, 0) + d(1, 0)), d(0, 0), d(1, 0)};
    const double b[3] = {-(d(0, 1) + d(1, 1)), d(0, 1), d(1, 1)};
    for (int i = 0; i < 3; ++i) {
        j.block<3, 3>(0, 3 * i) = a[i] * Mat3::Identity();
        j.block<3, 3>(3, 3 * i) = b[i] * Mat3::Identity();
    }
    return j.transpose() * hw * j;
}

/// The REDUCED Hessian rebuilt the slow way: the exact membrane Hessian over
/// w (6x6) projected by a numerical eigen-decomposition and mapped by J.
/// Also returns the exact 6x6.
Mat9 w_space_projection(const Triangle& t, const Material& m, Mat6& exact_w)
{
    const TriangleRest rest = triangle_rest(t.u0, t.u1, t.u2);
    const Eigen::Matrix2d& d = rest.dm_inverse;
    Eigen::Matrix<double, 3, 2> ds;
    ds.col(0) = t.x1 - t.x0;
    ds.col(1) = t.x2 - t.x0;
    const Eigen::Matrix<double, 3, 2> f = ds * d;
    const Vec3 wu = f.col(0), wv = f.col(1);
    auto stretch = [](const Vec3& w) {
        if (w == Vec3::Zero()) return Mat3(Mat3::Identity());
        const Vec3 n = w.normalized();
        const Mat3 nn = n * n.transpose();
        return Mat3(nn + (1 - 1 / std::max(w.norm(), MEMBRANE_COLLAPSED_STRETCH)) * (Mat3::Identity() - nn));
    };
    Mat6 s = Mat6::Zero(), k = Mat6::Zero();
    s.block<3, 3>(0, 0) = stretch(wu);
    s.block<3, 3>(3, 3) = stretch(wv);
    k.block<3, 3>(0, 3) = k.block<3, 3>(3, 0) = Mat3::Identity();
    Eigen::Matrix<double, 6, 1> g;
    g << wv, wu;
    exact_w = rest.area * m.stretch * s + rest.area * m.shear * (g * g.transpose() + wu.dot(wv) * k);
    const Mat6 hw = eigen_projection(exact_w);
    Eigen::Matrix<double, 6, 9> j = Eigen::Matrix<double, 6, 9>::Zero();
    const double a[3] = {-(d(0, 0) + d(1, 0)), d(0, 0), d(1, 0)};
    const double b[3] = {-(d(0, 1) + d(1, 1)), d(0, 1), d(1, 1)};
    for (int i = 0; i < 3; ++i) {
        j.block<3, 3>(0, 3 * i) = a[i] * Mat3::Identity();
        j.block<3, 3>(3, 3 * i) = b[i] * Mat3::Identity();
    }
    return j.transpose() * hw * j;
}

/// A triangle whose every term is convex: the uv axes map to orthogonal world
/// directions (w_u . w_v = 0), each stretched by a factor >= 1.
Triangle stretched_without_shear(Rng& rng, double su, double sv)
{
    const double l = 0.02;
    const Vec2 u0(0, 0), u1(l, 0.3 * l), u2(0.2 * l, l);
    const Mat3 q = rng.rotation();
    const Vec3 shift = rng.vec3(-0.5, 0.5);
    auto world = [&](const Vec2& u) { return Vec3(q * Vec3(su * u.x(), sv * u.y(), 0) + shift); };
    return Triangle{"stretched without shear", u0, u1, u2, world(u0), world(u1), world(u2)};
}

} // namespace

TEST_CASE("membrane: the PER_TERM Hessian is each term's projection in w, as a numerical eigen-decomposition gives it")
{
    Material m;
    std::vector<Triangle> triangles = random_triangles(300, 77);
    for (const Triangle& t : near_degenerate_triangles()) triangles.push_back(t);
    double worst = 0;
    for (const double shear : {m.shear, 10 * m.stretch}) {  // weak and dominant shear
        m.shear = shear;
        for (const Triangle& t : triangles) {
            CAPTURE(t.name);
            CAPTURE(shear);
            const TriangleRest rest = triangle_rest(t.u0, t.u1, t.u2);
            const Mat9 analytic = membrane_energy(t.x0, t.x1, t.x2, rest, m, PER_TERM).hessian;
            const Mat9 oracle = per_term_projection(t, m);
            // Relative to the exact Hessian's size too: a numerical
            // eigen-decomposition is accurate to machine epsilon times the
            // largest eigenvalue, which the projection may have removed (a
            // collapsed direction's -1/|w|).
            const Mat9 exact = membrane_energy(t.x0, t.x1, t.x2, rest, m, NONE).hessian;
            const double error = (analytic - oracle).norm() / std::max(oracle.norm(), exact.norm());
            CAPTURE(error);
            CHECK(error < 1e-11);
            worst = std::max(worst, error);
        }
    }
    MESSAGE("worst relative difference to the numerical per-term projection: " << worst);
}

TEST_CASE("membrane: the PER_TERM Hessian is PSD, never below the exact one, and exact where every term is convex")
{
    const Material m;
    std::vector<Triangle> triangles = random_triangles(300, 78);
    for (const Triangle& t : near_degenerate_triangles()) triangles.push_back(t);
    int changed = 0;
    for (const Triangle& t : triangles) {
        CAPTURE(t.name);
        const TriangleRest rest = triangle_rest(t.u0, t.u1, t.u2);
        const ElementEnergy9 exact = membrane_energy(t.x0, t.x1, t.x2, rest, m, NONE);
        const ElementEnergy9 analytic = membrane_energy(t.x0, t.x1, t.x2, rest, m, PER_TERM);
        // Rounding is relative to the larger of the two (the exact one's
        // removed eigenvalues may dwarf the projection's).
        const double scale = std::max(max_abs_eigenvalue(analytic.hessian), max_abs_eigenvalue(exact.hessian));
        CHECK(analytic.hessian == analytic.hessian.transpose());
        CHECK(min_eigenvalue(analytic.hessian) >= -1e-12 * scale);
        // Each term only gains: PER_TERM - exact is PSD.
        CHECK(min_eigenvalue(analytic.hessian - exact.hessian) >= -1e-12 * scale);
        if ((analytic.hessian - exact.hessian).norm() > 1e-12 * scale) ++changed;
    }
    MESSAGE(changed << " of " << triangles.size() << " Hessians changed by the projection");
    CHECK(changed > 0);

    // Every term convex: the PER_TERM Hessian is the exact one, and matches
    // central differences of the gradient.
    Rng rng(79);
    test::WorstErrors worst;
    for (int i = 0; i < 50; ++i) {
        const Triangle t = stretched_without_shear(rng, rng.uniform(1, 2), rng.uniform(1, 2));
        CAPTURE(i);
        const TriangleRest rest = triangle_rest(t.u0, t.u1, t.u2);
        const ElementEnergy9 exact = membrane_energy(t.x0, t.x1, t.x2, rest, m, NONE);
        const ElementEnergy9 analytic = membrane_energy(t.x0, t.x1, t.x2, rest, m, PER_TERM);
        CHECK((analytic.hessian - exact.hessian).norm() <= 1e-12 * exact.hessian.norm());
        const FdErrors e = finite_difference_errors(t, m, PER_TERM);
        CAPTURE(e.step);
        worst.check(e.gradient, e.hessian, FD_TOLERANCE);
    }
    MESSAGE("stretched without shear: worst relative FD error of the PER_TERM Hessian: gradient "
            << worst.gradient << ", Hessian " << worst.hessian);
}

TEST_CASE("membrane: the REDUCED Hessian is the whole Hessian's projection in w, as a numerical eigen-decomposition gives it")
{
    Material m;
    std::vector<Triangle> triangles = random_triangles(300, 81);
    for (const Triangle& t : near_degenerate_triangles()) triangles.push_back(t);
    // Parallel directions (the frame's fallback), and all corners at one point.
    Triangle parallel = triangles.front();
    parallel.x2 = parallel.x0 + 0.7 * (parallel.x1 - parallel.x0);
    parallel.name = "w_u parallel to w_v";
    triangles.push_back(parallel);
    Triangle collapsed = triangles.front();
    collapsed.x1 = collapsed.x2 = collapsed.x0;
    collapsed.name = "all corners at one point";
    triangles.push_back(collapsed);
    double worst = 0;
    int indefinite = 0, definite = 0;
    for (const double shear : {m.shear, 10 * m.stretch}) {  // weak and dominant shear
        m.shear = shear;
        for (const Triangle& t : triangles) {
            CAPTURE(t.name);
            CAPTURE(shear);
            const TriangleRest rest = triangle_rest(t.u0, t.u1, t.u2);
            const ElementEnergy9 reduced = membrane_energy(t.x0, t.x1, t.x2, rest, m, REDUCED);
            const ElementEnergy9 exact = membrane_energy(t.x0, t.x1, t.x2, rest, m, NONE);
            Mat6 exact_w;
            const Mat9 oracle = w_space_projection(t, m, exact_w);
            // Relative to the exact Hessian's size: a numerical eigen-decomposition
            // is accurate to machine epsilon times its largest eigenvalue.
            const double error = (reduced.hessian - oracle).norm() / std::max(oracle.norm(), exact.hessian.norm());
            CAPTURE(error);
            CHECK(error < 1e-11);
            worst = std::max(worst, error);
            const double scale = std::max(max_abs_eigenvalue(reduced.hessian), max_abs_eigenvalue(exact.hessian));
            CHECK(reduced.hessian == reduced.hessian.transpose());
            CHECK(min_eigenvalue(reduced.hessian) >= -1e-12 * scale);
            const Eigen::SelfAdjointEigenSolver<Mat6> w(exact_w);
            if (w.eigenvalues().minCoeff() < -1e-12 * w.eigenvalues().cwiseAbs().maxCoeff()) {
                ++indefinite;
            } else {
                ++definite;
                CHECK((reduced.hessian - exact.hessian).norm() <= 1e-11 * scale);  // PSD in w: unchanged
            }
        }
    }
    MESSAGE("worst relative difference to the numerical projection in w: " << worst << "; " << definite
                                                                           << " PSD and " << indefinite
                                                                           << " indefinite in w");
    CHECK(indefinite > 0);
    CHECK(definite > 0);
}

TEST_CASE("membrane: the REDUCED Hessian matches central differences where every term is convex")
{
    const Material m;
    Rng rng(83);
    test::WorstErrors worst;
    for (int i = 0; i < 50; ++i) {
        const Triangle t = stretched_without_shear(rng, rng.uniform(1, 2), rng.uniform(1, 2));
        CAPTURE(i);
        const FdErrors e = finite_difference_errors(t, m, REDUCED);
        CAPTURE(e.step);
        worst.check(e.gradient, e.hessian, FD_TOLERANCE);
    }
    MESSAGE("worst relative FD error of the REDUCED Hessian: gradient " << worst.gradient << ", Hessian "
                                                                       << worst.hessian);
}
