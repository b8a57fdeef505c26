#include "dch/loop_bending.hpp"

#include "geometry/error.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace finesse {

std::vector<uint8_t> loop_bending_core(const IntersectionPaths& paths, const Topology& topology, int32_t rings)
{
    if (rings < 1) throw Error("loop_bending_core: rings must be >= 1, not " + std::to_string(rings));
    std::vector<int32_t> frontier;
    for (const Intersection& i : paths.intersections)
        if (i.type != IntersectionType::BLI) frontier.insert(frontier.end(), i.loop_vertices.begin(), i.loop_vertices.end());
    if (frontier.empty()) return {};  // a clean or BLI-only step costs no pass over the mesh
    std::vector<uint8_t> core(static_cast<std::size_t>(topology.vertex_triangles.rows()), 0);
    // Ring k + 1's triangles have a corner within k edges of a loop vertex.
    mark_rings(topology, std::move(frontier), rings - 1, core);
    return core;
}

LoopBendingSchedule::LoopBendingSchedule(double base, double growth, int32_t patience, double max)
    : base_(base), growth_(growth), max_(max), patience_(patience)
{
    if (!(base >= 1) || !(max >= base) || !std::isfinite(max))
        throw Error("LoopBendingSchedule: need 1 <= base <= max, finite (base " + std::to_string(base) + ", max " +
                    std::to_string(max) + ")");
    if (!(growth >= 1) || !std::isfinite(growth))
        throw Error("LoopBendingSchedule: growth must be a finite number >= 1, not " + std::to_string(growth));
    if (patience < 1) throw Error("LoopBendingSchedule: patience must be >= 1, not " + std::to_string(patience));
}

double LoopBendingSchedule::next(int64_t pairs)
{
    if (fewest_ < 0 || pairs < fewest_) {
        fewest_ = pairs;
        stalled_ = 0;
        return base_;
    }
    ++stalled_;
    double factor = base_;
    for (int32_t k = 0; k < stalled_ / patience_ && factor < max_; ++k) factor *= growth_;
    return std::min(factor, max_);
}

std::vector<int32_t> loop_bending_hinges(std::span<const Hinge> hinges, std::span<const uint8_t> core, int32_t offset)
{
    std::vector<int32_t> boosted;
    if (core.empty()) return boosted;
    // A hinge's four vertices are the corners of its two triangles.
    for (std::size_t h = 0; h < hinges.size(); ++h)
        if (std::any_of(hinges[h].v.begin(), hinges[h].v.end(), [&](int32_t v) { return core[offset + v] != 0; }))
            boosted.push_back(static_cast<int32_t>(h));
    return boosted;
}

} // namespace finesse
