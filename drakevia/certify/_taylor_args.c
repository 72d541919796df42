/* The entry points' arguments of drakevia.certify._taylor_ne (see _taylor_ne.h): positional arguments, buffers
 * checked against their contract (Spec), the tree's order and the degree. Each failure sets a TypeError or
 * ValueError naming the argument. */
#include "_taylor_ne.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
int tm_check_tree(long n, const int64_t *parent, const int64_t *order) {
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
int tm_take_all(PyObject *const *obj, Py_buffer *view, const Spec *specs, int count) {
    int got = 0;
    for (; got < count; got++)
        if (take(obj[got], &view[got], &specs[got]) < 0) break;
    return got;
}

/* Release the got buffers taken; None when ok, else NULL (the error set). */
PyObject *tm_release_all(Py_buffer *view, int got, int ok) {
    for (int i = 0; i < got; i++) PyBuffer_Release(&view[i]);
    if (!ok) return NULL;
    Py_RETURN_NONE;
}

/* The positional arguments: nint C longs, then nobj objects (borrowed). */
int tm_parse_args(PyObject *args, const char *name, int nint, long *ints, int nobj, PyObject **obj) {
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

/* A front entry point's degree d (0 .. DMAX) and entry count m (0 .. INT32_MAX / NC; what: its name). */
int tm_check_degree(long d, long m, const char *what) {
    if (d < 0 || d > DMAX || m < 0 || m > INT32_MAX / NC) {
        PyErr_Format(PyExc_ValueError, "%s = %ld, D = %ld: expected %s >= 0 and 0 <= D <= %d", what, m, d, what, DMAX);
        return -1;
    }
    return 0;
}
