/* tests/unit/test_loop_weak.c - boundaries of a Loop scene imposed weakly
 * (impose = weak: the penalty of bc/weakbc.h on the boundary edges): on a
 * disc (positioned, clamped) and an annulus (outer positioned, inner
 * clamped) and a square with a triangular hole (outer positioned, hole
 * clamped) the penalty's gradient and constant Hessian agree with central
 * differences of its energy (to 1e-6 of their largest entries), scaled as
 * the scene scales it (the Laplacian term's Hessian diagonal at the
 * boundary); the points carry the patches' control points (more than 12
 * at the hole's corners, boundary vertices of more than 3 triangles); every
 * control point stays free; the scene's evaluation reports the penalty
 * apart from the terms; and the reactions are the penalty's force. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bc/constraints.h"
#include "fem/loop/loop.h"
#include "fem/loop/meshgen.h"
#include "problem/problem.h"
#include "scene/scene.h"
#include "test_kernels.h"
#include "test_util.h"
#include "test_weak.h"

static const lcem_energy_ops ops_lap = OPS("lap", LCEM_IN_LAPX, k_lap);

/* a smooth non-affine boundary curve and slope (the answer is not the start) */
static int curve(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)ud, (void)err;
    out[0] = 1.2 * X[0] + 0.05 * X[1] * X[1];
    out[1] = 0.9 * X[1];
    out[2] = 0.1 * sin(2 * X[0]) * cos(X[1]);
    return 0;
}

static int slope(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)ud, (void)err;
    const double r = hypot(X[0], X[1]);
    out[0] = -X[0] / r, out[1] = -X[1] / r, out[2] = 0.2 * X[0];
    return 0;
}

static int start(void *ud, const double X[2], double out[3], lcem_error *err)
{
    (void)ud, (void)err;
    out[0] = X[0] * (1 + 0.05 * sin(3 * X[1]));
    out[1] = X[1] * (1 - 0.03 * cos(2 * X[0]));
    out[2] = 0.1 * sin(X[0] + 2 * X[1]);
    return 0;
}

/* kinds[t]: LCEM_BC_* of boundary loop t (0 = free) */
static void check_mesh(const char *what, lcem_meshgen_out *g, const lcem_bc_kind kinds[2], int irregular)
{
    lcem_error err;
    lcem_trimesh *m = NULL;
    lcem_trimesh_opts to = {.planar = 1};
    CHECK(lcem_trimesh_create(g->nv, g->xyz, g->nt, g->tri, &to, &m, &err) == 0);
    lcem_scene_opts o = LCEM_SCENE_OPTS_DEFAULT;
    o.impose = LCEM_IMPOSE_WEAK;
    o.threads = 1;
    lcem_scene *s = NULL;
    CHECK(m && lcem_scene_create_loop(&s, &o, m, NULL, &err) == 0);
    if (!s) {
        lcem_trimesh_destroy(&m);
        return;
    }
    CHECK(lcem_scene_add_term(s, "lap", &ops_lap, NULL, NULL, NULL, &err) >= 0);
    for (int t = 0; t < 2; t++) {
        if (!kinds[t]) continue;
        char name[16];
        snprintf(name, sizeof name, "loop%d", t);
        CHECK(lcem_scene_set_mesh_boundary(s, name, 1, &t, kinds[t], curve, NULL,
                                           kinds[t] == LCEM_BC_CLAMPED ? slope : NULL, NULL, 0, &err) == 0);
    }
    CHECK(lcem_scene_set_configuration(s, start, NULL, &err) == 0);
    lcem_eval_result res;
    CHECK(lcem_scene_evaluate(s, &res, NULL, &err) == 0); /* scales the penalty */
    lcem_prob *p = NULL;
    CHECK(lcem_scene_problem(s, &p, &err) == 0);
    const lcem_pattern *pat = p ? lcem_prob_pattern(p, &err) : NULL;
    const lcem_dofmap *map = p ? lcem_prob_dofmap(p) : NULL;
    lcem_weak *w = map ? map->weak : NULL;
    CHECK(pat && w && w->scaled);
    if (pat && w && w->scaled) {
        const int64_t N = map->n_full;
        CHECK(map->n_free == N && map->m == 0); /* a penalty, no rows */
        int kmax = 0;
        for (int64_t q = 0; q < w->nq; q++)
            kmax = (int)fmax(kmax, (double)(w->qstart[q + 1] - w->qstart[q]));
        for (int gi = 0; gi < w->ngroup; gi++) {
            const lcem_weak_group *G = &w->grp[gi];
            fprintf(stderr, "%s: %s, kind %d, %d edges, mu %.3e, mun %.3e\n", what, G->name, G->kind, G->ncell, G->mu,
                    G->mun);
            CHECK(G->mu > 0 && (G->kind == 2) == (G->mun > 0));
        }
        fprintf(stderr, "%s: %lld points, up to %d control points each, start penalty %.2e J\n", what,
                (long long)w->nq, kmax, res.penalty);
        CHECK(!irregular || kmax > 12);
        double *x = malloc(sizeof(double) * (size_t)N);
        for (int64_t k = 0; k < N; k++) x[k] = lcem_scene_x(s)[k] + 1e-3 * sin(1.7 * (double)k);
        CHECK(weak_fd_check(w, N, pat, x, what));
        /* the reported evaluation: the penalty apart, and the reactions = its force */
        lcem_prob_eval e = {.want = LCEM_WANT_GRAD};
        CHECK(lcem_prob_eval_full(p, x, &e, &err) == 0);
        CHECK(fabs(e.penalty - w->energy) <= 1e-14 * w->energy && e.penalty > 0);
        double total[LCEM_NREACTION][3], force[LCEM_NREACTION][3] = {{0}};
        CHECK(lcem_prob_reactions(p, x, total, &err) == 0);
        lcem_weak_reactions(w, x, force);
        double fmx = 0, ferr = 0;
        for (int k = 0; k < LCEM_NREACTION; k++) /* each boundary in its own slot */
            for (int c = 0; c < 3; c++) {
                fmx = fmax(fmx, fabs(force[k][c]));
                ferr = fmax(ferr, fabs(total[k][c] - force[k][c]));
            }
        fprintf(stderr, "%s: reaction %.3e, off the penalty's force by %.1e\n", what, fmx, ferr);
        CHECK(fmx > 0 && ferr <= 1e-14 * fmx);
        free(x);
    }
    lcem_scene_destroy(&s);
    lcem_trimesh_destroy(&m);
}

int main(void)
{
    lcem_error err;
    lcem_meshgen_out g = {0};
    CHECK(lcem_meshgen_disc(1.0, 0.3, &g, &err) == 0);
    check_mesh("disc, positioned", &g, (lcem_bc_kind[2]){LCEM_BC_POSITIONED, LCEM_BC_FREE}, 0);
    check_mesh("disc, clamped", &g, (lcem_bc_kind[2]){LCEM_BC_CLAMPED, LCEM_BC_FREE}, 0);
    lcem_meshgen_free(&g);
    CHECK(lcem_meshgen_annulus(0.4, 1.0, 0.25, &g, &err) == 0);
    check_mesh("annulus, positioned and clamped", &g, (lcem_bc_kind[2]){LCEM_BC_POSITIONED, LCEM_BC_CLAMPED}, 0);
    lcem_meshgen_free(&g);
    /* a square with a triangular hole: the hole's corners have more than 3
     * triangles, so the patches there have more than 12 control points */
    const double outer[8] = {-1, -1, 1, -1, 1, 1, -1, 1}, hole[6] = {-0.4, -0.3, 0.45, -0.2, 0.0, 0.5};
    const int hn[1] = {3};
    CHECK(lcem_meshgen_polygon(4, outer, 1, hn, hole, 0.25, &g, &err) == 0);
    check_mesh("square with a hole, positioned and clamped", &g,
               (lcem_bc_kind[2]){LCEM_BC_POSITIONED, LCEM_BC_CLAMPED}, 1);
    lcem_meshgen_free(&g);
    return test_summary("loop_weak");
}
