/* Compiled XCDR1 codec: the fast path of nh_dds_runtime.codec.

   Why compiled: the generated Python codec was ~23 % of a composed lockstep step
   (decode ~59 us, encode ~35 of ~410); compiled, decoding alone ran composed lockstep
   1.15x faster (docs/PERFORMANCE_HISTORY.md, against b76274f), as rclpy's C type
   support does for rclpy. The generated Python codec stays the reference and the
   fallback (no compiler, NH_CDR=python): the tests run every type through both.

   A program, built by codec.program from the same field definitions the generated
   codec walks, is (message class, ops); each op is (code, name, arg, n):
     STRUCT    a nested message: arg = its program
     SCALAR    arg = primitive kind
     STRING    n = bound (0: none)
     PRIM_SEQ  arg = kind, n = bound       PRIM_ARR  arg = kind, n = length
     SEQ       arg = the element's op (its name None), n = bound
     ARR       arg = the element's op, n = length
   decode(program, data) builds the message (tp_alloc, fields set through their
   slots, as the generated decoder does); encode(program, msg) returns its bytes with
   the header. Offsets align to min(size, 8) counted from the end of the 4-byte
   encapsulation header. Decoding bounds-checks every read (ValueError: truncated,
   a count beyond the bytes left, invalid UTF-8). Encoding takes values as the
   generated encoder does, byte for byte and error for error: ValueError for a broken
   fixed length or bound (named like the generated code's), TypeError / OverflowError
   for a value of the wrong type or range (serialize then lets cyclonedds name it). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

enum { OP_STRUCT, OP_SCALAR, OP_STRING, OP_PRIM_SEQ, OP_PRIM_ARR, OP_SEQ, OP_ARR, OP_COUNT };
enum { K_BOOL, K_I8, K_U8, K_I16, K_U16, K_I32, K_U32, K_I64, K_U64, K_F32, K_F64, K_COUNT };
static const Py_ssize_t SIZE[K_COUNT] = {1, 1, 1, 2, 2, 4, 4, 8, 8, 4, 8};
#define MAX_DEPTH 64
/* codec.py checks this: a build left from another program layout is not used */
#define PROGRAM_VERSION 3

static PyObject *bad_program(void) {
    PyErr_SetString(PyExc_ValueError, "malformed codec program");
    return NULL;
}

/* One op's fields, checked once where it is used. */
typedef struct { long code; PyObject *name, *arg; Py_ssize_t n; long kind; } Op;

static int unpack_op(PyObject *op, Op *o) {
    if (!PyTuple_Check(op) || PyTuple_GET_SIZE(op) != 4) { bad_program(); return -1; }
    o->code = PyLong_AsLong(PyTuple_GET_ITEM(op, 0));
    o->name = PyTuple_GET_ITEM(op, 1);
    o->arg = PyTuple_GET_ITEM(op, 2);
    o->n = PyLong_AsSsize_t(PyTuple_GET_ITEM(op, 3));
    o->kind = 0;
    if (o->code == OP_SCALAR || o->code == OP_PRIM_SEQ || o->code == OP_PRIM_ARR)
        o->kind = PyLong_AsLong(o->arg);
    if (PyErr_Occurred()) { PyErr_Clear(); bad_program(); return -1; }
    if (o->code < 0 || o->code >= OP_COUNT || o->kind < 0 || o->kind >= K_COUNT || o->n < 0) {
        bad_program();
        return -1;
    }
    return 0;
}

static int program_parts(PyObject *program, PyTypeObject **cls, PyObject **ops) {
    if (!PyTuple_Check(program) || PyTuple_GET_SIZE(program) != 2
        || !PyType_Check(PyTuple_GET_ITEM(program, 0))
        || !PyTuple_Check(PyTuple_GET_ITEM(program, 1))) {
        bad_program();
        return -1;
    }
    *cls = (PyTypeObject *)PyTuple_GET_ITEM(program, 0);
    *ops = PyTuple_GET_ITEM(program, 1);
    return 0;
}

/* ------------------------------------------------------------------ decoding */

typedef struct { const unsigned char *buf; Py_ssize_t len, pos; } Cursor;

static void align_in(Cursor *c, Py_ssize_t a) {
    if (a > 8) a = 8;
    c->pos += (a - ((c->pos - 4) & (a - 1))) & (a - 1);
}

static int need(Cursor *c, Py_ssize_t n) {
    if (n < 0 || n > c->len - c->pos) {
        PyErr_SetString(PyExc_ValueError, "truncated sample");
        return -1;
    }
    return 0;
}

static int read_count(Cursor *c, Py_ssize_t *n) {
    uint32_t v;
    align_in(c, 4);
    if (need(c, 4)) return -1;
    memcpy(&v, c->buf + c->pos, 4);
    c->pos += 4;
    *n = v;
    return 0;
}

static PyObject *beyond(void) {
    PyErr_SetString(PyExc_ValueError, "sequence length beyond the end of the sample");
    return NULL;
}

static PyObject *primitive(long kind, const unsigned char *p) {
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
    default: { double v; memcpy(&v, p, 8); return PyFloat_FromDouble(v); }
    }
}

/* n primitives as a list; a sequence aligns its items only when it has any */
static PyObject *read_primitives(Cursor *c, long kind, Py_ssize_t n, int seq) {
    Py_ssize_t size = SIZE[kind];
    if (seq && n * size > c->len - c->pos) return beyond();
    if (n) align_in(c, size);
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

static PyObject *read_message(PyObject *program, Cursor *c, int depth);

static PyObject *read_value(PyObject *op_tuple, Cursor *c, int depth) {
    Op op;
    Py_ssize_t n;
    if (unpack_op(op_tuple, &op)) return NULL;
    switch (op.code) {
    case OP_STRUCT: return read_message(op.arg, c, depth + 1);
    case OP_SCALAR: {
        align_in(c, SIZE[op.kind]);
        if (need(c, SIZE[op.kind])) return NULL;
        PyObject *v = primitive(op.kind, c->buf + c->pos);
        c->pos += SIZE[op.kind];
        return v;
    }
    case OP_STRING: {
        if (read_count(c, &n)) return NULL;
        if (n == 0) return PyUnicode_FromStringAndSize("", 0);
        if (need(c, n)) return NULL;
        PyObject *s = PyUnicode_DecodeUTF8((const char *)c->buf + c->pos, n - 1, NULL);
        c->pos += n;
        return s;
    }
    case OP_PRIM_SEQ:
        if (read_count(c, &n)) return NULL;
        return read_primitives(c, op.kind, n, 1);
    case OP_PRIM_ARR: return read_primitives(c, op.kind, op.n, 0);
    default: {  /* OP_SEQ, OP_ARR */
        if (op.code == OP_SEQ) {
            if (read_count(c, &n)) return NULL;
            /* every element takes at least one byte: refused before allocating */
            if (n > c->len - c->pos) return beyond();
        } else {
            n = op.n;
        }
        PyObject *list = PyList_New(n);
        if (!list) return NULL;
        for (Py_ssize_t i = 0; i < n; i++) {
            PyObject *v = read_value(op.arg, c, depth + 1);
            if (!v) { Py_DECREF(list); return NULL; }
            PyList_SET_ITEM(list, i, v);
        }
        return list;
    }
    }
}

static PyObject *read_message(PyObject *program, Cursor *c, int depth) {
    PyTypeObject *cls;
    PyObject *ops;
    if (depth > MAX_DEPTH) return bad_program();
    if (program_parts(program, &cls, &ops)) return NULL;
    PyObject *obj = cls->tp_alloc(cls, 0);
    if (!obj) return NULL;
    for (Py_ssize_t k = 0; k < PyTuple_GET_SIZE(ops); k++) {
        PyObject *op = PyTuple_GET_ITEM(ops, k);
        PyObject *v = read_value(op, c, depth);
        if (!v) goto error;
        int failed = PyObject_GenericSetAttr(obj, PyTuple_GET_ITEM(op, 1), v);
        Py_DECREF(v);
        if (failed) goto error;
    }
    return obj;
error:
    Py_DECREF(obj);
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
        out = read_message(args[0], &c, 0);
    PyBuffer_Release(&b);
    return out;
}

/* ------------------------------------------------------------------ encoding */

typedef struct { char *buf; Py_ssize_t len, cap; } Out;

static int reserve(Out *o, Py_ssize_t n) {
    if (o->len + n <= o->cap) return 0;
    Py_ssize_t cap = o->cap * 2 > o->len + n ? o->cap * 2 : o->len + n + 256;
    char *buf = PyMem_Realloc(o->buf, cap);
    if (!buf) { PyErr_NoMemory(); return -1; }
    o->buf = buf;
    o->cap = cap;
    return 0;
}

static int put(Out *o, const void *p, Py_ssize_t n) {
    if (reserve(o, n)) return -1;
    memcpy(o->buf + o->len, p, n);
    o->len += n;
    return 0;
}

static int align_out(Out *o, Py_ssize_t a) {
    if (a > 8) a = 8;
    Py_ssize_t pad = (a - ((o->len - 4) & (a - 1))) & (a - 1);
    if (reserve(o, pad)) return -1;
    memset(o->buf + o->len, 0, pad);
    o->len += pad;
    return 0;
}

static int put_count(Out *o, Py_ssize_t n) {
    uint32_t v = (uint32_t)n;
    if (n > (Py_ssize_t)UINT32_MAX) {
        PyErr_SetString(PyExc_OverflowError, "sequence too long for XCDR1");
        return -1;
    }
    return align_out(o, 4) || put(o, &v, 4) ? -1 : 0;
}

/* Where the generated encoder's messages say: "<type>.<field>" and "[]" per element. */
typedef struct { PyTypeObject *cls; PyObject *field; int elements; } Where;

static PyObject *where_text(const Where *w) {
    PyObject *type = PyObject_GetAttrString((PyObject *)w->cls, "_TYPE_NAME");
    if (!type) return NULL;
    PyObject *text = PyUnicode_FromFormat("%U.%U", type, w->field);
    Py_DECREF(type);
    for (int i = 0; text && i < w->elements; i++) {
        PyObject *more = PyUnicode_FromFormat("%U[]", text);
        Py_DECREF(text);
        text = more;
    }
    return text;
}

static int value_error(const Where *w, const char *what) {
    PyObject *text = where_text(w);
    if (text) {
        PyErr_Format(PyExc_ValueError, "%U%s", text, what);
        Py_DECREF(text);
    }
    return -1;
}

static int integer(PyObject *v, long kind, unsigned char *p) {
    PyObject *index = PyNumber_Index(v);  /* as struct: ints and __index__, not floats */
    if (!index) return -1;
    int overflow = 0;
    int ok = 1;
    if (kind == K_U64) {
        unsigned long long x = PyLong_AsUnsignedLongLong(index);
        if (x == (unsigned long long)-1 && PyErr_Occurred()) ok = 0;
        else memcpy(p, &x, 8);
    } else {
        long long x = PyLong_AsLongLongAndOverflow(index, &overflow);
        if (x == -1 && PyErr_Occurred()) ok = 0;
        else {
            static const long long lo[K_COUNT] = {0, INT8_MIN, 0, INT16_MIN, 0, INT32_MIN, 0,
                                                  INT64_MIN};
            static const long long hi[K_COUNT] = {0, INT8_MAX, UINT8_MAX, INT16_MAX, UINT16_MAX,
                                                  INT32_MAX, UINT32_MAX, INT64_MAX};
            if (overflow || x < lo[kind] || x > hi[kind]) {
                PyErr_SetString(PyExc_OverflowError, "integer out of the field's range");
                ok = 0;
            } else {
                int8_t i8 = (int8_t)x; uint8_t u8 = (uint8_t)x; int16_t i16 = (int16_t)x;
                uint16_t u16 = (uint16_t)x; int32_t i32 = (int32_t)x; uint32_t u32 = (uint32_t)x;
                switch (kind) {
                case K_I8: memcpy(p, &i8, 1); break;
                case K_U8: memcpy(p, &u8, 1); break;
                case K_I16: memcpy(p, &i16, 2); break;
                case K_U16: memcpy(p, &u16, 2); break;
                case K_I32: memcpy(p, &i32, 4); break;
                case K_U32: memcpy(p, &u32, 4); break;
                default: memcpy(p, &x, 8); break;
                }
            }
        }
    }
    Py_DECREF(index);
    return ok ? 0 : -1;
}

/* One primitive into p. `packed`: the generated encoder's struct path (bool by truth,
   float32 overflow refused); else its array path (float32 cast as array('f') does). */
static int put_primitive(PyObject *v, long kind, unsigned char *p, int packed) {
    switch (kind) {
    case K_BOOL: {
        int t = PyObject_IsTrue(v);
        if (t < 0) return -1;
        *p = (unsigned char)t;
        return 0;
    }
    case K_F32: {
        double d = PyFloat_AsDouble(v);
        if (d == -1.0 && PyErr_Occurred()) return -1;
        if (packed) return PyFloat_Pack4(d, (char *)p, 1);
        float f = (float)d;
        memcpy(p, &f, 4);
        return 0;
    }
    case K_F64: {
        double d = PyFloat_AsDouble(v);
        if (d == -1.0 && PyErr_Occurred()) return -1;
        memcpy(p, &d, 8);
        return 0;
    }
    default: return integer(v, kind, p);
    }
}

/* bytes(seq): the generated encoder's uint8 arrays and bool / uint8 sequences */
static int put_bytes(Out *o, PyObject *items) {
    Py_ssize_t n = PyTuple_GET_SIZE(items);
    if (reserve(o, n)) return -1;
    for (Py_ssize_t i = 0; i < n; i++) {
        Py_ssize_t x = PyNumber_AsSsize_t(PyTuple_GET_ITEM(items, i), NULL);
        if (x == -1 && PyErr_Occurred()) return -1;
        if (x < 0 || x > 255) {
            PyErr_SetString(PyExc_ValueError, "bytes must be in range(0, 256)");
            return -1;
        }
        o->buf[o->len++] = (char)x;
    }
    return 0;
}

static int write_message(PyObject *program, PyObject *msg, Out *o, int depth);

static int write_value(PyObject *op_tuple, PyObject *v, Out *o, Where *w, int depth) {
    Op op;
    if (unpack_op(op_tuple, &op)) return -1;
    switch (op.code) {
    case OP_STRUCT: return write_message(op.arg, v, o, depth + 1);
    case OP_SCALAR: {
        unsigned char p[8];
        if (put_primitive(v, op.kind, p, 1)) return -1;
        return align_out(o, SIZE[op.kind]) || put(o, p, SIZE[op.kind]) ? -1 : 0;
    }
    case OP_STRING: {
        if (!PyUnicode_Check(v)) {
            PyErr_SetString(PyExc_TypeError, "a string field holds a non-str");
            return -1;
        }
        if (op.n && PyUnicode_GET_LENGTH(v) > op.n) {
            char what[64];
            snprintf(what, sizeof what, " exceeds its bound %zd", op.n);
            return value_error(w, what);
        }
        Py_ssize_t n;
        const char *s = PyUnicode_AsUTF8AndSize(v, &n);
        if (!s) return -1;
        return put_count(o, n + 1) || put(o, s, n) || put(o, "", 1) ? -1 : 0;
    }
    default: break;
    }
    /* sequences and arrays: a tuple of their items, which owns them while __float__,
       __index__ or a nested getattr of an odd value runs Python code */
    PyObject *items = PySequence_Tuple(v);
    if (!items) return -1;
    Py_ssize_t n = PyTuple_GET_SIZE(items);
    int fixed = op.code == OP_PRIM_ARR || op.code == OP_ARR;
    int failed = 0;
    if (fixed && n != op.n) {
        char what[64];
        snprintf(what, sizeof what, " must have %zd elements", op.n);
        failed = value_error(w, what);
    } else if (!fixed && op.n && n > op.n) {
        failed = value_error(w, " exceeds its bound");
    } else if (!fixed && put_count(o, n)) {
        failed = -1;
    } else if (op.code == OP_PRIM_SEQ || op.code == OP_PRIM_ARR) {
        Py_ssize_t size = SIZE[op.kind];
        int as_bytes = op.kind == K_U8 || (op.kind == K_BOOL && !fixed);
        if (n && align_out(o, size)) failed = -1;
        else if (as_bytes) failed = put_bytes(o, items);
        else if (reserve(o, n * size)) failed = -1;
        else {
            for (Py_ssize_t i = 0; i < n && !failed; i++) {
                failed = put_primitive(PyTuple_GET_ITEM(items, i), op.kind,
                                       (unsigned char *)o->buf + o->len, fixed);
                o->len += size;
            }
        }
    } else {
        Where inner = {w->cls, w->field, w->elements + 1};
        for (Py_ssize_t i = 0; i < n && !failed; i++)
            failed = write_value(op.arg, PyTuple_GET_ITEM(items, i), o, &inner, depth + 1);
    }
    Py_DECREF(items);
    return failed ? -1 : 0;
}

static int write_message(PyObject *program, PyObject *msg, Out *o, int depth) {
    PyTypeObject *cls;
    PyObject *ops;
    if (depth > MAX_DEPTH) { bad_program(); return -1; }
    if (program_parts(program, &cls, &ops)) return -1;
    for (Py_ssize_t k = 0; k < PyTuple_GET_SIZE(ops); k++) {
        PyObject *op = PyTuple_GET_ITEM(ops, k);
        if (!PyTuple_Check(op) || PyTuple_GET_SIZE(op) != 4) { bad_program(); return -1; }
        PyObject *name = PyTuple_GET_ITEM(op, 1);
        PyObject *v = PyObject_GetAttr(msg, name);
        if (!v) return -1;
        Where w = {cls, name, 0};
        int failed = write_value(op, v, o, &w, depth);
        Py_DECREF(v);
        if (failed) return -1;
    }
    return 0;
}

static PyObject *encode(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "encode(program, msg)");
        return NULL;
    }
    Out o = {PyMem_Malloc(256), 0, 256};
    if (!o.buf) return PyErr_NoMemory();
    PyObject *out = NULL;
    if (put(&o, "\x00\x01\x00\x00", 4) == 0 && write_message(args[0], args[1], &o, 0) == 0)
        out = PyBytes_FromStringAndSize(o.buf, o.len);
    PyMem_Free(o.buf);
    return out;
}

/* MessageBase: the base of every generated message class, for its attribute stores.

   Why compiled: the Python __setattr__ that converts what is assigned (rclpy-like
   typed fields) ran on every field a node fills (26 stores a composed lockstep step:
   stamps, floats, lists), ~3-5 % of the step; removing it outright ran the step ~1.08x
   faster (4 interleaved pairs, 2026-12-18). type(self)._FAST says, per field, which
   values the converter keeps or merely copies: a type (stored as it is), (0, lo, hi)
   an exact int in range (stored as it is), (1, length, bound) a list (stored as a
   copy of itself; length -1 any, bound 0 none). Those are stored here; any other value
   or name goes to type(self)._store_checked(name, value), the Python rules (the
   converters and their messages, AttributeError for a typo). Deleting is generic. */
static PyObject *str_fast, *str_store_checked;

enum { FAST_INT, FAST_LIST };

/* 1: stored, 0: not a fast value (the Python rules decide), -1: error */
static int fast_store(PyObject *self, PyObject *name, PyObject *value, PyObject *spec) {
    if (spec == (PyObject *)Py_TYPE(value))
        return PyObject_GenericSetAttr(self, name, value) < 0 ? -1 : 1;
    if (!PyTuple_CheckExact(spec) || PyTuple_GET_SIZE(spec) != 3)
        return 0;
    long code = PyLong_AsLong(PyTuple_GET_ITEM(spec, 0));
    long long a = PyLong_AsLongLong(PyTuple_GET_ITEM(spec, 1));
    long long b = PyLong_AsLongLong(PyTuple_GET_ITEM(spec, 2));
    if (PyErr_Occurred())
        return -1;
    if (code == FAST_INT && PyLong_CheckExact(value)) {
        int overflow = 0;
        long long v = PyLong_AsLongLongAndOverflow(value, &overflow);
        if (v == -1 && PyErr_Occurred())
            return -1;
        if (overflow || v < a || v > b)
            return 0; /* out of range: the converter raises its error */
        return PyObject_GenericSetAttr(self, name, value) < 0 ? -1 : 1;
    }
    if (code == FAST_LIST && PyList_CheckExact(value)) {
        Py_ssize_t n = PyList_GET_SIZE(value);
        if ((a >= 0 && n != a) || (b > 0 && n > b))
            return 0; /* a broken length or bound: the converter raises its error */
        PyObject *copy = PyList_GetSlice(value, 0, n);
        if (copy == NULL)
            return -1;
        int failed = PyObject_GenericSetAttr(self, name, copy);
        Py_DECREF(copy);
        return failed < 0 ? -1 : 1;
    }
    return 0;
}

static int message_setattro(PyObject *self, PyObject *name, PyObject *value) {
    if (value == NULL)
        return PyObject_GenericSetAttr(self, name, NULL);
    PyObject *fast = _PyType_Lookup(Py_TYPE(self), str_fast); /* borrowed */
    if (fast != NULL && PyDict_CheckExact(fast)) {
        PyObject *spec = PyDict_GetItemWithError(fast, name); /* borrowed */
        if (spec != NULL) {
            int stored = fast_store(self, name, value, spec);
            if (stored != 0)
                return stored < 0 ? -1 : 0;
        } else if (PyErr_Occurred()) {
            return -1;
        }
    }
    PyObject *done = PyObject_CallMethodObjArgs(self, str_store_checked, name, value, NULL);
    if (done == NULL)
        return -1;
    Py_DECREF(done);
    return 0;
}

static PyTypeObject MessageBaseType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "nh_dds_runtime._cdr.MessageBase",
    .tp_basicsize = sizeof(PyObject),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_BASETYPE,
    .tp_setattro = message_setattro,
    .tp_new = PyType_GenericNew,
    .tp_doc = "Base of the generated message classes: typed attribute stores in C.",
};

/* store(obj, name, value): the generic store, past MessageBase's checks (for values
   already converted; object.__setattr__ refuses to skip a C-level __setattr__). */
static PyObject *store(PyObject *module, PyObject *const *args, Py_ssize_t nargs) {
    (void)module;
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "store(obj, name, value)");
        return NULL;
    }
    if (PyObject_GenericSetAttr(args[0], args[1], args[2]) < 0)
        return NULL;
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"decode", (PyCFunction)(void (*)(void))decode, METH_FASTCALL,
     "decode(program, data): the message XCDR1 bytes (with header) hold"},
    {"encode", (PyCFunction)(void (*)(void))encode, METH_FASTCALL,
     "encode(program, msg): the message's XCDR1 bytes (with header)"},
    {"store", (PyCFunction)(void (*)(void))store, METH_FASTCALL,
     "store(obj, name, value): set an attribute without MessageBase's checks"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, .m_name = "_cdr", .m_size = -1, .m_methods = methods,
};

PyMODINIT_FUNC PyInit__cdr(void) {
    str_fast = PyUnicode_InternFromString("_FAST");
    str_store_checked = PyUnicode_InternFromString("_store_checked");
    if (str_fast == NULL || str_store_checked == NULL || PyType_Ready(&MessageBaseType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL)
        return NULL;
    Py_INCREF(&MessageBaseType);
    if (PyModule_AddIntConstant(m, "PROGRAM_VERSION", PROGRAM_VERSION)
        || PyModule_AddObject(m, "MessageBase", (PyObject *)&MessageBaseType)) {
        Py_DECREF(&MessageBaseType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
