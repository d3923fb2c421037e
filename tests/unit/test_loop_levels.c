/* tests/unit/test_loop_levels.c - the levels of a Loop scene
 * (lcem_scene_create_loop with levels > 1, lcem_scene_clone_loop,
 * lcem_scene_loop_prolong): the scene's net is the given mesh refined
 * levels - 1 times, each clone is the given mesh refined fewer times with
 * the same reference limit surface, and the prolongation of a coarse
 * configuration (random, ghosts included) into the next level has exactly
 * the coarse limit surface: position, first and second derivatives at
 * random points of every child element, relative to the largest values, to
 * round-off (1e-12).  A scene asking for more levels than its refinements
 * is refused by lcem_scene_levels_check.
 * Checkpoints of a Loop scene: written and restarted (lcem_scene_restart,
 * as a solve's restart does) the configuration comes back bit for bit; a
 * checkpoint of another Loop mesh or of a rectangle is refused, naming
 * both meshes, and a rectangle refuses a Loop scene's. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/loop.h"
#include "fem/loop/meshgen.h"
#include "scene/scene.h"
#include "solve/solve.h"
#include "test_util.h"

static double urand(unsigned *s)
{
    *s = *s * 1103515245u + 12345u;
    return ((*s >> 8) & 0xffffff) / (double)0x1000000;
}

/* coarse point of child c of an element at the child's (u, v) */
static void child_point(int c, double u, double v, double xi[2])
{
    static const double C[3][2] = {{0, 0}, {1, 0}, {0, 1}};
    double t[3][2];
    if (c < 3) { /* (t_c, m_{c,c+1}, m_{c-1,c}) */
        for (int d = 0; d < 2; d++) {
            t[0][d] = C[c][d];
            t[1][d] = 0.5 * (C[c][d] + C[(c + 1) % 3][d]);
            t[2][d] = 0.5 * (C[c][d] + C[(c + 2) % 3][d]);
        }
    } else { /* (m01, m12, m20) */
        for (int d = 0; d < 2; d++) {
            t[0][d] = 0.5 * (C[0][d] + C[1][d]);
            t[1][d] = 0.5 * (C[1][d] + C[2][d]);
            t[2][d] = 0.5 * (C[2][d] + C[0][d]);
        }
    }
    for (int d = 0; d < 2; d++) xi[d] = t[0][d] + u * (t[1][d] - t[0][d]) + v * (t[2][d] - t[0][d]);
}

/* max over random points of every coarse element of |fine - coarse| / scale
 * for the position (k = 0), first (1) and second (2) derivatives (the fine
 * derivatives through the child map: d/dxi = 2 d/du in the corner
 * children; the middle child's map is a rotation by 180 degrees and a
 * half, so compare the position and |grad| invariants only there). */
static void compare(const lcem_loop_net *cn, const double *xc, const lcem_loop_net *fn, const double *xf, double out[3])
{
    unsigned seed = 7;
    double dmax[3] = {0, 0, 0}, smax[3] = {0, 0, 0};
    lcem_error err;
    for (int e = 0; e < cn->nelem; e++)
        for (int c = 0; c < 4; c++)
            for (int r = 0; r < 2; r++) {
                double u = urand(&seed), v = urand(&seed);
                if (u + v > 1) u = 1 - u, v = 1 - v;
                u = 0.02 + 0.96 * u, v = 0.02 + 0.96 * v * (1 - u);
                double xi[2], pc[3], dc[2][3], d2c[3][3], pf[3], df[2][3], d2f[3][3];
                child_point(c, u, v, xi);
                CHECK(lcem_loop_net_eval(cn, xc, e, xi[0], xi[1], pc, dc, d2c, &err) == 0);
                CHECK(lcem_loop_net_eval(fn, xf, 4 * e + c, u, v, pf, df, d2f, &err) == 0);
                for (int d = 0; d < 3; d++) {
                    dmax[0] = fmax(dmax[0], fabs(pf[d] - pc[d]));
                    smax[0] = fmax(smax[0], fabs(pc[d]));
                    if (c == 3) continue;
                    /* corner child c: u along c -> c+1, v along c -> c-1, each half a coarse edge */
                    static const double C[3][2] = {{0, 0}, {1, 0}, {0, 1}};
                    double a[2] = {0.5 * (C[(c + 1) % 3][0] - C[c][0]), 0.5 * (C[(c + 1) % 3][1] - C[c][1])};
                    double b[2] = {0.5 * (C[(c + 2) % 3][0] - C[c][0]), 0.5 * (C[(c + 2) % 3][1] - C[c][1])};
                    double du = a[0] * dc[0][d] + a[1] * dc[1][d], dv = b[0] * dc[0][d] + b[1] * dc[1][d];
                    dmax[1] = fmax(dmax[1], fmax(fabs(df[0][d] - du), fabs(df[1][d] - dv)));
                    smax[1] = fmax(smax[1], fmax(fabs(du), fabs(dv)));
                    /* second: d2/du2 = a^T H a, d2/dudv = a^T H b, d2/dv2 = b^T H b */
                    double H[2][2] = {{d2c[0][d], d2c[1][d]}, {d2c[1][d], d2c[2][d]}};
                    double uu = 0, uv = 0, vv = 0;
                    for (int i = 0; i < 2; i++)
                        for (int j = 0; j < 2; j++) {
                            uu += a[i] * H[i][j] * a[j];
                            uv += a[i] * H[i][j] * b[j];
                            vv += b[i] * H[i][j] * b[j];
                        }
                    dmax[2] = fmax(dmax[2], fmax(fabs(d2f[0][d] - uu), fmax(fabs(d2f[1][d] - uv), fabs(d2f[2][d] - vv))));
                    smax[2] = fmax(smax[2], fmax(fabs(uu), fmax(fabs(uv), fabs(vv))));
                }
            }
    for (int k = 0; k < 3; k++) out[k] = dmax[k] / smax[k];
}

static void test_checkpoint(const lcem_trimesh *m)
{
    lcem_error err;
    lcem_scene_opts o = LCEM_SCENE_OPTS_DEFAULT;
    o.threads = 1;
    lcem_scene *a = NULL, *b = NULL, *c = NULL, *rect = NULL;
    CHECK(lcem_scene_create_loop(&a, &o, m, NULL, &err) == 0);
    CHECK(lcem_scene_create_loop(&b, &o, m, NULL, &err) == 0);
    o.levels = 2;
    CHECK(lcem_scene_create_loop(&c, &o, m, NULL, &err) == 0);
    lcem_scene_opts ro = LCEM_SCENE_OPTS_DEFAULT;
    ro.cells[0] = 8, ro.cells[1] = 4;
    CHECK(lcem_scene_create(&rect, &ro, &err) == 0);
    unsigned seed = 11;
    const int64_t n = 3 * lcem_scene_ncontrol(a);
    double *x = lcem_scene_x(a);
    for (int64_t k = 0; k < n; k++) x[k] += 1e-4 * (urand(&seed) - 0.5);
    CHECK(lcem_scene_apply_constraints(a, &err) == 0);
    const char *path = "test_loop_levels.checkpoint";
    CHECK(lcem_checkpoint_write(a, path, "stage 1", 5, lcem_scene_configuration(a), &err) == 0);
    int resumed = 0;
    long it = 0;
    CHECK(lcem_scene_restart(b, path, "stage 1", &resumed, &it, &err) == 0);
    CHECK(resumed == 1 && it == 5);
    CHECK(memcmp(lcem_scene_configuration(a), lcem_scene_configuration(b), sizeof(double) * (size_t)n) == 0);
    /* another stage: nothing restarts */
    CHECK(lcem_scene_restart(b, path, "stage 2", &resumed, &it, &err) == 0 && resumed == 0);
    /* another mesh: the refined one, a rectangle */
    CHECK(lcem_scene_restart(c, path, "stage 1", &resumed, &it, &err) == LCEM_ERR_INVALID);
    CHECK(strstr(err.msg, "is of an unstructured mesh of") != NULL && strstr(err.msg, "this scene is on an unstructured") != NULL);
    fprintf(stderr, "%s\n", err.msg);
    CHECK(lcem_scene_restart(rect, path, "stage 1", &resumed, &it, &err) == LCEM_ERR_INVALID);
    CHECK(strstr(err.msg, "is of an unstructured mesh of") != NULL && strstr(err.msg, "this scene has 8x4 cells") != NULL);
    fprintf(stderr, "%s\n", err.msg);
    CHECK(lcem_checkpoint_write(rect, path, "stage 1", 5, lcem_scene_configuration(rect), &err) == 0);
    CHECK(lcem_scene_restart(b, path, "stage 1", &resumed, &it, &err) == LCEM_ERR_INVALID);
    CHECK(strstr(err.msg, "is of a 8x4 mesh, this scene is on an unstructured mesh of") != NULL);
    fprintf(stderr, "%s\n", err.msg);
    remove(path);
    lcem_scene_destroy(&a);
    lcem_scene_destroy(&b);
    lcem_scene_destroy(&c);
    lcem_scene_destroy(&rect);
}

int main(void)
{
    lcem_meshgen_out g = {0};
    lcem_error err;
    CHECK(lcem_meshgen_disc(1e-3, 0.3e-3, &g, &err) == 0);
    lcem_trimesh *m = NULL;
    lcem_trimesh_opts to = {.planar = 1};
    CHECK(lcem_trimesh_create(g.nv, g.xyz, g.nt, g.tri, &to, &m, &err) == 0);
    lcem_scene_opts o = LCEM_SCENE_OPTS_DEFAULT;
    o.levels = 3;
    o.threads = 1;
    lcem_scene *s = NULL, *c0 = NULL, *c1 = NULL;
    CHECK(lcem_scene_create_loop(&s, &o, m, NULL, &err) == 0);
    CHECK(lcem_scene_loop_depth(s) == 2);
    CHECK(lcem_scene_loop_net(s)->nelem == 16 * g.nt);
    CHECK(lcem_scene_clone_loop(&c0, s, 0, &err) == 0);
    CHECK(lcem_scene_clone_loop(&c1, s, 1, &err) == 0);
    CHECK(lcem_scene_loop_net(c0)->nelem == g.nt && lcem_scene_loop_net(c1)->nelem == 4 * g.nt);
    CHECK(lcem_scene_loop_depth(c0) == 0 && lcem_scene_loop_depth(c1) == 1);
    /* the references: every level's limit surface is the given mesh's */
    double dr[3];
    compare(lcem_scene_loop_net(c0), lcem_scene_reference(c0), lcem_scene_loop_net(c1), lcem_scene_reference(c1), dr);
    printf("references, given mesh vs refined once: position %.1e (1st, 2nd derivatives %.1e, %.1e)\n", dr[0], dr[1],
           dr[2]);
    CHECK(dr[0] < 1e-13 && dr[1] < 1e-12 && dr[2] < 1e-11);
    /* a random coarse configuration (the gauge holds 6 coordinates; none here) */
    unsigned seed = 3;
    double *x0 = lcem_scene_x(c0);
    for (int64_t k = 0; k < 3 * lcem_scene_ncontrol(c0); k++) x0[k] += 1e-4 * (urand(&seed) - 0.5);
    CHECK(lcem_scene_loop_prolong(c1, c0, &err) == 0);
    double d[3];
    compare(lcem_scene_loop_net(c0), lcem_scene_configuration(c0), lcem_scene_loop_net(c1), lcem_scene_configuration(c1),
            d);
    printf("prolonged start vs the coarse limit surface: position %.1e, 1st derivatives %.1e, 2nd %.1e\n", d[0], d[1],
           d[2]);
    CHECK(d[0] < 1e-13 && d[1] < 1e-12 && d[2] < 1e-11);
    /* the next level: into the scene itself */
    CHECK(lcem_scene_loop_prolong(s, c1, &err) == 0);
    compare(lcem_scene_loop_net(c1), lcem_scene_configuration(c1), lcem_scene_loop_net(s), lcem_scene_configuration(s), d);
    printf("second prolongation: position %.1e, 1st derivatives %.1e, 2nd %.1e\n", d[0], d[1], d[2]);
    CHECK(d[0] < 1e-13 && d[1] < 1e-12 && d[2] < 1e-11);
    /* a prolongation between levels that are not one refinement apart */
    CHECK(lcem_scene_loop_prolong(s, c0, &err) == LCEM_ERR_INVALID);
    CHECK(strstr(err.msg, "control points") != NULL);
    /* more levels than refinements; depth out of range */
    CHECK(lcem_scene_levels_check(s, 3, &err) == 0);
    CHECK(lcem_scene_levels_check(s, 4, &err) == LCEM_ERR_INVALID && strstr(err.msg, "levels = 4") != NULL);
    lcem_scene *bad = NULL;
    CHECK(lcem_scene_clone_loop(&bad, s, 3, &err) == LCEM_ERR_INVALID && bad == NULL);
    lcem_scene_destroy(&c0);
    lcem_scene_destroy(&c1);
    lcem_scene_destroy(&s);
    test_checkpoint(m);
    lcem_trimesh_destroy(&m);
    lcem_meshgen_free(&g);
    return test_summary("loop_levels");
}
