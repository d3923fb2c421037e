/* tests/inputs/plugins/wrong_kind.c - a backend plugin installed under an
 * energy file name: must be refused as the wrong kind.  Built as
 * lcem_energy_wrongkind.so. */
#include <lcem/plugin.h>
#include <lcem/solver.h>

static int create(void **st, const lcem_param_value *v, lcem_error *err)
{
    (void)v;
    (void)err;
    *st = 0;
    return 0;
}
static void destroy(void *st) { (void)st; }
static int minimize(void *st, const lcem_problem *p, double *z, lcem_solver_result *r, lcem_error *err)
{
    (void)st;
    (void)p;
    (void)z;
    (void)err;
    r->status = LCEM_STOP_MAXITER;
    return r->status;
}

static const lcem_solver_ops ops = {LCEM_SOLVER_ABI_VERSION, sizeof(lcem_solver_ops), "wrongkind",
                                    "a backend", 0, 0, 0, create, destroy, minimize};

LCEM_PLUGIN_DEFINE(LCEM_PLUGIN_SOLVER, LCEM_SOLVER_ABI_VERSION, &ops)
