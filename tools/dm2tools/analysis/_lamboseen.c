/* dm2tools.analysis._lamboseen -- the residual and Jacobian of the vortex fit
 * (dm2tools.analysis.vortices._LambOseenFit) compiled, for MINPACK's Levenberg-Marquardt
 * driven by scipy.optimize.leastsq.
 *
 * Every number is computed with the same IEEE double operations, in the same order, as the
 * numpy code of _LambOseenFit.residual_numpy / jacobian_numpy (the reference; see the
 * comments at each line), compiled with -ffp-contract=off (no fused multiply-add) and without
 * any -ffast-math. exp and expm1 are the C library's; numpy's are the C library's where it
 * uses them and its own AVX-512 routines where the CPU has AVX-512, within 1 ulp of them. So
 * the two agree to round-off, within the tolerances tests/python/test_vortex_fit_compiled.py
 * derives from the measured differences (1e-13 relative for the residual and the Jacobian),
 * and bit for bit where numpy uses the C library's exp. The difference is speed: no
 * per-operation array overhead, and the residual and Jacobian are written into buffers given
 * once (see Fit below).
 *
 * Fit(dx, dy, u, v, rc0, new_out, jac): dx, dy, u, v 1-D contiguous float64 of length n;
 * new_out() returns a new writable contiguous float64 array of 2n values (np.empty); jac a
 * float64 (9, 2n) C-contiguous writable array whose rows 4-8 (the constant background
 * derivatives) the caller fills in and this module never writes.
 *   Fit.residual(p) -> a new array new_out(), the residual at p (9 parameters)
 *   Fit.jacobian(p) -> jac, its rows 0-3 the derivatives at p
 * The residual is a new array at every call: scipy's lmder wrapper keeps the first one it
 * gets as MINPACK's fvec (its working storage, returned as infodict["fvec"]), so a reused
 * buffer would be overwritten under it. The Jacobian is the same buffer at every call:
 * the wrapper copies it into its own fjac at once (a caller that keeps a Jacobian across
 * calls must copy it).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* np.pi and 2 * np.pi (Python floats: the doubles nearest pi, and twice that, exact) */
static const double PI = 3.141592653589793;
static const double TWO_PI = 2.0 * 3.141592653589793;

typedef struct {
    PyObject_HEAD
    Py_ssize_t n;
    double rc0;
    PyObject *new_out;
    Py_buffer dx, dy, u, v, jac;
    int held;                       /* how many of the buffers above are held */
    /* the vortex terms of the last (cx, cy, s), as _LambOseenFit._terms caches them */
    double *X, *Y, *r2, *x, *nem1;
    double key[3], rc, rcc;
    int have_key;
} Fit;

static void Fit_dealloc(Fit *self)
{
    Py_buffer *bufs[5] = {&self->dx, &self->dy, &self->u, &self->v, &self->jac};
    for (int i = 0; i < self->held; i++)
        PyBuffer_Release(bufs[i]);
    Py_XDECREF(self->new_out);
    free(self->X);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int get_vector(PyObject *obj, Py_buffer *view, Py_ssize_t length, int writable,
                      const char *name)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0)
        return -1;
    if (view->itemsize != sizeof(double) || view->format == NULL
            || strcmp(view->format, "d") != 0 || (length >= 0 && view->len != length * 8)) {
        PyErr_Format(PyExc_ValueError, "%s: a contiguous float64 array of %zd values expected",
                     name, length >= 0 ? length : view->len / 8);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

static int Fit_init(Fit *self, PyObject *args, PyObject *kwds)
{
    static char *names[] = {"dx", "dy", "u", "v", "rc0", "new_out", "jac", NULL};
    PyObject *o[5], *new_out;
    double rc0;
    if (self->held) {
        PyErr_SetString(PyExc_RuntimeError, "Fit is initialized once");
        return -1;
    }
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "OOOOdOO", names, &o[0], &o[1], &o[2], &o[3],
                                     &rc0, &new_out, &o[4]))
        return -1;
    if (!PyCallable_Check(new_out)) {
        PyErr_SetString(PyExc_TypeError, "new_out: a callable expected");
        return -1;
    }
    if (get_vector(o[0], &self->dx, -1, 0, "dx") < 0)
        return -1;
    self->held = 1;
    Py_ssize_t n = self->dx.len / 8;
    Py_buffer *bufs[5] = {&self->dx, &self->dy, &self->u, &self->v, &self->jac};
    static const char *what[5] = {"dx", "dy", "u", "v", "jac"};
    Py_ssize_t lengths[5] = {n, n, n, n, 18 * n};
    for (int i = 1; i < 5; i++) {
        if (get_vector(o[i], bufs[i], lengths[i], i == 4, what[i]) < 0)
            return -1;
        self->held = i + 1;
    }
    Py_INCREF(new_out);
    self->new_out = new_out;
    self->n = n;
    self->rc0 = rc0;
    self->X = malloc(sizeof(double) * 5 * (size_t)(n > 0 ? n : 1));
    if (self->X == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    self->Y = self->X + n;
    self->r2 = self->Y + n;
    self->x = self->r2 + n;
    self->nem1 = self->x + n;
    self->have_key = 0;
    return 0;
}

/* the 9 parameters from leastsq's x (a float64 array) or any sequence of numbers */
static int get_params(PyObject *obj, double p[9])
{
    Py_buffer view;
    if (PyObject_GetBuffer(obj, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) == 0) {
        int ok = view.format != NULL && strcmp(view.format, "d") == 0 && view.len == 9 * 8;
        if (ok)
            memcpy(p, view.buf, 9 * sizeof(double));
        PyBuffer_Release(&view);
        if (ok)
            return 0;
    } else {
        PyErr_Clear();
    }
    PyObject *seq = PySequence_Fast(obj, "p: a sequence of 9 numbers expected");
    if (seq == NULL)
        return -1;
    if (PySequence_Fast_GET_SIZE(seq) != 9) {
        Py_DECREF(seq);
        PyErr_SetString(PyExc_ValueError, "p: a sequence of 9 numbers expected");
        return -1;
    }
    for (int i = 0; i < 9; i++) {
        p[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(seq, i));
        if (p[i] == -1.0 && PyErr_Occurred()) {
            Py_DECREF(seq);
            return -1;
        }
    }
    Py_DECREF(seq);
    return 0;
}

/* _LambOseenFit._terms: X, Y, r2, x = r2 / rcc and nem1 = -expm1(-x) of (cx, cy, s) */
static void terms(Fit *self, const double p[9])
{
    double key[3] = {p[0], p[1], p[3]};
    if (self->have_key && memcmp(key, self->key, sizeof key) == 0)
        return;
    const Py_ssize_t n = self->n;
    const double *dx = self->dx.buf, *dy = self->dy.buf;
    const double cx = p[0], cy = p[1];
    const double rc = self->rc0 * exp(p[3]);          /* rc = self.rc0 * np.exp(s) */
    const double rcc = rc * rc;                       /* rcc = rc * rc */
    for (Py_ssize_t i = 0; i < n; i++) {
        double X = dx[i] - cx, Y = dy[i] - cy;        /* X, Y = self.dx - cx, self.dy - cy */
        double r2 = X * X + Y * Y;                    /* r2 = X * X + Y * Y */
        double x = r2 / rcc;                          /* x = r2 / rcc */
        self->X[i] = X;
        self->Y[i] = Y;
        self->r2[i] = r2;
        self->x[i] = x;
        self->nem1[i] = -expm1(-x);                   /* nem1 = -np.expm1(negx), negx = -x */
    }
    self->rc = rc;
    self->rcc = rcc;
    memcpy(self->key, key, sizeof key);
    self->have_key = 1;
}

static int uninitialized(Fit *self)
{
    if (self->X != NULL)
        return 0;
    PyErr_SetString(PyExc_RuntimeError, "Fit was not initialized");
    return 1;
}

static PyObject *Fit_residual(Fit *self, PyObject *arg)
{
    double p[9];
    if (uninitialized(self) || get_params(arg, p) < 0)
        return NULL;
    terms(self, p);
    const Py_ssize_t n = self->n;
    const double *dx = self->dx.buf, *dy = self->dy.buf, *u = self->u.buf, *v = self->v.buf;
    PyObject *out = PyObject_CallNoArgs(self->new_out);
    if (out == NULL)
        return NULL;
    Py_buffer view;
    if (get_vector(out, &view, 2 * n, 1, "new_out()") < 0) {
        Py_DECREF(out);
        return NULL;
    }
    double *ou = view.buf, *ov = ou + n;
    const double gam = p[2];
    for (Py_ssize_t i = 0; i < n; i++) {
        const double X = self->X[i], Y = self->Y[i], r2 = self->r2[i];
        /* f = p[2] / (2 * np.pi * r2) * nem1 where r2 > 0, else 0 */
        const double f = r2 > 0 ? gam / (TWO_PI * r2) * self->nem1[i] : 0.0;
        /* bu = (p6 dx + p4) + p7 dy; ou = (f (-Y) + bu) - u */
        const double bu = (p[6] * dx[i] + p[4]) + p[7] * dy[i];
        ou[i] = (f * -Y + bu) - u[i];
        /* bv = (p7 dx + p5) + p8 dy; ov = (f X + bv) - v */
        const double bv = (p[7] * dx[i] + p[5]) + p[8] * dy[i];
        ov[i] = (f * X + bv) - v[i];
    }
    PyBuffer_Release(&view);
    return out;
}

static PyObject *Fit_jacobian(Fit *self, PyObject *arg)
{
    double p[9];
    if (uninitialized(self) || get_params(arg, p) < 0)
        return NULL;
    terms(self, p);
    const Py_ssize_t n = self->n, m = 2 * n;
    const double gam = p[2], rc = self->rc, rcc = self->rcc;
    const double k = gam / (TWO_PI * rc * rc);        /* k = gam / (2 * np.pi * rc * rc) */
    const double kr = k / rcc;                        /* kr = k / rcc */
    const double nrc = PI * rc * rc;                  /* dfds /= np.pi * rc * rc */
    const int gam_nonzero = gam != 0.0;               /* `if gam:` (nan is true) */
    double *J = self->jac.buf;
    double *J0 = J, *J1 = J + m, *J2 = J + 2 * m, *J3 = J + 3 * m;
    for (Py_ssize_t i = 0; i < n; i++) {
        const double X = self->X[i], Y = self->Y[i], x = self->x[i], nem1 = self->nem1[i];
        const double E = exp(-x);                     /* E = np.exp(negx) */
        double f, fp;
        if (x < 1e-4) {                               /* the series near the centre */
            f = k * (1.0 - 0.5 * x);                  /* k * (1 - 0.5 * x) */
            fp = kr * (-0.5 + x / 3.0);               /* kr * (-0.5 + x / 3.0) */
        } else {
            f = k * nem1 / x;                         /* k * nem1 / xs */
            fp = kr * (E / x - nem1 / (x * x));       /* kr * (E / xs - nem1 / (xs * xs)) */
        }
        const double dfds = -gam * E / nrc;           /* dfds = -gam * E; dfds /= ... */
        const double X2 = 2 * X, Y2 = 2 * Y;          /* X2, Y2 = 2 * X, 2 * Y */
        const double a = X2 * Y * fp;                 /* JT[0, :n] = X2 * Y; *= fp */
        J0[i] = a;
        J1[n + i] = -a;                               /* JT[1, n:] = -JT[0, :n] */
        J0[n + i] = -(X2 * X * fp) - f;               /* -(X2 * X * fp) - f */
        J1[i] = Y2 * Y * fp + f;                      /* Y2 * Y * fp + f */
        if (gam_nonzero) {
            J2[i] = -Y * f / gam;                     /* (negY * f) / gam */
            J2[n + i] = X * f / gam;                  /* (X * f) / gam */
        } else {
            J2[i] = 0.0;                              /* JT[2] stays 0 */
            J2[n + i] = 0.0;
        }
        J3[i] = -Y * dfds;                            /* negY * dfds */
        J3[n + i] = X * dfds;                         /* X * dfds */
    }
    Py_INCREF(self->jac.obj);
    return self->jac.obj;
}

static PyMethodDef Fit_methods[] = {
    {"residual", (PyCFunction)Fit_residual, METH_O,
     "residual(p): [u_model - u, v_model - v] at p, in a new array new_out()"},
    {"jacobian", (PyCFunction)Fit_jacobian, METH_O,
     "jacobian(p): the Jacobian by columns (9, 2n) at p, in the jac buffer (returned)"},
    {NULL, NULL, 0, NULL}
};

static PyTypeObject FitType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "dm2tools.analysis._lamboseen.Fit",
    .tp_basicsize = sizeof(Fit),
    .tp_dealloc = (destructor)Fit_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Fit(dx, dy, u, v, rc0, new_out, jac): residual and Jacobian of the Lamb-Oseen fit",
    .tp_methods = Fit_methods,
    .tp_init = (initproc)Fit_init,
    .tp_new = PyType_GenericNew,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_lamboseen",
    "The vortex fit's residual and Jacobian, compiled (see dm2tools.analysis.vortices).",
    -1, NULL
};

PyMODINIT_FUNC PyInit__lamboseen(void)
{
    if (PyType_Ready(&FitType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL)
        return NULL;
    Py_INCREF(&FitType);
    if (PyModule_AddObject(m, "Fit", (PyObject *)&FitType) < 0) {
        Py_DECREF(&FitType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
