/* What the binary of every phri-cosim FMU does before its first FMI call: it finds a Python, starts it when the
 * process has none, and loads the FMU's Python bridge (phri_fmu_bridge.so beside it), which runs the FMU's model in
 * Python and keeps the FMI contract. Linked into both loaders: phri_fmu_loader.c (FMI 2.0,
 * binaries/linux64/<modelIdentifier>.so) and phri_fmu_loader3.c (FMI 3.0, binaries/x86_64-linux/<modelIdentifier>.so),
 * which export the FMI functions and forward them to the bridge.
 *
 * A loader links no libpython and references no Python symbol: a host may dlopen it with RTLD_NOW | RTLD_LOCAL and nothing
 * preloaded. Python.h is included for the PyConfig structure only; every Python function is called through dlsym.
 *
 * Where the Python comes from, in this order (docs/fmus-in-other-tools.md):
 *   1. the process's own interpreter, when one is running (Python hosts: fmpy, libcosimpy, ecospy), CPython 3.11 or
 *      newer (the bridge refuses a free-threaded or trace-refs build at instantiation);
 *   2. a libpython the process has loaded but not started (a tool that links Python for scripting it starts later):
 *      the FMU never starts it, since the host could not start it again itself (Py_Initialize would do nothing and
 *      its first Python call would crash). The FMU instantiates once the host has started it, and says so
 *      in one logged line before. PHRI_FMU_START_HOST_PYTHON=1 lets the FMU start it, for hosts that never will;
 *   3. $PHRI_FMU_PYTHON: a libpython3.X shared library in any folder, or a Python installation folder (its prefix);
 *      when it is set, it is the only candidate, so that a Python asked for by name is never silently replaced;
 *   4. libpython3.X.so.1.0 on the dynamic loader's search path (LD_LIBRARY_PATH, ld.so.cache: the system's Python).
 * No path recorded on the build machine is tried: there it could name a file another user can create here.
 * The standard library is that of the library's prefix: the first of the three folders above the library's real
 * path that holds lib/python3.X/os.py (never /), or $PHRI_FMU_PYTHONHOME. X is the minor version this file was
 * compiled for (its Python headers: the PyConfig layout). A Python started here is isolated: no environment
 * variables, no site-packages, no user site, no signal handlers, no bytecode written; the FMUs need its standard
 * library only. It is never
 * finalised: hosts unload FMUs in any order, from any thread, and finalising an interpreter that other code may still
 * use is what crashed hosts at exit.
 *
 * Cases 1, 3 and 4 run in the library's constructor, that is inside the host's dlopen: the dynamic loader holds its
 * lock while constructors run, so two FMUs loaded at once by two threads never start two interpreters. Case 2 waits
 * for instantiation. A failure is kept and reported through the FMI logger at instantiation (fmi2Instantiate,
 * fmi3InstantiateCoSimulation), which then returns NULL.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <Python.h>

#include "phri_fmu_python.h"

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

static char g_binaries[PATH_MAX]; /* this FMU's binaries/<platform> folder */
static char g_problem[PHRI_PROBLEM_SIZE];      /* why this FMU cannot run here; empty when it can */
static void *g_bridge_handle;
const PhriBridgeTable *g_bridge;
static void *g_hosts_python;      /* case 2: the host's libpython, not started yet */
static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;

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

/* The version of the libpython in `handle`: its Py_Version number (3.11 and newer), else its version text
 * ("3.10.13 (main, ...)"). Py_Version first: Py_GetVersion formats into one static buffer on every call, and two
 * loaders asking at once from two threads read each other's half-written text. */
static int version_of(void *handle, int *major, int *minor) {
    const unsigned long *number = (const unsigned long *)dlsym(handle, "Py_Version");
    const char *(*get_version)(void) = (const char *(*)(void))dlsym(handle, "Py_GetVersion");
    if (number != NULL) {
        *major = (int)((*number >> 24) & 0xff);
        *minor = (int)((*number >> 16) & 0xff);
        return 1;
    }
    return get_version != NULL && sscanf(get_version(), "%d.%d", major, minor) == 2; /* only older than 3.11 */
}

static int has_standard_library(const char *home) {
    char landmark[PATH_MAX];
    if (home[0] == '\0') return 0;
    snprintf(landmark, sizeof landmark, "%s/lib/python%s/os.py", strcmp(home, "/") ? home : "", PYTHON_ABI);
    return is_file(landmark);
}

/* The prefix of a libpython: of the three folders above its real path, the first that holds lib/python3.X/os.py
 * (/usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0 → /usr, /opt/py/lib/libpython3.11.so → /opt/py,
 * /opt/py/libpython3.11.so → /opt/py), or "". Never "/": on a merged-/usr system /lib/python3.X is the system's
 * standard library, whatever library this is (a Python installed with prefix / needs PHRI_FMU_PYTHONHOME=/). */
static void home_of(const char *library, char *home, size_t size) {
    char real[PATH_MAX], *slash;
    home[0] = '\0';
    if (realpath(library, real) == NULL) snprintf(real, sizeof real, "%s", library);
    for (int level = 0; level < 3 && (slash = strrchr(real, '/')) != NULL && slash != real; level++) {
        *slash = '\0';
        if (has_standard_library(real)) {
            snprintf(home, size, "%s", real);
            return;
        }
    }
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

static int wants_host_python_started(void) {
    const char *flag = getenv("PHRI_FMU_START_HOST_PYTHON");
    return flag != NULL && strcmp(flag, "1") == 0;
}

/* A libpython of the right version in `handle` is running: 1; loaded but not started: 0. */
static int is_running(void *handle) {
    int (*is_initialized)(void) = (int (*)(void))dlsym(handle, "Py_IsInitialized");
    return is_initialized != NULL && is_initialized();
}

enum { UNUSABLE = 0, RUNNING = 1, HOSTS_OWN = 2, RUNNING_UNUSABLE = 3, FAILED = -1 };

/* Try one libpython: open it, check its version, find its standard library, make it global, start it. Returns
 * RUNNING when Python runs, UNUSABLE when this candidate is not usable (the reason noted), HOSTS_OWN when the process
 * had it loaded but not started (the host's: see case 2), FAILED when starting it failed (stop looking: a
 * half-started interpreter cannot be replaced by another). */
static int try_library(const char *label, const char *library, const char *home_given) {
    char home[PATH_MAX];
    Dl_info where;
    int major, minor;
    const char *(*get_version)(void);
    const char *path;
    void *loaded = dlopen(library, RTLD_NOW | RTLD_NOLOAD), *handle;
    if (loaded != NULL && !is_running(loaded) && !wants_host_python_started()) {
        g_hosts_python = loaded; /* someone else's, loaded privately (a plugin's): the same as case 2 */
        return HOSTS_OWN;
    }
    handle = loaded ? loaded : dlopen(library, RTLD_NOW | RTLD_LOCAL);
    if (handle == NULL) {
        note("%s: cannot load %s (%s)", label, library, dlerror());
        return UNUSABLE;
    }
    get_version = (const char *(*)(void))dlsym(handle, "Py_GetVersion");
    if (get_version == NULL || !version_of(handle, &major, &minor)) {
        note("%s: %s is not a Python library", label, library);
        goto unusable;
    }
    if (major != PY_MAJOR_VERSION || minor != PY_MINOR_VERSION) {
        note("%s: %s is Python %d.%d, this FMU starts Python %s", label, library, major, minor, PYTHON_ABI);
        goto unusable;
    }
    path = dladdr((void *)get_version, &where) && where.dli_fname ? where.dli_fname : library;
    if (!is_running(handle)) { /* its standard library is found before anything is made global */
        if (home_given != NULL && home_given[0] != '\0') {
            snprintf(home, sizeof home, "%s", home_given);
        } else {
            home_of(path, home, sizeof home);
            if (home[0] == '\0') {
                note("%s: none of the three folders above %s holds a standard library (lib/python%s/os.py); set "
                     "PHRI_FMU_PYTHONHOME to the Python's prefix", label, path, PYTHON_ABI);
                goto unusable;
            }
        }
        if (!has_standard_library(home)) {
            note("%s: no standard library at %s/lib/python%s (set PHRI_FMU_PYTHONHOME to the Python's prefix)",
                 label, home, PYTHON_ABI);
            goto unusable;
        }
    }
    if (dlopen(library, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD) == NULL) { /* extension modules resolve against it */
        note("%s: cannot make %s global (%s)", label, library, dlerror());
        goto unusable;
    }
    if (is_running(handle)) return RUNNING; /* someone else's, started: use it */
    return start_python(handle, home) ? RUNNING : FAILED; /* the handles are kept: Python stays loaded for good */
unusable:
    dlclose(handle); /* nothing of a candidate that did not fit stays behind for the next FMU to find */
    return UNUSABLE;
}

/* The process's running Python (in `handle`) is one this FMU can use: 1; else 0 with the reason noted. */
static int usable_running(void *handle) {
    int major = 0, minor = 0;
    if (version_of(handle, &major, &minor) && major == PY_MAJOR_VERSION && minor >= PY_MINOR_VERSION) return 1;
    note("this process runs Python %d.%d; the FMU needs Python %s or newer", major, minor, PYTHON_ABI);
    return 0;
}

/* Find a Python (see the top of this file): RUNNING, HOSTS_OWN, or UNUSABLE/FAILED with g_problem saying what was
 * looked for. */
static int find_python(void) {
    const char *(*get_version)(void) = (const char *(*)(void))dlsym(RTLD_DEFAULT, "Py_GetVersion");
    char library[PATH_MAX];
    const char *override = getenv("PHRI_FMU_PYTHON"), *override_home = getenv("PHRI_FMU_PYTHONHOME");
    Dl_info where;
    int result;

    if (get_version != NULL && is_running(RTLD_DEFAULT))
        return usable_running(RTLD_DEFAULT) ? RUNNING : RUNNING_UNUSABLE; /* no other Python may run beside it */
    if (get_version != NULL && dladdr((void *)get_version, &where) && where.dli_fname != NULL) {
        /* a libpython is loaded but not running: the host's (case 2); there cannot be two in one process */
        if (!wants_host_python_started()) {
            g_hosts_python = dlopen(where.dli_fname, RTLD_NOW | RTLD_NOLOAD);
            if (g_hosts_python != NULL) return HOSTS_OWN;
        }
        result = try_library("the Python library already in this process", where.dli_fname, override_home);
        return result == UNUSABLE ? RUNNING_UNUSABLE : result; /* no other libpython may be loaded beside it */
    }
    if (override != NULL && override[0] != '\0') {
        if (is_directory(override)) { /* a prefix: its lib/, or lib/<multiarch>/ as Debian puts it */
            const char *folders[] = {"lib", "lib/" MULTIARCH, "lib64"};
            const char *names[] = {LIBPYTHON_SONAME, "libpython" PYTHON_ABI ".so"};
            for (size_t i = 0; i < sizeof folders / sizeof *folders; i++)
                for (size_t k = 0; k < sizeof names / sizeof *names; k++) {
                    snprintf(library, sizeof library, "%s/%s/%s", override, folders[i], names[k]);
                    if (is_file(library))
                        return try_library("PHRI_FMU_PYTHON", library, override_home ? override_home : override);
                }
            note("PHRI_FMU_PYTHON: no %s or libpython%s.so in %s/lib, %s/lib/%s or %s/lib64", LIBPYTHON_SONAME,
                 PYTHON_ABI, override, override, MULTIARCH, override);
            return UNUSABLE;
        }
        return try_library("PHRI_FMU_PYTHON", override, override_home);
    }
    note("PHRI_FMU_PYTHON is not set");
    return try_library("the system's Python", LIBPYTHON_SONAME, override_home);
}

/* With g_lock held, or in the constructor. */
static void load_bridge(void) {
    char path[PATH_MAX + 64];
    PhriBridgeTableFunction *table;
    snprintf(path, sizeof path, "%s/%s", g_binaries, PHRI_BRIDGE_FILE);
    g_bridge_handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (g_bridge_handle == NULL) {
        note("cannot load the FMU's Python bridge (%s)", dlerror());
        return;
    }
    table = (PhriBridgeTableFunction *)dlsym(g_bridge_handle, PHRI_BRIDGE_TABLE_SYMBOL);
    if (table == NULL || table()->version != PHRI_BRIDGE_VERSION) {
        note("%s is not the bridge of this FMU's loader (%s)", path, table ? "another version" : "no table");
        dlclose(g_bridge_handle);
        g_bridge_handle = NULL;
        return;
    }
    g_bridge = table();
}

__attribute__((constructor)) static void phri_loader_start(void) {
    Dl_info self;
    char *slash;
    int found;
    if (!dladdr((void *)phri_loader_start, &self) || self.dli_fname == NULL ||
        realpath(self.dli_fname, g_binaries) == NULL) {
        note("cannot find the FMU's own folder");
        return;
    }
    if ((slash = strrchr(g_binaries, '/')) != NULL) *slash = '\0'; /* .../binaries/<platform> */
    found = find_python();
    if (found == HOSTS_OWN) {
        g_problem[0] = '\0';
        return; /* instantiation looks again */
    }
    if (found == RUNNING_UNUSABLE) { /* the process's own Python is the only one an FMU may use there */
        char first[sizeof g_problem];
        snprintf(first, sizeof first, "%s", g_problem);
        g_problem[0] = '\0';
        note("no usable Python for this FMU: %s", first);
        return;
    }
    if (found != RUNNING) {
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

/* Case 2 at instantiation: the host's libpython, started by now? Then its interpreter is used. */
static void use_hosts_python_if_started(void) {
    const char *(*get_version)(void);
    Dl_info where;
    pthread_mutex_lock(&g_lock);
    if (g_bridge == NULL) {
        get_version = (const char *(*)(void))dlsym(g_hosts_python, "Py_GetVersion");
        g_problem[0] = '\0';
        if (!is_running(g_hosts_python)) {
            note("this process has %s loaded but has not started it: the FMU does not start a Python its host owns "
                 "(the host could not start it again). Start it before the FMU is instantiated, or set "
                 "PHRI_FMU_START_HOST_PYTHON=1 if the host never starts it",
                 get_version && dladdr((void *)get_version, &where) && where.dli_fname ? where.dli_fname
                                                                                       : "a Python library");
        } else if (usable_running(g_hosts_python)) {
            if (dladdr((void *)get_version, &where) && where.dli_fname != NULL)
                dlopen(where.dli_fname, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD); /* the bridge resolves against it */
            load_bridge();
        }
    }
    pthread_mutex_unlock(&g_lock);
}

const PhriBridgeTable *phri_bridge_to_instantiate(char *problem, size_t size) {
    const PhriBridgeTable *bridge;
    if (g_hosts_python != NULL) use_hosts_python_if_started();
    pthread_mutex_lock(&g_lock); /* another thread may be loading the bridge, and writing g_problem */
    bridge = g_bridge;
    if (bridge == NULL && g_problem[0] == '\0') note("the FMU's Python bridge is not loaded");
    snprintf(problem, size, "%s", g_problem);
    pthread_mutex_unlock(&g_lock);
    return bridge;
}
