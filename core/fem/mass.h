/*
 * core/fem/mass.h - the mass matrix int B_i B_j dA of the control points
 * (unit areal density): consistent, in the Hessian's pattern as M (x) I3,
 * and lumped by rows, int B_i dA (the basis is a partition of unity).
 * Dynamic relaxation scales these by rho and eta, (31)-(32).
 */
#ifndef LCEM_MASS_H
#define LCEM_MASS_H

#include "lcem/common.h"
#include "fem/mesh.h"
#include "fem/pattern.h"
#include "fem/tables.h"

/* lumped[node] = int B_node dA (m^2), nnodes entries. */
void lcem_mass_lumped(const lcem_mesh *m, const lcem_tables *t, double *lumped);

/* val (pat->nnz): the consistent mass as M (x) I3 in the upper pattern. */
void lcem_mass_consistent(const lcem_mesh *m, const lcem_tables *t, const lcem_pattern *pat, double *val);

#endif
