/*
 * core/solve/status.c - the names of solver statuses (see solve.h): the
 * readable one for messages and the machine-readable key of the JSON
 * summary and of Lua results.
 */
#include "solve/solve.h"

const char *lcem_status_name(int st)
{
    switch (st) {
    case LCEM_CONVERGED_GRAD: return "converged (gradient)";
    case LCEM_CONVERGED_ENERGY: return "converged (energy change)";
    case LCEM_STOP_MAXITER: return "iteration limit";
    case LCEM_STOP_MAXEVAL: return "evaluation limit";
    case LCEM_STOP_TIME: return "time limit";
    case LCEM_STOP_INTERRUPTED: return "interrupted";
    case LCEM_FAIL_STALLED: return "stalled";
    case LCEM_FAIL_NONFINITE: return "non-finite energy";
    case LCEM_FAIL_LINALG: return "linear algebra failure";
    case LCEM_FAIL_BACKEND: return "backend failure";
    default: return st > 0 ? "stopped" : "failed";
    }
}

const char *lcem_status_key(int status)
{
    switch (status) {
    case LCEM_RUNNING: return "running";
    case LCEM_CONVERGED_GRAD: return "converged-gradient";
    case LCEM_CONVERGED_ENERGY: return "converged-energy";
    case LCEM_STOP_MAXITER: return "max-iterations";
    case LCEM_STOP_MAXEVAL: return "max-evaluations";
    case LCEM_STOP_TIME: return "max-time";
    case LCEM_STOP_INTERRUPTED: return "interrupted";
    case LCEM_FAIL_STALLED: return "failed-stalled";
    case LCEM_FAIL_NONFINITE: return "failed-nonfinite";
    case LCEM_FAIL_LINALG: return "failed-linalg";
    case LCEM_FAIL_BACKEND: return "failed-backend";
    default: return status < 0 ? "failed" : "unknown";
    }
}
