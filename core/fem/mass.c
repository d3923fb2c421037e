/* core/fem/mass.c - consistent and lumped mass matrices (see mass.h). */
#include "fem/mass.h"

#include <string.h>

void lcem_mass_lumped(const lcem_mesh *m, const lcem_tables *t, double *lumped)
{
    memset(lumped, 0, sizeof(double) * (size_t)m->nnodes);
    for (int64_t e = 0; e < m->nelem; e++) {
        int64_t nodes[12];
        lcem_mesh_patch(m, e, nodes);
        int64_t cls = lcem_tables_class(t, e);
        const double *W = t->W + (size_t)cls * t->nq * 12 * LCEM_NBLOCK;
        const double *dA = t->dA + (size_t)cls * t->nq;
        for (int q = 0; q < t->nq; q++)
            for (int k = 0; k < 12; k++) lumped[nodes[k]] += dA[q] * W[(q * 12 + k) * LCEM_NBLOCK];
    }
}

void lcem_mass_consistent(const lcem_mesh *m, const lcem_tables *t, const lcem_pattern *pat, double *val)
{
    memset(val, 0, sizeof(double) * (size_t)pat->nnz);
    for (int64_t e = 0; e < m->nelem; e++) {
        int64_t nodes[12];
        int o = (int)(e & 1);
        lcem_mesh_patch(m, e, nodes);
        int64_t cls = lcem_tables_class(t, e);
        const double *W = t->W + (size_t)cls * t->nq * 12 * LCEM_NBLOCK;
        const double *dA = t->dA + (size_t)cls * t->nq;
        double Me[12][12] = {{0}};
        for (int q = 0; q < t->nq; q++)
            for (int a = 0; a < 12; a++)
                for (int b = 0; b < 12; b++)
                    Me[a][b] += dA[q] * W[(q * 12 + a) * LCEM_NBLOCK] * W[(q * 12 + b) * LCEM_NBLOCK];
        for (int b = 0; b < 12; b++)
            for (int a = 0; a < 12; a++) {
                if (a != b && !pat->lower[o][a][b]) continue;
                for (int c = 0; c < 3; c++)
                    val[lcem_pattern_pos(pat, nodes[b], c, pat->pairoff[o][a][b], c)] += Me[a][b];
            }
    }
}
