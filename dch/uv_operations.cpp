#include "dch/uv_operations.hpp"

#include "geometry/predicates.hpp"

#include <algorithm>

namespace finesse {

Vec2 operation_uv(const Mesh& mesh, int32_t subject, int32_t target, double scale)
{
    if (scale >= 1.0)
        return mesh.uv_original[subject]; // exactly home, not home up to rounding
    const Vec2& t = mesh.uv_original[target];
    return t + scale * (mesh.uv_original[subject] - t);
}

bool passes_tit(const Mesh& mesh, std::span<const std::vector<int32_t>> uv_vertex_triangles,
                std::span<const int32_t> subjects, int32_t target)
{
    const auto is_subject = [&](int32_t u) { return std::find(subjects.begin(), subjects.end(), u) != subjects.end(); };
    const Vec2& extremity = mesh.uv_current[target];
    for (const int32_t s : subjects)
        for (const int32_t t : uv_vertex_triangles[s]) {
            const Tri& tri = mesh.uv_triangles[t];
            int moving = 0;
            bool holds_target = false;
            std::array<Vec2, 3> p;
            for (int k = 0; k < 3; ++k) {
                const bool subject = is_subject(tri[k]);
                moving += subject;
                holds_target |= tri[k] == target;
                p[k] = subject ? extremity : mesh.uv_current[tri[k]];
            }
            if (holds_target || moving > 1)
                continue; // collapses onto the subject edge by construction
            // Panels may be wound either way: compare with the design's sign.
            const Sign design = orient2d(mesh.uv_original[tri[0]], mesh.uv_original[tri[1]], mesh.uv_original[tri[2]]);
            if (orient2d(p[0], p[1], p[2]) != design || design == Sign::ZERO)
                return false;
        }
    return true;
}

} // namespace finesse
