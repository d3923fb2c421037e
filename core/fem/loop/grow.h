/*
 * core/fem/loop/grow.h - growing a malloc'ed array geometrically (internal
 * to core/fem/loop: the readers and builders that do not know their sizes).
 */
#ifndef LCEM_FEM_LOOP_GROW_H
#define LCEM_FEM_LOOP_GROW_H

#include <stdlib.h>

/* Make *p hold at least `need` elements of `size` bytes (*cap: its current
 * capacity, 0 for a NULL array), doubling from 256.  Returns 0, or -1 on
 * allocation failure (*p and *cap unchanged). */
static inline int lcem_loop_grow(void **p, long *cap, long need, size_t size)
{
    if (need <= *cap) return 0;
    long c = *cap ? *cap : 256;
    while (c < need) c *= 2;
    void *q = realloc(*p, size * (size_t)c);
    if (!q) return -1;
    *p = q;
    *cap = c;
    return 0;
}

#endif
