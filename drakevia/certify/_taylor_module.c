/* The module drakevia.certify._taylor_ne (see _taylor_ne.h): the rounding constants, the method table and
 * PyInit__taylor_ne. */
#include "_taylor_ne.h"

double ROUND, UP;  /* set at import as taylor.py: gamma(N_MAX) and 1 + gamma(N_MAX) */

static PyMethodDef methods[] = {
    {"inverse_dynamics", tm_py_inverse_dynamics, METH_VARARGS,
     "inverse_dynamics(n, K, D, parent, order, maps, root_inertia, root_acceleration, damping, reflected_inertia, "
     "xform_c, xform_r, qd_c, qd_r, qdd_c, qdd_r, tau_c, tau_r, root_c, root_r): the Newton-Euler pass on Taylor "
     "models of drakevia.certify.dynamics.inverse_dynamics into tau (c, r) and the root wrench (c, r)."},
    {"world_points", tm_py_world_points, METH_VARARGS,
     "world_points(n, K, P, D, parent, order, offset, nodes, local, rel_c, rel_r, out_c, out_r): the points' "
     "models of drakevia.certify.dynamics.world_points into out (c (D+1, K, P, 3), r (K, P, 3))."},
    {"inverse_dynamics_trig", tm_py_inverse_dynamics_trig, METH_VARARGS,
     "inverse_dynamics_trig(n, K, D, parent, order, maps, root_inertia, root_acceleration, damping, "
     "reflected_inertia, basis (n, 3, 36), cos_c, cos_r, sin_c, sin_r, qd_c, qd_r, qdd_c, qdd_r, tau_c, tau_r, "
     "root_c, root_r): inverse_dynamics with each transform trig_combo(cos, sin, basis), made in the pass."},
    {"world_points_trig", tm_py_world_points_trig, METH_VARARGS,
     "world_points_trig(n, K, P, D, parent, order, offset, nodes, local, basis (n, 3, 9), cos_c, cos_r, sin_c, "
     "sin_r, out_c, out_r): world_points with each rotation trig_combo(cos, sin, basis), made in the pass."},
    {"joint_models", tm_py_joint_models, METH_VARARGS,
     "joint_models(K, n, S, D, seg_coef, breaks, t_lo, t_hi, q_c, q_r, qd_c, qd_r, qdd_c, qdd_r): the joints' "
     "models of drakevia.certify.enclosure.joint_models."},
    {"cos_sin", tm_py_cos_sin, METH_VARARGS,
     "cos_sin(M, D, q_c, q_r, cos_c, cos_r, sin_c, sin_r): taylor.TM.cos_sin of M entries."},
    {"trig_combo", tm_py_trig_combo, METH_VARARGS,
     "trig_combo(K, n, A, D, basis (n, 3, A), cos_c, cos_r, sin_c, sin_r, out_c (D+1, K, n, A), out_r (K, n, A)): "
     "drakevia.certify.dynamics.trig_combo."},
    {"ranges", tm_py_ranges, METH_VARARGS, "ranges(M, D, c, r, lo, hi, pad): taylor.TM.ranges of M entries."},
    {"reciprocal", tm_py_reciprocal, METH_VARARGS,
     "reciprocal(M, D, c, r, out_c, out_r): taylor.TM.reciprocal of M entries."},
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
