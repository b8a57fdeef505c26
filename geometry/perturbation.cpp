#include "geometry/perturbation.hpp"

#include "geometry/exact_orientation.hpp"
#include "geometry/triangle_intersection.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace finesse {

namespace {

/// One coefficient of the perturbed 4 x 4 determinant det[[x_r, y_r, z_r, 1]]:
/// the set S of perturbed entries (row, coordinate) it multiplies, at most
/// one per row and per column (the determinant is linear in each row and
/// each column, so no other products appear).
struct Coefficient {
    int count = 0;
    std::array<std::pair<int, int>, 3> entries{};
};

/// All coefficients, most significant first. Entry (r, j) carries
/// eps^(2^(3 r + j)), r the rank of the vertex id among the four, so the
/// term of set S is eps^(sum over S of 2^(3 r + j)): the order of
/// significance is the order of that sum, which is the bit mask of S read as
/// a number. Walking the masks upward visits the terms in order.
const std::vector<Coefficient>& coefficients()
{
    static const std::vector<Coefficient> all = [] {
        std::vector<Coefficient> result;
        for (int mask = 0; mask < (1 << 12); ++mask) {
            Coefficient term;
            int rows = 0, columns = 0;
            bool matching = true;
            for (int key = 0; key < 12 && matching; ++key) {
                if (!(mask & (1 << key)))
                    continue;
                const int r = key / 3, j = key % 3;
                if ((rows & (1 << r)) || (columns & (1 << j)))
                    matching = false;
                else {
                    rows |= 1 << r;
                    columns |= 1 << j;
                    term.entries[term.count++] = {r, j};
                }
            }
            if (matching)
                result.push_back(term);
        }
        return result;
    }();
    return all;
}

int sign_value(Sign s) { return static_cast<int>(s); }

/// Sign of one coefficient of det[[p_r, 1]] for the points in rank order:
/// the determinant with each perturbed row r replaced by the unit row e_j,
/// expanded along those rows into a signed complementary minor. The minor
/// keeps the column of ones: a 4 x 4 orientation, a 3 x 3 one of a
/// coordinate projection (an orient2d), a coordinate difference, or 1.
int coefficient_sign(const std::array<const Vec3*, 4>& p, const Coefficient& term)
{
    // The rows and columns still in the minor, in order (column 3 is the ones).
    std::array<int, 4> rows{0, 1, 2, 3}, columns{0, 1, 2, 3};
    int size = 4;
    int sign = 1;
    const auto remove = [&size](std::array<int, 4>& list, int value) {
        const int at = static_cast<int>(std::find(list.begin(), list.begin() + size, value) - list.begin());
        std::copy(list.begin() + at + 1, list.begin() + size, list.begin() + at);
        return at;
    };
    for (int k = 0; k < term.count; ++k) {
        const auto [r, j] = term.entries[k];
        if ((remove(rows, r) + remove(columns, j)) % 2 != 0)
            sign = -sign;
        --size;
    }
    switch (size) {
    case 4:
        // det[[a, 1], [b, 1], [c, 1], [d, 1]] = -det[b - a, c - a, d - a].
        return -sign * sign_value(orient3d(*p[0], *p[1], *p[2], *p[3]));
    case 3: {
        // det[[a_i, a_k, 1], ...] over the two kept coordinates i < k is
        // det[b - a, c - a] of the projection.
        const int i = columns[0], k = columns[1];
        const auto project = [&](int r) { return Vec2((*p[r])[i], (*p[r])[k]); };
        return sign * sign_value(orient2d(project(rows[0]), project(rows[1]), project(rows[2])));
    }
    case 2: {
        // det[[a_i, 1], [b_i, 1]] = a_i - b_i.
        const int i = columns[0];
        const double a = (*p[rows[0]])[i], b = (*p[rows[1]])[i];
        return sign * (a > b ? 1 : (a < b ? -1 : 0));
    }
    default:
        return sign;
    }
}

constexpr double UNIT_ROUNDOFF = 0x1p-53;
constexpr double UNDERFLOW_GUARD = 0x1p-1000;

Sign sign_of(int s) { return s > 0 ? Sign::POSITIVE : (s < 0 ? Sign::NEGATIVE : Sign::ZERO); }

bool shares_vertex(int32_t v, const std::array<int32_t, 3>& t) { return v == t[0] || v == t[1] || v == t[2]; }

/// The edge (p, q) crosses t, given the perturbed sides sp, sq of p and q
/// against t's plane: opposite sides, and the line pq passes inside t's
/// three edges (the three orientations of pq with t's edges agree).
bool crosses_given_sides(std::span<const Vec3> x, int32_t p, int32_t q, const std::array<int32_t, 3>& t, Sign sp,
                         Sign sq)
{
    if (sp == sq)
        return false;
    const Sign s0 = orient3d_perturbed(x, p, q, t[0], t[1]);
    return orient3d_perturbed(x, p, q, t[1], t[2]) == s0 && orient3d_perturbed(x, p, q, t[2], t[0]) == s0;
}

/// Triangles of one plane (exactly) that are apart with room to spare: no
/// perturbation can make them intersect, so the perturbed test is not
/// needed. A flat panel asks this of every pair of neighbouring triangles,
/// and each perturbed orientation of four coplanar points costs a walk over
/// lower-order terms; the planar certificate costs a few orient2d. Almost
/// every pair of a curved surface fails the first orient3d and goes on.
bool coplanar_and_apart(std::span<const Vec3> x, const std::array<int32_t, 3>& t0, const std::array<int32_t, 3>& t1)
{
    for (const int32_t v : t0)
        if (!shares_vertex(v, t1) && orient3d(x[t1[0]], x[t1[1]], x[t1[2]], x[v]) != Sign::ZERO)
            return false;
    return coplanar_triangles_apart(x, t0, t1);
}

[[noreturn]] void inconsistent(const char* what, std::size_t count)
{
    throw std::logic_error(std::string("triangle_intersection_segment: ") + what + " (" + std::to_string(count) +
                           " crossings); the perturbation should make this impossible");
}

} // namespace

Sign orient3d_perturbed(std::span<const Vec3> x, int32_t a, int32_t b, int32_t c, int32_t d)
{
    std::array<int32_t, 4> ids{a, b, c, d};
    // Sort the ids (a 4-element sorting network), counting transpositions.
    bool odd = false;
    const auto order = [&](int i, int j) {
        if (ids[i] > ids[j]) {
            std::swap(ids[i], ids[j]);
            odd = !odd;
        }
    };
    order(0, 1), order(2, 3), order(0, 2), order(1, 3), order(1, 2);
    if (ids[0] == ids[1] || ids[1] == ids[2] || ids[2] == ids[3])
        return Sign::ZERO;
    // The unperturbed determinant is the leading coefficient; only an exact
    // zero needs the others.
    if (const Sign s = orient3d(x[a], x[b], x[c], x[d]); s != Sign::ZERO)
        return s;
    const std::array<const Vec3*, 4> p{&x[ids[0]], &x[ids[1]], &x[ids[2]], &x[ids[3]]};
    const std::vector<Coefficient>& terms = coefficients();
    for (std::size_t k = 1; k < terms.size(); ++k) {
        const Coefficient& term = terms[k];
        if (const int s = coefficient_sign(p, term); s != 0) {
            // orient3d(sorted) = -det4(sorted); an odd sort flips it back.
            const int sorted = -s;
            return sign_of(odd ? -sorted : sorted);
        }
    }
    // The last coefficients are +-1 (three perturbed entries and the ones).
    throw std::logic_error("orient3d_perturbed: every coefficient vanished");
}

bool edge_crosses_triangle(std::span<const Vec3> x, int32_t p, int32_t q, const std::array<int32_t, 3>& t)
{
    if (shares_vertex(p, t) || shares_vertex(q, t))
        return false;
    return crosses_given_sides(x, p, q, t, orient3d_perturbed(x, t[0], t[1], t[2], p),
                               orient3d_perturbed(x, t[0], t[1], t[2], q));
}

std::optional<std::array<SegmentEnd, 2>> triangle_intersection_segment(std::span<const Vec3> x,
                                                                        const std::array<int32_t, 3>& t0,
                                                                        const std::array<int32_t, 3>& t1)
{
    if (coplanar_and_apart(x, t0, t1))
        return std::nullopt;
    return perturbed_intersection_segment(x, t0, t1);
}

std::optional<std::array<SegmentEnd, 2>> perturbed_intersection_segment(std::span<const Vec3> x,
                                                                         const std::array<int32_t, 3>& t0,
                                                                         const std::array<int32_t, 3>& t1)
{
    int shared = 0, shared_vertex = -1;
    for (const int32_t v : t0)
        if (shares_vertex(v, t1)) {
            ++shared;
            shared_vertex = v;
        }
    if (shared >= 2)
        return std::nullopt;

    const std::array<const std::array<int32_t, 3>*, 2> tri{&t0, &t1};
    // Sides of each triangle's vertices against the other's plane (ZERO for
    // the shared vertex, which lies on both planes).
    std::array<std::array<Sign, 3>, 2> side{};
    for (int k = 0; k < 2; ++k) {
        const auto& plane = *tri[1 - k];
        bool positive = false, negative = false;
        for (int i = 0; i < 3; ++i) {
            side[k][i] = orient3d_perturbed(x, plane[0], plane[1], plane[2], (*tri[k])[i]);
            positive |= side[k][i] == Sign::POSITIVE;
            negative |= side[k][i] == Sign::NEGATIVE;
        }
        if (!(positive && negative))
            return std::nullopt; // all of triangle k on one side of the other's plane
    }

    std::vector<SegmentEnd> ends;
    for (int k = 0; k < 2; ++k) {
        const auto& own = *tri[k];
        for (int i = 0; i < 3; ++i) {
            const int j = (i + 1) % 3;
            const int32_t p = own[i], q = own[j];
            if (p == shared_vertex || q == shared_vertex)
                continue; // an edge at the shared vertex only touches the other triangle there
            if (crosses_given_sides(x, p, q, *tri[1 - k], side[k][i], side[k][j]))
                ends.push_back({SegmentEnd::Kind::EDGE_CROSSING, std::min(p, q), std::max(p, q),
                                static_cast<uint8_t>(1 - k)});
        }
    }
    if (shared == 1) {
        if (ends.size() > 1)
            inconsistent("two crossings at a shared-vertex pair", ends.size());
        if (ends.empty())
            return std::nullopt;
        ends.push_back({SegmentEnd::Kind::LOOP_VERTEX, shared_vertex, -1, 0});
    } else if (ends.size() != 0 && ends.size() != 2) {
        inconsistent("an odd number of crossings", ends.size());
    }
    if (ends.empty())
        return std::nullopt;
    std::sort(ends.begin(), ends.end());
    return std::array<SegmentEnd, 2>{ends[0], ends[1]};
}

Sign crossing_side_of_plane(std::span<const Vec3> x, int32_t p, int32_t q, const std::array<int32_t, 3>& t,
                            const std::array<int32_t, 3>& s)
{
    // orient3d is affine in its last point, so with X = p + lambda (q - p) and
    // lambda = Ot(p) / (Ot(p) - Ot(q)):
    //   Os(X) = (Ot(p) Os(q) - Ot(q) Os(p)) / (Ot(p) - Ot(q)).
    const Orient3dEstimate tp = orient3d_estimate(x[t[0]], x[t[1]], x[t[2]], x[p]);
    const Orient3dEstimate tq = orient3d_estimate(x[t[0]], x[t[1]], x[t[2]], x[q]);
    const Orient3dEstimate sp = orient3d_estimate(x[s[0]], x[s[1]], x[s[2]], x[p]);
    const Orient3dEstimate sq = orient3d_estimate(x[s[0]], x[s[1]], x[s[2]], x[q]);
    const double numerator = tp.value * sq.value - tq.value * sp.value;
    const double denominator = tp.value - tq.value;
    const auto product_error = [](const Orient3dEstimate& a, const Orient3dEstimate& b) {
        return std::abs(a.value) * b.error + std::abs(b.value) * a.error + a.error * b.error;
    };
    const double numerator_error =
        (product_error(tp, sq) + product_error(tq, sp) +
         4.0 * UNIT_ROUNDOFF * (std::abs(tp.value * sq.value) + std::abs(tq.value * sp.value))) *
            (1.0 + 8.0 * UNIT_ROUNDOFF) +
        UNDERFLOW_GUARD;
    const double denominator_error =
        (tp.error + tq.error + 2.0 * UNIT_ROUNDOFF * std::abs(denominator)) * (1.0 + 8.0 * UNIT_ROUNDOFF) +
        UNDERFLOW_GUARD;
    // The comparisons fail for NaN or infinite estimates, which go exact.
    if (std::abs(numerator) > numerator_error && std::abs(denominator) > denominator_error)
        return sign_of((numerator > 0) == (denominator > 0) ? 1 : -1);

    const mpq_class etp = orient3d_rational(x[t[0]], x[t[1]], x[t[2]], x[p]);
    const mpq_class etq = orient3d_rational(x[t[0]], x[t[1]], x[t[2]], x[q]);
    const mpq_class esp = orient3d_rational(x[s[0]], x[s[1]], x[s[2]], x[p]);
    const mpq_class esq = orient3d_rational(x[s[0]], x[s[1]], x[s[2]], x[q]);
    const int n = sgn(mpq_class(etp * esq - etq * esp)), d = sgn(mpq_class(etp - etq));
    return sign_of(n * d);
}

} // namespace finesse
