/* The entry points of the front of drakevia.certify._taylor_ne (see _taylor_ne.h): joint_models, cos_sin,
 * trig_combo, ranges and reciprocal, which check their buffers and run with the GIL released. */
#include "_taylor_ne.h"

PyObject *tm_py_joint_models(PyObject *self, PyObject *args) {
    (void)self;
    long kk, n, s, d;
    PyObject *obj[10];
    if (!PyArg_ParseTuple(args, "llllOOOOOOOOOO", &kk, &n, &s, &d, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4],
                          &obj[5], &obj[6], &obj[7], &obj[8], &obj[9]))
        return NULL;
    if (tm_check_degree(d, kk * n, "K n") < 0) return NULL;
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
    const int got = tm_take_all(obj, view, specs, 10);
    if (got == 10) {
        const double *coef = view[0].buf, *breaks = view[1].buf, *lo = view[2].buf, *hi = view[3].buf;
        Py_BEGIN_ALLOW_THREADS
        for (long k = 0; k < kk; k++) {
            double *const oc[3] = {(double *)view[4].buf + k * n, (double *)view[6].buf + k * n,
                                   (double *)view[8].buf + k * n};
            double *const orr[3] = {(double *)view[5].buf + k * n, (double *)view[7].buf + k * n,
                                    (double *)view[9].buf + k * n};
            tm_joint_interval(n, s, (int)d, coef, breaks, lo[k], hi[k], oc, orr, kk * n);
        }
        Py_END_ALLOW_THREADS
    }
    return tm_release_all(view, got, got == 10);
}

PyObject *tm_py_cos_sin(PyObject *self, PyObject *args) {
    (void)self;
    long m, d;
    PyObject *obj[6];
    if (!PyArg_ParseTuple(args, "llOOOOOO", &m, &d, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4], &obj[5]))
        return NULL;
    if (tm_check_degree(d, m, "M") < 0) return NULL;
    const Py_ssize_t c = d + 1;
    const Spec specs[6] = {{"q_c", 0, 0, 2, {c, m}}, {"q_r", 0, 0, 1, {m}}, {"cos_c", 0, 1, 2, {c, m}},
                           {"cos_r", 0, 1, 1, {m}}, {"sin_c", 0, 1, 2, {c, m}}, {"sin_r", 0, 1, 1, {m}}};
    Py_buffer view[6];
    const int got = tm_take_all(obj, view, specs, 6);
    if (got == 6) {
        const double *qc = view[0].buf, *qr = view[1].buf;
        double *cc = view[2].buf, *cr = view[3].buf, *sc = view[4].buf, *sr = view[5].buf;
        Py_BEGIN_ALLOW_THREADS
        for (long i = 0; i < m; i++) tm_cos_sin_entry((int)d, qc + i, m, qr[i], cc + i, cr + i, sc + i, sr + i, m);
        Py_END_ALLOW_THREADS
    }
    return tm_release_all(view, got, got == 6);
}

PyObject *tm_py_trig_combo(PyObject *self, PyObject *args) {
    (void)self;
    long kk, n, a, d;
    PyObject *obj[7];
    if (!PyArg_ParseTuple(args, "llllOOOOOOO", &kk, &n, &a, &d, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4],
                          &obj[5], &obj[6]))
        return NULL;
    if (tm_check_degree(d, kk * n * a, "K n a") < 0) return NULL;
    const Py_ssize_t c = d + 1;
    const Spec specs[7] = {{"basis", 0, 0, 3, {n, 3, a}}, {"cos_c", 0, 0, 3, {c, kk, n}}, {"cos_r", 0, 0, 2, {kk, n}},
                           {"sin_c", 0, 0, 3, {c, kk, n}}, {"sin_r", 0, 0, 2, {kk, n}},
                           {"out_c", 0, 1, 4, {c, kk, n, a}}, {"out_r", 0, 1, 3, {kk, n, a}}};
    Py_buffer view[7];
    const int got = tm_take_all(obj, view, specs, 7);
    if (got == 7) {
        const double *basis = view[0].buf, *cc = view[1].buf, *cr = view[2].buf, *sc = view[3].buf, *sr = view[4].buf;
        double *oc = view[5].buf, *orr = view[6].buf;
        const long m = kk * n;
        Py_BEGIN_ALLOW_THREADS
        for (long i = 0; i < m; i++)
            tm_trig_entry((int)d, (int)a, basis + (i % n) * 3 * a, cc + i, cr[i], sc + i, sr[i], m, oc + i * a,
                          orr + i * a, m * a);
        Py_END_ALLOW_THREADS
    }
    return tm_release_all(view, got, got == 7);
}

PyObject *tm_py_ranges(PyObject *self, PyObject *args) {
    (void)self;
    long m, d;
    PyObject *obj[5];
    if (!PyArg_ParseTuple(args, "llOOOOO", &m, &d, &obj[0], &obj[1], &obj[2], &obj[3], &obj[4])) return NULL;
    if (tm_check_degree(d, m, "M") < 0) return NULL;
    const Spec specs[5] = {{"c", 0, 0, 2, {d + 1, m}}, {"r", 0, 0, 1, {m}}, {"lo", 0, 1, 1, {m}},
                           {"hi", 0, 1, 1, {m}}, {"pad", 0, 1, 1, {m}}};
    Py_buffer view[5];
    const int got = tm_take_all(obj, view, specs, 5);
    if (got == 5) {
        const double *c = view[0].buf, *r = view[1].buf;
        double *lo = view[2].buf, *hi = view[3].buf, *pad = view[4].buf;
        Py_BEGIN_ALLOW_THREADS
        for (long i = 0; i < m; i++) tm_range_entry((int)d, c + i, m, r[i], lo + i, hi + i, pad + i);
        Py_END_ALLOW_THREADS
    }
    return tm_release_all(view, got, got == 5);
}

PyObject *tm_py_reciprocal(PyObject *self, PyObject *args) {
    (void)self;
    long m, d;
    PyObject *obj[4];
    if (!PyArg_ParseTuple(args, "llOOOO", &m, &d, &obj[0], &obj[1], &obj[2], &obj[3])) return NULL;
    if (tm_check_degree(d, m, "M") < 0) return NULL;
    const Spec specs[4] = {{"c", 0, 0, 2, {d + 1, m}}, {"r", 0, 0, 1, {m}}, {"out_c", 0, 1, 2, {d + 1, m}},
                           {"out_r", 0, 1, 1, {m}}};
    Py_buffer view[4];
    const int got = tm_take_all(obj, view, specs, 4);
    if (got == 4) {
        const double *c = view[0].buf, *r = view[1].buf;
        double *oc = view[2].buf, *orr = view[3].buf;
        Py_BEGIN_ALLOW_THREADS
        for (long i = 0; i < m; i++) tm_reciprocal_entry((int)d, c + i, m, r[i], oc + i, m, orr + i);
        Py_END_ALLOW_THREADS
    }
    return tm_release_all(view, got, got == 4);
}
