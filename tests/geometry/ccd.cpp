#include "geometry/ccd.hpp"
#include "geometry/distance.hpp"
#include "geometry/error.hpp"
#include "geometry/random.hpp"
#include "tests/support.hpp"

#include <cmath>

using namespace finesse;

namespace {

CcdResult vf(const Vec3& p0, const Vec3& p1, const Vec3& a0, const Vec3& b0, const Vec3& c0, const Vec3& a1,
             const Vec3& b1, const Vec3& c1, double eta = 0)
{
    CcdOptions o;
    o.eta = eta;
    return vertex_face_ccd(p0, a0, b0, c0, p1, a1, b1, c1, o);
}

/// A vertex moving from p0 to p1 against a static triangle.
CcdResult vf_static(const Vec3& p0, const Vec3& p1, double eta = 0)
{
    const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
    return vf(p0, p1, a, b, c, a, b, c, eta);
}

CcdResult ee(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1, const Vec3& a0e, const Vec3& a1e,
             const Vec3& b0e, const Vec3& b1e, double eta = 0)
{
    CcdOptions o;
    o.eta = eta;
    return edge_edge_ccd(a0, a1, b0, b1, a0e, a1e, b0e, b1e, o);
}

} // namespace

TEST_CASE("ccd vertex-face: head-on, miss, grazing, touching at the ends")
{
    const CcdResult head_on = vf_static({0.25, 0.25, 1}, {0.25, 0.25, -1});
    CHECK(head_on.hit);
    CHECK(head_on.toi <= 0.5);
    CHECK(head_on.toi > 0.5 - 1e-5);
    CHECK_FALSE(vf_static({2, 2, 1}, {2, 2, -1}).hit);       // passes beside
    CHECK_FALSE(vf_static({0.25, 0.25, 1}, {0.25, 0.25, 0.1}).hit);  // stops short
    CHECK(vf_static({0.5, 0, 1}, {0.5, 0, -1}).hit);        // through an edge
    CHECK(vf_static({1, 0, 1}, {1, 0, -1}).hit);            // through a vertex
    CHECK(vf_static({0.3, 0.3, 0}, {0.3, 0.3, 1}).hit);     // touching at t = 0
    CHECK(vf_static({0.3, 0.3, 0}, {0.3, 0.3, 1}).toi == 0.0);
    CHECK(vf_static({0.3, 0.3, 1}, {0.3, 0.3, 0}).hit);     // touching at t = 1
    CHECK(vf_static({-1, 0.2, 0}, {2, 0.2, 0}).hit);        // coplanar, sliding across
    CHECK_FALSE(vf_static({-1, 2, 0}, {2, 2, 0}).hit);      // coplanar, beside
    CHECK(vf_static({0.2, 0.2, 0}, {0.2, 0.2, 0}).hit);     // zero motion, in contact
    CHECK_FALSE(vf_static({0.2, 0.2, 0.1}, {0.2, 0.2, 0.1}).hit);  // zero motion, apart
}

TEST_CASE("ccd vertex-face: minimum separation eta")
{
    // Stops 0.01 above the triangle: a hit only when eta > 0.01.
    CHECK_FALSE(vf_static({0.25, 0.25, 1}, {0.25, 0.25, 0.01}, 0.005).hit);
    const CcdResult near = vf_static({0.25, 0.25, 1}, {0.25, 0.25, 0.01}, 0.02);
    CHECK(near.hit);
    CHECK(near.toi < 1.0);
    // Passing 0.01 beside an edge, outside the triangle.
    CHECK(vf_static({0.5, -0.01, 1}, {0.5, -0.01, -1}, 0.02).hit);
    CHECK_FALSE(vf_static({0.5, -0.05, 1}, {0.5, -0.05, -1}, 0.02).hit);
}

TEST_CASE("ccd vertex-face: a moving, degenerate triangle")
{
    // The triangle moves onto a still vertex.
    CHECK(vf({0.2, 0.2, 0}, {0.2, 0.2, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {0, 0, -1}, {1, 0, -1}, {0, 1, -1}).hit);
    // A collinear (zero-area) triangle: the vertex crosses its segment.
    CHECK(vf({0.5, 1, 0}, {0.5, -1, 0}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0}).hit);
    CHECK_FALSE(vf({0.5, 1, 1}, {0.5, -1, 1}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0}).hit);
}

TEST_CASE("ccd edge-edge: crossing, parallel, collinear, touching, still")
{
    // Edge b sweeps down through edge a (crossing in projection).
    CHECK(ee({-1, 0, 0}, {1, 0, 0}, {0, -1, 1}, {0, 1, 1}, {-1, 0, 0}, {1, 0, 0}, {0, -1, -1}, {0, 1, -1}).hit);
    CHECK_FALSE(ee({-1, 0, 0}, {1, 0, 0}, {2, -1, 1}, {2, 1, 1}, {-1, 0, 0}, {1, 0, 0}, {2, -1, -1}, {2, 1, -1}).hit);
    // Parallel edges moving into each other, and past each other without touching.
    CHECK(ee({0, 0, 0}, {1, 0, 0}, {0.5, 0, 1}, {1.5, 0, 1}, {0, 0, 0}, {1, 0, 0}, {0.5, 0, -1}, {1.5, 0, -1}).hit);
    CHECK_FALSE(ee({0, 0, 0}, {1, 0, 0}, {2, 0, 1}, {3, 0, 1}, {0, 0, 0}, {1, 0, 0}, {2, 0, -1}, {3, 0, -1}).hit);
    // Collinear edges sliding into overlap.
    CHECK(ee({0, 0, 0}, {1, 0, 0}, {3, 0, 0}, {4, 0, 0}, {0, 0, 0}, {1, 0, 0}, {0.5, 0, 0}, {1.5, 0, 0}).hit);
    // Touching at t = 0, and no motion at all.
    CHECK(ee({0, 0, 0}, {1, 0, 0}, {0.5, -1, 0}, {0.5, 1, 0}, {0, 0, 0}, {1, 0, 0}, {0.5, -1, 1}, {0.5, 1, 1}).toi == 0.0);
    CHECK_FALSE(ee({0, 0, 0}, {1, 0, 0}, {0, 0, 1}, {1, 0, 1}, {0, 0, 0}, {1, 0, 0}, {0, 0, 1}, {1, 0, 1}).hit);
    // eta: passing 0.01 apart.
    CHECK(ee({-1, 0, 0}, {1, 0, 0}, {0, 0.01, -1}, {0, 0.01, 1}, {-1, 0, 0}, {1, 0, 0}, {0, 0.01, -1}, {0, 0.01, 1}, 0.02).hit);
    CHECK_FALSE(ee({-1, 0, 0}, {1, 0, 0}, {0, 0.01, -1}, {0, 0.01, 1}, {-1, 0, 0}, {1, 0, 0}, {0, 0.01, -1}, {0, 0.01, 1}, 0.005).hit);
}

TEST_CASE("ccd: no false negatives on constructed contacts (random, near-degenerate)")
{
    // Build trajectories that certainly touch: pick t*, the contact point's
    // parameters, and the configuration at t*; then choose the t0 and t1
    // positions so that the linear paths pass through it.
    Random random(5);
    int cases = 0;
    // Every seventh case makes the edges nearly collinear, so the contact is
    // nearly a segment. (The first search spent its budget on those; the
    // small budget kept the test quick and is kept as a bound.)
    CcdOptions options;
    options.max_boxes = 20'000;
    int exhausted = 0;
    for (int k = 0; k < 2000; ++k) {
        const double t_star = k % 10 == 0 ? (k % 20 == 0 ? 0.0 : 1.0) : random.uniform();
        const double scale = k % 3 == 0 ? 1e-3 : k % 3 == 1 ? 1.0 : 1e3;
        std::array<Vec3, 4> at_star;
        for (Vec3& p : at_star) p = scale * random.vec3(-1, 1);
        if (k % 7 == 0) at_star[3] = at_star[1] + 1e-9 * (at_star[2] - at_star[1]);  // nearly degenerate
        std::array<Vec3, 4> motion;
        for (Vec3& m : motion) m = scale * random.vec3(-1, 1);
        const double u = random.uniform(), v = random.uniform() * (1 - u);
        // Vertex-face: p(t*) = a + u (b - a) + v (c - a).
        at_star[0] = at_star[1] + u * (at_star[2] - at_star[1]) + v * (at_star[3] - at_star[1]);
        std::array<Vec3, 4> x0, x1;
        for (int i = 0; i < 4; ++i) {
            x0[i] = at_star[i] - t_star * motion[i];
            x1[i] = at_star[i] + (1 - t_star) * motion[i];
        }
        CAPTURE(k);
        const CcdResult r = vertex_face_ccd(x0[0], x0[1], x0[2], x0[3], x1[0], x1[1], x1[2], x1[3], options);
        CHECK(r.hit);
        CHECK(r.toi <= t_star + 1e-9);
        // Edge-edge: (a0, a1) and (b0, b1) meet at a0 + u (a1 - a0) = b0 + w (b1 - b0) at t*.
        std::array<Vec3, 4> e = at_star;
        const double w = 0.05 + 0.95 * random.uniform();
        const Vec3 meet = e[0] + u * (e[1] - e[0]);
        e[3] = e[2] + (meet - e[2]) / w;
        for (int i = 0; i < 4; ++i) {
            x0[i] = e[i] - t_star * motion[i];
            x1[i] = e[i] + (1 - t_star) * motion[i];
        }
        const CcdResult s = edge_edge_ccd(x0[0], x0[1], x0[2], x0[3], x1[0], x1[1], x1[2], x1[3], options);
        CHECK(s.hit);
        CHECK(s.toi <= t_star + 1e-9);
        exhausted += r.budget_exhausted + s.budget_exhausted;
        ++cases;
    }
    CHECK(cases == 2000);
    // Motions as large as the primitives tilt a triangle so much within a
    // slab that the search needs many elements; one of these 4000 searches
    // (k = 158, vertex-face) still spends the budget. The first search spent
    // it on 327.
    CHECK(exhausted <= 1);
}

TEST_CASE("ccd: bad input is an error, a spent budget a conservative hit")
{
    CcdOptions o;
    o.eta = -1;
    CHECK_THROWS_AS(vertex_face_ccd({}, {}, {}, {}, {}, {}, {}, {}, o), Error);
    o = {};
    o.max_boxes = 3;
    o.parameter_tolerance = 1e-12;
    const CcdResult r = vertex_face_ccd({0.5, 0.5, 1}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.5, 0.5, -1}, {0, 0, 0},
                                        {1, 0, 0}, {0, 1, 0}, o);
    CHECK(r.hit);
    CHECK(r.budget_exhausted);
}

TEST_CASE("ccd: the minimum separation is a Euclidean distance, not a per-coordinate one")
{
    // A vertex resting 1.2 eta from a triangle along the diagonal (1, 1, 1):
    // every coordinate of the gap is only 1.2 / sqrt(3) eta, which a
    // per-coordinate test would take for a contact at t = 0 every step.
    const double eta = 1e-3;
    const Vec3 n = Vec3(1, 1, 1).normalized();
    // A triangle in the plane through the origin with normal n.
    const Vec3 e1 = Vec3(1, -1, 0).normalized(), e2 = n.cross(e1);
    const Vec3 a = -0.1 * e1 - 0.1 * e2, b = 0.1 * e1 - 0.1 * e2, c = 0.1 * e2;
    CcdOptions o;
    o.eta = eta;
    for (const double d : {1.2, 1.05}) {
        CAPTURE(d);
        const Vec3 p = d * eta * n;
        CHECK(!vertex_face_ccd(p, a, b, c, p, a, b, c, o).hit);
        // Edge-edge: an edge through p along e1 over an edge through the
        // origin along e2, d eta apart along n.
        const Vec3 q0 = -0.05 * e2, q1 = 0.05 * e2;
        CHECK(!edge_edge_ccd(p - 0.05 * e1, p + 0.05 * e1, q0, q1, p - 0.05 * e1, p + 0.05 * e1, q0, q1, o).hit);
    }
    for (const double d : {0.9, 0.5}) {
        CAPTURE(d);
        const Vec3 p = d * eta * n;
        const CcdResult r = vertex_face_ccd(p, a, b, c, p, a, b, c, o);
        CHECK(r.hit);
        CHECK(r.toi == 0.0);
        const Vec3 q0 = -0.05 * e2, q1 = 0.05 * e2;
        CHECK(edge_edge_ccd(p - 0.05 * e1, p + 0.05 * e1, q0, q1, p - 0.05 * e1, p + 0.05 * e1, q0, q1, o).hit);
    }
}

// Reconstructed from the 9 edge-edge queries of the benchmark's sample set
// (erleben-cube-cliff-edges) that each spent the 1,000,000-box budget: two
// parallel edges overlapping along their whole length at t* = 0.1 / 0.35,
// edge a sliding in y through the still edge b. The contacts form a segment
// in (u, v) at t*; boxes split along u or v all shared one t_lo, and the
// earliest-t-first order refined all of them. Now: a few dozen elements.
TEST_CASE("ccd edge-edge: parallel edges meeting along a segment are found without spending the budget")
{
    const double t_star = 0.1 / 0.35;
    const auto found_at_t_star = [&](const CcdResult& r) {
        CHECK(r.hit);
        CHECK_FALSE(r.budget_exhausted);
        CHECK(r.boxes < 1000);
        CHECK(r.toi <= t_star);
        CHECK(r.toi > t_star - 1e-4);
    };
    // Along the diagonal of the xz plane, opposite directions (u + v = 1 at t*).
    found_at_t_star(
        ee({1, 0.6, 1}, {0, 0.6, 0}, {0, 0.5, 0}, {1, 0.5, 1}, {1, 0.25, 1}, {0, 0.25, 0}, {0, 0.5, 0}, {1, 0.5, 1}));
    // Along x, the same direction (u = v at t*).
    found_at_t_star(
        ee({1, 0.6, 1}, {0, 0.6, 1}, {1, 0.5, 1}, {0, 0.5, 1}, {1, 0.25, 1}, {0, 0.25, 1}, {1, 0.5, 1}, {0, 0.5, 1}));
}

TEST_CASE("ccd edge-edge: parallel edges sliding past each other 1e-3 apart are excluded")
{
    // As above with edge a 1e-3 above edge b in z: they never meet. (The
    // first search needed 19,369 boxes; the direction across both edges
    // separates the whole step at once.)
    const CcdResult r = ee({1, 0.6, 1.001}, {0, 0.6, 0.001}, {0, 0.5, 0}, {1, 0.5, 1}, {1, 0.25, 1.001}, {0, 0.25, 0.001},
                           {0, 0.5, 0}, {1, 0.5, 1});
    CHECK_FALSE(r.hit);
    CHECK(r.boxes < 100);
}

TEST_CASE("ccd vertex-face: a vertex crossing a zero-area triangle, contacts along a segment, without spending the budget")
{
    // The vertex-face analogue of the parallel edges: a collinear triangle
    // (0, 0.5, 0), (1, 0.5, 1), (2, 0.5, 2) and a vertex on its line at t* =
    // 0.1 / 0.35, where every (u, v) with u + 2 v = 0.3 touches. The first
    // search spent its 1,000,000 boxes here too.
    const double t_star = 0.1 / 0.35;
    const CcdResult r = vf({0.3, 0.6, 0.3}, {0.3, 0.25, 0.3}, {0, 0.5, 0}, {1, 0.5, 1}, {2, 0.5, 2}, {0, 0.5, 0},
                           {1, 0.5, 1}, {2, 0.5, 2});
    CHECK(r.hit);
    CHECK_FALSE(r.budget_exhausted);
    CHECK(r.boxes < 1000);
    CHECK(r.toi <= t_star);
    CHECK(r.toi > t_star - 1e-4);
}

namespace {

/// The distance between the primitives at time t (vertex-face: p, a, b, c;
/// edge-edge: a0, a1, b0, b1), each point moving linearly from x0 to x1.
double distance_at(bool vertex_face, const std::array<Vec3, 4>& x0, const std::array<Vec3, 4>& x1, double t)
{
    std::array<Vec3, 4> x;
    for (int i = 0; i < 4; ++i) x[i] = x0[i] + t * (x1[i] - x0[i]);
    return std::sqrt(vertex_face ? point_triangle_distance(x[0], x[1], x[2], x[3]).squared_distance
                                 : edge_edge_distance(x[0], x[1], x[2], x[3]).squared_distance);
}

/// The smallest distance over the step by dense sampling (SAMPLES + 1 evenly
/// spaced times, then a ternary search around the best), and its time.
std::pair<double, double> sampled_minimum(bool vertex_face, const std::array<Vec3, 4>& x0, const std::array<Vec3, 4>& x1)
{
    constexpr int SAMPLES = 2000;
    double best = std::numeric_limits<double>::infinity(), at = 0;
    for (int i = 0; i <= SAMPLES; ++i) {
        const double t = static_cast<double>(i) / SAMPLES, d = distance_at(vertex_face, x0, x1, t);
        if (d < best) best = d, at = t;
    }
    double lo = std::max(0.0, at - 1.0 / SAMPLES), hi = std::min(1.0, at + 1.0 / SAMPLES);
    for (int i = 0; i < 100; ++i) {
        const double a = lo + (hi - lo) / 3, b = hi - (hi - lo) / 3;
        if (distance_at(vertex_face, x0, x1, a) < distance_at(vertex_face, x0, x1, b))
            hi = b;
        else
            lo = a;
    }
    const double mid = 0.5 * (lo + hi), d = distance_at(vertex_face, x0, x1, mid);
    return d < best ? std::pair{d, mid} : std::pair{best, at};
}

} // namespace

TEST_CASE("ccd: an approach within eta found by dense sampling of the distance is never missed (random, near-degenerate)")
{
    // Oracle: pairs that pass near each other (0 to 10 eta apart) at a
    // random time, in near-degenerate configurations: parallel edges or a
    // zero-area triangle, motion within one plane, one primitive only
    // translating, and almost no motion. Whenever the sampled distance comes
    // below eta the CCD must report a hit no later than the sampled time.
    // The settings alternate between the defaults and collision handling's.
    Random random(17);
    int required = 0, excluded = 0;
    for (int k = 0; k < 1200; ++k) {
        const bool vertex_face = k % 2 == 0;
        const int kind = (k / 2) % 5;  // 0 general, 1 parallel / zero area, 2 planar, 3 translation, 4 still
        const double scale = k % 3 == 0 ? 1e-3 : k % 3 == 1 ? 1.0 : 1e3;
        const double eta = scale * std::pow(10.0, random.uniform(-4, -1));
        std::array<Vec3, 4> at_star, motion;
        for (Vec3& p : at_star) p = scale * random.vec3(-1, 1);
        for (Vec3& m : motion) m = scale * random.vec3(-1, 1);
        if (kind == 1 && vertex_face) at_star[3] = at_star[1] + random.uniform(-2, 2) * (at_star[2] - at_star[1]);  // c on line ab
        if (kind == 1 && !vertex_face) at_star[3] = at_star[2] + random.uniform(0.2, 2) * (at_star[1] - at_star[0]);  // b parallel to a
        if (kind == 2)
            for (int i = 0; i < 4; ++i) at_star[i].z() = 0, motion[i].z() = 0;
        if (kind == 3 && vertex_face) motion[2] = motion[3] = motion[1];  // the triangle translates
        if (kind == 3 && !vertex_face) motion[1] = motion[0], motion[3] = motion[2];  // both edges translate
        if (kind == 4)
            for (Vec3& m : motion) m *= 1e-9;
        // Place the contact at t*, offset by r eta in a random direction.
        const double t_star = random.uniform(), u = random.uniform(), v = random.uniform() * (1 - u);
        Vec3 offset = random.vec3(-1, 1);
        if (kind == 2) offset.z() = 0;
        offset = random.uniform(0, 10) * eta * offset.normalized();
        if (vertex_face) {
            at_star[0] = at_star[1] + u * (at_star[2] - at_star[1]) + v * (at_star[3] - at_star[1]) + offset;
        } else {
            // Shift edge b so that its point at parameter v sits at a's point at u, plus the offset.
            const Vec3 shift = at_star[0] + u * (at_star[1] - at_star[0]) + offset - (at_star[2] + v * (at_star[3] - at_star[2]));
            at_star[2] += shift;
            at_star[3] += shift;
        }
        std::array<Vec3, 4> x0, x1;
        for (int i = 0; i < 4; ++i) {
            x0[i] = at_star[i] - t_star * motion[i];
            x1[i] = at_star[i] + (1 - t_star) * motion[i];
        }
        CcdOptions options;
        options.eta = eta;
        if (k % 4 >= 2) {
            options.distance_tolerance = std::max(options.distance_tolerance, 0.01 * eta);
            options.max_boxes = 100'000;
        }
        const CcdResult r = vertex_face ? vertex_face_ccd(x0[0], x0[1], x0[2], x0[3], x1[0], x1[1], x1[2], x1[3], options)
                                        : edge_edge_ccd(x0[0], x0[1], x0[2], x0[3], x1[0], x1[1], x1[2], x1[3], options);
        const auto [closest, when] = sampled_minimum(vertex_face, x0, x1);
        CAPTURE(k);
        CAPTURE(kind);
        CAPTURE(closest / eta);
        CAPTURE(when);
        // A relative margin for the sampled distances' own rounding.
        if (closest < eta * (1 - 1e-9)) {
            ++required;
            CHECK(r.hit);
            CHECK(r.toi <= when);
        }
        excluded += !r.hit;
    }
    // Both outcomes occur, so the oracle is exercised on both sides.
    MESSAGE(required << " of 1200 pairs came within eta; " << excluded << " were reported free");
    CHECK(required > 300);
    CHECK(excluded > 100);
}
