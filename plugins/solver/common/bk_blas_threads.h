/*
 * plugins/solver/common/bk_blas_threads.h - the OpenBLAS thread count
 * during a solve, set and restored (plbfgs).
 *
 * bk_ = "backend kit": the static-inline helpers in plugins/solver/common/
 * that the minimisation backends share (a backend is one shared object and
 * links no common library).  Private to plugins/solver/; not an ABI.
 */
#ifndef LCEM_BK_BLAS_THREADS_H
#define LCEM_BK_BLAS_THREADS_H

#include <dlfcn.h>

/* The BLAS thread count during a solve.  OpenBLAS's idle worker threads
 * spin in sched_yield between calls; with CHOLMOD's many small supernodal
 * triangular solves between our own (multi-threaded) assembly calls they
 * take a third of the machine (perf, 100 x 40 Down-Up on 2 cores).  The
 * count is process-wide, so it is set for the solve and restored after.
 * Looked up with dlsym: no link-time dependence on OpenBLAS (another BLAS
 * simply has no such knob, and nthreads is then ignored). */
typedef struct bk_blas_threads {
    void (*set)(int);
    int saved; /* -1: nothing to restore */
} bk_blas_threads;

static inline void bk_blas_threads_limit(bk_blas_threads *b, int nthreads)
{
    b->saved = -1;
    b->set = NULL;
    if (nthreads <= 0) return; /* the library's own choice */
    void *set = dlsym(RTLD_DEFAULT, "openblas_set_num_threads");
    void *get = dlsym(RTLD_DEFAULT, "openblas_get_num_threads");
    if (!set || !get) return;
    /* POSIX guarantees that dlsym's object pointer converts to a function pointer */
    int (*getf)(void);
    *(void **)&getf = get;
    *(void **)&b->set = set;
    b->saved = getf();
    b->set(nthreads);
}

static inline void bk_blas_threads_restore(bk_blas_threads *b)
{
    if (b->set && b->saved > 0) b->set(b->saved);
    b->saved = -1;
}

#endif
