/*
 * core/solve/arclength.h - pseudo-arclength continuation of a scene's
 * equilibria in one scalar parameter (scene:continuation; issue 19, point
 * 2).  Not to be confused with continuation.c, the coarse-to-fine mesh
 * continuation of a solve.
 *
 * The branch is a curve y(s) = (z(s), l(s)) of solutions of the
 * stationarity equations g(z, l) = 0 (the reduced gradient of
 * hfactor.h, N) in the free variables z (m) and the scaled parameter
 * l = lambda / scale (scale: the parameter's unit on the branch, by
 * default |to - from|).  Lengths on the branch use
 *
 *     <(u, a), (v, b)> = sum_k m_k u_k v_k / W^2 + a b,
 *
 * the deflation distance of deflation.h for the state (m_k the lumped
 * masses, W their sum: mesh-independent) plus the scaled parameter, so
 * the arclength s is dimensionless.
 *
 * Step (Keller's pseudo-arclength method): from a point y0 with unit
 * tangent t0, the predictor y0 + ds t0, then Newton on the bordered system
 *
 *     g(z, l) = 0,    <t0, y - y0 - ds t0> = 0
 *
 * with the exact Hessian H = dg/dz (saddle branches need it) and
 * g_l = dg/dl by central differences of g in l (the parameter is set by
 * the caller's function: a term's value, a boundary motion).  The
 * bordering lemma solves it with the one LDL^T factor of H per
 * iteration and two solves, H a = g_l and H b = -g:
 *
 *     dl = -(N + c.b) / (t0_l - c.a),  dz = b - a dl,   c = m o t0_z / W^2,
 *
 * N the hyperplane residual.  The new tangent is (-a, 1) normalised at
 * the converged point, oriented along t0.  Step-size control: a corrector
 * that needs at most 2 iterations lengthens the next step by 1.5 (up to
 * max_step), one that needs more than 4 shortens it by 0.7, one that
 * fails (max_corrector, a zero pivot, a non-finite value) is retried at
 * half the step, down to min_step (then the branch stops, status
 * min-step).  A converged corrector is also rejected (and retried at half
 * the step) when the branch turned by more than max_angle between the two
 * tangents, or when the corrector moved the point by more than
 * max_correction ds from the predictor: on a smooth branch of curvature
 * kappa the correction is about kappa ds^2 / 2, the angle kappa ds, so
 * both bound the step by the curvature; and a corrector that lands on
 * another branch (past a narrow fold, onto the branch through its
 * pitchfork) moves far with a small angle, which the second test sees.
 * The next step is at most ds max_angle / angle.
 *
 * Detection: the inertia of H (negative pivots of its LDL^T factor, by
 * Sylvester's law the number of negative eigenvalues) at each point.  A
 * fold is a sign change of dl/ds (the tangent's parameter component); an
 * index change without one is a branch point.  Either is located between
 * the two points by the Illinois variant of regula falsi on the
 * arclength from the earlier point (predictor and corrector as above),
 * on dl/ds for a fold, on the crossing eigenvalue (scene:stability's
 * lam_j, j the lower of the two indices) for a branch point, until two
 * successive parameter values differ by less than locate_tol |to - from|.
 *
 * Branch switching (switch_branches): at each located branch point y_b
 * (in the order found, on every branch, up to max_branches branches in
 * all) the eigenvector v of the eigenvalue closest to zero there
 * (scene:stability's, H v = lam M v) is the null vector of H; its part
 * orthogonal to the branch's tangent t_b, d = (v, 0) - <(v, 0), t_b> t_b
 * normalised, is the new branch's direction at y_b (at a simple branch
 * point the two branches' tangents span the null space of the bordered
 * Jacobian, and d is the one other than t_b).  For each sign, the
 * predictor y_b +- ds d and the corrector on the hyperplane orthogonal to
 * d at distance ds (the same bordered Newton) give the first point of the
 * new branch, ds = switch_step (default step / 10: off a pitchfork the
 * parameter moves like ds^2 times the branch's curvature, which is large
 * when the parameter dominates the arclength) halved on failure down to
 * min_step (then that side's status is switch-failed); it is then
 * continued like the first branch, oriented away from y_b.  Each branch starts with a copy of y_b.
 * The branch through a pitchfork's symmetric side appears once per sign
 * (e.g. the buckled states up and down).
 *
 * Thread-safety: no global state; one scene must not be continued by two
 * threads at once.
 */
#ifndef LCEM_ARCLENGTH_H
#define LCEM_ARCLENGTH_H

#include "lcem/common.h"
#include "scene/scene.h"

/* Set the parameter to lambda on the scene (a term's value, a boundary
 * motion); 0 or an error. */
typedef int (*lcem_arclength_set_fn)(void *ud, double lambda, lcem_error *err);

typedef struct lcem_arclength_opts {
    double from, to;       /* the branch starts at from (the scene's configuration
                              corrected there) and ends where it leaves [from, to] */
    double scale;          /* the parameter's unit on the branch; 0: |to - from| */
    double step;           /* first arclength step (> 0); default 0.02 */
    double min_step;       /* default 1e-6 */
    double max_step;       /* default 0.1 */
    int max_points;        /* default 500 */
    double gtol;           /* a corrector iterate is on the branch when the stopping
                              rule's gradient norm is below this; default 1e-8 */
    int max_corrector;     /* Newton iterations per corrector; default 10 */
    int eigenvalues;       /* smallest eigenvalues per point (lam_min; 0: none); default 2 */
    double locate_tol;     /* default 1e-6 (relative to |to - from|) */
    double fd_step;        /* h of the central difference in l; default 1e-6 */
    lcem_arclength_set_fn set;
    void *set_ud;
    double max_angle;      /* radians, (0, pi]: the largest angle between successive
                              tangents; default 0.1 */
    double max_correction; /* > 0: the largest corrector move per unit step; default 0.1 */
    int switch_branches;   /* 1: follow the branches through each branch point */
    int max_branches;      /* branches in all (the first included), [1, LCEM_ARCLENGTH_MAX_BRANCHES];
                              default 8 */
    double switch_step;    /* the first step off a branch point; 0 (default): step / 10 */
} lcem_arclength_opts;

#define LCEM_ARCLENGTH_MAX_BRANCHES 32

lcem_arclength_opts lcem_arclength_defaults(void);
/* LCEM_ERR_INVALID naming the key and its value. */
int lcem_arclength_opts_check(const lcem_arclength_opts *o, lcem_error *err);

typedef enum lcem_branch_kind {
    LCEM_BRANCH_REGULAR = 0,
    LCEM_BRANCH_START = 1,
    LCEM_BRANCH_FOLD = 2,        /* located: dl/ds = 0 */
    LCEM_BRANCH_BIFURCATION = 3  /* located: an eigenvalue crosses zero, dl/ds does not */
} lcem_branch_kind;

typedef struct lcem_branch_point {
    int kind;              /* lcem_branch_kind */
    double lambda;         /* the parameter */
    double s;              /* arclength from the start (dimensionless) */
    double dlambda_ds;     /* the tangent's parameter component, in the parameter's units */
    lcem_eval_result energy; /* J per term, total, gnorm */
    int index;             /* negative eigenvalues of H (the factor's inertia); -1 if singular */
    double lam_min;        /* smallest eigenvalue (N/m^3; NaN without eigenvalues) */
    int stability_ok;
    double norm;           /* RMS displacement from the reference configuration (m) */
    double mean_z;         /* mass-weighted mean of x3 - X3 (m) */
    int corrector_iterations;
    int branch;            /* the branch it is on: 0 the first, then in the order switched to */
} lcem_branch_point;

typedef enum lcem_arclength_status {
    LCEM_ARCLENGTH_END = 0,        /* the branch reached to */
    LCEM_ARCLENGTH_BACK = 1,       /* it turned back and left the range at from */
    LCEM_ARCLENGTH_MAX_POINTS = 2,
    LCEM_ARCLENGTH_MIN_STEP = 3,   /* the corrector failed at min_step */
    LCEM_ARCLENGTH_START = 4,      /* the start did not converge at from */
    LCEM_ARCLENGTH_SINGULAR = 5,   /* H singular at a point: no tangent */
    LCEM_ARCLENGTH_SWITCH_FAILED = 6 /* a switched branch: no corrector converged off the branch point */
} lcem_arclength_status;

/* One branch of the result: its points are those with .branch its number. */
typedef struct lcem_arclength_branch {
    int status;            /* lcem_arclength_status: how it ended */
    int parent;            /* the branch it was switched from; -1 for the first */
    int from_point;        /* index in pt of the branch point it leaves (on the parent); -1 */
    int sign;              /* +1 / -1: the side of the null vector; 0 for the first */
    int points;
} lcem_arclength_branch;

typedef struct lcem_arclength_result {
    int n;                 /* points, in order along each branch (located ones included), the
                              branches one after the other (lcem_branch_point.branch) */
    lcem_branch_point *pt; /* owned */
    int status;            /* lcem_arclength_status of the first branch */
    int folds, bifurcations;
    int nbranches;         /* 1, more with switch_branches */
    lcem_arclength_branch branch[LCEM_ARCLENGTH_MAX_BRANCHES];
    long newton_iterations;
    long evaluations;      /* gradient evaluations (the finite differences included) */
    double wall_time;      /* s */
} lcem_arclength_result;

/* Continue the equilibrium at from (the scene's current configuration,
 * corrected at from) towards to.  The parameter is set back to from and
 * the configuration restored at the end.  Needs constraints, Hessians
 * from every enabled term and CHOLMOD.  Returns 0 (r->status says how the
 * first branch ended, r->branch[] each one) or a negative error; r holds every point found so far
 * either way (free it). */
int lcem_scene_arclength(lcem_scene *s, const lcem_arclength_opts *o, lcem_arclength_result *r, lcem_error *err);
void lcem_arclength_result_free(lcem_arclength_result *r);

#endif
