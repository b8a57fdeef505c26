#pragma once
// The broad phase of collision handling: the vertex-face and edge-edge pairs
// that may come within their separation during a step, found once per step
// and kept up to date while the response changes the end positions.
//
// Each primitive (cloth and obstacle vertex, edge and triangle) has one box
// swept over x0 -> x1, so each pair is produced exactly once, by the overlap
// of its two primitives' boxes, not once per pair of triangles holding them
// (the duplication "representative triangles" remove, Curtis, Tamstorf and
// Manocha 2008; here no pair of triangles is enumerated at all). A static
// obstacle's trees are built once and kept while its positions stay the
// same; the cloth's are built at the start of each step. When the response
// moves an end position x1 so far that a primitive's box no longer holds
// its motion, the box grows to hold it and only the grown primitives are
// queried again (against the step's trees and the boxes grown so far).

#include "geometry/broad_phase.hpp"
#include "geometry/types.hpp"
#include "solver/collision_candidate.hpp"
#include "solver/pair_policy.hpp"

#include <array>
#include <memory>
#include <span>
#include <vector>

namespace finesse {

/// What the broad phase did in one step (part of the collision report).
struct CandidateReport {
    int64_t vertex_face = 0, edge_edge = 0;  ///< candidates of the step, including those added later
    int64_t grown_primitives = 0;            ///< primitive boxes grown after the response moved x1
    int64_t added = 0;                       ///< candidates the grown boxes added
    int32_t obstacle_trees_built = 0;        ///< obstacle BVHs (re)built this step; 0: all reused
    int32_t requeries = 0;                   ///< updates that rebuilt the cloth's trees and queried them whole
};

class CollisionCandidates {
public:
    /// The numbering of CollisionHandler: vertices [0, cloth_vertices) and
    /// triangles [0, cloth_triangles) are cloth, the rest obstacles'.
    /// `thickness` (metres, > 0) is the cloth-cloth separation, and
    /// `obstacle_thickness` (>= 0) the separation of every cloth-obstacle
    /// pair. Cloth boxes are grown by half the larger of the thickness and
    /// the policy's max_separation(), obstacle boxes by what that leaves of
    /// the obstacle thickness: every pair that comes within its separation
    /// during the step is a candidate.
    /// `reach_allowance` (>= BASE_REACH_ALLOWANCE): how far a free cloth
    /// vertex's box reaches beyond its motion at the start of a step, in
    /// cloth inflations. More means more candidates and fewer updates; the
    /// pairs base_boxes_overlap() passes are candidates either way.
    CollisionCandidates(const std::vector<Tri>& triangles, int32_t cloth_triangles, int32_t cloth_vertices,
                        double thickness, double obstacle_thickness,
                        double reach_allowance = BASE_REACH_ALLOWANCE);
    ~CollisionCandidates();
    CollisionCandidates(CollisionCandidates&&) noexcept;
    CollisionCandidates& operator=(CollisionCandidates&&) noexcept;

    /// The obstacles' trees for their motion over the coming step: x0 and
    /// x1 hold the positions of the obstacle vertices only (vertex
    /// cloth_vertices + k at k). Kept when they are those of the motion the
    /// trees already are of (a static obstacle's, for the whole run),
    /// built otherwise. start_step calls it with the step's positions;
    /// calling it before (beside the cloth's solve, which does not touch
    /// the obstacles) takes the build off the collision node's path.
    void prepare_obstacles(std::span<const Vec3> x0, std::span<const Vec3> x1);

    /// Starts a step: the candidates of the motion x0 -> x1, each once. Pairs
    /// of immovable vertices only (inverse mass 0) and cloth-cloth pairs
    /// the policy does not defend are left out; triangles the policy leaves
    /// out take no part (nor do vertices and edges all of whose triangles
    /// are left out).
    void start_step(const std::vector<Vec3>& x0, const std::vector<Vec3>& x1, const std::vector<double>& inverse_mass,
                    const PairPolicy& policy);

    /// After the end positions of `moved` cloth vertices changed: grows the
    /// boxes that no longer hold their primitive's motion and appends the
    /// pairs they now reach (sorted among themselves), so that the list
    /// again holds every pair whose boxes overlap. Returns how many were added.
    std::size_t update(std::span<const int32_t> moved, const std::vector<Vec3>& x0, const std::vector<Vec3>& x1,
                       const std::vector<double>& inverse_mass, const PairPolicy& policy);

    /// The step's candidates, then each update's additions. The step's are
    /// ordered by kind (cloth vertex-cloth triangle, cloth vertex-obstacle
    /// triangle, obstacle vertex-cloth triangle, cloth edge-cloth edge,
    /// cloth edge-obstacle edge), then by their two primitives' ids: the same
    /// list whatever the thread count.
    const std::vector<CollisionCandidate>& candidates() const { return candidates_; }

    /// Sorts candidate indices into pair order: the order of the step's
    /// candidates had every later addition been there from the start (by
    /// kind, then by the two primitives' ids). The response works through
    /// pairs in this order, so its result depends on which pairs are near
    /// or colliding, never on when the broad phase found them (its box
    /// allowances, its updates and requeries).
    void sort_in_pair_order(std::vector<int32_t>& indices) const;

    /// Calls f(k) for each candidate k (index into candidates()) holding vertex i.
    template <class F>
    void for_each_of_vertex(int32_t i, F&& f) const
    {
        for (int32_t j = vertex_offsets_[i]; j < vertex_offsets_[i + 1]; ++j) f(vertex_candidates_[j]);
        if (!added_of_vertex_.empty())
            for (const int32_t k : added_of_vertex_[i]) f(k);
    }

    const CandidateReport& report() const { return report_; }

    /// Whether candidate k's two sides overlap in their base boxes: the
    /// boxes the step would have started with at the base allowance (each
    /// free cloth vertex's motion x0 -> x1 grown by BASE_REACH_ALLOWANCE
    /// times the cloth inflation, a side's box the union of its vertices'
    /// grown by its inflation, cloth or obstacle), to the bit. Every box of
    /// the step holds its base box, so the pairs that pass are the
    /// candidates a start at the base allowance has, however far the boxes
    /// reached: the response asks this, not whether a pair is in the list,
    /// so that its result does not depend on the reach. x0 and x1: the
    /// motion the step started with (for the obstacle vertices).
    bool base_boxes_overlap(int32_t k, const std::vector<Vec3>& x0, const std::vector<Vec3>& x1) const;

    /// How far beyond the box of its motion a free cloth vertex's box
    /// reaches at the start of a step at least (see the constructor), per
    /// axis: this many times the cloth inflation. The response may move its
    /// end that far without the list growing (the obstacle contact planes
    /// of the solve keep such moves small).
    static constexpr double BASE_REACH_ALLOWANCE = 1.0;

private:
    struct Primitives;
    struct Step;
    /// The candidate of the overlapping slots of kind `kind`'s two sets, if
    /// the pair is one: no shared vertex, something movable, and (unless
    /// `policy` is null: then its separations are left unset) defended.
    bool make_candidate(int kind, const IndexPair& slots, const std::vector<double>& inverse_mass,
                        const PairPolicy* policy, CollisionCandidate& c) const;
    /// The box a cloth vertex's motion reaches with `allowance` inflations around it.
    Aabb reach(const Vec3& x0, const Vec3& x1, double allowance) const;
    void index_vertices();
    /// The keys of every pair of overlapping boxes of the five kinds (in
    /// the current trees) that can make a candidate (make_candidate without
    /// a policy), and with `unknown_only` that the step has not considered
    /// yet: sorted, unique, whatever the threads did.
    void overlapping_keys(const std::vector<double>& inverse_mass, bool unknown_only,
                          std::vector<uint64_t>& keys);
    /// Appends a candidate the step's start did not have (indexed by vertex,
    /// counted in the report).
    void append(const CollisionCandidate& c, uint64_t key);
    /// update() when many boxes grew: the cloth's trees rebuilt of the current
    /// boxes, and every overlapping pair not yet considered added.
    std::size_t requery(const std::vector<double>& inverse_mass, const PairPolicy& policy);
    /// Whether the pair with this key was considered this step (it is a
    /// candidate, or the policy left it out, as it would again).
    bool known(uint64_t key) const;

    int32_t cloth_triangles_, cloth_vertices_;
    int32_t vertex_count_ = 0;  ///< cloth and obstacle vertices of the current step
    double thickness_, obstacle_thickness_, reach_allowance_;
    double cloth_inflation_ = 0, obstacle_inflation_ = 0;  ///< metres, of the current step
    std::unique_ptr<Primitives> primitives_;
    std::unique_ptr<Step> step_;
    std::vector<CollisionCandidate> candidates_;
    std::vector<uint64_t> candidate_keys_;  ///< per candidate: its pair's key (kind, then the two slots)
    std::size_t start_candidates_ = 0;      ///< how many of candidates_ start_step made (in key order)
    std::vector<Aabb> reach_;  ///< per cloth vertex: the box its end position may take without growing, metres
    std::vector<Aabb> base_reach_;  ///< per cloth vertex: its reach with the base allowance (every box holds it)
    std::vector<int32_t> vertex_offsets_, vertex_candidates_;  ///< CSR: start candidates of each vertex
    std::vector<std::vector<int32_t>> added_of_vertex_;        ///< per vertex: candidates added since
    CandidateReport report_;
};

} // namespace finesse
