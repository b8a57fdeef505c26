#pragma once
// How CHOLMOD's calls share the process: one lock for the symbolic
// analyses, and for the numeric work when the BLAS cannot be called from two
// threads at once; the BLAS's own threads; CHOLMOD's OpenMP loops. Used by
// CholmodSolver and SplitCholesky, not by callers of either.

#include <mutex>

namespace finesse {

/// Locks the process's one CHOLMOD lock. It is held around CHOLMOD's
/// computations, across all solvers of the process: always around a
/// symbolic analysis (METIS and CHOLMOD's ordering code,
/// once per pattern), and around numeric factorizations and solves unless
/// the BLAS is known to be safe from several threads (blas_thread_safe).
/// Without it, solvers of different simulations running side by side (an
/// embedding application's threads, `finesse compare`) corrupt each other's
/// results under the serial OpenBLAS, which shares its work buffers between
/// threads: 4,000 factorize+solve pairs of one 480 x 480 system on TBB's
/// threads gave a wrong solution in 17-30% of them without the lock
/// (docs/benchmarks.md, table 19). One simulation solves its cloths one
/// after the other, so it never waits here.
std::unique_lock<std::mutex> lock_cholmod_analysis();

/// Whether the BLAS in the process may be called from several threads at
/// once: OpenBLAS built for threads (pthreads or OpenMP, which
/// openblas_get_parallel reports as 1 or 2) keeps its buffers per thread,
/// and 4,000 concurrent pairs gave no wrong answer under either (table 19).
/// The serial OpenBLAS (0) does not, and another BLAS is not known here:
/// both keep the lock.
///
/// The first call also gives the pthreads OpenBLAS one thread per call,
/// unless the environment chose (OPENBLAS_NUM_THREADS, GOTO_NUM_THREADS or
/// OMP_NUM_THREADS set). Its own pool would otherwise take every core for
/// each call, beside TBB's workers: a second BLAS thread made the T-shirt's
/// factorization + solve slower (48 against 32 ms, table 19), and it is
/// Debian's preferred OpenBLAS (the highest alternatives priority). The
/// OpenMP build needs nothing here (SerialOpenMp below).
bool blas_thread_safe();

/// The lock for a numeric factorization or solve, or a dense BLAS or LAPACK
/// call beside them: taken unless blas_thread_safe(); then it owns nothing.
std::unique_lock<std::mutex> lock_cholmod_numeric();

/// Runs CHOLMOD's OpenMP loops, and an OpenMP BLAS under it, on the calling
/// thread alone while it lives. Debian's CHOLMOD 3.0.14 is built with OpenMP
/// and asks for 4 threads in each of the supernodal factorization's copy and
/// scatter loops (CHOLMOD_OMP_NUM_THREADS, fixed at its build, whatever
/// OMP_NUM_THREADS says). On 2 cores, next to TBB's workers, those teams spin
/// and sleep on every supernode: on a T-shirt's matrix (10,149 rows) one
/// factorization took 2.5x as long with them (docs/benchmarks.md, table 17).
/// max-active-levels 0 makes every parallel region inactive, so it runs on
/// its one thread; num-threads 1 as well, because the OpenMP build of
/// OpenBLAS sizes its work by omp_get_max_threads() and, given a team of one
/// for a job split in two, waits forever for the missing thread (seen: a
/// hang in its first dgemm). Both settings are the calling thread's own
/// (libgomp's per-thread ICVs) and are restored afterwards. The OpenMP
/// runtime is looked up at run time, so a CHOLMOD built without OpenMP needs
/// nothing.
class SerialOpenMp {
public:
    SerialOpenMp();
    ~SerialOpenMp();
    SerialOpenMp(const SerialOpenMp&) = delete;
    SerialOpenMp& operator=(const SerialOpenMp&) = delete;

private:
    int saved_levels_ = 0, saved_threads_ = 1;
};

} // namespace finesse
