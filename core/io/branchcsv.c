/* core/io/branchcsv.c - a continuation branch as CSV (see branchcsv.h). */
#include "io/branchcsv.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "io/outfile.h"

static const char *const kind_names[] = {
    [LCEM_BRANCH_REGULAR] = "regular", [LCEM_BRANCH_START] = "start", [LCEM_BRANCH_FOLD] = "fold",
    [LCEM_BRANCH_BIFURCATION] = "branch-point",
};

/* A column name may not break the table. */
static int bad_name(const char *s)
{
    if (!*s) return 1;
    for (; *s; s++)
        if (*s == ',' || *s == '"' || *s == ' ' || *s == '\t' || (unsigned char)*s < 0x20 || *s == 0x7f) return 1;
    return 0;
}

static void put(lcem_outfile *o, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    int len = vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (len > 0) lcem_outfile_write(o, buf, (size_t)len < sizeof buf ? (size_t)len : sizeof buf - 1);
}

int lcem_write_branch_csv(const char *path, const lcem_arclength_result *r, const char *parameter,
                          const char *const *labels, int nterms, lcem_error *err)
{
    if (bad_name(parameter))
        return lcem_error_set(err, LCEM_ERR_INVALID, "branch CSV: the parameter's name '%s' is not a column name "
                              "(no comma, quote, whitespace or control character)", parameter);
    for (int t = 0; t < nterms; t++)
        if (bad_name(labels[t]))
            return lcem_error_set(err, LCEM_ERR_INVALID, "branch CSV: the term label '%s' is not a column name",
                                  labels[t]);
    lcem_outfile o;
    int rc = lcem_outfile_open(&o, path, "CSV file", err);
    if (rc) return rc;
    put(&o, "k,kind,%s,s,d%s_ds,energy_total", parameter, parameter);
    for (int t = 0; t < nterms; t++) put(&o, ",energy_%s", labels[t]);
    put(&o, ",gnorm,index,lam_min,norm,mean_z,corrector_iterations,branch\n");
    for (int i = 0; i < r->n; i++) {
        const lcem_branch_point *q = &r->pt[i];
        put(&o, "%d,%s,%.12g,%.12g,%.12g,%.12g", i + 1, kind_names[q->kind], q->lambda, q->s, q->dlambda_ds,
            q->energy.total);
        for (int t = 0; t < nterms; t++) put(&o, ",%.12g", q->energy.term[t]);
        put(&o, ",%.12g,%d,%.12g,%.12g,%.12g,%d,%d\n", q->energy.gnorm, q->index, q->lam_min, q->norm, q->mean_z,
            q->corrector_iterations, q->branch + 1);
    }
    return lcem_outfile_commit(&o, err);
}
