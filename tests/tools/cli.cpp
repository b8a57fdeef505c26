// The `finesse` executable: exit codes, one-line errors, no half-written files.

#include "geometry/atomic_file.hpp"
#include "geometry/generate.hpp"
#include "geometry/obj_io.hpp"
#include "tests/support.hpp"

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>
#include <sys/wait.h>

using namespace finesse;
namespace fs = std::filesystem;

namespace {

struct Run {
    int code = -1;
    std::string out, err;
};

/// Runs `finesse ARGS` in `dir`, capturing stdout, stderr and the exit code.
Run finesse_cli(const std::string& args, const fs::path& dir)
{
    const std::string cmd = "cd '" + dir.string() + "' && '" FINESSE_CLI "' " + args + " >cli.out 2>cli.err";
    const int status = std::system(cmd.c_str());
    Run run;
    run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.out = read_file(dir / "cli.out");
    run.err = read_file(dir / "cli.err");
    fs::remove(dir / "cli.out");
    fs::remove(dir / "cli.err");
    return run;
}

/// An error is exactly one line on stderr, starting with "finesse: error: ".
void check_one_line_error(const Run& run, const std::string& contains)
{
    CAPTURE(run.err);
    CHECK(run.code != 0);
    CHECK(run.err.rfind("finesse: error: ", 0) == 0);
    CHECK(std::count(run.err.begin(), run.err.end(), '\n') == 1);
    CHECK(run.err.find(contains) != std::string::npos);
}

std::size_t file_count(const fs::path& dir)
{
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
    return n;
}

} // namespace

TEST_CASE("cli: --version and --help")
{
    const fs::path dir = test::temp_dir("cli-version");
    const Run v = finesse_cli("--version", dir);
    CHECK(v.code == 0);
    CHECK(v.out.rfind("finesse ", 0) == 0);
    const Run h = finesse_cli("generate handkerchief --help", dir);
    CHECK(h.code == 0);
    CHECK(h.out.find("--jitter") != std::string::npos);
}

TEST_CASE("cli: generate then info")
{
    const fs::path dir = test::temp_dir("cli-generate");
    for (const char* kind : {"handkerchief --n 6", "two-handkerchiefs --angle 30", "exploded-handkerchief --all --seed 3",
                             "tube --columns 5 --rows 3"}) {
        CAPTURE(kind);
        const Run g = finesse_cli(std::string("generate ") + kind + " -o mesh.obj", dir);
        CHECK(g.code == 0);
        CHECK(g.out.find("wrote mesh.obj") != std::string::npos);
        const Run i = finesse_cli("info mesh.obj --json", dir);
        CHECK(i.code == 0);
        const auto report = nlohmann::json::parse(i.out);
        CHECK(report["validation"]["ok"] == true);
        CHECK(report["triangles"] == read_obj(dir / "mesh.obj").triangle_count());
    }
    const Run text = finesse_cli("info mesh.obj", dir);
    CHECK(text.code == 0);
    CHECK(text.out.find("panels: 2") != std::string::npos);
    CHECK(text.out.find("seams: 8 seam vertices, 6 seam edges, 0 darts") != std::string::npos);
}

TEST_CASE("cli: generate tangle-family writes the same scene for a seed, and finesse run steps it")
{
    const fs::path dir = test::temp_dir("cli-tangle-family");
    const Run g = finesse_cli("generate tangle-family --seed 5 -o family.json", dir);
    CAPTURE(g.err);
    REQUIRE(g.code == 0);
    CHECK(g.out.find("wrote family.json (tangle-family seed 5: ") != std::string::npos);
    const std::string first = read_file(dir / "family.json");
    REQUIRE(finesse_cli("generate tangle-family --seed 5 -o again.json", dir).code == 0);
    CHECK(read_file(dir / "again.json") == first);
    REQUIRE(finesse_cli("generate tangle-family --seed 6 -o other.json", dir).code == 0);
    CHECK(read_file(dir / "other.json") != first);
    const Run r = finesse_cli("run family.json --steps 2 --threads 1 --out run", dir);
    CAPTURE(r.err);
    CHECK(r.code == 0);
    CHECK(fs::exists(dir / "run" / "stats.jsonl"));
    const Run bad = finesse_cli("generate tangle-family --seed -3 -o bad.json", dir);
    CHECK(bad.code == 2);
    CHECK(!fs::exists(dir / "bad.json"));
}

TEST_CASE("cli: bad input gives one line, a non-zero exit and no output file")
{
    const fs::path dir = test::temp_dir("cli-bad");
    check_one_line_error(finesse_cli("info missing.obj", dir), "missing.obj: cannot read (No such file or directory)");

    std::ofstream(dir / "malformed.obj") << "v 0 0 0\nv 1 0 zero\n";
    check_one_line_error(finesse_cli("info malformed.obj", dir), "malformed.obj:2: expected a number, got 'zero'");

    std::ofstream(dir / "index.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n";
    check_one_line_error(finesse_cli("info index.obj", dir), "index.obj:4: vertex index 4 out of range (3 vertices)");

    std::ofstream(dir / "bad.json") << "{\"cloths\": [}";
    check_one_line_error(finesse_cli("check bad.json", dir), "bad.json: invalid JSON: parse error at line 1");

    std::ofstream(dir / "unknown.json") << R"({"cloths": [{"generate": {"kind": "handkerchief"}}], "stpes": 3})";
    check_one_line_error(finesse_cli("check unknown.json", dir), "unknown.json: /stpes: unknown key");

    std::ofstream(dir / "nomesh.json") << R"({"cloths": [{"mesh": "nothere.obj"}]})";
    check_one_line_error(finesse_cli("check nomesh.json", dir), "nothere.obj: cannot read");

    const Run usage = finesse_cli("generate handkerchief --n 0 -o x.obj", dir);
    CHECK(usage.code == 2);
    CHECK(std::count(usage.err.begin(), usage.err.end(), '\n') == 1);
    CHECK(finesse_cli("frobnicate", dir).code == 2);
    CHECK(finesse_cli("generate handkerchief", dir).code == 2);  // -o is required

    // An unwritable output: error, and nothing left behind.
    std::ofstream(dir / "file") << "x";
    check_one_line_error(finesse_cli("generate handkerchief -o file/out.obj", dir), "file/out.obj");
    CHECK_FALSE(fs::exists(dir / "x.obj"));
    CHECK(file_count(dir) == 6);  // only the inputs written above
}

TEST_CASE("cli: info --json survives text that is not UTF-8")
{
    const fs::path dir = test::temp_dir("cli-utf8");
    std::ofstream(dir / "latin1.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\ng \xC4rmel\nf 1 2 3\n";
    const Run r = finesse_cli("info latin1.obj --json", dir);
    CHECK(r.code == 0);
    CHECK(nlohmann::json::parse(r.out)["panels"][0]["label"].get<std::string>().size() > 0);
}

TEST_CASE("cli: info exits 3 on a mesh with validation errors")
{
    const fs::path dir = test::temp_dir("cli-invalid");
    std::ofstream(dir / "degenerate.obj") << "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n";
    const Run r = finesse_cli("info degenerate.obj", dir);
    CHECK(r.code == 3);
    CHECK(r.out.find("validation: FAILED") != std::string::npos);
    CHECK(r.out.find("triangle 0: degenerate world triangle") != std::string::npos);
}

TEST_CASE("cli: check a scene and run the demo")
{
    const fs::path dir = test::temp_dir("cli-check");
    std::ofstream(dir / "scene.json") << R"({"cloths": [{"generate": {"kind": "tube"}, "pinned": [0]}], "steps": 5})";
    const Run c = finesse_cli("check scene.json", dir);
    CHECK(c.code == 0);
    CHECK(c.out.find("1 cloth(s)") != std::string::npos);
    CHECK(c.err.empty());
    // A setting that does nothing with the scene's method is warned about.
    std::ofstream(dir / "guard.json")
        << R"({"cloths": [{"generate": {"kind": "tube"}}], "dch": {"method": "gia", "green_guard": "count"}})";
    const Run g = finesse_cli("check guard.json", dir);
    CHECK(g.code == 0);
    CHECK(g.err == "finesse: warning: guard.json: /dch/green_guard: count has no effect with method gia (ESEF only)\n");
    const Run d = finesse_cli("demo --out demo-out", dir);
    CHECK(d.code == 0);
    CHECK(fs::exists(dir / "demo-out" / "frame_000000.obj"));
    CHECK(fs::exists(dir / "demo-out" / "frame_000080.obj"));
    CHECK(d.out.find("demo-out") != std::string::npos);
    // The demo untangles its exploded handkerchief and draws the plot.
    CHECK(d.out.find("none from step") != std::string::npos);
    CHECK(read_file(dir / "demo-out" / "untangling.svg").find("</svg>") != std::string::npos);

    // run: frames, one stats line per step, no partial file left.
    const Run r = finesse_cli("run scene.json --out run-out --threads 2 --steps 4", dir);
    CHECK(r.code == 0);
    const std::string stats = read_file(dir / "run-out" / "stats.jsonl");
    CHECK(std::count(stats.begin(), stats.end(), '\n') == 4);
    CHECK(nlohmann::json::parse(stats.substr(0, stats.find('\n')))["step"] == 1);
    CHECK(fs::exists(dir / "run-out" / "frame_000004.obj"));
    CHECK_FALSE(fs::exists(dir / "run-out" / "stats.jsonl.partial"));
    // The frames carry the original uv and read back as the cloth.
    CHECK(read_obj(dir / "run-out" / "frame_000004.obj").triangle_count() == 2 * 8 * 8 * 2);
    // Written beside the next step, the frames are the same bytes with 1
    // and 2 threads.
    const Run one = finesse_cli("run scene.json --out run-one --threads 1 --steps 4", dir);
    CHECK(one.code == 0);
    for (const char* frame : {"frame_000000.obj", "frame_000003.obj", "frame_000004.obj"}) {
        CAPTURE(frame);
        CHECK(read_file(dir / "run-one" / frame) == read_file(dir / "run-out" / frame));
    }

    // A frame that cannot be written (a folder in its place) fails the run
    // in one line naming it, after the step that produced it; no stats file
    // is completed.
    fs::create_directories(dir / "run-bad" / "frame_000002.obj");
    const Run bad = finesse_cli("run scene.json --out run-bad --steps 4", dir);
    check_one_line_error(bad, "frame_000002.obj");
    CHECK_FALSE(fs::exists(dir / "run-bad" / "stats.jsonl"));
}

TEST_CASE("cli: check reports the start's intersections and exits 4 on cloth-body ones")
{
    const fs::path dir = test::temp_dir("cli-check-intersections");
    write_obj(dir / "ball.obj", generate_uv_sphere(0.2, 8, 12, Vec3::Zero()));
    // A 0.5 m handkerchief, centred on the origin in the x-y plane, moved to
    // z: through the ball or above it.
    auto scene = [&](const std::string& name, double z) {
        std::ofstream(dir / name) << R"({"cloths": [{"generate": {"kind": "handkerchief", "n": 10},
                                        "transform": {"translation": [0, 0, )"
                                  << z << R"(]}}], "obstacles": [{"mesh": "ball.obj"}]})";
    };
    scene("through.json", 0.05);
    scene("above.json", 0.3);

    const Run through = finesse_cli("check through.json", dir);
    CHECK(through.code == 4);
    CHECK(through.out.find("1 cloth(s), 1 obstacle(s)") != std::string::npos);
    CHECK(through.out.find("obstacle 0: ") != std::string::npos);
    CHECK(through.out.find(", closed\n") != std::string::npos);
    CHECK(through.out.find("the scene starts with cloth-body intersections: ") != std::string::npos);

    const Run json = finesse_cli("check through.json --json", dir);
    CHECK(json.code == 4);
    const auto j = nlohmann::json::parse(json.out);
    CHECK(j["scene"] == "through.json");
    CHECK(j["clean_start"] == false);
    REQUIRE(j["cloth_body"].size() == 1);
    const auto& r = j["cloth_body"][0];
    CHECK(r["cloth"] == 0);
    CHECK(r["obstacle"] == 0);
    CHECK(r["inside_vertices"].size() > 0);
    CHECK(r["intersecting_pairs"].size() > 0);
    CHECK(j["counts"]["inside_vertices"] == r["inside_vertices"].size());
    CHECK(j["counts"]["cloth_body_pairs"] == r["intersecting_pairs"].size());
    CHECK(j["counts"]["cloth_self_pairs"] == 0);
    CHECK(j["counts"]["cloth_cloth_pairs"] == 0);
    CHECK(j["obstacles"][0]["closed"] == true);
    CHECK(j["cloths"][0]["vertices"] == 121);
    CHECK(j["cloths"][0]["self_intersecting_pairs"].empty());
    CHECK(j["cloth_cloth"].empty());

    const Run above = finesse_cli("check above.json", dir);
    CHECK(above.code == 0);
    CHECK(above.out.find("0 vertices inside, 0 intersecting triangle pair(s)") != std::string::npos);
    CHECK(above.out.find("no cloth-body intersection at the start") != std::string::npos);
    const auto a = nlohmann::json::parse(finesse_cli("check above.json --json", dir).out);
    CHECK(a["clean_start"] == true);
    CHECK(a["cloth_body"][0]["inside_vertices"].empty());

    // A tangled cloth and two sheets crossing each other: counted, but the
    // exit code is about bodies only.
    std::ofstream(dir / "tangled.json")
        << R"({"cloths": [{"generate": {"kind": "tangle", "type": "closed", "n": 8}, "transform": {"translation": [5, 0, 0]}},
                          {"generate": {"kind": "handkerchief", "n": 4}},
                          {"generate": {"kind": "handkerchief", "n": 4},
                           "transform": {"rotation": [90, 0, 0], "translation": [0, 0.1, 0]}}]})";
    const Run tangled = finesse_cli("check tangled.json --json", dir);
    CHECK(tangled.code == 0);
    const auto t = nlohmann::json::parse(tangled.out);
    CHECK(t["cloths"][0]["self_intersecting_pairs"].size() > 0);
    CHECK(t["counts"]["cloth_self_pairs"] == t["cloths"][0]["self_intersecting_pairs"].size());
    REQUIRE(t["cloth_cloth"].size() == 3);
    CHECK(t["cloth_cloth"][0]["intersecting_pairs"].empty());
    CHECK(t["cloth_cloth"][2]["cloths"] == nlohmann::json::array({1, 2}));
    CHECK(t["cloth_cloth"][2]["intersecting_pairs"].size() > 0);
    CHECK(t["counts"]["cloth_cloth_pairs"] == t["cloth_cloth"][2]["intersecting_pairs"].size());
    CHECK(t["clean_start"] == true);

    // An unset variable in a mesh path: one line naming the path and the variable.
    ::unsetenv("FINESSE_CLI_TEST_UNSET");
    std::ofstream(dir / "unset.json") << R"({"cloths": [{"mesh": "${FINESSE_CLI_TEST_UNSET}/a.obj"}]})";
    check_one_line_error(finesse_cli("check unset.json", dir),
                         "unset.json: /cloths/0/mesh: environment variable FINESSE_CLI_TEST_UNSET is not set");
}

TEST_CASE("cli: ccd prints one result per query, --check counts and fails on a false negative")
{
    const fs::path dir = test::temp_dir("cli-ccd");
    // Query 1: a vertex falling through a still triangle (truth 1). Query 2:
    // the same vertex passing beside it, labelled 1 on purpose: a false negative.
    auto rows = [](const std::string& p0, const std::string& p1, int truth) {
        std::string out;
        for (const std::string& row : {p0, std::string("0,1,0,1,0,1"), std::string("1,1,0,1,0,1"),
                                       std::string("0,1,1,1,0,1"), p1, std::string("0,1,0,1,0,1"),
                                       std::string("1,1,0,1,0,1"), std::string("0,1,1,1,0,1")}) {
            out += row;
            out += truth ? ",1\n" : ",0\n";
        }
        return out;
    };
    std::ofstream(dir / "good.csv") << rows("1,4,1,4,1,1", "1,4,1,4,-1,1", 1) << rows("2,1,2,1,1,1", "2,1,2,1,-1,1", 0);
    std::ofstream(dir / "bad.csv") << rows("2,1,2,1,1,1", "2,1,2,1,-1,1", 1);
    const Run plain = finesse_cli("ccd good.csv --type vf", dir);
    CHECK(plain.code == 0);
    CHECK(plain.out == "1\n0\n");
    const Run check = finesse_cli("ccd good.csv --type vf --check --json", dir);
    CHECK(check.code == 0);
    const auto j = nlohmann::json::parse(check.out);
    CHECK(j["true_positives"] == 1);
    CHECK(j["true_negatives"] == 1);
    CHECK(j["false_negatives"] == 0);
    CHECK(finesse_cli("ccd bad.csv --type vf --check", dir).code == 3);
    CHECK(finesse_cli("ccd good.csv", dir).code == 2);  // --type is required
    std::ofstream(dir / "short.csv") << "0,1,0,1,0,1,0\n";
    check_one_line_error(finesse_cli("ccd short.csv --type ee", dir), "short.csv: 1 rows, not a multiple of 8");
}

TEST_CASE("cli: generate tangle then analyze as text and as JSON")
{
    const fs::path dir = test::temp_dir("cli-analyze");
    for (const std::string type : {"closed", "cross", "eight", "ll", "bibi", "bbii", "bli"}) {
        CAPTURE(type);
        const Run gen = finesse_cli("generate tangle --type " + type + " --n 12 -o t.obj", dir);
        REQUIRE(gen.code == 0);
        const Run text = finesse_cli("analyze t.obj", dir);
        CHECK(text.code == 0);
        std::string upper = type;
        std::transform(upper.begin(), upper.end(), upper.begin(), [](unsigned char c) { return std::toupper(c); });
        CHECK(text.out.find("intersection(s): " + upper + " 1") != std::string::npos);
        CHECK(text.out.find("red* triangles") != std::string::npos);

        const Run json = finesse_cli("analyze t.obj --json --threads 1", dir);
        REQUIRE(json.code == 0);
        const nlohmann::json report = nlohmann::json::parse(json.out);
        CHECK(report["counts"]["intersections_by_type"][upper] == 1);
        REQUIRE(report["intersections"].size() == 1);
        CHECK(report["intersections"][0]["type"] == upper);
        CHECK(report["counts"]["intersecting_pairs"] == report["pairs"].size());
        CHECK(report["counts"]["red_vertices"] == report["coloring"]["red_vertices"].size());
        CHECK(report["counts"]["red_star_triangles"] == report["coloring"]["red_star_triangles"].size());
        for (const auto& pair : report["pairs"])
            CHECK(pair[0].get<int>() < pair[1].get<int>());
        for (const auto& path : report["paths"]) {
            CHECK(path["type"] == upper);
            CHECK(path["segments"].size() == path["side_a"].size());
            for (const auto& point : path["points"])
                CHECK((point.contains("loop_vertex") || (point.contains("edge") && point.contains("triangle"))));
        }
        // The same bytes with 1 and 2 threads.
        CHECK(finesse_cli("analyze t.obj --json --threads 2", dir).out == json.out);
    }
}

TEST_CASE("cli: analyze refuses what it cannot analyze in one line")
{
    const fs::path dir = test::temp_dir("cli-analyze-bad");
    check_one_line_error(finesse_cli("analyze missing.obj", dir), "missing.obj");
    // A fin: three triangles on one edge.
    write_file_atomically(dir / "fin.obj", [](std::ostream& out) {
        out << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n";
    });
    const Run fin = finesse_cli("analyze fin.obj", dir);
    check_one_line_error(fin, "fin.obj: intersection analysis: edge (0, 1) has more than two triangles");
    CHECK(fin.code == 1);
}

TEST_CASE("cli: plot the untangling of an ESEF run as SVG and refuse what it cannot plot")
{
    const fs::path dir = test::temp_dir("cli-plot");
    std::ofstream(dir / "ll.json") << R"({"cloths": [{"generate": {"kind": "tangle", "type": "ll", "n": 8}, "pinned": [0, 8]}],
        "gravity": [0, 0, 0], "steps": 5, "dch": {"method": "esef"}, "output": {"frames": false}})";
    REQUIRE(finesse_cli("run ll.json --out out --threads 2", dir).code == 0);
    const Run p = finesse_cli("plot out/stats.jsonl -o plot.svg --title 'LL & ESEF'", dir);
    CHECK(p.code == 0);
    CHECK(p.out == "wrote plot.svg (5 steps)\n");
    const std::string svg = read_file(dir / "plot.svg");
    CHECK(svg.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg ", 0) == 0);
    CHECK(svg.size() - svg.rfind("</svg>\n") == 7);
    CHECK(std::count(svg.begin(), svg.end(), '<') == std::count(svg.begin(), svg.end(), '>'));
    CHECK(svg.find("<title>LL &amp; ESEF</title>") != std::string::npos);
    const auto red = svg.find("<polyline class=\"red-vertices\"");
    REQUIRE(red != std::string::npos);
    const std::string points = svg.substr(red, svg.find("/>", red) - red);
    CHECK(std::count(points.begin(), points.end(), ',') == 5);  // one x,y per step
    CHECK(finesse_cli("plot out/stats.jsonl -o plot.svg --title 'LL & ESEF'", dir).code == 0);
    CHECK(read_file(dir / "plot.svg") == svg);  // the same bytes again
    CHECK(finesse_cli("plot --help", dir).out.find("--title") != std::string::npos);

    // Bad input: one line, a non-zero exit, no output file.
    const std::string stats = read_file(dir / "out" / "stats.jsonl");
    std::ofstream(dir / "bad.jsonl") << stats.substr(0, stats.find('\n') + 1) << "not json\n";
    check_one_line_error(finesse_cli("plot bad.jsonl -o bad.svg", dir), "bad.jsonl:2: invalid JSON: ");
    nlohmann::json plain = nlohmann::json::parse(stats.substr(0, stats.find('\n')));
    plain.erase("dch");
    std::ofstream(dir / "plain.jsonl") << plain.dump() << "\n";
    check_one_line_error(finesse_cli("plot plain.jsonl -o plain.svg", dir), "plain.jsonl: no DCH stats");
    const Run png = finesse_cli("plot out/stats.jsonl -o plot.png", dir);
    check_one_line_error(png, "plot.png: only SVG is written");
    CHECK(png.code == 2);
    CHECK_FALSE(fs::exists(dir / "bad.svg"));
    CHECK_FALSE(fs::exists(dir / "plain.svg"));
    CHECK_FALSE(fs::exists(dir / "plot.png"));
}

TEST_CASE("cli: compare writes the table and the plot and refuses unknown names")
{
    const fs::path dir = test::temp_dir("cli-compare");
    const Run run = finesse_cli("compare --steps 3 --cases eight,ll --methods esef,none --out cmp --threads 2", dir);
    CAPTURE(run.err);
    REQUIRE(run.code == 0);
    const nlohmann::json j = nlohmann::json::parse(read_file(dir / "cmp" / "compare.json"));
    CHECK(j["step_limit"] == 3);
    CHECK(j["methods"] == nlohmann::json{"none", "esef"});  // the command's order, not the option's
    REQUIRE(j["cases"].size() == 2);
    CHECK(j["cases"][0]["name"] == "eight");
    CHECK(j["cases"][1]["runs"]["none"]["cell"].get<std::string>().rfind("unresolved after 3: ", 0) == 0);
    const std::string md = read_file(dir / "cmp" / "compare.md");
    CHECK(run.out.find(md) == 0);
    CHECK(md.find("| case | `none` | `esef` |") != std::string::npos);
    const std::string svg = read_file(dir / "cmp" / "compare.svg");
    CHECK(svg.size() - svg.rfind("</svg>\n") == 7);
    CHECK(finesse_cli("compare --steps 3 --cases eight,ll --methods esef,none --out cmp --threads 1", dir).code == 0);
    CHECK(read_file(dir / "cmp" / "compare.svg") == svg);  // the same bytes with another thread count

    for (const std::string bad : {"--methods esef,magic", "--cases closed,knot"}) {
        const Run r = finesse_cli("compare --steps 1 --out refused " + bad, dir);
        check_one_line_error(r, bad.find("magic") != std::string::npos ? "unknown name 'magic'" : "unknown name 'knot'");
        CHECK(r.code == 2);
        CHECK_FALSE(fs::exists(dir / "refused"));
    }
    for (const std::string bad : {"--fan-rule loose", "--green-guard always"}) {
        const Run r = finesse_cli("compare --steps 1 --cases ll --out refused " + bad, dir);
        check_one_line_error(r, bad.find("loose") != std::string::npos ? "loose" : "always");
        CHECK(r.code == 2);
        CHECK_FALSE(fs::exists(dir / "refused"));
    }
    // ESEF's settings reach the runs: the ll case with the predicted rule and
    // the guard is clean after 1 step, as with the defaults (6 steps before
    // LL corridors, docs/benchmarks.md table 10).
    const Run predicted = finesse_cli(
        "compare --steps 20 --cases ll --methods esef --fan-rule predicted --green-guard vertices --out cmp-p", dir);
    CHECK(predicted.code == 0);
    const nlohmann::json p = nlohmann::json::parse(read_file(dir / "cmp-p" / "compare.json"));
    CHECK(p["cases"][0]["runs"]["esef"]["clean_after"] == 1);
}
