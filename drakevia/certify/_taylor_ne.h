/* Compiled Newton-Euler pass and point kinematics on Taylor models (drakevia.certify.taylor_compiled): the
 * private header of the extension drakevia.certify._taylor_ne, shared by its translation units.
 *
 * The same recursion and the same Taylor-model operations as drakevia/certify/dynamics.py's
 * inverse_dynamics and world_points, one interval at a time: each function of _taylor_ops.c is one operation of
 * drakevia/certify/taylor.py (or of dynamics.py's helpers) and applies that operation's rounding
 * inflation term for term (ROUND = gamma(64), UP = 1 + ROUND; Higham's bound holds for any summation
 * order as long as a sum has at most 64 terms: the longest here are the 27-term rows of the force
 * map and the (D+1) 6 terms of one coefficient of a 6 x 6 product, D <= 3). Only the order of the
 * additions differs from numpy's, so coefficients agree to rounding and remainders closely.
 *
 * A model of m entries is held as c[(D+1) m] (coefficient z of entry i at c[z m + i], the
 * coefficient axis first as in taylor.TM) and r[m] >= 0. The entry point's buffers have the numpy
 * layout: xform c (D+1, K, n, 6, 6), r (K, n, 6, 6); qd, qdd c (D+1, K, n), r (K, n); the outputs
 * tau c (D+1, K, n), r (K, n) and the root wrench c (D+1, K, 6), r (K, 6). Sizes, dtypes and the
 * tree's order are checked (ValueError naming the buffer); the GIL is released during the pass.
 * Build with -std=c99 (no floating-point contraction, no -ffast-math: the bounds assume IEEE
 * double arithmetic rounded to nearest).
 *
 * The files (all in drakevia/certify/, listed in setup.py):
 *   _taylor_ops.c       the Taylor-model arithmetic (taylor.py's TM operations, dynamics.py's helpers)
 *   _taylor_pass.c      the Newton-Euler pass (forward, backward) and the points' kinematics at one interval
 *   _taylor_front.c     the models that feed the passes and the rows' ranges (joint models, cos and sin,
 *                       trig_combo, ranges, reciprocal), one entry or interval at a time
 *   _taylor_args.c      the entry points' argument parsing and buffer checks
 *   _taylor_pass_py.c   the entry points of the passes (inverse_dynamics, world_points and their _trig forms)
 *   _taylor_front_py.c  the entry points of the front (joint_models, cos_sin, trig_combo, ranges, reciprocal)
 *   _taylor_module.c    ROUND and UP, the method table and PyInit__taylor_ne
 * The shared functions are prefixed tm_ (tm_py_ for the entry points) and, with GCC and Clang, hidden:
 * the module exports only PyInit__taylor_ne.
 */
#ifndef DRAKEVIA_TAYLOR_NE_H
#define DRAKEVIA_TAYLOR_NE_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

#define DMAX 3               /* the highest degree compiled (taylor_compiled falls back to numpy above) */
#define NC (DMAX + 1)        /* coefficients of a model */
#define NF (2 * DMAX + 1)    /* coefficients of a product before truncation */
#define NY 27                /* [a; the 21 products v_a v_b, a <= b] */

static const double U = 1.0 / 9007199254740992.0;  /* 2^-53 */
#define N_MAX 64
extern double ROUND, UP;  /* set at import (_taylor_module.c) as taylor.py: gamma(N_MAX) and 1 + gamma(N_MAX) */

/* The joints' cos and sin models (c (D+1, K, n), r (K, n)) and a basis (n, 3, a) from which a pass makes each
 * body's matrix model by dynamics.trig_combo (tm_trig_entry) as it needs it, instead of reading it from a
 * (D+1, K, n, a) array made beforehand: the same floats, without that array's memory traffic. */
typedef struct {
    const double *basis, *cc, *cr, *sc, *sr;
} Trig;

/* The Newton-Euler pass's inputs and outputs (dynamics.inverse_dynamics), one call's buffers. */
typedef struct {
    long n, kk;
    int d;
    const int64_t *parent, *order;
    const double *maps, *root_inertia, *a_root, *damping, *reflected;
    const double *xc, *xr, *qdc, *qdr, *qddc, *qddr;
    double *tauc, *taur, *rootc, *rootr;
    Trig trig;  /* basis NULL: the transforms are read from xc, xr */
} Pass;

/* The pass's work per body (the offsets of v, a and f in _taylor_pass.c). */
#define SLOT (18 * NC + 18)  /* v, a, f: c (D+1, 6) and r (6) each */

/* dynamics.world_points at interval k: rot_j = rot_p rel_j, org_j = org_p + rot_p offset_j over the bodies
 * on the points' paths (needed), then point i = org + rot local_i (a point on the root: const(local_i)).
 * rel c (D+1, K, n, 3, 3), r (K, n, 3, 3); out c (D+1, K, P, 3), r (K, P, 3). work: n RSLOT doubles. */
typedef struct {
    long n, kk, np;
    int d;
    const int64_t *parent, *order, *nodes;
    const double *offset, *local, *relc, *relr;
    double *outc, *outr;
    const char *needed;
    Trig trig;  /* basis NULL: the rotations are read from relc, relr */
} Points;

#define RSLOT (12 * NC + 21)  /* rot c, r, pmag; org c, r */

/* A buffer's contract: name, float64 (0) or int64 (1), written (1), shape. */
typedef struct {
    const char *name;
    int integer, writable, ndim;
    Py_ssize_t dims[5];
} Spec;

/* _taylor_ops.c: the Taylor-model arithmetic. */
void tm_pmag(int d, int m, const double *c, double *out);
void tm_matmul_col(int d, const double *ac, const double *ar, const double *apm, int rs, int cs,
                   const double *bc, const double *br, double *oc, double *orr);
void tm_mul_entry(int d, const double *ac, int as, double ar, const double *bc, int bs, double br,
                  double *oc, int os, double *orr);
void tm_scale_entry(int d, const double *xc, int xs, double xr, double k, double *oc, double *orr);
void tm_add(int d, int m, const double *ac, const double *ar, const double *bc, const double *br,
            double *oc, double *orr);
void tm_add_at(int d, double *c, double *r, int at, const double *yc, int ys, double yr);
void tm_crm_z(int d, const double *xc, const double *xr, double *oc, double *orr);
void tm_lin_map(int d, int cols, const double *mm, const double *xc, const double *xr, double *oc,
                double *orr);
void tm_lin_model_vec(int d, int dim, const double *xc, const double *xr, const double *xpm, const double *v,
                      double *oc, double *orr);
void tm_matmul33(int d, const double *ac, const double *ar, const double *apm, const double *bc,
                 const double *br, const double *bpm, double *oc, double *orr);

/* _taylor_pass.c: the passes at interval k (work: n SLOT, resp. n RSLOT doubles). */
void tm_forward(const Pass *p, long k, double *work);
void tm_backward(const Pass *p, long k, double *work);
void tm_points_interval(const Points *p, long k, double *work);

/* _taylor_front.c: the models that feed the passes and the rows' ranges. */
void tm_joint_interval(long n, long s, int deg, const double *coef, const double *breaks, double t_lo,
                       double t_hi, double *const outc[3], double *const outr[3], long cs);
void tm_cos_sin_entry(int d, const double *qc, long qs, double qr, double *cc, double *cr, double *sc,
                      double *sr, long os);
void tm_trig_entry(int d, int a, const double *basis, const double *cc, double cr, const double *sc, double sr,
                   long cs, double *oc, double *orr, long os);
void tm_range_entry(int d, const double *c, long cs, double r, double *lo, double *hi, double *pad);
void tm_reciprocal_entry(int d, const double *gc, long gs, double gr, double *oc, long os, double *orr);

/* _taylor_args.c: the entry points' arguments and buffers. */
int tm_take_all(PyObject *const *obj, Py_buffer *view, const Spec *specs, int count);
PyObject *tm_release_all(Py_buffer *view, int got, int ok);
int tm_parse_args(PyObject *args, const char *name, int nint, long *ints, int nobj, PyObject **obj);
int tm_check_tree(long n, const int64_t *parent, const int64_t *order);
int tm_check_degree(long d, long m, const char *what);

/* _taylor_pass_py.c and _taylor_front_py.c: the entry points (METH_VARARGS). */
PyObject *tm_py_inverse_dynamics(PyObject *self, PyObject *args);
PyObject *tm_py_inverse_dynamics_trig(PyObject *self, PyObject *args);
PyObject *tm_py_world_points(PyObject *self, PyObject *args);
PyObject *tm_py_world_points_trig(PyObject *self, PyObject *args);
PyObject *tm_py_joint_models(PyObject *self, PyObject *args);
PyObject *tm_py_cos_sin(PyObject *self, PyObject *args);
PyObject *tm_py_trig_combo(PyObject *self, PyObject *args);
PyObject *tm_py_ranges(PyObject *self, PyObject *args);
PyObject *tm_py_reciprocal(PyObject *self, PyObject *args);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif /* DRAKEVIA_TAYLOR_NE_H */
