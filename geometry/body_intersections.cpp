#include "geometry/body_intersections.hpp"

#include "geometry/point_in_surface.hpp"
#include "geometry/triangle_intersection.hpp"

#include <tbb/parallel_for.h>

#include <array>
#include <cstdint>

namespace finesse {
namespace {

std::vector<Aabb> triangle_boxes(const TriangleSoup& mesh)
{
    std::vector<Aabb> boxes;
    boxes.reserve(mesh.triangles.size());
    for (const Tri& t : mesh.triangles) {
        const std::array<Vec3, 3> corners{mesh.x[t[0]], mesh.x[t[1]], mesh.x[t[2]]};
        boxes.push_back(bounding_box(corners));
    }
    return boxes;
}

/// The candidates for which `meets` holds, in their (sorted) order; tested
/// in parallel.
template <typename Meets>
std::vector<IndexPair> keep(const std::vector<IndexPair>& candidates, const Meets& meets)
{
    std::vector<uint8_t> hit(candidates.size(), 0);
    tbb::parallel_for(std::size_t(0), candidates.size(), [&](std::size_t k) { hit[k] = meets(candidates[k]); });
    std::vector<IndexPair> out;
    for (std::size_t k = 0; k < candidates.size(); ++k)
        if (hit[k]) out.push_back(candidates[k]);
    return out;
}

} // namespace

std::vector<IndexPair> intersecting_triangle_pairs(const TriangleSoup& a, const TriangleSoup& b)
{
    const std::vector<Aabb> boxes_a = triangle_boxes(a), boxes_b = triangle_boxes(b);
    return keep(overlapping_pairs(boxes_a, boxes_b), [&](const IndexPair& p) {
        const Tri &ta = a.triangles[p.first], &tb = b.triangles[p.second];
        return triangles_meet(a.x[ta[0]], a.x[ta[1]], a.x[ta[2]], b.x[tb[0]], b.x[tb[1]], b.x[tb[2]]);
    });
}

std::vector<IndexPair> self_intersecting_triangle_pairs(const TriangleSoup& mesh)
{
    const std::vector<Aabb> boxes = triangle_boxes(mesh);
    return keep(overlapping_pairs(boxes), [&](const IndexPair& p) {
        const Tri &ta = mesh.triangles[p.first], &tb = mesh.triangles[p.second];
        return mesh_triangles_intersect(ta, {mesh.x[ta[0]], mesh.x[ta[1]], mesh.x[ta[2]]}, tb,
                                        {mesh.x[tb[0]], mesh.x[tb[1]], mesh.x[tb[2]]});
    });
}

ClothBodyIntersections cloth_body_intersections(const TriangleSoup& cloth, const TriangleSoup& body)
{
    ClothBodyIntersections out;
    out.body_closed = is_closed_surface(body.triangles);
    if (out.body_closed) {
        const std::vector<PointSide> sides = point_sides(cloth.x, body.x, body.triangles);
        for (std::size_t v = 0; v < sides.size(); ++v)
            if (sides[v] != PointSide::OUTSIDE) out.inside_vertices.push_back(static_cast<int32_t>(v));
    }
    out.intersecting_pairs = intersecting_triangle_pairs(cloth, body);
    return out;
}

} // namespace finesse
