/* core/fem/loop/loop_quad.c - composite quadrature towards extraordinary
 * vertices (see loop_quad.h). */
#include "fem/loop/loop_quad.h"

#include <string.h>

#include "fem/quadrature.h"

void lcem_loop_quad_corners(const lcem_loop_patch *p, int irregular[3])
{
    for (int i = 0; i < 3; i++) irregular[i] = p->valence[i] != 6;
}

static int check(const lcem_loop_quad_opts *o, lcem_quad_rule *r, lcem_quad_rule *rev, lcem_error *err)
{
    if (o->ev_levels < 0 || o->ev_levels > 30)
        return lcem_error_set(err, LCEM_ERR_INVALID, "loop quadrature: ev_levels = %d outside 0..30", o->ev_levels);
    int rc = lcem_quadrature_triangle(o->degree, r, err);
    if (!rc) rc = lcem_quadrature_triangle(o->ev_degree, rev, err);
    if (rc) lcem_error_prefix(err, "loop quadrature: ");
    return rc;
}

int lcem_loop_quad_count(const int irregular[3], const lcem_loop_quad_opts *o, lcem_error *err)
{
    lcem_quad_rule r, rev;
    int rc = check(o, &r, &rev, err);
    if (rc) return rc;
    int s = !!irregular[0] + !!irregular[1] + !!irregular[2], L = o->ev_levels;
    if (!s) return r.n;
    if (L == 0) return rev.n;
    return rev.n * ((4 - s) + s * (3 * (L - 1) + 1));
}

typedef struct sink {
    double *xi, *w;
    int n, cap;
    const lcem_quad_rule *rule;
} sink;

/* the rule on the triangle with corners P[0..2] (xi coordinates) */
static void piece(sink *s, const double P[3][2])
{
    double area = 0.5 * ((P[1][0] - P[0][0]) * (P[2][1] - P[0][1]) - (P[1][1] - P[0][1]) * (P[2][0] - P[0][0]));
    for (int q = 0; q < s->rule->n; q++) {
        if (s->n < s->cap) {
            const double *b = s->rule->bary + 3 * q;
            s->xi[2 * s->n] = b[0] * P[0][0] + b[1] * P[1][0] + b[2] * P[2][0];
            s->xi[2 * s->n + 1] = b[0] * P[0][1] + b[1] * P[1][1] + b[2] * P[2][1];
            s->w[s->n] = s->rule->w[q] * area;
        }
        s->n++;
    }
}

static void mid(const double a[2], const double b[2], double m[2])
{
    m[0] = 0.5 * (a[0] + b[0]);
    m[1] = 0.5 * (a[1] + b[1]);
}

/* Triangle P (corner i of P is irregular when irr[i]): split `levels` times
 * towards its irregular corners. */
static void split(sink *s, const double P[3][2], const int irr[3], int levels)
{
    if (levels == 0 || !(irr[0] || irr[1] || irr[2])) {
        piece(s, P);
        return;
    }
    double m01[2], m12[2], m20[2];
    mid(P[0], P[1], m01);
    mid(P[1], P[2], m12);
    mid(P[2], P[0], m20);
    const double C[4][3][2] = {{{P[0][0], P[0][1]}, {m01[0], m01[1]}, {m20[0], m20[1]}},
                               {{P[1][0], P[1][1]}, {m12[0], m12[1]}, {m01[0], m01[1]}},
                               {{P[2][0], P[2][1]}, {m20[0], m20[1]}, {m12[0], m12[1]}},
                               {{m01[0], m01[1]}, {m12[0], m12[1]}, {m20[0], m20[1]}}};
    for (int c = 0; c < 4; c++) {
        /* only a corner child keeps an irregular corner (its corner 0) */
        int ci[3] = {c < 3 && irr[c], 0, 0};
        split(s, C[c], ci, levels - 1);
    }
}

int lcem_loop_quad_points(const int irregular[3], const lcem_loop_quad_opts *o, int cap, double *xi, double *w,
                          lcem_error *err)
{
    lcem_quad_rule r, rev;
    int rc = check(o, &r, &rev, err);
    if (rc) return rc;
    const int irr[3] = {!!irregular[0], !!irregular[1], !!irregular[2]};
    const double T[3][2] = {{0, 0}, {1, 0}, {0, 1}};
    sink s = {.xi = xi, .w = w, .n = 0, .cap = cap, .rule = irr[0] || irr[1] || irr[2] ? &rev : &r};
    split(&s, T, irr, o->ev_levels);
    if (s.n > cap)
        return lcem_error_set(err, LCEM_ERR_INVALID, "loop quadrature: %d points do not fit in %d", s.n, cap);
    return s.n;
}
