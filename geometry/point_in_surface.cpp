#include "geometry/point_in_surface.hpp"

#include "geometry/broad_phase.hpp"
#include "geometry/predicates.hpp"
#include "geometry/random.hpp"
#include "geometry/triangle_intersection.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <map>
#include <stdexcept>

namespace finesse {
namespace {

/// What one ray does at one triangle.
enum class Crossing { NONE, CROSSES, DEGENERATE, STARTS_ON };

/// The segment [p, q] against triangle (a, b, c), where q lies outside the
/// surface's bounding box (so q is on no triangle).
Crossing segment_crossing(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c)
{
    const Sign side_p = orient3d(a, b, c, p), side_q = orient3d(a, b, c, q);
    if (side_p == Sign::ZERO) {
        if (segment_meets_triangle(p, p, a, b, c)) return Crossing::STARTS_ON;
        // p in the plane, off the triangle: the segment meets the plane only
        // at p, unless it lies in the plane.
        if (side_q != Sign::ZERO) return Crossing::NONE;
        return segment_meets_triangle(p, q, a, b, c) ? Crossing::DEGENERATE : Crossing::NONE;
    }
    // q is outside the box, so where the segment touches the plane at q it
    // is off the triangle.
    if (side_q == Sign::ZERO || side_q == side_p) return Crossing::NONE;
    // The segment crosses the plane: through the triangle's interior when the
    // line (p, q) passes each edge on the same side.
    const std::array<Sign, 3> s{orient3d(p, q, a, b), orient3d(p, q, b, c), orient3d(p, q, c, a)};
    bool positive = false, negative = false, zero = false;
    for (Sign v : s) (v == Sign::POSITIVE ? positive : v == Sign::NEGATIVE ? negative : zero) = true;
    if (positive && negative) return Crossing::NONE;
    return zero ? Crossing::DEGENERATE : Crossing::CROSSES;
}

/// What one ray says: the side by parity, unless it was degenerate (then
/// only ON_SURFACE is meaningful).
struct RayAnswer {
    bool degenerate = false;
    PointSide side = PointSide::OUTSIDE;
};

template <typename Triangles>
RayAnswer count_crossings(const Vec3& p, const Vec3& q, std::span<const Vec3> x, std::span<const Tri> triangles,
                          const Triangles& candidates)
{
    bool odd = false;
    RayAnswer answer;
    for (int32_t t : candidates) {
        const Tri& tri = triangles[t];
        switch (segment_crossing(p, q, x[tri[0]], x[tri[1]], x[tri[2]])) {
        case Crossing::STARTS_ON: return {false, PointSide::ON_SURFACE};
        case Crossing::DEGENERATE: answer.degenerate = true; break;
        case Crossing::CROSSES: odd = !odd; break;
        case Crossing::NONE: break;
        }
    }
    // A degenerate ray still finds a point on the surface (above), but its
    // parity is meaningless.
    answer.side = odd ? PointSide::INSIDE : PointSide::OUTSIDE;
    return answer;
}

/// The far end of the ray from p (in the box) along the unit `direction`:
/// farther from p than any point of the box, so outside it. Only its being
/// outside matters (the parity is the same for every such end); the extra
/// metre keeps a point-sized box from giving an end on the box.
Vec3 far_end(const Vec3& p, const Vec3& direction, const Aabb& box)
{
    constexpr double EXTRA_REACH = 1.0;  // metres
    const double reach = (box.hi - box.lo).norm() + (p - box.lo).norm() + (p - box.hi).norm() + EXTRA_REACH;
    return p + reach * direction;
}

bool outside_box(const Vec3& p, const Aabb& box)
{
    return (p.array() < box.lo.array()).any() || (p.array() > box.hi.array()).any();
}

/// How many pseudo-random directions point_side_brute_force tries after the
/// six axis directions before it gives up (each fails only on a set of
/// measure zero, so reaching the limit means broken input).
constexpr int RANDOM_DIRECTIONS = 64;
constexpr uint64_t DIRECTION_SEED = 0x5eed;

struct AllTriangles {
    int32_t n;
    struct Iterator {
        int32_t i;
        int32_t operator*() const { return i; }
        Iterator& operator++() { return ++i, *this; }
        bool operator!=(const Iterator& o) const { return i != o.i; }
    };
    Iterator begin() const { return {0}; }
    Iterator end() const { return {n}; }
};

PointSide brute_force(const Vec3& point, std::span<const Vec3> x, std::span<const Tri> triangles, const Aabb& box)
{
    if (outside_box(point, box)) return PointSide::OUTSIDE;
    const AllTriangles all{static_cast<int32_t>(triangles.size())};
    const std::array<Vec3, 6> axes{Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitZ()};
    for (const Vec3& d : axes) {
        const RayAnswer a = count_crossings(point, far_end(point, d, box), x, triangles, all);
        if (!a.degenerate || a.side == PointSide::ON_SURFACE) return a.side;
    }
    Random random(DIRECTION_SEED);
    for (int k = 0; k < RANDOM_DIRECTIONS; ++k) {
        // A direction from the cube [-1, 1]^3, skipping the near-zero ones
        // that normalise badly (any cut-off well above round-off would do).
        constexpr double SHORTEST_DIRECTION = 0.1;
        Vec3 d = random.vec3(-1, 1);
        if (d.norm() < SHORTEST_DIRECTION) continue;
        const RayAnswer a = count_crossings(point, far_end(point, d.normalized(), box), x, triangles, all);
        if (!a.degenerate || a.side == PointSide::ON_SURFACE) return a.side;
    }
    throw std::runtime_error("point_sides: no ray in general position found (non-finite input?)");
}

Aabb surface_box(std::span<const Vec3> x, std::span<const Tri> triangles)
{
    std::vector<Vec3> used;
    used.reserve(3 * triangles.size());
    for (const Tri& t : triangles)
        for (int32_t v : t) used.push_back(x[v]);
    return bounding_box(used);
}

void require_closed(std::span<const Tri> triangles)
{
    if (!is_closed_surface(triangles))
        throw std::invalid_argument("point_sides: the surface is not closed (an edge in an odd number of triangles)");
}

} // namespace

bool is_closed_surface(std::span<const Tri> triangles)
{
    std::map<EdgeKey, int32_t> uses;
    for (const Tri& t : triangles)
        for (int k = 0; k < 3; ++k) ++uses[edge_key(t[k], t[(k + 1) % 3])];
    return std::all_of(uses.begin(), uses.end(), [](const auto& e) { return e.second % 2 == 0; });
}

PointSide point_side_brute_force(const Vec3& point, std::span<const Vec3> x, std::span<const Tri> triangles)
{
    require_closed(triangles);
    return brute_force(point, x, triangles, surface_box(x, triangles));
}

std::vector<PointSide> point_sides(std::span<const Vec3> points, std::span<const Vec3> x,
                                   std::span<const Tri> triangles)
{
    require_closed(triangles);
    std::vector<PointSide> sides(points.size(), PointSide::OUTSIDE);
    if (triangles.empty() || points.empty()) return sides;
    const Aabb box = surface_box(x, triangles);
    // +x rays from the points in the box (the others are outside), each to
    // beyond the box: thin boxes for the broad phase.
    std::vector<std::size_t> in_box;
    for (std::size_t i = 0; i < points.size(); ++i)
        if (!outside_box(points[i], box)) in_box.push_back(i);
    std::vector<Vec3> ends;
    std::vector<Aabb> ray_boxes;
    for (std::size_t i : in_box) {
        ends.push_back(far_end(points[i], Vec3::UnitX(), box));
        const std::array<Vec3, 2> segment{points[i], ends.back()};
        ray_boxes.push_back(bounding_box(segment));
    }
    std::vector<Aabb> triangle_boxes;
    triangle_boxes.reserve(triangles.size());
    for (const Tri& t : triangles) {
        const std::array<Vec3, 3> corners{x[t[0]], x[t[1]], x[t[2]]};
        triangle_boxes.push_back(bounding_box(corners));
    }
    // Sorted by ray: the candidates of ray r are the run [first[r], first[r + 1]).
    const std::vector<IndexPair> candidates = overlapping_pairs(ray_boxes, triangle_boxes);
    std::vector<std::size_t> first(in_box.size() + 1, 0);
    for (const IndexPair& c : candidates) ++first[static_cast<std::size_t>(c.first) + 1];
    for (std::size_t r = 0; r < in_box.size(); ++r) first[r + 1] += first[r];
    tbb::parallel_for(std::size_t(0), in_box.size(), [&](std::size_t r) {
        std::vector<int32_t> mine;
        for (std::size_t k = first[r]; k < first[r + 1]; ++k) mine.push_back(candidates[k].second);
        const Vec3& p = points[in_box[r]];
        const RayAnswer a = count_crossings(p, ends[r], x, triangles, mine);
        sides[in_box[r]] = a.degenerate && a.side != PointSide::ON_SURFACE ? brute_force(p, x, triangles, box) : a.side;
    });
    return sides;
}

} // namespace finesse
