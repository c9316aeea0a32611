/* The FMI 2.0 co-simulation interface of a phri-cosim FMU, implemented on its Python model (a pythonfmu Fmi2Slave
 * derived from fmus/phri_fmu_base.PhriSlave).
 *
 * Loaded by the FMU's binary (phri_fmu_loader.c) once a Python runs in the process; its Py* symbols resolve against
 * that Python. Written against the stable ABI of Python 3.11, so any Python 3.11 or newer of the same build kind can
 * host it (a free-threaded or trace-refs Python is refused at fmi2Instantiate: their objects are laid out otherwise).
 *
 * The FMI contract lives here, once, for every FMU (docs/fmus.md, "The FMI contract: what an FMU answers out of
 * order"):
 *   - CALLS, the standard's table of which function may be called in which state (phri_fmu_contract.h, as data):
 *     a call its state does not allow returns fmi2Error after one logged line that names the function and the state;
 *   - every fmi2Error puts the instance in the state `error`, where the table allows only fmi2FreeInstance,
 *     fmi2Reset, fmi2SetFMUstate (to go back to a saved state), the getters (values for diagnosis) and the FMU state
 *     functions (Reference-FMUs' choice where the standard leaves one: they end in `terminated`, which allows the same
 *     recovery calls);
 *   - the arguments: NULL arrays, value references (known, of the function's type), what each variable's causality
 *     and variability allow in the current state, NaN and infinite Reals, declared min and max, NULL strings, the
 *     step size, the communication point and the stop time, the log categories, FMU states made by this FMU only;
 *   - only instances made here are served: a pointer that is not (a second fmi2FreeInstance, another FMU's instance)
 *     gets fmi2Error, or nothing for fmi2FreeInstance, never a dereference.
 * The checks run before the model is called and touch no Python object: a refused call changes nothing in the model.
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
#include "phri_fmu_bridge.h"
#include "phri_fmu_registry.h"

#include <ctype.h>
#include <pthread.h>
#include <stdarg.h>
#include <string.h>
#include <strings.h>

const Words WORDS2 = {"fmi2Set", "fmi2ExitInitializationMode", "fmi2SetupExperiment", "fmi2SerializedFMUstateSize",
                      "Real", "GUID", "resource location", 0, state_name, 1, 0};
const Words WORDS3 = {"fmi3Set", "fmi3ExitInitializationMode", "fmi3EnterInitializationMode",
                      "fmi3SerializedFMUStateSize", "Float64", "instantiation token", "resource path", 1, state_name3,
                      0, 1};

/* -- the instances made here: a pointer a host passes is used only if it is in this list ---------------------- */

static Registry g_instances = REGISTRY_INIT;

Instance *registered(fmi2Component c) { return registry_find(&g_instances, c); }

/* -- logging ------------------------------------------------------------------------------------------------------- */

static long category_index(const Instance *inst, const char *category) {
    for (size_t i = 0; i < inst->n_categories; i++)
        if (strcmp(inst->categories[i], category) == 0) return (long)i;
    return -1;
}

/* A message passes when its category is on, or logAll is (the category of the debug messages, "every message"). */
static int category_on(const Instance *inst, const char *category) {
    long k = category_index(inst, category), all = category_index(inst, "logAll");
    if (inst->n_categories == 0) return 1; /* before the model said its categories (a failed fmi2Instantiate) */
    if (k < 0) k = all; /* a model's message of a category it did not declare counts as logAll */
    return (k >= 0 && (inst->logging >> k) & 1) || (all >= 0 && (inst->logging >> all) & 1);
}

static void log_text(const Instance *inst, fmi2Status status, const char *category, const char *text) {
    size_t size;
    char *escaped;
    if (inst->callbacks.logger == NULL || !category_on(inst, category)) return;
    size = 2 * strlen(text) + 4;
    escaped = malloc(size);
    if (escaped == NULL) return;
    phri_log_escape(text, escaped, size);
    inst->callbacks.logger(inst->callbacks.componentEnvironment, inst->name, status, category, escaped);
    free(escaped);
}

void log_format(const Instance *inst, fmi2Status status, const char *category, const char *format, ...) {
    char text[2048];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    log_text(inst, status, category, text);
}

/* Refuse the call: one line naming the function and why, the instance in the error state. */
fmi2Status refuse(Instance *inst, Function f, const char *format, ...) {
    char reason[1536];
    va_list args;
    va_start(args, format);
    vsnprintf(reason, sizeof reason, format, args);
    va_end(args);
    inst->machine.state = Error; /* before the line: a logger that calls back into the FMU is refused */
    log_format(inst, fmi2Error, "logStatusError", "%s: %s", CALLS[f].name, reason);
    return fmi2Error;
}

unsigned allowed_states(const Instance *inst, Function f) {
    int getter = f == F_GetReal || f == F_GetInteger || f == F_GetBoolean || f == F_GetString;
    return CALLS[f].allowed | (getter && inst->words->start_values_readable_when_instantiated ? Instantiated : 0);
}

fmi2Status refuse_state(Instance *inst, Function f) {
    char allowed[512] = "";
    for (unsigned bit = Instantiated; bit <= Error; bit <<= 1) {
        if (!(allowed_states(inst, f) & bit)) continue;
        if (allowed[0]) strncat(allowed, ", ", sizeof allowed - strlen(allowed) - 1);
        strncat(allowed, inst->words->state_name(bit), sizeof allowed - strlen(allowed) - 1);
    }
    return refuse(inst, f, "not allowed in state '%s' (allowed in: %s)", inst->words->state_name(inst->machine.state),
                  allowed);
}

/* str(object) as UTF-8 into a fresh malloc'd buffer (what cannot be encoded is backslash-escaped), or NULL */
static char *text_of(PyObject *object) {
    PyObject *as_text = object ? PyObject_Str(object) : NULL;
    PyObject *bytes = as_text ? PyUnicode_AsEncodedString(as_text, "utf-8", "backslashreplace") : NULL;
    char *copy = bytes ? strdup(PyBytes_AsString(bytes)) : NULL;
    Py_XDECREF(bytes);
    Py_XDECREF(as_text);
    PyErr_Clear();
    return copy;
}

/* Pass the model's queued LogMsg(status, category, msg) to the FMI logger and empty the queue. */
void drain_log(Instance *inst) {
    Py_ssize_t n;
    if (inst->log_queue == NULL || (n = PyList_Size(inst->log_queue)) <= 0) {
        PyErr_Clear();
        return;
    }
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

/* The pending Python exception as the failure of `f`: logged with its traceback, unless the model raised its
 * "reported" exception (it logged the reason itself); the instance in the error state. Returns fmi2Error. */
fmi2Status python_error(Instance *inst, Function f) {
    PyObject *type, *value, *traceback, *module, *lines = NULL, *empty = NULL, *joined = NULL;
    char *text;
    inst->machine.state = Error;
    if (inst->reported != NULL && PyErr_ExceptionMatches(inst->reported)) {
        PyErr_Clear();
        drain_log(inst);
        return fmi2Error;
    }
    PyErr_Fetch(&type, &value, &traceback);
    PyErr_NormalizeException(&type, &value, &traceback);
    module = PyImport_ImportModule("traceback");
    if (module != NULL)
        lines = PyObject_CallMethod(module, "format_exception", "OOO", type ? type : Py_None,
                                    value ? value : Py_None, traceback ? traceback : Py_None);
    if (lines != NULL && (empty = PyUnicode_FromString("")) != NULL) joined = PyUnicode_Join(empty, lines);
    text = text_of(joined ? joined : value);
    drain_log(inst); /* what the model said before it failed comes first */
    log_format(inst, fmi2Error, "logStatusError", "%s failed: %s", CALLS[f].name, text ? text : "a Python exception");
    free(text);
    Py_XDECREF(joined);
    Py_XDECREF(empty);
    Py_XDECREF(lines);
    Py_XDECREF(module);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(traceback);
    PyErr_Clear();
    return fmi2Error;
}

/* -- loading the model ------------------------------------------------------------------------------------------- */

/* Imports the FMU's package from its folder (see the top of this file) and returns the slave class. Kept in
 * sys.modules under a versioned name, so that loading and unloading FMUs a thousand times makes it once. */
#define BOOTSTRAP_MODULE "_phri_fmu_bootstrap_3"
static const char *BOOTSTRAP =
    "import importlib, importlib.util, os, sys\n"
    "# This interpreter's run: when it is finalised (its modules cleared, after the atexit handlers), the environment\n"
    "# says so, and the FMUs' C bridges refuse the instances made in it, whose objects are gone, also once the host\n"
    "# has started another interpreter.\n"
    "class Run:\n"
    "    def __init__(self):\n"
    "        self.name = f'_PHRI_FMU_FINALISED_{os.getpid()}_{os.urandom(8).hex()}'\n"
    "        self._putenv = os.putenv\n"
    "    def __del__(self):\n"
    "        self._putenv(self.name, '1')\n"
    "RUN = Run()\n"
    "def load(resources, package, module, cls):\n"
    "    if package not in sys.modules:\n"
    "        root = os.path.join(resources, package)\n"
    "        spec = importlib.util.spec_from_file_location(package, os.path.join(root, '__init__.py'),\n"
    "                                                      submodule_search_locations=[root])\n"
    "        if spec is None:\n"
    "            raise ImportError(f'no Python package {package!r} in {resources!r}')\n"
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

/* The bootstrap module of the running interpreter (a new reference), made there once: executed in a module of its
 * own first, and put in sys.modules only once complete, so that a thread finding it there (its imports release the
 * GIL) never finds half of it. Nothing of it is cached here: a host may finalise its Python and start another. */
static PyObject *bootstrap(void) {
    PyObject *modules = PyImport_GetModuleDict(); /* borrowed */
    PyObject *module = modules ? PyDict_GetItemString(modules, BOOTSTRAP_MODULE) : NULL; /* borrowed */
    if (module == NULL) {
        PyObject *code = Py_CompileString(BOOTSTRAP, "<phri-cosim FMU bootstrap>", Py_file_input);
        PyObject *made = code ? PyModule_New(BOOTSTRAP_MODULE) : NULL, *result = NULL;
        PyObject *globals = made ? PyModule_GetDict(made) : NULL; /* borrowed */
        if (globals && PyDict_SetItemString(globals, "__builtins__", PyEval_GetBuiltins()) == 0)
            result = PyEval_EvalCode(code, globals, globals);
        Py_XDECREF(code);
        Py_XDECREF(result);
        if (result == NULL) {
            Py_XDECREF(made);
            return NULL;
        }
        module = PyDict_GetItemString(modules, BOOTSTRAP_MODULE); /* another thread's, published meanwhile? */
        if (module == NULL && PyDict_SetItemString(modules, BOOTSTRAP_MODULE, made) == 0) module = made;
        Py_DECREF(made); /* sys.modules keeps the one used */
        if (module == NULL) return NULL;
    }
    Py_INCREF(module);
    return module;
}

/* The name of the environment variable that says the interpreter the instance is made in is finalised (a fresh
 * string), or NULL with an exception set. */
static char *run_of(PyObject *module) {
    PyObject *run = PyObject_GetAttrString(module, "RUN");
    PyObject *name = run ? PyObject_GetAttrString(run, "name") : NULL;
    const char *text = name ? PyUnicode_AsUTF8AndSize(name, NULL) : NULL;
    char *copy = text ? strdup(text) : NULL;
    Py_XDECREF(name);
    Py_XDECREF(run);
    if (text != NULL && copy == NULL) PyErr_NoMemory();
    return copy;
}

int interpreter_gone(const Instance *inst) { return !Py_IsInitialized() || (inst->run && getenv(inst->run)); }

/* Why this process's Python cannot run the bridge, or NULL. Only functions are called here, no reference count is
 * touched: a free-threaded or trace-refs build keeps its counts where this 3.11 stable-ABI code does not look. */
static const char *unsupported_python(char *why, size_t size) {
    PyObject *flags = PySys_GetObject("abiflags"); /* borrowed */
    PyObject *implementation = PySys_GetObject("implementation"), *name;
    const char *text = flags ? PyUnicode_AsUTF8AndSize(flags, NULL) : NULL;
    const char *kind = NULL;
    PyErr_Clear();
    if (text != NULL && strchr(text, 't') != NULL) kind = "a free-threaded build";
    else if (PySys_GetObject("getobjects") != NULL) kind = "a build with Py_TRACE_REFS";
    if (kind == NULL && implementation != NULL && (name = PyObject_GetAttrString(implementation, "name")) != NULL) {
        const char *implementation_name = PyUnicode_AsUTF8AndSize(name, NULL);
        if (implementation_name == NULL || strcmp(implementation_name, "cpython") != 0) kind = "not CPython";
        Py_DecRef(name);
    }
    PyErr_Clear();
    if (kind == NULL) return NULL;
    snprintf(why, size, "this process's Python (%s) is %s; the FMU's bridge is built for the stable ABI of CPython "
             "3.11 and newer, standard builds", Py_GetVersion(), kind);
    return why;
}

/* A file URI (file:///a/b, file:/a/b, file://localhost/a/b, percent-encoded) or a plain path, as a path; NULL for
 * another scheme. */
static char *path_of_uri(const char *uri) {
    const char *start = uri, *colon = strchr(uri, ':'), *slash = strchr(uri, '/');
    char *path, *out;
    if (strncasecmp(uri, "file://localhost/", 17) == 0) start = uri + 16; /* schemes and hosts: any case */
    else if (strncasecmp(uri, "file:///", 8) == 0) start = uri + 7;
    else if (strncasecmp(uri, "file:/", 6) == 0 && uri[6] != '/') start = uri + 5;
    else if (colon != NULL && (slash == NULL || colon < slash)) return NULL; /* http:, ftp:, file://host/... */
    else return strdup(uri); /* a plain path, as some hosts give: no percent-decoding */
    path = malloc(strlen(start) + 1);
    if (path == NULL) return NULL;
    for (out = path; *start; start++) {
        if (start[0] == '%' && isxdigit((unsigned char)start[1]) && isxdigit((unsigned char)start[2])) {
            char hex[3] = {start[1], start[2], 0};
            long byte = strtol(hex, NULL, 16);
            if (byte > 0) { /* %00 stays as it is: a path has no NUL */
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

static void free_variables(Variables *vars) {
    for (size_t i = 0; i < vars->n; i++) free(vars->items[i].name);
    free(vars->items);
    for (int t = 0; t < N_TYPES; t++) free(vars->by_vr[t]);
    memset(vars, 0, sizeof *vars);
}

static double bound_of(PyObject *value, double otherwise) {
    return value == Py_None ? otherwise : PyFloat_AsDouble(value);
}

/* Read the slave's _fmi_interface(): its variables, its log categories and the exception type of a failure it has
 * logged itself. Returns 0 with a Python exception set when the slave does not describe itself. */
static int load_interface(Instance *inst) {
    PyObject *interface = PyObject_CallMethod(inst->slave, "_fmi_interface", NULL);
    PyObject *rows, *categories;
    Py_ssize_t n, n_categories;
    Variables *vars = &inst->vars;
    if (interface == NULL) return 0;
    if (!PyArg_ParseTuple(interface, "OOO", &rows, &categories, &inst->reported) || !PyList_Check(rows) ||
        !PyList_Check(categories)) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "_fmi_interface() must return (list, list, type)");
        Py_DECREF(interface);
        inst->reported = NULL;
        return 0;
    }
    Py_INCREF(inst->reported);
    n = PyList_Size(rows);
    vars->items = calloc((size_t)n + 1, sizeof *vars->items);
    for (Py_ssize_t i = 0; vars->items != NULL && i < n; i++) {
        Variable *v = &vars->items[vars->n];
        unsigned long vr;
        int type, causality, variability;
        PyObject *minimum, *maximum;
        const char *name, *types = "ribs";
        if (!PyArg_ParseTuple(PyList_GetItem(rows, i), "kCCCOOs", &vr, &type, &causality, &variability, &minimum,
                              &maximum, &name))
            break;
        if (strchr(types, type) == NULL || vr >= MAX_VALUE_REFERENCE) {
            PyErr_Format(PyExc_ValueError, "variable %s: type %c or value reference %lu is not supported", name, type,
                         vr);
            break;
        }
        v->vr = (fmi2ValueReference)vr;
        v->type = (int)(strchr(types, type) - types);
        v->causality = (char)causality;
        v->variability = (char)variability;
        v->min = bound_of(minimum, -INFINITY);
        v->max = bound_of(maximum, INFINITY);
        v->name = strdup(name);
        if (PyErr_Occurred() || v->name == NULL) break;
        if (v->vr >= vars->size[v->type]) vars->size[v->type] = v->vr + 1;
        vars->n++;
    }
    for (int t = 0; t < N_TYPES && !PyErr_Occurred() && vars->items != NULL && vars->n == (size_t)n; t++) {
        vars->by_vr[t] = malloc((vars->size[t] + 1) * sizeof *vars->by_vr[t]);
        if (vars->by_vr[t] == NULL) break;
        for (size_t k = 0; k < vars->size[t]; k++) vars->by_vr[t][k] = -1;
    }
    for (size_t i = 0; i < vars->n && vars->by_vr[vars->items[i].type] != NULL; i++)
        vars->by_vr[vars->items[i].type][vars->items[i].vr] = (int32_t)i;
    n_categories = PyList_Size(categories);
    inst->categories = calloc((size_t)n_categories + 1, sizeof *inst->categories);
    for (Py_ssize_t i = 0; inst->categories != NULL && i < n_categories && i < 8 * (Py_ssize_t)sizeof(long); i++) {
        char *name = text_of(PyList_GetItem(categories, i));
        if (name == NULL) break;
        inst->categories[inst->n_categories++] = name;
    }
    Py_DECREF(interface);
    if (!PyErr_Occurred() && (vars->items == NULL || vars->n != (size_t)n || inst->categories == NULL))
        PyErr_NoMemory();
    for (int t = 0; t < N_TYPES && !PyErr_Occurred(); t++)
        if (vars->by_vr[t] == NULL) PyErr_NoMemory();
    return !PyErr_Occurred();
}

static int make_slave(Instance *inst, fmi2Boolean visible) {
    PyObject *args = PyTuple_New(0), *kwargs = PyDict_New(), *slave = NULL;
    PyObject *name = PyUnicode_DecodeUTF8(inst->name, (Py_ssize_t)strlen(inst->name), "replace");
    PyObject *resources = PyUnicode_DecodeFSDefault(inst->resources); /* any bytes: the path as the OS has it */
    if (args && kwargs && name && resources && PyDict_SetItemString(kwargs, "instance_name", name) == 0 &&
        PyDict_SetItemString(kwargs, "resources", resources) == 0 &&
        PyDict_SetItemString(kwargs, "visible", visible ? Py_True : Py_False) == 0)
        slave = PyObject_Call(inst->cls, args, kwargs);
    Py_XDECREF(args);
    Py_XDECREF(kwargs);
    Py_XDECREF(name);
    Py_XDECREF(resources);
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

static void clear_cache(VrCache *cache) {
    Py_CLEAR(cache->tuple);
    free(cache->copy);
    free(cache->variables);
    memset(cache, 0, sizeof *cache);
}

/* With the GIL held (or no Python left: then only the C memory is released). */
static void free_instance(Instance *inst, int python_alive) {
    if (inst == NULL) return;
    if (python_alive) {
        free_fmu_states(unregister_states(NULL, inst));
        Py_CLEAR(inst->cls);
        Py_CLEAR(inst->slave);
        Py_CLEAR(inst->log_queue);
        Py_CLEAR(inst->do_step);
        Py_CLEAR(inst->get_real);
        Py_CLEAR(inst->set_real);
        Py_CLEAR(inst->reported);
        Py_CLEAR(inst->strings);
        clear_cache(&inst->get_vr);
        clear_cache(&inst->set_vr);
    }
    free_variables(&inst->vars);
    for (size_t i = 0; i < inst->n_categories; i++) free(inst->categories[i]);
    free(inst->categories);
    free(inst->resources);
    free(inst->guid);
    free(inst->run);
    free(inst->name);
    free(inst);
}

static int blank(const char *text) {
    for (; text != NULL && *text; text++)
        if (*text != ' ' && *text != '\t' && *text != '\n' && *text != '\r') return 0;
    return 1;
}

/* An instantiation that cannot be: one logged line (with the name the host gave, or "?"), no instance. */
static fmi2Component no_instance(Instance *inst, const char *format, ...) {
    char text[2 * PATH_MAX];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    inst->logging = ~0ul; /* errors are always said here: there is no instance to switch them on */
    log_format(inst, fmi2Error, "logStatusError", "fmi2Instantiate: %s", text);
    return NULL;
}

/* fmi2Instantiate, for an instance whose lines are in `words` (WORDS3: the FMI 3.0 loader's). */
static fmi2Component instantiate_in(const Words *words, fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                    fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                    fmi2Boolean visible, fmi2Boolean loggingOn) {
    char config[PATH_MAX + 32], package[PHRI_CONFIG_VALUE], module[PHRI_CONFIG_VALUE], cls[PHRI_CONFIG_VALUE];
    char guid[PHRI_CONFIG_VALUE], why[1024];
    Instance *inst;
    PyGILState_STATE gil;
    PyObject *load;
    fmi2Component made = NULL;
    if (functions == NULL || functions->logger == NULL) return NULL; /* nobody to tell why (as Reference-FMUs) */
    inst = calloc(1, sizeof *inst);
    if (inst == NULL) return NULL;
    inst->name = strdup(blank(instanceName) ? "?" : instanceName);
    inst->words = words;
    inst->callbacks = *functions;
    inst->machine.state = Instantiated;
    if (inst->name == NULL) goto done;
    if (blank(instanceName)) {
        no_instance(inst, "the instance name must not be NULL or blank");
        goto done;
    }
    if (fmuType != fmi2CoSimulation) {
        no_instance(inst, "this FMU implements FMI 2.0 co-simulation only (fmuType %d)", (int)fmuType);
        goto done;
    }
    if (fmuGUID == NULL) {
        no_instance(inst, "the %s must not be NULL", words->token);
        goto done;
    }
    if (fmuResourceLocation != NULL) /* FMI 3.0 gives a path, FMI 2.0 a URI */
        inst->resources = words->resources_is_path ? strdup(fmuResourceLocation) : path_of_uri(fmuResourceLocation);
    if (inst->resources == NULL) {
        no_instance(inst, "the %s must be %s of the FMU's resources folder, got %s", words->resources,
                    words->resources_is_path ? "the path" : "a file URI",
                    fmuResourceLocation ? fmuResourceLocation : "NULL");
        goto done;
    }
    snprintf(config, sizeof config, "%s/%s", inst->resources, PHRI_CONFIG_FILE);
    if (!phri_config_value(config, "package", package, sizeof package) ||
        !phri_config_value(config, "module", module, sizeof module) ||
        !phri_config_value(config, "class", cls, sizeof cls)) {
        no_instance(inst, "cannot read the FMU's package, module and class from %s (%s '%s')", config,
                    words->resources, fmuResourceLocation);
        goto done;
    }
    if (phri_config_value(config, "guid", guid, sizeof guid) && strcmp(guid, fmuGUID) != 0) {
        no_instance(inst, "the host's %s %s is not this FMU's %s: its model description belongs to another FMU",
                    inst->words->token, fmuGUID, guid);
        goto done;
    }
    if ((inst->guid = strdup(fmuGUID)) == NULL) {
        no_instance(inst, "out of memory");
        goto done;
    }
    if (!Py_IsInitialized()) {
        no_instance(inst, "this process's Python has been finalised: the FMU's model cannot run");
        goto done;
    }
    gil = PyGILState_Ensure();
    if (unsupported_python(why, sizeof why)) {
        no_instance(inst, "%s", why);
    } else {
        PyObject *loader = bootstrap();
        PyObject *resources = PyUnicode_DecodeFSDefault(inst->resources);
        load = loader ? PyObject_GetAttrString(loader, "load") : NULL;
        inst->run = loader ? run_of(loader) : NULL;
        if (load && resources && inst->run)
            inst->cls = PyObject_CallFunction(load, "Osss", resources, package, module, cls);
        Py_XDECREF(resources);
        Py_XDECREF(load);
        Py_XDECREF(loader);
        if (inst->cls == NULL || !make_slave(inst, visible) || !load_interface(inst)) {
            inst->logging = ~0ul;
            python_error(inst, F_Instantiate);
        } else {
            /* loggingOn switches the debug messages; FMI 2.0's errors and warnings are said unless switched off
               later, FMI 3.0's only with loggingOn (Words) */
            const char *always[] = {"logStatusWarning", "logStatusError", "logStatusFatal"};
            inst->logging = loggingOn ? ~0ul : 0;
            for (size_t i = 0; words->errors_said_without_logging && i < sizeof always / sizeof *always; i++) {
                long k = category_index(inst, always[i]);
                if (k >= 0) inst->logging |= 1ul << k;
            }
            drain_log(inst);
            if (registry_add(&g_instances, inst)) made = inst;
            else no_instance(inst, "out of memory");
        }
    }
    if (made == NULL) free_instance(inst, 1);
    PyGILState_Release(gil);
    return made;
done:
    free_instance(inst, 0);
    return NULL;
}

static fmi2Component bridge_instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                        fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                        fmi2Boolean visible, fmi2Boolean loggingOn) {
    return instantiate_in(&WORDS2, instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn);
}

static fmi2Component bridge_instantiate3(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                         fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                         fmi2Boolean visible, fmi2Boolean loggingOn) {
    return instantiate_in(&WORDS3, instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn);
}

static void bridge_free_instance(fmi2Component c) {
    Instance *inst = registered(c);
    PyGILState_STATE gil;
    if (inst == NULL || !registry_remove(&g_instances, inst)) return; /* NULL, freed already, or not ours: ignored */
    if (interpreter_gone(inst)) { /* the host's interpreter has shut down: its objects are gone with it */
        free_instance(inst, 0);
        return;
    }
    gil = PyGILState_Ensure();
    free_instance(inst, 1);
    PyGILState_Release(gil);
}

static int bridge_live_instances(void) { return (int)registry_count(&g_instances); }

/* -- calls ------------------------------------------------------------------------------------------------------- */


/* Call the slave's method with the GIL held; fmi2OK, or fmi2Error with the exception logged. */
fmi2Status call_method(Instance *inst, Function f, const char *method, const char *format, ...) {
    PyGILState_STATE gil = PyGILState_Ensure();
    fmi2Status status = fmi2OK;
    PyObject *callable = PyObject_GetAttrString(inst->slave, method), *args = NULL, *result = NULL;
    va_list list;
    va_start(list, format);
    args = callable ? Py_VaBuildValue(format, list) : NULL;
    va_end(list);
    if (args != NULL && !PyTuple_Check(args)) { /* a single value: as a one-tuple */
        PyObject *one = PyTuple_Pack(1, args);
        Py_DECREF(args);
        args = one;
    }
    result = args ? PyObject_CallObject(callable, args) : NULL;
    Py_XDECREF(args);
    Py_XDECREF(callable);
    if (result == NULL) status = python_error(inst, f);
    else drain_log(inst);
    Py_XDECREF(result);
    PyGILState_Release(gil);
    return status;
}

static fmi2Status bridge_set_debug_logging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    unsigned long bits = 0;
    ENTER(F_SetDebugLogging)
    if (n > 0) NOT_NULL(F_SetDebugLogging, categories)
    for (size_t i = 0; i < n; i++) {
        long k;
        if (categories[i] == NULL) return refuse(inst, F_SetDebugLogging, "categories[%zu] is NULL", i);
        if ((k = category_index(inst, categories[i])) < 0) {
            char known[512] = "";
            for (size_t j = 0; j < inst->n_categories; j++) {
                if (known[0]) strncat(known, ", ", sizeof known - strlen(known) - 1);
                strncat(known, inst->categories[j], sizeof known - strlen(known) - 1);
            }
            return refuse(inst, F_SetDebugLogging, "unknown log category '%s' (the model description declares %s)",
                          categories[i], known);
        }
        bits |= 1ul << k;
    }
    if (n == 0) bits = ~0ul;
    inst->logging = on ? (inst->logging | bits) : (inst->logging & ~bits);
    return fmi2OK;
}

static fmi2Status bridge_setup_experiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                          fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    fmi2Status status;
    PyGILState_STATE gil;
    PyObject *stop, *tol, *result;
    ENTER(F_SetupExperiment)
    if (!isfinite(startTime)) return refuse(inst, F_SetupExperiment, "startTime %g is not finite", startTime);
    if (stopTimeDefined && isnan(stopTime)) return refuse(inst, F_SetupExperiment, "stopTime is NaN");
    if (stopTimeDefined && stopTime < startTime)
        return refuse(inst, F_SetupExperiment, "stopTime %g is before startTime %g", stopTime, startTime);
    gil = PyGILState_Ensure();
    stop = stopTimeDefined ? PyFloat_FromDouble(stopTime) : (Py_INCREF(Py_None), Py_None);
    tol = toleranceDefined ? PyFloat_FromDouble(tolerance) : (Py_INCREF(Py_None), Py_None);
    result = (stop && tol) ? PyObject_CallMethod(inst->slave, "setup_experiment", "dOO", startTime, stop, tol) : NULL;
    Py_XDECREF(stop);
    Py_XDECREF(tol);
    if (result == NULL) {
        status = python_error(inst, F_SetupExperiment);
    } else {
        status = fmi2OK;
        drain_log(inst);
    }
    Py_XDECREF(result);
    PyGILState_Release(gil);
    if (status == fmi2OK) {
        inst->machine.time = startTime;
        inst->machine.stop_defined = stopTimeDefined && isfinite(stopTime);
        inst->machine.stop_time = stopTime;
    }
    return status;
}

/* A call that moves the state machine on: the slave's method, then the next state if it succeeded. */
static fmi2Status move_on(fmi2Component c, Function f, const char *method, unsigned next) {
    fmi2Status status;
    ENTER(f)
    status = call_method(inst, f, method, "()");
    if (status == fmi2OK) inst->machine.state = next;
    return status;
}

static fmi2Status bridge_enter_initialization_mode(fmi2Component c) {
    return move_on(c, F_EnterInitializationMode, "enter_initialization_mode", InitializationMode);
}
static fmi2Status bridge_exit_initialization_mode(fmi2Component c) {
    return move_on(c, F_ExitInitializationMode, "exit_initialization_mode", StepComplete);
}
static fmi2Status bridge_terminate(fmi2Component c) { return move_on(c, F_Terminate, "terminate", Terminated); }

static fmi2Status bridge_reset(fmi2Component c) {
    PyGILState_STATE gil;
    fmi2Status status = fmi2OK;
    ENTER(F_Reset)
    gil = PyGILState_Ensure();
    if (!make_slave(inst, fmi2False)) {
        status = python_error(inst, F_Reset);
    } else {
        memset(&inst->machine, 0, sizeof inst->machine);
        inst->machine.state = Instantiated; /* as if fmi2Instantiate had been called; the log settings stay */
        drain_log(inst);
    }
    PyGILState_Release(gil);
    return status;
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

/* The variables `vr` names, each of `type` (kept in `cache` for the same list next time), or NULL after refusing
 * the call. Needs no GIL: the Python tuple is made later. */
static const Variable **variables_of(Instance *inst, Function f, int type, VrCache *cache,
                                     const fmi2ValueReference vr[], size_t n) {
    const Variable **found;
    if (cache->variables != NULL && cache->n == n && memcmp(cache->copy, vr, n * sizeof *vr) == 0)
        return cache->variables;
    if (n > MAX_VALUES) {
        refuse(inst, f, "%zu values in one call: more than the %u this FMU takes", n, MAX_VALUES);
        return NULL;
    }
    found = malloc((n + 1) * sizeof *found);
    if (found == NULL) {
        refuse(inst, f, "out of memory for %zu value references", n);
        return NULL;
    }
    for (size_t i = 0; i < n; i++) {
        const Variable *v = find_variable(&inst->vars, type, vr[i]);
        if (v == NULL) {
            int other = -1;
            for (int t = 0; t < N_TYPES && other < 0; t++)
                if (t != type && find_variable(&inst->vars, t, vr[i]) != NULL) other = t;
            if (other >= 0)
                refuse(inst, f, "value reference %u (%s) is of type %s, not %s", vr[i],
                       find_variable(&inst->vars, other, vr[i])->name, TYPE_NAMES[other], TYPE_NAMES[type]);
            else
                refuse(inst, f, "value reference %u (vr[%zu]) is not a %s variable of this FMU", vr[i], i,
                       TYPE_NAMES[type]);
            free(found);
            return NULL;
        }
        found[i] = v;
    }
    return found;
}

/* In Instantiated (where only an FMI 3.0 instance reads, Words) a getter reads start values: 1 when every variable
 * has one (a parameter, an input, a constant), else 0 after refusing the call. */
static int start_values_only(Instance *inst, Function f, const Variable **variables, size_t n) {
    if (inst->machine.state != Instantiated) return 1;
    for (size_t i = 0; i < n; i++) {
        const Variable *v = variables[i];
        if (v->causality != 'p' && v->causality != 'i' && v->variability != 'k') {
            refuse(inst, f, "%s is %s %s without a start value: in state '%s' only start values are read "
                   "(parameters and inputs)", v->name, strchr("aeiou", causality_name(v->causality)[0]) ? "an" : "a",
                   causality_name(v->causality), inst->words->state_name(Instantiated));
            return 0;
        }
    }
    return 1;
}

/* Remember `variables` as the plan of the list `vr` (the cache takes them), with the list's Python tuple. */
static void remember(VrCache *cache, const fmi2ValueReference vr[], size_t n, const Variable **variables) {
    fmi2ValueReference *copy;
    if (cache->variables == variables) return;
    copy = malloc(n * sizeof *vr + 1);
    if (copy == NULL) {
        free(variables);
        return;
    }
    memcpy(copy, vr, n * sizeof *vr);
    clear_cache(cache);
    cache->copy = copy;
    cache->variables = variables;
    cache->n = n;
}

/* the tuple of the cache's value references (borrowed), made on first use; NULL with an exception set */
static PyObject *cached_tuple(VrCache *cache) {
    if (cache->tuple == NULL) cache->tuple = references(cache->copy, cache->n);
    return cache->tuple;
}

/* Fill the outputs of a failed get with NaN: nothing stale looks valid. */
static void nan_fill(fmi2Real value[], size_t n) {
    for (size_t i = 0; i < n; i++) value[i] = NAN;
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

static fmi2Status bridge_get_real(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    const Variable **variables;
    PyGILState_STATE gil;
    PyObject *values, *vrs;
    fmi2Status status = fmi2OK;
    ENTER(F_GetReal)
    if (n == 0) return fmi2OK;
    NOT_NULL(F_GetReal, vr)
    NOT_NULL(F_GetReal, value)
    if ((variables = variables_of(inst, F_GetReal, T_REAL, &inst->get_vr, vr, n)) == NULL) return fmi2Error;
    if (!start_values_only(inst, F_GetReal, variables, n)) {
        if (variables != inst->get_vr.variables) free(variables);
        return fmi2Error;
    }
    gil = PyGILState_Ensure(); /* the cache holds a Python tuple */
    remember(&inst->get_vr, vr, n, variables);
    vrs = cached_tuple(&inst->get_vr);
    values = vrs ? get_values(inst, "get_real", inst->get_real, vrs, n) : NULL;
    if (values != NULL) {
        for (size_t i = 0; i < n; i++) value[i] = PyFloat_AsDouble(PyList_GetItem(values, (Py_ssize_t)i));
        Py_DECREF(values);
    }
    if (PyErr_Occurred()) {
        nan_fill(value, n);
        status = python_error(inst, F_GetReal);
    } else {
        drain_log(inst);
    }
    PyGILState_Release(gil);
    return status;
}

/* fmi2GetInteger, fmi2GetBoolean, fmi2GetString: checked, then the slave's get_integer etc. */
static fmi2Status get_other(fmi2Component c, Function f, int type, const char *method, const fmi2ValueReference vr[],
                            size_t n, void *value) {
    const Variable **variables;
    VrCache none = {0};
    PyGILState_STATE gil;
    PyObject *vrs, *values;
    fmi2Status status = fmi2OK;
    ENTER(f)
    if (n == 0) return fmi2OK;
    NOT_NULL(f, vr)
    NOT_NULL(f, value)
    if ((variables = variables_of(inst, f, type, &none, vr, n)) == NULL) return fmi2Error;
    if (!start_values_only(inst, f, variables, n)) {
        free(variables);
        return fmi2Error;
    }
    free(variables);
    gil = PyGILState_Ensure();
    vrs = references(vr, n);
    values = vrs ? get_values(inst, method, NULL, vrs, n) : NULL;
    Py_XDECREF(vrs);
    for (size_t i = 0; values != NULL && i < n && !PyErr_Occurred(); i++) {
        PyObject *item = PyList_GetItem(values, (Py_ssize_t)i);
        if (type == T_INTEGER) {
            long number = PyLong_AsLong(item);
            if (!PyErr_Occurred() && (number < INT32_MIN || number > INT32_MAX))
                PyErr_Format(PyExc_OverflowError, "%ld does not fit an fmi2Integer", number);
            ((fmi2Integer *)value)[i] = (fmi2Integer)number;
        } else if (type == T_BOOLEAN) {
            int truth = PyObject_IsTrue(item);
            ((fmi2Boolean *)value)[i] = truth > 0 ? fmi2True : fmi2False;
        } else { /* encoded as set: bytes that are not UTF-8 come back unchanged (surrogateescape) */
            PyObject *bytes = PyUnicode_AsEncodedString(item, "utf-8", "surrogateescape");
            if (bytes == NULL || PyList_SetItem(values, (Py_ssize_t)i, bytes) < 0) break; /* the list keeps it */
            ((fmi2String *)value)[i] = PyBytes_AsString(bytes);
        }
    }
    if (PyErr_Occurred()) {
        Py_XDECREF(values);
        status = python_error(inst, f);
    } else {
        if (type == T_STRING) {
            Py_XDECREF(inst->strings);
            inst->strings = values; /* valid until the next fmi2GetString */
        } else {
            Py_XDECREF(values);
        }
        drain_log(inst);
    }
    PyGILState_Release(gil);
    return status;
}

static fmi2Status bridge_get_integer(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    return get_other(c, F_GetInteger, T_INTEGER, "get_integer", vr, n, value);
}
static fmi2Status bridge_get_boolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    return get_other(c, F_GetBoolean, T_BOOLEAN, "get_boolean", vr, n, value);
}
static fmi2Status bridge_get_string(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    return get_other(c, F_GetString, T_STRING, "get_string", vr, n, value);
}

/* Refuse a value the variable cannot take (NaN, infinite, outside its declared min and max, NULL): the message
 * names the variable. Returns 1 when the value is fine. */
static int value_ok(Instance *inst, Function f, const Variable *v, int type, const void *values, size_t i) {
    double number;
    if (type == T_STRING) {
        if (((const fmi2String *)values)[i] == NULL) {
            refuse(inst, f, "%s: value[%zu] is NULL", v->name, i);
            return 0;
        }
        return 1;
    }
    if (type == T_BOOLEAN) return 1; /* any nonzero fmi2Boolean is fmi2True */
    number = type == T_REAL ? ((const fmi2Real *)values)[i] : (double)((const fmi2Integer *)values)[i];
    if (!isfinite(number)) {
        refuse(inst, f, "%s %s is %g: a %s must be finite", causality_name(v->causality), v->name, number,
               inst->words->real);
        return 0;
    }
    if (number < v->min || number > v->max) {
        refuse(inst, f, "%s %s = %.17g is outside its declared range [%g, %g]", causality_name(v->causality), v->name,
               number, v->min, v->max);
        return 0;
    }
    return 1;
}

static PyObject *real_item(const void *source, size_t i) { return PyFloat_FromDouble(((const fmi2Real *)source)[i]); }
static PyObject *integer_item(const void *source, size_t i) { return PyLong_FromLong(((const fmi2Integer *)source)[i]); }
static PyObject *boolean_item(const void *source, size_t i) { return PyBool_FromLong(((const fmi2Boolean *)source)[i] != 0); }
static PyObject *string_item(const void *source, size_t i) {
    const char *text = ((const fmi2String *)source)[i];
    return PyUnicode_DecodeUTF8(text, (Py_ssize_t)strlen(text), "surrogateescape");
}

/* Every fmi2Set*: the state, the arguments, each variable and each value checked before the model sees any of
 * them (a refused call sets nothing), then the slave's set_real etc. with the whole list. */
static fmi2Status set_values(fmi2Component c, Function f, int type, const char *method, const fmi2ValueReference vr[],
                             size_t n, const void *values, PyObject *(*item)(const void *, size_t)) {
    const Variable **variables;
    VrCache none = {0};
    PyGILState_STATE gil;
    PyObject *vrs, *list, *callable, *result = NULL;
    fmi2Status status = fmi2OK;
    int owned;
    ENTER(f)
    if (n == 0) return fmi2OK;
    NOT_NULL(f, vr)
    NOT_NULL(f, values)
    variables = variables_of(inst, f, type, type == T_REAL ? &inst->set_vr : &none, vr, n);
    if (variables == NULL) return fmi2Error;
    owned = variables != inst->set_vr.variables; /* now: a refusal's line may reach a logger that calls back */
    for (size_t i = 0; i < n; i++) {
        const Variable *v = variables[i]; /* in the instance's table: outlives the list */
        char why[256];
        int can = settable(v, inst->machine.state, inst->words, why, sizeof why);
        if (!can || !value_ok(inst, f, v, type, values, i)) {
            if (owned) free(variables);
            if (can) return fmi2Error; /* value_ok said why */
            if (v->causality == 'p' && v->variability == 'f')
                return refuse(inst, f, "%s %s cannot be set in state '%s': %s", causality_name(v->causality), v->name,
                              inst->words->state_name(inst->machine.state), why);
            return refuse(inst, f, "%s %s cannot be set: %s", causality_name(v->causality), v->name, why);
        }
    }
    gil = PyGILState_Ensure(); /* the cache holds a Python tuple */
    if (type == T_REAL) remember(&inst->set_vr, vr, n, variables);
    else free(variables);
    vrs = type == T_REAL ? cached_tuple(&inst->set_vr) : references(vr, n);
    if (type == T_REAL) Py_XINCREF(vrs); /* a new reference either way, released below */
    list = PyList_New((Py_ssize_t)n);
    for (size_t i = 0; list != NULL && i < n; i++) {
        PyObject *v = item(values, i);
        if (v == NULL || PyList_SetItem(list, (Py_ssize_t)i, v) < 0) Py_CLEAR(list);
    }
    callable = type == T_REAL ? (Py_INCREF(inst->set_real), inst->set_real) : PyObject_GetAttrString(inst->slave, method);
    if (vrs != NULL && list != NULL && callable != NULL) result = PyObject_CallFunctionObjArgs(callable, vrs, list, NULL);
    Py_XDECREF(callable);
    Py_XDECREF(vrs);
    Py_XDECREF(list);
    if (result == NULL) status = python_error(inst, f);
    else drain_log(inst);
    Py_XDECREF(result);
    PyGILState_Release(gil);
    return status;
}

static fmi2Status bridge_set_real(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    return set_values(c, F_SetReal, T_REAL, "set_real", vr, n, value, real_item);
}
static fmi2Status bridge_set_integer(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    return set_values(c, F_SetInteger, T_INTEGER, "set_integer", vr, n, value, integer_item);
}
static fmi2Status bridge_set_boolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    return set_values(c, F_SetBoolean, T_BOOLEAN, "set_boolean", vr, n, value, boolean_item);
}
static fmi2Status bridge_set_string(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    return set_values(c, F_SetString, T_STRING, "set_string", vr, n, value, string_item);
}

static fmi2Status bridge_do_step(fmi2Component c, fmi2Real currentTime, fmi2Real stepSize, fmi2Boolean noSetPrior) {
    PyGILState_STATE gil;
    PyObject *t, *h, *result;
    int ok = -1;
    fmi2Status status;
    double time;
    ENTER(F_DoStep)
    time = inst->machine.time;
    if (!(stepSize > 0.0) || !isfinite(stepSize))
        return refuse(inst, F_DoStep, "communicationStepSize %g must be positive and finite", stepSize);
    if (!isfinite(currentTime + stepSize))
        return refuse(inst, F_DoStep, "the step from %.17g by %.17g ends at no finite time", currentTime, stepSize);
    if (!isfinite(currentTime) || fabs(currentTime - time) > time_tolerance(time, stepSize))
        return refuse(inst, F_DoStep, "currentCommunicationPoint %.17g is not the FMU's time %.17g (the end of the "
                      "last step, or the start time)", currentTime, time);
    if (inst->machine.stop_defined &&
        currentTime + stepSize > inst->machine.stop_time + time_tolerance(inst->machine.stop_time, stepSize))
        return refuse(inst, F_DoStep, "the step from %.17g by %.17g goes past the stop time %.17g given to %s",
                      currentTime, stepSize, inst->machine.stop_time, inst->words->setup);
    gil = PyGILState_Ensure();
    t = PyFloat_FromDouble(currentTime);
    h = PyFloat_FromDouble(stepSize);
    result = (t && h) ? PyObject_CallFunctionObjArgs(inst->do_step, t, h, NULL) : NULL;
    Py_XDECREF(t);
    Py_XDECREF(h);
    if (result != NULL) ok = PyObject_IsTrue(result);
    Py_XDECREF(result);
    if (ok < 0) {
        status = python_error(inst, F_DoStep);
    } else if (ok) {
        status = fmi2OK;
        inst->machine.time = currentTime + stepSize;
    } else {
        /* the model could not complete the step, and said why: nothing of it was computed, and retrying it shorter
           does not help a failed model (fmi2Terminated is true, the last successful time the step's start) */
        status = fmi2Discard;
        inst->machine.state = StepFailed;
        inst->machine.model_gave_up = 1;
    }
    if (status != fmi2Error) drain_log(inst);
    PyGILState_Release(gil);
    (void)noSetPrior;
    return status;
}

/* What the model description does not offer (providesDirectionalDerivative, canInterpolateInputs and
 * canRunAsynchronuously false, maxOutputDerivativeOrder 0): in the states the table allows, refused as calls the
 * capabilities rule out. */
static fmi2Status unsupported(fmi2Component c, Function f, const char *capability) {
    ENTER(f)
    return refuse(inst, f, "not supported: the model description declares %s", capability);
}

static fmi2Status bridge_get_directional_derivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                                    size_t nUnknown, const fmi2ValueReference vKnown[], size_t nKnown,
                                                    const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    return unsupported(c, F_GetDirectionalDerivative, "providesDirectionalDerivative=\"false\"");
}
static fmi2Status bridge_set_real_input_derivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                    const fmi2Integer order[], const fmi2Real value[]) {
    return unsupported(c, F_SetRealInputDerivatives, "canInterpolateInputs=\"false\"");
}
static fmi2Status bridge_get_real_output_derivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                     const fmi2Integer order[], fmi2Real value[]) {
    return unsupported(c, F_GetRealOutputDerivatives, "maxOutputDerivativeOrder=\"0\"");
}
static fmi2Status bridge_cancel_step(fmi2Component c) {
    return unsupported(c, F_CancelStep, "no asynchronous step (fmi2DoStep never returns fmi2Pending)");
}

/* -- status: what fmi2DoStep's fmi2Discard leaves to ask (FMI 2.0.x, section 4.2.3) ------------------------------- */

/* A status the slave does not have (no step is ever pending): fmi2Discard, as the standard says, after a line. */
static fmi2Status no_status(Instance *inst, Function f, const char *what) {
    log_format(inst, fmi2Discard, "logStatusDiscard", "%s: %s is not available: no step of this FMU is asynchronous",
               CALLS[f].name, what);
    return fmi2Discard;
}

static int kind_ok(fmi2StatusKind s) { return s >= fmi2DoStepStatus && s <= fmi2Terminated; }

static fmi2Status bridge_get_status(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    ENTER(F_GetStatus)
    NOT_NULL(F_GetStatus, value)
    if (!kind_ok(s)) return refuse(inst, F_GetStatus, "unknown fmi2StatusKind %d", (int)s);
    return no_status(inst, F_GetStatus, s == fmi2DoStepStatus ? "fmi2DoStepStatus" : "this status kind");
}

static fmi2Status bridge_get_real_status(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    ENTER(F_GetRealStatus)
    NOT_NULL(F_GetRealStatus, value)
    if (!kind_ok(s)) return refuse(inst, F_GetRealStatus, "unknown fmi2StatusKind %d", (int)s);
    if (s != fmi2LastSuccessfulTime) return no_status(inst, F_GetRealStatus, "a Real of this status kind");
    *value = inst->machine.time; /* the end of the last step completed, the start time before any */
    return fmi2OK;
}

static fmi2Status bridge_get_integer_status(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    ENTER(F_GetIntegerStatus)
    NOT_NULL(F_GetIntegerStatus, value)
    if (!kind_ok(s)) return refuse(inst, F_GetIntegerStatus, "unknown fmi2StatusKind %d", (int)s);
    return no_status(inst, F_GetIntegerStatus, "an Integer status");
}

static fmi2Status bridge_get_boolean_status(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    ENTER(F_GetBooleanStatus)
    NOT_NULL(F_GetBooleanStatus, value)
    if (!kind_ok(s)) return refuse(inst, F_GetBooleanStatus, "unknown fmi2StatusKind %d", (int)s);
    if (s != fmi2Terminated) return no_status(inst, F_GetBooleanStatus, "a Boolean of this status kind");
    *value = inst->machine.model_gave_up ? fmi2True : fmi2False;
    return fmi2OK;
}

static fmi2Status bridge_get_string_status(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    ENTER(F_GetStringStatus)
    NOT_NULL(F_GetStringStatus, value)
    if (!kind_ok(s)) return refuse(inst, F_GetStringStatus, "unknown fmi2StatusKind %d", (int)s);
    return no_status(inst, F_GetStringStatus, s == fmi2PendingStatus ? "fmi2PendingStatus" : "this status kind");
}

static int bridge_machine_of(fmi2Component c, unsigned *state, double *time, int *gave_up) {
    Instance *inst = registered(c);
    if (inst == NULL) return 0;
    *state = inst->machine.state;
    *time = inst->machine.time;
    *gave_up = inst->machine.model_gave_up;
    return 1;
}

static fmi2Status bridge_refuse_call(fmi2Component c, const char *message) {
    Instance *inst = registered(c);
    if (inst == NULL) return fmi2Error;
    inst->machine.state = Error; /* before the line, as refuse() */
    log_format(inst, fmi2Error, "logStatusError", "%s", message);
    return fmi2Error;
}

static const PhriBridgeTable TABLE = {
    .version = PHRI_BRIDGE_VERSION,
    .setDebugLogging = bridge_set_debug_logging,
    .instantiate = bridge_instantiate,
    .freeInstance = bridge_free_instance,
    .setupExperiment = bridge_setup_experiment,
    .enterInitializationMode = bridge_enter_initialization_mode,
    .exitInitializationMode = bridge_exit_initialization_mode,
    .terminate = bridge_terminate,
    .reset = bridge_reset,
    .getReal = bridge_get_real,
    .getInteger = bridge_get_integer,
    .getBoolean = bridge_get_boolean,
    .getString = bridge_get_string,
    .setReal = bridge_set_real,
    .setInteger = bridge_set_integer,
    .setBoolean = bridge_set_boolean,
    .setString = bridge_set_string,
    .getFMUstate = bridge_get_fmu_state,
    .setFMUstate = bridge_set_fmu_state,
    .freeFMUstate = bridge_free_fmu_state,
    .serializedFMUstateSize = bridge_serialized_size,
    .serializeFMUstate = bridge_serialize,
    .deSerializeFMUstate = bridge_deserialize,
    .getDirectionalDerivative = bridge_get_directional_derivative,
    .setRealInputDerivatives = bridge_set_real_input_derivatives,
    .getRealOutputDerivatives = bridge_get_real_output_derivatives,
    .doStep = bridge_do_step,
    .cancelStep = bridge_cancel_step,
    .getStatus = bridge_get_status,
    .getRealStatus = bridge_get_real_status,
    .getIntegerStatus = bridge_get_integer_status,
    .getBooleanStatus = bridge_get_boolean_status,
    .getStringStatus = bridge_get_string_status,
    .liveInstances = bridge_live_instances,
    .instantiate3 = bridge_instantiate3,
    .machineOf = bridge_machine_of,
    .refuseCall = bridge_refuse_call,
};

__attribute__((visibility("default"))) const PhriBridgeTable *phri_bridge_table(void) { return &TABLE; }
