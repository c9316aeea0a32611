/* The binary of every phri-cosim FMU (binaries/linux64/<modelIdentifier>.so): it finds a Python, starts it when the
 * process has none, and forwards the FMI 2.0 co-simulation calls to the FMU's Python bridge (phri_fmu_bridge.so
 * beside it), which runs the FMU's model in Python.
 *
 * It links no libpython and references no Python symbol: a host may dlopen it with RTLD_NOW | RTLD_LOCAL and nothing
 * preloaded. Python.h is included for the PyConfig structure only; every Python function is called through dlsym.
 *
 * Where the Python comes from, in this order (the README's "Using the FMUs in other tools"):
 *   1. the process's own interpreter, when one is running (Python hosts: fmpy, libcosimpy, ecospy), 3.11 or newer;
 *   2. $PHRI_FMU_PYTHON: a libpython3.X shared library, or a Python installation folder (its prefix); when it is
 *      set, it is the only candidate after 1, so that a Python asked for by name is never silently replaced;
 *      $PHRI_FMU_PYTHONHOME overrides the prefix whose lib/python3.X holds the standard library;
 *   3. the Python the FMU was built with, recorded in resources/phri_fmu.cfg;
 *   4. libpython3.X.so.1.0 on the dynamic loader's search path (a system Python).
 * X is the minor version this file was compiled for (its Python headers: the PyConfig layout). A Python started
 * here is isolated: no environment variables, no site-packages, no user site, no signal handlers, no bytecode
 * written; the FMUs need its standard library only. It is never finalised: hosts unload FMUs in any order, from any
 * thread, and finalising an interpreter that other code may still use is what crashed hosts at exit.
 *
 * All of this runs in the library's constructor, that is inside the host's dlopen: the dynamic loader holds its lock
 * while constructors run, so two FMUs loaded at once by two threads never start two interpreters. A failure is kept
 * and reported through the FMI logger by fmi2Instantiate, which then returns NULL.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <Python.h>

#include "phri_fmu_runtime.h"

#define ABI_STRING_(major, minor) #major "." #minor
#define ABI_STRING(major, minor) ABI_STRING_(major, minor)
#define PYTHON_ABI ABI_STRING(PY_MAJOR_VERSION, PY_MINOR_VERSION)
#define LIBPYTHON_SONAME "libpython" PYTHON_ABI ".so.1.0"
#if defined(__x86_64__)
#define MULTIARCH "x86_64-linux-gnu"
#elif defined(__aarch64__)
#define MULTIARCH "aarch64-linux-gnu"
#else
#define MULTIARCH "."
#endif

static char g_binaries[PATH_MAX];  /* this FMU's binaries/linux64 */
static char g_resources[PATH_MAX]; /* this FMU's resources, found from the library's own location */
static char g_problem[4096];       /* why this FMU cannot run here; empty when it can */
static void *g_bridge_handle;
static const PhriBridgeTable *g_bridge;

static void note(const char *format, ...) {
    size_t used = strlen(g_problem);
    va_list args;
    if (used + 3 >= sizeof g_problem) return;
    if (used) {
        strcpy(g_problem + used, "; ");
        used += 2;
    }
    va_start(args, format);
    vsnprintf(g_problem + used, sizeof g_problem - used, format, args);
    va_end(args);
}

static int is_file(const char *path) {
    struct stat info;
    return stat(path, &info) == 0 && S_ISREG(info.st_mode);
}

static int is_directory(const char *path) {
    struct stat info;
    return stat(path, &info) == 0 && S_ISDIR(info.st_mode);
}

/* "3.11.7 (main, ...)" → 3, 11 */
static int version_of(const char *text, int *major, int *minor) {
    return text != NULL && sscanf(text, "%d.%d", major, minor) == 2;
}

/* The prefix of a libpython path: what comes before its last "/lib/" (/usr/lib/x86_64-linux-gnu/... → /usr). */
static void prefix_of(const char *library, char *prefix, size_t size) {
    const char *cut = NULL, *found = library;
    while ((found = strstr(found, "/lib/")) != NULL) cut = found++;
    prefix[0] = '\0';
    if (cut != NULL && (size_t)(cut - library) < size) {
        memcpy(prefix, library, (size_t)(cut - library));
        prefix[cut - library] = '\0';
    }
}

static int has_standard_library(const char *home) {
    char landmark[PATH_MAX];
    snprintf(landmark, sizeof landmark, "%s/lib/python%s/os.py", home, PYTHON_ABI);
    return is_file(landmark);
}

/* Start the interpreter of the library `handle` (already global) with the standard library of `home`. */
static int start_python(void *handle, const char *home) {
#define FUNCTION(name) __typeof__(name) *p_##name = (__typeof__(name) *)dlsym(handle, #name)
    FUNCTION(PyConfig_InitIsolatedConfig);
    FUNCTION(PyConfig_SetBytesString);
    FUNCTION(PyConfig_Clear);
    FUNCTION(Py_InitializeFromConfig);
    FUNCTION(PyStatus_Exception);
    FUNCTION(PyEval_SaveThread);
#undef FUNCTION
    PyConfig config;
    PyStatus status;
    if (!p_PyConfig_InitIsolatedConfig || !p_PyConfig_SetBytesString || !p_PyConfig_Clear ||
        !p_Py_InitializeFromConfig || !p_PyStatus_Exception || !p_PyEval_SaveThread) {
        note("the Python library lacks the initialisation functions of Python %s", PYTHON_ABI);
        return 0;
    }
    p_PyConfig_InitIsolatedConfig(&config); /* ignores PYTHON* variables, no user site, safe sys.path */
    config.site_import = 0;                 /* no site-packages: the FMU needs the standard library only */
    config.install_signal_handlers = 0;     /* the host owns SIGINT */
    config.write_bytecode = 0;              /* never write into the FMU's folder */
    config.pathconfig_warnings = 0;
    config.parse_argv = 0;
    status = p_PyConfig_SetBytesString(&config, &config.home, home);
    if (!p_PyStatus_Exception(status)) status = p_Py_InitializeFromConfig(&config);
    p_PyConfig_Clear(&config);
    if (p_PyStatus_Exception(status)) {
        note("starting Python with its standard library in %s/lib/python%s failed: %s%s%s", home, PYTHON_ABI,
             status.func ? status.func : "", status.func ? ": " : "", status.err_msg ? status.err_msg : "unknown error");
        return 0;
    }
    p_PyEval_SaveThread(); /* the GIL is free for any thread; the bridge takes it with PyGILState_Ensure */
    return 1;
}

/* Try one libpython: open it, check its version, find its standard library, make it global, start it. Returns 1 when
 * Python runs, 0 when this candidate is not usable (the reason noted), -1 when starting it failed (stop looking: a
 * half-started interpreter cannot be replaced by another). */
static int try_library(const char *label, const char *library, const char *home_given) {
    char home[PATH_MAX];
    Dl_info where;
    int major, minor;
    const char *(*get_version)(void);
    void *handle = dlopen(library, RTLD_NOW | RTLD_LOCAL);
    if (handle == NULL) {
        note("%s: cannot load %s (%s)", label, library, dlerror());
        return 0;
    }
    get_version = (const char *(*)(void))dlsym(handle, "Py_GetVersion");
    if (get_version == NULL || !version_of(get_version(), &major, &minor)) {
        note("%s: %s is not a Python library", label, library);
        dlclose(handle);
        return 0;
    }
    if (major != PY_MAJOR_VERSION || minor != PY_MINOR_VERSION) {
        note("%s: %s is Python %d.%d, this FMU starts Python %s", label, library, major, minor, PYTHON_ABI);
        dlclose(handle);
        return 0;
    }
    if (home_given != NULL && home_given[0] != '\0') {
        snprintf(home, sizeof home, "%s", home_given);
    } else if (dladdr((void *)get_version, &where) && where.dli_fname != NULL) {
        prefix_of(where.dli_fname, home, sizeof home);
    } else {
        prefix_of(library, home, sizeof home);
    }
    if (!has_standard_library(home)) {
        note("%s: no standard library at %s/lib/python%s (set PHRI_FMU_PYTHONHOME to the Python's prefix)", label,
             home, PYTHON_ABI);
        dlclose(handle);
        return 0;
    }
    if (dlopen(library, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD) == NULL) { /* extension modules resolve against it */
        note("%s: cannot make %s global (%s)", label, library, dlerror());
        dlclose(handle);
        return 0;
    }
    return start_python(handle, home) ? 1 : -1; /* both handles are kept: Python stays loaded for good */
}

/* Find a Python (see the top of this file); on failure g_problem says what was looked for. */
static int find_python(void) {
    int (*is_initialized)(void) = (int (*)(void))dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    const char *(*get_version)(void) = (const char *(*)(void))dlsym(RTLD_DEFAULT, "Py_GetVersion");
    char config[PATH_MAX], recorded[PHRI_CONFIG_VALUE], recorded_home[PHRI_CONFIG_VALUE], library[PATH_MAX];
    const char *override = getenv("PHRI_FMU_PYTHON"), *override_home = getenv("PHRI_FMU_PYTHONHOME");
    Dl_info where;
    int major = 0, minor = 0, result;

    if (is_initialized != NULL && get_version != NULL && is_initialized()) {
        if (version_of(get_version(), &major, &minor) &&
            (major > PY_MAJOR_VERSION || (major == PY_MAJOR_VERSION && minor >= PY_MINOR_VERSION)))
            return 1;
        note("this process runs Python %d.%d; the FMU needs Python %s or newer", major, minor, PYTHON_ABI);
        return 0;
    }
    if (get_version != NULL && dladdr((void *)get_version, &where) && where.dli_fname != NULL) {
        /* a libpython is loaded but not running: start that one, there cannot be two */
        if ((result = try_library("the Python library already in this process", where.dli_fname, override_home)))
            return result > 0;
        return 0;
    }
    if (override != NULL && override[0] != '\0') {
        if (is_directory(override)) { /* a prefix: its lib/, or lib/<multiarch>/ as Debian puts it */
            const char *folders[] = {"lib", "lib/" MULTIARCH, "lib64"};
            for (size_t i = 0; i < sizeof folders / sizeof *folders; i++) {
                snprintf(library, sizeof library, "%s/%s/%s", override, folders[i], LIBPYTHON_SONAME);
                if (is_file(library)) break;
            }
            result = try_library("PHRI_FMU_PYTHON", library, override_home ? override_home : override);
        } else {
            result = try_library("PHRI_FMU_PYTHON", override, override_home);
        }
        return result > 0;
    } else {
        note("PHRI_FMU_PYTHON is not set");
    }
    snprintf(config, sizeof config, "%s/%s", g_resources, PHRI_CONFIG_FILE);
    if (phri_config_value(config, "libpython", recorded, sizeof recorded) && recorded[0] != '\0') {
        if (!phri_config_value(config, "python_home", recorded_home, sizeof recorded_home)) recorded_home[0] = '\0';
        if ((result = try_library("the Python recorded at build", recorded, override_home ? override_home : recorded_home)))
            return result > 0;
    } else {
        note("no Python recorded in %s", config);
    }
    if ((result = try_library("the system's Python", LIBPYTHON_SONAME, override_home))) return result > 0;
    return 0;
}

static void load_bridge(void) {
    char path[PATH_MAX];
    PhriBridgeTableFunction *table;
    snprintf(path, sizeof path, "%s/%s", g_binaries, PHRI_BRIDGE_FILE);
    g_bridge_handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (g_bridge_handle == NULL) {
        note("cannot load the FMU's Python bridge (%s)", dlerror());
        return;
    }
    table = (PhriBridgeTableFunction *)dlsym(g_bridge_handle, PHRI_BRIDGE_TABLE_SYMBOL);
    if (table == NULL) {
        note("%s has no %s", path, PHRI_BRIDGE_TABLE_SYMBOL);
        dlclose(g_bridge_handle);
        g_bridge_handle = NULL;
        return;
    }
    g_bridge = table();
}

__attribute__((constructor)) static void phri_loader_start(void) {
    Dl_info self;
    char *slash;
    if (!dladdr((void *)phri_loader_start, &self) || self.dli_fname == NULL ||
        realpath(self.dli_fname, g_binaries) == NULL) {
        note("cannot find the FMU's own folder");
        return;
    }
    if ((slash = strrchr(g_binaries, '/')) != NULL) *slash = '\0';            /* .../binaries/linux64 */
    snprintf(g_resources, sizeof g_resources, "%s/../../resources", g_binaries); /* .../resources */
    if (!find_python()) {
        char first[sizeof g_problem];
        snprintf(first, sizeof first, "%s", g_problem);
        g_problem[0] = '\0';
        note("no usable Python %s for this FMU; looked for: %s. Set PHRI_FMU_PYTHON to a libpython%s shared library "
             "or a Python %s installation folder", PYTHON_ABI, first, PYTHON_ABI, PYTHON_ABI);
        return;
    }
    g_problem[0] = '\0'; /* what did not fit before a usable candidate is no problem */
    load_bridge();
}

__attribute__((destructor)) static void phri_loader_stop(void) {
    /* the bridge holds no Python object after its last instance is freed; with instances alive it must stay */
    if (g_bridge_handle != NULL && g_bridge != NULL && g_bridge->liveInstances() == 0) dlclose(g_bridge_handle);
}

/* The FMI logger's message is a printf format: '%' in our text is doubled. */
static void log_problem(const fmi2CallbackFunctions *functions, fmi2String instanceName) {
    char escaped[2 * sizeof g_problem];
    size_t j = 0;
    if (functions == NULL || functions->logger == NULL) return;
    for (size_t i = 0; g_problem[i] != '\0' && j + 2 < sizeof escaped; i++) {
        if (g_problem[i] == '%') escaped[j++] = '%';
        escaped[j++] = g_problem[i];
    }
    escaped[j] = '\0';
    functions->logger(functions->componentEnvironment, instanceName ? instanceName : "", fmi2Error, "logStatusError",
                      escaped);
}

/* -- the FMI 2.0 co-simulation interface -------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    if (g_bridge == NULL) {
        if (g_problem[0] == '\0') note("the FMU's Python bridge is not loaded");
        log_problem(functions, instanceName);
        return NULL;
    }
    return g_bridge->instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn);
}

#define FORWARD(call) return g_bridge ? g_bridge->call : fmi2Error

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    FORWARD(setDebugLogging(c, on, n, categories));
}

void fmi2FreeInstance(fmi2Component c) {
    if (g_bridge) g_bridge->freeInstance(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    FORWARD(setupExperiment(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { FORWARD(enterInitializationMode(c)); }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { FORWARD(exitInitializationMode(c)); }
fmi2Status fmi2Terminate(fmi2Component c) { FORWARD(terminate(c)); }
fmi2Status fmi2Reset(fmi2Component c) { FORWARD(reset(c)); }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    FORWARD(getReal(c, vr, n, value));
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    FORWARD(getInteger(c, vr, n, value));
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    FORWARD(getBoolean(c, vr, n, value));
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    FORWARD(getString(c, vr, n, value));
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    FORWARD(setReal(c, vr, n, value));
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    FORWARD(setInteger(c, vr, n, value));
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    FORWARD(setBoolean(c, vr, n, value));
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    FORWARD(setString(c, vr, n, value));
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) { FORWARD(getFMUstate(c, state)); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) { FORWARD(setFMUstate(c, state)); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) { FORWARD(freeFMUstate(c, state)); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    FORWARD(serializedFMUstateSize(c, state, size));
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    FORWARD(serializeFMUstate(c, state, bytes, size));
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    FORWARD(deSerializeFMUstate(c, bytes, size, state));
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentTime, fmi2Real stepSize, fmi2Boolean noSetPrior) {
    FORWARD(doStep(c, currentTime, stepSize, noSetPrior));
}

/* What the model description does not offer (providesDirectionalDerivative, canInterpolateInputs, canRunAsynchronuously
 * are false, maxOutputDerivativeOrder 0): refused as the standard allows. */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    return fmi2Error;
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    return fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    return fmi2Error;
}
fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) { return fmi2Discard; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) { return fmi2Discard; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) { return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) { return fmi2Discard; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) { return fmi2Discard; }
