#include "solver/cholmod_process.hpp"

#include <dlfcn.h>

#include <cstdlib>

namespace finesse {

namespace {

std::mutex& cholmod_lock()
{
    static std::mutex lock;
    return lock;
}

/// omp_* looked up at run time: all four, or none (no OpenMP runtime).
struct Functions {
    int (*get_levels)() = nullptr;
    void (*set_levels)(int) = nullptr;
    int (*get_threads)() = nullptr;
    void (*set_threads)(int) = nullptr;
};
const Functions& openmp_functions()
{
    static const Functions f = [] {
        Functions g;
        g.get_levels = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "omp_get_max_active_levels"));
        g.set_levels = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"));
        g.get_threads = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "omp_get_max_threads"));
        g.set_threads = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "omp_set_num_threads"));
        if (!g.get_levels || !g.set_levels || !g.get_threads || !g.set_threads) g = {};
        return g;
    }();
    return f;
}

} // namespace

std::unique_lock<std::mutex> lock_cholmod_analysis() { return std::unique_lock<std::mutex>(cholmod_lock()); }

bool blas_thread_safe()
{
    static const bool safe = [] {
        const auto parallel = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_parallel"));
        const int kind = parallel != nullptr ? parallel() : 0;
        constexpr int PTHREADS = 1;
        const bool environment_chose =
            std::getenv("OPENBLAS_NUM_THREADS") || std::getenv("GOTO_NUM_THREADS") || std::getenv("OMP_NUM_THREADS");
        if (kind == PTHREADS && !environment_chose)
            if (const auto set = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
                set(1);
        return kind != 0;
    }();
    return safe;
}

std::unique_lock<std::mutex> lock_cholmod_numeric()
{
    return blas_thread_safe() ? std::unique_lock<std::mutex>() : std::unique_lock<std::mutex>(cholmod_lock());
}

SerialOpenMp::SerialOpenMp()
{
    const Functions& f = openmp_functions();
    if (!f.set_levels) return;
    saved_levels_ = f.get_levels();
    saved_threads_ = f.get_threads();
    f.set_levels(0);
    f.set_threads(1);
}

SerialOpenMp::~SerialOpenMp()
{
    const Functions& f = openmp_functions();
    if (!f.set_levels) return;
    f.set_threads(saved_threads_);
    f.set_levels(saved_levels_);
}

} // namespace finesse
