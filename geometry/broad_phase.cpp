#include "geometry/broad_phase.hpp"

#include "geometry/error.hpp"
#include "geometry/radix_sort.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <string>

namespace finesse {
namespace {

/// A thread's kept pairs of one query, handed on when full.
struct Batch {
    static constexpr std::size_t CAPACITY = 256;
    std::array<IndexPair, CAPACITY> pairs;
    std::size_t size = 0;
};

/// Where one query's pairs go: the caller's visitor, through each thread's
/// batch (handing each leaf pair's handful on would cost a visitor call, and
/// the visitor's own per-thread lookup, per handful).
struct Visit {
    const PairVisitor& visit;
    uint64_t id;  ///< unique per query: which Visit a thread's cached batch belongs to
    tbb::enumerable_thread_specific<Batch> batches;

    explicit Visit(const PairVisitor& to) : visit(to), id(next_id++) {}

    /// The calling thread's batch (found in the per-thread table once per
    /// run of calls of one query on a thread).
    Batch& batch()
    {
        thread_local uint64_t cached_id = 0;
        thread_local Batch* cached = nullptr;
        if (cached_id != id) {
            cached = &batches.local();
            cached_id = id;
        }
        return *cached;
    }
    void add(Batch& batch, int32_t i, int32_t j)
    {
        batch.pairs[batch.size++] = IndexPair(i, j);
        if (batch.size == Batch::CAPACITY) {
            visit(std::span<const IndexPair>(batch.pairs.data(), batch.size));
            batch.size = 0;
        }
    }
    /// After the query: what the threads' batches still hold.
    void flush()
    {
        for (Batch& batch : batches)
            if (batch.size > 0) visit(std::span<const IndexPair>(batch.pairs.data(), batch.size));
    }

private:
    static inline std::atomic<uint64_t> next_id{1};
};

/// A subproblem of a traversal with at least this many boxes on its two
/// sides is split into tasks; smaller ones run on the thread that meets them.
constexpr int32_t PARALLEL_BOXES = 512;

/// The simultaneous traversal of two trees (Gottschalk, Lin and Manocha
/// 1996, "OBBTree", with axis-aligned boxes for OBBs), or of one tree with
/// itself: a node pair whose boxes do not overlap holds no overlapping pair
/// of boxes (a node's box holds its boxes), and a self query visits each
/// node pair once, so it meets each pair of boxes once.
class Traversal {
public:
    /// A query of a against b, or of a with itself (b is a) when `self`.
    Traversal(const BoxTree& a, const BoxTree& b, bool self, Visit& out) : a_(a), b_(b), self_(self), out_(out) {}

    /// Pairs inside node n of a self query.
    void self(int32_t n) const
    {
        const BoxTreeNode& node = a_.nodes()[n];
        if (node.leaf()) {
            self_leaf(node);
            return;
        }
        const int32_t left = n + 1, right = node.right;
        if (node.count >= PARALLEL_BOXES)
            tbb::parallel_invoke([&] { self(left); }, [&] { self(right); }, [&] { cross(left, right); });
        else {
            self(left);
            self(right);
            cross(left, right);
        }
    }

    /// Pairs of a box under a_'s node i and one under b_'s node j.
    void cross(int32_t i, int32_t j) const
    {
        const BoxTreeNode& x = a_.nodes()[i];
        const BoxTreeNode& y = b_.nodes()[j];
        if (!x.box.overlaps(y.box)) return;
        if (x.leaf() && y.leaf()) {
            leaves(x, y);
            return;
        }
        // Descend into the side with more boxes (a leaf stays whole).
        const bool split_x = y.leaf() || (!x.leaf() && x.count >= y.count);
        const bool parallel = x.count + y.count >= PARALLEL_BOXES;
        const auto first = [&] { split_x ? cross(i + 1, j) : cross(i, j + 1); };
        const auto second = [&] { split_x ? cross(x.right, j) : cross(i, y.right); };
        if (parallel)
            tbb::parallel_invoke(first, second);
        else {
            first();
            second();
        }
    }

private:
    void self_leaf(const BoxTreeNode& node) const
    {
        const std::vector<Aabb>& boxes = a_.sorted_boxes();
        const std::vector<int32_t>& order = a_.order();
        Batch& batch = out_.batch();
        for (int32_t p = node.first; p < node.first + node.count; ++p)
            for (int32_t q = p + 1; q < node.first + node.count; ++q)
                if (boxes[p].overlaps(boxes[q])) out_.add(batch, std::min(order[p], order[q]), std::max(order[p], order[q]));
    }

    void leaves(const BoxTreeNode& x, const BoxTreeNode& y) const
    {
        const std::vector<Aabb>& boxes_a = a_.sorted_boxes();
        const std::vector<Aabb>& boxes_b = b_.sorted_boxes();
        Batch& batch = out_.batch();
        for (int32_t p = x.first; p < x.first + x.count; ++p) {
            if (!boxes_a[p].overlaps(y.box)) continue;
            for (int32_t q = y.first; q < y.first + y.count; ++q) {
                if (!boxes_a[p].overlaps(boxes_b[q])) continue;
                const int32_t i = a_.order()[p], j = b_.order()[q];
                if (self_)
                    out_.add(batch, std::min(i, j), std::max(i, j));
                else
                    out_.add(batch, i, j);
            }
        }
    }

    const BoxTree& a_;
    const BoxTree& b_;
    bool self_;
    Visit& out_;
};

/// Spreads the low 10 bits of v to every third bit (bit k to bit 3k).
uint64_t spread_bits(uint64_t v)
{
    v &= 0x3ff;
    v = (v | v << 16) & 0x30000ff;
    v = (v | v << 8) & 0x300f00f;
    v = (v | v << 4) & 0x30c30c3;
    v = (v | v << 2) & 0x9249249;
    return v;
}

/// The 30-bit Morton code of the cell of p, 2^10 cells per axis over
/// [lo, lo + 1023 / scale].
uint64_t morton_code(const Vec3& p, const Vec3& lo, const Vec3& scale)
{
    uint64_t code = 0;
    for (int k = 0; k < 3; ++k) {
        const double cell = std::clamp((p[k] - lo[k]) * scale[k], 0.0, 1023.0);
        code |= spread_bits(static_cast<uint64_t>(cell)) << (2 - k);
    }
    return code;
}

Aabb unite(const Aabb& a, const Aabb& b) { return {a.lo.cwiseMin(b.lo), a.hi.cwiseMax(b.hi)}; }

/// The pairs of a visit that `keep` keeps, joined: sorted (the
/// sort is parallel: at 100k triangles a flat sheet gives over a million
/// pairs), or as they came.
template <class Query, class Keep>
std::vector<IndexPair> collect(Query query, const Keep& keep, PairOrder order)
{
    tbb::enumerable_thread_specific<std::vector<IndexPair>> found;
    query([&](std::span<const IndexPair> batch) {
        std::vector<IndexPair>& local = found.local();
        for (const IndexPair& p : batch)
            if (keep(p)) local.push_back(p);
    });
    std::size_t total = 0;
    for (const std::vector<IndexPair>& local : found) total += local.size();
    std::vector<IndexPair> out;
    out.reserve(total);
    for (const std::vector<IndexPair>& local : found) out.insert(out.end(), local.begin(), local.end());
    if (order == PairOrder::ANY) return out;
    tbb::parallel_sort(out.begin(), out.end());  // each pair comes once: no repeats to remove
    return out;
}

} // namespace

Aabb bounding_box(std::span<const Vec3> points, double inflation)
{
    if (points.empty()) throw Error("bounding_box: no points");
    if (!(inflation >= 0)) throw Error("bounding_box: inflation must be >= 0");
    Aabb box{points.front(), points.front()};
    for (const Vec3& p : points) {
        box.lo = box.lo.cwiseMin(p);
        box.hi = box.hi.cwiseMax(p);
    }
    for (int k = 0; k < 3; ++k) {
        box.lo[k] = std::nextafter(box.lo[k] - inflation, -std::numeric_limits<double>::infinity());
        box.hi[k] = std::nextafter(box.hi[k] + inflation, std::numeric_limits<double>::infinity());
    }
    return box;
}

Aabb swept_triangle_box(const Vec3& a_t0, const Vec3& b_t0, const Vec3& c_t0, const Vec3& a_t1, const Vec3& b_t1,
                        const Vec3& c_t1, double inflation)
{
    const std::array<Vec3, 6> corners{a_t0, b_t0, c_t0, a_t1, b_t1, c_t1};
    return bounding_box(corners, inflation);
}

BoxTree::BoxTree(std::vector<Aabb> boxes) : boxes_(std::move(boxes))
{
    if (boxes_.size() >= static_cast<std::size_t>(std::numeric_limits<int32_t>::max()))
        throw Error("broad phase: 2^31 boxes or more in one tree (a broken contract)");
    for (std::size_t i = 0; i < boxes_.size(); ++i)
        if (!boxes_[i].lo.allFinite() || !boxes_[i].hi.allFinite())
            throw Error("broad phase: box " + std::to_string(i) + " has a coordinate that is not finite (a broken contract)");
    if (boxes_.empty()) return;
    const auto n = static_cast<int32_t>(boxes_.size());

    // 1. Each box's key: the Morton code of its centre in the high 32 bits,
    //    its index in the low ones (ties in index order).
    Vec3 lo = (boxes_[0].lo + boxes_[0].hi) / 2, hi = lo;
    for (const Aabb& box : boxes_) {
        const Vec3 centre = (box.lo + box.hi) / 2;
        lo = lo.cwiseMin(centre);
        hi = hi.cwiseMax(centre);
    }
    Vec3 scale;
    for (int k = 0; k < 3; ++k) scale[k] = hi[k] > lo[k] ? 1023.0 / (hi[k] - lo[k]) : 0.0;
    std::vector<uint64_t> keys(boxes_.size()), scratch;
    for (int32_t i = 0; i < n; ++i)
        keys[i] = morton_code((boxes_[i].lo + boxes_[i].hi) / 2, lo, scale) << 32 | static_cast<uint64_t>(i);

    // 2. The boxes in key order.
    radix_sort(keys, scratch);
    order_.resize(boxes_.size());
    sorted_.resize(boxes_.size());
    for (int32_t k = 0; k < n; ++k) {
        order_[k] = static_cast<int32_t>(keys[k] & 0xffffffffu);
        sorted_[k] = boxes_[order_[k]];
    }

    // 3. The hierarchy over that order.
    nodes_.reserve(2 * static_cast<std::size_t>(n) / LEAF_SIZE + 2);
    build(0, n, keys);
}

int32_t BoxTree::build(int32_t first, int32_t end, const std::vector<uint64_t>& keys)
{
    const auto index = static_cast<int32_t>(nodes_.size());
    nodes_.push_back(BoxTreeNode{sorted_[first], first, end - first, -1});
    if (end - first <= LEAF_SIZE) {
        for (int32_t k = first + 1; k < end; ++k) nodes_[index].box = unite(nodes_[index].box, sorted_[k]);
        return index;
    }
    const uint64_t code_first = keys[first] >> 32, code_last = keys[end - 1] >> 32;
    int32_t middle = first + (end - first) / 2;
    if (code_first != code_last) {
        const uint64_t bit = uint64_t{1} << (63 - std::countl_zero(code_first ^ code_last));
        middle = static_cast<int32_t>(std::partition_point(keys.begin() + first, keys.begin() + end,
                                                           [&](uint64_t key) { return ((key >> 32) & bit) == 0; }) -
                                      keys.begin());
    }
    build(first, middle, keys);
    const int32_t right = build(middle, end, keys);
    nodes_[index].right = right;
    nodes_[index].box = unite(nodes_[index + 1].box, nodes_[right].box);
    return index;
}

void visit_overlapping_pairs(const BoxTree& tree, const PairVisitor& visit)
{
    if (tree.size() < 2) return;
    Visit v(visit);
    Traversal(tree, tree, true, v).self(0);
    v.flush();
}

void visit_overlapping_pairs(const BoxTree& a, const BoxTree& b, const PairVisitor& visit)
{
    if (a.size() == 0 || b.size() == 0) return;
    Visit v(visit);
    Traversal(a, b, false, v).cross(0, 0);
    v.flush();
}

std::vector<IndexPair> overlapping_pairs(const BoxTree& tree, PairOrder order)
{
    return overlapping_pairs_if(tree, [](const IndexPair&) { return true; }, order);
}

std::vector<IndexPair> overlapping_pairs_if(const BoxTree& tree, const std::function<bool(const IndexPair&)>& keep,
                                            PairOrder order)
{
    return collect([&](const PairVisitor& visit) { visit_overlapping_pairs(tree, visit); }, keep, order);
}

std::vector<IndexPair> overlapping_pairs(const BoxTree& a, const BoxTree& b, PairOrder order)
{
    return collect([&](const PairVisitor& visit) { visit_overlapping_pairs(a, b, visit); },
                   [](const IndexPair&) { return true; }, order);
}

std::vector<IndexPair> overlapping_pairs(std::span<const Aabb> boxes)
{
    return overlapping_pairs(BoxTree(std::vector<Aabb>(boxes.begin(), boxes.end())));
}

std::vector<IndexPair> overlapping_pairs(std::span<const Aabb> boxes_a, std::span<const Aabb> boxes_b)
{
    return overlapping_pairs(BoxTree(std::vector<Aabb>(boxes_a.begin(), boxes_a.end())),
                             BoxTree(std::vector<Aabb>(boxes_b.begin(), boxes_b.end())));
}

std::vector<IndexPair> overlapping_pairs_brute_force(std::span<const Aabb> boxes)
{
    std::vector<IndexPair> out;
    for (std::size_t i = 0; i < boxes.size(); ++i)
        for (std::size_t j = i + 1; j < boxes.size(); ++j)
            if (boxes[i].overlaps(boxes[j])) out.emplace_back(static_cast<int32_t>(i), static_cast<int32_t>(j));
    return out;
}

std::vector<IndexPair> overlapping_pairs_brute_force(std::span<const Aabb> boxes_a, std::span<const Aabb> boxes_b)
{
    std::vector<IndexPair> out;
    for (std::size_t i = 0; i < boxes_a.size(); ++i)
        for (std::size_t j = 0; j < boxes_b.size(); ++j)
            if (boxes_a[i].overlaps(boxes_b[j])) out.emplace_back(static_cast<int32_t>(i), static_cast<int32_t>(j));
    return out;
}

} // namespace finesse
