#include "geometry/ccd.hpp"
#include "geometry/error.hpp"
#include "geometry/random.hpp"
#include "tests/support.hpp"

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
    // a segment and the search spends its budget (still a hit): keep the
    // budget small here to keep the test quick.
    CcdOptions options;
    options.max_boxes = 20'000;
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
        ++cases;
    }
    CHECK(cases == 2000);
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
