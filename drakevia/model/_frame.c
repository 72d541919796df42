/* A frame's pose and velocity with their first derivatives, compiled (drakevia.model.frame_kinematics).
 *
 * The same formulas as frame_kinematics.frame_motion (its module docstring) for the frame at (r_local,
 * p_local) on the body at the end of a chain of revolute joints from the root (each joint's parent the one
 * before it): the world axes a_j and origins o_j of the chain's joints, the frame's p and R, u_j = a_j x
 * (p - o_j), and the derivatives w.r.t. q and qd of p, R, w and v, written into zeroed (3, n) and (3, 3, n)
 * row-major outputs at the chain's columns. Part of the _rnea extension (its method table lists it); the
 * numpy function is the fallback and the reference the tests compare with.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define FRAME_MAX_CHAIN 64

static void cross(const double *a, const double *b, double *out) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* y = M x for a row-major 3x3 M. */
static void mat_vec(const double *m, const double *x, double *y) {
    for (int r = 0; r < 3; r++) y[r] = m[3 * r] * x[0] + m[3 * r + 1] * x[1] + m[3 * r + 2] * x[2];
}

/* C = A B for row-major 3x3 matrices. */
static void mat_mat(const double *a, const double *b, double *c) {
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++)
            c[3 * r + k] = a[3 * r] * b[k] + a[3 * r + 1] * b[3 + k] + a[3 * r + 2] * b[6 + k];
}

typedef struct {
    long n, m;
    const int64_t *chain;
    const double *rbasis, *offset, *q, *qd, *r_local, *p_local;
    double *pose, *d_pos, *d_rot, *d_wq, *d_wv, *d_vq;  /* pose: p (3), R (9), w (3), v (3) */
} Frame;

static void frame_pass(const Frame *f, double (*axes)[3], double (*u)[3]) {
    double rot[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, org[3] = {0, 0, 0}, orgs[FRAME_MAX_CHAIN][3];
    for (long i = 0; i < f->m; i++) {  /* the chain's world axes and origins */
        const long j = f->chain[i];
        const double c = cos(f->q[j]), s = sin(f->q[j]), *b = f->rbasis + j * 27;
        double rel[9], step[3], next[9];
        for (int e = 0; e < 9; e++) rel[e] = c * b[e] + s * b[9 + e] + b[18 + e];
        mat_vec(rot, f->offset + 3 * j, step);
        for (int r = 0; r < 3; r++) org[r] += step[r];
        mat_mat(rot, rel, next);
        memcpy(rot, next, sizeof rot);
        for (int r = 0; r < 3; r++) axes[i][r] = rot[3 * r + 2], orgs[i][r] = org[r];
    }
    double *p = f->pose, *big_r = f->pose + 3, lever[3];
    mat_vec(rot, f->p_local, p);
    for (int r = 0; r < 3; r++) p[r] += org[r];
    mat_mat(rot, f->r_local, big_r);
    for (long i = 0; i < f->m; i++) {
        for (int r = 0; r < 3; r++) lever[r] = p[r] - orgs[i][r];
        cross(axes[i], lever, u[i]);
    }
}

static void frame_derivatives(const Frame *f, double (*axes)[3], double (*u)[3]) {
    const long n = f->n, m = f->m;
    double below_w[3] = {0, 0, 0}, below_v[3] = {0, 0, 0}, upto_w[3] = {0, 0, 0}, t1[3], t2[3];
    double *w = f->pose + 12, *v = f->pose + 15;
    for (int r = 0; r < 3; r++) w[r] = v[r] = 0.0;
    for (long i = 0; i < m; i++) {  /* w, v and the running sums up to each joint */
        const double rate = f->qd[f->chain[i]];
        for (int r = 0; r < 3; r++) w[r] += axes[i][r] * rate, v[r] += u[i][r] * rate;
    }
    for (long i = m - 1; i >= 0; i--) {  /* the sums over the joints below joint i, from the tip */
        const long j = f->chain[i];
        cross(axes[i], below_w, t1);
        cross(axes[i], below_v, t2);
        for (int r = 0; r < 3; r++) {
            f->d_pos[r * n + j] = u[i][r];
            f->d_wv[r * n + j] = axes[i][r];
            f->d_wq[r * n + j] = t1[r];
            f->d_vq[r * n + j] = t2[r];
        }
        const double rate = f->qd[j];
        for (int r = 0; r < 3; r++) below_w[r] += axes[i][r] * rate, below_v[r] += u[i][r] * rate;
        for (int col = 0; col < 3; col++) {  /* dR/dq_j = [a_j]x R, column by column */
            const double rc[3] = {f->pose[3 + col], f->pose[6 + col], f->pose[9 + col]};
            cross(axes[i], rc, t1);
            for (int r = 0; r < 3; r++) f->d_rot[(r * 3 + col) * n + j] = t1[r];
        }
    }
    for (long i = 0; i < m; i++) {  /* + (sum of a qd up to joint i) x u_i */
        const long j = f->chain[i];
        const double rate = f->qd[j];
        for (int r = 0; r < 3; r++) upto_w[r] += axes[i][r] * rate;
        cross(upto_w, u[i], t1);
        for (int r = 0; r < 3; r++) f->d_vq[r * n + j] += t1[r];
    }
}

int drakevia_rnea_take(PyObject *obj, Py_buffer *view, Py_ssize_t items, Py_ssize_t itemsize, int writable,
                       const char *name);  /* _rnea.c */

/* frame_motion(n, m, chain, rbasis, offset, q, qd, r_local, p_local, pose, d_pos, d_rot, d_wq, d_wv, d_vq) */
PyObject *drakevia_frame_motion(PyObject *self, PyObject *args) {
    (void)self;
    long n, m;
    PyObject *obj[13];
    if (!PyArg_ParseTuple(args, "llOOOOOOOOOOOOO", &n, &m, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4],
                          &obj[5], &obj[6], &obj[7], &obj[8], &obj[9], &obj[10], &obj[11], &obj[12]))
        return NULL;
    if (n < 1 || m < 0 || m > n || m > FRAME_MAX_CHAIN) {
        PyErr_Format(PyExc_ValueError, "n = %ld, chain of %ld: expected n >= 1 and a chain of 0..min(n, %d)",
                     n, m, FRAME_MAX_CHAIN);
        return NULL;
    }
    static const char *names[13] = {"chain", "rbasis", "offset", "q", "qd", "r_local", "p_local", "pose",
                                    "d_pos", "d_rot", "d_wq", "d_wv", "d_vq"};
    const Py_ssize_t sizes[13] = {m, n * 27, n * 3, n, n, 9, 3, 18, 3 * n, 9 * n, 3 * n, 3 * n, 3 * n};
    Py_buffer view[13];
    int got = 0;
    for (; got < 13; got++)
        if (drakevia_rnea_take(obj[got], &view[got], sizes[got], 8, got >= 7, names[got]) < 0) break;
    PyObject *result = NULL;
    if (got == 13) {
        const int64_t *chain = view[0].buf;
        int ok = 1;
        for (long i = 0; i < m; i++) ok &= chain[i] >= 0 && chain[i] < n;
        if (!ok) {
            PyErr_SetString(PyExc_ValueError, "chain: a joint index outside 0..n-1");
        } else {
            Frame f = {n, m, chain, view[1].buf, view[2].buf, view[3].buf, view[4].buf, view[5].buf,
                       view[6].buf, view[7].buf, view[8].buf, view[9].buf, view[10].buf, view[11].buf,
                       view[12].buf};
            double axes[FRAME_MAX_CHAIN][3], u[FRAME_MAX_CHAIN][3];
            for (int i = 8; i < 13; i++) memset(view[i].buf, 0, (size_t)view[i].len);
            frame_pass(&f, axes, u);
            frame_derivatives(&f, axes, u);
            result = Py_None;
            Py_INCREF(result);
        }
    }
    for (int i = 0; i < got; i++) PyBuffer_Release(&view[i]);
    return result;
}
