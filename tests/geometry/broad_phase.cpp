#include "geometry/broad_phase.hpp"
#include "geometry/error.hpp"
#include "geometry/generate.hpp"
#include "geometry/random.hpp"
#include "tests/support.hpp"

#include <tbb/global_control.h>

#include <algorithm>
#include <mutex>

using namespace finesse;

namespace {

std::vector<Aabb> random_boxes(Random& random, int count, double extent, double size)
{
    std::vector<Aabb> boxes;
    for (int i = 0; i < count; ++i) {
        const Vec3 c = random.vec3(-extent, extent);
        const Vec3 half = random.vec3(0, size);
        boxes.push_back({c - half, c + half});
    }
    return boxes;
}

} // namespace

TEST_CASE("broad phase equals brute force on random scenes")
{
    Random random(3);
    for (int scene = 0; scene < 20; ++scene) {
        CAPTURE(scene);
        const int count = 50 + 40 * scene;
        const std::vector<Aabb> boxes = random_boxes(random, count, 1.0, 0.02 + 0.01 * (scene % 5));
        const auto pairs = overlapping_pairs(boxes);
        CHECK(pairs == overlapping_pairs_brute_force(boxes));
        const std::vector<Aabb> other = random_boxes(random, count / 2, 1.0, 0.05);
        CHECK(overlapping_pairs(boxes, other) == overlapping_pairs_brute_force(boxes, other));
    }
}

TEST_CASE("broad phase: touching, nested, identical and degenerate boxes")
{
    const std::vector<Aabb> boxes = {
        {{0, 0, 0}, {1, 1, 1}},
        {{1, 0, 0}, {2, 1, 1}},            // touches 0 on a face
        {{0.2, 0.2, 0.2}, {0.3, 0.3, 0.3}},  // inside 0
        {{0, 0, 0}, {1, 1, 1}},            // identical to 0
        {{5, 5, 5}, {5, 5, 5}},            // a point, alone
        {{2, 1, 1}, {2, 1, 1}},            // a point on 1's corner
        {{1 + 1e-9, 0, 0}, {3, 1, 1}},     // just beyond 0, overlaps 1
    };
    const auto pairs = overlapping_pairs(boxes);
    CHECK(pairs == overlapping_pairs_brute_force(boxes));
    CHECK(std::find(pairs.begin(), pairs.end(), IndexPair{0, 1}) != pairs.end());
    CHECK(std::find(pairs.begin(), pairs.end(), IndexPair{1, 5}) != pairs.end());
    CHECK(std::find(pairs.begin(), pairs.end(), IndexPair{0, 6}) == pairs.end());
}

TEST_CASE("broad phase: the same pairs with 1 and 2 threads, on the triangles of an exploded handkerchief")
{
    const Mesh mesh = generate_exploded_handkerchief();
    std::vector<Aabb> boxes;
    for (const Tri& t : mesh.triangles) {
        const std::array<Vec3, 3> corners{mesh.x[t[0]], mesh.x[t[1]], mesh.x[t[2]]};
        boxes.push_back(bounding_box(corners, 1e-3));
    }
    std::vector<IndexPair> one, two;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        one = overlapping_pairs(boxes);
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        two = overlapping_pairs(boxes);
    }
    CHECK(one == two);
    CHECK(one == overlapping_pairs_brute_force(boxes));
    CHECK(one.size() > 1000);
}

TEST_CASE("broad phase: a self query visits each overlapping pair once, with 1 and 2 threads")
{
    // The intersection analysis counts its candidates as they are visited;
    // a pair visited twice would make the count depend on the threads.
    Random random(5);
    for (int scene = 0; scene < 6; ++scene) {
        const std::vector<Aabb> boxes = random_boxes(random, 400 + 400 * scene, 1.0, 0.03 + 0.02 * scene);
        const BoxTree tree(boxes);
        for (const int threads : {1, 2}) {
            CAPTURE(scene);
            CAPTURE(threads);
            tbb::global_control c(tbb::global_control::max_allowed_parallelism, threads);
            std::mutex mutex;
            std::vector<IndexPair> visited;
            visit_overlapping_pairs(tree, [&](std::span<const IndexPair> batch) {
                const std::lock_guard lock(mutex);
                visited.insert(visited.end(), batch.begin(), batch.end());
            });
            std::sort(visited.begin(), visited.end());
            CHECK(visited == overlapping_pairs_brute_force(boxes));  // sorted with repeats: equal means none repeats
        }
    }
}

TEST_CASE("bounding boxes are inflated outward")
{
    const std::array<Vec3, 2> p{Vec3(0.1, 0.2, 0.3), Vec3(-0.1, 0.7, 0.3)};
    const Aabb box = bounding_box(p, 0.01);
    CHECK(box.lo.x() < -0.11);
    CHECK(box.hi.y() > 0.71);
    const Aabb tight = bounding_box(p);
    CHECK(tight.lo.z() < 0.3);
    CHECK(tight.hi.z() > 0.3);
    CHECK_THROWS_AS(bounding_box(std::span<const Vec3>{}), Error);
    const Aabb swept = swept_triangle_box({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 2}, {1, 0, 2}, {0, 1, 2}, 0);
    CHECK(swept.hi.z() >= 2);
}

namespace {

/// The hierarchy's invariants: depth-first layout, each box in exactly one
/// leaf of at most LEAF_SIZE boxes, every node's box the exact union of its
/// boxes, and a node's range the union of its children's.
void check_hierarchy(const BoxTree& tree)
{
    const std::vector<BoxTreeNode>& nodes = tree.nodes();
    REQUIRE(!nodes.empty());
    std::vector<int> leaf_of(tree.size(), 0);
    for (std::size_t n = 0; n < nodes.size(); ++n) {
        const BoxTreeNode& node = nodes[n];
        REQUIRE(node.count > 0);
        Aabb expected = tree.sorted_boxes()[node.first];
        for (int32_t k = node.first; k < node.first + node.count; ++k) {
            const Aabb& box = tree.boxes()[tree.order()[k]];
            CHECK(tree.sorted_boxes()[k].lo == box.lo);
            expected = {expected.lo.cwiseMin(box.lo), expected.hi.cwiseMax(box.hi)};
        }
        CHECK(node.box.lo == expected.lo);
        CHECK(node.box.hi == expected.hi);
        if (node.leaf()) {
            CHECK(node.count <= BoxTree::LEAF_SIZE);
            for (int32_t k = node.first; k < node.first + node.count; ++k) ++leaf_of[tree.order()[k]];
            continue;
        }
        const BoxTreeNode& left = nodes[n + 1];
        REQUIRE(node.right > static_cast<int32_t>(n + 1));
        const BoxTreeNode& right = nodes[node.right];
        CHECK(left.first == node.first);
        CHECK(right.first == left.first + left.count);
        CHECK(left.count + right.count == node.count);
    }
    CHECK(std::all_of(leaf_of.begin(), leaf_of.end(), [](int n) { return n == 1; }));
}

} // namespace

TEST_CASE("broad phase: the hierarchy holds each box once, in nodes whose boxes are exact unions")
{
    Random random(11);
    check_hierarchy(BoxTree(random_boxes(random, 1, 1.0, 0.1)));
    check_hierarchy(BoxTree(random_boxes(random, 5000, 1.0, 0.01)));
    // Every centre in one Morton cell (and on one point): the ranges split in the middle.
    std::vector<Aabb> stacked;
    for (int i = 0; i < 300; ++i) stacked.push_back({Vec3(0, 0, 0) - Vec3::Constant(1e-3 * i), Vec3::Constant(1e-3 * i)});
    const BoxTree tree(stacked);
    check_hierarchy(tree);
    CHECK(overlapping_pairs(tree).size() == 300 * 299 / 2);
}

TEST_CASE("broad phase equals brute force on clustered, flat and lopsided sets, with 1 and 2 threads")
{
    Random random(13);
    // A crumpled cloth's boxes: clusters of many overlapping boxes, one flat
    // set (all z equal), and a tree queried against one of another size.
    std::vector<Aabb> clustered;
    for (int cluster = 0; cluster < 8; ++cluster) {
        const Vec3 centre = random.vec3(-1, 1);
        for (int i = 0; i < 250; ++i) {
            const Vec3 c = centre + random.vec3(-0.05, 0.05);
            const Vec3 half = random.vec3(0, 0.02);
            clustered.push_back({c - half, c + half});
        }
    }
    std::vector<Aabb> flat = random_boxes(random, 1500, 1.0, 0.02);
    for (Aabb& box : flat) box.lo.z() = box.hi.z() = 0.25;
    const std::vector<Aabb> few = random_boxes(random, 7, 1.0, 0.3);
    for (const int threads : {1, 2}) {
        CAPTURE(threads);
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, threads);
        CHECK(overlapping_pairs(clustered) == overlapping_pairs_brute_force(clustered));
        CHECK(overlapping_pairs(flat) == overlapping_pairs_brute_force(flat));
        CHECK(overlapping_pairs(clustered, flat) == overlapping_pairs_brute_force(clustered, flat));
        CHECK(overlapping_pairs(few, clustered) == overlapping_pairs_brute_force(few, clustered));
        CHECK(overlapping_pairs(clustered, few) == overlapping_pairs_brute_force(clustered, few));
    }
    CHECK(overlapping_pairs(clustered).size() > 10000);
}

TEST_CASE("broad phase: a box that is not finite is a broken contract")
{
    std::vector<Aabb> boxes = {{{0, 0, 0}, {1, 1, 1}}, {{0, 0, 0}, {1, 1, 1}}};
    boxes[1].hi.y() = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH_AS(BoxTree{boxes}, doctest::Contains("box 1 has a coordinate that is not finite"), Error);
    boxes[1].hi.y() = std::numeric_limits<double>::infinity();
    CHECK_THROWS_AS(BoxTree{boxes}, Error);
}
