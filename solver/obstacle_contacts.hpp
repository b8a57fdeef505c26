#pragma once
// The contacts of a cloth with the obstacles at the start of a step, as
// planes for the implicit solve (ImplicitSolver::set_contact_planes): each
// free cloth vertex that is near an obstacle (within its own reach, twice
// the separation plus its inertial motion, plus how far its closest
// obstacle point moves over the step: a fast obstacle is seen before it
// arrives) and whose inertial motion x + dt v + dt^2 g would bring it within
// twice the separation of that point gets the plane through the point
// (moved by the obstacle over the step) along the vertex's closest-point
// direction, offset by the separation. Collision handling after the solve stays the
// guarantee; the planes only let the solve see what it will stop.

#include "geometry/broad_phase.hpp"
#include "geometry/types.hpp"
#include "solver/implicit_solver.hpp"

#include <memory>
#include <span>
#include <vector>

namespace finesse {

class ObstacleContacts {
public:
    /// `triangles` index the obstacles' vertices (all obstacles in one
    /// numbering, as their positions are passed to find()).
    explicit ObstacleContacts(std::vector<Tri> triangles);
    ~ObstacleContacts();

    /// The planes of one cloth: positions x, velocities v, `free` per vertex
    /// (1 if it moves), against the obstacles at their start and end
    /// positions; `separation` (metres, >= 0) is the cloth-obstacle one.
    std::vector<ContactPlane> find(std::span<const Vec3> x, std::span<const Vec3> v, std::span<const uint8_t> free,
                                   const std::vector<Vec3>& obstacle_x0, const std::vector<Vec3>& obstacle_x1,
                                   double dt, const Vec3& gravity, double separation);

    /// Obstacle trees built so far (kept while the obstacles do not move).
    int32_t trees_built() const { return trees_built_; }

private:
    std::vector<Tri> triangles_;
    std::unique_ptr<BoxTree> tree_;
    std::vector<Vec3> tree_x_;  ///< obstacle positions the tree was built at
    int32_t trees_built_ = 0;
};

} // namespace finesse
