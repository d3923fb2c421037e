/*
 * core/solve/checkpoint.c - the checkpoint format and restart (see solve.h).
 *
 * Format: "LCEMCKP1", then int64 nx, ny, nnodes, iteration, then the stage
 * name in 128 bytes (NUL-padded), then 3 nnodes doubles (the control
 * points), all in the host's byte order.  A scene on an unstructured mesh
 * writes nx = -1 and ny = its triangles (the net's control points are
 * nnodes, physical vertices then ghosts): no rectangle has -1 cells, so
 * neither kind of scene restarts from the other's file.
 */
#include "solve/solve.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fem/loop/loop.h"
#include "io/outfile.h"

#define MAGIC "LCEMCKP1"
#define STAGE_BYTES 128

/* The mesh words of s's header: nx, ny, nnodes (see the format above). */
static void mesh_words(const lcem_scene *s, int64_t w[3])
{
    const lcem_loop_net *net = lcem_scene_loop_net(s);
    const lcem_mesh *m = lcem_scene_mesh(s);
    w[0] = net ? -1 : m->nx;
    w[1] = net ? net->nelem : m->ny;
    w[2] = lcem_scene_ncontrol(s);
}

/* "a 100x40 mesh" or "an unstructured mesh of 360 triangles" */
static void describe(const int64_t w[3], char *buf, size_t n)
{
    if (w[0] == -1)
        snprintf(buf, n, "an unstructured mesh of %lld triangles and %lld control points", (long long)w[1],
                 (long long)w[2]);
    else
        snprintf(buf, n, "a %lldx%lld mesh", (long long)w[0], (long long)w[1]);
}

int lcem_checkpoint_write(const lcem_scene *s, const char *path, const char *stage, long iteration, const double *x,
                          lcem_error *err)
{
    lcem_outfile o;
    int rc = lcem_outfile_open(&o, path, "checkpoint", err);
    if (rc) return rc;
    int64_t head[4] = {0, 0, 0, iteration};
    mesh_words(s, head);
    char name[STAGE_BYTES] = {0};
    snprintf(name, sizeof name, "%s", stage ? stage : "");
    lcem_outfile_write(&o, MAGIC, 8);
    lcem_outfile_write(&o, head, sizeof head);
    lcem_outfile_write(&o, name, sizeof name);
    lcem_outfile_write(&o, x, sizeof(double) * 3 * (size_t)head[2]);
    return lcem_outfile_commit(&o, err);
}

/* The body after the header: 3 nnodes finite doubles into x. */
static int read_body(FILE *f, const char *path, size_t n, double *x, lcem_error *err)
{
    if (fread(x, sizeof(double), n, f) != n)
        return lcem_error_set(err, LCEM_ERR_INVALID, "checkpoint '%s' is truncated", path);
    for (size_t k = 0; k < n; k++)
        if (!isfinite(x[k]))
            return lcem_error_set(err, LCEM_ERR_INVALID, "checkpoint '%s' holds a non-finite coordinate", path);
    return LCEM_OK;
}

/* The header of the checkpoint in f: magic, mesh, iteration, stage. */
static int read_head(FILE *f, const char *path, int64_t head[4], char name[STAGE_BYTES], lcem_error *err)
{
    char magic[8];
    if (fread(magic, 1, 8, f) != 8 || memcmp(magic, MAGIC, 8) != 0 || fread(head, sizeof(int64_t) * 4, 1, f) != 1 ||
        fread(name, STAGE_BYTES, 1, f) != 1)
        return lcem_error_set(err, LCEM_ERR_INVALID, "checkpoint '%s' is not an lcem checkpoint (or truncated)", path);
    name[STAGE_BYTES - 1] = '\0';
    return LCEM_OK;
}

int lcem_checkpoint_peek(const char *path, char *stage, size_t stage_size, long *iteration, int cells[2],
                         lcem_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f) return lcem_error_set(err, LCEM_ERR_IO, "cannot read checkpoint '%s': %s", path, strerror(errno));
    int64_t head[4];
    char name[STAGE_BYTES];
    int rc = read_head(f, path, head, name, err);
    fclose(f);
    if (rc) return rc;
    snprintf(stage, stage_size, "%s", name);
    if (iteration) *iteration = (long)head[3];
    if (cells) cells[0] = (int)head[0], cells[1] = (int)head[1];
    return LCEM_OK;
}

int lcem_checkpoint_read(const lcem_scene *s, const char *path, char *stage, size_t stage_size, long *iteration,
                         double *x, lcem_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f) return lcem_error_set(err, LCEM_ERR_IO, "cannot read checkpoint '%s': %s", path, strerror(errno));
    int64_t head[4], mine[3];
    char name[STAGE_BYTES];
    mesh_words(s, mine);
    int rc = read_head(f, path, head, name, err);
    if (!rc && (head[0] != mine[0] || head[1] != mine[1] || head[2] != mine[2])) {
        char theirs[96], ours[96];
        describe(head, theirs, sizeof theirs);
        describe(mine, ours, sizeof ours);
        if (mine[0] == -1)
            rc = lcem_error_set(err, LCEM_ERR_INVALID, "checkpoint '%s' is of %s, this scene is on %s", path, theirs, ours);
        else
            rc = lcem_error_set(err, LCEM_ERR_INVALID, "checkpoint '%s' is of %s, this scene has %lldx%lld cells", path,
                                theirs, (long long)mine[0], (long long)mine[1]);
    }
    if (!rc) rc = read_body(f, path, 3 * (size_t)mine[2], x, err);
    fclose(f);
    if (rc) return rc;
    if (stage) snprintf(stage, stage_size, "%s", name);
    if (iteration) *iteration = (long)head[3];
    return LCEM_OK;
}

int lcem_scene_restart(lcem_scene *s, const char *path, const char *stage, int *resumed, long *iteration,
                       lcem_error *err)
{
    *resumed = 0;
    size_t n = 3 * (size_t)lcem_scene_ncontrol(s);
    double *x = malloc(sizeof(double) * n);
    if (!x) return lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory reading checkpoint '%s'", path);
    char ck_stage[STAGE_BYTES];
    int rc = lcem_checkpoint_read(s, path, ck_stage, sizeof ck_stage, iteration, x, err);
    if (!rc && strcmp(ck_stage, stage ? stage : "") == 0) {
        /* the stage it was taken in: start from it (earlier stages ran as usual) */
        memcpy(lcem_scene_x(s), x, sizeof(double) * n);
        rc = lcem_scene_apply_constraints(s, err);
        *resumed = rc == 0;
    }
    free(x);
    return rc;
}
