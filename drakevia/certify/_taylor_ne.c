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

typedef struct {
    long n, kk;
    int d;
    const int64_t *parent, *order;
    const double *maps, *root_inertia, *a_root, *damping, *reflected;
    const double *xc, *xr, *qdc, *qdr, *qddc, *qddr;
    double *tauc, *taur, *rootc, *rootr;
} Pass;

/* Body j's transform at interval k into x (c, r, pmag: D+1 blocks of 36, 36, 36). */
static void load_x(const Pass *p, long k, long j, double *xc, double *xr, double *xpm) {
    for (int z = 0; z <= p->d; z++) memcpy(xc + z * 36, p->xc + ((z * p->kk + k) * p->n + j) * 36, sizeof(double) * 36);
    memcpy(xr, p->xr + (k * p->n + j) * 36, sizeof(double) * 36);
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

#define NBUF 17

static PyObject *inverse_dynamics(PyObject *self, PyObject *args) {
    (void)self;
    long n, kk, d;
    PyObject *obj[NBUF];
    if (!PyArg_ParseTuple(args, "lllOOOOOOOOOOOOOOOOO", &n, &kk, &d, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4],
                          &obj[5], &obj[6], &obj[7], &obj[8], &obj[9], &obj[10], &obj[11], &obj[12], &obj[13],
                          &obj[14], &obj[15], &obj[16]))
        return NULL;
    if (n < 1 || kk < 1 || d < 0 || d > DMAX || n * kk > INT32_MAX / NC) {
        PyErr_Format(PyExc_ValueError, "n = %ld, K = %ld, D = %ld: expected n, K >= 1 and 0 <= D <= %d", n, kk, d,
                     DMAX);
        return NULL;
    }
    const Py_ssize_t c = d + 1;
    const Spec specs[NBUF] = {
        {"parent", 1, 0, 1, {n}}, {"order", 1, 0, 1, {n}}, {"maps", 0, 0, 3, {n, 6, NY}},
        {"root_inertia", 0, 0, 2, {6, 6}}, {"root_acceleration", 0, 0, 1, {6}}, {"damping", 0, 0, 1, {n}},
        {"reflected_inertia", 0, 0, 1, {n}}, {"xform_c", 0, 0, 5, {c, kk, n, 6, 6}},
        {"xform_r", 0, 0, 4, {kk, n, 6, 6}}, {"qd_c", 0, 0, 3, {c, kk, n}}, {"qd_r", 0, 0, 2, {kk, n}},
        {"qdd_c", 0, 0, 3, {c, kk, n}}, {"qdd_r", 0, 0, 2, {kk, n}}, {"tau_c", 0, 1, 3, {c, kk, n}},
        {"tau_r", 0, 1, 2, {kk, n}}, {"root_c", 0, 1, 3, {c, kk, 6}}, {"root_r", 0, 1, 2, {kk, 6}}};
    Py_buffer view[NBUF];
    int got = 0;
    for (; got < NBUF; got++)
        if (take(obj[got], &view[got], &specs[got]) < 0) break;
    PyObject *result = NULL;
    if (got == NBUF && check_tree(n, view[0].buf, view[1].buf) == 0) {
        const Pass p = {n, kk, (int)d, view[0].buf, view[1].buf, view[2].buf, view[3].buf, view[4].buf,
                        view[5].buf, view[6].buf, view[7].buf, view[8].buf, view[9].buf, view[10].buf,
                        view[11].buf, view[12].buf, view[13].buf, view[14].buf, view[15].buf, view[16].buf};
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
            result = Py_None;
            Py_INCREF(result);
        }
        free(work);
    }
    for (int i = 0; i < got; i++) PyBuffer_Release(&view[i]);
    return result;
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
        for (int z = 0; z <= d; z++)
            memcpy(relc + z * 9, p->relc + ((z * p->kk + k) * p->n + j) * 9, sizeof(double) * 9);
        memcpy(relr, p->relr + (k * p->n + j) * 9, sizeof(double) * 9);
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

#define NPBUF 9

static PyObject *world_points(PyObject *self, PyObject *args) {
    (void)self;
    long n, kk, np_, d;
    PyObject *obj[NPBUF];
    if (!PyArg_ParseTuple(args, "llllOOOOOOOOO", &n, &kk, &np_, &d, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4],
                          &obj[5], &obj[6], &obj[7], &obj[8]))
        return NULL;
    if (n < 1 || kk < 1 || np_ < 0 || d < 0 || d > DMAX) {
        PyErr_Format(PyExc_ValueError, "n = %ld, K = %ld, P = %ld, D = %ld: expected n, K >= 1, P >= 0 and "
                     "0 <= D <= %d", n, kk, np_, d, DMAX);
        return NULL;
    }
    const Py_ssize_t c = d + 1;
    const Spec specs[NPBUF] = {
        {"parent", 1, 0, 1, {n}}, {"order", 1, 0, 1, {n}}, {"offset", 0, 0, 2, {n, 3}}, {"nodes", 1, 0, 1, {np_}},
        {"local", 0, 0, 2, {np_, 3}}, {"rel_c", 0, 0, 5, {c, kk, n, 3, 3}}, {"rel_r", 0, 0, 4, {kk, n, 3, 3}},
        {"out_c", 0, 1, 4, {c, kk, np_, 3}}, {"out_r", 0, 1, 3, {kk, np_, 3}}};
    Py_buffer view[NPBUF];
    int got = 0;
    for (; got < NPBUF; got++)
        if (take(obj[got], &view[got], &specs[got]) < 0) break;
    PyObject *result = NULL;
    char *needed = NULL;
    double *work = NULL;
    if (got == NPBUF && check_tree(n, view[0].buf, view[1].buf) == 0) {
        const int64_t *parent = view[0].buf, *nodes = view[3].buf;
        needed = calloc((size_t)n, 1);
        work = malloc(sizeof(double) * (size_t)(n * RSLOT));
        int ok = needed && work;
        for (long i = 0; ok && i < np_; i++) {
            if (nodes[i] < -1 || nodes[i] >= n) {
                PyErr_Format(PyExc_ValueError, "nodes: entry %ld is %lld, expected -1 (the root) .. n - 1 = %ld", i,
                             (long long)nodes[i], n - 1);
                ok = -1;
                break;
            }
            for (int64_t j = nodes[i]; j >= 0 && !needed[j]; j = parent[j]) needed[j] = 1;
        }
        if (!ok) {
            PyErr_NoMemory();
        } else if (ok == 1) {
            const Points p = {n, kk, np_, (int)d, parent, view[1].buf, nodes, view[2].buf, view[4].buf,
                              view[5].buf, view[6].buf, view[7].buf, view[8].buf, needed};
            Py_BEGIN_ALLOW_THREADS
            for (long k = 0; k < kk; k++) points_interval(&p, k, work);
            Py_END_ALLOW_THREADS
            result = Py_None;
            Py_INCREF(result);
        }
    }
    free(needed), free(work);
    for (int i = 0; i < got; i++) PyBuffer_Release(&view[i]);
    return result;
}

static PyMethodDef methods[] = {
    {"inverse_dynamics", inverse_dynamics, METH_VARARGS,
     "inverse_dynamics(n, K, D, parent, order, maps, root_inertia, root_acceleration, damping, reflected_inertia, "
     "xform_c, xform_r, qd_c, qd_r, qdd_c, qdd_r, tau_c, tau_r, root_c, root_r): the Newton-Euler pass on Taylor "
     "models of drakevia.certify.dynamics.inverse_dynamics into tau (c, r) and the root wrench (c, r)."},
    {"world_points", world_points, METH_VARARGS,
     "world_points(n, K, P, D, parent, order, offset, nodes, local, rel_c, rel_r, out_c, out_r): the points' "
     "models of drakevia.certify.dynamics.world_points into out (c (D+1, K, P, 3), r (K, P, 3))."},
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
