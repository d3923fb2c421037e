/* tests/unit/test_loop_gmsh.c - meshes written by the installed gmsh (the
 * first argument, the path found by meson, or "" when gmsh is not installed:
 * the test is then skipped, exit 77) are read in MSH 4.1 ASCII and binary:
 * both give the same mesh, every boundary edge carries a curve of the
 * expected physical group, the area is the disc's / annulus's to the
 * polygonal error, and the Loop net builds.  gmsh runs through posix_spawn
 * with fixed arguments (no shell). */
#include <math.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fem/loop/loop.h"
#include "fem/loop/msh.h"
#include "test_util.h"

extern char **environ;

static int run_gmsh(const char *gmsh, const char *geo, const char *out, int binary)
{
    char *argv[10];
    int k = 0;
    argv[k++] = (char *)gmsh;
    argv[k++] = (char *)"-2";
    argv[k++] = (char *)"-format";
    argv[k++] = (char *)"msh41";
    if (binary) argv[k++] = (char *)"-bin";
    argv[k++] = (char *)"-o";
    argv[k++] = (char *)out;
    argv[k++] = (char *)geo;
    argv[k] = NULL;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    pid_t pid;
    int rc = posix_spawn(&pid, gmsh, &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc) return -1;
    int st;
    if (waitpid(pid, &st, 0) < 0) return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void check_mesh(const char *gmsh, const char *dir, const char *geo, const char *const *groups, int ngroups,
                       double area_exact, int nloops)
{
    char out[2][512];
    lcem_msh m[2];
    lcem_error err = {0};
    for (int b = 0; b < 2; b++) {
        snprintf(out[b], sizeof out[b], "%s/mesh%d.msh", dir, b);
        CHECK(run_gmsh(gmsh, geo, out[b], b) == 0);
        CHECK(lcem_msh_read(out[b], &m[b], &err) == 0);
        if (err.code) fprintf(stderr, "%s\n", err.msg);
        CHECK(m[b].binary == b);
    }
    /* ASCII and binary: the same mesh */
    CHECK(m[0].nv == m[1].nv && m[0].nt == m[1].nt && m[0].nline == m[1].nline);
    if (m[0].nv == m[1].nv && m[0].nt == m[1].nt) {
        /* gmsh prints 16 significant digits: the ASCII coordinates are the binary ones to 1 ulp or so */
        double d = 0;
        for (int k = 0; k < 3 * m[0].nv; k++) d = fmax(d, fabs(m[0].xyz[k] - m[1].xyz[k]));
        CHECK_ABS(d, 0, 1e-15);
        CHECK(memcmp(m[0].tri, m[1].tri, sizeof(int) * 3 * (size_t)m[0].nt) == 0);
    }
    lcem_trimesh *t = NULL;
    int *bt = NULL;
    CHECK(lcem_msh_trimesh(&m[0], &t, &bt, &err) == 0);
    if (!t) {
        fprintf(stderr, "%s\n", err.msg);
        return;
    }
    CHECK(t->nloops == nloops);
    double a = 0;
    for (int k = 0; k < t->nt; k++) a += lcem_trimesh_area2d(t, k);
    CHECK(fabs(a - area_exact) < 0.01 * area_exact);
    int gid[4];
    for (int g = 0; g < ngroups; g++) {
        gid[g] = lcem_msh_group_find(&m[0], groups[g], 1);
        CHECK(gid[g] >= 0);
    }
    int nb = 0, ingroup = 0;
    for (int h = 0; h < 3 * t->nt; h++) {
        if (t->twin[h] >= 0) continue;
        nb++;
        for (int g = 0; g < ngroups; g++)
            if (gid[g] >= 0 && lcem_msh_entity_in(&m[0], 1, bt[h], m[0].groups[gid[g]].tag)) {
                ingroup++;
                break;
            }
    }
    CHECK(nb > 0 && ingroup == nb);
    lcem_loop_net *n = NULL;
    CHECK(lcem_loop_net_create(t, bt, &n, &err) == 0);
    if (!n) fprintf(stderr, "%s\n", err.msg);
    fprintf(stderr, "%s: %d vertices, %d triangles, %d boundary edges, %d elements at extraordinary vertices\n", geo,
            t->nv, t->nt, nb, n ? n->nev : -1);
    lcem_loop_net_destroy(&n);
    free(bt);
    lcem_trimesh_destroy(&t);
    lcem_msh_free(&m[0]);
    lcem_msh_free(&m[1]);
    unlink(out[0]);
    unlink(out[1]);
}

int main(int argc, char **argv)
{
    if (argc < 3 || !argv[1][0]) {
        fprintf(stderr, "gmsh is not installed: skipped\n");
        return 77;
    }
    char dir[] = "/tmp/lcem_test_gmsh_XXXXXX";
    if (!mkdtemp(dir)) return 1;
    char geo[1024];
    const char *disc[] = {"rim"}, *ann[] = {"outer", "inner"};
    snprintf(geo, sizeof geo, "%s/disc.geo", argv[2]);
    check_mesh(argv[1], dir, geo, disc, 1, M_PI, 1);
    snprintf(geo, sizeof geo, "%s/annulus.geo", argv[2]);
    check_mesh(argv[1], dir, geo, ann, 2, M_PI * (1 - 0.16), 2);
    rmdir(dir);
    return test_summary("loop_gmsh");
}
