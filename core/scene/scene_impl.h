/*
 * core/scene/scene_impl.h - the inside of a scene, shared by scene.c (set-up and
 * evaluation), problem.c (the services a backend sees) and check.c.  Not a
 * public header.
 */
#ifndef LCEM_SCENE_IMPL_H
#define LCEM_SCENE_IMPL_H

#include <signal.h>
#include <stdio.h>

#include "fem/assembly.h"
#include "bc/constraints.h"
#include "fem/mesh.h"
#include "fem/pattern.h"
#include "fem/quadrature.h"
#include "bc/reduce.h"
#include "scene/scene.h"
#include "fem/tables.h"
#include "fem/term.h"

struct lcem_scene {
    lcem_scene_opts opts;
    lcem_mesh mesh;
    lcem_quad_rule rule;
    lcem_tables tab;
    lcem_pattern pat;      /* built on first Hessian request */
    int have_pat;
    lcem_term *terms[LCEM_MAX_TERMS];
    int nterms;
    lcem_edge_spec edges[4];
    int pin;
    lcem_dofmap map;
    int have_map;
    lcem_reduced red;      /* built on first reduced Hessian request */
    int have_red;
    double *x;             /* current control points, 3 per node */
    double *xref;          /* reference control points */
    double *lumped;        /* int B_node dA per node */
    double *mass_red;      /* consistent mass, reduced values (lazily) */
    int threads;
    volatile sig_atomic_t interrupt;
    /* scratch for evaluations */
    double *gx;            /* full gradient */
    double *xs;            /* full configuration */
    double *hfull;         /* full Hessian values */
};

/* The assembler view of the scene. */
void lcem_scene_assembler(lcem_scene *s, lcem_assembler *a);
/* Build pattern / dof map / reduced pattern if needed. */
int lcem_scene_need_pattern(lcem_scene *s, lcem_error *err);
int lcem_scene_need_map(lcem_scene *s, lcem_error *err);
int lcem_scene_need_reduced(lcem_scene *s, lcem_error *err);
/* stress scale sigma (N/m) of the stopping rule */
double lcem_scene_stress_scale(const lcem_scene *s);
/* Energy (and full gradient if g) at full configuration x. */
int lcem_scene_eval_x(lcem_scene *s, const double *x, double *terms, double *total, double *g,
                      int *admissible, lcem_error *err);

#endif
