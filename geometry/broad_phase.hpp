#pragma once
// Broad phase: which boxes overlap, by Embree's BVH-BVH collision
// (rtcCollide), reported deterministically whatever the threads did.

#include "geometry/types.hpp"

#include <functional>
#include <span>
#include <utility>
#include <vector>

namespace finesse {

/// An axis-aligned box, metres.
struct Aabb {
    Vec3 lo = Vec3::Constant(0.0), hi = Vec3::Constant(0.0);

    bool overlaps(const Aabb& other) const
    {
        return (lo.array() <= other.hi.array()).all() && (other.lo.array() <= hi.array()).all();
    }
};

/// The box of `points`, grown by `inflation` (metres, >= 0) and then by one
/// ulp outward, so that rounding never shrinks it.
Aabb bounding_box(std::span<const Vec3> points, double inflation = 0.0);

/// Box of a triangle swept over a step (its corners at t0 and at t1).
Aabb swept_triangle_box(const Vec3& a_t0, const Vec3& b_t0, const Vec3& c_t0, const Vec3& a_t1, const Vec3& b_t1,
                        const Vec3& c_t1, double inflation);

using IndexPair = std::pair<int32_t, int32_t>;

/// How a broad-phase query returns its pairs: sorted and unique, or in any
/// order with possible repeats (for a caller that sorts what it makes of
/// them anyway; the set is the same).
enum class PairOrder { SORTED, ANY };

/// Receives overlapping pairs in batches, concurrently from several threads.
using PairVisitor = std::function<void(std::span<const IndexPair>)>;

/// An Embree BVH over a set of boxes it owns, built once and queried many
/// times: collision handling keeps a static obstacle's tree for the whole
/// scene and a cloth's for a whole step. Embree's BVHs are in floats: boxes
/// are rounded outward for it, and each pair it reports (some do not
/// overlap) is re-tested on the double boxes.
class BoxTree {
public:
    explicit BoxTree(std::vector<Aabb> boxes);
    ~BoxTree();
    BoxTree(const BoxTree&) = delete;
    BoxTree& operator=(const BoxTree&) = delete;

    const std::vector<Aabb>& boxes() const { return boxes_; }
    std::size_t size() const { return boxes_.size(); }

private:
    friend void visit_overlapping_pairs(const BoxTree& a, const BoxTree& b, const PairVisitor& visit);
    friend void visit_overlapping_pairs(const BoxTree& tree, const PairVisitor& visit);
    std::vector<Aabb> boxes_;
    void* scene_ = nullptr;  ///< RTCScene; null when there are no boxes
};

/// Calls `visit` with every pair (i, j), i < j, of overlapping boxes of one
/// tree, in batches, concurrently from several threads, in any order. Each
/// pair comes once: Embree's builders put every primitive of a user
/// geometry in exactly one leaf (no spatial splits), its traversal meets
/// each ordered pair of leaves once, and one order of each pair is kept
/// (tests/geometry/broad_phase.cpp checks it). For a caller that turns the
/// pairs into something else as they come (no list of pairs is made).
void visit_overlapping_pairs(const BoxTree& tree, const PairVisitor& visit);

/// The same for every pair (i, j) with a's box i overlapping b's box j.
void visit_overlapping_pairs(const BoxTree& a, const BoxTree& b, const PairVisitor& visit);

/// Every pair (i, j), i < j, of overlapping boxes of one tree, sorted (or,
/// with PairOrder::ANY, in any order and possibly repeated).
std::vector<IndexPair> overlapping_pairs(const BoxTree& tree, PairOrder order = PairOrder::SORTED);

/// The pairs of overlapping_pairs(tree, order) that `keep` keeps, tested as
/// the threads find them (concurrently: `keep` must be safe to call so).
std::vector<IndexPair> overlapping_pairs_if(const BoxTree& tree, const std::function<bool(const IndexPair&)>& keep,
                                            PairOrder order = PairOrder::SORTED);

/// Every pair (i, j) with a's box i overlapping b's box j, sorted (or, with
/// PairOrder::ANY, in any order and possibly repeated).
std::vector<IndexPair> overlapping_pairs(const BoxTree& a, const BoxTree& b, PairOrder order = PairOrder::SORTED);

/// Every pair (i, j), i < j, of overlapping boxes of one set, sorted (a tree
/// built for the one query).
std::vector<IndexPair> overlapping_pairs(std::span<const Aabb> boxes);

/// Every pair (i, j) with boxes_a[i] overlapping boxes_b[j], sorted.
std::vector<IndexPair> overlapping_pairs(std::span<const Aabb> boxes_a, std::span<const Aabb> boxes_b);

/// The same answers by testing every pair (the oracle for tests).
std::vector<IndexPair> overlapping_pairs_brute_force(std::span<const Aabb> boxes);
std::vector<IndexPair> overlapping_pairs_brute_force(std::span<const Aabb> boxes_a, std::span<const Aabb> boxes_b);

} // namespace finesse
