/* The FMI 2.0 co-simulation interface of a phri-cosim FMU, implemented on its Python model (a pythonfmu Fmi2Slave).
 *
 * Loaded by the FMU's binary (phri_fmu_loader.c) once a Python runs in the process; its Py* symbols resolve against
 * that Python. Written against the stable ABI of Python 3.11, so any Python 3.11 or newer can host it.
 *
 * Isolation: the model's code lives in resources/<package>/, a package whose name is unique to the FMU and to its
 * content (fmus/build.py), and whose modules import each other relatively. It is imported from its folder without
 * touching sys.path, so two FMUs, or an FMU and the host's own modules of the same names, never see each other's
 * code; every module of the package is imported at the first instantiation, so nothing is read later from a folder
 * the host may have deleted. Two instances of one FMU share the package, not their state.
 *
 * Calls take the GIL with PyGILState_Ensure (any thread, with or without a Python thread state). A Python exception
 * is logged through the FMI logger with its traceback and returned as fmi2Error; the model's own log queue is
 * passed to the logger after every call.
 */
#define Py_LIMITED_API 0x030B0000
#include <Python.h>

#include <stdlib.h>
#include <string.h>

#include "phri_fmu_runtime.h"

/* a list of value references as a Python tuple, kept while the host passes the same list again (a master passes
   one list per instance, every step): no tuple of n new integers per call */
typedef struct {
    PyObject *tuple;
    size_t n;
    fmi2ValueReference *copy;
} VrCache;

typedef struct {
    char *name;
    fmi2CallbackFunctions callbacks;
    fmi2Boolean logging_on;
    char *resources; /* a file system path */
    PyObject *cls;   /* the Fmi2Slave subclass */
    PyObject *slave; /* the instance */
    PyObject *log_queue;
    PyObject *do_step, *get_real, *set_real;
    VrCache get_vr, set_vr; /* the value references of the last fmi2GetReal and fmi2SetReal, as tuples */
    PyObject *strings; /* keeps the strings fmi2GetString returned valid until its next call */
} Instance;

static int g_live; /* instances alive; only ever changed with the GIL held */

/* -- logging ------------------------------------------------------------------------------------------------------- */

static void log_text(Instance *inst, fmi2Status status, const char *category, const char *text) {
    size_t length, j = 0;
    char *escaped;
    if (inst->callbacks.logger == NULL || (!inst->logging_on && status < fmi2Warning)) return;
    length = strlen(text);
    escaped = malloc(2 * length + 1);
    if (escaped == NULL) return;
    for (size_t i = 0; i < length; i++) { /* the message is a printf format */
        if (text[i] == '%') escaped[j++] = '%';
        escaped[j++] = text[i];
    }
    escaped[j] = '\0';
    inst->callbacks.logger(inst->callbacks.componentEnvironment, inst->name, status, category, escaped);
    free(escaped);
}

/* str(object) as UTF-8 into a fresh malloc'd buffer, or NULL */
static char *text_of(PyObject *object) {
    PyObject *as_text = object ? PyObject_Str(object) : NULL;
    const char *utf8 = as_text ? PyUnicode_AsUTF8AndSize(as_text, NULL) : NULL;
    char *copy = utf8 ? strdup(utf8) : NULL;
    Py_XDECREF(as_text);
    PyErr_Clear();
    return copy;
}

/* Pass the model's queued LogMsg(status, category, msg) to the FMI logger and empty the queue. */
static void drain_log(Instance *inst) {
    Py_ssize_t n;
    if (inst->log_queue == NULL || (n = PyList_Size(inst->log_queue)) <= 0) return;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *message = PyList_GetItem(inst->log_queue, i); /* borrowed */
        PyObject *status = PyObject_GetAttrString(message, "status");
        PyObject *category = PyObject_GetAttrString(message, "category");
        PyObject *msg = PyObject_GetAttrString(message, "msg");
        long code = status ? PyLong_AsLong(status) : fmi2OK;
        char *category_text = (category && category != Py_None) ? text_of(category) : NULL;
        char *msg_text = text_of(msg);
        PyErr_Clear();
        if (code < fmi2OK || code > fmi2Pending) code = fmi2OK;
        log_text(inst, (fmi2Status)code, category_text ? category_text : "logAll", msg_text ? msg_text : "");
        free(category_text);
        free(msg_text);
        Py_XDECREF(status);
        Py_XDECREF(category);
        Py_XDECREF(msg);
    }
    PyList_SetSlice(inst->log_queue, 0, n, NULL);
    PyErr_Clear();
}

/* Log the pending Python exception, with its traceback, as an error of `call`; returns fmi2Error. */
static fmi2Status python_error(Instance *inst, const char *call) {
    PyObject *type, *value, *traceback, *module, *lines = NULL, *empty = NULL, *joined = NULL;
    char *text;
    size_t size;
    char *message;
    PyErr_Fetch(&type, &value, &traceback);
    PyErr_NormalizeException(&type, &value, &traceback);
    module = PyImport_ImportModule("traceback");
    if (module != NULL)
        lines = PyObject_CallMethod(module, "format_exception", "OOO", type ? type : Py_None,
                                    value ? value : Py_None, traceback ? traceback : Py_None);
    if (lines != NULL && (empty = PyUnicode_FromString("")) != NULL) joined = PyUnicode_Join(empty, lines);
    text = text_of(joined ? joined : value);
    size = strlen(call) + (text ? strlen(text) : 0) + 64;
    message = malloc(size);
    if (message != NULL) {
        snprintf(message, size, "%s failed: %s", call, text ? text : "a Python exception");
        log_text(inst, fmi2Error, "logStatusError", message);
        free(message);
    }
    free(text);
    Py_XDECREF(joined);
    Py_XDECREF(empty);
    Py_XDECREF(lines);
    Py_XDECREF(module);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(traceback);
    PyErr_Clear();
    drain_log(inst);
    return fmi2Error;
}

/* -- loading the model ------------------------------------------------------------------------------------------- */

/* Imports the FMU's package from its folder (see the top of this file) and returns the slave class. */
static const char *BOOTSTRAP =
    "import importlib, importlib.util, os, sys\n"
    "def load(resources, package, module, cls):\n"
    "    if package not in sys.modules:\n"
    "        root = os.path.join(resources, package)\n"
    "        spec = importlib.util.spec_from_file_location(package, os.path.join(root, '__init__.py'),\n"
    "                                                      submodule_search_locations=[root])\n"
    "        if spec is None:\n"
    "            raise ImportError(f'no Python package {package!r} in {resources}')\n"
    "        sys.modules[package] = importlib.util.module_from_spec(spec)\n"
    "        try:\n"
    "            spec.loader.exec_module(sys.modules[package])\n"
    "            for folder, children, files in sorted(os.walk(root)):\n"
    "                children[:] = sorted(c for c in children if c != '__pycache__')\n"
    "                parts = [package, *os.path.relpath(folder, root).split(os.sep)][: None if folder != root else 1]\n"
    "                for name in sorted(files):\n"
    "                    if name.endswith('.py'):\n"
    "                        leaf = name[:-3]\n"
    "                        importlib.import_module('.'.join(parts if leaf == '__init__' else [*parts, leaf]))\n"
    "        except BaseException:\n"
    "            for name in [n for n in sys.modules if n == package or n.startswith(package + '.')]:\n"
    "                del sys.modules[name]\n"
    "            raise\n"
    "    return getattr(importlib.import_module(package + '.' + module), cls)\n";

static PyObject *g_load; /* the bootstrap's load(); created once, with the GIL held */

static PyObject *load_function(void) {
    PyObject *code, *globals, *builtins, *result;
    if (g_load != NULL) return g_load;
    code = Py_CompileString(BOOTSTRAP, "<phri-cosim FMU bootstrap>", Py_file_input);
    if (code == NULL) return NULL;
    globals = PyDict_New();
    builtins = PyEval_GetBuiltins(); /* borrowed */
    if (globals == NULL || PyDict_SetItemString(globals, "__builtins__", builtins) < 0) {
        Py_XDECREF(globals);
        Py_DECREF(code);
        return NULL;
    }
    result = PyEval_EvalCode(code, globals, globals);
    Py_DECREF(code);
    if (result == NULL) {
        Py_DECREF(globals);
        return NULL;
    }
    Py_DECREF(result);
    g_load = PyDict_GetItemString(globals, "load"); /* borrowed from globals, which is kept for good */
    Py_XINCREF(g_load);
    Py_DECREF(globals);
    return g_load;
}

/* A file URI (file:///a/b, file:/a/b, file://localhost/a/b, percent-encoded) or a plain path, as a path. */
static char *path_of_uri(const char *uri) {
    const char *start = uri;
    char *path, *out;
    if (strncmp(uri, "file://localhost/", 17) == 0) start = uri + 16;
    else if (strncmp(uri, "file:///", 8) == 0) start = uri + 7;
    else if (strncmp(uri, "file:/", 6) == 0) start = uri + 5;
    path = malloc(strlen(start) + 1);
    if (path == NULL) return NULL;
    for (out = path; *start; start++) {
        if (start[0] == '%' && start[1] && start[2]) {
            char hex[3] = {start[1], start[2], 0};
            char *end;
            long byte = strtol(hex, &end, 16);
            if (*end == '\0') {
                *out++ = (char)byte;
                start += 2;
                continue;
            }
        }
        *out++ = *start;
    }
    while (out > path + 1 && out[-1] == '/') out--; /* no trailing slash */
    *out = '\0';
    return path;
}

static int make_slave(Instance *inst, fmi2Boolean visible) {
    PyObject *args = PyTuple_New(0);
    PyObject *kwargs = Py_BuildValue("{s:s,s:s,s:O}", "instance_name", inst->name, "resources", inst->resources,
                                     "visible", visible ? Py_True : Py_False);
    PyObject *slave = (args && kwargs) ? PyObject_Call(inst->cls, args, kwargs) : NULL;
    Py_XDECREF(args);
    Py_XDECREF(kwargs);
    if (slave == NULL) return 0;
    Py_CLEAR(inst->slave);
    Py_CLEAR(inst->log_queue);
    Py_CLEAR(inst->do_step);
    Py_CLEAR(inst->get_real);
    Py_CLEAR(inst->set_real);
    inst->slave = slave;
    inst->log_queue = PyObject_CallMethod(slave, "_get_log_queue", NULL);
    inst->do_step = PyObject_GetAttrString(slave, "do_step");
    inst->get_real = PyObject_GetAttrString(slave, "get_real");
    inst->set_real = PyObject_GetAttrString(slave, "set_real");
    if (!inst->log_queue || !PyList_Check(inst->log_queue) || !inst->do_step || !inst->get_real || !inst->set_real) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "the slave is not a pythonfmu Fmi2Slave");
        return 0;
    }
    return 1;
}

static void free_instance(Instance *inst) {
    if (inst == NULL) return;
    Py_CLEAR(inst->cls);
    Py_CLEAR(inst->slave);
    Py_CLEAR(inst->log_queue);
    Py_CLEAR(inst->do_step);
    Py_CLEAR(inst->get_real);
    Py_CLEAR(inst->set_real);
    Py_CLEAR(inst->get_vr.tuple);
    Py_CLEAR(inst->set_vr.tuple);
    Py_CLEAR(inst->strings);
    free(inst->get_vr.copy);
    free(inst->set_vr.copy);
    free(inst->resources);
    free(inst->name);
    free(inst);
}

static fmi2Component bridge_instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                        fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                        fmi2Boolean visible, fmi2Boolean loggingOn) {
    char config[PATH_MAX], package[PHRI_CONFIG_VALUE], module[PHRI_CONFIG_VALUE], cls[PHRI_CONFIG_VALUE];
    char guid[PHRI_CONFIG_VALUE];
    Instance *inst;
    PyGILState_STATE gil;
    PyObject *load;
    if (functions == NULL) return NULL;
    inst = calloc(1, sizeof *inst);
    if (inst == NULL) return NULL;
    inst->name = strdup(instanceName ? instanceName : "");
    inst->callbacks = *functions;
    inst->logging_on = loggingOn;
    if (fmuType != fmi2CoSimulation) {
        log_text(inst, fmi2Error, "logStatusError", "this FMU implements FMI 2.0 co-simulation only");
        free_instance(inst);
        return NULL;
    }
    inst->resources = path_of_uri(fmuResourceLocation ? fmuResourceLocation : "");
    snprintf(config, sizeof config, "%s/%s", inst->resources ? inst->resources : "", PHRI_CONFIG_FILE);
    if (!phri_config_value(config, "package", package, sizeof package) ||
        !phri_config_value(config, "module", module, sizeof module) ||
        !phri_config_value(config, "class", cls, sizeof cls)) {
        char message[PATH_MAX + 256];
        snprintf(message, sizeof message, "cannot read the FMU's package, module and class from %s (resource "
                                          "location '%s')", config, fmuResourceLocation ? fmuResourceLocation : "");
        log_text(inst, fmi2Error, "logStatusError", message);
        free_instance(inst);
        return NULL;
    }
    if (phri_config_value(config, "guid", guid, sizeof guid) && fmuGUID != NULL && strcmp(guid, fmuGUID) != 0) {
        char message[2 * PHRI_CONFIG_VALUE + 128];
        snprintf(message, sizeof message, "the host's GUID %s is not this FMU's %s: its model description belongs to "
                                          "another FMU", fmuGUID, guid);
        log_text(inst, fmi2Error, "logStatusError", message);
        free_instance(inst);
        return NULL;
    }
    gil = PyGILState_Ensure();
    load = load_function();
    inst->cls = load ? PyObject_CallFunction(load, "ssss", inst->resources, package, module, cls) : NULL;
    if (inst->cls == NULL || !make_slave(inst, visible)) {
        python_error(inst, "fmi2Instantiate");
        free_instance(inst);
        PyGILState_Release(gil);
        return NULL;
    }
    drain_log(inst);
    g_live++;
    PyGILState_Release(gil);
    return inst;
}

static void bridge_free_instance(fmi2Component c) {
    PyGILState_STATE gil;
    if (c == NULL) return;
    if (!Py_IsInitialized()) { /* the host's interpreter is shutting down: its objects are gone with it */
        return;
    }
    gil = PyGILState_Ensure();
    free_instance((Instance *)c);
    g_live--;
    PyGILState_Release(gil);
}

static int bridge_live_instances(void) { return g_live; }

/* -- calls ------------------------------------------------------------------------------------------------------- */

#define BEGIN(name)                                     \
    Instance *inst = (Instance *)c;                     \
    PyGILState_STATE gil;                               \
    fmi2Status status = fmi2OK;                         \
    const char *call = name;                            \
    if (inst == NULL || inst->slave == NULL) return fmi2Error; \
    gil = PyGILState_Ensure();
#define END                       \
    drain_log(inst);              \
    PyGILState_Release(gil);      \
    return status;
#define FAIL                                 \
    {                                        \
        status = python_error(inst, call);   \
        PyGILState_Release(gil);             \
        return status;                       \
    }

static fmi2Status call_method(fmi2Component c, const char *name, const char *method) {
    PyObject *result;
    BEGIN(name)
    result = PyObject_CallMethod(inst->slave, method, NULL);
    if (result == NULL) FAIL
    Py_DECREF(result);
    END
}

static fmi2Status bridge_set_debug_logging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    Instance *inst = (Instance *)c;
    if (inst == NULL) return fmi2Error;
    inst->logging_on = on;
    (void)n;
    (void)categories;
    return fmi2OK;
}

static fmi2Status bridge_setup_experiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                          fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    PyObject *start, *stop, *tol, *result;
    BEGIN("fmi2SetupExperiment")
    start = PyFloat_FromDouble(startTime);
    stop = stopTimeDefined ? PyFloat_FromDouble(stopTime) : (Py_INCREF(Py_None), Py_None);
    tol = toleranceDefined ? PyFloat_FromDouble(tolerance) : (Py_INCREF(Py_None), Py_None);
    result = PyObject_CallMethod(inst->slave, "setup_experiment", "OOO", start, stop, tol);
    Py_XDECREF(start);
    Py_XDECREF(stop);
    Py_XDECREF(tol);
    if (result == NULL) FAIL
    Py_DECREF(result);
    END
}

static fmi2Status bridge_enter_initialization_mode(fmi2Component c) {
    return call_method(c, "fmi2EnterInitializationMode", "enter_initialization_mode");
}
static fmi2Status bridge_exit_initialization_mode(fmi2Component c) {
    return call_method(c, "fmi2ExitInitializationMode", "exit_initialization_mode");
}
static fmi2Status bridge_terminate(fmi2Component c) { return call_method(c, "fmi2Terminate", "terminate"); }

static fmi2Status bridge_reset(fmi2Component c) {
    BEGIN("fmi2Reset")
    if (!make_slave(inst, fmi2False)) FAIL
    END
}

/* the value references as a Python tuple (a new reference) */
static PyObject *references(const fmi2ValueReference vr[], size_t n) {
    PyObject *tuple = PyTuple_New((Py_ssize_t)n);
    for (size_t i = 0; tuple != NULL && i < n; i++) {
        PyObject *item = PyLong_FromUnsignedLong(vr[i]);
        if (item == NULL || PyTuple_SetItem(tuple, (Py_ssize_t)i, item) < 0) {
            Py_DECREF(tuple);
            return NULL;
        }
    }
    return tuple;
}

/* the result of a get_* call as a list of n items, or NULL with an exception set */
static PyObject *get_values(Instance *inst, const char *method, PyObject *callable, PyObject *vrs, size_t n) {
    PyObject *values = callable ? PyObject_CallFunctionObjArgs(callable, vrs, NULL)
                                : PyObject_CallMethod(inst->slave, method, "(O)", vrs);
    if (values != NULL && (!PyList_Check(values) || PyList_Size(values) != (Py_ssize_t)n)) {
        PyErr_Format(PyExc_TypeError, "%s returned %R, not a list of %zu values", method, values, n);
        Py_CLEAR(values);
    }
    return values;
}

/* the tuple of the value references (borrowed from the cache), or NULL with an exception set */
static PyObject *cached_references(VrCache *cache, const fmi2ValueReference vr[], size_t n) {
    if (cache->tuple == NULL || cache->n != n || memcmp(cache->copy, vr, n * sizeof *vr)) {
        fmi2ValueReference *copy = malloc(n * sizeof *vr + 1);
        PyObject *tuple = references(vr, n);
        if (copy == NULL || tuple == NULL) {
            free(copy);
            Py_XDECREF(tuple);
            if (!PyErr_Occurred()) PyErr_NoMemory();
            return NULL;
        }
        memcpy(copy, vr, n * sizeof *vr);
        free(cache->copy);
        Py_XDECREF(cache->tuple);
        cache->copy = copy;
        cache->tuple = tuple;
        cache->n = n;
    }
    return cache->tuple;
}

static fmi2Status bridge_get_real(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    PyObject *values, *vrs;
    BEGIN("fmi2GetReal")
    vrs = cached_references(&inst->get_vr, vr, n);
    if (vrs == NULL) FAIL
    values = get_values(inst, "get_real", inst->get_real, vrs, n);
    if (values == NULL) FAIL
    for (size_t i = 0; i < n; i++) value[i] = PyFloat_AsDouble(PyList_GetItem(values, (Py_ssize_t)i));
    Py_DECREF(values);
    if (PyErr_Occurred()) FAIL
    END
}

static fmi2Status bridge_get_integer(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    PyObject *vrs, *values;
    BEGIN("fmi2GetInteger")
    vrs = references(vr, n);
    values = vrs ? get_values(inst, "get_integer", NULL, vrs, n) : NULL;
    Py_XDECREF(vrs);
    if (values == NULL) FAIL
    for (size_t i = 0; i < n; i++) value[i] = (fmi2Integer)PyLong_AsLong(PyList_GetItem(values, (Py_ssize_t)i));
    Py_DECREF(values);
    if (PyErr_Occurred()) FAIL
    END
}

static fmi2Status bridge_get_boolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    PyObject *vrs, *values;
    BEGIN("fmi2GetBoolean")
    vrs = references(vr, n);
    values = vrs ? get_values(inst, "get_boolean", NULL, vrs, n) : NULL;
    Py_XDECREF(vrs);
    if (values == NULL) FAIL
    for (size_t i = 0; i < n; i++) {
        int truth = PyObject_IsTrue(PyList_GetItem(values, (Py_ssize_t)i));
        value[i] = truth > 0 ? fmi2True : fmi2False;
    }
    Py_DECREF(values);
    if (PyErr_Occurred()) FAIL
    END
}

static fmi2Status bridge_get_string(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    PyObject *vrs, *values;
    BEGIN("fmi2GetString")
    vrs = references(vr, n);
    values = vrs ? get_values(inst, "get_string", NULL, vrs, n) : NULL;
    Py_XDECREF(vrs);
    if (values == NULL) FAIL
    for (size_t i = 0; i < n; i++) {
        value[i] = PyUnicode_AsUTF8AndSize(PyList_GetItem(values, (Py_ssize_t)i), NULL); /* owned by the str */
        if (value[i] == NULL) {
            Py_DECREF(values);
            FAIL
        }
    }
    Py_XDECREF(inst->strings);
    inst->strings = values; /* valid until the next fmi2GetString */
    END
}

/* call `method`(vrs, values) with the values built by `item` */
static fmi2Status set_values(Instance *inst, const char *call, const char *method, PyObject *callable,
                             VrCache *cache, const fmi2ValueReference vr[], size_t n,
                             PyObject *(*item)(const void *, size_t), const void *source) {
    PyObject *vrs, *values, *result = NULL;
    PyGILState_STATE gil;
    fmi2Status status = fmi2OK;
    if (inst == NULL || inst->slave == NULL) return fmi2Error;
    gil = PyGILState_Ensure();
    vrs = cache ? cached_references(cache, vr, n) : references(vr, n);
    Py_XINCREF(cache ? vrs : NULL); /* a new reference either way, released below */
    values = PyList_New((Py_ssize_t)n);
    for (size_t i = 0; values != NULL && i < n; i++) {
        PyObject *v = item(source, i);
        if (v == NULL || PyList_SetItem(values, (Py_ssize_t)i, v) < 0) Py_CLEAR(values);
    }
    if (vrs != NULL && values != NULL)
        result = callable ? PyObject_CallFunctionObjArgs(callable, vrs, values, NULL)
                          : PyObject_CallMethod(inst->slave, method, "OO", vrs, values);
    Py_XDECREF(vrs);
    Py_XDECREF(values);
    if (result == NULL) {
        status = python_error(inst, call);
    } else {
        Py_DECREF(result);
        drain_log(inst);
    }
    PyGILState_Release(gil);
    return status;
}

static PyObject *real_item(const void *source, size_t i) { return PyFloat_FromDouble(((const fmi2Real *)source)[i]); }
static PyObject *integer_item(const void *source, size_t i) { return PyLong_FromLong(((const fmi2Integer *)source)[i]); }
static PyObject *boolean_item(const void *source, size_t i) { return PyBool_FromLong(((const fmi2Boolean *)source)[i]); }
static PyObject *string_item(const void *source, size_t i) {
    const char *text = ((const fmi2String *)source)[i];
    return PyUnicode_FromString(text ? text : "");
}

static fmi2Status bridge_set_real(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    return set_values(inst, "fmi2SetReal", "set_real", inst ? inst->set_real : NULL, inst ? &inst->set_vr : NULL, vr, n,
                      real_item, value);
}
static fmi2Status bridge_set_integer(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    return set_values((Instance *)c, "fmi2SetInteger", "set_integer", NULL, NULL, vr, n, integer_item, value);
}
static fmi2Status bridge_set_boolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    return set_values((Instance *)c, "fmi2SetBoolean", "set_boolean", NULL, NULL, vr, n, boolean_item, value);
}
static fmi2Status bridge_set_string(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    return set_values((Instance *)c, "fmi2SetString", "set_string", NULL, NULL, vr, n, string_item, value);
}

static fmi2Status bridge_do_step(fmi2Component c, fmi2Real currentTime, fmi2Real stepSize, fmi2Boolean noSetPrior) {
    PyObject *t, *h, *result;
    int ok;
    BEGIN("fmi2DoStep")
    t = PyFloat_FromDouble(currentTime);
    h = PyFloat_FromDouble(stepSize);
    result = (t && h) ? PyObject_CallFunctionObjArgs(inst->do_step, t, h, NULL) : NULL;
    Py_XDECREF(t);
    Py_XDECREF(h);
    if (result == NULL) FAIL
    ok = PyObject_IsTrue(result);
    Py_DECREF(result);
    if (ok < 0) FAIL
    status = ok ? fmi2OK : fmi2Discard; /* the model declined the step and logged why */
    (void)noSetPrior;
    END
}

/* -- FMU state: the Python object the model's _get_fmu_state returns ---------------------------------------------- */

static fmi2Status bridge_get_fmu_state(fmi2Component c, fmi2FMUstate *state) {
    PyObject *saved;
    BEGIN("fmi2GetFMUstate")
    saved = PyObject_CallMethod(inst->slave, "_get_fmu_state", NULL);
    if (saved == NULL) FAIL
    Py_XDECREF((PyObject *)*state); /* a state given back is overwritten */
    *state = saved;
    END
}

static fmi2Status bridge_set_fmu_state(fmi2Component c, fmi2FMUstate state) {
    PyObject *result;
    BEGIN("fmi2SetFMUstate")
    if (state == NULL) {
        PyErr_SetString(PyExc_ValueError, "no FMU state given");
        FAIL
    }
    result = PyObject_CallMethod(inst->slave, "_set_fmu_state", "(O)", (PyObject *)state);
    if (result == NULL) FAIL
    Py_DECREF(result);
    END
}

static fmi2Status bridge_free_fmu_state(fmi2Component c, fmi2FMUstate *state) {
    PyGILState_STATE gil;
    if (state == NULL || *state == NULL) return fmi2OK;
    gil = PyGILState_Ensure();
    Py_DECREF((PyObject *)*state);
    *state = NULL;
    PyGILState_Release(gil);
    (void)c;
    return fmi2OK;
}

/* the state as bytes (a new reference), by the model's _fmu_state_to_bytes */
static PyObject *state_bytes(Instance *inst, fmi2FMUstate state) {
    PyObject *bytes = state ? PyObject_CallMethod(inst->slave, "_fmu_state_to_bytes", "(O)", (PyObject *)state) : NULL;
    if (state == NULL) PyErr_SetString(PyExc_ValueError, "no FMU state given");
    if (bytes != NULL && !PyBytes_Check(bytes)) {
        PyErr_SetString(PyExc_TypeError, "_fmu_state_to_bytes did not return bytes");
        Py_CLEAR(bytes);
    }
    return bytes;
}

static fmi2Status bridge_serialized_size(fmi2Component c, fmi2FMUstate state, size_t *size) {
    PyObject *bytes;
    BEGIN("fmi2SerializedFMUstateSize")
    bytes = state_bytes(inst, state);
    if (bytes == NULL) FAIL
    *size = (size_t)PyBytes_Size(bytes);
    Py_DECREF(bytes);
    END
}

static fmi2Status bridge_serialize(fmi2Component c, fmi2FMUstate state, fmi2Byte out[], size_t size) {
    PyObject *bytes;
    BEGIN("fmi2SerializeFMUstate")
    bytes = state_bytes(inst, state);
    if (bytes == NULL) FAIL
    if ((size_t)PyBytes_Size(bytes) > size) {
        Py_DECREF(bytes);
        PyErr_Format(PyExc_ValueError, "the buffer of %zu bytes is smaller than the state", size);
        FAIL
    }
    memcpy(out, PyBytes_AsString(bytes), (size_t)PyBytes_Size(bytes));
    Py_DECREF(bytes);
    END
}

static fmi2Status bridge_deserialize(fmi2Component c, const fmi2Byte in[], size_t size, fmi2FMUstate *state) {
    PyObject *bytes, *restored;
    BEGIN("fmi2DeSerializeFMUstate")
    bytes = PyBytes_FromStringAndSize(in, (Py_ssize_t)size);
    restored = bytes ? PyObject_CallMethod(inst->slave, "_fmu_state_from_bytes", "(O)", bytes) : NULL;
    Py_XDECREF(bytes);
    if (restored == NULL) FAIL
    Py_XDECREF((PyObject *)*state);
    *state = restored;
    END
}

static const PhriBridgeTable TABLE = {
    bridge_set_debug_logging, bridge_instantiate, bridge_free_instance, bridge_setup_experiment,
    bridge_enter_initialization_mode, bridge_exit_initialization_mode, bridge_terminate, bridge_reset,
    bridge_get_real, bridge_get_integer, bridge_get_boolean, bridge_get_string,
    bridge_set_real, bridge_set_integer, bridge_set_boolean, bridge_set_string,
    bridge_get_fmu_state, bridge_set_fmu_state, bridge_free_fmu_state, bridge_serialized_size, bridge_serialize,
    bridge_deserialize, bridge_do_step, bridge_live_instances,
};

__attribute__((visibility("default"))) const PhriBridgeTable *phri_bridge_table(void) { return &TABLE; }
