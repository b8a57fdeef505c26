#include "geometry/error.hpp"
#include "geometry/generate.hpp"
#include "geometry/obj_io.hpp"
#include "geometry/topology.hpp"
#include "tests/support.hpp"

#include <sstream>

using namespace finesse;

namespace {

std::string to_obj(const Mesh& mesh)
{
    std::ostringstream os;
    write_obj(os, mesh);
    return os.str();
}

/// Bit-for-bit equality of everything the OBJ stores.
void check_same(const Mesh& a, const Mesh& b)
{
    REQUIRE(a.vertex_count() == b.vertex_count());
    for (int32_t v = 0; v < a.vertex_count(); ++v) CHECK(a.x[v] == b.x[v]);
    CHECK(a.triangles == b.triangles);
    CHECK(a.has_design_uv == b.has_design_uv);
    REQUIRE(a.uv_vertex_count() == b.uv_vertex_count());
    for (int32_t u = 0; u < a.uv_vertex_count(); ++u) CHECK(a.uv_original[u] == b.uv_original[u]);
    CHECK(a.uv_triangles == b.uv_triangles);
    CHECK(a.groups == b.groups);
    CHECK(a.triangle_group == b.triangle_group);
}

void check_round_trip(const Mesh& mesh)
{
    const std::string text = to_obj(mesh);
    const Mesh back = parse_obj(text, "round-trip.obj");
    check_same(mesh, back);
    CHECK(to_obj(back) == text);
}

std::string error_of(const std::string& text)
{
    try {
        parse_obj(text, "bad.obj");
    } catch (const Error& e) {
        return e.what();
    }
    return "(no error)";
}

} // namespace

TEST_CASE("OBJ round trip of generated meshes is exact")
{
    HandkerchiefOptions sheet;
    sheet.jitter = 0.2;  // irrational-looking doubles
    check_round_trip(generate_handkerchief(sheet));
    check_round_trip(generate_tube());
    ExplodedHandkerchiefOptions exploded;
    exploded.all = true;
    check_round_trip(generate_exploded_handkerchief(exploded));
    check_round_trip(generate_two_handkerchiefs());
}

TEST_CASE("OBJ: per-corner vt are welded per world vertex")
{
    // Two triangles sharing an edge, uv written once per corner (Berkeley style).
    const std::string text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                             "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 0\nvt 1 1.0000001\nvt 0 1\n"
                             "f 1/1 2/2 3/3\nf 1/4 3/5 4/6\n";
    ObjReadInfo info;
    const Mesh mesh = parse_obj(text, "welded.obj", {}, &info);
    CHECK(info.vt_count == 6);
    CHECK(mesh.uv_vertex_count() == 4);
    CHECK(mesh.uv_triangles[1] == Tri{0, 2, 3});
    // Equal values on different world vertices are never welded.
    const Mesh apart = parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 2 2 2\nvt 0 0\nvt 1 0\nvt 1 1\n"
                                 "f 1/1 2/2 3/3\nf 4/1 2/2 3/3\n",
                                 "apart.obj");
    CHECK(apart.uv_vertex_count() == 4);
    // A tighter tolerance keeps the 1e-7 difference apart.
    ObjReadOptions strict;
    strict.uv_weld_tolerance = 1e-9;
    CHECK(parse_obj(text, "welded.obj", strict).uv_vertex_count() == 5);
}

TEST_CASE("OBJ: polygons, negative indices, groups, skipped statements")
{
    const std::string text = "# a comment\nmtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\r\n"
                             "vn 0 0 1\ng front panel\ns 1\nf -4//1 -3//1 -2//1 -1//1\no back\nf 1 3 4\n";
    ObjReadInfo info;
    const Mesh mesh = parse_obj(text, "poly.obj", {}, &info);
    CHECK(mesh.triangles == std::vector<Tri>{{0, 1, 2}, {0, 2, 3}, {0, 2, 3}});
    CHECK(mesh.groups == std::vector<std::string>{"front panel", "back"});
    CHECK(mesh.triangle_group == std::vector<int32_t>{0, 0, 1});
    CHECK(info.polygons == 1);
    CHECK(info.skipped == std::map<std::string, int32_t>{{"mtllib", 1}, {"s", 1}, {"vn", 1}});
    CHECK_FALSE(mesh.has_design_uv);  // planar uv, not written back
    CHECK(to_obj(mesh).find("vt") == std::string::npos);
}

TEST_CASE("OBJ: a UTF-8 byte-order mark is skipped; unwritable group names are refused")
{
    const Mesh mesh = parse_obj("\xEF\xBB\xBFv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "bom.obj");
    CHECK(mesh.vertex_count() == 3);
    Mesh bad = mesh;
    bad.groups = {"two\nlines"};
    bad.triangle_group = {0};
    std::ostringstream os;
    CHECK_THROWS_AS(write_obj(os, bad), Error);
    CHECK(is_valid_group_name("collar stand"));
    CHECK_FALSE(is_valid_group_name(" collar"));
    CHECK_FALSE(is_valid_group_name("a#b"));
}

TEST_CASE("OBJ: a mesh without vt gets its plane as uv")
{
    const Mesh mesh = parse_obj("v 0 5 0\nv 2 5 0\nv 0 5 3\nf 1 3 2\n", "plane.obj");
    // Largest extents are z (3) then x (2): uv = (x, z).
    CHECK(mesh.uv_original[1] == Vec2(2, 0));
    CHECK(mesh.uv_original[2] == Vec2(0, 3));
    CHECK(mesh.uv_triangles == mesh.triangles);
}

TEST_CASE("OBJ errors name the file and line")
{
    CHECK(error_of("v 0 0 0\nv 1 x 0\n") == "bad.obj:2: expected a number, got 'x'");
    CHECK(error_of("v 0 0\n") == "bad.obj:1: vertex needs 3 coordinates");
    CHECK(error_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n") == "bad.obj:4: face needs at least 3 corners");
    CHECK(error_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n") == "bad.obj:4: vertex index 7 out of range (3 vertices)");
    CHECK(error_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n") == "bad.obj:4: vertex index 0 (OBJ indices start at 1)");
    CHECK(error_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9\n") ==
          "bad.obj:4: vertex index -9 out of range (3 defined so far)");
    CHECK(error_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/2\n") ==
          "bad.obj:5: texture coordinate index 2 out of range (1 texture coordinates)");
    CHECK(error_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1 2 3\n") ==
          "bad.obj:6: faces with and without texture coordinates in one file");
    CHECK(error_of("v 0 0 0\nf 1 1/a 1\n") == "bad.obj:2: expected a texture coordinate index, got 'a'");
    CHECK(error_of("v 0 0 0\n") == "bad.obj: no faces");
    CHECK(error_of("v 1e999 0 0\n") == "bad.obj:1: number out of range: '1e999'");
    CHECK(error_of("v 0 0 0\nf 1 1 2147483648\n") ==
          "bad.obj:2: vertex index 2147483648 out of range (1 defined so far)");
}

TEST_CASE("read_obj: a missing file is one clear error")
{
    CHECK_THROWS_WITH_AS(read_obj("/nonexistent/finesse.obj"),
                         "/nonexistent/finesse.obj: cannot read (No such file or directory)", Error);
}

TEST_CASE("OBJ round trip of every garment is exact" * doctest::test_suite("external"))
{
    FINESSE_REQUIRE_SHARED_DATA(data);
    int files = 0;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(data)) {
        if (entry.path().extension() != ".obj") continue;
        CAPTURE(entry.path().string());
        const Mesh mesh = read_obj(entry.path());
        check_round_trip(mesh);
        ++files;
    }
    // The data's 19 meshes (its README): a folder without them fails.
    CHECK(files >= 19);
}
