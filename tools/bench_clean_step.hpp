#pragma once
// finesse-bench --clean-step: the cloth step without contact, stage by stage
// (docs/benchmarks.md, "The clean step"): CHOLMOD's fill-reducing orderings
// on cloth matrices, CHOLMOD's OpenMP threads, and the whole step (assembly,
// solve) of a hanging garment and of a 50k-vertex handkerchief on 1 and 2
// threads, with and without factorization reuse, next to one fresh
// factorization + solve of the same matrix in the same run. A benchmark: it
// measures and prints, it asserts nothing.

#include <filesystem>
#include <optional>
#include <vector>

namespace finesse::bench {

struct CleanStepOptions {
    /// A scene file whose first cloth hangs (tshirt-on-body.json): its
    /// obstacles and collision handling are dropped and the vertices within
    /// pin_band of its highest point (world y) are pinned. Without it, only
    /// the handkerchiefs run.
    std::optional<std::filesystem::path> garment_scene;
    double pin_band = 0.03;  ///< m, below the garment's highest vertex
    int32_t steps = 50;      ///< measured steps per run, after one warm-up step
    int32_t sheet_cells = 223;  ///< cells per side of the large handkerchief (223: 50,176 vertices)
    int32_t sheet_steps = 10;   ///< measured steps of the large handkerchief
    std::vector<int> threads = {1, 2};
    int32_t repeats = 5;  ///< repetitions of each factorization timing (the median is shown)
    bool quick = false;   ///< tiny sizes for the test suite's smoke run
};

void clean_step(const CleanStepOptions& options);

/// finesse-bench --blas: which BLAS the process loaded (OpenBLAS's
/// openblas_get_config, when it is OpenBLAS), one factorization + solve of
/// the garment's (or, without it, a handkerchief's) matrix, and whether
/// CHOLMOD called from two threads at once without CholmodSolver's lock
/// gives the answer of one thread alone (`pairs` factorize + solve pairs on
/// TBB's threads). Run it once per BLAS (LD_LIBRARY_PATH, docs/benchmarks.md).
void blas_check(const CleanStepOptions& options, int32_t pairs);

} // namespace finesse::bench
