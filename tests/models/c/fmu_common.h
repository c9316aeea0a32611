/* The FMI 2.0 C API shared by the small test FMUs of tests/fmus/c (bouncing_ball.c, clock.c, lag.c).
 *
 * One model file defines, before including this header:
 *   MODEL_GUID           the guid of its modelDescription.xml
 *   MODEL_HAS_ME         1 when it supports Model Exchange, else 0
 *   MODEL_HAS_CS         1 when it supports Co-Simulation, else 0
 *   MODEL_N_STATES       number of continuous states
 *   MODEL_N_INDICATORS   number of event indicators
 *   ModelData            a struct type with the model's variables
 * and, after including it, the model_* hooks declared below. The header defines every fmi2 function; the ones the
 * models do not support (FMU state, directional derivatives, asynchronous status, ...) log and return fmi2Error.
 *
 * Modes follow the FMI 2.0 state machine; a call in a mode where the standard forbids it logs and returns fmi2Error
 * (discrete inputs and tunable parameters are accepted in any mode after instantiation, not only in event mode).
 * Errors are always logged (category logStatusError); events (logEvents) only with logging on.
 */
#ifndef FMU_COMMON_H
#define FMU_COMMON_H

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#if !MODEL_HAS_ME && !MODEL_HAS_CS
#error "a model needs MODEL_HAS_ME or MODEL_HAS_CS"
#endif

/* ---- the model's variables --------------------------------------------------------------------------------- */

typedef enum { V_REAL, V_INTEGER, V_BOOLEAN } VarType; /* an Enumeration is a V_INTEGER */

typedef enum {
    SET_NEVER,  /* calculated: outputs and locals without an exact start */
    SET_START,  /* fixed parameters and exact start values: in Instantiated and Initialization Mode only */
    SET_ALWAYS, /* inputs and tunable parameters: in any mode after instantiation (except Terminated) */
    SET_DISCRETE, /* discrete inputs: as SET_ALWAYS, but refused in Continuous-Time Mode (FMI 2.0's rule) when the
                     model defines MODEL_STRICT_FIELD, a field of ModelData, and it is set (a test's strict FMU) */
} SetRule;

typedef struct {
    fmi2ValueReference vr;
    VarType type;
    SetRule set;
    size_t offset; /* offsetof(ModelData, field): a double for V_REAL, an int for V_INTEGER and V_BOOLEAN */
    const char *name;
} VarInfo;

typedef enum { M_INSTANTIATED, M_INIT, M_EVENT, M_CONT, M_STEP, M_TERMINATED } Mode;

static const char *const MODE_NAMES[] = {"Instantiated", "Initialization Mode", "Event Mode", "Continuous-Time Mode",
                                         "Step Complete", "Terminated"};

#define IN(mode) (1u << (mode))
#define ANY_MODE (IN(M_INSTANTIATED) | IN(M_INIT) | IN(M_EVENT) | IN(M_CONT) | IN(M_STEP) | IN(M_TERMINATED))

typedef struct {
    ModelData m;
    fmi2Type type;
    Mode mode;
    char *name;
    fmi2CallbackLogger logger;
    fmi2CallbackFreeMemory free_memory; /* NULL: the instance came from calloc */
    fmi2ComponentEnvironment env;
    fmi2Boolean logging_on;
    double time;       /* the current time: the start time, then fmi2SetTime's (ME) or the end of the last step (CS) */
    double start_time; /* fmi2SetupExperiment's */
} Instance;

/* ---- the hooks each model defines ------------------------------------------------------------------------------ */

/* The variables, *n of them. */
static const VarInfo *model_variables(size_t *n);
/* Every variable to its start value (fmi2Instantiate, fmi2Reset). */
static void model_start(ModelData *m);
/* The calculated variables (derivatives, outputs) from the states, inputs and parameters. */
static void model_update(ModelData *m);
/* At fmi2ExitInitializationMode: fmi2Error (after logging) when a parameter is out of range, else fmi2OK. */
static fmi2Status model_check(Instance *c);
#if MODEL_HAS_ME
static void model_get_states(const ModelData *m, double x[]);
static void model_set_states(ModelData *m, const double x[]);
static void model_get_derivatives(const ModelData *m, double dx[]);
static void model_get_indicators(const ModelData *m, double z[]);
/* The discrete update of fmi2NewDiscreteStates; info comes in with every field false / 0. */
static void model_event(Instance *c, fmi2EventInfo *info);
#endif
#if MODEL_HAS_CS
/* One communication step from c->time to c->time + h: fmi2OK, fmi2Discard (the step not taken, its reason logged), or
 * fmi2Error. */
static fmi2Status model_do_step(Instance *c, double h);
#endif

/* ---- logging ------------------------------------------------------------------------------------------------- */

/* The message goes to the logger as a format without arguments, its '%' doubled (the logger formats it). */
static void fmu_log(const Instance *c, fmi2Status status, const char *category, const char *format, ...) {
    char text[512], escaped[1024];
    va_list args;
    size_t i, j = 0;
    if (c == NULL || c->logger == NULL || (status == fmi2OK && !c->logging_on)) return;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    for (i = 0; text[i] != '\0' && j + 2 < sizeof escaped; i++) {
        if (text[i] == '%') escaped[j++] = '%';
        escaped[j++] = text[i];
    }
    escaped[j] = '\0';
    c->logger(c->env, c->name, status, category, escaped);
}

#define LOG_ERROR(c, ...) fmu_log((c), fmi2Error, "logStatusError", __VA_ARGS__)
#define LOG_EVENT(c, ...) fmu_log((c), fmi2OK, "logEvents", __VA_ARGS__)

/* fmi2Error (logged) unless the instance exists and is in one of the allowed modes. */
static fmi2Status check_mode(const Instance *c, const char *function, unsigned allowed) {
    if (c == NULL) return fmi2Error;
    if (!(allowed & IN(c->mode))) {
        LOG_ERROR(c, "%s: not allowed in %s", function, MODE_NAMES[c->mode]);
        return fmi2Error;
    }
    return fmi2OK;
}

static fmi2Status unsupported(fmi2Component component, const char *function) {
    LOG_ERROR((Instance *)component, "%s: not supported by this FMU", function);
    return fmi2Error;
}

/* ---- common functions -------------------------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Instance *c = (Instance *)component;
    size_t i;
    if (check_mode(c, "fmi2SetDebugLogging", ANY_MODE)) return fmi2Error;
    if (nCategories > 0 && categories == NULL) {
        LOG_ERROR(c, "fmi2SetDebugLogging: categories is NULL");
        return fmi2Error;
    }
    for (i = 0; i < nCategories; i++) {
        if (categories[i] == NULL ||
            (strcmp(categories[i], "logEvents") != 0 && strcmp(categories[i], "logStatusError") != 0)) {
            LOG_ERROR(c, "fmi2SetDebugLogging: unknown log category \"%s\"", categories[i] ? categories[i] : "(NULL)");
            return fmi2Error;
        }
    }
    c->logging_on = loggingOn ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance probe, *c;
    size_t length;
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL) return NULL;
    /* a stack instance to log the refusals with */
    memset(&probe, 0, sizeof probe);
    probe.name = (char *)(instanceName ? instanceName : "");
    probe.logger = functions->logger;
    probe.env = functions->componentEnvironment;
    if (instanceName == NULL || instanceName[0] == '\0') {
        LOG_ERROR(&probe, "fmi2Instantiate: the instance name is missing");
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, MODEL_GUID) != 0) {
        LOG_ERROR(&probe, "fmi2Instantiate: wrong GUID \"%s\" (this FMU's is \"%s\")", fmuGUID ? fmuGUID : "(NULL)",
                  MODEL_GUID);
        return NULL;
    }
    if (!((fmuType == fmi2ModelExchange && MODEL_HAS_ME) || (fmuType == fmi2CoSimulation && MODEL_HAS_CS))) {
        LOG_ERROR(&probe, "fmi2Instantiate: this FMU does not support %s",
                  fmuType == fmi2ModelExchange ? "Model Exchange" :
                  fmuType == fmi2CoSimulation  ? "Co-Simulation" : "that interface type");
        return NULL;
    }
    length = strlen(instanceName) + 1;
    if (functions->allocateMemory != NULL && functions->freeMemory != NULL) {
        c = (Instance *)functions->allocateMemory(1, sizeof(Instance) + length);
    } else {
        c = (Instance *)calloc(1, sizeof(Instance) + length);
    }
    if (c == NULL) {
        LOG_ERROR(&probe, "fmi2Instantiate: out of memory");
        return NULL;
    }
    memset(c, 0, sizeof(Instance));
    c->name = (char *)(c + 1); /* the name lives right after the instance, in the same block */
    memcpy(c->name, instanceName, length);
    c->free_memory = (functions->allocateMemory != NULL) ? functions->freeMemory : NULL;
    c->logger = functions->logger;
    c->env = functions->componentEnvironment;
    c->logging_on = loggingOn ? fmi2True : fmi2False;
    c->type = fmuType;
    c->mode = M_INSTANTIATED;
    model_start(&c->m);
    model_update(&c->m);
    return c;
}

void fmi2FreeInstance(fmi2Component component) {
    Instance *c = (Instance *)component;
    if (c == NULL) return;
    if (c->free_memory != NULL) {
        c->free_memory(c);
    } else {
        free(c);
    }
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *c = (Instance *)component;
    (void)toleranceDefined;
    (void)tolerance;
    if (check_mode(c, "fmi2SetupExperiment", IN(M_INSTANTIATED))) return fmi2Error;
    if (stopTimeDefined && stopTime < startTime) {
        LOG_ERROR(c, "fmi2SetupExperiment: the stop time %g is before the start time %g", stopTime, startTime);
        return fmi2Error;
    }
    c->start_time = c->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    Instance *c = (Instance *)component;
    if (check_mode(c, "fmi2EnterInitializationMode", IN(M_INSTANTIATED))) return fmi2Error;
    c->mode = M_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    Instance *c = (Instance *)component;
    if (check_mode(c, "fmi2ExitInitializationMode", IN(M_INIT))) return fmi2Error;
    model_update(&c->m);
    if (model_check(c) != fmi2OK) return fmi2Error;
    c->mode = (c->type == fmi2ModelExchange) ? M_EVENT : M_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component component) {
    Instance *c = (Instance *)component;
    if (check_mode(c, "fmi2Terminate", IN(M_EVENT) | IN(M_CONT) | IN(M_STEP))) return fmi2Error;
    c->mode = M_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component component) {
    Instance *c = (Instance *)component;
    if (check_mode(c, "fmi2Reset", ANY_MODE)) return fmi2Error;
    model_start(&c->m);
    model_update(&c->m);
    c->mode = M_INSTANTIATED;
    c->time = c->start_time = 0.0;
    return fmi2OK;
}

/* ---- getting and setting variables --------------------------------------------------------------------------- */

static const char *const TYPE_NAMES[] = {"Real", "Integer", "Boolean"};

/* The variable of that value reference and type, or NULL (logged). */
static const VarInfo *find_variable(const Instance *c, const char *function, fmi2ValueReference vr, VarType type) {
    size_t n, i;
    const VarInfo *vars = model_variables(&n);
    for (i = 0; i < n; i++) {
        if (vars[i].vr == vr && vars[i].type == type) return &vars[i];
    }
    LOG_ERROR(c, "%s: no %s variable has the value reference %u", function, TYPE_NAMES[type], (unsigned)vr);
    return NULL;
}

static fmi2Status get_values(fmi2Component component, const char *function, VarType type,
                             const fmi2ValueReference vr[], size_t nvr, void *values) {
    Instance *c = (Instance *)component;
    size_t i;
    if (check_mode(c, function, ANY_MODE)) return fmi2Error;
    if (nvr > 0 && (vr == NULL || values == NULL)) {
        LOG_ERROR(c, "%s: vr or value is NULL", function);
        return fmi2Error;
    }
    model_update(&c->m);
    for (i = 0; i < nvr; i++) {
        const VarInfo *v = find_variable(c, function, vr[i], type);
        const char *field;
        if (v == NULL) return fmi2Error;
        field = (const char *)&c->m + v->offset;
        if (type == V_REAL) {
            ((fmi2Real *)values)[i] = *(const double *)field;
        } else if (type == V_INTEGER) {
            ((fmi2Integer *)values)[i] = *(const int *)field;
        } else {
            ((fmi2Boolean *)values)[i] = *(const int *)field ? fmi2True : fmi2False;
        }
    }
    return fmi2OK;
}

static fmi2Status set_values(fmi2Component component, const char *function, VarType type,
                             const fmi2ValueReference vr[], size_t nvr, const void *values) {
    Instance *c = (Instance *)component;
    size_t i;
    if (check_mode(c, function, ANY_MODE & ~IN(M_TERMINATED))) return fmi2Error;
    if (nvr > 0 && (vr == NULL || values == NULL)) {
        LOG_ERROR(c, "%s: vr or value is NULL", function);
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) { /* all checked before any is set */
        const VarInfo *v = find_variable(c, function, vr[i], type);
        if (v == NULL) return fmi2Error;
        if (v->set == SET_NEVER) {
            LOG_ERROR(c, "%s: the variable %s cannot be set", function, v->name);
            return fmi2Error;
        }
#ifdef MODEL_STRICT_FIELD
        if (v->set == SET_DISCRETE && c->m.MODEL_STRICT_FIELD && c->mode == M_CONT) {
            LOG_ERROR(c, "%s: the discrete input %s cannot be set in Continuous-Time Mode", function, v->name);
            return fmi2Error;
        }
#endif
        if (v->set == SET_START && c->mode != M_INSTANTIATED && c->mode != M_INIT) {
            LOG_ERROR(c, "%s: the variable %s can only be set before fmi2ExitInitializationMode", function, v->name);
            return fmi2Error;
        }
        if (type == V_REAL && isnan(((const fmi2Real *)values)[i])) {
            LOG_ERROR(c, "%s: the value of %s is NaN", function, v->name);
            return fmi2Error;
        }
    }
    for (i = 0; i < nvr; i++) {
        const VarInfo *v = find_variable(c, function, vr[i], type);
        char *field = (char *)&c->m + v->offset;
        if (type == V_REAL) {
            *(double *)field = ((const fmi2Real *)values)[i];
        } else if (type == V_INTEGER) {
            *(int *)field = ((const fmi2Integer *)values)[i];
        } else {
            *(int *)field = ((const fmi2Boolean *)values)[i] != fmi2False;
        }
    }
    model_update(&c->m);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return get_values(c, "fmi2GetReal", V_REAL, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    return get_values(c, "fmi2GetInteger", V_INTEGER, vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    return get_values(c, "fmi2GetBoolean", V_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return set_values(c, "fmi2SetReal", V_REAL, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    return set_values(c, "fmi2SetInteger", V_INTEGER, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    return set_values(c, "fmi2SetBoolean", V_BOOLEAN, vr, nvr, value);
}

/* The models have no String variables: any value reference is unknown. */
fmi2Status fmi2GetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    Instance *c = (Instance *)component;
    (void)value;
    if (check_mode(c, "fmi2GetString", ANY_MODE)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    LOG_ERROR(c, "fmi2GetString: no String variable has the value reference %u", vr ? (unsigned)vr[0] : 0u);
    return fmi2Error;
}

fmi2Status fmi2SetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    Instance *c = (Instance *)component;
    (void)value;
    if (check_mode(c, "fmi2SetString", ANY_MODE & ~IN(M_TERMINATED))) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    LOG_ERROR(c, "fmi2SetString: no String variable has the value reference %u", vr ? (unsigned)vr[0] : 0u);
    return fmi2Error;
}

/* ---- not supported ----------------------------------------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return unsupported(c, "fmi2GetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    (void)FMUstate;
    return unsupported(c, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return unsupported(c, "fmi2FreeFMUstate");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate;
    (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    return unsupported(c, "fmi2SerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    return unsupported(c, "fmi2DeSerializeFMUstate");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

/* ---- Model Exchange ---------------------------------------------------------------------------------------------- */

/* fmi2Error (logged) unless the instance is a Model Exchange one in an allowed mode. */
static fmi2Status check_me(const Instance *c, const char *function, unsigned allowed) {
    if (c == NULL) return fmi2Error;
    if (c->type != fmi2ModelExchange) {
        LOG_ERROR(c, "%s: only for Model Exchange instances", function);
        return fmi2Error;
    }
    return check_mode(c, function, allowed);
}

static fmi2Status check_size(const Instance *c, const char *function, const void *array, size_t n, size_t expected) {
    if (n != expected) {
        LOG_ERROR(c, "%s: got %u values, the model has %u", function, (unsigned)n, (unsigned)expected);
        return fmi2Error;
    }
    if (n > 0 && array == NULL) {
        LOG_ERROR(c, "%s: the array is NULL", function);
        return fmi2Error;
    }
    return fmi2OK;
}

#define ME_EVALUATION_MODES (IN(M_INIT) | IN(M_EVENT) | IN(M_CONT) | IN(M_TERMINATED))

fmi2Status fmi2EnterEventMode(fmi2Component component) {
    Instance *c = (Instance *)component;
    if (check_me(c, "fmi2EnterEventMode", IN(M_EVENT) | IN(M_CONT))) return fmi2Error;
    c->mode = M_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component component, fmi2EventInfo *info) {
    Instance *c = (Instance *)component;
    if (check_me(c, "fmi2NewDiscreteStates", IN(M_EVENT))) return fmi2Error;
    if (info == NULL) {
        LOG_ERROR(c, "fmi2NewDiscreteStates: eventInfo is NULL");
        return fmi2Error;
    }
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
#if MODEL_HAS_ME
    model_update(&c->m);
    model_event(c, info);
    model_update(&c->m);
#endif
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component component) {
    Instance *c = (Instance *)component;
    if (check_me(c, "fmi2EnterContinuousTimeMode", IN(M_EVENT))) return fmi2Error;
    c->mode = M_CONT;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component component, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    Instance *c = (Instance *)component;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (check_me(c, "fmi2CompletedIntegratorStep", IN(M_CONT))) return fmi2Error;
    if (enterEventMode == NULL || terminateSimulation == NULL) {
        LOG_ERROR(c, "fmi2CompletedIntegratorStep: enterEventMode or terminateSimulation is NULL");
        return fmi2Error;
    }
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component component, fmi2Real time) {
    Instance *c = (Instance *)component;
    if (check_me(c, "fmi2SetTime", IN(M_EVENT) | IN(M_CONT))) return fmi2Error;
    if (isnan(time)) {
        LOG_ERROR(c, "fmi2SetTime: the time is NaN");
        return fmi2Error;
    }
    c->time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component component, const fmi2Real x[], size_t nx) {
    Instance *c = (Instance *)component;
    if (check_me(c, "fmi2SetContinuousStates", IN(M_CONT))) return fmi2Error;
    if (check_size(c, "fmi2SetContinuousStates", x, nx, MODEL_N_STATES)) return fmi2Error;
#if MODEL_HAS_ME
    model_set_states(&c->m, x);
    model_update(&c->m);
#endif
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component component, fmi2Real x[], size_t nx) {
    Instance *c = (Instance *)component;
    if (check_me(c, "fmi2GetContinuousStates", ME_EVALUATION_MODES)) return fmi2Error;
    if (check_size(c, "fmi2GetContinuousStates", x, nx, MODEL_N_STATES)) return fmi2Error;
#if MODEL_HAS_ME
    model_get_states(&c->m, x);
#endif
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component component, fmi2Real derivatives[], size_t nx) {
    Instance *c = (Instance *)component;
    if (check_me(c, "fmi2GetDerivatives", ME_EVALUATION_MODES)) return fmi2Error;
    if (check_size(c, "fmi2GetDerivatives", derivatives, nx, MODEL_N_STATES)) return fmi2Error;
#if MODEL_HAS_ME
    model_update(&c->m);
    model_get_derivatives(&c->m, derivatives);
#endif
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component component, fmi2Real eventIndicators[], size_t ni) {
    Instance *c = (Instance *)component;
    if (check_me(c, "fmi2GetEventIndicators", ME_EVALUATION_MODES)) return fmi2Error;
    if (check_size(c, "fmi2GetEventIndicators", eventIndicators, ni, MODEL_N_INDICATORS)) return fmi2Error;
#if MODEL_HAS_ME
    model_update(&c->m);
    model_get_indicators(&c->m, eventIndicators);
#endif
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component component, fmi2Real x_nominal[], size_t nx) {
    Instance *c = (Instance *)component;
    size_t i;
    if (check_me(c, "fmi2GetNominalsOfContinuousStates", ANY_MODE)) return fmi2Error;
    if (check_size(c, "fmi2GetNominalsOfContinuousStates", x_nominal, nx, MODEL_N_STATES)) return fmi2Error;
    for (i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return fmi2OK;
}

/* ---- Co-Simulation ----------------------------------------------------------------------------------------------- */

/* fmi2Error (logged) unless the instance is a Co-Simulation one in an allowed mode. */
static fmi2Status check_cs(const Instance *c, const char *function, unsigned allowed) {
    if (c == NULL) return fmi2Error;
    if (c->type != fmi2CoSimulation) {
        LOG_ERROR(c, "%s: only for Co-Simulation instances", function);
        return fmi2Error;
    }
    return check_mode(c, function, allowed);
}

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *c = (Instance *)component;
    double tolerance;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (check_cs(c, "fmi2DoStep", IN(M_STEP))) return fmi2Error;
    tolerance = 1e-9 * (fabs(c->time) > 1.0 ? fabs(c->time) : 1.0);
    if (!(fabs(currentCommunicationPoint - c->time) <= tolerance)) {
        LOG_ERROR(c, "fmi2DoStep: the communication point %.17g is not the FMU's time %.17g",
                  currentCommunicationPoint, c->time);
        return fmi2Error;
    }
    if (!(communicationStepSize >= 0.0) || isinf(communicationStepSize)) {
        LOG_ERROR(c, "fmi2DoStep: the step size %g is not a finite number >= 0", communicationStepSize);
        return fmi2Error;
    }
#if MODEL_HAS_CS
    {
        fmi2Status status;
        model_update(&c->m);
        status = model_do_step(c, communicationStepSize);
        if (status == fmi2Discard) return status; /* the model could not take the step: its time stays */
        if (status != fmi2OK) return fmi2Error;
        model_update(&c->m);
    }
#endif
    c->time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStringStatus");
}

#endif /* FMU_COMMON_H */
