#include "geometry/error.hpp"
#include "geometry/random.hpp"
#include "solver/bending.hpp"
#include "tests/support.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

using namespace finesse;

namespace {

constexpr double PI = std::numbers::pi;

/// Central-difference step, relative to the hinge's smallest length (edge or
/// height). The differences are Richardson-extrapolated (steps h and 2h), so
/// truncation is ~step^4 (times L / h for a short edge L between far vertices:
/// the angle's derivatives grow as 1/L^k while its gradient is only ~1/h) and
/// rounding ~1e-16 / (aspect * step); both stay below ~1e-8 for the sweeps here.
constexpr double FD_STEP = 1e-3;
/// Largest fraction of the distance pi - |theta| to the wrap at +-pi that one
/// step may turn theta by, so that no difference straddles the wrap.
constexpr double FD_WRAP_FRACTION = 1e-2;
/// Agreement required between finite differences and the closed form,
/// relative (Frobenius norm of the difference over that of the closed form).
constexpr double FD_TOLERANCE = 1e-6;
/// Agreement required for identities that hold in exact arithmetic (rigid
/// motion, relabelling), relative to the quantity's norm.
constexpr double ROUNDOFF = 1e-10;
/// Angle accuracy of dihedral_angle against a hinge built at a known angle, rad.
constexpr double ANGLE_TOLERANCE = 1e-13;

using finesse::Random;

using Hinge = std::array<Vec3, 4>;

/// A hinge in its own frame: edge (0,0,0)-(L,0,0), x2 = (t1 L, h1, 0), so n1 = +z,
/// and x3 = (t2 L, -h2 cos theta, h2 sin theta), wing 2 turned by theta about
/// the edge toward +z (flat at theta = 0).
struct Shape {
    double length = 1;
    double t1 = 0.4;
    double h1 = 0.8;
    double t2 = 0.6;
    double h2 = 0.7;
    double theta = 0;
};

Hinge make_hinge(const Shape& s)
{
    return {Vec3(0, 0, 0), Vec3(s.length, 0, 0), Vec3(s.t1 * s.length, s.h1, 0),
            Vec3(s.t2 * s.length, -s.h2 * std::cos(s.theta), s.h2 * std::sin(s.theta))};
}

struct Motion {
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    Vec3 translation = Vec3::Zero();
};

Motion random_motion(Random& random, double translation_scale)
{
    Eigen::Vector4d q;
    do q = Eigen::Vector4d(random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-1, 1));
    while (q.norm() < 0.1 || q.norm() > 1);
    Motion m;
    m.rotation = Eigen::Quaterniond(q.x(), q.y(), q.z(), q.w()).normalized().toRotationMatrix();
    m.translation = random.vec3(-translation_scale, translation_scale);
    return m;
}

Hinge moved(const Motion& m, const Hinge& x)
{
    Hinge y;
    for (int i = 0; i < 4; ++i) y[i] = m.rotation * x[i] + m.translation;
    return y;
}

Vec12 pack(const Hinge& x)
{
    Vec12 v;
    for (int i = 0; i < 4; ++i) v.segment<3>(3 * i) = x[i];
    return v;
}

Hinge unpack(const Vec12& v) { return {v.segment<3>(0), v.segment<3>(3), v.segment<3>(6), v.segment<3>(9)}; }

double angle(const Hinge& x) { return dihedral_angle(x[0], x[1], x[2], x[3]); }

constexpr HessianProjection NONE = HessianProjection::NONE;
constexpr HessianProjection EIGEN = HessianProjection::EIGEN;
constexpr HessianProjection REDUCED = HessianProjection::REDUCED;
constexpr HessianProjection PER_TERM = HessianProjection::PER_TERM;
constexpr HessianProjection ALL_PROJECTIONS[] = {NONE, EIGEN, REDUCED, PER_TERM};

ElementEnergy12 energy(const Hinge& x, const HingeRest& rest, double bending, HessianProjection projection = NONE)
{
    return bending_energy(x[0], x[1], x[2], x[3], rest, bending, projection);
}

/// The smallest of the edge length and the two heights over the edge.
double length_scale(const Hinge& x)
{
    const Vec3 e = x[1] - x[0];
    const double len = e.norm();
    return std::min({len, e.cross(x[2] - x[0]).norm() / len, e.cross(x[3] - x[0]).norm() / len});
}

template <class A, class B> double relative_error(const A& approx, const B& exact)
{
    return (approx - exact).norm() / exact.norm();
}

struct FdErrors {
    double gradient = 0;
    double hessian = 0;
};

/// Central differences of the value (against the gradient) and of the gradient
/// (against the unprojected Hessian), Richardson-extrapolated:
/// (4 D(h) - D(2h)) / 3 with D(h) the central difference over the step actually
/// taken (x + h and x - h are rounded). Needs theta != rest angle.
FdErrors fd_errors(const Hinge& x, const HingeRest& rest, double bending)
{
    const double theta = angle(x);
    const double delta = theta - rest.rest_angle;
    const Vec12 X = pack(x);
    const ElementEnergy12 exact = energy(x, rest, bending);
    // Near rest E' ~ (theta - rest) while E^(5) is not, so the step shrinks with
    // the fourth root of the angle offset. Near +-pi one step may turn theta by
    // only a small fraction of the distance to the wrap.
    const double k = bending * 3 * rest.edge_length * rest.edge_length / rest.area_sum;
    const double grad_theta = (exact.gradient / (2 * k * delta)).cwiseAbs().maxCoeff();
    const double step = std::min(FD_STEP * std::min(1.0, std::pow(std::abs(delta), 0.25)) * length_scale(x),
                                 FD_WRAP_FRACTION * (PI - std::abs(theta)) / grad_theta);
    Vec12 gradient;
    Mat12 hessian;
    for (int i = 0; i < 12; ++i) {
        double value_difference[2];
        Vec12 gradient_difference[2];
        for (int m = 0; m < 2; ++m) {
            Vec12 plus = X, minus = X;
            plus[i] += (m + 1) * step;
            minus[i] -= (m + 1) * step;
            const double h = plus[i] - minus[i];  // the step actually taken
            const ElementEnergy12 ep = energy(unpack(plus), rest, bending);
            const ElementEnergy12 em = energy(unpack(minus), rest, bending);
            value_difference[m] = (ep.value - em.value) / h;
            gradient_difference[m] = (ep.gradient - em.gradient) / h;
        }
        gradient[i] = (4 * value_difference[0] - value_difference[1]) / 3;
        hessian.col(i) = (4 * gradient_difference[0] - gradient_difference[1]) / 3;
    }
    return {relative_error(gradient, exact.gradient), relative_error(hessian, exact.hessian)};
}

HingeRest rest_of(const Shape& s, double rest_angle)
{
    return {s.length, 0.5 * s.length * (s.h1 + s.h2), rest_angle};
}

/// The same hinge seen from its other triangle: (x1, x0, x3, x2).
Hinge relabelled(const Hinge& x) { return {x[1], x[0], x[3], x[2]}; }
Vec12 relabel(const Vec12& g)
{
    Vec12 r;
    r << g.segment<3>(3), g.segment<3>(0), g.segment<3>(9), g.segment<3>(6);
    return r;
}

} // namespace

TEST_CASE("bending: dihedral angle on hand-made hinges")
{
    const Vec3 x0(0, 0, 0), x1(1, 0, 0), x2(0.3, 1, 0);
    CHECK(dihedral_angle(x0, x1, x2, Vec3(0.6, -1, 0)) == 0.0);  // flat
    // n1 = +z. Folding x3 toward n1 is positive, away negative.
    CHECK(dihedral_angle(x0, x1, x2, Vec3(0.6, 0, 1)) == doctest::Approx(PI / 2).epsilon(1e-15));
    CHECK(dihedral_angle(x0, x1, x2, Vec3(0.6, 0, -1)) == doctest::Approx(-PI / 2).epsilon(1e-15));
    // Equivalently x2 on the side n2 points to: raising x2 of a flat hinge is positive.
    CHECK(dihedral_angle(x0, x1, Vec3(0.3, 0, 1), Vec3(0.6, -1, 0)) == doctest::Approx(PI / 2).epsilon(1e-15));
    CHECK(dihedral_angle(x0, x1, Vec3(0.3, 1, 1), Vec3(0.6, -1, 0)) == doctest::Approx(PI / 4).epsilon(1e-15));
    // Folded flat is +pi in both mirror images (atan2 would give -pi for -0.0).
    CHECK(dihedral_angle(x0, x1, x2, Vec3(0.6, 1, 0)) == PI);
    CHECK(dihedral_angle(x0, x1, Vec3(0.3, -1, 0), Vec3(0.6, -1, 0)) == PI);
    CHECK(dihedral_angle(Vec3(0, 0, -0.0), Vec3(1, 0, -0.0), Vec3(0.3, -1, -0.0), Vec3(0.6, -1, -0.0)) == PI);
    // Degenerate: x2 on the edge line, zero-length edge, coincident points.
    CHECK(dihedral_angle(x0, x1, Vec3(0.5, 0, 0), Vec3(0.6, 0, 1)) == 0.0);
    CHECK(dihedral_angle(x0, x0, x2, Vec3(0.6, 0, 1)) == 0.0);
    CHECK(dihedral_angle(x0, x0, x0, x0) == 0.0);

    Random random(7);
    for (int k = 0; k <= 200; ++k) {
        Shape s;
        s.theta = -PI + 2 * PI * k / 200.0;  // ends at +pi
        s.length = random.uniform(0.5, 2);
        s.t1 = random.uniform(-0.5, 1.5);
        s.t2 = random.uniform(-0.5, 1.5);
        s.h1 = random.uniform(0.2, 2);
        s.h2 = random.uniform(0.2, 2);
        const Hinge x = moved(random_motion(random, 1), make_hinge(s));
        const double theta = angle(x);
        CAPTURE(k);
        CAPTURE(s.theta);
        CAPTURE(theta);
        CHECK(theta > -PI);
        CHECK(theta <= PI);
        if (k > 0 && k < 200) CHECK(std::abs(theta - s.theta) < ANGLE_TOLERANCE);
        else CHECK(std::abs(std::abs(theta) - PI) < ANGLE_TOLERANCE);  // at the wrap either sign is fine
        if (k > 0 && k < 200) {
            CHECK(std::abs(angle(relabelled(x)) - theta) < ANGLE_TOLERANCE);
            const Hinge mirrored{-x[0], -x[1], -x[2], -x[3]};  // a point reflection, det = -1
            CHECK(std::abs(angle(mirrored) + theta) < ANGLE_TOLERANCE);
        }
    }
}

TEST_CASE("bending: regression: thin wings keep an accurate angle after a rigid motion")
{
    // The sine was once |e| n1 . (x3 - x0): rounding tilts n1 off the edge, and
    // the along-edge part of x3 - x0 turned that into a 1e-8 rad error for two
    // wings of aspect 1e-5 (FD errors of 1e-4). n2 x n1 keeps it near 1e-16 L / h.
    Shape s;
    s.t1 = s.t2 = 0.5;
    s.h1 = s.h2 = 1e-5;
    s.theta = -2;
    const double tolerance = 1e-10;  // rad; 1e-16 L / h = 1e-11, times a margin of 10
    Random random(17);
    for (int k = 0; k < 50; ++k) {
        const Hinge x = moved(random_motion(random, 1), make_hinge(s));
        CAPTURE(k);
        CHECK(std::abs(angle(x) - s.theta) < tolerance);
    }
}

TEST_CASE("bending: energy value is Discrete Shells' formula")
{
    // 90 degree fold, rest edge 2, rest areas 3: E = k 3 |e|^2 / A theta^2.
    const Hinge x{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.3, 1, 0), Vec3(0.6, 0, 1)};
    const double bending = 5e-6;
    const ElementEnergy12 e = energy(x, HingeRest{2, 3, 0}, bending);
    CHECK(e.value == doctest::Approx(bending * 3 * 4 / 3 * (PI / 2) * (PI / 2)).epsilon(1e-14));
    const ElementEnergy12 creased = energy(x, HingeRest{2, 3, 0.25}, bending);
    CHECK(creased.value == doctest::Approx(bending * 4 * (PI / 2 - 0.25) * (PI / 2 - 0.25)).epsilon(1e-14));
    CHECK_THROWS_AS(energy(x, HingeRest{2, 0, 0}, bending), Error);
    CHECK_THROWS_AS(energy(x, HingeRest{2, -1, 0}, bending), Error);
}

TEST_CASE("bending: zero energy and gradient at rest")
{
    const double bending = 1e-3;
    // Flat hinge in its own frame, rest angle 0: exactly zero.
    const Shape flat;
    const Hinge x = make_hinge(flat);
    const ElementEnergy12 e = energy(x, rest_of(flat, 0), bending);
    CHECK(e.value == 0.0);
    CHECK(e.gradient == Vec12::Zero());
    CHECK(fd_errors(x, rest_of(flat, 1e-3), bending).hessian < FD_TOLERANCE);

    Random random(11);
    for (int k = 0; k < 50; ++k) {
        Shape s;
        s.theta = k == 0 ? 0.0 : random.uniform(-3, 3);
        s.t1 = random.uniform(-0.5, 1.5);
        s.t2 = random.uniform(-0.5, 1.5);
        const Hinge y = moved(random_motion(random, 1), make_hinge(s));
        CAPTURE(k);
        CAPTURE(s.theta);
        // At the hinge's own computed angle: exactly zero.
        const ElementEnergy12 at_rest = energy(y, rest_of(s, angle(y)), bending);
        CHECK(at_rest.value == 0.0);
        CHECK(at_rest.gradient == Vec12::Zero());
        // At the angle it was built with: zero up to rounding of the angle.
        const ElementEnergy12 near = energy(y, rest_of(s, s.theta), bending);
        // At rest the Hessian is 2 k grad theta grad theta^T: rank one, PSD.
        const double k_hinge = bending * 3 * s.length * s.length / rest_of(s, 0).area_sum;
        const double grad_theta = std::sqrt(near.hessian.trace() / (2 * k_hinge));
        CHECK(near.value <= k_hinge * ANGLE_TOLERANCE * ANGLE_TOLERANCE);
        CHECK(near.gradient.norm() <= 2 * k_hinge * ANGLE_TOLERANCE * grad_theta);
        const Eigen::SelfAdjointEigenSolver<Mat12> eig(at_rest.hessian);
        CHECK(eig.eigenvalues().minCoeff() >= -ROUNDOFF * eig.eigenvalues().maxCoeff());
        CHECK(eig.eigenvalues()(10) <= ROUNDOFF * eig.eigenvalues().maxCoeff());  // rank one
        for (const HessianProjection projection : {EIGEN, REDUCED, PER_TERM}) {
            CAPTURE(to_string(projection));
            const ElementEnergy12 projected = energy(y, rest_of(s, angle(y)), bending, projection);
            CHECK(relative_error(projected.hessian, at_rest.hessian) < ROUNDOFF);
        }
    }
}

TEST_CASE("bending: gradient and Hessian match central differences on random hinges")
{
    Random random(2003);
    test::WorstErrors worst;
    // Hinges built at a known angle, moved rigidly.
    for (int k = 0; k < 200; ++k) {
        Shape s;
        s.length = random.uniform(0.5, 2);
        s.t1 = random.uniform(-0.5, 1.5);
        s.t2 = random.uniform(-0.5, 1.5);
        s.h1 = random.uniform(0.2, 1.5) * s.length;
        s.h2 = random.uniform(0.2, 1.5) * s.length;
        s.theta = random.uniform(-3.1, 3.1);
        const HingeRest rest{s.length * random.uniform(0.8, 1.2), s.length * (s.h1 + s.h2) * random.uniform(0.4, 0.6),
                             random.uniform(-3, 3)};
        const double bending = random.uniform(1e-6, 1e-3);
        const Hinge x = moved(random_motion(random, 1), make_hinge(s));
        const FdErrors err = fd_errors(x, rest, bending);
        CAPTURE(k);
        CAPTURE(s.theta);
        CAPTURE(rest.rest_angle);
        CAPTURE(err.gradient);
        CAPTURE(err.hessian);
        worst.check(err.gradient, err.hessian, FD_TOLERANCE);
    }
    // Four independent random points (re-drawn when degenerate-ish or near the wrap).
    for (int k = 0; k < 200; ++k) {
        Hinge x;
        do
            for (Vec3& p : x) p = random.vec3(-1, 1);
        while (length_scale(x) < 0.05 || PI - std::abs(angle(x)) < 0.05);
        const HingeRest rest{random.uniform(0.5, 2), random.uniform(0.5, 2), random.uniform(-3, 3)};
        const FdErrors err = fd_errors(x, rest, 1.0);
        CAPTURE(k);
        CAPTURE(angle(x));
        CAPTURE(err.gradient);
        CAPTURE(err.hessian);
        worst.check(err.gradient, err.hessian, FD_TOLERANCE);
    }
    MESSAGE("worst relative FD error: gradient " << worst.gradient << ", Hessian " << worst.hessian);
}

TEST_CASE("bending: gradient and Hessian match central differences near degenerate hinges")
{
    struct Case {
        std::string name;
        Shape shape;
        double rest_angle;
    };
    std::vector<Case> cases;
    const Shape base;
    for (double rest : {0.0, 0.5, -2.5}) {
        for (double theta : {1e-3, 1e-6, -1e-9}) {
            Shape s = base;
            s.theta = theta;
            cases.push_back({"nearly flat", s, rest});
        }
        for (double margin : {1e-2, 1e-4, 1e-6}) {
            for (double sign : {1.0, -1.0}) {
                Shape s = base;
                s.theta = sign * (PI - margin);
                cases.push_back({"nearly folded over", s, rest});
            }
        }
    }
    for (double rest : {0.3, -1.0}) {
        for (double aspect : {1e-4, 1e-5}) {
            for (double t : {0.5, -0.3, 1.3, aspect}) {
                Shape s = base;
                s.theta = 0.7;
                s.t1 = t;
                s.h1 = aspect;
                cases.push_back({"thin wing 1", s, rest});
                s.theta = -2.0;
                s.t2 = 1 - t;
                s.h2 = aspect;
                cases.push_back({"both wings thin", s, rest});
                s.theta = 1e-3;
                cases.push_back({"both wings thin, nearly flat", s, rest});
            }
        }
        for (double len : {1e-2, 1e-4}) {
            Shape s = base;
            s.length = len;
            s.theta = 1.1;
            cases.push_back({"short edge", s, rest});
            s.theta = PI - 1e-4;
            cases.push_back({"short edge, nearly folded over", s, rest});
            s.t1 = -30;
            s.t2 = 40;
            s.theta = -0.4;
            cases.push_back({"short edge, far opposite vertices", s, rest});
        }
    }
    Random random(42);
    test::WorstErrors worst;
    for (const Case& c : cases) {
        for (int rep = 0; rep < 4; ++rep) {
            const Motion motion = rep == 0 ? Motion{} : random_motion(random, 1);
            const Hinge x = moved(motion, make_hinge(c.shape));
            const HingeRest rest = rest_of(c.shape, c.rest_angle);
            const FdErrors err = fd_errors(x, rest, 1e-4);
            CAPTURE(c.name);
            CAPTURE(c.shape.theta);
            CAPTURE(c.shape.length);
            CAPTURE(c.shape.t1);
            CAPTURE(c.shape.h1);
            CAPTURE(c.shape.t2);
            CAPTURE(c.shape.h2);
            CAPTURE(c.rest_angle);
            CAPTURE(rep);
            CAPTURE(err.gradient);
            CAPTURE(err.hessian);
            worst.check(err.gradient, err.hessian, FD_TOLERANCE);
        }
    }
    MESSAGE(cases.size() << " cases x 4 poses; worst relative FD error: gradient " << worst.gradient << ", Hessian "
                         << worst.hessian);
}

TEST_CASE("bending: invariant under rigid motions and relabelling")
{
    Random random(5);
    for (int k = 0; k < 100; ++k) {
        Hinge x;
        do
            for (Vec3& p : x) p = random.vec3(-1, 1);
        while (length_scale(x) < 0.05);
        const HingeRest rest{1.0, 1.0, random.uniform(-3, 3)};
        const ElementEnergy12 e = energy(x, rest, 1.0);
        const Motion m = random_motion(random, 10);
        const ElementEnergy12 em = energy(moved(m, x), rest, 1.0);
        // E is invariant; the gradient turns with R, the Hessian blocks with R . R^T.
        Mat12 big = Mat12::Zero();
        for (int i = 0; i < 4; ++i) big.block<3, 3>(3 * i, 3 * i) = m.rotation;
        CAPTURE(k);
        CAPTURE(angle(x));
        CHECK(std::abs(em.value - e.value) <= ROUNDOFF * e.value);
        CHECK(relative_error(em.gradient, big * e.gradient) < ROUNDOFF);
        CHECK(relative_error(em.hessian, big * e.hessian * big.transpose()) < ROUNDOFF);
        // Seen from the other triangle the hinge has the same angle and energy.
        const ElementEnergy12 er = energy(relabelled(x), rest, 1.0);
        CHECK(std::abs(er.value - e.value) <= ROUNDOFF * e.value);
        CHECK(relative_error(relabel(er.gradient), e.gradient) < ROUNDOFF);
        // Mirrored hinge, mirrored crease: same energy.
        const Hinge mirrored{-x[0], -x[1], -x[2], -x[3]};
        const ElementEnergy12 mirror = energy(mirrored, HingeRest{1.0, 1.0, -rest.rest_angle}, 1.0);
        CHECK(std::abs(mirror.value - e.value) <= ROUNDOFF * e.value);
        CHECK(relative_error(mirror.gradient, -e.gradient) < ROUNDOFF);
        CHECK(relative_error(mirror.hessian, e.hessian) < ROUNDOFF);
        CHECK(relative_error(e.hessian.transpose(), e.hessian) < ROUNDOFF);  // symmetric
    }
}

TEST_CASE("bending: the EIGEN Hessian is PSD")
{
    Random random(3);
    int indefinite = 0;
    for (int k = 0; k < 200; ++k) {
        Hinge x;
        do
            for (Vec3& p : x) p = random.vec3(-1, 1);
        while (length_scale(x) < 0.05);
        const HingeRest rest{1.0, 1.0, random.uniform(-3, 3)};
        const ElementEnergy12 raw = energy(x, rest, 1.0, NONE);
        const ElementEnergy12 psd = energy(x, rest, 1.0, EIGEN);
        CAPTURE(k);
        CHECK(psd.value == raw.value);
        CHECK(psd.gradient == raw.gradient);
        const Eigen::SelfAdjointEigenSolver<Mat12> raw_eig(raw.hessian);
        const double scale = raw_eig.eigenvalues().cwiseAbs().maxCoeff();
        if (raw_eig.eigenvalues().minCoeff() < -ROUNDOFF * scale) ++indefinite;
        const Eigen::SelfAdjointEigenSolver<Mat12> psd_eig(psd.hessian);
        CHECK(psd_eig.eigenvalues().minCoeff() >= -ROUNDOFF * scale);
        CHECK(relative_error(psd.hessian.transpose(), psd.hessian) < ROUNDOFF);
        // Only the negative part is removed: psd - raw is PSD and the positive
        // eigenvalues are kept.
        const Eigen::SelfAdjointEigenSolver<Mat12> added(psd.hessian - raw.hessian);
        CHECK(added.eigenvalues().minCoeff() >= -ROUNDOFF * scale);
        CHECK(std::abs(psd_eig.eigenvalues().maxCoeff() - raw_eig.eigenvalues().maxCoeff()) <= ROUNDOFF * scale);
    }
    // The projection was exercised: away from rest the Hessian is indefinite.
    CHECK(indefinite > 100);
}

TEST_CASE("bending: degenerate hinges give a zero element, never NaN")
{
    const Vec3 x0(0, 0, 0), x1(1, 0, 0), x2(0.3, 1, 0), x3(0.6, 0, 1);
    const HingeRest rest{1, 1, 0.4};
    auto is_zero = [](const ElementEnergy12& e) {
        return e.value == 0.0 && e.gradient == Vec12::Zero() && e.hessian == Mat12::Zero();
    };
    for (const HessianProjection psd : ALL_PROJECTIONS) {
        CAPTURE(to_string(psd));
        CHECK(is_zero(bending_energy(x0, x1, Vec3(0.5, 0, 0), x3, rest, 1, psd)));   // x2 on the edge line
        CHECK(is_zero(bending_energy(x0, x1, x2, Vec3(2, 0, 0), rest, 1, psd)));     // x3 on the edge line
        CHECK(is_zero(bending_energy(x0, x0, x2, x3, rest, 1, psd)));                // zero-length edge
        CHECK(is_zero(bending_energy(x0, x1, x0, x3, rest, 1, psd)));                // x2 = x0
        CHECK(is_zero(bending_energy(x0, x0, x0, x0, rest, 1, psd)));                // a point
        // Height below HINGE_DEGENERATE_ASPECT of the longest edge: degenerate.
        const double below = 0.5 * HINGE_DEGENERATE_ASPECT;
        CHECK(is_zero(bending_energy(x0, x1, Vec3(0.3, below, 0), x3, rest, 1, psd)));
        CHECK(dihedral_angle(x0, x1, Vec3(0.3, below, 0), x3) == 0.0);
        // Just above it: a real, finite (if huge) element.
        const double above = 2 * HINGE_DEGENERATE_ASPECT;
        const ElementEnergy12 e = bending_energy(x0, x1, Vec3(0.3, above, 0), x3, rest, 1, psd);
        CHECK(!is_zero(e));
        CHECK(std::isfinite(e.value));
        CHECK(e.gradient.allFinite());
        CHECK(e.hessian.allFinite());
    }
}

TEST_CASE("bending: bending_energy_value gives the same bits as bending_energy")
{
    Random random(29);
    for (int k = 0; k < 200; ++k) {
        Hinge x;
        for (Vec3& p : x) p = random.vec3(-1, 1);
        const HingeRest rest{random.uniform(0.5, 2), random.uniform(0.5, 2), random.uniform(-3, 3)};
        CAPTURE(k);
        for (const HessianProjection projection : ALL_PROJECTIONS) {
            CAPTURE(to_string(projection));
            const ElementEnergy12 e = bending_energy(x[0], x[1], x[2], x[3], rest, 0.7, projection);
            CHECK(bending_energy_value(x[0], x[1], x[2], x[3], rest, 0.7) == e.value);
            CHECK(e.gradient == bending_energy(x[0], x[1], x[2], x[3], rest, 0.7, NONE).gradient);
        }
    }
    // Degenerate: zero, like the full element.
    const Vec3 o(0, 0, 0), e(1, 0, 0);
    CHECK(bending_energy_value(o, e, Vec3(0.5, 0, 0), Vec3(0, 0, 1), HingeRest{1, 1, 0.4}, 1) == 0.0);
    CHECK_THROWS_AS(bending_energy_value(o, e, Vec3(0, 1, 0), Vec3(0, 0, 1), HingeRest{1, 0, 0}, 1), Error);
}

namespace {

/// grad theta by central differences of dihedral_angle, Richardson-extrapolated
/// like fd_errors (steps h and 2h), the step a fraction of the hinge's
/// smallest length and far from the wrap at +-pi.
Vec12 angle_gradient_fd(const Hinge& x)
{
    const double theta = angle(x);
    const double step = std::min(FD_STEP * length_scale(x), FD_WRAP_FRACTION * (PI - std::abs(theta)) * length_scale(x));
    const Vec12 X = pack(x);
    Vec12 g;
    for (int i = 0; i < 12; ++i) {
        double difference[2];
        for (int m = 0; m < 2; ++m) {
            Vec12 plus = X, minus = X;
            plus[i] += (m + 1) * step;
            minus[i] -= (m + 1) * step;
            difference[m] = (angle(unpack(plus)) - angle(unpack(minus))) / (plus[i] - minus[i]);
        }
        g[i] = (4 * difference[0] - difference[1]) / 3;
    }
    return g;
}

} // namespace

TEST_CASE("bending: the REDUCED and PER_TERM (Gauss-Newton) Hessian is 2 k grad theta grad theta^T, grad theta by central differences")
{
    Random random(2013);
    test::WorstErrors worst;
    int cases = 0;
    auto check = [&](const Hinge& x, const HingeRest& rest, double bending) {
        const ElementEnergy12 analytic = energy(x, rest, bending, REDUCED);
        CHECK(analytic.hessian == energy(x, rest, bending, PER_TERM).hessian);
        const double k = bending * 3 * rest.edge_length * rest.edge_length / rest.area_sum;
        const Vec12 g = angle_gradient_fd(x);
        const Mat12 expected = 2 * k * g * g.transpose();
        const double error = relative_error(analytic.hessian, expected);
        CAPTURE(error);
        worst.check(0.0, error, FD_TOLERANCE);
        CHECK(analytic.hessian == analytic.hessian.transpose());  // exactly symmetric
        // PSD and rank one.
        const Eigen::SelfAdjointEigenSolver<Mat12> eig(analytic.hessian);
        const double top = eig.eigenvalues().maxCoeff();
        CHECK(eig.eigenvalues().minCoeff() >= -ROUNDOFF * top);
        CHECK(eig.eigenvalues()(10) <= ROUNDOFF * top);
        ++cases;
    };
    for (int k = 0; k < 200; ++k) {
        Hinge x;
        do
            for (Vec3& p : x) p = random.vec3(-1, 1);
        while (length_scale(x) < 0.05 || PI - std::abs(angle(x)) < 0.05);
        const HingeRest rest{random.uniform(0.5, 2), random.uniform(0.5, 2), random.uniform(-3, 3)};
        CAPTURE(k);
        CAPTURE(angle(x));
        check(x, rest, random.uniform(1e-6, 1));
    }
    // Thin wings and short edges (the cases of the near-degenerate FD test).
    for (double aspect : {1e-2, 1e-4}) {
        for (double len : {1.0, 1e-2}) {
            Shape s;
            s.length = len;
            s.h1 = aspect;
            s.theta = 0.7;
            CAPTURE(aspect);
            CAPTURE(len);
            check(moved(random_motion(random, 1), make_hinge(s)), rest_of(s, -0.4), 1e-4);
        }
    }
    MESSAGE(cases << " hinges; worst relative FD error of the Gauss-Newton Hessian: " << worst.hessian);
}

TEST_CASE("bending: the Gauss-Newton Hessian is the exact one without its curvature term (theta - rest) hess theta")
{
    // E = k (theta - rest)^2: exact - Gauss-Newton = 2 k (theta - rest) hess theta,
    // so for two rest angles r1, r2 the differences scale as (theta - r1) : (theta - r2).
    Random random(31);
    for (int k = 0; k < 100; ++k) {
        Hinge x;
        do
            for (Vec3& p : x) p = random.vec3(-1, 1);
        while (length_scale(x) < 0.05);
        const double theta = angle(x);
        const HingeRest r1{1.0, 1.0, theta - 0.5}, r2{1.0, 1.0, theta + 1.5};
        const Mat12 d1 = energy(x, r1, 1.0, NONE).hessian - energy(x, r1, 1.0, REDUCED).hessian;
        const Mat12 d2 = energy(x, r2, 1.0, NONE).hessian - energy(x, r2, 1.0, REDUCED).hessian;
        CAPTURE(k);
        CHECK(relative_error(Mat12(-1.5 * d1), Mat12(0.5 * d2)) < ROUNDOFF);
        // At the rest angle the two are equal.
        const HingeRest at{1.0, 1.0, theta};
        CHECK(relative_error(energy(x, at, 1.0, REDUCED).hessian, energy(x, at, 1.0, NONE).hessian) < ROUNDOFF);
    }
}

TEST_CASE("bending: a hinge with a sliver rest wing is scaled so that its Hessian stays bounded as the wing vanishes")
{
    // hinge_stiffness_scale: 1 down to HINGE_THIN_ASPECT, then the aspect's
    // square, continuous at the threshold.
    CHECK(hinge_stiffness_scale(0.5, 0.5, 1.0) == 1.0);
    CHECK(hinge_stiffness_scale(0.5 * HINGE_THIN_ASPECT, 0.5, 1.0) == 1.0);
    CHECK(hinge_stiffness_scale(0.5 * HINGE_THIN_ASPECT * (1 - 1e-12), 0.5, 1.0) == doctest::Approx(1.0));
    CHECK(hinge_stiffness_scale(0.5, 0.05 * HINGE_THIN_ASPECT, 1.0) == doctest::Approx(0.01));
    CHECK(hinge_stiffness_scale(0.5, 0.5, 0.0) == 1.0);
    CHECK(hinge_stiffness_scale(0.0, 0.5, 1.0) > 0.0);

    // A unit hinge whose wing 1 has its far vertex at height a over the
    // edge, rest and world alike, bent by 0.1 rad at wing 2. Unscaled, the
    // Gauss-Newton Hessian grows like 1 / a^2 (the angle's gradient at x2 is
    // the normal over the height): 1e12 times from a = 1e-3 to 1e-9, which
    // is what broke the factorization of sliver meshes. Scaled, it stays
    // within a small factor of its value at the threshold.
    const auto hessian_norm = [](double a) {
        const Vec3 x0(0, 0, 0), x1(1, 0, 0), x2(0.5, a, 0), x3(0.5, -std::cos(0.1), std::sin(0.1));
        const double area0 = 0.5 * a, area1 = 0.5;
        const HingeRest rest{1.0, area0 + area1, 0.0, hinge_stiffness_scale(area0, area1, 1.0)};
        return bending_energy(x0, x1, x2, x3, rest, 1.0, HessianProjection::REDUCED).hessian.norm();
    };
    const double at_threshold = hessian_norm(HINGE_THIN_ASPECT);
    for (double a : {1e-4, 1e-6, 1e-9}) {
        CAPTURE(a);
        const double norm = hessian_norm(a);
        CHECK(norm <= 2 * at_threshold);
        CHECK(norm >= 0.5 * at_threshold);
    }
}
