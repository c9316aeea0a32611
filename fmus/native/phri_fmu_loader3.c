/* The binary of every phri-cosim FMI 3.0 FMU (binaries/x86_64-linux/<modelIdentifier>.so): the FMI 3.0
 * co-simulation interface, on the same Python bridge as the FMI 2.0 FMUs (phri_fmu_bridge.so beside it, loaded by
 * phri_fmu_python.c, linked in). It references no Python symbol.
 *
 * An FMI 3.0 instance is a 2.0 instance of the bridge plus what 3.0 adds; there is one state machine, the bridge's,
 * read here through machineOf. What this file does:
 *   - the state table of FMI 3.0 co-simulation (FMI 3.0.1, section 4.3, for the states this FMU has: Instantiated,
 *     Initialization Mode, Step Mode, Terminated; no Configuration, Event, Intermediate Update or Reconfiguration
 *     Mode, since the model description declares no structural parameter, hasEventMode="false" and
 *     providesIntermediateUpdate="false"): a call its state does not allow returns fmi3Error after one logged line;
 *     the getters also read start values in Instantiated (FMI 3.0.1, 2.3.2);
 *   - arrays: an FMI 3.0 variable is one value reference for all its elements, which the 2.0 bridge knows one value
 *     reference each; resources/phri_fmu3.map (written by fmus/build.py from PhriSlave.fmi3_variables, the same
 *     declarations as the model description) says which. nValues must be the sum of the variables' sizes;
 *   - the independent variable `time` (value reference 0), read from the bridge's clock;
 *   - the functions of what the FMU does not have (Model Exchange, Scheduled Execution, clocks, Event Mode,
 *     derivatives, Float32 and other integer types): fmi3Error after a line that names what the model description
 *     says, never a crash;
 *   - the log: the bridge logs through an FMI 2.0 logger, in FMI 3.0's words for this loader's instances (WORDS3);
 *     this file passes its lines on to fmi3LogMessageCallback with the name of the FMI 3.0 function in place of the
 *     2.0 one and '%%' made '%' ('##' stays: FMI 3.0's escape of '#'), and says the lines of a discarded step with
 *     the step's status, fmi3Discard. With loggingOn false (and until fmi3SetDebugLogging switches a category on)
 *     the callback is never called, errors included: FMI 3.0.1, 2.3.1, "any logging is disabled and the logMessage
 *     callback function must not be called".
 * Everything else (values: NaN, min and max, causality and variability; the step's arguments; FMU states) is checked
 * by the bridge, as for a 2.0 FMU. resources/phri_fmu3.map is read strictly: a line that is not what the build
 * writes refuses the instance in one line.
 */
#include <ctype.h>
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-const-variable" /* the 2.0 call table: the bridge's */
#include "phri_fmu_contract.h"
#pragma GCC diagnostic pop
#include "phri_fmu_python.h"
#include "phri_fmu_registry.h"

#define MAP_FILE "phri_fmu3.map"
#define TIME_TYPE 't' /* in the map: the independent variable, answered here */

/* -- the FMI 3.0 states, as the bridge's (phri_fmu_contract.h) ---------------------------------------------------- */

#define READABLE3 (InitializationMode | StepComplete | StepFailed | Terminated | Error)
/* fmi3Get{VariableType}: also in Instantiated, of the variables with a start value (FMI 3.0.1, 2.3.2: "get variable
 * start values"; the bridge refuses the others there) */
#define GETTABLE3 (Instantiated | READABLE3)
#define WRITABLE3 (Instantiated | InitializationMode | StepComplete)
#define ANY3 (Instantiated | InitializationMode | StepComplete | StepFailed | Terminated | Error)

/* -- instances ------------------------------------------------------------------------------------------------- */

typedef struct {
    fmi3ValueReference vr;
    char type; /* r Float64, i Int32, b Boolean, s String, t the independent variable (Float64) */
    size_t n;  /* elements */
    fmi2ValueReference *elements; /* the bridge's value reference of each element */
    char *name;
} Variable3;

/* a list of FMI 3.0 value references of one type and direction, and the bridge's list it becomes */
typedef struct {
    size_t n3, n2;
    fmi3ValueReference *vr3;
    fmi2ValueReference *vr2;
    size_t n_time; /* how often the list names the independent variable */
} Plan;

/* A line the bridge logged during fmi3DoStep, held until the step's status is known. */
typedef struct {
    fmi3Status status;
    char *category, *text;
} Held;

typedef struct {
    fmi2Component inner; /* the bridge's instance */
    char *name;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
    int quiet; /* being instantiated with loggingOn false: nothing is said (FMI 3.0.1, 2.3.1) */
    const char *calling; /* the FMI 3.0 function the bridge is running: its lines are renamed to it */
    int holding;         /* fmi3DoStep runs: the bridge's lines wait for its status */
    Held *held;
    size_t n_held;
    Variable3 *variables; /* by value reference: variables[vr], NULL where there is none */
    size_t n_variables;
    Plan get64, set64;
} Instance3;

static Registry g_instances = REGISTRY_INIT;

/* The instance `instance` if made here and not freed, else NULL (never dereferenced). */
static Instance3 *registered3(fmi3Instance instance) { return registry_find(&g_instances, instance); }

static void clear_plan(Plan *plan) {
    free(plan->vr3);
    free(plan->vr2);
    memset(plan, 0, sizeof *plan);
}

static void say_held(Instance3 *w, fmi3Status status);

static void free3(Instance3 *w) {
    for (size_t i = 0; i < w->n_variables; i++) {
        free(w->variables[i].elements);
        free(w->variables[i].name);
    }
    free(w->variables);
    clear_plan(&w->get64);
    clear_plan(&w->set64);
    w->log_message = NULL; /* what is still held is not said */
    say_held(w, fmi3OK);
    free(w->name);
    free(w);
}

/* -- the log ----------------------------------------------------------------------------------------------------- */

static void say(fmi3LogMessageCallback log_message, fmi3InstanceEnvironment environment, fmi3Status status,
                const char *category, const char *format, ...) __attribute__((format(printf, 5, 6)));
static void say(fmi3LogMessageCallback log_message, fmi3InstanceEnvironment environment, fmi3Status status,
                const char *category, const char *format, ...) {
    char text[2 * PHRI_PROBLEM_SIZE], escaped[4 * PHRI_PROBLEM_SIZE];
    size_t j = 0;
    va_list args;
    if (log_message == NULL) return;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    for (size_t i = 0; text[i] != '\0' && j + 2 < sizeof escaped; i++) { /* '#' is FMI 3.0's escape: '##' */
        if (text[i] == '#') escaped[j++] = '#';
        escaped[j++] = text[i];
    }
    escaped[j] = '\0';
    log_message(environment, status, category, escaped);
}

/* The bridge's FMI 2.0 logger: its line to the FMI 3.0 callback. The bridge speaks FMI 3.0's words to this loader's
 * instances (WORDS3), but its lines start with the name of the FMI 2.0 function it runs: that becomes the FMI 3.0
 * function being run. FMI 2.0's logger takes a printf format, so the bridge doubles '%'; FMI 3.0's does not, so '%%'
 * is made '%' again. '#' stays doubled: FMI 3.0 too reserves '#' for value references (#17#). */
static void relay(fmi2ComponentEnvironment environment, fmi2String instanceName, fmi2Status status,
                  fmi2String category, fmi2String message, ...) {
    Instance3 *w = environment;
    size_t length = message ? strlen(message) : 0, j = 0, skip = 0;
    char *text;
    if (w == NULL || w->log_message == NULL || message == NULL || w->quiet) return;
    if (w->calling != NULL && strncmp(message, "fmi2", 4) == 0)
        while (isalnum((unsigned char)message[skip])) skip++;
    text = malloc(length + (skip ? strlen(w->calling) : 0) + 1);
    if (text == NULL) return;
    if (skip) j = (size_t)sprintf(text, "%s", w->calling);
    for (size_t i = skip; i < length; i++) {
        text[j++] = message[i];
        if (message[i] == '%' && message[i + 1] == '%') i++;
    }
    text[j] = '\0';
    if (w->holding) { /* fmi3DoStep: said with the step's status once it is known */
        Held *grown = realloc(w->held, (w->n_held + 1) * sizeof *grown);
        char *kind = strdup(category ? category : "");
        if (grown != NULL && kind != NULL) {
            w->held = grown;
            w->held[w->n_held++] = (Held){status > fmi2Fatal ? fmi3OK : (fmi3Status)status, kind, text};
            return;
        }
        if (grown != NULL) w->held = grown;
        free(kind);
    }
    w->log_message(w->environment, status > fmi2Fatal ? fmi3OK : (fmi3Status)status, category, text);
    free(text);
    (void)instanceName;
}

/* Say the lines held during a step. FMI 3.0 (2.3.1): a function that does not return fmi3OK says why with its
 * status; the bridge logs the model's failure as an error, which for a discarded step is said as fmi3Discard. */
static void say_held(Instance3 *w, fmi3Status status) {
    /* taken out of the instance first: the logger may call the FMU again (its lines are then said at once), or free
       the instance */
    Held *held = w->held;
    size_t n = w->n_held;
    fmi3LogMessageCallback log_message = w->log_message;
    fmi3InstanceEnvironment environment = w->environment;
    w->held = NULL;
    w->n_held = 0;
    w->holding = 0;
    for (size_t i = 0; i < n; i++) {
        fmi3Status said = status == fmi3Discard && held[i].status == fmi3Error ? fmi3Discard : held[i].status;
        if (log_message != NULL) log_message(environment, said, held[i].category, held[i].text);
        free(held[i].category);
        free(held[i].text);
    }
    free(held);
}

/* Refuse the call: one line naming the function and why, the instance in the error state. */
static fmi3Status refuse3(Instance3 *w, const char *function, const char *format, ...)
    __attribute__((format(printf, 3, 4)));
static fmi3Status refuse3(Instance3 *w, const char *function, const char *format, ...) {
    char reason[1536], line[1700];
    va_list args;
    va_start(args, format);
    vsnprintf(reason, sizeof reason, format, args);
    va_end(args);
    snprintf(line, sizeof line, "%s: %s", function, reason);
    w->calling = NULL;
    g_bridge->refuseCall(w->inner, line);
    return fmi3Error;
}

/* Forward a bridge call for `function`: its lines renamed to it. */
#define CALL(w, function, call) ((w)->calling = (function), finish((w), (fmi3Status)g_bridge->call))
static fmi3Status finish(Instance3 *w, fmi3Status status) {
    w->calling = NULL;
    return status;
}

static unsigned state_of(Instance3 *w, double *time, int *gave_up) {
    unsigned state = 0;
    double t = 0.0;
    int g = 0;
    g_bridge->machineOf(w->inner, &state, &t, &g);
    if (time) *time = t;
    if (gave_up) *gave_up = g;
    return state;
}

static fmi3Status refuse_state3(Instance3 *w, const char *function, unsigned allowed) {
    char list[512] = "";
    for (unsigned bit = Instantiated; bit <= Error; bit <<= 1) {
        if (!(allowed & bit) || !(ANY3 & bit)) continue;
        if (list[0]) strncat(list, ", ", sizeof list - strlen(list) - 1);
        strncat(list, state_name3(bit), sizeof list - strlen(list) - 1);
    }
    return refuse3(w, function, "not allowed in state '%s' (allowed in: %s)", state_name3(state_of(w, NULL, NULL)),
                   list);
}

/* Start of every function on an instance: one of ours, in a state the table allows. */
#define ENTER3(name, allowed)                                                  \
    static const char *const function = #name;                                 \
    Instance3 *w = registered3(instance);                                      \
    if (w == NULL || g_bridge == NULL) return fmi3Error;                       \
    if (!(state_of(w, NULL, NULL) & (allowed))) return refuse_state3(w, function, (allowed));

#define NOT_NULL3(pointer) \
    if ((pointer) == NULL) return refuse3(w, function, "argument %s is NULL", #pointer);

/* -- the variables: resources/phri_fmu3.map -------------------------------------------------------------------- */

/* The unsigned decimal number at *cursor, after blanks (no sign): 1 and the cursor past it, or 0. */
static int number_at(char **cursor, unsigned long *value, unsigned long limit) {
    char *end;
    *cursor += strspn(*cursor, " \t");
    if (!isdigit((unsigned char)**cursor)) return 0;
    *value = strtoul(*cursor, &end, 10);
    *cursor = end;
    return *value < limit && (*end == ' ' || *end == '\t');
}

/* Each line: "vr type n element1 ... elementN name", as fmus/description3.py writes it; anything else is refused.
 * Returns NULL, or why the file cannot be read. */
static const char *read_map(Instance3 *w, const char *resources, char *why, size_t size) {
    char path[PATH_MAX + 64], line[65536];
    FILE *file;
    size_t length = strlen(resources), number = 0;
    snprintf(path, sizeof path, "%s%s%s", resources, length && resources[length - 1] == '/' ? "" : "/", MAP_FILE);
    if ((file = fopen(path, "r")) == NULL) {
        snprintf(why, size, "cannot read %s (the resource path must be the FMU's resources folder)", path);
        return why;
    }
    why[0] = '\0';
    while (!why[0] && fgets(line, sizeof line, file) != NULL) {
        char *cursor = line, type, *name;
        unsigned long vr, n, element;
        Variable3 *v;
        int ok;
        number++;
        if (strchr(line, '\n') == NULL && !feof(file)) {
            snprintf(why, size, "%s: line %zu is longer than %zu bytes", path, number, sizeof line - 1);
            break;
        }
        if (line[0] == '#' || line[0] == '\n') continue;
        ok = number_at(&cursor, &vr, MAX_VALUE_REFERENCE);
        cursor += strspn(cursor, " \t");
        type = *cursor;
        ok = ok && type != '\0' && strchr("ribst", type) != NULL && (cursor[1] == ' ' || cursor[1] == '\t');
        cursor += ok ? 1 : 0;
        ok = ok && number_at(&cursor, &n, MAX_VALUES + 1) && n > 0;
        if (ok && vr >= w->n_variables) {
            Variable3 *grown = realloc(w->variables, (vr + 1) * sizeof *grown);
            if (grown == NULL) {
                snprintf(why, size, "out of memory reading %s", path);
                break;
            }
            memset(grown + w->n_variables, 0, (vr + 1 - w->n_variables) * sizeof *grown);
            w->variables = grown;
            w->n_variables = vr + 1;
        }
        v = ok ? &w->variables[vr] : NULL;
        if (ok && (v->n || (v->elements = malloc(n * sizeof *v->elements)) == NULL)) {
            snprintf(why, size, "%s: line %zu: value reference %lu twice, or out of memory", path, number, vr);
            break;
        }
        for (size_t k = 0; ok && k < n; k++) {
            ok = number_at(&cursor, &element, MAX_VALUE_REFERENCE);
            v->elements[k] = (fmi2ValueReference)element;
        }
        name = cursor + strspn(cursor, " \t");
        name[strcspn(name, "\r\n")] = '\0';
        if (!ok || name[0] == '\0' || strpbrk(name, " \t") != NULL) {
            snprintf(why, size, "%s: line %zu is not 'vr type n element... name': '%.200s'", path, number, line);
            break;
        }
        v->vr = (fmi3ValueReference)vr;
        v->type = type;
        v->n = n;
        v->name = strdup(name);
    }
    fclose(file);
    if (!why[0] && w->n_variables == 0) snprintf(why, size, "%s names no variable", path);
    return why[0] ? why : NULL;
}

static const Variable3 *variable3(const Instance3 *w, fmi3ValueReference vr) {
    return vr < w->n_variables && w->variables[vr].n ? &w->variables[vr] : NULL;
}

static const char *type_name3(char type) {
    switch (type) {
    case 'r': case 't': return "Float64";
    case 'i': return "Int32";
    case 'b': return "Boolean";
    default: return "String";
    }
}

/* Check the list `vr` of type `type` ('r' takes the time too) and nValues; the bridge's value references in `plan`
 * (a plan kept in the instance serves the same list again unchecked). Returns 1, or 0 after refusing the call. */
static int plan_of(Instance3 *w, const char *function, char type, const fmi3ValueReference vr[], size_t nvr,
                   size_t nValues, Plan *plan) {
    size_t total = 0;
    if (plan->vr3 != NULL && plan->n3 == nvr && memcmp(plan->vr3, vr, nvr * sizeof *vr) == 0) {
        if (nValues == plan->n2 + plan->n_time) return 1;
        refuse3(w, function, "nValues is %zu, but the %zu variables have %zu values", nValues, nvr,
                plan->n2 + plan->n_time);
        return 0;
    }
    if (nvr > MAX_VALUES) {
        refuse3(w, function, "%zu value references in one call: more than the %u this FMU takes", nvr, MAX_VALUES);
        return 0;
    }
    for (size_t i = 0; i < nvr; i++) {
        const Variable3 *v = variable3(w, vr[i]);
        if (v == NULL) {
            refuse3(w, function, "value reference %u (valueReferences[%zu]) is not a variable of this FMU", vr[i], i);
            return 0;
        }
        if (v->type != type && !(type == 'r' && v->type == TIME_TYPE)) {
            refuse3(w, function, "value reference %u (%s) is of type %s, not %s", vr[i], v->name, type_name3(v->type),
                    type_name3(type));
            return 0;
        }
        total += v->n;
    }
    if (nValues != total) {
        refuse3(w, function, "nValues is %zu, but the %zu variables have %zu values", nValues, nvr, total);
        return 0;
    }
    clear_plan(plan);
    plan->vr3 = malloc(nvr * sizeof *plan->vr3 + 1);
    plan->vr2 = malloc(total * sizeof *plan->vr2 + 1);
    if (plan->vr3 == NULL || plan->vr2 == NULL) {
        clear_plan(plan);
        refuse3(w, function, "out of memory for %zu values", total);
        return 0;
    }
    memcpy(plan->vr3, vr, nvr * sizeof *vr);
    plan->n3 = nvr;
    for (size_t i = 0; i < nvr; i++) {
        const Variable3 *v = variable3(w, vr[i]);
        if (v->type == TIME_TYPE) plan->n_time++;
        else
            for (size_t k = 0; k < v->n; k++) plan->vr2[plan->n2++] = v->elements[k];
    }
    return 1;
}

/* -- instantiation ------------------------------------------------------------------------------------------------ */

static int blank3(const char *text) {
    for (; text != NULL && *text; text++)
        if (!isspace((unsigned char)*text)) return 0;
    return 1;
}

/* No instance, after one line; none with loggingOn false: "any logging is disabled and the logMessage callback
 * function must not be called" (FMI 3.0.1, 2.3.1), errors included. The bridge's lines follow the same rule: it says
 * nothing of an FMI 3.0 instance whose log categories are off, errors included (Words). */
#define NO_INSTANCE(...)                                                                                          \
    do {                                                                                                          \
        say(loggingOn ? logMessage : NULL, instanceEnvironment, fmi3Error, "logStatusError",                     \
            "fmi3InstantiateCoSimulation: " __VA_ARGS__);                                                         \
        return NULL;                                                                                              \
    } while (0)

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    char problem[PHRI_PROBLEM_SIZE];
    const PhriBridgeTable *bridge = phri_bridge_to_instantiate(problem, sizeof problem);
    fmi2CallbackFunctions callbacks = {relay, calloc, free, NULL, NULL};
    Instance3 *w;
    if (bridge == NULL) NO_INSTANCE("%s", problem);
    if (eventModeUsed) NO_INSTANCE("eventModeUsed is true, but the FMU has no Event Mode (hasEventMode=\"false\")");
    if (nRequiredIntermediateVariables > 0)
        NO_INSTANCE("%zu requiredIntermediateVariables, but the FMU provides no intermediate update "
                    "(providesIntermediateUpdate=\"false\")", nRequiredIntermediateVariables);
    if (blank3(instanceName)) NO_INSTANCE("the instance name must not be NULL or blank");
    if (instantiationToken == NULL) NO_INSTANCE("the instantiation token must not be NULL");
    if (resourcePath == NULL) NO_INSTANCE("the resource path must not be NULL: the FMU's model is in its resources");
    if ((w = calloc(1, sizeof *w)) == NULL || (w->name = strdup(instanceName)) == NULL) {
        if (w) free(w);
        NO_INSTANCE("out of memory");
    }
    w->environment = instanceEnvironment;
    w->log_message = logMessage;
    if (read_map(w, resourcePath, problem, sizeof problem) != NULL) {
        free3(w);
        NO_INSTANCE("%s", problem);
    }
    callbacks.componentEnvironment = w;
    w->calling = "fmi3InstantiateCoSimulation";
    w->quiet = !loggingOn; /* the bridge says why an instance cannot be whatever its categories: not here */
    w->inner = bridge->instantiate3(instanceName, fmi2CoSimulation, instantiationToken, resourcePath, &callbacks,
                                   visible, loggingOn);
    w->calling = NULL;
    w->quiet = 0;
    if (w->inner == NULL) {
        free3(w);
        return NULL; /* the bridge said why */
    }
    if (!registry_add(&g_instances, w)) {
        bridge->freeInstance(w->inner);
        free3(w);
        NO_INSTANCE("out of memory");
    }
    (void)earlyReturnAllowed; /* the FMU never returns early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    return w;
}

#define NO_OTHER_INSTANCE(kind, capability)                                                                      \
    do {                                                                                                          \
        say(loggingOn ? logMessage : NULL, instanceEnvironment, fmi3Error, "logStatusError",                     \
            "fmi3Instantiate" kind ": not supported: the FMU is FMI 3.0 co-simulation only (" capability ")");    \
        return NULL;                                                                                              \
    } while (0)

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    NO_OTHER_INSTANCE("ModelExchange", "no <ModelExchange> in its model description");
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    NO_OTHER_INSTANCE("ScheduledExecution", "no <ScheduledExecution> in its model description");
}

void fmi3FreeInstance(fmi3Instance instance) {
    Instance3 *w = registered3(instance);
    if (w == NULL || !registry_remove(&g_instances, w)) return; /* NULL, freed already, or not ours: ignored */
    if (g_bridge) g_bridge->freeInstance(w->inner);
    free3(w);
}

/* -- the calls ------------------------------------------------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    ENTER3(fmi3SetDebugLogging, ANY3)
    return CALL(w, function, setDebugLogging(w->inner, loggingOn, nCategories, categories));
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    fmi3Status status;
    ENTER3(fmi3EnterInitializationMode, Instantiated)
    status = CALL(w, function, setupExperiment(w->inner, toleranceDefined, tolerance, startTime, stopTimeDefined,
                                               stopTime));
    if (status > fmi3Warning) return status;
    return CALL(w, function, enterInitializationMode(w->inner));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    ENTER3(fmi3ExitInitializationMode, InitializationMode)
    return CALL(w, function, exitInitializationMode(w->inner)); /* into Step Mode: eventModeUsed is false */
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    ENTER3(fmi3Terminate, StepComplete | StepFailed)
    return CALL(w, function, terminate(w->inner));
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    ENTER3(fmi3Reset, ANY3)
    return CALL(w, function, reset(w->inner));
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    fmi3Status status;
    double time;
    int gave_up;
    ENTER3(fmi3DoStep, StepComplete | StepFailed)
    NOT_NULL3(eventHandlingNeeded)
    NOT_NULL3(terminateSimulation)
    NOT_NULL3(earlyReturn)
    NOT_NULL3(lastSuccessfulTime)
    if (state_of(w, NULL, NULL) == StepFailed)
        return refuse3(w, function, "the last step was discarded and the model cannot go on (terminateSimulation "
                       "was true): call fmi3Terminate, fmi3Reset or fmi3SetFMUState");
    w->holding = 1;
    status = CALL(w, function, doStep(w->inner, currentCommunicationPoint, communicationStepSize,
                                      noSetFMUStatePriorToCurrentPoint));
    say_held(w, status);
    if (registered3(instance) != w) { /* the logger freed the instance: it cannot go on */
        *eventHandlingNeeded = *earlyReturn = fmi3False;
        *terminateSimulation = fmi3True;
        *lastSuccessfulTime = currentCommunicationPoint;
        return status;
    }
    state_of(w, &time, &gave_up);
    *eventHandlingNeeded = fmi3False;
    *earlyReturn = fmi3False;
    *terminateSimulation = gave_up ? fmi3True : fmi3False; /* a discarded step is the model's failure: for good */
    *lastSuccessfulTime = time;
    return status;
}

/* -- getting and setting values --------------------------------------------------------------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    double time;
    size_t k = 0;
    fmi3Status status = fmi3OK;
    ENTER3(fmi3GetFloat64, GETTABLE3)
    if (nValueReferences == 0 && nValues == 0) return fmi3OK;
    NOT_NULL3(valueReferences)
    NOT_NULL3(values)
    if (!plan_of(w, function, 'r', valueReferences, nValueReferences, nValues, &w->get64))
        return fmi3Error;
    if (!w->get64.n_time) return CALL(w, function, getReal(w->inner, w->get64.vr2, w->get64.n2, values));
    if (state_of(w, &time, NULL) == Instantiated)
        return refuse3(w, function, "time is the independent variable, without a start value: in state '%s' only "
                       "start values are read (parameters and inputs)", state_name3(Instantiated));
    for (size_t i = 0; i < nValueReferences && status <= fmi3Warning; i++) {
        const Variable3 *v = variable3(w, valueReferences[i]);
        if (v->type == TIME_TYPE) values[k] = time;
        else status = CALL(w, function, getReal(w->inner, v->elements, v->n, values + k));
        k += v->n;
    }
    return status;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    ENTER3(fmi3SetFloat64, WRITABLE3)
    if (nValueReferences == 0 && nValues == 0) return fmi3OK;
    NOT_NULL3(valueReferences)
    NOT_NULL3(values)
    if (!plan_of(w, function, 'r', valueReferences, nValueReferences, nValues, &w->set64))
        return fmi3Error;
    if (w->set64.n_time) {
        clear_plan(&w->set64);
        return refuse3(w, function, "time is the independent variable: it cannot be set");
    }
    return CALL(w, function, setReal(w->inner, w->set64.vr2, w->set64.n2, values));
}

/* Int32, Boolean, String: few values, not every step; the plan is made per call. */
static fmi3Status other_values(Instance3 *w, const char *function, char type, const fmi3ValueReference vr[],
                               size_t nvr, size_t nValues, void *values, int set) {
    Plan plan = {0};
    fmi3Status status;
    if (nvr == 0 && nValues == 0) return fmi3OK;
    NOT_NULL3(vr)
    NOT_NULL3(values)
    if (!plan_of(w, function, type, vr, nvr, nValues, &plan)) return fmi3Error;
    if (type == 'i') {
        status = set ? CALL(w, function, setInteger(w->inner, plan.vr2, plan.n2, values))
                     : CALL(w, function, getInteger(w->inner, plan.vr2, plan.n2, values));
    } else if (type == 's') {
        status = set ? CALL(w, function, setString(w->inner, plan.vr2, plan.n2, values))
                     : CALL(w, function, getString(w->inner, plan.vr2, plan.n2, values));
    } else { /* fmi3Boolean is a bool, fmi2Boolean an int */
        fmi2Boolean *truths = calloc(plan.n2 + 1, sizeof *truths);
        if (truths == NULL) {
            clear_plan(&plan);
            return refuse3(w, function, "out of memory for %zu values", nValues);
        }
        for (size_t i = 0; set && i < plan.n2; i++) truths[i] = ((const fmi3Boolean *)values)[i] ? fmi2True : fmi2False;
        status = set ? CALL(w, function, setBoolean(w->inner, plan.vr2, plan.n2, truths))
                     : CALL(w, function, getBoolean(w->inner, plan.vr2, plan.n2, truths));
        for (size_t i = 0; !set && i < plan.n2; i++) ((fmi3Boolean *)values)[i] = truths[i] != fmi2False;
        free(truths);
    }
    clear_plan(&plan);
    return status;
}

#define OTHER_GETTER(Name, ctype, letter)                                                                        \
    fmi3Status fmi3Get##Name(fmi3Instance instance, const fmi3ValueReference valueReferences[],                 \
                             size_t nValueReferences, ctype values[], size_t nValues) {                         \
        ENTER3(fmi3Get##Name, GETTABLE3)                                                                         \
        return other_values(w, function, letter, valueReferences, nValueReferences, nValues, (void *)values, 0); \
    }
#define OTHER_SETTER(Name, ctype, letter)                                                                        \
    fmi3Status fmi3Set##Name(fmi3Instance instance, const fmi3ValueReference valueReferences[],                 \
                             size_t nValueReferences, const ctype values[], size_t nValues) {                   \
        ENTER3(fmi3Set##Name, WRITABLE3)                                                                         \
        return other_values(w, function, letter, valueReferences, nValueReferences, nValues, (void *)values, 1); \
    }
OTHER_GETTER(Int32, fmi3Int32, 'i')
OTHER_SETTER(Int32, fmi3Int32, 'i')
OTHER_GETTER(Boolean, fmi3Boolean, 'b')
OTHER_SETTER(Boolean, fmi3Boolean, 'b')
OTHER_GETTER(String, fmi3String, 's')
OTHER_SETTER(String, fmi3String, 's')

/* The types the FMU has no variable of: any value reference is refused as not of that type. */
static fmi3Status no_variable_of(Instance3 *w, const char *function, const char *type, const fmi3ValueReference vr[],
                                 size_t nvr) {
    const Variable3 *v;
    if (nvr == 0) return fmi3OK;
    NOT_NULL3(vr)
    if ((v = variable3(w, vr[0])) != NULL)
        return refuse3(w, function, "value reference %u (%s) is of type %s, not %s", vr[0], v->name,
                       type_name3(v->type), type);
    return refuse3(w, function, "value reference %u (valueReferences[0]) is not a variable of this FMU", vr[0]);
}

#define ABSENT_TYPE(Name, ctype)                                                                        \
    fmi3Status fmi3Get##Name(fmi3Instance instance, const fmi3ValueReference valueReferences[],                 \
                             size_t nValueReferences, ctype values[], size_t nValues) {                         \
        ENTER3(fmi3Get##Name, GETTABLE3)                                                                         \
        return no_variable_of(w, function, #Name, valueReferences, nValueReferences);                           \
    }                                                                                                            \
    fmi3Status fmi3Set##Name(fmi3Instance instance, const fmi3ValueReference valueReferences[],                 \
                             size_t nValueReferences, const ctype values[], size_t nValues) {                   \
        ENTER3(fmi3Set##Name, WRITABLE3)                                                                         \
        return no_variable_of(w, function, #Name, valueReferences, nValueReferences);                           \
    }
ABSENT_TYPE(Float32, fmi3Float32)
ABSENT_TYPE(Int8, fmi3Int8)
ABSENT_TYPE(UInt8, fmi3UInt8)
ABSENT_TYPE(Int16, fmi3Int16)
ABSENT_TYPE(UInt16, fmi3UInt16)
ABSENT_TYPE(UInt32, fmi3UInt32)
ABSENT_TYPE(Int64, fmi3Int64)
ABSENT_TYPE(UInt64, fmi3UInt64)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    ENTER3(fmi3GetBinary, GETTABLE3)
    return no_variable_of(w, function, "Binary", valueReferences, nValueReferences);
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    ENTER3(fmi3SetBinary, WRITABLE3)
    return no_variable_of(w, function, "Binary", valueReferences, nValueReferences);
}

/* -- FMU states: the bridge's ------------------------------------------------------------------------------------ */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER3(fmi3GetFMUState, ANY3)
    return CALL(w, function, getFMUstate(w->inner, FMUState));
}
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    ENTER3(fmi3SetFMUState, ANY3)
    return CALL(w, function, setFMUstate(w->inner, FMUState));
}
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER3(fmi3FreeFMUState, ANY3)
    return CALL(w, function, freeFMUstate(w->inner, FMUState));
}
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    ENTER3(fmi3SerializedFMUStateSize, ANY3)
    return CALL(w, function, serializedFMUstateSize(w->inner, FMUState, size));
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    ENTER3(fmi3SerializeFMUState, ANY3)
    return CALL(w, function, serializeFMUstate(w->inner, FMUState, (fmi2Byte *)serializedState, size));
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    ENTER3(fmi3DeserializeFMUState, ANY3)
    return CALL(w, function, deSerializeFMUstate(w->inner, (const fmi2Byte *)serializedState, size, FMUState));
}

/* -- what the model description rules out ------------------------------------------------------------------------ */

/* An instance of ours, in any state: refused, naming what the model description declares. */
#define UNSUPPORTED(name, capability)                                          \
    Instance3 *w = registered3(instance);                                      \
    if (w == NULL || g_bridge == NULL) return fmi3Error;                       \
    return refuse3(w, #name, "not supported: %s", capability);

#define NO_EVENT_MODE "the model description declares hasEventMode=\"false\" (the FMU is in Step Mode from " \
                      "fmi3ExitInitializationMode on)"
#define NO_CLOCKS "the FMU has no clocks"
#define NO_MODEL_EXCHANGE "the FMU is co-simulation only (no <ModelExchange> in its model description)"

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { UNSUPPORTED(fmi3EnterEventMode, NO_EVENT_MODE) }
fmi3Status fmi3EnterStepMode(fmi3Instance instance) { UNSUPPORTED(fmi3EnterStepMode, NO_EVENT_MODE) }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    UNSUPPORTED(fmi3EvaluateDiscreteStates, NO_EVENT_MODE)
}
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    UNSUPPORTED(fmi3UpdateDiscreteStates, NO_EVENT_MODE)
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    UNSUPPORTED(fmi3EnterConfigurationMode, "the FMU has no structural parameters")
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    UNSUPPORTED(fmi3ExitConfigurationMode, "the FMU has no structural parameters")
}
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    UNSUPPORTED(fmi3GetNumberOfVariableDependencies,
                "the model description declares providesPerElementDependencies=\"false\" (its ModelStructure says "
                "the dependencies)")
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    UNSUPPORTED(fmi3GetVariableDependencies,
                "the model description declares providesPerElementDependencies=\"false\" (its ModelStructure says "
                "the dependencies)")
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    UNSUPPORTED(fmi3GetDirectionalDerivative, "the model description declares providesDirectionalDerivatives=\"false\"")
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    UNSUPPORTED(fmi3GetAdjointDerivative, "the model description declares providesAdjointDerivatives=\"false\"")
}
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    UNSUPPORTED(fmi3GetOutputDerivatives, "the model description declares maxOutputDerivativeOrder=\"0\"")
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[]) {
    UNSUPPORTED(fmi3GetClock, NO_CLOCKS)
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[]) {
    UNSUPPORTED(fmi3SetClock, NO_CLOCKS)
}
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    UNSUPPORTED(fmi3GetIntervalDecimal, NO_CLOCKS)
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    UNSUPPORTED(fmi3GetIntervalFraction, NO_CLOCKS)
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    UNSUPPORTED(fmi3GetShiftDecimal, NO_CLOCKS)
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    UNSUPPORTED(fmi3GetShiftFraction, NO_CLOCKS)
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    UNSUPPORTED(fmi3SetIntervalDecimal, NO_CLOCKS)
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    UNSUPPORTED(fmi3SetIntervalFraction, NO_CLOCKS)
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    UNSUPPORTED(fmi3SetShiftDecimal, NO_CLOCKS)
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    UNSUPPORTED(fmi3SetShiftFraction, NO_CLOCKS)
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    UNSUPPORTED(fmi3ActivateModelPartition, "the FMU is co-simulation only (no <ScheduledExecution>)")
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    UNSUPPORTED(fmi3EnterContinuousTimeMode, NO_MODEL_EXCHANGE)
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    UNSUPPORTED(fmi3CompletedIntegratorStep, NO_MODEL_EXCHANGE)
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) { UNSUPPORTED(fmi3SetTime, NO_MODEL_EXCHANGE) }
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    UNSUPPORTED(fmi3SetContinuousStates, NO_MODEL_EXCHANGE)
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    UNSUPPORTED(fmi3GetContinuousStateDerivatives, NO_MODEL_EXCHANGE)
}
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    UNSUPPORTED(fmi3GetEventIndicators, NO_MODEL_EXCHANGE)
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    UNSUPPORTED(fmi3GetContinuousStates, NO_MODEL_EXCHANGE)
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    UNSUPPORTED(fmi3GetNominalsOfContinuousStates, NO_MODEL_EXCHANGE)
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    UNSUPPORTED(fmi3GetNumberOfEventIndicators, NO_MODEL_EXCHANGE)
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    UNSUPPORTED(fmi3GetNumberOfContinuousStates, NO_MODEL_EXCHANGE)
}
