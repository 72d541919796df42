/* Compiled Newton-Euler pass of BatchDynamics with forward tangents (drakevia.model.rnea_compiled).
 *
 * The same algorithm as drakevia/model/rnea_tangents.py, one sample at a time in plain C: Featherstone's
 * recursive Newton-Euler in body coordinates on the tree rooted at the support sole, spatial vectors
 * [angular; linear], every joint revolute about its frame's z axis, gravity as an upward acceleration
 * of the root. Tangents are forward mode: slot 0 is the value, slots 1 + S pos[j] + s the derivative
 * along direction s of joint j (pos: depth-first preorder). A body's motion carries only its
 * ancestors' slots and its force also its subtree's, and only those are computed (the numpy pass
 * keeps every preorder predecessor's slot, most of them zero). The outputs have the numpy pass's
 * layout: torques (K, n, W) and the root's force (K, 6, W), W = 1 + S n, untouched slots zero.
 *
 * X_j(q) comes from the basis (n, [cos, sin, 1], 6, 6) of BatchDynamics._frames. Inputs are C-contiguous float64 / int64 buffers checked by size here; drakevia.model.rnea_compiled
 * builds them. The GIL is released during the pass.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    long n, kk, s, w;                /* joints, samples, directions per joint, slots */
    const int64_t *parent, *order, *pos, *size;
    const double *inertia, *root_inertia, *a_root, *damping, *reflected;
    const double *xbasis, *qb, *vb, *ab, *wq, *wv, *wvd;
    double *tau, *root;
} Pass;

/* y = X v and y = X^T f for a row-major 6x6 X. */
static inline void mul6(const double *x, const double *v, double *y) {
    for (int r = 0; r < 6; r++) {
        const double *row = x + 6 * r;
        y[r] = row[0] * v[0] + row[1] * v[1] + row[2] * v[2] + row[3] * v[3] + row[4] * v[4] + row[5] * v[5];
    }
}

static inline void mul6t_add(const double *x, const double *f, double *y) {
    for (int c = 0; c < 6; c++)
        y[c] += x[c] * f[0] + x[6 + c] * f[1] + x[12 + c] * f[2] + x[18 + c] * f[3] + x[24 + c] * f[4]
                + x[30 + c] * f[5];
}

static inline void cross3(const double *a, const double *b, double *out) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* out = v x* h = [w x n + u x f; w x f] for v = [w; u], h = [n; f]. */
static inline void cross_force(const double *v, const double *h, double *out) {
    double t[3];
    cross3(v, h, out);
    cross3(v + 3, h + 3, t);
    out[0] += t[0], out[1] += t[1], out[2] += t[2];
    cross3(v, h + 3, out + 3);
}

/* The motion slot m = [v; a] (12) of body j from its parent's slot mp: v = X v_p, a = X a_p + qd (X v_p) x e_z. */
static inline void step(const double *x, double qd, const double *mp, double *m) {
    mul6(x, mp, m);
    mul6(x, mp + 6, m + 6);
    m[6] += qd * m[1], m[7] -= qd * m[0], m[9] += qd * m[4], m[10] -= qd * m[3];
}

/* Force slot f = I a + v0 x* (I v) + v x* h0 (h0 = I v0): the linearisation of I a + v x* I v at v0. */
static inline void force_slot(const double *inertia, const double *v0, const double *h0, const double *m,
                              double *f) {
    double iv[6], c1[6], c2[6];
    mul6(inertia, m + 6, f);
    mul6(inertia, m, iv);
    cross_force(v0, iv, c1);
    cross_force(m, h0, c2);
    for (int r = 0; r < 6; r++) f[r] += c1[r] + c2[r];
}

/* X_j(q) = cos q Xc + sin q Xs + X1 and dX_j/dq for every joint at sample k, into xs, dxs (n, 36). */
static void transforms(const Pass *p, long k, double *xs, double *dxs) {
    for (long j = 0; j < p->n; j++) {
        const double q = p->qb[k * p->n + j], c = cos(q), sn = sin(q), *b = p->xbasis + j * 108;
        for (int e = 0; e < 36; e++) {
            xs[j * 36 + e] = c * b[e] + sn * b[36 + e] + b[72 + e];
            if (p->s) dxs[j * 36 + e] = c * b[36 + e] - sn * b[e];
        }
    }
}

static void run_sample(const Pass *p, long k, double *motion, double *force, long *anc, long *nanc,
                       const double *xs, const double *dxs) {
    const long n = p->n, s = p->s, w = p->w;
    const double *vb = p->vb + k * n, *ab = p->ab + k * n;
    double *tau = p->tau + k * n * w, *root = p->root + k * 6 * w;
    memset(tau, 0, sizeof(double) * n * w);
    double *froot = force + n * w * 6;
    memset(froot, 0, sizeof(double) * w * 6);
    mul6(p->root_inertia, p->a_root, froot);  /* the root body's own weight (a_root: gravity upward) */
    double root_motion[12] = {0};  /* [v; a] of the root: at rest, accelerating upward by g */
    memcpy(root_motion + 6, p->a_root, sizeof(double) * 6);
    for (long i = 0; i < n; i++) {
        const long j = p->order[i], par = p->parent[j], sj = 1 + s * p->pos[j];
        const double *x = xs + j * 36, *in = p->inertia + j * 36;
        double *mj = motion + j * w * 12, *fj = force + j * w * 6;
        const double qd = vb[j];
        double h0[6];
        /* slot 0 and the ancestors' slots from the parent's (the root: at rest, a_root, no slots) */
        const double *mp = par < 0 ? root_motion : motion + par * w * 12;
        const long na = par < 0 ? 0 : nanc[par], *pa = anc + (par < 0 ? 0 : par) * n;
        step(x, qd, mp, mj);
        for (long a = 0; a < na; a++) {
            const long base = 1 + s * p->pos[pa[a]];
            for (long d = 0; d < s; d++) step(x, qd, mp + (base + d) * 12, mj + (base + d) * 12);
        }
        mj[2] += qd;
        mj[8] += ab[j];
        if (s > 0) {  /* joint j's own directions */
            double dm[12];
            step(dxs + j * 36, qd, mp, dm);  /* dX v_p, dX a_p + qd (dX v_p) x e_z */
            const double pv[2] = {mj[1], -mj[0]}, pv2[2] = {mj[4], -mj[3]};  /* (X v_p) x e_z = v_j x e_z */
            for (long d = 0; d < s; d++) {
                const double gq = p->wq[k * s + d], gv = p->wv[k * s + d], ga = p->wvd[k * s + d];
                double *md = mj + (sj + d) * 12;
                for (int r = 0; r < 12; r++) md[r] = dm[r] * gq;
                md[2] += gv;
                md[6] += pv[0] * gv, md[7] += pv[1] * gv, md[9] += pv2[0] * gv, md[10] += pv2[1] * gv;
                md[8] += ga;
            }
        }
        /* ancestors of j (for its children) */
        memcpy(anc + j * n, pa, sizeof(long) * (size_t)na);
        nanc[j] = na;
        anc[j * n + nanc[j]++] = j;
        /* force: value, then the ancestors' slots (own included); the subtree's start at zero */
        mul6(in, mj, h0);
        double ia[6], c[6];
        mul6(in, mj + 6, ia);
        cross_force(mj, h0, c);
        for (int r = 0; r < 6; r++) fj[r] = ia[r] + c[r];
        for (long a = 0; a < nanc[j]; a++) {
            const long base = 1 + s * p->pos[anc[j * n + a]];
            for (long d = 0; d < s; d++) force_slot(in, mj, h0, mj + (base + d) * 12, fj + (base + d) * 6);
        }
        if (s > 0 && p->size[j] > 1)
            memset(fj + (sj + s) * 6, 0, sizeof(double) * 6 * s * (p->size[j] - 1));
    }
    for (long i = n - 1; i >= 0; i--) {  /* forces to the root, torques */
        const long j = p->order[i], par = p->parent[j], sj = 1 + s * p->pos[j];
        const double *x = xs + j * 36, *fj = force + j * w * 6;
        double *fp = par < 0 ? froot : force + par * w * 6, *tj = tau + j * w;
        tj[0] = fj[2] + p->damping[j] * vb[j] + p->reflected[j] * ab[j];
        mul6t_add(x, fj, fp);
        for (long a = 0; a < nanc[j]; a++) {  /* ancestors' slots */
            const long base = 1 + s * p->pos[anc[j * n + a]];
            for (long d = 0; d < s; d++) {
                tj[base + d] = fj[(base + d) * 6 + 2];
                mul6t_add(x, fj + (base + d) * 6, fp + (base + d) * 6);
            }
        }
        for (long e = sj + s; e < sj + s * p->size[j]; e++) {  /* the subtree's slots below j */
            tj[e] = fj[e * 6 + 2];
            mul6t_add(x, fj + e * 6, fp + e * 6);
        }
        if (s > 0) {  /* dX^T f along q_j; damping and rotor inertia along v_j, vd_j */
            const double *dx = dxs + j * 36;
            double g[6] = {0};
            mul6t_add(dx, fj, g);
            for (long d = 0; d < s; d++) {
                const double gq = p->wq[k * s + d];
                for (int r = 0; r < 6; r++) fp[(sj + d) * 6 + r] += g[r] * gq;
                tj[sj + d] += p->damping[j] * p->wv[k * s + d] + p->reflected[j] * p->wvd[k * s + d];
            }
        }
    }
    for (long e = 0; e < w; e++)
        for (int r = 0; r < 6; r++) root[r * w + e] = froot[e * 6 + r];
}

/* A C-contiguous buffer of exactly ``items`` items of ``itemsize`` bytes (writable when asked), or -1 with
 * a ValueError naming ``name``; _frame.c uses it too. */
int drakevia_rnea_take(PyObject *obj, Py_buffer *view, Py_ssize_t items, Py_ssize_t itemsize, int writable,
                       const char *name) {
    if (PyObject_GetBuffer(obj, view, (writable ? PyBUF_WRITABLE : 0) | PyBUF_C_CONTIGUOUS) < 0) return -1;
    if (view->len != items * itemsize || view->itemsize != itemsize) {
        PyErr_Format(PyExc_ValueError, "%s: %zd bytes, expected %zd", name, view->len, items * itemsize);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

static PyObject *newton_euler(PyObject *self, PyObject *args) {
    (void)self;
    long n, kk, s;
    PyObject *obj[18];
    if (!PyArg_ParseTuple(args, "lllOOOOOOOOOOOOOOOOOO", &n, &kk, &s, &obj[0], &obj[1], &obj[2], &obj[3],
                          &obj[4], &obj[5], &obj[6], &obj[7], &obj[8], &obj[9], &obj[10], &obj[11], &obj[12],
                          &obj[13], &obj[14], &obj[15], &obj[16], &obj[17]))
        return NULL;
    if (n < 1 || kk < 1 || s < 0) {
        PyErr_Format(PyExc_ValueError, "n = %ld, K = %ld, S = %ld: expected n, K >= 1, S >= 0", n, kk, s);
        return NULL;
    }
    const long w = 1 + s * n;
    const Py_ssize_t sizes[18] = {n, n, n, n, n * 36, 36, 6, n, n, n * 108, kk * n,
                                  kk * n, kk * n, kk * s, kk * s, kk * s, kk * n * w, kk * 6 * w};
    static const char *names[18] = {"parent", "order", "pos", "size", "inertia", "root_inertia", "a_root",
                                    "damping", "reflected", "xbasis", "q", "vb", "ab", "wq", "wv", "wvd", "tau",
                                    "root"};
    Py_buffer view[18];
    int got = 0;
    for (; got < 18; got++)  /* int64 and float64 alike: 8 bytes an item */
        if (drakevia_rnea_take(obj[got], &view[got], sizes[got], 8, got >= 16, names[got]) < 0) break;
    PyObject *result = NULL;
    if (got == 18) {
        Pass p = {n, kk, s, w, view[0].buf, view[1].buf, view[2].buf, view[3].buf, view[4].buf, view[5].buf,
                  view[6].buf, view[7].buf, view[8].buf, view[9].buf, view[10].buf, view[11].buf, view[12].buf,
                  view[13].buf, view[14].buf, view[15].buf, view[16].buf, view[17].buf};
        double *motion = malloc(sizeof(double) * (size_t)(n * w * 12));
        double *force = malloc(sizeof(double) * (size_t)((n + 1) * w * 6));
        long *anc = malloc(sizeof(long) * (size_t)(n * n)), *nanc = malloc(sizeof(long) * (size_t)n);
        double *xs = malloc(sizeof(double) * (size_t)(n * 72)), *dxs = xs + n * 36;
        if (!motion || !force || !anc || !nanc || !xs) {
            PyErr_NoMemory();
        } else {
            Py_BEGIN_ALLOW_THREADS
            for (long k = 0; k < kk; k++) {
                transforms(&p, k, xs, dxs);
                run_sample(&p, k, motion, force, anc, nanc, xs, dxs);
            }
            Py_END_ALLOW_THREADS
            result = Py_None;
            Py_INCREF(result);
        }
        free(motion), free(force), free(anc), free(nanc), free(xs);
    }
    for (int i = 0; i < got; i++) PyBuffer_Release(&view[i]);
    return result;
}

/* World positions (K, P, 3) of points fixed on tree bodies and, when jac is not empty, their
 * q-derivatives (K, 3P, n): d p / d q_j = z_j x (p - o_j) for the joints j between the root and the
 * point's body (z_j, o_j: joint j's world axis and origin). trig (n, K, 3) holds [cos q, sin q, 1] per joint
 * and sample; rel_j(q) = cos q Rc + sin q Rs + R1 is
 * body j's axes in its parent's, offset_j its origin there; node -1 is the root (the world). */
static PyObject *world_points(PyObject *self, PyObject *args) {
    (void)self;
    long n, kk, np_;
    PyObject *obj[9];
    if (!PyArg_ParseTuple(args, "lllOOOOOOOOO", &n, &kk, &np_, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4],
                          &obj[5], &obj[6], &obj[7], &obj[8]))
        return NULL;
    if (n < 1 || kk < 1 || np_ < 0) {
        PyErr_Format(PyExc_ValueError, "n = %ld, K = %ld, P = %ld: expected n, K >= 1, P >= 0", n, kk, np_);
        return NULL;
    }
    Py_buffer view[9];
    static const char *names[9] = {"parent", "order", "rbasis", "offset", "nodes", "local", "trig", "world", "jac"};
    const Py_ssize_t sizes[9] = {n, n, n * 27, n * 3, np_, np_ * 3, n * kk * 3, kk * np_ * 3, kk * np_ * 3 * n};
    int got = 0;
    for (; got < 9; got++) {
        if (got == 8 && PyObject_Length(obj[8]) == 0) break;  /* no Jacobian asked */
        if (drakevia_rnea_take(obj[got], &view[got], sizes[got], 8, got >= 7, names[got]) < 0) break;
    }
    const int with_jac = got == 9, ok = with_jac || (got == 8 && !PyErr_Occurred());
    PyObject *result = NULL;
    if (ok) {
        const int64_t *parent = view[0].buf, *order = view[1].buf, *nodes = view[4].buf;
        const double *rb = view[2].buf, *off = view[3].buf, *local = view[5].buf, *trig = view[6].buf;
        double *world = view[7].buf, *jac = with_jac ? view[8].buf : NULL;
        double *rot = malloc(sizeof(double) * (size_t)((n + 1) * 12)), *org = rot + (n + 1) * 9;
        if (!rot) {
            PyErr_NoMemory();
        } else {
            Py_BEGIN_ALLOW_THREADS
            for (long k = 0; k < kk; k++) {
                double *r_root = rot + n * 9, *o_root = org + n * 3;
                for (int e = 0; e < 9; e++) r_root[e] = e % 4 == 0;
                o_root[0] = o_root[1] = o_root[2] = 0.0;
                for (long i = 0; i < n; i++) {
                    const long j = order[i], par = parent[j] < 0 ? n : parent[j];
                    const double c = trig[(j * kk + k) * 3], sn = trig[(j * kk + k) * 3 + 1], *b = rb + j * 27;
                    const double *rp = rot + par * 9, *op = org + par * 3;
                    double rel[9], *rj = rot + j * 9, *oj = org + j * 3;
                    for (int e = 0; e < 9; e++) rel[e] = c * b[e] + sn * b[9 + e] + b[18 + e];
                    for (int r = 0; r < 3; r++) {
                        oj[r] = op[r] + rp[3 * r] * off[3 * j] + rp[3 * r + 1] * off[3 * j + 1]
                                + rp[3 * r + 2] * off[3 * j + 2];
                        for (int cc = 0; cc < 3; cc++)
                            rj[3 * r + cc] = rp[3 * r] * rel[cc] + rp[3 * r + 1] * rel[3 + cc]
                                             + rp[3 * r + 2] * rel[6 + cc];
                    }
                }
                if (with_jac) memset(jac + k * np_ * 3 * n, 0, sizeof(double) * (size_t)(np_ * 3 * n));
                for (long i = 0; i < np_; i++) {
                    const long b = nodes[i] < 0 ? n : nodes[i];
                    const double *rbd = rot + b * 9, *ob = org + b * 3, *l = local + 3 * i;
                    double *pt = world + (k * np_ + i) * 3;
                    for (int r = 0; r < 3; r++)
                        pt[r] = ob[r] + rbd[3 * r] * l[0] + rbd[3 * r + 1] * l[1] + rbd[3 * r + 2] * l[2];
                    if (!with_jac) continue;
                    double *rows = jac + (k * np_ + i) * 3 * n;
                    for (long j = nodes[i]; j >= 0; j = parent[j]) {
                        const double *z = rot + j * 9, *o = org + j * 3;  /* z: column 2 of rot_j */
                        const double d0 = pt[0] - o[0], d1 = pt[1] - o[1], d2 = pt[2] - o[2];
                        rows[j] = z[5] * d2 - z[8] * d1;
                        rows[n + j] = z[8] * d0 - z[2] * d2;
                        rows[2 * n + j] = z[2] * d1 - z[5] * d0;
                    }
                }
            }
            Py_END_ALLOW_THREADS
            result = Py_None;
            Py_INCREF(result);
        }
        free(rot);
    }
    for (int i = 0; i < got; i++) PyBuffer_Release(&view[i]);
    return result;
}

PyObject *drakevia_frame_motion(PyObject *self, PyObject *args);  /* _frame.c */

static PyMethodDef methods[] = {
    {"newton_euler", newton_euler, METH_VARARGS,
     "newton_euler(n, K, S, parent, order, pos, size, inertia, root_inertia, a_root, damping, reflected, "
     "xbasis, q, vb, ab, wq, wv, wvd, tau, root): the tangent Newton-Euler pass into tau (K, n, W) and "
     "root (K, 6, W)."},
    {"world_points", world_points, METH_VARARGS,
     "world_points(n, K, P, parent, order, rbasis, offset, nodes, local, trig, world, jac): world positions "
     "(K, P, 3) and, when jac is not empty, their q-derivatives (K, 3P, n)."},
    {"frame_motion", drakevia_frame_motion, METH_VARARGS,
     "frame_motion(n, m, chain, rbasis, offset, q, qd, r_local, p_local, pose, d_pos, d_rot, d_wq, d_wv, d_vq): "
     "a frame's pose, velocity and their derivatives (see _frame.c)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_rnea",
                                    "Compiled Newton-Euler pass with forward tangents (see rnea_compiled).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__rnea(void) { return PyModule_Create(&module); }
