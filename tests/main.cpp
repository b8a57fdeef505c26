#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include "tests/support.hpp"

#include <cstdlib>
#include <unistd.h>
#include <vector>

namespace finesse::test {

std::optional<std::filesystem::path> shared_data()
{
    // FINESSE_DATA (the variable scene files name the data folder by) points
    // the external tests at a folder, whether or not it exists: they then
    // fail, not skip, when it lacks the files they need.
    if (const char* env = std::getenv("FINESSE_DATA"); env && *env) return std::filesystem::path(env);
    const std::filesystem::path dir = FINESSE_SHARED_DATA_DIR;
    std::error_code ec;
    if (std::filesystem::is_directory(dir, ec)) return dir;
    return std::nullopt;
}

namespace {
struct TempRoot {
    std::filesystem::path path;
    TempRoot()
    {
        path = std::filesystem::temp_directory_path() / ("finesse-tests-" + std::to_string(::getpid()));
        std::filesystem::create_directories(path);
    }
    ~TempRoot()
    {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
};
} // namespace

std::filesystem::path temp_dir(const std::string& name)
{
    static TempRoot root;
    const auto dir = root.path / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

} // namespace finesse::test
