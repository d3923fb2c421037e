/*
 * core/io/branchcsv.h - a continuation branch (solve/arclength.h) as a CSV
 * table: a header line, then one row per point in order along
 * each branch, the branches one after the other.
 * Columns:
 *   k                  the point's number (1-based)
 *   kind               start, regular, fold, branch-point
 *   <parameter>        the parameter's value (its name as the column)
 *   s                  arclength (dimensionless, arclength.h)
 *   d<parameter>_ds    the tangent's parameter component
 *   energy_total       J; then energy_<label> per term (J)
 *   gnorm              the stopping rule's gradient norm
 *   index              negative eigenvalues of the Hessian
 *   lam_min            N/m^3 (nan when not computed)
 *   norm, mean_z       m: RMS displacement from the reference, mean x3 - X3
 *   corrector_iterations
 *   branch             1 the first branch, then the switched ones in order
 * Numbers with 12 significant digits ("%.12g").  The parameter's name and
 * the labels must not contain a comma, a quote, whitespace or a control
 * character (LCEM_ERR_INVALID naming it).  Written atomically (outfile.h).
 */
#ifndef LCEM_BRANCHCSV_H
#define LCEM_BRANCHCSV_H

#include "lcem/common.h"
#include "solve/arclength.h"

int lcem_write_branch_csv(const char *path, const lcem_arclength_result *r, const char *parameter,
                          const char *const *labels, int nterms, lcem_error *err);

#endif
