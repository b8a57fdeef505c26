#include "geometry/triangle_intersection.hpp"

#include "geometry/predicates.hpp"

#include <algorithm>

namespace finesse {

namespace {

/// The axis projection that drops coordinate k (an exact operation). It is
/// one-to-one on a plane (or line) through the input exactly when the plane
/// does not contain the k axis direction. Every plane misses at least one
/// axis direction, so of the three projections at least one is one-to-one on
/// any coplanar configuration; an incidence that holds in 3D holds in all
/// three projections (they are linear). Hence, for coplanar input, "holds in
/// all three projections" is the same as "holds in 3D", which lets the
/// coplanar cases below avoid choosing a projection.
Vec2 project(const Vec3& v, int k)
{
    switch (k) {
    case 0: return {v.y(), v.z()};
    case 1: return {v.z(), v.x()};
    default: return {v.x(), v.y()};
    }
}

bool same_or_zero(Sign s, Sign reference) { return s == Sign::ZERO || s == reference; }

int compare(double x, double y) { return (x > y) - (x < y); }

/// Closed 2D segments [p, q] and [r, s] share a point (any may be a point).
/// Each segment's ends not strictly on one side of the other's line is
/// enough unless all four points are collinear; then the coordinate ranges
/// must overlap in both axes (one of which parametrises the common line).
bool segments_meet_2d(const Vec2& p, const Vec2& q, const Vec2& r, const Vec2& s)
{
    const Sign o1 = orient2d(p, q, r), o2 = orient2d(p, q, s);
    if (o1 == o2 && o1 != Sign::ZERO)
        return false;
    const Sign o3 = orient2d(r, s, p), o4 = orient2d(r, s, q);
    if (o3 == o4 && o3 != Sign::ZERO)
        return false;
    if (o1 != Sign::ZERO || o2 != Sign::ZERO || o3 != Sign::ZERO || o4 != Sign::ZERO)
        return true;
    for (int i = 0; i < 2; ++i) {
        const double lo = std::max(std::min(p[i], q[i]), std::min(r[i], s[i]));
        const double hi = std::min(std::max(p[i], q[i]), std::max(r[i], s[i]));
        if (lo > hi)
            return false;
    }
    return true;
}

/// p in the closed 2D triangle (a, b, c) of nonzero orientation o.
bool point_in_triangle_2d(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c, Sign o)
{
    return same_or_zero(orient2d(a, b, p), o) && same_or_zero(orient2d(b, c, p), o) &&
           same_or_zero(orient2d(c, a, p), o);
}

/// Closed 2D segment against a closed 2D triangle of nonzero orientation o:
/// if they meet, an end lies inside or the segment crosses the boundary.
bool segment_meets_triangle_2d(const Vec2& p, const Vec2& q, const Vec2& a, const Vec2& b, const Vec2& c, Sign o)
{
    return point_in_triangle_2d(p, a, b, c, o) || point_in_triangle_2d(q, a, b, c, o) ||
           segments_meet_2d(p, q, a, b) || segments_meet_2d(p, q, b, c) || segments_meet_2d(p, q, c, a);
}

/// x - s lies on the closed ray from s through u (2D). A zero direction is
/// on every ray; a zero ray (u = s) holds only the zero direction. Collinear
/// nonzero vectors point the same way iff their coordinates have the same
/// signs, which are exact comparisons.
bool on_ray_2d(const Vec2& s, const Vec2& u, const Vec2& x)
{
    if (x == s)
        return true;
    if (u == s || orient2d(s, u, x) != Sign::ZERO)
        return false;
    return compare(x.x(), s.x()) == compare(u.x(), s.x()) && compare(x.y(), s.y()) == compare(u.y(), s.y());
}

/// x - s lies in the closed cone spanned by u - s and v - s (2D). A proper
/// corner: x is on the inner side of both rays (or on them). Otherwise the
/// cone is a ray, a line (opposite rays) or the origin: the union of the two
/// rays.
bool in_cone_2d(const Vec2& s, const Vec2& u, const Vec2& v, const Vec2& x)
{
    const Sign o = orient2d(s, u, v);
    if (o != Sign::ZERO)
        return same_or_zero(orient2d(s, u, x), o) && same_or_zero(orient2d(s, x, v), o);
    return on_ray_2d(s, u, x) || on_ray_2d(s, v, x);
}

/// x - s lies in the corner of triangle (s, t1, t2) at s, the cone spanned
/// by t1 - s and t2 - s: near s the triangle coincides with s + that cone.
/// The cone and x - s span at most a plane iff orient3d is zero; then the
/// three projections decide (see project()).
bool direction_in_corner(const Vec3& s, const Vec3& t1, const Vec3& t2, const Vec3& x)
{
    if (orient3d(s, t1, t2, x) != Sign::ZERO)
        return false;
    for (int k = 0; k < 3; ++k)
        if (!in_cone_2d(project(s, k), project(t1, k), project(t2, k), project(x, k)))
            return false;
    return true;
}

/// The edge [s, x] meets triangle (s, t1, t2) at a point other than s: its
/// intersection with the triangle is a convex set containing s, so this
/// holds iff points just past s towards x are inside, i.e. x - s is in the
/// triangle's corner at s.
bool edge_leaves_into(const Vec3& s, const Vec3& x, const Vec3& t1, const Vec3& t2)
{
    return x != s && direction_in_corner(s, t1, t2, x);
}

bool point_on_segment(const Vec3& x, const Vec3& p, const Vec3& q) { return segments_meet(p, q, x, x); }

/// Triangles (s, a1, a2) and (s, b1, b2) meet somewhere other than s.
bool meet_beyond_vertex(const std::array<Vec3, 3>& a, const std::array<Vec3, 3>& b)
{
    const auto edges_of_first_meet_second = [](const std::array<Vec3, 3>& t, const std::array<Vec3, 3>& other) {
        const Vec3& s = t[0];
        if (edge_leaves_into(s, t[1], other[1], other[2]) || edge_leaves_into(s, t[2], other[1], other[2]))
            return true;
        // The opposite edge through s (degenerate t) is the union of the two
        // edges at s, tested already; otherwise it cannot meet other at s.
        return !point_on_segment(s, t[1], t[2]) &&
               segment_meets_triangle(t[1], t[2], other[0], other[1], other[2]);
    };
    return edges_of_first_meet_second(a, b) || edges_of_first_meet_second(b, a);
}

/// Edge [si, x] meets triangle (si, so, t) at a point outside E = [si, so].
bool edge_meets_beyond_edge(const Vec3& si, const Vec3& so, const Vec3& x, const Vec3& t)
{
    if (point_on_segment(x, si, so))  // the edge lies in E
        return false;
    if (point_on_segment(so, si, x))  // the edge contains E; beyond it is (so, x]
        return edge_leaves_into(so, x, si, t);
    return edge_leaves_into(si, x, so, t);  // the edge meets E only at si
}

/// Triangles (s1, s2, a) and (s1, s2, b) meet outside [s1, s2].
bool meet_beyond_edge(const std::array<Vec3, 3>& a, const std::array<Vec3, 3>& b)
{
    return edge_meets_beyond_edge(a[0], a[1], a[2], b[2]) || edge_meets_beyond_edge(a[1], a[0], a[2], b[2]) ||
           edge_meets_beyond_edge(b[0], b[1], b[2], a[2]) || edge_meets_beyond_edge(b[1], b[0], b[2], a[2]);
}

/// A corner of less than 180 degrees at s, spanned by u - s and v - s with
/// orientation o (nonzero), holds x - s (closed).
bool in_proper_corner_2d(const Vec2& s, const Vec2& u, const Vec2& v, Sign o, const Vec2& x)
{
    return same_or_zero(orient2d(s, u, x), o) && same_or_zero(orient2d(s, x, v), o);
}

/// Some edge line of triangle t (orientation o, nonzero) has the three
/// points of `other` strictly on its far side.
bool edge_line_separates_2d(const std::array<Vec2, 3>& t, Sign o, const std::array<Vec2, 3>& other)
{
    const Sign far = o == Sign::POSITIVE ? Sign::NEGATIVE : Sign::POSITIVE;
    for (int i = 0; i < 3; ++i) {
        const Vec2 &p = t[i], &q = t[(i + 1) % 3];
        if (orient2d(p, q, other[0]) == far && orient2d(p, q, other[1]) == far && orient2d(p, q, other[2]) == far)
            return true;
    }
    return false;
}

} // namespace

bool segments_meet(const Vec3& p, const Vec3& q, const Vec3& r, const Vec3& s)
{
    if (orient3d(p, q, r, s) != Sign::ZERO)
        return false;
    for (int k = 0; k < 3; ++k)
        if (!segments_meet_2d(project(p, k), project(q, k), project(r, k), project(s, k)))
            return false;
    return true;
}

bool segment_meets_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c)
{
    const Sign sp = orient3d(a, b, c, p), sq = orient3d(a, b, c, q);
    if (sp == sq && sp != Sign::ZERO)
        return false;
    if (sp != Sign::ZERO || sq != Sign::ZERO) {
        // The triangle is proper and the segment's line crosses its plane at
        // one point of the segment; it is in the closed triangle iff the line
        // does not pass strictly on opposite sides of two edges (the signed
        // volumes of the line with each edge).
        const Sign e0 = orient3d(p, q, a, b), e1 = orient3d(p, q, b, c), e2 = orient3d(p, q, c, a);
        const bool positive = e0 == Sign::POSITIVE || e1 == Sign::POSITIVE || e2 == Sign::POSITIVE;
        const bool negative = e0 == Sign::NEGATIVE || e1 == Sign::NEGATIVE || e2 == Sign::NEGATIVE;
        return !(positive && negative);
    }
    // All five points coplanar, or the triangle degenerate. A projection in
    // which the triangle keeps nonzero area is one-to-one on its plane.
    for (int k = 0; k < 3; ++k) {
        const Vec2 pa = project(a, k), pb = project(b, k), pc = project(c, k);
        const Sign o = orient2d(pa, pb, pc);
        if (o != Sign::ZERO)
            return segment_meets_triangle_2d(project(p, k), project(q, k), pa, pb, pc, o);
    }
    // Collinear (or coincident) vertices: the triangle is the union of its
    // edges.
    return segments_meet(p, q, a, b) || segments_meet(p, q, b, c) || segments_meet(p, q, c, a);
}

bool triangles_meet(const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0, const Vec3& b1, const Vec3& b2)
{
    // Cheap rejection: one triangle strictly on one side of the other's plane.
    const auto strictly_one_side = [](const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& q0, const Vec3& q1,
                                      const Vec3& q2) {
        const Sign s0 = orient3d(p0, p1, p2, q0);
        return s0 != Sign::ZERO && orient3d(p0, p1, p2, q1) == s0 && orient3d(p0, p1, p2, q2) == s0;
    };
    if (strictly_one_side(a0, a1, a2, b0, b1, b2) || strictly_one_side(b0, b1, b2, a0, a1, a2))
        return false;
    return segment_meets_triangle(a0, a1, b0, b1, b2) || segment_meets_triangle(a1, a2, b0, b1, b2) ||
           segment_meets_triangle(a2, a0, b0, b1, b2) || segment_meets_triangle(b0, b1, a0, a1, a2) ||
           segment_meets_triangle(b1, b2, a0, a1, a2) || segment_meets_triangle(b2, b0, a0, a1, a2);
}

bool mesh_triangles_intersect(const std::array<int32_t, 3>& ia, const std::array<Vec3, 3>& a,
                              const std::array<int32_t, 3>& ib, const std::array<Vec3, 3>& b)
{
    // match[i]: the corner of b with a's id ia[i], or -1.
    std::array<int, 3> match{-1, -1, -1};
    int shared = 0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (ia[i] == ib[j] && match[i] < 0) {
                match[i] = j;
                ++shared;
            }
    if (shared == 0)
        return triangles_meet(a[0], a[1], a[2], b[0], b[1], b[2]);
    if (shared == 3)
        return false;
    // Reorder both triangles so that the shared corners come first, in the
    // same order, and the others after. (Orientation is irrelevant here.)
    std::array<Vec3, 3> ra, rb;
    std::array<bool, 3> b_used{false, false, false};
    int n = 0;
    for (int i = 0; i < 3; ++i)
        if (match[i] >= 0) {
            ra[n] = a[i];
            rb[n] = b[match[i]];
            b_used[match[i]] = true;
            ++n;
        }
    for (int i = 0, m = n; i < 3; ++i)
        if (match[i] < 0)
            ra[m++] = a[i];
    for (int j = 0, m = n; j < 3; ++j)
        if (!b_used[j])
            rb[m++] = b[j];
    return shared == 1 ? meet_beyond_vertex(ra, rb) : meet_beyond_edge(ra, rb);
}

bool coplanar_triangles_apart(std::span<const Vec3> x, const std::array<int32_t, 3>& a,
                              const std::array<int32_t, 3>& b)
{
    // A projection in which b keeps its area is one-to-one on b's plane,
    // which holds a (see project()). The one dropping the largest
    // coordinate of b's normal (in floating point) is tried first.
    int first = 0;
    (x[b[1]] - x[b[0]]).cross(x[b[2]] - x[b[0]]).cwiseAbs().maxCoeff(&first);
    int k = -1;
    Sign ob = Sign::ZERO;
    for (int i = 0; i < 3 && ob == Sign::ZERO; ++i) {
        k = (first + i) % 3;
        ob = orient2d(project(x[b[0]], k), project(x[b[1]], k), project(x[b[2]], k));
    }
    if (ob == Sign::ZERO)
        return false;
    std::array<Vec2, 3> pa, pb;
    for (int i = 0; i < 3; ++i) {
        pa[i] = project(x[a[i]], k);
        pb[i] = project(x[b[i]], k);
    }
    const Sign oa = orient2d(pa[0], pa[1], pa[2]);

    int shared = 0, ia = -1, ib = -1;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (a[i] == b[j]) {
                ++shared;
                ia = i;
                ib = j;
            }
    if (shared == 0)
        return edge_line_separates_2d(pb, ob, pa) || (oa != Sign::ZERO && edge_line_separates_2d(pa, oa, pb));
    if (shared > 1 || oa == Sign::ZERO)
        return false;
    // Each triangle's corner at s = a[ia] = b[ib] is spanned by its next two
    // corners in cyclic order, which keeps the triangle's orientation.
    const Vec2 &s = pa[ia], &a1 = pa[(ia + 1) % 3], &a2 = pa[(ia + 2) % 3];
    const Vec2 &b1 = pb[(ib + 1) % 3], &b2 = pb[(ib + 2) % 3];
    return !in_proper_corner_2d(s, a1, a2, oa, b1) && !in_proper_corner_2d(s, a1, a2, oa, b2) &&
           !in_proper_corner_2d(s, b1, b2, ob, a1) && !in_proper_corner_2d(s, b1, b2, ob, a2);
}

} // namespace finesse
