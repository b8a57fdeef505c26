#pragma once
// A vertex pull across panels (thesis Appendix A): when the subject of a
// pull is a world vertex on a seam, its uv copies in the other panels move
// with it, so that the seam stays where the pulled copy takes it.
//
// Each copy's uv fan is abstracted to a sector form: only its span (the
// angle from its right to its left extreme edge, looking out from the
// centre, counter-clockwise in the triangles' winding) matters. The sectors
// are put side by side around the vertex in the order the panels meet in
// 3D and scaled by k so that they fill 360 degrees: k = 360 / (sum of the
// spans), each other sector growing by the same allowance on both sides
// (eq. A.1), the pulled copy's sector by allowances that keep the pull's
// angle theta_0 from its right extreme edge in proportion (eqs. A.2, A.3).
// In that planar picture every copy moves the same length along the
// pull's direction: in its own uv, at the angle theta_i from its fan's left
// extreme edge (eqs. A.4, A.5, and their generalisation to any number of
// panels: theta_i = k theta_0 - lambda_i, lambda_i the angle of sector i's
// left extreme edge in the picture).
//
// Where the thesis is silent, finesse chooses:
// - A vertex on the garment's border (the panels' fans meet in a chain
//   that does not close around it) has no 360 degrees to fill: k = 1, and
//   the sectors on both sides of the pulled copy's are placed by their
//   spans as they are. Its planar counterpart is a border vertex, whose
//   pull moves it the same way.
// - Copies in one panel (a sleeve sewn into a tube, the two ends of a
//   dart's legs) are sectors as copies in two panels are, each fan in the
//   panel's uv. (A dart's centre pulled along a leg is Appendix B:
//   dart_companions.) A copy whose fan is not one chain (a bow tie) has no
//   sector form: no pull is planned (std::nullopt), and ESEF counts the
//   subject as a seam skip.
//
// On an intrinsically planar mesh (the spans sum to 360 degrees, or the
// vertex is on the border) k = 1 and each copy moves exactly as the same
// point of the uncut panel would, carried into the copy's own uv by the
// rigid map between the two panels' uv (tests/dch/seam_pull.cpp).
#include "geometry/mesh.hpp"
#include "geometry/topology.hpp"

#include <cstdint>
#include <optional>
#include <vector>

namespace finesse {

/// A uv vertex that moves with an operation on another one: a copy of the
/// subject in another panel (Appendix A), a dart's leg (Appendix B) or a
/// fan vertex moved out to make the subject's fan convex (Appendix C). At
/// an operation's scale s a copy or leg sits at its design uv plus
/// (1 - s) * length * direction; a convexifying move is made whole at once
/// (`whole`) and eases home with the revokes (Esef).
struct CompanionMove {
    int32_t uv = -1;   ///< the companion's uv vertex
    Vec2 direction;    ///< unit, in the companion's panel's uv
    double length = 0; ///< the subject's design distance to its target (a copy, a leg), or the move (whole)
    bool whole = false;

    /// The companion's uv with `share` of its move made (1: all of it).
    Vec2 at(const Mesh& mesh, double share = 1.0) const { return mesh.uv_original[uv] + share * length * direction; }
};

/// The companions of a pull of uv vertex `subject` toward uv vertex
/// `target` (a neighbour in its fan), from the design uv (uv_original):
/// every other uv copy of the subject's world vertex, in the order the
/// fans meet around it. Empty when the world vertex has one uv vertex;
/// std::nullopt when a copy has no sector form (see above).
std::optional<std::vector<CompanionMove>> seam_companions(const Mesh& mesh, const Topology& topology,
                                                          int32_t subject, int32_t target);

/// A pull of a fan centre `subject` toward `target` along a dart's seam
/// (thesis Appendix B): `target` is one of several uv vertices of one world
/// vertex in the subject's panel (the dart's two legs end there, sewn), and
/// the subject's fan holds another of them. Pulling the centre toward one
/// leg would stretch the other, so the centre stays and every such copy in
/// its fan moves toward it by the same length (the subject's design
/// distance to `target`, at most the copy's own distance to the subject).
/// std::nullopt when `target` ends no dart's leg in the subject's fan.
std::optional<std::vector<CompanionMove>> dart_companions(const Mesh& mesh, const Topology& topology, int32_t subject,
                                                          int32_t target);

} // namespace finesse
