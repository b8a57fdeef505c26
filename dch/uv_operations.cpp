#include "dch/uv_operations.hpp"

#include "geometry/predicates.hpp"

#include <algorithm>
#include <array>

namespace finesse {

Vec2 operation_uv(const Mesh& mesh, int32_t subject, int32_t target, double scale)
{
    if (scale >= 1.0)
        return mesh.uv_original[subject]; // exactly home, not home up to rounding
    const Vec2& t = mesh.uv_original[target];
    return t + scale * (mesh.uv_original[subject] - t);
}

namespace {

/// Does every uv triangle around `subjects` (those not skipped) keep its
/// design orientation with each subject at `destination`?
template <class Skip>
bool keeps_orientation(const Mesh& mesh, std::span<const std::vector<int32_t>> uv_vertex_triangles,
                       std::span<const int32_t> subjects, const Vec2& destination, const Skip& skip)
{
    const auto is_subject = [&](int32_t u) { return std::find(subjects.begin(), subjects.end(), u) != subjects.end(); };
    for (const int32_t s : subjects)
        for (const int32_t t : uv_vertex_triangles[s]) {
            const Tri& tri = mesh.uv_triangles[t];
            if (skip(tri)) continue;
            std::array<Vec2, 3> p;
            for (int k = 0; k < 3; ++k) p[k] = is_subject(tri[k]) ? destination : mesh.uv_current[tri[k]];
            // Panels may be wound either way: compare with the design's sign.
            const Sign design = orient2d(mesh.uv_original[tri[0]], mesh.uv_original[tri[1]], mesh.uv_original[tri[2]]);
            if (orient2d(p[0], p[1], p[2]) != design || design == Sign::ZERO) return false;
        }
    return true;
}

} // namespace

bool passes_tit(const Mesh& mesh, std::span<const std::vector<int32_t>> uv_vertex_triangles,
                std::span<const int32_t> subjects, int32_t target)
{
    const auto is_subject = [&](int32_t u) { return std::find(subjects.begin(), subjects.end(), u) != subjects.end(); };
    // Triangles holding the target and a subject, or two subjects, collapse
    // onto the subject edge by construction.
    const auto collapses = [&](const Tri& tri) {
        const int moving = is_subject(tri[0]) + is_subject(tri[1]) + is_subject(tri[2]);
        return moving > 1 || tri[0] == target || tri[1] == target || tri[2] == target;
    };
    return keeps_orientation(mesh, uv_vertex_triangles, subjects, mesh.uv_current[target], collapses);
}

bool passes_tit_to(const Mesh& mesh, std::span<const std::vector<int32_t>> uv_vertex_triangles, int32_t subject,
                   const Vec2& destination, int32_t collapsing_with)
{
    const int32_t one[] = {subject};
    return keeps_orientation(mesh, uv_vertex_triangles, one, destination, [&](const Tri& tri) {
        return tri[0] == collapsing_with || tri[1] == collapsing_with || tri[2] == collapsing_with;
    });
}

} // namespace finesse
