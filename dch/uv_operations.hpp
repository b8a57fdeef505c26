#pragma once
// The uv-space operations of ESEF (thesis 4.2.1): vertex pull, triangle
// shrinkage, their revoke, and the triangle inversion test (TIT) that picks
// their targets. Each edits uv_current only; the world mesh follows through
// the physics (the rest shape is the uv shape).
//
// An operation moves its subject(s) on the segment toward the target's
// original uv: uv(s) = uv0(t) + scale (uv0(s) - uv0(t)), scale in (0, 1].
// Pulling or shrinking multiplies the scale by gamma (the distance after the
// operation is gamma times the distance before, thesis "edge shortening");
// a revoke divides it by gamma, never past 1 (the original uv).
#include "geometry/mesh.hpp"
#include "geometry/topology.hpp"

#include <cstdint>
#include <span>

namespace finesse {

/// Where an operation puts its subject: the target's original uv plus
/// `scale` times the subject's original offset from it.
Vec2 operation_uv(const Mesh& mesh, int32_t subject, int32_t target, double scale);

/// Triangle inversion test (thesis 4.2.1, Figure 4.4): with every subject
/// moved all the way onto the target's current uv, does every uv triangle
/// around the subjects keep the orientation it has in the design uv (exact
/// orient2d; a triangle collapsing to a segment fails)? Triangles holding the
/// target and a subject, or two subjects, collapse by construction and are
/// not tested. `subjects` and `target` are uv vertex ids of one panel.
/// `uv_vertex_triangles[u]` lists the triangles using uv vertex u.
bool passes_tit(const Mesh& mesh, std::span<const std::vector<int32_t>> uv_vertex_triangles,
                std::span<const int32_t> subjects, int32_t target);

/// The TIT of a pull's companion copy (thesis Appendices A and B,
/// dch/seam_pull.hpp), in its panel's own uv: with `subject` moved all the
/// way to `destination`, does every uv triangle around it keep its design
/// orientation? Triangles holding `collapsing_with` (a dart's centre, which
/// the copy moves onto; -1 for none) collapse by construction and are not
/// tested.
bool passes_tit_to(const Mesh& mesh, std::span<const std::vector<int32_t>> uv_vertex_triangles, int32_t subject,
                   const Vec2& destination, int32_t collapsing_with = -1);

} // namespace finesse
