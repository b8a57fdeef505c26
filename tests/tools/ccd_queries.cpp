#include "geometry/ccd.hpp"
#include "geometry/error.hpp"
#include "tests/support.hpp"
#include "tools/ccd_queries.hpp"

#include <fstream>

using namespace finesse;
namespace fs = std::filesystem;

namespace {

fs::path write(const std::string& name, const std::string& text)
{
    const fs::path path = test::temp_dir("ccd-queries") / name;
    std::ofstream(path) << text;
    return path;
}

std::string query_rows(const std::string& first, int truth)
{
    std::string rows = first + "," + std::to_string(truth) + "\n";
    for (int i = 1; i < 8; ++i) rows += "0,1,0,1," + std::to_string(i) + ",1," + std::to_string(truth) + "\n";
    return rows;
}

} // namespace

TEST_CASE("ccd queries: rationals beyond 64 bits are parsed exactly and rounded to nearest")
{
    // 2^70 / 2^72 = 0.25 exactly; 1/3 is not a double (rounded, counted).
    const CcdQueryFile f =
        read_ccd_queries(write("q.csv", query_rows("1180591620717411303424,4722366482869645213696,1,3,-7,2", 1)));
    REQUIRE(f.queries.size() == 1);
    CHECK(f.queries[0].points[0] == Vec3(0.25, 1.0 / 3.0, -3.5));
    CHECK(f.queries[0].points[7] == Vec3(0, 0, 7));
    CHECK(f.queries[0].truth);
    CHECK(f.inexact_coordinates == 1);
}

TEST_CASE("ccd queries: malformed files name the line")
{
    CHECK_THROWS_WITH_AS(read_ccd_queries(write("a.csv", "1,1,1,1,1\n")), doctest::Contains("a.csv:1: expected 7"), Error);
    CHECK_THROWS_WITH_AS(read_ccd_queries(write("b.csv", query_rows("1,0,1,1,1,1", 0))),
                         doctest::Contains("b.csv:1: coordinate 0 has a zero denominator"), Error);
    CHECK_THROWS_WITH_AS(read_ccd_queries(write("c.csv", query_rows("x,1,1,1,1,1", 0))),
                         doctest::Contains("c.csv:1: coordinate 0 is not an integer ratio"), Error);
    CHECK_THROWS_WITH_AS(read_ccd_queries(write("d.csv", "0,1,0,1,0,1,0\n")),
                         doctest::Contains("1 rows, not a multiple of 8"), Error);
    std::string mixed = query_rows("0,1,0,1,0,1", 0);
    mixed.replace(mixed.rfind(",0\n"), 3, ",1\n");
    CHECK_THROWS_WITH_AS(read_ccd_queries(write("e.csv", mixed)), doctest::Contains("e.csv:8: truth differs"), Error);
}

TEST_CASE("ccd: every sample query with zero false negatives, at most 246 false positives, none out of budget" *
          doctest::test_suite("external"))
{
    FINESSE_REQUIRE_SHARED_DATA(data);
    int64_t queries = 0, false_negatives = 0, false_positives = 0, positives = 0, exhausted = 0;
    for (const auto& entry : fs::recursive_directory_iterator(data / "ccd-sample-queries")) {
        if (entry.path().extension() != ".csv") continue;
        const bool vertex_face = entry.path().parent_path().filename() == "vertex-face";
        CAPTURE(entry.path().string());
        const CcdQueryFile file = read_ccd_queries(entry.path());
        CHECK(file.inexact_coordinates == 0);
        for (const CcdQuery& q : file.queries) {
            const auto& x = q.points;
            const CcdResult r = vertex_face ? vertex_face_ccd(x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7])
                                            : edge_edge_ccd(x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7]);
            ++queries;
            positives += q.truth;
            false_negatives += q.truth && !r.hit;
            false_positives += !q.truth && r.hit;
            exhausted += r.budget_exhausted;
            if (r.budget_exhausted) CHECK_MESSAGE(false, "budget spent at line " << q.first_line);
            if (q.truth && !r.hit) CHECK_MESSAGE(false, "false negative at line " << q.first_line);
        }
    }
    MESSAGE(queries << " queries, " << positives << " colliding, " << false_positives << " false positives");
    CHECK(queries == 7279);
    CHECK(positives == 435);
    CHECK(false_negatives == 0);
    // The first search's count (docs/benchmarks.md table 7); 9 edge-edge
    // queries (parallel edges meeting along a segment) spent its budget.
    CHECK(false_positives <= 246);
    CHECK(exhausted == 0);
}
