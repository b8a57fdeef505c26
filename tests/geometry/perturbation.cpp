#include "geometry/perturbation.hpp"
#include "geometry/generate.hpp"
#include "geometry/random.hpp"
#include "geometry/triangle_intersection.hpp"
#include "tests/rational.hpp"
#include "tests/support.hpp"

#include <gmpxx.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <optional>
#include <span>
#include <string>
#include <vector>

using namespace finesse;

namespace {

using finesse::test::show;

// ---- small helpers ----------------------------------------------------------

Sign flipped(Sign s) { return static_cast<Sign>(-static_cast<int>(s)); }

Sign sign_of(int s) { return s > 0 ? Sign::POSITIVE : (s < 0 ? Sign::NEGATIVE : Sign::ZERO); }

/// Uniform integer in [lo, hi].
int uniform_int(Random& random, int lo, int hi)
{
    return lo + static_cast<int>(random.next() % static_cast<uint64_t>(hi - lo + 1));
}

/// A point with integer coordinates in [lo, hi]: on small grids exact
/// degeneracies (coplanar, collinear, coincident) are common.
Vec3 grid_point(Random& random, int lo, int hi)
{
    const double x = uniform_int(random, lo, hi), y = uniform_int(random, lo, hi);
    return {x, y, static_cast<double>(uniform_int(random, lo, hi))};
}

/// `count` distinct ids in [0, n), in random order.
std::vector<int32_t> distinct_ids(Random& random, int count, int n)
{
    std::vector<int32_t> all(static_cast<size_t>(n));
    std::iota(all.begin(), all.end(), 0);
    for (int i = 0; i < count; ++i)
        std::swap(all[static_cast<size_t>(i)], all[static_cast<size_t>(uniform_int(random, i, n - 1))]);
    all.resize(static_cast<size_t>(count));
    return all;
}

/// Kinds of degenerate point sets, every coordinate an integer in [-2, 2]
/// (the explicit-perturbation oracle below relies on that bound).
constexpr std::array<const char*, 6> DEGENERATE_KINDS{
    "grid [-2, 2]^3", "grid on the plane z = 0", "grid [0, 1]^3 (many coincident points)",
    "collinear (k, -k, 2k)", "all coincident", "grid [-2, 2]^3 with repeated points"};

std::vector<Vec3> degenerate_points(Random& random, int n, size_t kind)
{
    std::vector<Vec3> x(static_cast<size_t>(n));
    const Vec3 common = grid_point(random, -2, 2);
    for (size_t i = 0; i < x.size(); ++i) {
        Vec3& v = x[i];
        switch (kind) {
        case 0: v = grid_point(random, -2, 2); break;
        case 1: v = grid_point(random, -2, 2), v.z() = 0; break;
        case 2: v = grid_point(random, 0, 1); break;
        case 3: {
            const double k = uniform_int(random, -1, 1);
            v = Vec3(k, -k, 2 * k);
            break;
        }
        case 4: v = common; break;
        default: v = (i > 0 && random.next() % 2 == 0) ? x[random.next() % i] : grid_point(random, -2, 2);
        }
    }
    return x;
}

std::vector<Vec3> random_points(Random& random, int n)
{
    std::vector<Vec3> x;
    for (int i = 0; i < n; ++i) x.push_back(random.vec3(-1, 1));
    return x;
}

std::string show(std::span<const Vec3> x)
{
    std::string text;
    for (size_t i = 0; i < x.size(); ++i) text += std::to_string(i) + ":" + show(x[i]) + " ";
    return text;
}

std::string show(const std::vector<int32_t>& ids)
{
    std::string text = "ids";
    for (const int32_t id : ids) {
        text += ' ';
        text += std::to_string(id);
    }
    return text;
}

std::string show(const Tri& t)
{
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "(%d, %d, %d)", t[0], t[1], t[2]);
    return buffer;
}

/// Every field, so that two ends print alike exactly when they are equal.
std::string show(const SegmentEnd& e)
{
    char buffer[96];
    std::snprintf(buffer, sizeof buffer, "%s a=%d b=%d crossed=%d",
                  e.kind == SegmentEnd::Kind::LOOP_VERTEX ? "loop vertex" : "edge crossing", e.a, e.b, e.crossed);
    return buffer;
}

std::string show(const std::optional<std::array<SegmentEnd, 2>>& s)
{
    if (!s)
        return "none";
    std::string text = "[";
    text += show((*s)[0]);
    text += "; ";
    text += show((*s)[1]);
    text += ']';
    return text;
}

constexpr std::array<std::array<int, 3>, 6> CORNER_ORDERS{
    {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}}};

Tri reordered(const Tri& t, const std::array<int, 3>& order) { return {t[order[0]], t[order[1]], t[order[2]]}; }

bool is_corner(int32_t v, const Tri& t) { return v == t[0] || v == t[1] || v == t[2]; }

int shared_corners(const Tri& a, const Tri& b)
{
    return static_cast<int>(is_corner(a[0], b)) + is_corner(a[1], b) + is_corner(a[2], b);
}

/// Two triangles (ids into an array of n points) sharing `shared` corners
/// (0, 1 or 2), with random ids and random corner orders.
std::array<Tri, 2> triangle_pair(Random& random, int shared, int n)
{
    const std::vector<int32_t> ids = distinct_ids(random, 6 - shared, n);
    const Tri t0{ids[0], ids[1], ids[2]};
    const size_t k = random.next() % 3;
    Tri t1 = shared == 0   ? Tri{ids[3], ids[4], ids[5]}
             : shared == 1 ? Tri{t0[k], ids[3], ids[4]}
                           : Tri{t0[k], t0[(k + 1) % 3], ids[3]};
    t1 = reordered(t1, CORNER_ORDERS[random.next() % CORNER_ORDERS.size()]);
    return {t0, t1};
}

/// The ends of edge (p, q) lie on opposite sides of t's plane (or one on
/// it): the edge itself, not only its line, reaches the plane.
bool crosses_plane(std::span<const Vec3> x, int32_t p, int32_t q, const Tri& t)
{
    return orient3d(x[t[0]], x[t[1]], x[t[2]], x[p]) != orient3d(x[t[0]], x[t[1]], x[t[2]], x[q]);
}

bool closed_triangles_meet(std::span<const Vec3> x, const Tri& a, const Tri& b)
{
    return triangles_meet(x[a[0]], x[a[1]], x[a[2]], x[b[0]], x[b[1]], x[b[2]]);
}

bool closed_segment_meets_triangle(std::span<const Vec3> x, int32_t p, int32_t q, const Tri& t)
{
    return segment_meets_triangle(x[p], x[q], x[t[0]], x[t[1]], x[t[2]]);
}

// ---- exact rational vector algebra (the oracles) ----------------------------

using test::Q3;
using test::rational;

/// det[b - a, c - a, d - a] = (b - a) . ((c - a) x (d - a)), exactly.
Sign exact_orient3d(const Q3& a, const Q3& b, const Q3& c, const Q3& d)
{
    return sign_of(sgn(dot(b - a, cross(c - a, d - a))));
}

/// 2^-bits as a rational.
mpq_class power_of_half(unsigned long bits)
{
    mpq_class result(1);
    mpq_div_2exp(result.get_mpq_t(), result.get_mpq_t(), bits);
    return result;
}

/// orient3d of explicitly perturbed points, exactly: coordinate j of the
/// vertex of rank r among the four ids (0 = smallest id) moves by
/// eps^(2^(3 r + j)), eps = 2^-16, the perturbation the header describes
/// (ranks give the same order of terms as the ids themselves, since both
/// orders agree).
///
/// Why a finite eps = 2^-16 gives the limit sign as eps -> 0, for integer
/// coordinates in [-2, 2]: the perturbed determinant det[[p_r + e_r, 1]] is
/// a polynomial sum over S of c_S eps^m(S), one term for each set S of
/// perturbed entries with at most one per row and per coordinate column
/// (1 + 12 + 36 + 24 = 73 terms), with pairwise distinct integer exponents
/// m(S) (the bit mask of S). Each c_S is +-1 times a minor of the integer
/// matrix [[p_r, 1]], so |c_S| <= 169 (Hadamard: rows of norm at most
/// sqrt(4 + 4 + 4 + 1)). If m0 is the exponent of the first nonzero
/// coefficient, the other 72 terms have exponents >= m0 + 1 and together are
/// at most 72 * 169 * eps^(m0 + 1) = 12168 * 2^-16 * eps^m0 < eps^m0 <=
/// |c_m0 eps^m0|: the leading term decides the sign, as in the limit.
Sign explicit_perturbation_orient3d(std::span<const Vec3> x, const std::array<int32_t, 4>& ids)
{
    std::array<Q3, 4> p;
    for (size_t k = 0; k < 4; ++k) {
        const auto rank =
            static_cast<unsigned long>(std::count_if(ids.begin(), ids.end(), [&](int32_t id) { return id < ids[k]; }));
        p[k] = rational(x[ids[k]]);
        for (unsigned long j = 0; j < 3; ++j) p[k].x[j] += power_of_half(16ul << (3 * rank + j));
    }
    return exact_orient3d(p[0], p[1], p[2], p[3]);
}

/// Sign of orient3d(s, X), X the point where the line through p and q meets
/// the plane of t, by rational vector algebra (a plane normal and a line
/// parameter; not the ratio of orientations crossing_side_of_plane uses).
/// ZERO when the line is parallel to the plane or lies in it.
Sign oracle_crossing_side(std::span<const Vec3> x, int32_t p, int32_t q, const Tri& t, const Tri& s)
{
    const Q3 P = rational(x[p]), Q = rational(x[q]), T0 = rational(x[t[0]]);
    const Q3 n = cross(rational(x[t[1]]) - T0, rational(x[t[2]]) - T0);
    const mpq_class hp = dot(n, P - T0), hq = dot(n, Q - T0);
    if (hp == hq)
        return Sign::ZERO;
    const Q3 X = P + mpq_class(hp / (hp - hq)) * (Q - P);
    REQUIRE(sgn(dot(n, X - T0)) == 0);
    return exact_orient3d(rational(x[s[0]]), rational(x[s[1]]), rational(x[s[2]]), X);
}

// ---- checks shared by several cases -----------------------------------------

/// The EDGE_CROSSING end for edge (p, q) crossing triangle `crossed` (0 or 1).
SegmentEnd edge_end(int32_t p, int32_t q, int crossed)
{
    return {SegmentEnd::Kind::EDGE_CROSSING, std::min(p, q), std::max(p, q), static_cast<uint8_t>(crossed)};
}

/// The EDGE_CROSSING ends that edge_crosses_triangle predicts: every edge of
/// either triangle that crosses the other, sorted like the segment's ends.
std::vector<SegmentEnd> predicted_crossings(std::span<const Vec3> x, const Tri& t0, const Tri& t1)
{
    const std::array<const Tri*, 2> tri{&t0, &t1};
    std::vector<SegmentEnd> ends;
    for (int k = 0; k < 2; ++k)
        for (size_t i = 0; i < 3; ++i) {
            const int32_t p = (*tri[k])[i], q = (*tri[k])[(i + 1) % 3];
            if (edge_crosses_triangle(x, p, q, *tri[1 - k]))
                ends.push_back(edge_end(p, q, 1 - k));
        }
    std::sort(ends.begin(), ends.end());
    return ends;
}

/// triangle_intersection_segment for one pair, with every property that
/// holds for any input checked: it does not throw; a segment implies the
/// closed triangles meet; its ends are sorted and distinct, well formed for
/// their kind; and its EDGE_CROSSING ends are exactly the crossings
/// edge_crosses_triangle reports (so the two functions make one decision).
/// The sharing-specific shape is checked too (a LOOP_VERTEX end exactly for
/// one shared vertex, nothing for a shared edge).
std::optional<std::array<SegmentEnd, 2>> checked_segment(std::span<const Vec3> x, const Tri& t0, const Tri& t1)
{
    CAPTURE(show(t0));
    CAPTURE(show(t1));
    std::optional<std::array<SegmentEnd, 2>> segment;
    REQUIRE_NOTHROW(segment = triangle_intersection_segment(x, t0, t1));
    CAPTURE(show(segment));
    const int shared = shared_corners(t0, t1);
    std::vector<SegmentEnd> crossings;
    if (segment) {
        CHECK(closed_triangles_meet(x, t0, t1));
        CHECK((*segment)[0] < (*segment)[1]);
        int loop_vertices = 0;
        for (const SegmentEnd& end : *segment) {
            if (end.kind == SegmentEnd::Kind::LOOP_VERTEX) {
                ++loop_vertices;
                CHECK(end.b == -1);
                CHECK(is_corner(end.a, t0));
                CHECK(is_corner(end.a, t1));
            } else {
                crossings.push_back(end);
                REQUIRE(end.crossed < 2);
                const Tri& own = end.crossed == 0 ? t1 : t0;
                const Tri& other = end.crossed == 0 ? t0 : t1;
                CHECK(end.a < end.b);
                CHECK(is_corner(end.a, own));
                CHECK(is_corner(end.b, own));
                CHECK(edge_crosses_triangle(x, end.a, end.b, other));
            }
        }
        CHECK(loop_vertices == (shared == 1 ? 1 : 0));
        CHECK(shared < 2);
    }
    const std::vector<SegmentEnd> predicted = predicted_crossings(x, t0, t1);
    CHECK(crossings == predicted);
    return segment;
}

} // namespace

TEST_SUITE("geometry/perturbation")
{

// ---- orient3d_perturbed -----------------------------------------------------

TEST_CASE("orient3d_perturbed: equals orient3d where that is nonzero and is never ZERO for distinct ids")
{
    Random random(101);
    // Random doubles: orient3d is nonzero and decides.
    for (int i = 0; i < 2000; ++i) {
        const std::vector<Vec3> x = random_points(random, 9);
        const std::vector<int32_t> id = distinct_ids(random, 4, 9);
        CAPTURE(i);
        CAPTURE(show(x));
        const Sign plain = orient3d(x[id[0]], x[id[1]], x[id[2]], x[id[3]]);
        REQUIRE(plain != Sign::ZERO);
        CHECK(orient3d_perturbed(x, id[0], id[1], id[2], id[3]) == plain);
    }
    // Degenerate sets: nonzero orientations are kept, zero ones are decided.
    int decided = 0;
    for (int i = 0; i < 6000; ++i) {
        const size_t kind = static_cast<size_t>(i) % DEGENERATE_KINDS.size();
        const std::vector<Vec3> x = degenerate_points(random, 9, kind);
        const std::vector<int32_t> id = distinct_ids(random, 4, 9);
        CAPTURE(i);
        CAPTURE(DEGENERATE_KINDS[kind]);
        CAPTURE(show(x));
        CAPTURE(show(id));
        const Sign plain = orient3d(x[id[0]], x[id[1]], x[id[2]], x[id[3]]);
        const Sign perturbed = orient3d_perturbed(x, id[0], id[1], id[2], id[3]);
        CHECK(perturbed != Sign::ZERO);
        if (plain != Sign::ZERO)
            CHECK(perturbed == plain);
        decided += plain == Sign::ZERO;
    }
    CHECK(decided > 3000); // the degenerate kinds really are mostly degenerate
}

TEST_CASE("orient3d_perturbed: a repeated id gives ZERO")
{
    // The determinant of a repeated (perturbed) point vanishes whatever the
    // perturbation, even when the positions are in general position.
    Random random(103);
    for (int i = 0; i < 200; ++i) {
        const std::vector<Vec3> x = i % 2 ? random_points(random, 5) : degenerate_points(random, 5, 0);
        const std::vector<int32_t> id = distinct_ids(random, 3, 5);
        const int32_t a = id[0], b = id[1], c = id[2];
        CAPTURE(i);
        CAPTURE(show(x));
        CHECK(orient3d_perturbed(x, a, a, b, c) == Sign::ZERO);
        CHECK(orient3d_perturbed(x, a, b, a, c) == Sign::ZERO);
        CHECK(orient3d_perturbed(x, a, b, c, a) == Sign::ZERO);
        CHECK(orient3d_perturbed(x, b, a, c, c) == Sign::ZERO);
        CHECK(orient3d_perturbed(x, a, a, a, a) == Sign::ZERO);
    }
}

TEST_CASE("orient3d_perturbed: every permutation of the arguments flips the sign with its parity")
{
    Random random(107);
    const auto check_all_permutations = [](std::span<const Vec3> x, const std::array<int32_t, 4>& ids) {
        const Sign reference = orient3d_perturbed(x, ids[0], ids[1], ids[2], ids[3]);
        REQUIRE(reference != Sign::ZERO);
        std::array<int, 4> order{0, 1, 2, 3};
        int permutations = 0;
        do {
            int inversions = 0;
            for (int i = 0; i < 4; ++i)
                for (int j = i + 1; j < 4; ++j) inversions += order[i] > order[j];
            CAPTURE(std::to_string(order[0]) + std::to_string(order[1]) + std::to_string(order[2]) +
                    std::to_string(order[3]));
            const Sign expected = inversions % 2 ? flipped(reference) : reference;
            CHECK(orient3d_perturbed(x, ids[order[0]], ids[order[1]], ids[order[2]], ids[order[3]]) == expected);
            ++permutations;
        } while (std::next_permutation(order.begin(), order.end()));
        CHECK(permutations == 24);
    };
    {
        // Four coplanar, pairwise distinct grid points behind ids 7, 3, 12, 0
        // (not sorted, not contiguous), the others filler.
        std::vector<Vec3> x(13, Vec3(9, 9, 9));
        x[7] = Vec3(0, 0, 0), x[3] = Vec3(1, 0, 0), x[12] = Vec3(0, 1, 0), x[0] = Vec3(1, 1, 0);
        check_all_permutations(x, {7, 3, 12, 0});
        // All four coincident: only the constant coefficients remain.
        for (const int32_t id : {7, 3, 12, 0}) x[static_cast<size_t>(id)] = Vec3(1, -2, 1);
        check_all_permutations(x, {7, 3, 12, 0});
    }
    for (int i = 0; i < 600; ++i) {
        const size_t kind = static_cast<size_t>(i) % DEGENERATE_KINDS.size();
        const std::vector<Vec3> x = degenerate_points(random, 16, kind);
        const std::vector<int32_t> id = distinct_ids(random, 4, 16);
        CAPTURE(i);
        CAPTURE(DEGENERATE_KINDS[kind]);
        CAPTURE(show(x));
        CAPTURE(show(id));
        check_all_permutations(x, {id[0], id[1], id[2], id[3]});
    }
}

TEST_CASE("orient3d_perturbed: matches explicitly perturbed points in exact rationals")
{
    Random random(109);
    std::array<int, 3> signs{}; // NEGATIVE, ZERO, POSITIVE counts of the unperturbed orient3d
    for (int i = 0; i < 3000; ++i) {
        const size_t kind = static_cast<size_t>(i) % DEGENERATE_KINDS.size();
        const std::vector<Vec3> x = degenerate_points(random, 8, kind);
        const std::vector<int32_t> id = distinct_ids(random, 4, 8);
        const std::array<int32_t, 4> ids{id[0], id[1], id[2], id[3]};
        CAPTURE(i);
        CAPTURE(DEGENERATE_KINDS[kind]);
        CAPTURE(show(x));
        CAPTURE(show(id));
        CHECK(orient3d_perturbed(x, ids[0], ids[1], ids[2], ids[3]) == explicit_perturbation_orient3d(x, ids));
        ++signs[static_cast<size_t>(static_cast<int>(orient3d(x[ids[0]], x[ids[1]], x[ids[2]], x[ids[3]])) + 1)];
    }
    // Mostly exact degeneracies (decided by lower-order terms), some not.
    CHECK(signs[1] > 2000);
    CHECK(signs[0] > 100);
    CHECK(signs[2] > 100);
}

TEST_CASE("orient3d_perturbed: exact translations and positive power-of-two scalings keep every sign")
{
    // Every coefficient of the perturbed determinant keeps the column of
    // ones, so it is a function of coordinate differences: translating all
    // points changes none. Scaling axis j by s_j > 0 multiplies a coefficient
    // by the product of s_j over the coordinate columns it keeps: a positive
    // factor. Both maps are exact on these small integers.
    Random random(113);
    const std::array<Vec3, 3> translations{Vec3(1024, -512, 2048), Vec3(-3, 5, 0.5), Vec3(0x1p40, 0x1p30, -0x1p35)};
    const std::array<Vec3, 2> scalings{Vec3(2, 2, 2), Vec3(0.25, 8, 0x1p20)};
    for (int i = 0; i < 1200; ++i) {
        const size_t kind = static_cast<size_t>(i) % DEGENERATE_KINDS.size();
        const std::vector<Vec3> x = degenerate_points(random, 10, kind);
        const std::vector<int32_t> id = distinct_ids(random, 4, 10);
        CAPTURE(i);
        CAPTURE(DEGENERATE_KINDS[kind]);
        CAPTURE(show(x));
        CAPTURE(show(id));
        const Sign reference = orient3d_perturbed(x, id[0], id[1], id[2], id[3]);
        for (const Vec3& shift : translations) {
            CAPTURE(show(shift));
            std::vector<Vec3> moved = x;
            for (Vec3& v : moved) v += shift;
            CHECK(orient3d_perturbed(moved, id[0], id[1], id[2], id[3]) == reference);
        }
        for (const Vec3& scale : scalings) {
            CAPTURE(show(scale));
            std::vector<Vec3> scaled = x;
            for (Vec3& v : scaled) v = v.cwiseProduct(scale);
            CHECK(orient3d_perturbed(scaled, id[0], id[1], id[2], id[3]) == reference);
        }
    }
}

// ---- edge_crosses_triangle --------------------------------------------------

TEST_CASE("edge_crosses_triangle: an edge sharing a vertex with the triangle never crosses it")
{
    Random random(127);
    // By hand: flat triangle, an edge from its corner 0 through its interior
    // and beyond, in its plane and through it.
    {
        const std::vector<Vec3> x{Vec3(0, 0, 0), Vec3(4, 0, 0), Vec3(0, 4, 0), Vec3(3, 3, 0), Vec3(1, 1, 0),
                                  Vec3(2, 2, -1), Vec3(-1, -1, 1)};
        for (const int32_t other : {3, 4, 5, 6}) {
            CAPTURE(other);
            CHECK_FALSE(edge_crosses_triangle(x, 0, other, {0, 1, 2}));
            CHECK_FALSE(edge_crosses_triangle(x, other, 0, {1, 2, 0}));
        }
        // The triangle's own edges.
        CHECK_FALSE(edge_crosses_triangle(x, 0, 1, {0, 1, 2}));
        CHECK_FALSE(edge_crosses_triangle(x, 2, 1, {0, 1, 2}));
    }
    for (int i = 0; i < 2000; ++i) {
        const size_t kind = static_cast<size_t>(i) % DEGENERATE_KINDS.size();
        const std::vector<Vec3> x = i % 4 == 0 ? random_points(random, 7) : degenerate_points(random, 7, kind);
        const std::vector<int32_t> id = distinct_ids(random, 4, 7);
        const Tri t{id[0], id[1], id[2]};
        CAPTURE(i);
        CAPTURE(show(x));
        CAPTURE(show(t));
        for (const int32_t corner : t) {
            CHECK_FALSE(edge_crosses_triangle(x, corner, id[3], t));
            CHECK_FALSE(edge_crosses_triangle(x, id[3], corner, t));
            for (const int32_t other : t) CHECK_FALSE(edge_crosses_triangle(x, corner, other, t));
        }
    }
}

TEST_CASE("edge_crosses_triangle: symmetric in the edge's ends and in the order of the triangle's corners")
{
    Random random(131);
    int crossing = 0;
    for (int i = 0; i < 3000; ++i) {
        const size_t kind = static_cast<size_t>(i) % DEGENERATE_KINDS.size();
        const std::vector<Vec3> x = i % 5 == 0 ? random_points(random, 8) : degenerate_points(random, 8, kind);
        const std::vector<int32_t> id = distinct_ids(random, 5, 8);
        const Tri t{id[2], id[3], id[4]};
        CAPTURE(i);
        CAPTURE(show(x));
        CAPTURE(show(id));
        CAPTURE(show(t));
        const bool reference = edge_crosses_triangle(x, id[0], id[1], t);
        for (const auto& order : CORNER_ORDERS) {
            CHECK(edge_crosses_triangle(x, id[0], id[1], reordered(t, order)) == reference);
            CHECK(edge_crosses_triangle(x, id[1], id[0], reordered(t, order)) == reference);
        }
        crossing += reference;
    }
    CHECK(crossing > 100);
}

TEST_CASE("edge_crosses_triangle: on generic input agrees with segment_meets_triangle")
{
    Random random(137);
    int crossing = 0;
    for (int i = 0; i < 4000; ++i) {
        const std::vector<Vec3> x = random_points(random, 7);
        const std::vector<int32_t> id = distinct_ids(random, 5, 7);
        const Tri t{id[2], id[3], id[4]};
        CAPTURE(i);
        CAPTURE(show(x));
        const bool crosses = edge_crosses_triangle(x, id[0], id[1], t);
        CHECK(crosses == closed_segment_meets_triangle(x, id[0], id[1], t));
        crossing += crosses;
    }
    CHECK(crossing > 200);
    CHECK(crossing < 3800);
}

TEST_CASE("edge_crosses_triangle: on degenerate input a crossing implies the closed segment meets the triangle")
{
    // The perturbed crossing point tends to a common point of the closed
    // segment and the closed triangle. The converse fails for touching
    // contacts, which the perturbation resolves either way.
    Random random(139);
    int crossing = 0, touching_only = 0;
    for (int i = 0; i < 6000; ++i) {
        const size_t kind = static_cast<size_t>(i) % DEGENERATE_KINDS.size();
        const std::vector<Vec3> x = degenerate_points(random, 8, kind);
        const std::vector<int32_t> id = distinct_ids(random, 5, 8);
        const Tri t{id[2], id[3], id[4]};
        CAPTURE(i);
        CAPTURE(DEGENERATE_KINDS[kind]);
        CAPTURE(show(x));
        CAPTURE(show(id));
        CAPTURE(show(t));
        const bool meets = closed_segment_meets_triangle(x, id[0], id[1], t);
        if (edge_crosses_triangle(x, id[0], id[1], t)) {
            CHECK(meets);
            ++crossing;
        } else {
            touching_only += meets;
        }
    }
    CHECK(crossing > 200);
    CHECK(touching_only > 200);
}

TEST_CASE("edge_crosses_triangle: crossings of a closed surface have the parity of inside versus outside")
{
    // The octahedron |x| + |y| + |z| = 2 with integer vertices; segments
    // between integer points off the surface, many through its vertices and
    // edges exactly. The perturbed surface is still closed and the ends stay
    // on their sides, so the crossing count has the parity of "one end
    // inside". A perturbation that decided touching contacts inconsistently
    // between neighbouring triangles would count a contact twice or never.
    const std::array<Vec3, 6> corners{Vec3(2, 0, 0), Vec3(-2, 0, 0), Vec3(0, 2, 0),
                                      Vec3(0, -2, 0), Vec3(0, 0, 2), Vec3(0, 0, -2)};
    std::vector<Tri> faces;
    for (const int32_t on_x : {0, 1})
        for (const int32_t on_y : {2, 3})
            for (const int32_t on_z : {4, 5}) faces.push_back({on_x, on_y, on_z});
    std::vector<Vec3> ends; // integer points off the surface
    for (int i = -3; i <= 3; ++i)
        for (int j = -3; j <= 3; ++j)
            for (int k = -3; k <= 3; ++k)
                if (std::abs(i) + std::abs(j) + std::abs(k) != 2)
                    ends.emplace_back(i, j, k);
    Random random(149);
    int through_inside = 0;
    for (int i = 0; i < 3000; ++i) {
        const Vec3 p = ends[random.next() % ends.size()], q = ends[random.next() % ends.size()];
        if (p == q)
            continue;
        // The six corners and the segment's two ends get random distinct ids.
        const std::vector<int32_t> id = distinct_ids(random, 8, 8);
        std::vector<Vec3> x(8);
        for (size_t k = 0; k < 6; ++k) x[static_cast<size_t>(id[k])] = corners[k];
        x[static_cast<size_t>(id[6])] = p, x[static_cast<size_t>(id[7])] = q;
        int crossings = 0;
        for (const Tri& f : faces) crossings += edge_crosses_triangle(x, id[6], id[7], {id[f[0]], id[f[1]], id[f[2]]});
        const bool p_inside = p.cwiseAbs().sum() < 2, q_inside = q.cwiseAbs().sum() < 2;
        CAPTURE(i);
        CAPTURE(show(x));
        CAPTURE(show(p));
        CAPTURE(show(q));
        CHECK(crossings % 2 == (p_inside != q_inside ? 1 : 0));
        through_inside += p_inside != q_inside;
    }
    CHECK(through_inside > 100);
}

TEST_CASE("edge_crosses_triangle: a segment through a flat fan crosses exactly one of its triangles")
{
    // A hexagonal fan around the origin on z = 0, and segments crossing the
    // plane at points of the hexagon's interior: the centre vertex, points on
    // the spokes, points inside the triangles. The perturbed fan is a graph
    // over the plane near those points, so exactly one triangle is crossed.
    const std::array<Vec3, 7> fan{Vec3(0, 0, 0),  Vec3(2, 0, 0),   Vec3(1, 2, 0), Vec3(-1, 2, 0),
                                  Vec3(-2, 0, 0), Vec3(-1, -2, 0), Vec3(1, -2, 0)};
    const std::array<Vec3, 7> through{Vec3(0, 0, 0),   Vec3(1, 0, 0),  Vec3(0.5, 1, 0),  Vec3(-1, 0, 0),
                                      Vec3(0.5, -1, 0), Vec3(0.5, 0.5, 0), Vec3(-1, -1, 0)};
    Random random(151);
    for (int i = 0; i < 2000; ++i) {
        const Vec3 c = through[random.next() % through.size()];
        Vec3 d = grid_point(random, -2, 2);
        d.z() = uniform_int(random, 1, 3);
        const std::vector<int32_t> id = distinct_ids(random, 9, 9);
        std::vector<Vec3> x(9);
        for (size_t k = 0; k < 7; ++k) x[static_cast<size_t>(id[k])] = fan[k];
        x[static_cast<size_t>(id[7])] = c + d, x[static_cast<size_t>(id[8])] = c - 0.5 * d;
        int crossings = 0;
        for (size_t k = 1; k <= 6; ++k)
            crossings += edge_crosses_triangle(x, id[7], id[8], {id[0], id[k], id[k % 6 + 1]});
        CAPTURE(i);
        CAPTURE(show(x));
        CAPTURE(show(c));
        CAPTURE(show(d));
        CHECK(crossings == 1);
    }
}

// ---- triangle_intersection_segment ------------------------------------------

TEST_CASE("triangle_intersection_segment: hand-made touching configurations under every assignment of ids")
{
    // t0 = corners 0, 1, 2 and t1 = corners 3, 4, 5 of each configuration
    // (t1 = corners 0, 3, 4 when they share corner 0). The perturbation
    // resolves touching contacts by the ids, so every id assignment is tried,
    // each answer is checked for consistency by checked_segment, and a
    // touching contact must come out both ways for some assignments (it is
    // the ids, not a fixed rule, that decide).
    const Vec3 o(0, 0, 0), x4(4, 0, 0), y4(0, 4, 0);
    struct Configuration {
        const char* name;
        std::vector<Vec3> corners;
        bool shares_corner, touching;
    };
    const std::vector<Configuration> configurations{
        {"proper crossing", {o, x4, y4, Vec3(1, 1, -1), Vec3(1, 1, 1), Vec3(6, 6, 1)}, false, false},
        {"vertex on the interior", {o, x4, y4, Vec3(1, 1, 0), Vec3(3, 1, 2), Vec3(1, 3, 2)}, false, true},
        {"edge through a corner", {o, x4, y4, Vec3(0, 0, -1), Vec3(0, 0, 1), Vec3(-2, -2, 0)}, false, true},
        {"edge through an edge", {o, x4, y4, Vec3(2, 0, -1), Vec3(2, 0, 1), Vec3(2, -3, 0)}, false, true},
        {"coplanar overlap", {o, x4, y4, Vec3(1, 1, 0), Vec3(5, 1, 0), Vec3(1, -3, 0)}, false, true},
        {"coplanar, one inside the other", {o, x4, y4, Vec3(1, 1, 0), Vec3(2, 1, 0), Vec3(1, 2, 0)}, false, true},
        {"coincident triangles", {o, x4, y4, o, x4, y4}, false, true},
        {"shared corner, coplanar, folded inside", {o, x4, y4, Vec3(1, 1, 0), Vec3(2, 1, 0)}, true, true},
        {"shared corner, edge along the other's edge", {o, x4, y4, Vec3(2, 0, 0), Vec3(1, 0, 3)}, true, true},
        {"shared corner, the far edge through the interior", {o, x4, y4, Vec3(1, 1, -1), Vec3(1, 1, 1)}, true, false},
    };
    for (const Configuration& c : configurations) {
        const std::string name = c.name;
        CAPTURE(name);
        const int n = static_cast<int>(c.corners.size());
        std::vector<int32_t> id(static_cast<size_t>(n));
        std::iota(id.begin(), id.end(), 0);
        std::array<int, 2> outcomes{}; // without, with a segment
        do {
            std::vector<Vec3> x(static_cast<size_t>(n));
            for (size_t k = 0; k < x.size(); ++k) x[static_cast<size_t>(id[k])] = c.corners[k];
            const Tri t0{id[0], id[1], id[2]};
            const Tri t1 = c.shares_corner ? Tri{id[0], id[3], id[4]} : Tri{id[3], id[4], id[5]};
            CAPTURE(show(id));
            const auto segment = checked_segment(x, t0, t1);
            ++outcomes[segment.has_value()];
            if (name == "proper crossing" && segment) {
                // The same ends whatever the ids: t1's edge 3-4 pierces t0,
                // and t0's edge 1-2 leaves t1 through its interior.
                const SegmentEnd pierce = edge_end(id[3], id[4], 0), leave = edge_end(id[1], id[2], 1);
                CHECK(show(segment) == show(std::array{std::min(pierce, leave), std::max(pierce, leave)}));
            }
            if (name == "vertex on the interior" && segment) {
                // Corner 3 was perturbed below t0 (corners 4, 5 are above):
                // the segment joins the crossings of its two edges with t0.
                for (const SegmentEnd& end : *segment) {
                    CHECK(end.crossed == 0);
                    CHECK((end.a == id[3] || end.b == id[3]));
                }
            }
        } while (std::next_permutation(id.begin(), id.end()));
        CAPTURE(outcomes[0]);
        CAPTURE(outcomes[1]);
        if (c.touching) {
            CHECK(outcomes[0] > 0);
            CHECK(outcomes[1] > 0);
        } else {
            CHECK(outcomes[0] == 0);
        }
    }
}

TEST_CASE("triangle_intersection_segment: generic pairs without shared ids have a segment exactly when they meet")
{
    Random random(157);
    int meeting = 0;
    for (int i = 0; i < 3000; ++i) {
        const std::vector<Vec3> x = random_points(random, 9);
        const auto [t0, t1] = triangle_pair(random, 0, 9);
        CAPTURE(i);
        CAPTURE(show(x));
        const auto segment = checked_segment(x, t0, t1);
        const bool meet = closed_triangles_meet(x, t0, t1);
        CHECK(segment.has_value() == meet);
        meeting += meet;
    }
    CHECK(meeting > 200);
    CHECK(meeting < 2800);
}

TEST_CASE("triangle_intersection_segment: on degenerate pairs the ends are well formed and match edge_crosses_triangle")
{
    // Coplanar overlaps, edges through vertices and edges, vertices on
    // triangles: checked_segment checks that nothing throws, that a segment
    // implies the closed triangles meet, and that its ends are sorted,
    // distinct and exactly the crossings edge_crosses_triangle reports.
    Random random(163);
    std::array<int, 3> with_segment{}; // by number of shared corners
    for (int i = 0; i < 6000; ++i) {
        const size_t kind = static_cast<size_t>(i) % DEGENERATE_KINDS.size();
        const int shared = (i / static_cast<int>(DEGENERATE_KINDS.size())) % 3;
        const std::vector<Vec3> x = degenerate_points(random, 9, kind);
        const auto [t0, t1] = triangle_pair(random, shared, 9);
        CAPTURE(i);
        CAPTURE(DEGENERATE_KINDS[kind]);
        CAPTURE(show(x));
        with_segment[static_cast<size_t>(shared)] += checked_segment(x, t0, t1).has_value();
    }
    CHECK(with_segment[0] > 100);
    CHECK(with_segment[1] > 50);
    CHECK(with_segment[2] == 0);
}

TEST_CASE("triangle_intersection_segment: a shared vertex is one end of the segment and a shared edge means none")
{
    Random random(167);
    int with_segment = 0;
    for (int i = 0; i < 3000; ++i) {
        const bool generic = i % 2 == 0;
        const std::vector<Vec3> x =
            generic ? random_points(random, 8)
                    : degenerate_points(random, 8, static_cast<size_t>(i / 2) % DEGENERATE_KINDS.size());
        CAPTURE(i);
        CAPTURE(show(x));
        {
            const auto [t0, t1] = triangle_pair(random, 1, 8);
            const auto segment = checked_segment(x, t0, t1);
            int32_t shared_vertex = -1;
            for (const int32_t v : t0)
                if (is_corner(v, t1))
                    shared_vertex = v;
            if (segment) {
                ++with_segment;
                // Sorted: the crossing edge (opposite the shared vertex), then the loop vertex.
                const SegmentEnd& crossing = (*segment)[0];
                const SegmentEnd& loop = (*segment)[1];
                CHECK(crossing.kind == SegmentEnd::Kind::EDGE_CROSSING);
                CHECK(loop.kind == SegmentEnd::Kind::LOOP_VERTEX);
                CHECK(loop.a == shared_vertex);
                CHECK(crossing.a != shared_vertex);
                CHECK(crossing.b != shared_vertex);
            }
            // Generic triangles meet beyond the shared vertex exactly when
            // the perturbed ones do.
            if (generic)
                CHECK(segment.has_value() ==
                      mesh_triangles_intersect(t0, {x[t0[0]], x[t0[1]], x[t0[2]]}, t1, {x[t1[0]], x[t1[1]], x[t1[2]]}));
        }
        {
            const auto [t0, t1] = triangle_pair(random, 2, 8);
            CHECK_FALSE(checked_segment(x, t0, t1).has_value());
            // The same triangle, in any corner order, is not an intersection either.
            CHECK_FALSE(checked_segment(x, t0, reordered(t0, CORNER_ORDERS[static_cast<size_t>(i) % 6])).has_value());
        }
    }
    CHECK(with_segment > 300);
}

TEST_CASE("triangle_intersection_segment: the shortcut for coplanar triangles that are apart gives the perturbed answer")
{
    // Coplanar points on small integer grids, in an axis plane and in the
    // tilted plane z = x - 2 y (exact, so every orient3d is exactly zero):
    // touching, overlapping, degenerate and apart pairs. Where the
    // certificate holds the closed triangles must not meet (beyond a shared
    // vertex), and the answer must be the perturbed test's in every case.
    Random random(173);
    std::array<int, 3> apart{}, tried{};
    for (int i = 0; i < 6000; ++i) {
        const bool tilted = i % 2 == 1;
        const int shared = (i / 2) % 3;
        std::vector<Vec3> x(9);
        for (Vec3& v : x) {
            v = grid_point(random, -3, 3);
            v.z() = tilted ? v.x() - 2 * v.y() : 0.0;
        }
        const auto [t0, t1] = triangle_pair(random, shared, 9);
        CAPTURE(i);
        CAPTURE(show(x));
        const std::array<Vec3, 3> p0{x[t0[0]], x[t0[1]], x[t0[2]]}, p1{x[t1[0]], x[t1[1]], x[t1[2]]};
        ++tried[static_cast<size_t>(shared)];
        if (coplanar_triangles_apart(x, t0, t1)) {
            ++apart[static_cast<size_t>(shared)];
            CHECK_FALSE(mesh_triangles_intersect(t0, p0, t1, p1));
            CHECK_FALSE(perturbed_intersection_segment(x, t0, t1).has_value());
        }
        CHECK(triangle_intersection_segment(x, t0, t1) == perturbed_intersection_segment(x, t0, t1));
    }
    // The certificate holds often enough to matter, never with a shared edge.
    CHECK(apart[0] > tried[0] / 5);
    CHECK(apart[1] > tried[1] / 5);
    CHECK(apart[2] == 0);
}

TEST_CASE("coplanar_triangles_apart: every pair of a flat sheet that shares at most a vertex is certified")
{
    // A flat regular sheet has neighbours at every angle a triangle fan
    // offers, including corners exactly opposite each other; none touches
    // another beyond a shared vertex, so the certificate must hold for all.
    // Regular and jittered.
    for (const double jitter : {0.0, 0.2}) {
        HandkerchiefOptions options;
        options.n = 6;
        options.jitter = jitter;
        const Mesh sheet = generate_handkerchief(options);
        int pairs = 0;
        for (size_t a = 0; a < sheet.triangles.size(); ++a)
            for (size_t b = a + 1; b < sheet.triangles.size(); ++b) {
                if (shared_corners(sheet.triangles[a], sheet.triangles[b]) > 1)
                    continue;
                CAPTURE(jitter);
                CAPTURE(a);
                CAPTURE(b);
                CHECK(coplanar_triangles_apart(sheet.x, sheet.triangles[a], sheet.triangles[b]));
                ++pairs;
            }
        CHECK(pairs > 2000);
    }
}

TEST_CASE("triangle_intersection_segment: swapping the triangles flips crossed and reordering corners changes nothing")
{
    // Each segment end is one decision about one edge and one triangle, so
    // the answer may not depend on the order the pair or its corners come in.
    const auto swapped = [](std::optional<std::array<SegmentEnd, 2>> segment) {
        if (segment) {
            for (SegmentEnd& end : *segment)
                if (end.kind == SegmentEnd::Kind::EDGE_CROSSING)
                    end.crossed = static_cast<uint8_t>(1 - end.crossed);
            std::sort(segment->begin(), segment->end());
        }
        return segment;
    };
    Random random(173);
    int with_segment = 0;
    for (int i = 0; i < 1500; ++i) {
        const size_t kind = static_cast<size_t>(i) % DEGENERATE_KINDS.size();
        const int shared = (i / static_cast<int>(DEGENERATE_KINDS.size())) % 2;
        const std::vector<Vec3> x = i % 7 == 0 ? random_points(random, 9) : degenerate_points(random, 9, kind);
        const auto [t0, t1] = triangle_pair(random, shared, 9);
        CAPTURE(i);
        CAPTURE(show(x));
        CAPTURE(show(t0));
        CAPTURE(show(t1));
        const auto reference = triangle_intersection_segment(x, t0, t1);
        CAPTURE(show(reference));
        CHECK(show(triangle_intersection_segment(x, t1, t0)) == show(swapped(reference)));
        for (const auto& order0 : CORNER_ORDERS)
            for (const auto& order1 : CORNER_ORDERS)
                CHECK(show(triangle_intersection_segment(x, reordered(t0, order0), reordered(t1, order1))) ==
                      show(reference));
        with_segment += reference.has_value();
    }
    CHECK(with_segment > 100);
}

// ---- crossing_side_of_plane -------------------------------------------------

TEST_CASE("crossing_side_of_plane: random doubles match the exact rational oracle")
{
    // Edges that cross t's plane (the ends on opposite sides), at scales
    // where the floating-point filter decides and where products under- or
    // overflow and the exact path must.
    Random random(179);
    std::array<int, 3> signs{};
    for (int i = 0; i < 4000; ++i) {
        // One scale for all points, or (mode 7) a scale per point.
        const size_t mode = static_cast<size_t>(i) % 8;
        std::vector<Vec3> x = random_points(random, 10);
        for (Vec3& v : x)
            v *= std::ldexp(1.0, mode < 7 ? std::array<int, 7>{0, 0, -300, -170, 60, 170, 200}[mode]
                                          : uniform_int(random, -250, 250));
        const std::vector<int32_t> id = distinct_ids(random, 8, 10);
        const int32_t p = id[0], q = id[1];
        const Tri t{id[2], id[3], id[4]};
        // s shares corners with t or with the edge now and then.
        const Tri s = i % 4 == 0   ? Tri{id[2], id[3], id[5]}
                      : i % 4 == 1 ? Tri{id[5], p, id[6]}
                                   : Tri{id[5], id[6], id[7]};
        if (!crosses_plane(x, p, q, t))
            continue;
        CAPTURE(i);
        CAPTURE(show(x));
        CAPTURE(p);
        CAPTURE(q);
        CAPTURE(show(t));
        CAPTURE(show(s));
        const Sign expected = oracle_crossing_side(x, p, q, t, s);
        CHECK(crossing_side_of_plane(x, p, q, t, s) == expected);
        // The same point and plane named differently.
        CHECK(crossing_side_of_plane(x, q, p, {t[1], t[2], t[0]}, s) == expected);
        CHECK(crossing_side_of_plane(x, p, q, {t[0], t[2], t[1]}, s) == expected);
        CHECK(crossing_side_of_plane(x, p, q, t, {s[0], s[2], s[1]}) == flipped(expected));
        ++signs[static_cast<size_t>(static_cast<int>(expected) + 1)];
    }
    CHECK(signs[0] > 500);
    CHECK(signs[2] > 500);
}

TEST_CASE("crossing_side_of_plane: crossing points next to s's plane match the oracle")
{
    // X is the rounded crossing of a line and a plane both built through a
    // chosen point c, and s's plane is built through c too, then nudged by a
    // few ulps: orient3d(s, X) is tiny and the filter has to give up.
    Random random(181);
    std::array<int, 3> signs{};
    for (int i = 0; i < 1500; ++i) {
        // Far from the origin now and then, so that differences cancel.
        const Vec3 c = random.vec3(-1, 1) * (i % 3 == 0 ? 1024.0 : 1.0);
        const Vec3 d = random.vec3(-1, 1), u = random.vec3(-1, 1), v = random.vec3(-1, 1);
        const Vec3 e = random.vec3(-1, 1), f = random.vec3(-1, 1);
        const double k = random.uniform(0.25, 4);
        std::vector<Vec3> x{c + d, c - k * d, c + u, c + v, c - u - v, c + e, c + f, c - e - f};
        // Nudge one of s's corners by up to 4 ulps in one coordinate.
        double& nudged = x[5 + random.next() % 3][static_cast<Eigen::Index>(random.next() % 3)];
        for (int step = uniform_int(random, -4, 4); step != 0; step += step > 0 ? -1 : 1)
            nudged = std::nextafter(nudged, step > 0 ? INFINITY : -INFINITY);
        // An exact rescaling keeps the near-degeneracy and moves it to where
        // products underflow (2^-200) or nearly overflow (2^150).
        for (Vec3& point : x) point *= std::ldexp(1.0, std::array<int, 4>{0, 0, -200, 150}[static_cast<size_t>(i) % 4]);
        const Tri t{2, 3, 4}, s{5, 6, 7};
        if (!crosses_plane(x, 0, 1, t))
            continue;
        CAPTURE(i);
        CAPTURE(show(x));
        const Sign expected = oracle_crossing_side(x, 0, 1, t, s);
        CHECK(crossing_side_of_plane(x, 0, 1, t, s) == expected);
        CHECK(crossing_side_of_plane(x, 1, 0, {4, 2, 3}, {6, 7, 5}) == expected);
        ++signs[static_cast<size_t>(static_cast<int>(expected) + 1)];
    }
    CHECK(signs[0] > 100);
    CHECK(signs[2] > 100);
}

TEST_CASE("crossing_side_of_plane: an edge ending on t's plane crosses it at that end")
{
    // Integer points: p on the plane z = 0 of t, q off it, so X = p exactly
    // and the answer is the plain orient3d(s, p), an oracle that needs no
    // line-plane algebra.
    Random random(193);
    std::array<int, 3> signs{};
    for (int i = 0; i < 2000; ++i) {
        std::vector<Vec3> x;
        for (int k = 0; k < 8; ++k) x.push_back(grid_point(random, -2, 2));
        for (const size_t k : {0, 2, 3, 4}) x[k].z() = 0; // p = 0 and t = (2, 3, 4) on z = 0
        if (x[1].z() == 0)
            x[1].z() = 1;
        const Tri t{2, 3, 4}, s{5, 6, 7};
        if (orient3d(x[2], x[3], x[4], x[1]) == Sign::ZERO)
            continue; // t degenerate: no plane
        CAPTURE(i);
        CAPTURE(show(x));
        const Sign expected = orient3d(x[5], x[6], x[7], x[0]);
        CHECK(crossing_side_of_plane(x, 0, 1, t, s) == expected);
        CHECK(crossing_side_of_plane(x, 1, 0, t, s) == expected);
        CHECK(oracle_crossing_side(x, 0, 1, t, s) == expected);
        ++signs[static_cast<size_t>(static_cast<int>(expected) + 1)];
    }
    CHECK(signs[0] > 100);
    CHECK(signs[1] > 100);
    CHECK(signs[2] > 100);
}

TEST_CASE("crossing_side_of_plane: exact zeros")
{
    Random random(191);
    // Dyadic points (multiples of 2^-10 below 2^4) so that every sum below is
    // exact: the line through p, q, the plane of t and the plane of s all pass
    // exactly through c, which is then the crossing point, on s's plane.
    const auto dyadic = [&random]() -> Vec3 {
        const double first = uniform_int(random, -8192, 8192), second = uniform_int(random, -8192, 8192);
        return Vec3(first, second, uniform_int(random, -8192, 8192)) * 0x1p-10;
    };
    for (int i = 0; i < 1000; ++i) {
        const Vec3 c = dyadic(), d = dyadic(), u = dyadic(), v = dyadic(), e = dyadic(), f = dyadic();
        const double k = uniform_int(random, 1, 4);
        const std::vector<Vec3> x{c + d, c - k * d, c + u, c + v, c - u - v, c + e, c + f, c - e - f};
        CAPTURE(i);
        CAPTURE(show(x));
        REQUIRE(oracle_crossing_side(x, 0, 1, {2, 3, 4}, {5, 6, 7}) == Sign::ZERO);
        CHECK(crossing_side_of_plane(x, 0, 1, {2, 3, 4}, {5, 6, 7}) == Sign::ZERO);
        CHECK(crossing_side_of_plane(x, 1, 0, {3, 4, 2}, {7, 5, 6}) == Sign::ZERO);
    }
    // By hand: the crossing (1, 1, 0) of a vertical edge and z = 0, with s's
    // plane through it, through one of the edge's ends, or through neither.
    {
        const std::vector<Vec3> x{Vec3(1, 1, -1), Vec3(1, 1, 3), Vec3(0, 0, 0), Vec3(4, 0, 0), Vec3(0, 4, 0),
                                  Vec3(1, 1, 0), Vec3(5, 2, 7), Vec3(-3, 1, 2), Vec3(1, 1, 5), Vec3(1, 7, 2)};
        CHECK(crossing_side_of_plane(x, 0, 1, {2, 3, 4}, {5, 6, 7}) == Sign::ZERO);
        CHECK(crossing_side_of_plane(x, 0, 1, {2, 3, 4}, {0, 6, 7}) ==
              oracle_crossing_side(x, 0, 1, {2, 3, 4}, {0, 6, 7}));
        CHECK(crossing_side_of_plane(x, 0, 1, {2, 3, 4}, {0, 6, 7}) != Sign::ZERO);
        // s = the plane x = 1 contains the whole edge.
        CHECK(crossing_side_of_plane(x, 0, 1, {2, 3, 4}, {5, 8, 9}) == Sign::ZERO);
        // s = z = 0 itself (t's plane).
        CHECK(crossing_side_of_plane(x, 0, 1, {2, 3, 4}, {3, 4, 2}) == Sign::ZERO);
    }
    // An edge in t's plane, or parallel to it, has no single crossing point.
    for (int i = 0; i < 1000; ++i) {
        std::vector<Vec3> x;
        for (int k = 0; k < 6; ++k) x.push_back(grid_point(random, -3, 3));
        const Vec3 &a = x[0], &b = x[1], &c = x[2];
        const auto in_plane = [&]() -> Vec3 {
            return a + uniform_int(random, -2, 2) * (b - a) + uniform_int(random, -2, 2) * (c - a);
        };
        const Vec3 p = in_plane(), q = in_plane(), offset = grid_point(random, -2, 2);
        x.insert(x.end(), {p, q, p + offset, q + offset});
        CAPTURE(i);
        CAPTURE(show(x));
        CHECK(crossing_side_of_plane(x, 6, 7, {0, 1, 2}, {3, 4, 5}) == Sign::ZERO);
        CHECK(crossing_side_of_plane(x, 8, 9, {0, 1, 2}, {3, 4, 5}) == Sign::ZERO);
        CHECK(oracle_crossing_side(x, 8, 9, {0, 1, 2}, {3, 4, 5}) == Sign::ZERO);
    }
}

} // TEST_SUITE
