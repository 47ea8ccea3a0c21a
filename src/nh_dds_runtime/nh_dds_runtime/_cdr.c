/* Compiled XCDR1 decoder: the fast path of nh_dds_runtime.codec's decode.

   Why compiled: the generated Python decoder is ~23 % of a composed lockstep step
   (decode ~59 us of ~410); this decodes the graph's samples 2.5-5.7x faster and ran
   composed lockstep 1.14x faster (docs/PERFORMANCE_HISTORY.md, against b76274f), as
   rclpy's C type support does for rclpy. The generated Python decoder stays the
   reference and the fallback (no compiler, NH_CDR=python): the tests decode every
   type through both and compare.

   decode(program, data) runs an op program that codec.decode_program builds from
   the same field definitions the generated decoder walks. Each op is a tuple
   (code, name, arg, count):
     NEW     arg = message class: push a new object (tp_alloc: no __init__, as the
             generated decoder's object.__new__)
     POP     pop the finished nested message and set it as field `name` of the one
             below it
     SCALAR / STRING / PRIM_SEQ / PRIM_ARR   read one value (arg = primitive kind,
             count = a fixed array's length)
     SEQ / ARR   arg = the element's sub-program (run once per element, each run
             leaving one value), count = a fixed array's length
   A value goes to field `name` of the object on top of the stack (its slot, as the
   generated decoder sets it), or onto the stack when `name` is None (the element of
   a sequence). Offsets align to min(size, 8) counted from the end of the 4-byte
   encapsulation header (XCDR1). Every read is bounds-checked: a truncated sample, a
   count beyond the bytes left or invalid UTF-8 raises ValueError. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

enum { OP_NEW, OP_POP, OP_SCALAR, OP_STRING, OP_PRIM_SEQ, OP_PRIM_ARR, OP_SEQ, OP_ARR };
enum { K_BOOL, K_I8, K_U8, K_I16, K_U16, K_I32, K_U32, K_I64, K_U64, K_F32, K_F64, K_COUNT };
static const Py_ssize_t SIZE[K_COUNT] = {1, 1, 1, 2, 2, 4, 4, 8, 8, 4, 8};
#define STACK 32

typedef struct { const unsigned char *buf; Py_ssize_t len, pos; } Cursor;

static int fail(const char *what) { PyErr_SetString(PyExc_ValueError, what); return -1; }

static void align(Cursor *c, Py_ssize_t a) {
    if (a > 8) a = 8;
    c->pos += (a - ((c->pos - 4) & (a - 1))) & (a - 1);
}

static int need(Cursor *c, Py_ssize_t n) {
    return (n < 0 || n > c->len - c->pos) ? fail("truncated sample") : 0;
}

static int count(Cursor *c, uint32_t *n) {
    align(c, 4);
    if (need(c, 4)) return -1;
    memcpy(n, c->buf + c->pos, 4);
    c->pos += 4;
    return 0;
}

static PyObject *primitive(int kind, const unsigned char *p) {
    switch (kind) {
    case K_BOOL: return PyBool_FromLong(*p != 0);
    case K_I8: return PyLong_FromLong((int8_t)*p);
    case K_U8: return PyLong_FromLong(*p);
    case K_I16: { int16_t v; memcpy(&v, p, 2); return PyLong_FromLong(v); }
    case K_U16: { uint16_t v; memcpy(&v, p, 2); return PyLong_FromLong(v); }
    case K_I32: { int32_t v; memcpy(&v, p, 4); return PyLong_FromLong(v); }
    case K_U32: { uint32_t v; memcpy(&v, p, 4); return PyLong_FromUnsignedLong(v); }
    case K_I64: { int64_t v; memcpy(&v, p, 8); return PyLong_FromLongLong(v); }
    case K_U64: { uint64_t v; memcpy(&v, p, 8); return PyLong_FromUnsignedLongLong(v); }
    case K_F32: { float v; memcpy(&v, p, 4); return PyFloat_FromDouble(v); }
    case K_F64: { double v; memcpy(&v, p, 8); return PyFloat_FromDouble(v); }
    }
    PyErr_SetString(PyExc_ValueError, "unknown primitive kind");
    return NULL;
}

static PyObject *scalar(Cursor *c, int kind) {
    align(c, SIZE[kind]);
    if (need(c, SIZE[kind])) return NULL;
    PyObject *v = primitive(kind, c->buf + c->pos);
    c->pos += SIZE[kind];
    return v;
}

static PyObject *string(Cursor *c) {
    uint32_t n;
    if (count(c, &n)) return NULL;
    if (n == 0) return PyUnicode_FromStringAndSize("", 0);
    if (need(c, n)) return NULL;
    PyObject *s = PyUnicode_DecodeUTF8((const char *)c->buf + c->pos, (Py_ssize_t)n - 1, NULL);
    c->pos += n;
    return s;
}

/* n primitives as a list; a sequence (seq = 1) names a count beyond the bytes left as
   the generated decoder does, and aligns its items only when it has any */
static PyObject *primitives(Cursor *c, int kind, Py_ssize_t n, int seq) {
    Py_ssize_t size = SIZE[kind];
    if (seq && n * size > c->len - c->pos) {
        PyErr_SetString(PyExc_ValueError, "sequence length beyond the end of the sample");
        return NULL;
    }
    if (n) align(c, size);
    if (need(c, n * size)) return NULL;
    PyObject *list = PyList_New(n);
    if (!list) return NULL;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *v = primitive(kind, c->buf + c->pos);
        if (!v) { Py_DECREF(list); return NULL; }
        PyList_SET_ITEM(list, i, v);
        c->pos += size;
    }
    return list;
}

static PyObject *run(PyObject *program, Cursor *c, int depth);

static PyObject *elements(PyObject *sub, Cursor *c, Py_ssize_t n, int seq, int depth) {
    /* every element takes at least one byte: a larger count is refused first */
    if (seq && n > c->len - c->pos) {
        PyErr_SetString(PyExc_ValueError, "sequence length beyond the end of the sample");
        return NULL;
    }
    PyObject *list = PyList_New(n);
    if (!list) return NULL;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *v = run(sub, c, depth + 1);
        if (!v) { Py_DECREF(list); return NULL; }
        PyList_SET_ITEM(list, i, v);
    }
    return list;
}

static PyObject *run(PyObject *program, Cursor *c, int depth) {
    PyObject *stack[STACK];
    int sp = 0;
    if (depth > STACK || !PyTuple_Check(program)) {
        PyErr_SetString(PyExc_ValueError, "malformed decode program");
        return NULL;
    }
    Py_ssize_t nops = PyTuple_GET_SIZE(program);
    for (Py_ssize_t k = 0; k < nops; k++) {
        PyObject *op = PyTuple_GET_ITEM(program, k);
        if (!PyTuple_Check(op) || PyTuple_GET_SIZE(op) != 4) {
            PyErr_SetString(PyExc_ValueError, "malformed decode program");
            goto error;
        }
        long code = PyLong_AsLong(PyTuple_GET_ITEM(op, 0));
        PyObject *name = PyTuple_GET_ITEM(op, 1);
        PyObject *arg = PyTuple_GET_ITEM(op, 2);
        Py_ssize_t n = PyLong_AsSsize_t(PyTuple_GET_ITEM(op, 3));
        long kind = (code == OP_SCALAR || code == OP_PRIM_SEQ || code == OP_PRIM_ARR)
                        ? PyLong_AsLong(arg) : 0;
        if (PyErr_Occurred()) goto error;
        if (kind < 0 || kind >= K_COUNT || n < 0) {
            PyErr_SetString(PyExc_ValueError, "malformed decode program");
            goto error;
        }
        PyObject *v = NULL;
        uint32_t len;
        switch (code) {
        case OP_NEW:
            if (sp >= STACK || !PyType_Check(arg)) {
                PyErr_SetString(PyExc_ValueError, "malformed decode program");
                goto error;
            }
            v = ((PyTypeObject *)arg)->tp_alloc((PyTypeObject *)arg, 0);
            if (!v) goto error;
            stack[sp++] = v;
            continue;
        case OP_POP:
            if (sp < 2) { PyErr_SetString(PyExc_ValueError, "malformed decode program"); goto error; }
            v = stack[--sp];
            break;
        case OP_SCALAR: v = scalar(c, (int)kind); break;
        case OP_STRING: v = string(c); break;
        case OP_PRIM_SEQ:
            if (count(c, &len)) goto error;
            v = primitives(c, (int)kind, len, 1);
            break;
        case OP_PRIM_ARR: v = primitives(c, (int)kind, n, 0); break;
        case OP_SEQ:
            if (count(c, &len)) goto error;
            v = elements(arg, c, len, 1, depth);
            break;
        case OP_ARR: v = elements(arg, c, n, 0, depth); break;
        default:
            PyErr_SetString(PyExc_ValueError, "malformed decode program");
            goto error;
        }
        if (!v) goto error;
        if (name == Py_None) {  /* an element: its value is the sub-program's result */
            if (sp >= STACK) { Py_DECREF(v); PyErr_SetString(PyExc_ValueError, "malformed decode program"); goto error; }
            stack[sp++] = v;
            continue;
        }
        if (sp < 1) { Py_DECREF(v); PyErr_SetString(PyExc_ValueError, "malformed decode program"); goto error; }
        int failed = PyObject_GenericSetAttr(stack[sp - 1], name, v);
        Py_DECREF(v);
        if (failed) goto error;
    }
    if (sp != 1) { PyErr_SetString(PyExc_ValueError, "malformed decode program"); goto error; }
    return stack[0];
error:
    while (sp > 0) Py_DECREF(stack[--sp]);
    return NULL;
}

static PyObject *decode(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "decode(program, data)");
        return NULL;
    }
    Py_buffer b;
    if (PyObject_GetBuffer(args[1], &b, PyBUF_SIMPLE)) return NULL;
    Cursor c = {b.buf, b.len, 4};
    PyObject *out = NULL;
    if (b.len < 4 || c.buf[0] != 0 || c.buf[1] != 1)
        PyErr_SetString(PyExc_ValueError, "not a little-endian XCDR1 sample");
    else
        out = run(args[0], &c, 0);
    PyBuffer_Release(&b);
    return out;
}

static PyMethodDef methods[] = {
    {"decode", (PyCFunction)(void (*)(void))decode, METH_FASTCALL,
     "decode(program, data): the message XCDR1 bytes (with header) hold"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, .m_name = "_cdr", .m_size = -1, .m_methods = methods,
};

/* codec.py checks this: a build left from older op codes is not used */
#define PROGRAM_VERSION 1

PyMODINIT_FUNC PyInit__cdr(void) {
    PyObject *m = PyModule_Create(&module);
    if (m && PyModule_AddIntConstant(m, "PROGRAM_VERSION", PROGRAM_VERSION)) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
