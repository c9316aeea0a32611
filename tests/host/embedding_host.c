/* A host that links libpython but starts it only later, as tools with optional Python scripting do: it loads an FMU,
 * asks for an instance before its own Python runs, starts its Python (its own configuration, not isolated), runs
 * Python code, then instantiates the FMU from four threads at once (the GIL released) and from its own, steps it,
 * finalises Python with one instance still alive, asks for an instance again (there is no Python then), starts
 * Python a second time, finds the old instance refused, frees it, and uses the FMU again.
 *
 *   embedding_host DIR MODEL_IDENTIFIER GUID PYTHON_HOME OUTPUT_VR
 *
 * Prints what happened, one line per stage; exit 0 when the host's Python worked throughout and the FMU stepped.
 * With PHRI_FMU_START_HOST_PYTHON=1 the FMU starts the host's Python itself (the host then never starts it, as the
 * variable promises) and the host uses that interpreter through PyGILState_Ensure.
 */
#define _GNU_SOURCE
#include <Python.h>
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    char text[8192];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    printf("logged [%d] %s\n", (int)status, text);
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static fmi2InstantiateTYPE *instantiate;
static fmi2FreeInstanceTYPE *free_instance;
static fmi2SetupExperimentTYPE *setup;
static fmi2EnterInitializationModeTYPE *enter;
static fmi2ExitInitializationModeTYPE *exit_init;
static fmi2DoStepTYPE *do_step;
static fmi2GetRealTYPE *get_real;
static const char *guid, *resources;
static pthread_barrier_t together;

/* one instance made, initialised and stepped: 1 when all went well */
static int use_once(const char *name, fmi2Component *kept) {
    fmi2Component c = instantiate(name, fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
    int ok = c && !setup(c, fmi2False, 0, 0.0, fmi2False, 0.0) && !enter(c) && !exit_init(c) &&
             !do_step(c, 0.0, 1e-3, fmi2True);
    if (c && kept) *kept = c;
    else if (c) free_instance(c);
    return ok;
}

static void *thread_use(void *result) {
    pthread_barrier_wait(&together);
    *(int *)result = use_once("thread", NULL);
    return NULL;
}

static int start_python(const char *home) {
    PyConfig config;
    PyStatus status;
    PyConfig_InitPythonConfig(&config);
    config.parse_argv = 0;
    PyConfig_SetBytesString(&config, &config.home, home);
    status = Py_InitializeFromConfig(&config);
    PyConfig_Clear(&config);
    if (PyStatus_Exception(status)) return printf("the host could not start Python: %s\n", status.err_msg), 0;
    return 1;
}

static int run_python(const char *stage) {
    char code[512];
    snprintf(code, sizeof code,
             "import json, math, sys\n"
             "print('%s: host python works', json.dumps([round(math.pi, 6)]), 'site' in sys.modules, flush=True)\n",
             stage);
    return PyRun_SimpleString(code);
}

int main(int argc, char **argv) {
    char path[8192], resource_uri[8192];
    void *handle;
    fmi2Component kept = NULL;
    fmi2Component c;
    fmi2ValueReference vr;
    fmi2Real value = 0.0;
    int hosts_python = getenv("PHRI_FMU_START_HOST_PYTHON") == NULL;
    if (argc != 6) {
        fprintf(stderr, "usage: embedding_host DIR MODEL_IDENTIFIER GUID PYTHON_HOME OUTPUT_VR\n");
        return 2;
    }
    setvbuf(stdout, NULL, _IOLBF, 0);
    vr = (fmi2ValueReference)strtoul(argv[5], NULL, 10);
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    snprintf(resource_uri, sizeof resource_uri, "file://%s/resources", argv[1]);
    resources = resource_uri;
    guid = argv[3];
    handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (handle == NULL) return printf("dlopen failed: %s\n", dlerror()), 3;
    instantiate = dlsym(handle, "fmi2Instantiate");
    free_instance = dlsym(handle, "fmi2FreeInstance");
    setup = dlsym(handle, "fmi2SetupExperiment");
    enter = dlsym(handle, "fmi2EnterInitializationMode");
    exit_init = dlsym(handle, "fmi2ExitInitializationMode");
    do_step = dlsym(handle, "fmi2DoStep");
    get_real = dlsym(handle, "fmi2GetReal");

    c = instantiate("before", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
    printf("instance before the host starts Python: %s\n", c ? "yes" : "no");
    if (c) free_instance(c);
    if (hosts_python) { /* the host's own start of its Python, with its own configuration */
        pthread_t threads[4];
        int made[4] = {0};
        PyThreadState *main_state;
        if (!start_python(argv[4]) || run_python("after start") != 0) return 3;
        /* the first instances, from four threads at once, while the host's main thread has released the GIL */
        main_state = PyEval_SaveThread();
        pthread_barrier_init(&together, NULL, 4);
        for (int t = 0; t < 4; t++) pthread_create(&threads[t], NULL, thread_use, &made[t]);
        for (int t = 0; t < 4; t++) pthread_join(threads[t], NULL);
        PyEval_RestoreThread(main_state);
        printf("instances made from four threads at once: %d\n", made[0] + made[1] + made[2] + made[3]);
    } else {
        printf("the host leaves Python to the FMU\n");
    }
    c = instantiate("after", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
    printf("instance after the host starts Python: %s\n", c ? "yes" : "no");
    if (c == NULL || setup(c, fmi2False, 0, 0.0, fmi2False, 0.0) || enter(c) || exit_init(c) ||
        do_step(c, 0.0, 1e-3, fmi2True) || get_real(c, &vr, 1, &value))
        return printf("the FMU did not step\n"), 3;
    printf("stepped: output %.17g\n", value);
    free_instance(c);
    if (hosts_python) {
        if (run_python("after the FMU") != 0) return 3;
        if (!use_once("kept", &kept)) return printf("the kept instance did not step\n"), 3;
        printf("finalize: %d\n", Py_FinalizeEx()); /* with the kept instance alive */
        c = instantiate("finalised", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
        printf("instance after the host finalises Python: %s\n", c ? "yes" : "no");
        if (!start_python(argv[4]) || run_python("after a restart") != 0) return 3;
        printf("the kept instance steps after the restart: status %d\n", do_step(kept, 1e-3, 1e-3, fmi2True));
        free_instance(kept);
        c = instantiate("restarted", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
        if (c == NULL || setup(c, fmi2False, 0, 0.0, fmi2False, 0.0) || enter(c) || exit_init(c) ||
            do_step(c, 0.0, 1e-3, fmi2True) || get_real(c, &vr, 1, &value))
            return printf("the FMU did not step after the restart\n"), 3;
        printf("stepped after the restart: output %.17g\n", value);
        free_instance(c);
        printf("finalize again: %d\n", Py_FinalizeEx());
    } else {
        PyGILState_STATE gil = PyGILState_Ensure(); /* the interpreter the FMU started, shared as documented */
        int result = run_python("in the FMU interpreter");
        PyGILState_Release(gil);
        if (result != 0) return 3;
    }
    dlclose(handle);
    printf("done\n");
    return 0;
}
