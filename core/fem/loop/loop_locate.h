/*
 * core/fem/loop/loop_locate.h - the element and element coordinates of a
 * reference point on a Loop net (scene:sample's points and lines).
 *
 * The reference of a Loop scene is the limit surface of its reference
 * control net, so element e covers the image of its unit triangle under
 * that limit map, which is not the control triangle: near a curved or
 * coarse boundary the two differ by O(h).  A point is therefore located by
 * inverting the limit map: Newton's method on X(e, xi) = X, from the
 * triangle's centre, on each element whose patch's control points' bounding
 * box contains X (the limit map is a convex combination of the patch's
 * control points, so that box holds the element's image).  Candidates come
 * from a uniform grid of buckets over the net.  A point is accepted in the
 * first candidate whose converged coordinates lie in its closed triangle
 * (slack 1e-9); one that no element contains is not on the sheet.
 *
 * Flat references only (the first two coordinates of xref are X).
 * Ownership: the locator owns its bucket arrays (lcem_loop_locator_free);
 * it borrows net and xref, which must outlive it.  Read-only once built:
 * lcem_loop_locate is thread-safe.
 */
#ifndef LCEM_FEM_LOOP_LOCATE_H
#define LCEM_FEM_LOOP_LOCATE_H

#include "fem/loop/loop.h"

typedef struct lcem_loop_locator {
    const lcem_loop_net *net;
    const double *xref;
    double lo[2], step[2]; /* the bucket grid: origin and bucket size (m) */
    int g[2];              /* buckets along X1 and X2 */
    int *start;            /* g[0] g[1] + 1 offsets into elem */
    int *elem;             /* the candidate elements of each bucket */
    double scale;          /* the net's diameter (m): tolerances are relative to it */
} lcem_loop_locator;

int lcem_loop_locator_build(lcem_loop_locator *loc, const lcem_loop_net *net, const double *xref, lcem_error *err);
void lcem_loop_locator_free(lcem_loop_locator *loc);

/* The element *e and coordinates xi (u, v >= 0, u + v <= 1) whose limit
 * reference point is X, to 1e-13 of the net's diameter.  LCEM_ERR_INVALID
 * naming X if no element contains it (outside the sheet). */
int lcem_loop_locate(const lcem_loop_locator *loc, const double X[2], int *e, double xi[2], lcem_error *err);

#endif
