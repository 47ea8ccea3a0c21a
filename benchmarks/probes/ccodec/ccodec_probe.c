/* The compiled-codec probe (benchmarks/codec_probe_bench.py): how fast would a
   compiled XCDR1 decoder make the runtime's composed step? A measurement, not the
   product: the nodes decode with nh_dds_runtime's generated Python codec.

   decode(program, data) runs an op program that benchmarks/codec_probe_bench.py builds
   from the same field definitions (nh_dds_runtime.definitions) the generated codec
   walks: NEW pushes a message object (the class's tp_alloc, no __init__, as the
   generated decoder's object.__new__), a field op reads one value at its XCDR1
   alignment and sets it on the object on top (its slot, as the generated decoder),
   POP sets a finished nested message on its parent. Every read is bounds-checked:
   a truncated sample, a sequence count beyond the sample's end or a header other
   than little-endian XCDR1 raises ValueError. Only what the graph's four hot types
   use is supported (the bench builds no program for other types). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <string.h>

enum { NEW = 0, POP, I32, U32, F64, U8, BOOL, STR, SEQ_F64, SEQ_STR, ARR_F64, SEQ_STRUCT };

typedef struct { const unsigned char *buf; Py_ssize_t len; Py_ssize_t pos; } Cursor;

static int need(Cursor *c, Py_ssize_t n) {
    if (c->pos + n > c->len) { PyErr_SetString(PyExc_ValueError, "truncated sample"); return -1; }
    return 0;
}
static void align(Cursor *c, Py_ssize_t a) {
    Py_ssize_t off = c->pos - 4;
    c->pos += (a - (off & (a - 1))) & (a - 1);
}
static int rd_u32(Cursor *c, uint32_t *out) {
    align(c, 4); if (need(c, 4)) return -1;
    memcpy(out, c->buf + c->pos, 4); c->pos += 4; return 0;
}
static PyObject *rd_str(Cursor *c) {
    uint32_t n; if (rd_u32(c, &n)) return NULL;
    if (n == 0) return PyUnicode_FromStringAndSize("", 0);
    if (need(c, n)) return NULL;
    PyObject *s = PyUnicode_DecodeUTF8((const char *)c->buf + c->pos, n - 1, NULL);
    c->pos += n; return s;
}
static PyObject *rd_f64_list(Cursor *c, Py_ssize_t n) {
    if (n && (align(c, 8), need(c, 8 * n))) return NULL;
    PyObject *l = PyList_New(n); if (!l) return NULL;
    for (Py_ssize_t i = 0; i < n; i++) {
        double d; memcpy(&d, c->buf + c->pos, 8); c->pos += 8;
        PyObject *f = PyFloat_FromDouble(d); if (!f) { Py_DECREF(l); return NULL; }
        PyList_SET_ITEM(l, i, f);
    }
    return l;
}

static PyObject *run(PyObject *prog, Cursor *c) {
    PyObject *stack[16]; int sp = 0;
    Py_ssize_t nops = PyTuple_GET_SIZE(prog);
    for (Py_ssize_t k = 0; k < nops; k++) {
        PyObject *op = PyTuple_GET_ITEM(prog, k);
        long code = PyLong_AsLong(PyTuple_GET_ITEM(op, 0));
        PyObject *name = PyTuple_GET_ITEM(op, 1);
        PyObject *arg = PyTuple_GET_ITEM(op, 2);
        PyObject *v = NULL;
        switch (code) {
        case NEW: {
            PyTypeObject *t = (PyTypeObject *)arg;
            if (sp >= 16) { PyErr_SetString(PyExc_ValueError, "nesting"); goto fail; }
            PyObject *o = t->tp_alloc(t, 0); if (!o) goto fail;
            stack[sp++] = o; continue;
        }
        case POP: v = stack[--sp]; break;
        case I32: { int32_t x; align(c, 4); if (need(c, 4)) goto fail;
            memcpy(&x, c->buf + c->pos, 4); c->pos += 4; v = PyLong_FromLong(x); break; }
        case U32: { uint32_t x; if (rd_u32(c, &x)) goto fail; v = PyLong_FromUnsignedLong(x); break; }
        case F64: { double d; align(c, 8); if (need(c, 8)) goto fail;
            memcpy(&d, c->buf + c->pos, 8); c->pos += 8; v = PyFloat_FromDouble(d); break; }
        case U8: { if (need(c, 1)) goto fail; v = PyLong_FromLong(c->buf[c->pos++]); break; }
        case BOOL: { if (need(c, 1)) goto fail; v = PyBool_FromLong(c->buf[c->pos++]); break; }
        case STR: v = rd_str(c); break;
        case SEQ_F64: { uint32_t n; if (rd_u32(c, &n)) goto fail;
            if ((Py_ssize_t)n * 8 > c->len - c->pos) { PyErr_SetString(PyExc_ValueError, "sequence length beyond the end of the sample"); goto fail; }
            v = rd_f64_list(c, n); break; }
        case ARR_F64: v = rd_f64_list(c, PyLong_AsSsize_t(arg)); break;
        case SEQ_STR: { uint32_t n; if (rd_u32(c, &n)) goto fail;
            if ((Py_ssize_t)n > c->len - c->pos) { PyErr_SetString(PyExc_ValueError, "sequence length beyond the end of the sample"); goto fail; }
            v = PyList_New(n); if (!v) goto fail;
            for (uint32_t i = 0; i < n; i++) { PyObject *s = rd_str(c); if (!s) { Py_DECREF(v); goto fail; } PyList_SET_ITEM(v, i, s); }
            break; }
        case SEQ_STRUCT: { uint32_t n; if (rd_u32(c, &n)) goto fail;
            if ((Py_ssize_t)n > c->len - c->pos) { PyErr_SetString(PyExc_ValueError, "sequence length beyond the end of the sample"); goto fail; }
            v = PyList_New(n); if (!v) goto fail;
            for (uint32_t i = 0; i < n; i++) { PyObject *s = run(arg, c); if (!s) { Py_DECREF(v); goto fail; } PyList_SET_ITEM(v, i, s); }
            break; }
        default: PyErr_SetString(PyExc_ValueError, "bad op"); goto fail;
        }
        if (!v) goto fail;
        if (sp < 1) { Py_DECREF(v); PyErr_SetString(PyExc_ValueError, "no message to set"); goto fail; }
        int r = PyObject_GenericSetAttr(stack[sp - 1], name, v);
        Py_DECREF(v);
        if (r) goto fail;
    }
    if (sp != 1) { PyErr_SetString(PyExc_ValueError, "program left a bad stack"); goto fail; }
    return stack[0];
fail:
    while (sp > 0) Py_DECREF(stack[--sp]);
    return NULL;
}

static PyObject *decode(PyObject *self, PyObject *args) {
    PyObject *prog; Py_buffer b;
    if (!PyArg_ParseTuple(args, "O!y*", &PyTuple_Type, &prog, &b)) return NULL;
    Cursor c = { b.buf, b.len, 4 };
    PyObject *out = NULL;
    if (b.len < 4 || ((unsigned char *)b.buf)[0] != 0 || ((unsigned char *)b.buf)[1] != 1)
        PyErr_SetString(PyExc_ValueError, "not little-endian XCDR1");
    else
        out = run(prog, &c);
    PyBuffer_Release(&b);
    return out;
}

static PyMethodDef methods[] = { {"decode", decode, METH_VARARGS, "decode(program, data)"}, {NULL} };
static struct PyModuleDef mod = { PyModuleDef_HEAD_INIT, "ccodec_probe", NULL, -1, methods };
PyMODINIT_FUNC PyInit_ccodec_probe(void) { return PyModule_Create(&mod); }
