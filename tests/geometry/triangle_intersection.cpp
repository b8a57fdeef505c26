#include "geometry/triangle_intersection.hpp"
#include "geometry/random.hpp"
#include "tests/rational.hpp"
#include "tests/support.hpp"

#include <gmpxx.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

using namespace finesse;

namespace {

using finesse::test::show;

std::string show(const std::array<Vec3, 3>& t) { return show(t[0]) + " " + show(t[1]) + " " + show(t[2]); }

// ---- An independent oracle in exact rational vector algebra ----------------
// Parametric and barycentric, no orientation predicates: a segment meets a
// triangle iff some t in [0, 1] puts p + t (q - p) in the triangle.

using test::Q3;
using test::rational;
bool is_zero(const Q3& a) { return sgn(a.x[0]) == 0 && sgn(a.x[1]) == 0 && sgn(a.x[2]) == 0; }

bool in_unit_interval(const mpq_class& t) { return sgn(t) >= 0 && t <= 1; }

/// Closed segments [p, q], [r, s] share a point.
bool oracle_segments(Q3 p, Q3 q, Q3 r, Q3 s)
{
    Q3 d1 = q - p, d2 = s - r;
    const Q3 n = cross(d1, d2);
    if (!is_zero(n)) {
        const Q3 w = r - p;
        if (sgn(dot(w, n)) != 0)
            return false;  // skew
        const mpq_class nn = dot(n, n);
        // p + t d1 = r + u d2  =>  t d1 x d2 = w x d2, u d1 x d2 = w x d1.
        return in_unit_interval(dot(cross(w, d2), n) / nn) && in_unit_interval(dot(cross(w, d1), n) / nn);
    }
    if (is_zero(d2)) {
        std::swap(p, r), std::swap(q, s), std::swap(d1, d2);
    }
    if (is_zero(d2))
        return is_zero(p - r);
    if (!is_zero(cross(p - r, d2)))
        return false;  // parallel, different lines
    const mpq_class dd = dot(d2, d2);
    const mpq_class tp = dot(p - r, d2) / dd, tq = dot(q - r, d2) / dd;
    return std::max(tp, tq) >= 0 && std::min(tp, tq) <= 1;
}

/// Barycentric weights (of b and c) of a point x in the plane of (a, b, c),
/// for normal n = (b - a) x (c - a) != 0.
std::pair<mpq_class, mpq_class> weights(const Q3& x, const Q3& a, const Q3& b, const Q3& c, const Q3& n)
{
    const mpq_class nn = dot(n, n);
    return {dot(cross(x - a, c - a), n) / nn, dot(cross(b - a, x - a), n) / nn};
}

bool oracle_segment_triangle(const Q3& p, const Q3& q, const Q3& a, const Q3& b, const Q3& c)
{
    const Q3 n = cross(b - a, c - a);
    if (is_zero(n))
        return oracle_segments(p, q, a, b) || oracle_segments(p, q, b, c) || oracle_segments(p, q, c, a);
    const mpq_class hp = dot(n, p - a), hq = dot(n, q - a);
    if (sgn(hp) * sgn(hq) > 0)
        return false;
    if (sgn(hp) != 0 || sgn(hq) != 0) {
        const mpq_class t = hp / (hp - hq);
        const auto [u, v] = weights(p + t * (q - p), a, b, c, n);
        return sgn(u) >= 0 && sgn(v) >= 0 && u + v <= 1;
    }
    // In the plane: the weights are affine in t; intersect the t-intervals
    // where each of the three is >= 0 with [0, 1].
    const auto [up, vp] = weights(p, a, b, c, n);
    const auto [uq, vq] = weights(q, a, b, c, n);
    const std::array<std::pair<mpq_class, mpq_class>, 3> f{
        {{up, uq}, {vp, vq}, {1 - up - vp, 1 - uq - vq}}};
    mpq_class lo = 0, hi = 1;
    for (const auto& [at0, at1] : f) {
        const mpq_class slope = at1 - at0;
        if (sgn(slope) == 0) {
            if (sgn(at0) < 0)
                return false;
        } else if (sgn(slope) > 0) {
            lo = std::max(lo, mpq_class(-at0 / slope));
        } else {
            hi = std::min(hi, mpq_class(-at0 / slope));
        }
    }
    return lo <= hi;
}

/// Closed triangles meet iff an edge of one meets the other.
bool oracle_triangles_meet(const std::array<Vec3, 3>& a, const std::array<Vec3, 3>& b)
{
    std::array<Q3, 3> qa, qb;
    for (int i = 0; i < 3; ++i) qa[i] = rational(a[i]), qb[i] = rational(b[i]);
    for (int i = 0; i < 3; ++i) {
        const int j = (i + 1) % 3;
        if (oracle_segment_triangle(qa[i], qa[j], qb[0], qb[1], qb[2]) ||
            oracle_segment_triangle(qb[i], qb[j], qa[0], qa[1], qa[2]))
            return true;
    }
    return false;
}

/// d in the cone spanned by independent u, v.
bool oracle_in_cone(const Q3& d, const Q3& u, const Q3& v)
{
    const Q3 n = cross(u, v);
    if (sgn(dot(d, n)) != 0)
        return false;
    const mpq_class nn = dot(n, n);
    return sgn(dot(cross(d, v), n)) >= 0 && sgn(dot(cross(u, d), n)) >= 0 && (sgn(nn) > 0);
}

/// Nondegenerate triangles (s, a1, a2), (s, b1, b2) meet beyond s iff their
/// corner cones at s share a nonzero direction: in a common plane, iff a
/// generator of one lies in the other; otherwise iff one of the two
/// directions of the planes' common line lies in both.
bool oracle_meet_beyond_vertex(const std::array<Vec3, 3>& a, const std::array<Vec3, 3>& b)
{
    const Q3 s = rational(a[0]);
    const Q3 u1 = rational(a[1]) - s, u2 = rational(a[2]) - s, v1 = rational(b[1]) - s, v2 = rational(b[2]) - s;
    const Q3 line = cross(cross(u1, u2), cross(v1, v2));
    if (is_zero(line))
        return oracle_in_cone(u1, v1, v2) || oracle_in_cone(u2, v1, v2) || oracle_in_cone(v1, u1, u2) ||
               oracle_in_cone(v2, u1, u2);
    const Q3 minus = mpq_class(-1) * line;
    return (oracle_in_cone(line, u1, u2) && oracle_in_cone(line, v1, v2)) ||
           (oracle_in_cone(minus, u1, u2) && oracle_in_cone(minus, v1, v2));
}

/// Nondegenerate (s1, s2, a), (s1, s2, b) overlap beyond the edge iff
/// coplanar with a and b on the same side of the edge.
bool oracle_meet_beyond_edge(const std::array<Vec3, 3>& a, const std::array<Vec3, 3>& b)
{
    const Q3 s1 = rational(a[0]), e = rational(a[1]) - s1;
    const Q3 na = cross(e, rational(a[2]) - s1), nb = cross(e, rational(b[2]) - s1);
    return is_zero(cross(na, nb)) && sgn(dot(na, nb)) > 0;
}

bool nondegenerate(const std::array<Vec3, 3>& t)
{
    return !is_zero(cross(rational(t[1]) - rational(t[0]), rational(t[2]) - rational(t[0])));
}

// ---- helpers ----------------------------------------------------------------

bool meet(const std::array<Vec3, 3>& a, const std::array<Vec3, 3>& b)
{
    return triangles_meet(a[0], a[1], a[2], b[0], b[1], b[2]);
}

constexpr std::array<std::array<int, 3>, 6> PERMUTATIONS{
    {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}}};

template <typename T>
std::array<T, 3> permuted(const std::array<T, 3>& t, const std::array<int, 3>& p)
{
    return {t[p[0]], t[p[1]], t[p[2]]};
}

/// triangles_meet equals the oracle, in every vertex order and both roles.
void check_meet(const std::array<Vec3, 3>& a, const std::array<Vec3, 3>& b)
{
    CAPTURE(show(a));
    CAPTURE(show(b));
    const bool expected = oracle_triangles_meet(a, b);
    REQUIRE(meet(a, b) == expected);
    CHECK(meet(b, a) == expected);
    for (const auto& p : PERMUTATIONS) {
        CHECK(meet(permuted(a, p), b) == expected);
        CHECK(meet(b, permuted(a, p)) == expected);
    }
    for (int i = 0; i < 3; ++i) {
        const Q3 p = rational(a[i]), q = rational(a[(i + 1) % 3]);
        CHECK(segment_meets_triangle(a[i], a[(i + 1) % 3], b[0], b[1], b[2]) ==
              oracle_segment_triangle(p, q, rational(b[0]), rational(b[1]), rational(b[2])));
        for (int j = 0; j < 3; ++j)
            CHECK(segments_meet(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]) ==
                  oracle_segments(p, q, rational(b[j]), rational(b[(j + 1) % 3])));
    }
}

/// mesh_triangles_intersect with every vertex order of both triangles and
/// both roles; returns the common answer (checking they agree).
bool mesh_intersect_all_orders(const std::array<int32_t, 3>& ia, const std::array<Vec3, 3>& a,
                               const std::array<int32_t, 3>& ib, const std::array<Vec3, 3>& b)
{
    CAPTURE(show(a));
    CAPTURE(show(b));
    const bool result = mesh_triangles_intersect(ia, a, ib, b);
    for (const auto& p : PERMUTATIONS)
        for (const auto& r : PERMUTATIONS) {
            CHECK(mesh_triangles_intersect(permuted(ia, p), permuted(a, p), permuted(ib, r), permuted(b, r)) == result);
            CHECK(mesh_triangles_intersect(permuted(ib, r), permuted(b, r), permuted(ia, p), permuted(a, p)) == result);
        }
    return result;
}

Vec3 nudge(const Vec3& v, int axis, double direction)
{
    Vec3 w = v;
    w[axis] = std::nextafter(w[axis], direction * INFINITY);
    return w;
}

using T3 = std::array<Vec3, 3>;

} // namespace

TEST_CASE("triangles_meet: hand-made cases")
{
    const T3 base{Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)};
    struct Case {
        const char* name;
        T3 other;
        bool expected;
    };
    const Case cases[] = {
        {"disjoint, above", {Vec3(0, 0, 1), Vec3(2, 0, 1), Vec3(0, 2, 1)}, false},
        {"disjoint, crossing the plane outside", {Vec3(3, 3, -1), Vec3(4, 3, 1), Vec3(3, 4, 1)}, false},
        {"crossing", {Vec3(0.5, 0.5, -1), Vec3(0.5, 0.5, 1), Vec3(3, 3, 0.5)}, true},
        {"touching at a vertex", {Vec3(2, 0, 0), Vec3(3, 0, 1), Vec3(3, 1, 1)}, true},
        {"vertex on the other's interior", {Vec3(0.5, 0.5, 0), Vec3(1, 1, 1), Vec3(0, 1, 1)}, true},
        {"vertex just above the interior", {Vec3(0.5, 0.5, 0x1p-60), Vec3(1, 1, 1), Vec3(0, 1, 1)}, false},
        {"edge on edge (crossing edges, different planes)", {Vec3(1, -1, 0), Vec3(1, 1, 0), Vec3(1, 0, 1)}, true},
        {"edge along edge, outside", {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(1, -1, 0)}, true},
        {"parallel edges apart", {Vec3(0, -0x1p-60, 0), Vec3(2, -0x1p-60, 0), Vec3(1, -1, 1)}, false},
        {"coplanar overlapping", {Vec3(1, 1, 0), Vec3(-1, 0.5, 0), Vec3(0.5, -1, 0)}, true},
        {"coplanar, one inside the other", {Vec3(0.1, 0.1, 0), Vec3(0.5, 0.1, 0), Vec3(0.1, 0.5, 0)}, true},
        {"coplanar disjoint", {Vec3(2, 2, 0), Vec3(3, 2, 0), Vec3(2, 3, 0)}, false},
        {"coplanar sharing an edge", {Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(2, 2, 0)}, true},
        {"degenerate (a segment) through the interior", {Vec3(0.5, 0.5, -1), Vec3(0.5, 0.5, 0), Vec3(0.5, 0.5, 1)}, true},
        {"degenerate (a point) on an edge", {Vec3(1, 0, 0), Vec3(1, 0, 0), Vec3(1, 0, 0)}, true},
        {"degenerate (a point) off", {Vec3(1, 1.5, 0), Vec3(1, 1.5, 0), Vec3(1, 1.5, 0)}, false},
    };
    for (const Case& c : cases) {
        CAPTURE(c.name);
        CHECK(oracle_triangles_meet(base, c.other) == c.expected);
        check_meet(base, c.other);
    }
}

TEST_CASE("triangles_meet: random triangles match the exact oracle")
{
    Random random(17);
    int meeting = 0;
    for (int i = 0; i < 2000; ++i) {
        const T3 a{random.vec3(-1, 1), random.vec3(-1, 1), random.vec3(-1, 1)};
        const T3 b{random.vec3(-1, 1), random.vec3(-1, 1), random.vec3(-1, 1)};
        CAPTURE(i);
        check_meet(a, b);
        meeting += meet(a, b);
    }
    // Both answers are well represented.
    CHECK(meeting > 200);
    CHECK(meeting < 1800);
}

TEST_CASE("triangles_meet: small integer coordinates (many exact degeneracies) match the oracle")
{
    Random random(19);
    const auto grid = [&] {
        return Vec3(std::floor(random.uniform(-2, 3)), std::floor(random.uniform(-2, 3)), std::floor(random.uniform(-2, 3)));
    };
    for (int i = 0; i < 3000; ++i) {
        T3 a{grid(), grid(), grid()}, b{grid(), grid(), grid()};
        if (i % 4 == 0)  // flatten both onto z = 0: coplanar cases
            for (Vec3* v : {&a[0], &a[1], &a[2], &b[0], &b[1], &b[2]}) v->z() = 0;
        CAPTURE(i);
        check_meet(a, b);
    }
}

TEST_CASE("triangles_meet: constructed near-touching triangles match the oracle")
{
    Random random(23);
    for (int i = 0; i < 600; ++i) {
        const T3 a{random.vec3(-1, 1), random.vec3(-1, 1), random.vec3(-1, 1)};
        const double s = random.uniform(0, 1), t = random.uniform(0, 1 - s);
        const Vec3 on_face = a[0] + s * (a[1] - a[0]) + t * (a[2] - a[0]);  // in the plane up to rounding
        const double r = random.uniform(0, 1);
        const Vec3 on_edge = a[0] + r * (a[1] - a[0]);
        CAPTURE(i);
        const int axis = i % 3;
        for (double direction : {-1.0, 0.0, 1.0}) {
            const Vec3 x = direction == 0 ? on_face : nudge(on_face, axis, direction);
            const Vec3 y = direction == 0 ? on_edge : nudge(on_edge, axis, direction);
            // A vertex at (or next to) the face.
            check_meet(a, {x, x + random.vec3(0, 1), x + random.vec3(0, 1)});
            // An edge through (or next to) a point of an edge.
            const Vec3 dir = random.vec3(-1, 1);
            check_meet(a, {y - dir, y + dir, y + random.vec3(-1, 1)});
            // Nearly coplanar: every vertex a rounded combination of a's.
            T3 b;
            for (Vec3& v : b) {
                const double u = random.uniform(-1, 2), w = random.uniform(-1, 2);
                v = a[0] + u * (a[1] - a[0]) + w * (a[2] - a[0]);
            }
            b[0] = direction == 0 ? b[0] : nudge(b[0], axis, direction);
            check_meet(a, b);
        }
    }
}

TEST_CASE("mesh_triangles_intersect: hand-made mesh configurations")
{
    const std::array<Vec3, 5> grid{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0), Vec3(0.25, 0.25, 0)};
    const auto tri = [](const std::array<Vec3, 5>& x, int i, int j, int k) { return T3{x[i], x[j], x[k]}; };
    SUBCASE("adjacent flat grid triangles (shared edge) do not intersect")
    {
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, tri(grid, 0, 1, 2), {1, 3, 2}, tri(grid, 1, 3, 2)));
    }
    SUBCASE("folded over onto each other (coplanar, same side of the shared edge) intersect")
    {
        CHECK(mesh_intersect_all_orders({0, 1, 2}, tri(grid, 0, 1, 2), {1, 4, 2}, tri(grid, 1, 4, 2)));
        // Folded up out of the plane: only the edge is shared.
        const Vec3 up(0.25, 0.25, 0.5);
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, tri(grid, 0, 1, 2), {1, 4, 2}, {grid[1], up, grid[2]}));
        // Folded by one ulp out of the plane.
        const Vec3 ulp(0.25, 0.25, 0x1p-1074);
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, tri(grid, 0, 1, 2), {1, 4, 2}, {grid[1], ulp, grid[2]}));
    }
    SUBCASE("fan triangles sharing one vertex do not intersect")
    {
        const Vec3 s(0, 0, 0);
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, {s, Vec3(1, 0, 0), Vec3(0, 1, 0)}, {0, 3, 4},
                                              {s, Vec3(-1, 0, 0), Vec3(0, -1, 0)}));
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, {s, Vec3(1, 0, 0), Vec3(0, 1, 0)}, {0, 2, 5},
                                              {s, Vec3(0, 1, 0), Vec3(-1, 1, 0)}));  // also shares edge 0-2
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, {s, Vec3(1, 0, 0), Vec3(0, 1, 0)}, {0, 3, 4},
                                              {s, Vec3(-1, 0, 0), Vec3(0, 0, 1)}));
        // Touching only at s although the planes cross there.
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, {s, Vec3(1, 0, 0), Vec3(0, 1, 0)}, {0, 3, 4},
                                              {s, Vec3(-1, -1, -1), Vec3(-1, -1, 1)}));
    }
    SUBCASE("one shared vertex, the opposite edge of one pierces the other")
    {
        const Vec3 s(0, 0, 0);
        CHECK(mesh_intersect_all_orders({0, 1, 2}, {s, Vec3(2, 0, 0), Vec3(0, 2, 0)}, {0, 3, 4},
                                        {s, Vec3(0.5, 0.5, -1), Vec3(0.5, 0.5, 1)}));
    }
    SUBCASE("one shared vertex, an edge from it runs into the other")
    {
        const Vec3 s(0, 0, 0);
        // Through the interior.
        CHECK(mesh_intersect_all_orders({0, 1, 2}, {s, Vec3(2, 0, 0), Vec3(0, 2, 0)}, {0, 3, 4},
                                        {s, Vec3(1, 1, 0), Vec3(1, 1, 1)}));
        // Along the other's edge (different vertex ids, overlapping edges).
        CHECK(mesh_intersect_all_orders({0, 1, 2}, {s, Vec3(2, 0, 0), Vec3(0, 2, 0)}, {0, 3, 4},
                                        {s, Vec3(1, 0, 0), Vec3(0, 0, 1)}));
        // Just above the interior by one ulp: only s is shared.
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, {s, Vec3(2, 0, 0), Vec3(0, 2, 0)}, {0, 3, 4},
                                              {s, Vec3(1, 1, 0x1p-1074), Vec3(1, 1, 1)}));
    }
    SUBCASE("identical vertex sets are the same triangle")
    {
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, tri(grid, 0, 1, 2), {2, 0, 1}, tri(grid, 2, 0, 1)));
    }
    SUBCASE("no shared vertex: the closed triangles meeting")
    {
        CHECK(mesh_intersect_all_orders({0, 1, 2}, tri(grid, 0, 1, 2), {5, 6, 7}, tri(grid, 1, 3, 2)));
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, tri(grid, 0, 1, 2), {5, 6, 7},
                                              {Vec3(2, 2, 0), Vec3(3, 2, 0), Vec3(2, 3, 0)}));
    }
    SUBCASE("degenerate triangles")
    {
        // A zero-area triangle along the shared edge's line, beyond vertex 1:
        // a proper neighbour meets that line only in the shared edge.
        const T3 a{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)};
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, a, {0, 1, 3}, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)}));
        // Two such triangles overlap beyond the edge iff they extend the same way.
        CHECK(mesh_intersect_all_orders({0, 1, 2}, a, {0, 1, 3}, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(3, 0, 0)}));
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, a, {0, 1, 3}, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(-1, 0, 0)}));
        // One shared vertex s in the middle of a zero-area triangle: its far
        // edge passes through s, which alone does not count.
        const T3 c{Vec3(0, 0, 0), Vec3(-1, 0, -1), Vec3(1, 0, 1)};
        CHECK_FALSE(mesh_intersect_all_orders({0, 1, 2}, c, {0, 3, 4}, {Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)}));
        CHECK(mesh_intersect_all_orders({0, 1, 2}, c, {0, 3, 4}, {Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(0.5, 0, 0.5)}));
        // A zero-area triangle (segment) crossing the other's interior, no
        // shared vertex.
        CHECK(mesh_intersect_all_orders({0, 1, 2}, {Vec3(0.2, 0.2, -1), Vec3(0.2, 0.2, 0), Vec3(0.2, 0.2, 1)}, {3, 4, 5},
                                        tri(grid, 0, 1, 2)));
    }
}

TEST_CASE("mesh_triangles_intersect: random shared-vertex and shared-edge pairs match the exact oracle")
{
    Random random(29);
    const auto grid = [&] {
        return Vec3(std::floor(random.uniform(-2, 3)), std::floor(random.uniform(-2, 3)), std::floor(random.uniform(-2, 3)));
    };
    int vertex_hits = 0, edge_hits = 0, tested = 0;
    for (int i = 0; i < 3000; ++i) {
        const Vec3 s1 = grid(), s2 = grid();
        T3 a{s1, grid(), grid()}, b{s1, grid(), grid()};
        if (i % 3 == 0)
            for (Vec3* v : {&a[1], &a[2], &b[1], &b[2]}) v->z() = s1.z();  // coplanar
        if (!nondegenerate(a) || !nondegenerate(b))
            continue;
        CAPTURE(i);
        ++tested;
        const bool vertex = mesh_intersect_all_orders({0, 1, 2}, a, {0, 3, 4}, b);
        CHECK(vertex == oracle_meet_beyond_vertex(a, b));
        vertex_hits += vertex;
        CHECK((!vertex || meet(a, b)));
        const T3 c{s1, s2, a[2]}, d{s1, s2, b[2]};
        if (!nondegenerate(c) || !nondegenerate(d))
            continue;
        const bool edge = mesh_intersect_all_orders({0, 1, 2}, c, {0, 1, 4}, d);
        CHECK(edge == oracle_meet_beyond_edge(c, d));
        edge_hits += edge;
    }
    MESSAGE("tested " << tested << ", vertex hits " << vertex_hits << ", edge hits " << edge_hits);
    CHECK(vertex_hits > 50);
    CHECK(edge_hits > 20);
}
