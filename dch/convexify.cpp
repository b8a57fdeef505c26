#include "dch/convexify.hpp"

#include "geometry/predicates.hpp"

#include <span>

namespace finesse {

std::optional<std::vector<CompanionMove>> convexify_fan(const Mesh& mesh, const Topology& topology, int32_t centre)
{
    if (!topology.uv_fan_simple[centre] || !topology.uv_fan_closed[centre]) return std::nullopt;
    const std::span<const int32_t> ring = topology.uv_fans[centre];
    const std::size_t n = ring.size();
    if (n < 3) return std::nullopt;
    const Vec2& c = mesh.uv_original[centre];
    std::vector<Vec2> p(n);
    for (std::size_t k = 0; k < n; ++k) p[k] = mesh.uv_original[ring[k]];
    const Sign winding = orient2d(c, p[0], p[1]);
    if (winding == Sign::ZERO) return std::nullopt;
    // Passes over the ring until it turns the fan's way everywhere.
    for (std::size_t pass = 0;; ++pass) {
        if (pass > 4 * n) return std::nullopt;  // a few passes do it; a ring still concave after so many is degenerate
        bool moved = false;
        for (std::size_t k = 0; k < n; ++k) {
            const Vec2& prev = p[(k + n - 1) % n];
            const Vec2& next = p[(k + 1) % n];
            const Sign turn = orient2d(prev, p[k], next);
            if (turn == winding || turn == Sign::ZERO) continue;
            // The ray c + t (p_k - c) meets the line through prev and next
            // at t* > 1 (p_k is on the centre's side of it).
            const Vec2 d = next - prev, ray = p[k] - c;
            const double denominator = cross2d(d, ray);
            if (denominator == 0) return std::nullopt;
            const double t = -cross2d(d, c - prev) / denominator;
            if (!(t > 1)) return std::nullopt;
            p[k] = c + (t * (1 + CONVEX_MARGIN)) * ray;
            moved = true;
        }
        if (!moved) break;
    }
    std::vector<CompanionMove> moves;
    for (std::size_t k = 0; k < n; ++k) {
        const Vec2 move = p[k] - mesh.uv_original[ring[k]];
        const double length = move.norm();
        if (length > 0) moves.push_back({ring[k], move / length, length, true});
    }
    return moves;
}

} // namespace finesse
