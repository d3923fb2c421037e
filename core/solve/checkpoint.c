/*
 * core/solve/checkpoint.c - the checkpoint format and restart (see solve.h).
 *
 * Format: "LCEMCKP1", then int64 nx, ny, nnodes, iteration, then the stage
 * name in 128 bytes (NUL-padded), then 3 nnodes doubles (the control
 * points), all in the host's byte order.
 */
#include "solve/solve.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "io/outfile.h"

#define MAGIC "LCEMCKP1"
#define STAGE_BYTES 128

int lcem_checkpoint_write(const lcem_scene *s, const char *path, const char *stage, long iteration, const double *x,
                          lcem_error *err)
{
    const lcem_mesh *m = lcem_scene_mesh(s);
    lcem_outfile o;
    int rc = lcem_scene_refuse_loop(s, "a checkpoint", err);
    if (!rc) rc = lcem_outfile_open(&o, path, "checkpoint", err);
    if (rc) return rc;
    int64_t head[4] = {m->nx, m->ny, m->nnodes, iteration};
    char name[STAGE_BYTES] = {0};
    snprintf(name, sizeof name, "%s", stage ? stage : "");
    lcem_outfile_write(&o, MAGIC, 8);
    lcem_outfile_write(&o, head, sizeof head);
    lcem_outfile_write(&o, name, sizeof name);
    lcem_outfile_write(&o, x, sizeof(double) * 3 * (size_t)m->nnodes);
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
    const lcem_mesh *m = lcem_scene_mesh(s);
    int rc0 = lcem_scene_refuse_loop(s, "a restart from a checkpoint", err);
    if (rc0) return rc0;
    FILE *f = fopen(path, "rb");
    if (!f) return lcem_error_set(err, LCEM_ERR_IO, "cannot read checkpoint '%s': %s", path, strerror(errno));
    int64_t head[4];
    char name[STAGE_BYTES];
    int rc = read_head(f, path, head, name, err);
    if (!rc && (head[0] != m->nx || head[1] != m->ny || head[2] != m->nnodes))
        rc = lcem_error_set(err, LCEM_ERR_INVALID, "checkpoint '%s' is of a %lldx%lld mesh, this scene has %dx%d cells",
                            path, (long long)head[0], (long long)head[1], m->nx, m->ny);
    if (!rc) rc = read_body(f, path, 3 * (size_t)m->nnodes, x, err);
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
