/* The entry points of the passes of drakevia.certify._taylor_ne (see _taylor_ne.h): inverse_dynamics,
 * world_points and their _trig forms, which check their buffers and run the pass with the GIL released. */
#include "_taylor_ne.h"

#include <stdlib.h>
#include <string.h>

#define NBUF 20  /* with the trig form's five buffers in place of the transforms' two */

/* inverse_dynamics (trig 0: the transforms xform_c, xform_r given) and inverse_dynamics_trig (trig 1: basis,
 * cos_c, cos_r, sin_c, sin_r in their place; trig_combo of the motion basis made inside the pass). */
static PyObject *dynamics_call(PyObject *args, int trig) {
    const int nbuf = trig ? NBUF : NBUF - 3;
    long ints[3];
    PyObject *obj[NBUF];
    if (tm_parse_args(args, trig ? "inverse_dynamics_trig" : "inverse_dynamics", 3, ints, nbuf, obj) < 0) return NULL;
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
    const int got = tm_take_all(obj, view, specs, nbuf);
    int ok = 0;
    if (got == nbuf && tm_check_tree(n, view[0].buf, view[1].buf) == 0) {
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
                tm_forward(&p, k, work);
                tm_backward(&p, k, work);
            }
            Py_END_ALLOW_THREADS
            ok = 1;
        }
        free(work);
    }
    return tm_release_all(view, got, ok);
}

PyObject *tm_py_inverse_dynamics(PyObject *self, PyObject *args) {
    (void)self;
    return dynamics_call(args, 0);
}

PyObject *tm_py_inverse_dynamics_trig(PyObject *self, PyObject *args) {
    (void)self;
    return dynamics_call(args, 1);
}

#define NPBUF 12  /* with the trig form's five buffers in place of the rotations' two */

/* world_points (trig 0: rel_c, rel_r given) and world_points_trig (trig 1: basis, cos_c, cos_r, sin_c, sin_r in
 * their place; trig_combo of the rotation basis made inside the pass). */
static PyObject *points_call(PyObject *args, int trig) {
    const int nbuf = trig ? NPBUF : NPBUF - 3, mid = trig ? 5 : 2;
    long ints[4];
    PyObject *obj[NPBUF];
    if (tm_parse_args(args, trig ? "world_points_trig" : "world_points", 4, ints, nbuf, obj) < 0) return NULL;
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
    const int got = tm_take_all(obj, view, specs, nbuf);
    int ok = 0;
    char *needed = NULL;
    double *work = NULL;
    if (got == nbuf && tm_check_tree(n, view[0].buf, view[1].buf) == 0) {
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
            for (long k = 0; k < kk; k++) tm_points_interval(&p, k, work);
            Py_END_ALLOW_THREADS
        }
    }
    free(needed), free(work);
    return tm_release_all(view, got, ok);
}

PyObject *tm_py_world_points(PyObject *self, PyObject *args) {
    (void)self;
    return points_call(args, 0);
}

PyObject *tm_py_world_points_trig(PyObject *self, PyObject *args) {
    (void)self;
    return points_call(args, 1);
}
