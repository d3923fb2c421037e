/* core/fem/mesh.c - index arithmetic of the structured mesh (see mesh.h). */
#include "fem/mesh.h"

#include <math.h>

#include "fem/boxspline.h"

int lcem_mesh_init(lcem_mesh *m, double l1, double l2, int nx, int ny, lcem_error *err)
{
    if (!(isfinite(l1) && l1 > 0) || !(isfinite(l2) && l2 > 0))
        return lcem_error_set(err, LCEM_ERR_INVALID, "mesh size %g x %g m: both must be finite and > 0",
                              l1, l2);
    if (nx < 1 || ny < 1)
        return lcem_error_set(err, LCEM_ERR_INVALID, "mesh cells %d x %d: both must be >= 1", nx, ny);
    if ((double)nx * (double)ny > LCEM_MESH_MAX_CELLS)
        return lcem_error_set(err, LCEM_ERR_INVALID,
                              "mesh cells %d x %d = %.0f squares: more than the %d lcem supports", nx,
                              ny, (double)nx * ny, LCEM_MESH_MAX_CELLS);
    m->nx = nx;
    m->ny = ny;
    m->l1 = l1;
    m->l2 = l2;
    m->h1 = l1 / nx;
    m->h2 = l2 / ny;
    m->NX = nx + 3;
    m->NY = ny + 3;
    m->nnodes = (int64_t)m->NX * m->NY;
    m->nelem = 2 * (int64_t)nx * ny;
    return LCEM_OK;
}

void lcem_mesh_patch(const lcem_mesh *m, int64_t e, int64_t nodes[12])
{
    int i, j, o, di[LCEM_BS_NLOCAL], dj[LCEM_BS_NLOCAL];
    lcem_mesh_element(m, e, &i, &j, &o);
    lcem_boxspline_offsets(o, di, dj);
    for (int k = 0; k < LCEM_BS_NLOCAL; k++) nodes[k] = lcem_mesh_node(m, i + di[k], j + dj[k]);
}

int lcem_mesh_node_used(const lcem_mesh *m, int i, int j)
{
    if (i < -1 || j < -1 || i > m->nx + 1 || j > m->ny + 1) return 0;
    if (i == m->nx + 1 && j == -1) return 0;
    if (i == -1 && j == m->ny + 1) return 0;
    return 1;
}
