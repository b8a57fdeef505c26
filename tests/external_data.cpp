// The external tests (doctest suite and CTest label `external`) pointed at a
// data folder that lacks their files, or whose files are empty, fail: each
// runs alone in a child finesse_tests with FINESSE_DATA set to such a folder.
// So does the external collision benchmark given such paths.

#include "geometry/atomic_file.hpp"
#include "tests/support.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;

namespace {

/// This test binary (a child runs one of its test cases).
fs::path self()
{
    return fs::read_symlink("/proc/self/exe");
}

/// `text` in single quotes for the shell (no quote inside: the paths here are ours).
std::string quoted(const std::string& text)
{
    std::ostringstream out;
    out << '\'' << text << '\'';
    return out.str();
}

/// Runs `command` through the shell with stdout and stderr to `log`; the exit code.
int run(const std::string& command, const fs::path& log)
{
    std::ostringstream line;
    line << command << " >" << quoted(log.string()) << " 2>&1";
    const int status = std::system(line.str().c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// The names of the test cases of suite `external`, from --list-test-cases.
std::vector<std::string> external_test_cases(const fs::path& dir)
{
    const fs::path log = dir / "list.txt";
    REQUIRE(run(quoted(self().string()) + " --list-test-cases --test-suite=external --no-version", log) == 0);
    std::istringstream in(finesse::read_file(log));
    std::vector<std::string> names;
    // doctest prints a banner line of '=' before and after the names, then a count.
    bool inside = false;
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("[doctest]", 0) == 0) continue;
        if (line.rfind("=====", 0) == 0) {
            if (inside) break;
            inside = true;
            continue;
        }
        if (inside && !line.empty()) names.push_back(line);
    }
    return names;
}

/// A doctest filter matching exactly `name`: ',' separates filters and the
/// shell quotes with '\'', so both become '?' (any one character).
std::string filter(std::string name)
{
    for (char& c : name)
        if (c == ',' || c == '\'' || c == '\\') c = '?';
    return name;
}

/// Did a doctest run's summary say it ran exactly one test case?
bool ran_one(const std::string& out)
{
    std::size_t at = out.find("test cases:");
    if (at == std::string::npos) return false;
    at = out.find_first_not_of(' ', at + 11);
    return at != std::string::npos && out.compare(at, 3, "1 |") == 0;
}

/// `real`'s folders and files at the same paths under `mirror`, every file empty.
void mirror_empty(const fs::path& real, const fs::path& mirror)
{
    for (const auto& entry : fs::recursive_directory_iterator(real)) {
        const fs::path target = mirror / fs::relative(entry.path(), real);
        if (entry.is_directory()) fs::create_directories(target);
        else if (entry.is_regular_file()) std::ofstream(target).flush();
    }
}

} // namespace

TEST_SUITE("tests/external_data")
{
    TEST_CASE("every external test fails when FINESSE_DATA names an empty folder or one whose files are empty")
    {
        const fs::path dir = finesse::test::temp_dir("external-data");
        const std::vector<std::string> names = external_test_cases(dir);
        CAPTURE(names.size());
        REQUIRE(names.size() >= 9);  // the suite's external test cases (none may be left out)

        std::vector<std::pair<std::string, fs::path>> folders = {{"an empty folder", dir / "empty"}};
        fs::create_directories(dir / "empty");
        if (const auto data = finesse::test::shared_data(); data && fs::is_directory(*data)) {
            mirror_empty(*data, dir / "hollow");
            folders.emplace_back("the data's files, all empty", dir / "hollow");
        } else {
            MESSAGE("no data folder to mirror: only the empty folder is tried");
        }
        for (const auto& [what, folder] : folders) {
            CAPTURE(what);
            for (const std::string& name : names) {
                CAPTURE(name);
                const fs::path log = dir / "case.txt";
                std::ostringstream command;
                command << "FINESSE_DATA=" << quoted(folder.string()) << ' ' << quoted(self().string()) << ' '
                        << quoted("--test-case=" + filter(name)) << " --test-suite=external --no-version";
                const int code = run(command.str(), log);
                const std::string out = finesse::read_file(log);
                CAPTURE(out);
                CHECK(code != 0);
                // It ran (one test case), and failed, not skipped.
                CHECK(ran_one(out));
                CHECK(out.find("skipped: FINESSE_DATA") == std::string::npos);
            }
            // The external collision benchmark (CTest bench_collision_external)
            // with paths into the folder: each of its two inputs on its own.
            const std::vector<std::string> options = {
                std::string("--ccd-queries ") + quoted((folder / "ccd-sample-queries").string()),
                std::string("--body ") + quoted((folder / "bodies" / "garmentcode-mean_all.obj").string())};
            for (const std::string& option : options) {
                CAPTURE(option);
                const fs::path log = dir / "bench.txt";
                const int code = run(quoted(FINESSE_BENCH) + " --collision --quick " + option, log);
                const std::string out = finesse::read_file(log);
                CAPTURE(out);
                CHECK(code != 0);
                CHECK(out.find("finesse-bench: error: ") != std::string::npos);
            }
        }
    }
}
