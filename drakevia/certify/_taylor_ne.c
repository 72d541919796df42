/* Compiled Newton-Euler pass and point kinematics on Taylor models (drakevia.certify.taylor_compiled).
 *
 * The same recursion and the same Taylor-model operations as drakevia/certify/dynamics.py's
 * inverse_dynamics and world_points, one interval at a time: each function below is one operation of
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
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DMAX 3               /* the highest degree compiled (taylor_compiled falls back to numpy above) */
#define NC (DMAX + 1)        /* coefficients of a model */
#define NF (2 * DMAX + 1)    /* coefficients of a product before truncation */
#define NY 27                /* [a; the 21 products v_a v_b, a <= b] */

static const double U = 1.0 / 9007199254740992.0;  /* 2^-53 */
#define N_MAX 64
static double ROUND, UP;  /* set at import as taylor.py: gamma(N_MAX) and 1 + gamma(N_MAX) */

/* TM.pmag: sum_z |c_z| for m entries. */
static void pmag(int d, int m, const double *c, double *out) {
    for (int i = 0; i < m; i++) {
        double s = 0.0;
        for (int z = 0; z <= d; z++) s += fabs(c[z * m + i]);
        out[i] = s;
    }
}

/* taylor.matmul, one column of the product: a 6 x 6 model, entry (i, b) at i rs + b cs of each of its
 * coefficient blocks (36 apart), with its pmag apm laid out alike; b a 6-vector model; out 6 entries.
 * full = all coefficient products summed by degree; r = (|a| @ |b|) (1 + 2 ROUND) - pmag(a) @ pmag(b)
 * plus |full[D+1..2D]|, times UP. (A column of matmul is matmul with that column: the same formulas.
 * The sums run over b outermost, so that the six rows' sums are independent chains.) */
static void matmul_col(int d, const double *ac, const double *ar, const double *apm, int rs, int cs,
                       const double *bc, const double *br, double *oc, double *orr) {
    double bpm[6], full[NF][6] = {{0.0}}, mm[6] = {0.0}, pp[6] = {0.0};
    pmag(d, 6, bc, bpm);
    for (int b = 0; b < 6; b++) {
        const double bm = bpm[b] + br[b];
        for (int i = 0; i < 6; i++) {
            const int e = i * rs + b * cs;
            mm[i] += (apm[e] + ar[e]) * bm;
            pp[i] += apm[e] * bpm[b];
        }
        for (int p = 0; p <= d; p++)
            for (int q = 0; q <= d; q++) {
                const double x = bc[q * 6 + b], *ap = ac + p * 36 + b * cs;
                for (int i = 0; i < 6; i++) full[p + q][i] += ap[i * rs] * x;
            }
    }
    for (int i = 0; i < 6; i++) {
        double tail = 0.0;
        for (int s = d + 1; s <= 2 * d; s++) tail += fabs(full[s][i]);
        orr[i] = (mm[i] * (1 + 2 * ROUND) - pp[i] + tail) * UP;
        for (int z = 0; z <= d; z++) oc[z * 6 + i] = full[z][i];
    }
}

/* TM.__mul__ of two models, one entry: a's coefficients at ac[z as], b's at bc[z bs], the product's at
 * oc[z os]. full = the convolution; r = |a| |b| (1 + 2 ROUND) - pmag(a) pmag(b) + |full[D+1..2D]|, times UP. */
static void mul_entry(int d, const double *ac, int as, double ar, const double *bc, int bs, double br,
                      double *oc, int os, double *orr) {
    double full[NF] = {0.0}, pa = 0.0, pb = 0.0;
    for (int p = 0; p <= d; p++)
        for (int q = 0; q <= d; q++) full[p + q] += ac[p * as] * bc[q * bs];
    for (int z = 0; z <= d; z++) pa += fabs(ac[z * as]), pb += fabs(bc[z * bs]);
    double tail = 0.0;
    for (int s = d + 1; s <= 2 * d; s++) tail += fabs(full[s]);
    *orr = ((pa + ar) * (pb + br) * (1 + 2 * ROUND) - pa * pb + tail) * UP;
    for (int z = 0; z <= d; z++) oc[z * os] = full[z];
}

/* TM.__mul__ by a constant k, one entry: c = k c; r = |k| r UP + ROUND pmag(result). */
static void scale_entry(int d, const double *xc, int xs, double xr, double k, double *oc, double *orr) {
    double s = 0.0;
    for (int z = 0; z <= d; z++) oc[z] = xc[z * xs] * k, s += fabs(oc[z]);
    *orr = (fabs(k) * xr) * UP + ROUND * s;
}

/* TM.__add__ of two models of m entries (oc may be ac): c = a + b; r = (ra + rb) UP + ROUND pmag(c). */
static void add(int d, int m, const double *ac, const double *ar, const double *bc, const double *br,
                double *oc, double *orr) {
    for (int i = 0; i < m; i++) {
        double s = 0.0;
        for (int z = 0; z <= d; z++) oc[z * m + i] = ac[z * m + i] + bc[z * m + i], s += fabs(oc[z * m + i]);
        orr[i] = (ar[i] + br[i]) * UP + ROUND * s;
    }
}

/* dynamics._add_at, in place: entry ``at`` of x (6 entries) plus the scalar model y (coefficients at
 * yc[z ys]): c += y.c; r = (r + y.r) UP + ROUND sum_z |c_z|; the other entries are unchanged. */
static void add_at(int d, double *c, double *r, int at, const double *yc, int ys, double yr) {
    double s = 0.0;
    for (int z = 0; z <= d; z++) c[z * 6 + at] += yc[z * ys], s += fabs(c[z * 6 + at]);
    r[at] = (r[at] + yr) * UP + ROUND * s;
}

/* dynamics._crm_z: x x [e_z; 0] = sign * x[perm], exact. */
static void crm_z(int d, const double *xc, const double *xr, double *oc, double *orr) {
    static const int perm[6] = {1, 0, 2, 4, 3, 5};
    static const double sign[6] = {1.0, -1.0, 0.0, 1.0, -1.0, 0.0};
    for (int i = 0; i < 6; i++) {
        for (int z = 0; z <= d; z++) oc[z * 6 + i] = xc[z * 6 + perm[i]] * sign[i];
        orr[i] = xr[perm[i]] * fabs(sign[i]);
    }
}

/* taylor.lin "ab,kb->ka": the constant 6 x cols matrix mm (row-major) times the model x (cols entries):
 * c = mm c_x; r = (r_x @ |mm|^T) UP + ROUND (|x| @ |mm|^T). (Sums over b outermost: six independent chains.) */
static void lin_map(int d, int cols, const double *mm, const double *xc, const double *xr, double *oc,
                    double *orr) {
    double acc[NC][6] = {{0.0}}, s1[6] = {0.0}, s2[6] = {0.0};
    for (int b = 0; b < cols; b++) {
        double xm = xr[b];
        for (int z = 0; z <= d; z++) xm += fabs(xc[z * cols + b]);  /* pmag + r, as TM.mag */
        for (int a = 0; a < 6; a++) {
            const double w = fabs(mm[a * cols + b]);
            s1[a] += xr[b] * w;
            s2[a] += xm * w;
        }
        for (int z = 0; z <= d; z++) {
            const double x = xc[z * cols + b];
            for (int a = 0; a < 6; a++) acc[z][a] += mm[a * cols + b] * x;
        }
    }
    for (int a = 0; a < 6; a++) {
        for (int z = 0; z <= d; z++) oc[z * 6 + a] = acc[z][a];
        orr[a] = s1[a] * UP + ROUND * s2[a];
    }
}

/* taylor.lin "b,kab->ka": a dim x dim matrix model x (coefficient blocks dim^2 apart; its pmag xpm) times the
 * constant vector v: c = c_x v; r = (r_x @ |v|) UP + ROUND (|x| @ |v|). */
static void lin_model_vec(int d, int dim, const double *xc, const double *xr, const double *xpm, const double *v,
                          double *oc, double *orr) {
    double acc[NC][6] = {{0.0}}, s1[6] = {0.0}, s2[6] = {0.0};
    for (int b = 0; b < dim; b++) {
        const double w = fabs(v[b]);
        for (int a = 0; a < dim; a++) {
            s1[a] += xr[a * dim + b] * w;
            s2[a] += (xpm[a * dim + b] + xr[a * dim + b]) * w;
        }
        for (int z = 0; z <= d; z++)
            for (int a = 0; a < dim; a++) acc[z][a] += xc[z * dim * dim + a * dim + b] * v[b];
    }
    for (int a = 0; a < dim; a++) {
        for (int z = 0; z <= d; z++) oc[z * dim + a] = acc[z][a];
        orr[a] = s1[a] * UP + ROUND * s2[a];
    }
}

/* taylor.matmul of two 3 x 3 models (coefficient blocks 9 apart; their pmags apm, bpm): full = all coefficient
 * products summed by degree; r = (|a| @ |b|) (1 + 2 ROUND) - pmag(a) @ pmag(b) + |full[D+1..2D]|, times UP. */
static void matmul33(int d, const double *ac, const double *ar, const double *apm, const double *bc,
                     const double *br, const double *bpm, double *oc, double *orr) {
    double full[NF][9] = {{0.0}}, mm[9] = {0.0}, pp[9] = {0.0};
    for (int b = 0; b < 3; b++) {
        for (int i = 0; i < 3; i++)
            for (int col = 0; col < 3; col++) {
                mm[i * 3 + col] += (apm[i * 3 + b] + ar[i * 3 + b]) * (bpm[b * 3 + col] + br[b * 3 + col]);
                pp[i * 3 + col] += apm[i * 3 + b] * bpm[b * 3 + col];
            }
        for (int p = 0; p <= d; p++)
            for (int q = 0; q <= d; q++)
                for (int i = 0; i < 3; i++)
                    for (int col = 0; col < 3; col++)
                        full[p + q][i * 3 + col] += ac[p * 9 + i * 3 + b] * bc[q * 9 + b * 3 + col];
    }
    for (int e = 0; e < 9; e++) {
        double tail = 0.0;
        for (int s = d + 1; s <= 2 * d; s++) tail += fabs(full[s][e]);
        orr[e] = (mm[e] * (1 + 2 * ROUND) - pp[e] + tail) * UP;
        for (int z = 0; z <= d; z++) oc[z * 9 + e] = full[z][e];
    }
}

/* The joints' cos and sin models (c (D+1, K, n), r (K, n)) and a basis (n, 3, a) from which a pass makes each
 * body's matrix model by dynamics.trig_combo (trig_entry) as it needs it, instead of reading it from a
 * (D+1, K, n, a) array made beforehand: the same floats, without that array's memory traffic. */
typedef struct {
    const double *basis, *cc, *cr, *sc, *sr;
} Trig;

static void trig_entry(int d, int a, const double *basis, const double *cc, double cr, const double *sc, double sr,
                       long cs, double *oc, double *orr, long os);

/* Body j's matrix model (a entries) at interval k into (c: D+1 blocks of a, r): trig_combo of the joint's
 * cos and sin when t.basis is set, else read from c (D+1, K, n, a), r (K, n, a). */
static void load_matrix(int d, int a, long n, long kk, long k, long j, const Trig *t, const double *c,
                        const double *r, double *oc, double *orr) {
    const long e = k * n + j;
    if (t->basis) {
        trig_entry(d, a, t->basis + j * 3 * a, t->cc + e, t->cr[e], t->sc + e, t->sr[e], n * kk, oc, orr, a);
        return;
    }
    for (int z = 0; z <= d; z++) memcpy(oc + z * a, c + ((z * kk + k) * n + j) * a, sizeof(double) * (size_t)a);
    memcpy(orr, r + e * a, sizeof(double) * (size_t)a);
}

typedef struct {
    long n, kk;
    int d;
    const int64_t *parent, *order;
    const double *maps, *root_inertia, *a_root, *damping, *reflected;
    const double *xc, *xr, *qdc, *qdr, *qddc, *qddr;
    double *tauc, *taur, *rootc, *rootr;
    Trig trig;  /* basis NULL: the transforms are read from xc, xr */
} Pass;

/* Body j's transform at interval k into x (c, r, pmag: D+1 blocks of 36, 36, 36). */
static void load_x(const Pass *p, long k, long j, double *xc, double *xr, double *xpm) {
    load_matrix(p->d, 36, p->n, p->kk, k, j, &p->trig, p->xc, p->xr, xc, xr);
    pmag(p->d, 36, xc, xpm);
}

/* Per body: motion v, a and force f, each c (D+1, 6) and r (6). */
#define SLOT (18 * NC + 18)  /* v, a, f: c (D+1, 6) and r (6) each */
#define V_C(b) ((b) + 0)
#define V_R(b) ((b) + NC * 6)
#define A_C(b) ((b) + NC * 6 + 6)
#define A_R(b) ((b) + 2 * NC * 6 + 6)
#define F_C(b) ((b) + 2 * NC * 6 + 12)
#define F_R(b) ((b) + 3 * NC * 6 + 12)

/* The forward pass at interval k: v_j, a_j and f_j = [I_j | G_j] [a_j; v_a v_b] of every body. */
static void forward(const Pass *p, long k, double *work) {
    const int d = p->d;
    const long nk = p->n * p->kk;
    double xc[NC * 36], xr[36], xpm[36];
    for (long i = 0; i < p->n; i++) {
        const long j = p->order[i], par = p->parent[j];
        double *body = work + j * SLOT, *vc = V_C(body), *vr = V_R(body), *ac = A_C(body), *ar = A_R(body);
        const double *qd = p->qdc + k * p->n + j, *qdd = p->qddc + k * p->n + j;  /* coefficient stride nk */
        const double qdr = p->qdr[k * p->n + j], qddr = p->qddr[k * p->n + j];
        load_x(p, k, j, xc, xr, xpm);
        if (par < 0) {  /* a child of the root, which is at rest: v_p = 0, a_p = a_root */
            lin_model_vec(d, 6, xc, xr, xpm, p->a_root, ac, ar);
            memset(vc, 0, sizeof(double) * NC * 6);
            memset(vr, 0, sizeof(double) * 6);
            add_at(d, vc, vr, 2, qd, (int)nk, qdr);
            add_at(d, ac, ar, 2, qdd, (int)nk, qddr);
        } else {  /* v = X v_p + S qd, a = X a_p + (X v_p) x S qd + S qdd */
            const double *pb = work + par * SLOT;
            double xvc[NC * 6], xvr[6], xac[NC * 6], xar[6], zc[NC * 6], zr[6], tc[NC * 6], tr[6];
            matmul_col(d, xc, xr, xpm, 6, 1, V_C(pb), V_R(pb), xvc, xvr);
            matmul_col(d, xc, xr, xpm, 6, 1, A_C(pb), A_R(pb), xac, xar);
            memcpy(vc, xvc, sizeof(double) * NC * 6);
            memcpy(vr, xvr, sizeof(double) * 6);
            add_at(d, vc, vr, 2, qd, (int)nk, qdr);
            crm_z(d, xvc, xvr, zc, zr);
            for (int e = 0; e < 6; e++) mul_entry(d, zc + e, 6, zr[e], qd, (int)nk, qdr, tc + e, 6, tr + e);
            add(d, 6, xac, xar, tc, tr, ac, ar);
            add_at(d, ac, ar, 2, qdd, (int)nk, qddr);
        }
        double yc[NC * NY], yr[NY];  /* _cat(a, v[:, _IA] * v[:, _IB]) */
        for (int e = 0; e < 6; e++) {
            for (int z = 0; z <= d; z++) yc[z * NY + e] = ac[z * 6 + e];
            yr[e] = ar[e];
        }
        int e = 6;
        for (int a = 0; a < 6; a++)
            for (int b = a; b < 6; b++, e++) mul_entry(d, vc + a, 6, vr[a], vc + b, 6, vr[b], yc + e, NY, yr + e);
        lin_map(d, NY, p->maps + j * 6 * NY, yc, yr, F_C(body), F_R(body));
    }
}

/* The backward pass at interval k: f_p += X_j^T f_j, tau_j = f_j[2] + damping qd_j + reflected qdd_j. */
static void backward(const Pass *p, long k, double *work) {
    const int d = p->d;
    const long n = p->n, kk = p->kk, nk = n * kk;
    double xc[NC * 36], xr[36], xpm[36], rc[NC * 6], rr[6], a0c[NC * 6] = {0.0}, a0r[6] = {0.0};
    memcpy(a0c, p->a_root, sizeof(double) * 6);  /* const(a_root): exact, zero remainder */
    lin_map(d, 6, p->root_inertia, a0c, a0r, rc, rr);
    for (long i = n - 1; i >= 0; i--) {
        const long j = p->order[i], par = p->parent[j];
        double *body = work + j * SLOT, *fc = F_C(body), *fr = F_R(body), upc[NC * 6], upr[6];
        load_x(p, k, j, xc, xr, xpm);
        matmul_col(d, xc, xr, xpm, 1, 6, fc, fr, upc, upr);  /* X^T f: rows and columns swapped */
        double *tc = par < 0 ? rc : F_C(work + par * SLOT), *tr = par < 0 ? rr : F_R(work + par * SLOT);
        add(d, 6, tc, tr, upc, upr, tc, tr);
        /* tau = TM(f_j[2]) + qd * damping + qdd * reflected, left to right */
        double dc[NC], dr, gc[NC], gr, oc[NC], orr;
        const double *qd = p->qdc + k * n + j, *qdd = p->qddc + k * n + j;
        scale_entry(d, qd, (int)nk, p->qdr[k * n + j], p->damping[j], dc, &dr);
        scale_entry(d, qdd, (int)nk, p->qddr[k * n + j], p->reflected[j], gc, &gr);
        double fzc[NC], fzr = fr[2];
        for (int z = 0; z <= d; z++) fzc[z] = fc[z * 6 + 2];
        add(d, 1, fzc, &fzr, dc, &dr, oc, &orr);
        add(d, 1, oc, &orr, gc, &gr, oc, &orr);
        for (int z = 0; z <= d; z++) p->tauc[z * nk + k * n + j] = oc[z];
        p->taur[k * n + j] = orr;
    }
    for (int z = 0; z <= d; z++) memcpy(p->rootc + (z * kk + k) * 6, rc + z * 6, sizeof(double) * 6);
    memcpy(p->rootr + k * 6, rr, sizeof(double) * 6);
}

/* A buffer's contract: name, float64 (0) or int64 (1), written (1), shape. */
typedef struct {
    const char *name;
    int integer, writable, ndim;
    Py_ssize_t dims[5];
} Spec;

static int take(PyObject *obj, Py_buffer *view, const Spec *s) {
    Py_ssize_t items = 1;
    char shape[128];
    int at = snprintf(shape, sizeof shape, "(");
    for (int i = 0; i < s->ndim; i++) {
        items *= s->dims[i];
        at += snprintf(shape + at, sizeof shape - (size_t)at, i ? ", %zd" : "%zd", s->dims[i]);
    }
    snprintf(shape + at, sizeof shape - (size_t)at, s->ndim == 1 ? ",)" : ")");
    if (PyObject_GetBuffer(obj, view, (s->writable ? PyBUF_WRITABLE : 0) | PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s: expected a C-contiguous%s %s array of shape %s", s->name,
                     s->writable ? " writable" : "", s->integer ? "int64" : "float64", shape);
        return -1;
    }
    const char *f = view->format ? view->format : "B";
    if (*f == '@' || *f == '=' || *f == '<') f++;
    const int type_ok = view->itemsize == 8 && (s->integer ? (!strcmp(f, "l") || !strcmp(f, "q")) : !strcmp(f, "d"));
    if (!type_ok || view->len != items * 8) {
        PyErr_Format(PyExc_ValueError, "%s: %zd bytes of format '%s', expected %s of shape %s (%zd items)", s->name,
                     view->len, view->format ? view->format : "B", s->integer ? "int64" : "float64", shape, items);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* order a permutation of 0..n-1 in which each body's parent (-1: the root) comes first. */
static int check_tree(long n, const int64_t *parent, const int64_t *order) {
    char *seen = calloc((size_t)n, 1);
    int ok = seen != NULL;
    for (long i = 0; ok && i < n; i++) {
        const int64_t j = order[i];
        ok = j >= 0 && j < n && !seen[j] && (parent[j] == -1 || (parent[j] >= 0 && parent[j] < n && seen[parent[j]]));
        if (ok) seen[j] = 1;
    }
    free(seen);
    if (!ok) PyErr_SetString(PyExc_ValueError, "order, parent: order must list 0..n-1 with every parent (-1: root) first");
    return ok ? 0 : -1;
}

/* Take count buffers (stopping at the first bad one, its error set); returns how many were taken. */
static int take_all(PyObject *const *obj, Py_buffer *view, const Spec *specs, int count) {
    int got = 0;
    for (; got < count; got++)
        if (take(obj[got], &view[got], &specs[got]) < 0) break;
    return got;
}

static PyObject *release_all(Py_buffer *view, int got, int ok) {
    for (int i = 0; i < got; i++) PyBuffer_Release(&view[i]);
    if (!ok) return NULL;
    Py_RETURN_NONE;
}

/* The positional arguments: nint C longs, then nobj objects (borrowed). */
static int parse_args(PyObject *args, const char *name, int nint, long *ints, int nobj, PyObject **obj) {
    if (!PyTuple_Check(args) || PyTuple_GET_SIZE(args) != nint + nobj) {
        PyErr_Format(PyExc_TypeError, "%s takes %d arguments (%zd given)", name, nint + nobj,
                     PyTuple_Check(args) ? PyTuple_GET_SIZE(args) : (Py_ssize_t)-1);
        return -1;
    }
    for (int i = 0; i < nint; i++) {
        ints[i] = PyLong_AsLong(PyTuple_GET_ITEM(args, i));
        if (ints[i] == -1 && PyErr_Occurred()) return -1;
    }
    for (int i = 0; i < nobj; i++) obj[i] = PyTuple_GET_ITEM(args, nint + i);
    return 0;
}

#define NBUF 20  /* with the trig form's five buffers in place of the transforms' two */

/* inverse_dynamics (trig 0: the transforms xform_c, xform_r given) and inverse_dynamics_trig (trig 1: basis,
 * cos_c, cos_r, sin_c, sin_r in their place; trig_combo of the motion basis made inside the pass). */
static PyObject *dynamics_call(PyObject *args, int trig) {
    const int nbuf = trig ? NBUF : NBUF - 3;
    long ints[3];
    PyObject *obj[NBUF];
    if (parse_args(args, trig ? "inverse_dynamics_trig" : "inverse_dynamics", 3, ints, nbuf, obj) < 0) return NULL;
    const long n = ints[0], kk = ints[1], d = ints[2];
    if (n < 1 || kk < 1 || d < 0 || d > DMAX || n * kk > INT32_MAX / NC) {
        PyErr_Format(PyExc_ValueError, "n = %ld, K = %ld, D = %ld: expected n, K >= 1 and 0 <= D <= %d", n, kk, d,
                     DMAX);
        return NULL;
    }
    const Py_ssize_t c = d + 1;
    const Spec tree[7] = {
        {"parent", 1, 0, 1, {n}}, {"order", 1, 0, 1, {n}}, {"maps", 0, 0, 3, {n, 6, NY}},
        {"root_inertia", 0, 0, 2, {6, 6}}, {"root_acceleration", 0, 0, 1, {6}}, {"damping", 0, 0, 1, {n}},
        {"reflected_inertia", 0, 0, 1, {n}}};
    const Spec given[2] = {{"xform_c", 0, 0, 5, {c, kk, n, 6, 6}}, {"xform_r", 0, 0, 4, {kk, n, 6, 6}}};
    const Spec made[5] = {{"basis", 0, 0, 3, {n, 3, 36}}, {"cos_c", 0, 0, 3, {c, kk, n}}, {"cos_r", 0, 0, 2, {kk, n}},
                          {"sin_c", 0, 0, 3, {c, kk, n}}, {"sin_r", 0, 0, 2, {kk, n}}};
    const Spec rest[8] = {
        {"qd_c", 0, 0, 3, {c, kk, n}}, {"qd_r", 0, 0, 2, {kk, n}}, {"qdd_c", 0, 0, 3, {c, kk, n}},
        {"qdd_r", 0, 0, 2, {kk, n}}, {"tau_c", 0, 1, 3, {c, kk, n}}, {"tau_r", 0, 1, 2, {kk, n}},
        {"root_c", 0, 1, 3, {c, kk, 6}}, {"root_r", 0, 1, 2, {kk, 6}}};
    Spec specs[NBUF];
    const int mid = trig ? 5 : 2;
    memcpy(specs, tree, sizeof tree);
    memcpy(specs + 7, trig ? made : given, sizeof(Spec) * (size_t)mid);
    memcpy(specs + 7 + mid, rest, sizeof rest);
    Py_buffer view[NBUF];
    const int got = take_all(obj, view, specs, nbuf);
    int ok = 0;
    if (got == nbuf && check_tree(n, view[0].buf, view[1].buf) == 0) {
        const Py_buffer *v = view + 7 + mid;  /* qd_c .. root_r */
        Pass p = {.n = n, .kk = kk, .d = (int)d, .parent = view[0].buf, .order = view[1].buf, .maps = view[2].buf,
                  .root_inertia = view[3].buf, .a_root = view[4].buf, .damping = view[5].buf,
                  .reflected = view[6].buf, .qdc = v[0].buf, .qdr = v[1].buf, .qddc = v[2].buf, .qddr = v[3].buf,
                  .tauc = v[4].buf, .taur = v[5].buf, .rootc = v[6].buf, .rootr = v[7].buf};
        if (trig) {
            p.trig = (Trig){view[7].buf, view[8].buf, view[9].buf, view[10].buf, view[11].buf};
        } else {
            p.xc = view[7].buf, p.xr = view[8].buf;
        }
        double *work = malloc(sizeof(double) * (size_t)(n * SLOT));
        if (!work) {
            PyErr_NoMemory();
        } else {
            Py_BEGIN_ALLOW_THREADS
            for (long k = 0; k < kk; k++) {
                forward(&p, k, work);
                backward(&p, k, work);
            }
            Py_END_ALLOW_THREADS
            ok = 1;
        }
        free(work);
    }
    return release_all(view, got, ok);
}

static PyObject *inverse_dynamics(PyObject *self, PyObject *args) {
    (void)self;
    return dynamics_call(args, 0);
}

static PyObject *inverse_dynamics_trig(PyObject *self, PyObject *args) {
    (void)self;
    return dynamics_call(args, 1);
}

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
#define RO_C(b) ((b) + 0)
#define RO_R(b) ((b) + 9 * NC)
#define RO_P(b) ((b) + 9 * NC + 9)
#define OR_C(b) ((b) + 9 * NC + 18)
#define OR_R(b) ((b) + 12 * NC + 18)

static void points_interval(const Points *p, long k, double *work) {
    const int d = p->d;
    for (long i = 0; i < p->n; i++) {
        const long j = p->order[i], par = p->parent[j];
        if (!p->needed[j]) continue;
        double *body = work + j * RSLOT, relc[NC * 9], relr[9], relp[9];
        load_matrix(d, 9, p->n, p->kk, k, j, &p->trig, p->relc, p->relr, relc, relr);
        pmag(d, 9, relc, relp);
        if (par < 0) {  /* rot = rel, org = const(offset_j) */
            memcpy(RO_C(body), relc, sizeof(double) * 9 * NC);
            memcpy(RO_R(body), relr, sizeof(double) * 9);
            memset(OR_C(body), 0, sizeof(double) * 3 * NC);
            memcpy(OR_C(body), p->offset + 3 * j, sizeof(double) * 3);
            memset(OR_R(body), 0, sizeof(double) * 3);
        } else {
            const double *pb = work + par * RSLOT;
            double lc[NC * 3], lr[3];
            matmul33(d, RO_C(pb), RO_R(pb), RO_P(pb), relc, relr, relp, RO_C(body), RO_R(body));
            lin_model_vec(d, 3, RO_C(pb), RO_R(pb), RO_P(pb), p->offset + 3 * j, lc, lr);
            add(d, 3, OR_C(pb), OR_R(pb), lc, lr, OR_C(body), OR_R(body));
        }
        pmag(d, 9, RO_C(body), RO_P(body));
    }
    const long kp = p->kk * p->np;
    for (long i = 0; i < p->np; i++) {
        const long b = p->nodes[i];
        double pc[NC * 3] = {0.0}, pr[3] = {0.0};
        if (b < 0) {  /* on the root (the support foot): fixed in the world */
            memcpy(pc, p->local + 3 * i, sizeof(double) * 3);
        } else {
            const double *body = work + b * RSLOT;
            double lc[NC * 3], lr[3];
            lin_model_vec(d, 3, RO_C(body), RO_R(body), RO_P(body), p->local + 3 * i, lc, lr);
            add(d, 3, OR_C(body), OR_R(body), lc, lr, pc, pr);
        }
        for (int z = 0; z <= d; z++)
            for (int e = 0; e < 3; e++) p->outc[(z * kp + k * p->np + i) * 3 + e] = pc[z * 3 + e];
        memcpy(p->outr + (k * p->np + i) * 3, pr, sizeof(double) * 3);
    }
}

#define NPBUF 12  /* with the trig form's five buffers in place of the rotations' two */

/* world_points (trig 0: rel_c, rel_r given) and world_points_trig (trig 1: basis, cos_c, cos_r, sin_c, sin_r in
 * their place; trig_combo of the rotation basis made inside the pass). */
static PyObject *points_call(PyObject *args, int trig) {
    const int nbuf = trig ? NPBUF : NPBUF - 3, mid = trig ? 5 : 2;
    long ints[4];
    PyObject *obj[NPBUF];
    if (parse_args(args, trig ? "world_points_trig" : "world_points", 4, ints, nbuf, obj) < 0) return NULL;
    const long n = ints[0], kk = ints[1], np_ = ints[2], d = ints[3];
    if (n < 1 || kk < 1 || np_ < 0 || d < 0 || d > DMAX) {
        PyErr_Format(PyExc_ValueError, "n = %ld, K = %ld, P = %ld, D = %ld: expected n, K >= 1, P >= 0 and "
                     "0 <= D <= %d", n, kk, np_, d, DMAX);
        return NULL;
    }
    const Py_ssize_t c = d + 1;
    const Spec head[5] = {{"parent", 1, 0, 1, {n}}, {"order", 1, 0, 1, {n}}, {"offset", 0, 0, 2, {n, 3}},
                          {"nodes", 1, 0, 1, {np_}}, {"local", 0, 0, 2, {np_, 3}}};
    const Spec given[2] = {{"rel_c", 0, 0, 5, {c, kk, n, 3, 3}}, {"rel_r", 0, 0, 4, {kk, n, 3, 3}}};
    const Spec made[5] = {{"basis", 0, 0, 3, {n, 3, 9}}, {"cos_c", 0, 0, 3, {c, kk, n}}, {"cos_r", 0, 0, 2, {kk, n}},
                          {"sin_c", 0, 0, 3, {c, kk, n}}, {"sin_r", 0, 0, 2, {kk, n}}};
    const Spec tail[2] = {{"out_c", 0, 1, 4, {c, kk, np_, 3}}, {"out_r", 0, 1, 3, {kk, np_, 3}}};
    Spec specs[NPBUF];
    memcpy(specs, head, sizeof head);
    memcpy(specs + 5, trig ? made : given, sizeof(Spec) * (size_t)mid);
    memcpy(specs + 5 + mid, tail, sizeof tail);
    Py_buffer view[NPBUF];
    const int got = take_all(obj, view, specs, nbuf);
    int ok = 0;
    char *needed = NULL;
    double *work = NULL;
    if (got == nbuf && check_tree(n, view[0].buf, view[1].buf) == 0) {
        const int64_t *parent = view[0].buf, *nodes = view[3].buf;
        needed = calloc((size_t)n, 1);
        work = malloc(sizeof(double) * (size_t)(n * RSLOT));
        ok = needed && work;
        if (!ok) PyErr_NoMemory();
        for (long i = 0; ok && i < np_; i++) {
            if (nodes[i] < -1 || nodes[i] >= n) {
                PyErr_Format(PyExc_ValueError, "nodes: entry %ld is %lld, expected -1 (the root) .. n - 1 = %ld", i,
                             (long long)nodes[i], n - 1);
                ok = 0;
                break;
            }
            for (int64_t j = nodes[i]; j >= 0 && !needed[j]; j = parent[j]) needed[j] = 1;
        }
        if (ok) {
            Points p = {.n = n, .kk = kk, .np = np_, .d = (int)d, .parent = parent, .order = view[1].buf,
                        .nodes = nodes, .offset = view[2].buf, .local = view[4].buf,
                        .outc = view[5 + mid].buf, .outr = view[6 + mid].buf, .needed = needed};
            if (trig) {
                p.trig = (Trig){view[5].buf, view[6].buf, view[7].buf, view[8].buf, view[9].buf};
            } else {
                p.relc = view[5].buf, p.relr = view[6].buf;
            }
            Py_BEGIN_ALLOW_THREADS
            for (long k = 0; k < kk; k++) points_interval(&p, k, work);
            Py_END_ALLOW_THREADS
        }
    }
    free(needed), free(work);
    return release_all(view, got, ok);
}

static PyObject *world_points(PyObject *self, PyObject *args) {
    (void)self;
    return points_call(args, 0);
}

static PyObject *world_points_trig(PyObject *self, PyObject *args) {
    (void)self;
    return points_call(args, 1);
}

/* ---- The models that feed the passes and the rows' ranges (enclosure.py, taylor.py, dynamics.trig_combo) ---- */

/* Highest index i with breaks[i] <= x, less 1, clipped to 0 .. S - 1: np.clip(np.searchsorted(breaks, x,
 * side="right") - 1, 0, S - 1). */
static long segment_of(const double *breaks, long s, double x) {
    long lo = 0, hi = s + 1;  /* searchsorted right: the first i with breaks[i] > x (not x >= breaks[i]) */
    while (lo < hi) {
        const long mid = lo + (hi - lo) / 2;
        if (x >= breaks[mid]) lo = mid + 1; else hi = mid;
    }
    const long seg = lo - 1;
    return seg < 0 ? 0 : (seg > s - 1 ? s - 1 : seg);
}

/* enclosure.joint_models at interval k: the models of q, qdot, qddot of every joint (out[0..2], c with
 * coefficient stride K n, r). pd_i = p_(i+d) fall_i / h^d; b_l = sum_i (C(i, l) xm^(i-l) w^l) pd_i (the Taylor
 * shift to xm and scale by w); c = b[:D+1]; r = sum |b[D+1..]| + 4 ROUND sum_i |pd_i| (|xm| + w)^i. */
static void joint_interval(long n, long s, int deg, const double *coef, const double *breaks, double t_lo,
                           double t_hi, double *const outc[3], double *const outr[3], long cs) {
    const double mid = 0.5 * (t_lo + t_hi);
    const long seg = segment_of(breaks, s, mid);
    const double hs = breaks[seg + 1] - breaks[seg], xm = (mid - breaks[seg]) / hs;
    double w = 0.5 * (t_hi - t_lo) / hs;
    w = w * (1 + 8 * ROUND) + 8 * ROUND;
    static const double binom[6][6] = {{1, 1, 1, 1, 1, 1}, {0, 1, 2, 3, 4, 5}, {0, 0, 1, 3, 6, 10},
                                       {0, 0, 0, 1, 4, 10}, {0, 0, 0, 0, 1, 5}, {0, 0, 0, 0, 0, 1}};
    for (int d = 0; d < 3; d++) {
        const int len = 6 - d, keep = deg + 1 < len ? deg + 1 : len;
        const double hd = d == 0 ? 1.0 : (d == 1 ? hs : hs * hs);
        double shift[6][6], grow[6], xp[6], wp[6];  /* numpy's powers (pow), each computed once */
        for (int e = 0; e < len; e++) xp[e] = pow(xm, e), wp[e] = pow(w, e), grow[e] = pow(fabs(xm) + w, e);
        for (int l = 0; l < len; l++)
            for (int i = 0; i < len; i++) shift[l][i] = binom[l][i] * xp[i > l ? i - l : 0] * wp[l];
        for (long j = 0; j < n; j++) {
            const double *p = coef + (seg * n + j) * 6;
            double pd[6], b[6], absum = 0.0, tail = 0.0;
            for (int i = 0; i < len; i++) {
                double fall = 1.0;
                for (int t = 0; t < d; t++) fall *= i + d - t;
                pd[i] = p[i + d] * fall / hd;
                absum += fabs(pd[i]) * grow[i];
            }
            for (int l = 0; l < len; l++) {
                b[l] = 0.0;
                for (int i = 0; i < len; i++) b[l] += shift[l][i] * pd[i];
            }
            for (int l = keep; l < len; l++) tail += fabs(b[l]);
            for (int z = 0; z <= deg; z++) outc[d][z * cs + j] = z < keep ? b[z] : 0.0;
            outr[d][j] = tail + 4 * ROUND * absum;
        }
    }
}

/* TM.cos_sin, one entry (q's coefficients at qc[z qs]; the outputs' at [z os]): delta = q - c_0; cos and sin
 * by their degree-D Taylor expansion about c_0, each term's err = power.r + ROUND |power|, the Lagrange tail
 * |delta|^(D+1) / (D+1)!, the libm allowance 4 u; r = (r + tail) UP + ROUND (D + 1). */
static void cos_sin_entry(int d, const double *qc, long qs, double qr, double *cc, double *cr, double *sc,
                          double *sr, long os) {
    double dc[NC] = {0.0}, pc[NC], pr = qr, dm = 0.0;
    for (int z = 1; z <= d; z++) dc[z] = qc[z * qs], dm += fabs(dc[z]);
    dm += qr;  /* delta.mag() = pmag + r */
    memcpy(pc, dc, sizeof pc);
    const double c0 = cos(qc[0]), s0 = sin(qc[0]);
    const double dcos[4] = {c0, -s0, -c0, s0}, dsin[4] = {s0, c0, -s0, -c0};
    double oc[NC] = {c0}, os_[NC] = {s0}, rc = 4 * U, rs = 4 * U, fact = 1.0;
    for (int k = 1; k <= d; k++) {
        fact *= k;
        const double f = 1.0 / fact;
        double pm = 0.0;
        for (int z = 0; z <= d; z++) {
            oc[z] += (dcos[k % 4] * f) * pc[z];
            os_[z] += (dsin[k % 4] * f) * pc[z];
            pm += fabs(pc[z]);
        }
        const double err = pr + ROUND * (pm + pr);
        rc = rc + fabs(dcos[k % 4]) * f * err;
        rs = rs + fabs(dsin[k % 4]) * f * err;
        if (k < d) {
            double nc[NC], nr;
            mul_entry(d, pc, 1, pr, dc, 1, qr, nc, 1, &nr);
            memcpy(pc, nc, sizeof nc), pr = nr;
        }
    }
    const double tail = pow(dm, d + 1) / (fact * (d + 1)), pad = ROUND * (d + 1);
    for (int z = 0; z <= d; z++) cc[z * os] = oc[z], sc[z * os] = os_[z];
    *cr = (rc + tail) * UP + pad;
    *sr = (rs + tail) * UP + pad;
}

/* dynamics.trig_combo, one joint at one interval: the a entries cos b0 + sin b1 + b2 (basis rows b0, b1, b2 of
 * a entries each, the cos and sin models' coefficients at [z cs]): r = (|b0| r_cos + |b1| r_sin) (1 + ROUND)
 * + ROUND (|b0| |cos| + |b1| |sin| + |b2|). Output coefficient z of entry e at oc[z os + e]. */
static void trig_entry(int d, int a, const double *basis, const double *cc, double cr, const double *sc, double sr,
                       long cs, double *oc, double *orr, long os) {
    double cm = 0.0, sm = 0.0;
    for (int z = 0; z <= d; z++) cm += fabs(cc[z * cs]), sm += fabs(sc[z * cs]);
    cm += cr, sm += sr;  /* TM.mag() = pmag + r */
    const double *b0 = basis, *b1 = basis + a, *b2 = basis + 2 * a;
    for (int e = 0; e < a; e++) {
        for (int z = 0; z <= d; z++) oc[z * os + e] = cc[z * cs] * b0[e] + sc[z * cs] * b1[e];
        oc[e] += b2[e];
        const double a0 = fabs(b0[e]), a1 = fabs(b1[e]);
        const double mag = a0 * cm + a1 * sm;
        orr[e] = (a0 * cr + a1 * sr) * (1 + ROUND) + ROUND * (mag + fabs(b2[e]));
    }
}

/* np.minimum / np.maximum: NaN if either is NaN. */
static double nmin(double a, double b) { return a != a ? a : (b != b ? b : (b < a ? b : a)); }
static double nmax(double a, double b) { return a != a ? a : (b != b ? b : (b > a ? b : a)); }

/* taylor._cubic_range at one entry: the ends and the derivative's roots inside (a3 = 0: the vertex). */
static void cubic_range(double a0, double a1, double a2, double a3, double *lo, double *hi) {
#define AT(t) (a0 + (t) * (a1 + (t) * (a2 + (t) * a3)))
    const double em = AT(-1.0), ep = AT(1.0);
    double l = nmin(em, ep), h = nmax(em, ep);
    const double disc = 4 * a2 * a2 - 12 * a1 * a3, root = sqrt(disc > 0.0 ? disc : (disc != disc ? disc : 0.0));
    const int cubic = a3 != 0, ok_any = cubic ? disc >= 0 : a2 != 0;
    const double den = cubic ? 6 * a3 : 1.0, quad_den = a2 != 0 ? 2 * a2 : 1.0;
    const double cand[2] = {cubic ? (-2 * a2 + root) / den : -a1 / quad_den,
                            cubic ? (-2 * a2 - root) / den : -a1 / quad_den};
    for (int i = 0; i < 2; i++) {
        const int inside = ok_any && fabs(cand[i]) < 1;
        const double v = AT(inside ? cand[i] : 1.0);
        if (inside) l = nmin(l, v), h = nmax(h, v);
    }
#undef AT
    *lo = l, *hi = h;
}

/* TM.ranges, one entry (coefficients at c[z cs]): the exact range [lo, hi] of the polynomial part (D <= 3) and
 * pad = r UP + ROUND pmag, as np.nan_to_num(pad, nan=inf) (NaN -> inf, +-inf -> +-the largest double). */
static void range_entry(int d, const double *c, long cs, double r, double *lo, double *hi, double *pad) {
    const double a0 = c[0];
    double pm = 0.0;
    for (int z = 0; z <= d; z++) pm += fabs(c[z * cs]);
    if (d == 0) {
        *lo = *hi = a0;
    } else if (d == 1) {
        *lo = a0 - fabs(c[cs]), *hi = a0 + fabs(c[cs]);
    } else if (d == 2) {
        const double a1 = c[cs], a2 = c[2 * cs], e0 = a0 - a1 + a2, e1 = a0 + a1 + a2;
        const double safe = a2 != 0 ? a2 : 1.0, tv = a2 != 0 ? -a1 / (2 * safe) : 2.0;
        const double vert = fabs(tv) < 1 ? a0 + tv * (a1 + a2 * tv) : e0;
        *lo = nmin(nmin(e0, e1), vert), *hi = nmax(nmax(e0, e1), vert);
    } else {
        cubic_range(a0, c[cs], c[2 * cs], c[3 * cs], lo, hi);
    }
    const double p = r * UP + ROUND * pm;
    *pad = p != p ? INFINITY : (p == INFINITY ? DBL_MAX : (p == -INFINITY ? -DBL_MAX : p));
}

/* TM.reciprocal, one entry (g's coefficients at gc[z gs]; the output's at oc[z os]): where min g = lo - pad > 0
 * and c_0 > 0, 1/g = sum_k (-delta)^k / c_0^(k+1) (power * constant, then + as TM's operations) plus
 * the tail |delta|^(D+1) / min(g)^(D+2) and 4 u / c_0 for the division; elsewhere (f0 = min = 1 in the
 * coefficients) r = inf. */
static void reciprocal_entry(int d, const double *gc, long gs, double gr, double *oc, long os, double *orr) {
    double lo, hi, pad;
    range_entry(d, gc, gs, gr, &lo, &hi, &pad);
    lo = lo - pad;
    const double f0 = gc[0];
    const int ok = (lo > 0) && (f0 > 0);
    const double f0s = ok ? f0 : 1.0, los = ok ? lo : 1.0;
    double dc[NC] = {0.0}, pc[NC], pr = gr, dm = 0.0, out[NC] = {0.0}, outr = 4 * U / f0s;
    for (int z = 1; z <= d; z++) dc[z] = gc[z * gs], dm += fabs(dc[z]);
    dm += gr;
    memcpy(pc, dc, sizeof pc);
    out[0] = 1.0 / f0s;
    for (int k = 1; k <= d; k++) {
        double tc[NC], tr;
        scale_entry(d, pc, 1, pr, (k % 2 ? -1.0 : 1.0) / pow(f0s, k + 1), tc, &tr);
        add(d, 1, out, &outr, tc, &tr, out, &outr);
        if (k < d) {
            double nc[NC], nr;
            mul_entry(d, pc, 1, pr, dc, 1, gr, nc, 1, &nr);
            memcpy(pc, nc, sizeof nc), pr = nr;
        }
    }
    const double tail = pow(dm, d + 1) / pow(los, d + 2);
    for (int z = 0; z <= d; z++) oc[z * os] = out[z];
    *orr = ok ? (outr + tail) * UP : INFINITY;
}

static int check_degree(long d, long m, const char *what) {
    if (d < 0 || d > DMAX || m < 0 || m > INT32_MAX / NC) {
        PyErr_Format(PyExc_ValueError, "%s = %ld, D = %ld: expected %s >= 0 and 0 <= D <= %d", what, m, d, what, DMAX);
        return -1;
    }
    return 0;
}

static PyObject *joint_models(PyObject *self, PyObject *args) {
    (void)self;
    long kk, n, s, d;
    PyObject *obj[10];
    if (!PyArg_ParseTuple(args, "llllOOOOOOOOOO", &kk, &n, &s, &d, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4],
                          &obj[5], &obj[6], &obj[7], &obj[8], &obj[9]))
        return NULL;
    if (check_degree(d, kk * n, "K n") < 0) return NULL;
    if (s < 1 || n < 1) {
        PyErr_Format(PyExc_ValueError, "S = %ld, n = %ld: expected S, n >= 1", s, n);
        return NULL;
    }
    const Py_ssize_t c = d + 1;
    const Spec specs[10] = {{"seg_coef", 0, 0, 3, {s, n, 6}}, {"breaks", 0, 0, 1, {s + 1}}, {"t_lo", 0, 0, 1, {kk}},
                            {"t_hi", 0, 0, 1, {kk}}, {"q_c", 0, 1, 3, {c, kk, n}}, {"q_r", 0, 1, 2, {kk, n}},
                            {"qd_c", 0, 1, 3, {c, kk, n}}, {"qd_r", 0, 1, 2, {kk, n}}, {"qdd_c", 0, 1, 3, {c, kk, n}},
                            {"qdd_r", 0, 1, 2, {kk, n}}};
    Py_buffer view[10];
    const int got = take_all(obj, view, specs, 10);
    if (got == 10) {
        const double *coef = view[0].buf, *breaks = view[1].buf, *lo = view[2].buf, *hi = view[3].buf;
        Py_BEGIN_ALLOW_THREADS
        for (long k = 0; k < kk; k++) {
            double *const oc[3] = {(double *)view[4].buf + k * n, (double *)view[6].buf + k * n,
                                   (double *)view[8].buf + k * n};
            double *const orr[3] = {(double *)view[5].buf + k * n, (double *)view[7].buf + k * n,
                                    (double *)view[9].buf + k * n};
            joint_interval(n, s, (int)d, coef, breaks, lo[k], hi[k], oc, orr, kk * n);
        }
        Py_END_ALLOW_THREADS
    }
    return release_all(view, got, got == 10);
}

static PyObject *cos_sin(PyObject *self, PyObject *args) {
    (void)self;
    long m, d;
    PyObject *obj[6];
    if (!PyArg_ParseTuple(args, "llOOOOOO", &m, &d, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4], &obj[5]))
        return NULL;
    if (check_degree(d, m, "M") < 0) return NULL;
    const Py_ssize_t c = d + 1;
    const Spec specs[6] = {{"q_c", 0, 0, 2, {c, m}}, {"q_r", 0, 0, 1, {m}}, {"cos_c", 0, 1, 2, {c, m}},
                           {"cos_r", 0, 1, 1, {m}}, {"sin_c", 0, 1, 2, {c, m}}, {"sin_r", 0, 1, 1, {m}}};
    Py_buffer view[6];
    const int got = take_all(obj, view, specs, 6);
    if (got == 6) {
        const double *qc = view[0].buf, *qr = view[1].buf;
        double *cc = view[2].buf, *cr = view[3].buf, *sc = view[4].buf, *sr = view[5].buf;
        Py_BEGIN_ALLOW_THREADS
        for (long i = 0; i < m; i++) cos_sin_entry((int)d, qc + i, m, qr[i], cc + i, cr + i, sc + i, sr + i, m);
        Py_END_ALLOW_THREADS
    }
    return release_all(view, got, got == 6);
}

static PyObject *trig_combo(PyObject *self, PyObject *args) {
    (void)self;
    long kk, n, a, d;
    PyObject *obj[7];
    if (!PyArg_ParseTuple(args, "llllOOOOOOO", &kk, &n, &a, &d, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4],
                          &obj[5], &obj[6]))
        return NULL;
    if (check_degree(d, kk * n * a, "K n a") < 0) return NULL;
    const Py_ssize_t c = d + 1;
    const Spec specs[7] = {{"basis", 0, 0, 3, {n, 3, a}}, {"cos_c", 0, 0, 3, {c, kk, n}}, {"cos_r", 0, 0, 2, {kk, n}},
                           {"sin_c", 0, 0, 3, {c, kk, n}}, {"sin_r", 0, 0, 2, {kk, n}},
                           {"out_c", 0, 1, 4, {c, kk, n, a}}, {"out_r", 0, 1, 3, {kk, n, a}}};
    Py_buffer view[7];
    const int got = take_all(obj, view, specs, 7);
    if (got == 7) {
        const double *basis = view[0].buf, *cc = view[1].buf, *cr = view[2].buf, *sc = view[3].buf, *sr = view[4].buf;
        double *oc = view[5].buf, *orr = view[6].buf;
        const long m = kk * n;
        Py_BEGIN_ALLOW_THREADS
        for (long i = 0; i < m; i++)
            trig_entry((int)d, (int)a, basis + (i % n) * 3 * a, cc + i, cr[i], sc + i, sr[i], m, oc + i * a,
                       orr + i * a, m * a);
        Py_END_ALLOW_THREADS
    }
    return release_all(view, got, got == 7);
}

static PyObject *ranges(PyObject *self, PyObject *args) {
    (void)self;
    long m, d;
    PyObject *obj[5];
    if (!PyArg_ParseTuple(args, "llOOOOO", &m, &d, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4])) return NULL;
    if (check_degree(d, m, "M") < 0) return NULL;
    const Spec specs[5] = {{"c", 0, 0, 2, {d + 1, m}}, {"r", 0, 0, 1, {m}}, {"lo", 0, 1, 1, {m}},
                           {"hi", 0, 1, 1, {m}}, {"pad", 0, 1, 1, {m}}};
    Py_buffer view[5];
    const int got = take_all(obj, view, specs, 5);
    if (got == 5) {
        const double *c = view[0].buf, *r = view[1].buf;
        double *lo = view[2].buf, *hi = view[3].buf, *pad = view[4].buf;
        Py_BEGIN_ALLOW_THREADS
        for (long i = 0; i < m; i++) range_entry((int)d, c + i, m, r[i], lo + i, hi + i, pad + i);
        Py_END_ALLOW_THREADS
    }
    return release_all(view, got, got == 5);
}

static PyObject *reciprocal(PyObject *self, PyObject *args) {
    (void)self;
    long m, d;
    PyObject *obj[4];
    if (!PyArg_ParseTuple(args, "llOOOO", &m, &d, &obj[0], &obj[1], &obj[2], &obj[3])) return NULL;
    if (check_degree(d, m, "M") < 0) return NULL;
    const Spec specs[4] = {{"c", 0, 0, 2, {d + 1, m}}, {"r", 0, 0, 1, {m}}, {"out_c", 0, 1, 2, {d + 1, m}},
                           {"out_r", 0, 1, 1, {m}}};
    Py_buffer view[4];
    const int got = take_all(obj, view, specs, 4);
    if (got == 4) {
        const double *c = view[0].buf, *r = view[1].buf;
        double *oc = view[2].buf, *orr = view[3].buf;
        Py_BEGIN_ALLOW_THREADS
        for (long i = 0; i < m; i++) reciprocal_entry((int)d, c + i, m, r[i], oc + i, m, orr + i);
        Py_END_ALLOW_THREADS
    }
    return release_all(view, got, got == 4);
}

static PyMethodDef methods[] = {
    {"inverse_dynamics", inverse_dynamics, METH_VARARGS,
     "inverse_dynamics(n, K, D, parent, order, maps, root_inertia, root_acceleration, damping, reflected_inertia, "
     "xform_c, xform_r, qd_c, qd_r, qdd_c, qdd_r, tau_c, tau_r, root_c, root_r): the Newton-Euler pass on Taylor "
     "models of drakevia.certify.dynamics.inverse_dynamics into tau (c, r) and the root wrench (c, r)."},
    {"world_points", world_points, METH_VARARGS,
     "world_points(n, K, P, D, parent, order, offset, nodes, local, rel_c, rel_r, out_c, out_r): the points' "
     "models of drakevia.certify.dynamics.world_points into out (c (D+1, K, P, 3), r (K, P, 3))."},
    {"inverse_dynamics_trig", inverse_dynamics_trig, METH_VARARGS,
     "inverse_dynamics_trig(n, K, D, parent, order, maps, root_inertia, root_acceleration, damping, "
     "reflected_inertia, basis (n, 3, 36), cos_c, cos_r, sin_c, sin_r, qd_c, qd_r, qdd_c, qdd_r, tau_c, tau_r, "
     "root_c, root_r): inverse_dynamics with each transform trig_combo(cos, sin, basis), made in the pass."},
    {"world_points_trig", world_points_trig, METH_VARARGS,
     "world_points_trig(n, K, P, D, parent, order, offset, nodes, local, basis (n, 3, 9), cos_c, cos_r, sin_c, "
     "sin_r, out_c, out_r): world_points with each rotation trig_combo(cos, sin, basis), made in the pass."},
    {"joint_models", joint_models, METH_VARARGS,
     "joint_models(K, n, S, D, seg_coef, breaks, t_lo, t_hi, q_c, q_r, qd_c, qd_r, qdd_c, qdd_r): the joints' "
     "models of drakevia.certify.enclosure.joint_models."},
    {"cos_sin", cos_sin, METH_VARARGS,
     "cos_sin(M, D, q_c, q_r, cos_c, cos_r, sin_c, sin_r): taylor.TM.cos_sin of M entries."},
    {"trig_combo", trig_combo, METH_VARARGS,
     "trig_combo(K, n, A, D, basis (n, 3, A), cos_c, cos_r, sin_c, sin_r, out_c (D+1, K, n, A), out_r (K, n, A)): "
     "drakevia.certify.dynamics.trig_combo."},
    {"ranges", ranges, METH_VARARGS, "ranges(M, D, c, r, lo, hi, pad): taylor.TM.ranges of M entries."},
    {"reciprocal", reciprocal, METH_VARARGS, "reciprocal(M, D, c, r, out_c, out_r): taylor.TM.reciprocal of M entries."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_taylor_ne",
                                    "Compiled Newton-Euler pass on Taylor models (see taylor_compiled).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__taylor_ne(void) {
    ROUND = N_MAX * U / (1 - N_MAX * U);
    UP = 1.0 + ROUND;
    PyObject *m = PyModule_Create(&module);
    if (m && (PyModule_AddObject(m, "ROUND", PyFloat_FromDouble(ROUND)) < 0
              || PyModule_AddIntConstant(m, "MAX_DEGREE", DMAX) < 0)) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
