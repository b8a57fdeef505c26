#include "dch/loop_bending.hpp"

#include "geometry/error.hpp"

#include <algorithm>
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
