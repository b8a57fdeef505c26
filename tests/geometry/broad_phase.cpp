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
