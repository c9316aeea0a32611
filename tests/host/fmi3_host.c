/* A plain C FMI 3.0 co-simulation host, as tools written in C load FMUs: dlopen with RTLD_NOW | RTLD_LOCAL, the
 * functions by dlsym, nothing preloaded, no Python of its own. The tests run it in a clean environment. The FMI 3.0
 * sibling of fmi_host.c: a variable is a value reference and its number of values (VR:N; N is 1 for a scalar).
 *
 * It reads a script of commands, one per line ('#' starts a comment):
 *   load NAME DIR MODEL_IDENTIFIER         dlopen DIR/binaries/x86_64-linux/MODEL_IDENTIFIER.so
 *   unload NAME                            dlclose it
 *   instantiate INSTANCE NAME TOKEN        fmi3InstantiateCoSimulation (resources DIR/resources/, logging on)
 *   expect-no-instance INSTANCE NAME TOKEN it must fail (return NULL) after logging why
 *   float64 INSTANCE VR V [V ...]          fmi3SetFloat64 of one variable, its values
 *   int32|boolean INSTANCE VR V            fmi3SetInt32, fmi3SetBoolean
 *   string INSTANCE VR VALUE               fmi3SetString; the value is the rest of the line
 *   setup INSTANCE START STOP              fmi3EnterInitializationMode
 *   ready INSTANCE                         fmi3ExitInitializationMode
 *   inputs INSTANCE FILE                   per step, set these Float64 inputs: FILE's header "VR:N ...", one row per step
 *   connect FROM VR TO VR N                per step, copy a Float64 output of N values to an input (Jacobi)
 *   record INSTANCE VR:N [VR:N ...]        Float64 outputs written at every communication point
 *   run START STEP STEPS FILE              step every instantiated instance STEPS times, recording into FILE
 *   free INSTANCE                          fmi3Terminate, fmi3FreeInstance
 * Exit code 0 when every call returned fmi3OK, 3 otherwise (the failing call is printed), 2 for a bad script.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define MAX 64
#define MAX_VALUES 256

typedef struct {
    char name[128];
    char dir[4096];
    void *handle;
    fmi3InstantiateCoSimulationTYPE *instantiate;
    fmi3FreeInstanceTYPE *freeInstance;
    fmi3EnterInitializationModeTYPE *enterInitializationMode;
    fmi3ExitInitializationModeTYPE *exitInitializationMode;
    fmi3TerminateTYPE *terminate;
    fmi3SetFloat64TYPE *setFloat64;
    fmi3SetInt32TYPE *setInt32;
    fmi3SetBooleanTYPE *setBoolean;
    fmi3SetStringTYPE *setString;
    fmi3GetFloat64TYPE *getFloat64;
    fmi3DoStepTYPE *doStep;
} Fmu;

/* a list of variables, each VR:N, and their values side by side */
typedef struct {
    size_t n_vr, n_values;
    fmi3ValueReference vr[MAX_VALUES];
} List;

typedef struct {
    char name[128];
    Fmu *fmu;
    fmi3Instance instance;
    FILE *inputs;
    List input, record;
} Instance;

typedef struct {
    Instance *from, *to;
    fmi3ValueReference from_vr, to_vr;
    size_t n;
    double values[MAX_VALUES];
} Connection;

static Fmu fmus[MAX];
static Instance instances[MAX];
static Connection connections[MAX_VALUES];
static size_t n_fmus, n_instances, n_connections;
static int failed;
static int logged_errors;

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    if (status >= fmi3Error) logged_errors++;
    fprintf(stderr, "[%d %s] %s: %s\n", (int)status, category ? category : "", env ? (const char *)env : "",
            message);
}

static void check(fmi3Status status, const char *call, const char *instance) {
    if (status != fmi3OK) {
        fprintf(stderr, "fmi3_host: %s of %s returned status %d\n", call, instance, (int)status);
        failed = 1;
    }
}

static Fmu *find_fmu(const char *name) {
    for (size_t i = 0; i < n_fmus; i++)
        if (strcmp(fmus[i].name, name) == 0 && fmus[i].handle) return &fmus[i];
    fprintf(stderr, "fmi3_host: no loaded FMU %s\n", name);
    exit(2);
}

static Instance *find_instance(const char *name) {
    for (size_t i = 0; i < n_instances; i++)
        if (strcmp(instances[i].name, name) == 0 && instances[i].instance) return &instances[i];
    fprintf(stderr, "fmi3_host: no instance %s\n", name);
    exit(2);
}

#define SYMBOL(f, field, symbol)                                                         \
    if (((f)->field = dlsym((f)->handle, symbol)) == NULL) {                             \
        fprintf(stderr, "fmi3_host: %s has no %s\n", (f)->name, symbol);                 \
        exit(3);                                                                         \
    }

static void load(const char *name, const char *dir, const char *identifier) {
    char path[8192];
    Fmu *f = &fmus[n_fmus++];
    snprintf(f->name, sizeof f->name, "%s", name);
    snprintf(f->dir, sizeof f->dir, "%s", dir);
    snprintf(path, sizeof path, "%s/binaries/x86_64-linux/%s.so", dir, identifier);
    f->handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (f->handle == NULL) {
        fprintf(stderr, "fmi3_host: dlopen %s: %s\n", path, dlerror());
        exit(3);
    }
    SYMBOL(f, instantiate, "fmi3InstantiateCoSimulation")
    SYMBOL(f, freeInstance, "fmi3FreeInstance")
    SYMBOL(f, enterInitializationMode, "fmi3EnterInitializationMode")
    SYMBOL(f, exitInitializationMode, "fmi3ExitInitializationMode")
    SYMBOL(f, terminate, "fmi3Terminate")
    SYMBOL(f, setFloat64, "fmi3SetFloat64")
    SYMBOL(f, setInt32, "fmi3SetInt32")
    SYMBOL(f, setBoolean, "fmi3SetBoolean")
    SYMBOL(f, setString, "fmi3SetString")
    SYMBOL(f, getFloat64, "fmi3GetFloat64")
    SYMBOL(f, doStep, "fmi3DoStep")
}

static fmi3Instance instantiate(Instance *inst, const char *fmu_name, const char *token) {
    char resources[8192];
    inst->fmu = find_fmu(fmu_name);
    snprintf(resources, sizeof resources, "%s/resources/", inst->fmu->dir);
    return inst->fmu->instantiate(inst->name, token, resources, fmi3False, fmi3True, fmi3False, fmi3False, NULL, 0,
                                  inst->name, logger, NULL);
}

/* "VR:N" words from `cursor` on into `list` */
static void read_list(char *cursor, List *list) {
    char *token;
    for (; (token = strtok(cursor, " \t\n")) != NULL; cursor = NULL) {
        char *colon = strchr(token, ':');
        list->vr[list->n_vr++] = (fmi3ValueReference)strtoul(token, NULL, 10);
        list->n_values += colon ? strtoul(colon + 1, NULL, 10) : 1;
    }
}

static void read_inputs(Instance *inst) {
    char line[65536], *token, *cursor;
    size_t k = 0;
    double values[MAX_VALUES];
    if (inst->inputs == NULL) return;
    if (fgets(line, sizeof line, inst->inputs) == NULL) {
        fprintf(stderr, "fmi3_host: the inputs of %s ran out\n", inst->name);
        exit(2);
    }
    for (cursor = line; (token = strtok(cursor, " ,\t\n")) != NULL && k < inst->input.n_values; cursor = NULL)
        values[k++] = strtod(token, NULL);
    check(inst->fmu->setFloat64(inst->instance, inst->input.vr, inst->input.n_vr, values, inst->input.n_values),
          "fmi3SetFloat64", inst->name);
}

static void run(double start, double step, long steps, const char *file) {
    FILE *out = fopen(file, "w");
    double values[MAX_VALUES];
    fmi3Boolean event, terminate, early;
    fmi3Float64 last;
    if (out == NULL) {
        fprintf(stderr, "fmi3_host: cannot write %s\n", file);
        exit(2);
    }
    for (long n = 0; n <= steps && !failed; n++) {
        double t = start + n * step;
        for (size_t i = 0; i < n_connections; i++) { /* Jacobi: every connected output read, then every input set */
            Connection *c = &connections[i];
            if (!c->from->instance || !c->to->instance) continue; /* of instances freed before */
            check(c->from->fmu->getFloat64(c->from->instance, &c->from_vr, 1, c->values, c->n), "fmi3GetFloat64",
                  c->from->name);
        }
        for (size_t i = 0; i < n_connections; i++) {
            Connection *c = &connections[i];
            if (!c->from->instance || !c->to->instance) continue;
            check(c->to->fmu->setFloat64(c->to->instance, &c->to_vr, 1, c->values, c->n), "fmi3SetFloat64",
                  c->to->name);
        }
        for (size_t i = 0; i < n_instances; i++)
            if (instances[i].instance) read_inputs(&instances[i]);
        fprintf(out, "%.17g", t);
        for (size_t i = 0; i < n_instances; i++) {
            Instance *inst = &instances[i];
            if (!inst->instance || !inst->record.n_vr) continue;
            check(inst->fmu->getFloat64(inst->instance, inst->record.vr, inst->record.n_vr, values,
                                        inst->record.n_values), "fmi3GetFloat64", inst->name);
            for (size_t k = 0; k < inst->record.n_values; k++) fprintf(out, ",%.17g", values[k]);
        }
        fprintf(out, "\n");
        if (n == steps) break;
        for (size_t i = 0; i < n_instances && !failed; i++)
            if (instances[i].instance) {
                check(instances[i].fmu->doStep(instances[i].instance, t, step, fmi3True, &event, &terminate, &early,
                                               &last), "fmi3DoStep", instances[i].name);
                if (terminate) fprintf(stderr, "fmi3_host: %s asks to terminate\n", instances[i].name), failed = 1;
            }
    }
    fclose(out);
}

int main(int argc, char **argv) {
    char line[65536];
    FILE *script;
    if (argc != 2 || (script = fopen(argv[1], "r")) == NULL) {
        fprintf(stderr, "usage: fmi3_host SCRIPT\n");
        return 2;
    }
    while (fgets(line, sizeof line, script) != NULL && !failed) {
        char command[64] = "", a[4096] = "", b[4096] = "", c[4096] = "", d[4096] = "", e[64] = "";
        int fields;
        line[strcspn(line, "\n")] = '\0';
        if (line[0] == '#' || line[0] == '\0') continue;
        fields = sscanf(line, "%63s %4095s %4095s %4095s %4095s %63s", command, a, b, c, d, e);
        if (strcmp(command, "load") == 0 && fields == 4) {
            load(a, b, c);
        } else if (strcmp(command, "unload") == 0 && fields == 2) {
            Fmu *f = find_fmu(a);
            if (dlclose(f->handle) != 0) fprintf(stderr, "fmi3_host: dlclose %s: %s\n", a, dlerror()), failed = 1;
            f->handle = NULL;
        } else if ((strcmp(command, "instantiate") == 0 || strcmp(command, "expect-no-instance") == 0) &&
                   fields == 4) {
            Instance *inst = &instances[n_instances];
            int before = logged_errors, expected = command[0] == 'e';
            memset(inst, 0, sizeof *inst);
            snprintf(inst->name, sizeof inst->name, "%s", a);
            inst->instance = instantiate(inst, b, c);
            if (!expected) {
                n_instances++;
                if (inst->instance == NULL) fprintf(stderr, "fmi3_host: instantiating %s failed\n", a), failed = 1;
            } else if (inst->instance != NULL) {
                fprintf(stderr, "fmi3_host: %s was instantiated\n", a), failed = 1;
            } else if (logged_errors == before) {
                fprintf(stderr, "fmi3_host: %s failed without a message\n", a), failed = 1;
            } else {
                printf("no instance %s\n", a);
            }
        } else if (strcmp(command, "float64") == 0 && fields >= 4) {
            Instance *inst = find_instance(a);
            fmi3ValueReference vr = (fmi3ValueReference)strtoul(b, NULL, 10);
            double values[MAX_VALUES];
            size_t n = 0;
            char *cursor = line, *token;
            for (int skip = 0; skip < 3; skip++) { /* the values follow three words */
                cursor += strspn(cursor, " \t");
                cursor += strcspn(cursor, " \t");
            }
            for (; (token = strtok(cursor, " \t")) != NULL && n < MAX_VALUES; cursor = NULL)
                values[n++] = strtod(token, NULL);
            check(inst->fmu->setFloat64(inst->instance, &vr, 1, values, n), "fmi3SetFloat64", a);
        } else if (strcmp(command, "int32") == 0 && fields == 4) {
            Instance *inst = find_instance(a);
            fmi3ValueReference vr = (fmi3ValueReference)strtoul(b, NULL, 10);
            fmi3Int32 value = (fmi3Int32)strtol(c, NULL, 10);
            check(inst->fmu->setInt32(inst->instance, &vr, 1, &value, 1), "fmi3SetInt32", a);
        } else if (strcmp(command, "boolean") == 0 && fields == 4) {
            Instance *inst = find_instance(a);
            fmi3ValueReference vr = (fmi3ValueReference)strtoul(b, NULL, 10);
            fmi3Boolean value = strtol(c, NULL, 10) != 0;
            check(inst->fmu->setBoolean(inst->instance, &vr, 1, &value, 1), "fmi3SetBoolean", a);
        } else if (strcmp(command, "string") == 0 && fields >= 3) {
            Instance *inst = find_instance(a);
            fmi3ValueReference vr = (fmi3ValueReference)strtoul(b, NULL, 10);
            const char *rest = line;
            for (int skip = 0; skip < 3; skip++) {
                rest += strspn(rest, " \t");
                rest += strcspn(rest, " \t");
            }
            rest += strspn(rest, " \t");
            check(inst->fmu->setString(inst->instance, &vr, 1, &rest, 1), "fmi3SetString", a);
        } else if (strcmp(command, "setup") == 0 && fields == 4) {
            Instance *inst = find_instance(a);
            check(inst->fmu->enterInitializationMode(inst->instance, fmi3False, 0.0, strtod(b, NULL), fmi3True,
                                                     strtod(c, NULL)), "fmi3EnterInitializationMode", a);
        } else if (strcmp(command, "ready") == 0 && fields == 2) {
            Instance *inst = find_instance(a);
            check(inst->fmu->exitInitializationMode(inst->instance), "fmi3ExitInitializationMode", a);
        } else if (strcmp(command, "inputs") == 0 && fields == 3) {
            Instance *inst = find_instance(a);
            char header[65536];
            inst->inputs = fopen(b, "r");
            if (inst->inputs == NULL || fgets(header, sizeof header, inst->inputs) == NULL) {
                fprintf(stderr, "fmi3_host: cannot read %s\n", b);
                return 2;
            }
            read_list(header, &inst->input);
        } else if (strcmp(command, "connect") == 0 && fields == 6) {
            Connection *conn = &connections[n_connections++];
            conn->from = find_instance(a);
            conn->from_vr = (fmi3ValueReference)strtoul(b, NULL, 10);
            conn->to = find_instance(c);
            conn->to_vr = (fmi3ValueReference)strtoul(d, NULL, 10);
            conn->n = strtoul(e, NULL, 10);
        } else if (strcmp(command, "record") == 0 && fields >= 3) {
            Instance *inst = find_instance(a);
            char *cursor = line + strlen("record");
            cursor += strspn(cursor, " \t");
            cursor += strcspn(cursor, " \t"); /* the instance's name */
            read_list(cursor, &inst->record);
        } else if (strcmp(command, "run") == 0 && fields == 5) {
            run(strtod(a, NULL), strtod(b, NULL), strtol(c, NULL, 10), d);
        } else if (strcmp(command, "free") == 0 && fields == 2) {
            Instance *inst = find_instance(a);
            check(inst->fmu->terminate(inst->instance), "fmi3Terminate", a);
            inst->fmu->freeInstance(inst->instance);
            inst->instance = NULL;
            if (inst->inputs) fclose(inst->inputs), inst->inputs = NULL;
        } else {
            fprintf(stderr, "fmi3_host: cannot read the line '%s'\n", line);
            return 2;
        }
    }
    fclose(script);
    return failed ? 3 : 0;
}
