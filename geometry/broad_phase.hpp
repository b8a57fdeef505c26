#pragma once
// Broad phase: which boxes overlap, by the simultaneous traversal of two
// bounding volume hierarchies (or of one with itself), reported
// deterministically whatever the threads did.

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
/// order (for a caller that sorts what it makes of
/// them anyway; the set is the same).
enum class PairOrder { SORTED, ANY };

/// Receives overlapping pairs in batches, concurrently from several threads.
using PairVisitor = std::function<void(std::span<const IndexPair>)>;

/// A node of a BoxTree: the box of the primitives `BoxTree::order()[first,
/// first + count)`. The nodes are in depth-first order: an inner node's
/// left child is the next node and `right` its right child; a leaf has
/// `right` = -1 and at most BoxTree::LEAF_SIZE primitives.
struct BoxTreeNode {
    Aabb box;
    int32_t first = 0, count = 0, right = -1;
    bool leaf() const { return right < 0; }
};

/// A bounding volume hierarchy over a set of boxes it owns, built once and
/// queried many times: collision handling keeps a static obstacle's tree
/// for the whole scene and a cloth's for a whole step.
///
/// It is a linear BVH (Lauterbach et al. 2009, "Fast BVH construction on
/// GPUs"; the split search of Karras 2012, "Maximizing
/// parallelism in the construction of BVHs, octrees, and k-d trees"): the
/// boxes are sorted by the Morton code of their centres, quantized to 2^10
/// cells per axis of the centres' bounding box, ties by index, and each
/// range of that order is split where the highest bit in which its first
/// and last codes differ changes (in the middle when they are equal), down
/// to leaves of at most LEAF_SIZE boxes. The build depends on the boxes
/// alone (never on the threads), and a node's box is the exact union of its
/// boxes in doubles, so a query tests exactly the boxes themselves: no pair
/// is missed or made up by rounding.
class BoxTree {
public:
    static constexpr int32_t LEAF_SIZE = 4;

    /// Throws finesse::Error when a box has a coordinate that is not finite
    /// or there are 2^31 boxes or more (both are broken contracts: the
    /// callers make their boxes from checked positions).
    explicit BoxTree(std::vector<Aabb> boxes);

    const std::vector<Aabb>& boxes() const { return boxes_; }
    std::size_t size() const { return boxes_.size(); }

    /// The hierarchy (empty when there are no boxes; the root is node 0).
    const std::vector<BoxTreeNode>& nodes() const { return nodes_; }
    /// The box indices in leaf order: a node holds order()[first, first + count).
    const std::vector<int32_t>& order() const { return order_; }
    /// boxes()[order()[k]] for each k, kept side by side for the traversal.
    const std::vector<Aabb>& sorted_boxes() const { return sorted_; }

private:
    int32_t build(int32_t first, int32_t end, const std::vector<uint64_t>& keys);

    std::vector<Aabb> boxes_;
    std::vector<BoxTreeNode> nodes_;
    std::vector<int32_t> order_;
    std::vector<Aabb> sorted_;
};

/// Calls `visit` with every pair (i, j), i < j, of overlapping boxes of one
/// tree, in batches, concurrently from several threads, in any order. Each
/// pair comes once: the traversal meets a pair of boxes only at the node
/// where their root paths part (or in their common leaf), once
/// (tests/geometry/broad_phase.cpp checks it). For a caller that turns the
/// pairs into something else as they come (no list of pairs is made).
void visit_overlapping_pairs(const BoxTree& tree, const PairVisitor& visit);

/// The same for every pair (i, j) with a's box i overlapping b's box j.
void visit_overlapping_pairs(const BoxTree& a, const BoxTree& b, const PairVisitor& visit);

/// Every pair (i, j), i < j, of overlapping boxes of one tree, sorted (or,
/// with PairOrder::ANY, in any order).
std::vector<IndexPair> overlapping_pairs(const BoxTree& tree, PairOrder order = PairOrder::SORTED);

/// The pairs of overlapping_pairs(tree, order) that `keep` keeps, tested as
/// the threads find them (concurrently: `keep` must be safe to call so).
std::vector<IndexPair> overlapping_pairs_if(const BoxTree& tree, const std::function<bool(const IndexPair&)>& keep,
                                            PairOrder order = PairOrder::SORTED);

/// Every pair (i, j) with a's box i overlapping b's box j, sorted (or, with
/// PairOrder::ANY, in any order).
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
