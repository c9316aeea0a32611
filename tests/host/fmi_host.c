/* A plain C FMI 2.0 co-simulation host, as tools written in C load FMUs: dlopen with RTLD_NOW | RTLD_LOCAL, the
 * functions by dlsym, nothing preloaded, no Python of its own. The tests run it in a clean environment.
 *
 * It reads a script of commands, one per line ('#' starts a comment):
 *   load NAME DIR MODEL_IDENTIFIER         dlopen DIR/binaries/linux64/MODEL_IDENTIFIER.so
 *   unload NAME                            dlclose it
 *   instantiate INSTANCE NAME GUID         fmi2Instantiate (co-simulation, resources DIR/resources, logging on)
 *   expect-no-instance INSTANCE NAME GUID  fmi2Instantiate must fail (return NULL) after logging why
 *   real|integer|boolean|string INSTANCE VR VALUE    fmi2Set*; a string value is the rest of the line
 *   setup INSTANCE START STOP              fmi2SetupExperiment, fmi2EnterInitializationMode
 *   ready INSTANCE                         fmi2ExitInitializationMode
 *   inputs INSTANCE FILE                   per step, set these Real inputs: FILE's header "vr vr ...", one row per step
 *   connect FROM VR TO VR                  per step, copy a Real output to a Real input (Jacobi: all read, then set)
 *   record INSTANCE VR [VR ...]            Real outputs written at every communication point
 *   run START STEP STEPS FILE              step every instantiated instance STEPS times, recording into FILE
 *   get INSTANCE VR                        print a Real
 *   free INSTANCE                          fmi2Terminate, fmi2FreeInstance
 * Exit code 0 when every call returned fmi2OK, 3 otherwise (the failing call is printed), 2 for a bad script.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MAX 64
#define MAX_VALUES 256

typedef struct {
    char name[128];
    char dir[4096];
    void *handle;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetBooleanTYPE *setBoolean;
    fmi2SetStringTYPE *setString;
    fmi2GetRealTYPE *getReal;
    fmi2DoStepTYPE *doStep;
} Fmu;

typedef struct {
    char name[128];
    Fmu *fmu;
    fmi2Component component;
    FILE *inputs;
    size_t n_inputs;
    fmi2ValueReference input_vr[MAX_VALUES];
    size_t n_record;
    fmi2ValueReference record_vr[MAX_VALUES];
} Instance;

typedef struct {
    Instance *from, *to;
    fmi2ValueReference from_vr, to_vr;
    double value;
} Connection;

static Fmu fmus[MAX];
static Instance instances[MAX];
static Connection connections[MAX_VALUES];
static size_t n_fmus, n_instances, n_connections;
static int failed;
static int logged_errors;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    char text[65536];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    if (status >= fmi2Error) logged_errors++;
    fprintf(stderr, "[%d %s] %s: %s\n", (int)status, category ? category : "", name ? name : "", text);
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static void check(fmi2Status status, const char *call, const char *instance) {
    if (status != fmi2OK) {
        fprintf(stderr, "fmi_host: %s of %s returned status %d\n", call, instance, (int)status);
        failed = 1;
    }
}

static Fmu *find_fmu(const char *name) {
    for (size_t i = 0; i < n_fmus; i++)
        if (strcmp(fmus[i].name, name) == 0 && fmus[i].handle) return &fmus[i];
    fprintf(stderr, "fmi_host: no loaded FMU %s\n", name);
    exit(2);
}

static Instance *find_instance(const char *name) {
    for (size_t i = 0; i < n_instances; i++)
        if (strcmp(instances[i].name, name) == 0 && instances[i].component) return &instances[i];
    fprintf(stderr, "fmi_host: no instance %s\n", name);
    exit(2);
}

#define SYMBOL(f, field, symbol)                                                         \
    if (((f)->field = dlsym((f)->handle, symbol)) == NULL) {                             \
        fprintf(stderr, "fmi_host: %s has no %s\n", (f)->name, symbol);                  \
        exit(3);                                                                         \
    }

static void load(const char *name, const char *dir, const char *identifier) {
    char path[8192];
    Fmu *f = &fmus[n_fmus++];
    snprintf(f->name, sizeof f->name, "%s", name);
    snprintf(f->dir, sizeof f->dir, "%s", dir);
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, identifier);
    f->handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (f->handle == NULL) {
        fprintf(stderr, "fmi_host: dlopen %s: %s\n", path, dlerror());
        exit(3);
    }
    SYMBOL(f, instantiate, "fmi2Instantiate")
    SYMBOL(f, freeInstance, "fmi2FreeInstance")
    SYMBOL(f, setupExperiment, "fmi2SetupExperiment")
    SYMBOL(f, enterInitializationMode, "fmi2EnterInitializationMode")
    SYMBOL(f, exitInitializationMode, "fmi2ExitInitializationMode")
    SYMBOL(f, terminate, "fmi2Terminate")
    SYMBOL(f, setReal, "fmi2SetReal")
    SYMBOL(f, setInteger, "fmi2SetInteger")
    SYMBOL(f, setBoolean, "fmi2SetBoolean")
    SYMBOL(f, setString, "fmi2SetString")
    SYMBOL(f, getReal, "fmi2GetReal")
    SYMBOL(f, doStep, "fmi2DoStep")
}

static fmi2Component instantiate(const char *instance, const char *fmu_name, const char *guid, Fmu **fmu) {
    char uri[8192];
    *fmu = find_fmu(fmu_name);
    snprintf(uri, sizeof uri, "file://%s/resources", (*fmu)->dir);
    return (*fmu)->instantiate(instance, fmi2CoSimulation, guid, uri, &callbacks, fmi2False, fmi2True);
}

static void read_inputs(Instance *inst) {
    char line[65536], *token, *cursor;
    size_t k = 0;
    double values[MAX_VALUES];
    if (inst->inputs == NULL) return;
    if (fgets(line, sizeof line, inst->inputs) == NULL) {
        fprintf(stderr, "fmi_host: the inputs of %s ran out\n", inst->name);
        exit(2);
    }
    for (cursor = line; (token = strtok(cursor, " ,\t\n")) != NULL && k < inst->n_inputs; cursor = NULL)
        values[k++] = strtod(token, NULL);
    check(inst->fmu->setReal(inst->component, inst->input_vr, inst->n_inputs, values), "fmi2SetReal", inst->name);
}

static void run(double start, double step, long steps, const char *file) {
    FILE *out = fopen(file, "w");
    double values[MAX_VALUES];
    if (out == NULL) {
        fprintf(stderr, "fmi_host: cannot write %s\n", file);
        exit(2);
    }
    for (long n = 0; n <= steps && !failed; n++) {
        double t = start + n * step;
        /* Jacobi: every connected output read, then every input set */
        for (size_t i = 0; i < n_connections; i++) {
            Connection *c = &connections[i];
            check(c->from->fmu->getReal(c->from->component, &c->from_vr, 1, &c->value), "fmi2GetReal", c->from->name);
        }
        for (size_t i = 0; i < n_connections; i++) {
            Connection *c = &connections[i];
            check(c->to->fmu->setReal(c->to->component, &c->to_vr, 1, &c->value), "fmi2SetReal", c->to->name);
        }
        for (size_t i = 0; i < n_instances; i++)
            if (instances[i].component) read_inputs(&instances[i]);
        fprintf(out, "%.17g", t);
        for (size_t i = 0; i < n_instances; i++) {
            Instance *inst = &instances[i];
            if (!inst->component || !inst->n_record) continue;
            check(inst->fmu->getReal(inst->component, inst->record_vr, inst->n_record, values), "fmi2GetReal", inst->name);
            for (size_t k = 0; k < inst->n_record; k++) fprintf(out, ",%.17g", values[k]);
        }
        fprintf(out, "\n");
        if (n == steps) break;
        for (size_t i = 0; i < n_instances && !failed; i++)
            if (instances[i].component)
                check(instances[i].fmu->doStep(instances[i].component, t, step, fmi2True), "fmi2DoStep",
                      instances[i].name);
    }
    fclose(out);
}

int main(int argc, char **argv) {
    char line[65536];
    FILE *script;
    if (argc != 2 || (script = fopen(argv[1], "r")) == NULL) {
        fprintf(stderr, "usage: fmi_host SCRIPT\n");
        return 2;
    }
    while (fgets(line, sizeof line, script) != NULL && !failed) {
        char command[64] = "", a[4096] = "", b[4096] = "", c[4096] = "", d[4096] = "";
        int fields;
        line[strcspn(line, "\n")] = '\0';
        if (line[0] == '#' || line[0] == '\0') continue;
        fields = sscanf(line, "%63s %4095s %4095s %4095s %4095s", command, a, b, c, d);
        if (strcmp(command, "load") == 0 && fields == 4) {
            load(a, b, c);
        } else if (strcmp(command, "unload") == 0 && fields == 2) {
            Fmu *f = find_fmu(a);
            if (dlclose(f->handle) != 0) fprintf(stderr, "fmi_host: dlclose %s: %s\n", a, dlerror()), failed = 1;
            f->handle = NULL;
        } else if (strcmp(command, "instantiate") == 0 && fields == 4) {
            Instance *inst = &instances[n_instances++];
            memset(inst, 0, sizeof *inst);
            snprintf(inst->name, sizeof inst->name, "%s", a);
            inst->component = instantiate(a, b, c, &inst->fmu);
            if (inst->component == NULL) fprintf(stderr, "fmi_host: fmi2Instantiate of %s failed\n", a), failed = 1;
        } else if (strcmp(command, "expect-no-instance") == 0 && fields == 4) {
            Fmu *fmu;
            int before = logged_errors;
            if (instantiate(a, b, c, &fmu) != NULL) fprintf(stderr, "fmi_host: %s was instantiated\n", a), failed = 1;
            else if (logged_errors == before) fprintf(stderr, "fmi_host: %s failed without a message\n", a), failed = 1;
            else printf("no instance %s\n", a);
        } else if (strcmp(command, "real") == 0 && fields == 4) {
            Instance *inst = find_instance(a);
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(b, NULL, 10);
            double value = strtod(c, NULL);
            check(inst->fmu->setReal(inst->component, &vr, 1, &value), "fmi2SetReal", a);
        } else if (strcmp(command, "integer") == 0 && fields == 4) {
            Instance *inst = find_instance(a);
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(b, NULL, 10);
            fmi2Integer value = (fmi2Integer)strtol(c, NULL, 10);
            check(inst->fmu->setInteger(inst->component, &vr, 1, &value), "fmi2SetInteger", a);
        } else if (strcmp(command, "boolean") == 0 && fields == 4) {
            Instance *inst = find_instance(a);
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(b, NULL, 10);
            fmi2Boolean value = (fmi2Boolean)(strtol(c, NULL, 10) != 0);
            check(inst->fmu->setBoolean(inst->component, &vr, 1, &value), "fmi2SetBoolean", a);
        } else if (strcmp(command, "string") == 0 && fields >= 3) {
            Instance *inst = find_instance(a);
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(b, NULL, 10);
            const char *rest = line;
            for (int skip = 0; skip < 3; skip++) { /* the value is the rest of the line after three words */
                rest += strspn(rest, " \t");
                rest += strcspn(rest, " \t");
            }
            rest += strspn(rest, " \t");
            check(inst->fmu->setString(inst->component, &vr, 1, &rest), "fmi2SetString", a);
        } else if (strcmp(command, "setup") == 0 && fields == 4) {
            Instance *inst = find_instance(a);
            check(inst->fmu->setupExperiment(inst->component, fmi2False, 0.0, strtod(b, NULL), fmi2True,
                                             strtod(c, NULL)), "fmi2SetupExperiment", a);
            check(inst->fmu->enterInitializationMode(inst->component), "fmi2EnterInitializationMode", a);
        } else if (strcmp(command, "ready") == 0 && fields == 2) {
            Instance *inst = find_instance(a);
            check(inst->fmu->exitInitializationMode(inst->component), "fmi2ExitInitializationMode", a);
        } else if (strcmp(command, "inputs") == 0 && fields == 3) {
            Instance *inst = find_instance(a);
            char header[65536], *token, *cursor;
            inst->inputs = fopen(b, "r");
            if (inst->inputs == NULL || fgets(header, sizeof header, inst->inputs) == NULL) {
                fprintf(stderr, "fmi_host: cannot read %s\n", b);
                return 2;
            }
            for (cursor = header; (token = strtok(cursor, " ,\t\n")) != NULL; cursor = NULL)
                inst->input_vr[inst->n_inputs++] = (fmi2ValueReference)strtoul(token, NULL, 10);
        } else if (strcmp(command, "connect") == 0 && fields == 5) {
            Connection *conn = &connections[n_connections++];
            conn->from = find_instance(a);
            conn->from_vr = (fmi2ValueReference)strtoul(b, NULL, 10);
            conn->to = find_instance(c);
            conn->to_vr = (fmi2ValueReference)strtoul(d, NULL, 10);
        } else if (strcmp(command, "record") == 0 && fields >= 3) {
            Instance *inst = find_instance(a);
            char *token, *cursor = line + strlen("record");
            int skipped = 0;
            for (; (token = strtok(cursor, " \t")) != NULL; cursor = NULL)
                if (skipped++) inst->record_vr[inst->n_record++] = (fmi2ValueReference)strtoul(token, NULL, 10);
        } else if (strcmp(command, "run") == 0 && fields == 5) {
            run(strtod(a, NULL), strtod(b, NULL), strtol(c, NULL, 10), d);
        } else if (strcmp(command, "get") == 0 && fields == 3) {
            Instance *inst = find_instance(a);
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(b, NULL, 10);
            double value = 0.0;
            check(inst->fmu->getReal(inst->component, &vr, 1, &value), "fmi2GetReal", a);
            printf("%s %u %.17g\n", a, vr, value);
        } else if (strcmp(command, "free") == 0 && fields == 2) {
            Instance *inst = find_instance(a);
            check(inst->fmu->terminate(inst->component), "fmi2Terminate", a);
            inst->fmu->freeInstance(inst->component);
            inst->component = NULL;
            if (inst->inputs) fclose(inst->inputs), inst->inputs = NULL;
        } else {
            fprintf(stderr, "fmi_host: cannot read the line '%s'\n", line);
            return 2;
        }
    }
    fclose(script);
    return failed ? 3 : 0;
}
