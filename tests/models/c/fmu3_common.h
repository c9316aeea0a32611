/* The FMI 3.0 Model Exchange API shared by the small FMI 3.0 test FMUs of tests/fmus/c (ball3.c).
 *
 * One model file defines, before including this header:
 *   MODEL_TOKEN          the instantiationToken of its FMI3 model description
 *   MODEL_N_STATES       number of continuous states
 *   MODEL_N_INDICATORS   number of event indicators
 *   ModelData            a struct type with the model's variables
 * and, after including it, the model_* hooks declared below. The header defines every function of fmi3Functions.h (a
 * host such as fmpy looks them all up); what a Model Exchange test FMU does not do (co-simulation, scheduled
 * execution, clocks, FMU states, derivatives, the types it has no variable of) logs and returns fmi3Error.
 *
 * Modes follow FMI 3.0's Model Exchange state machine: Instantiated, Initialization Mode, Event Mode, Continuous-Time
 * Mode, Terminated; a call its mode does not allow logs and returns fmi3Error. Parameters and exact start values are
 * set in Instantiated and Initialization Mode, continuous inputs in any mode but Terminated, discrete inputs in
 * Instantiated, Initialization Mode and Event Mode only (FMI 3.0.1, 3.2.1). The getters read any variable in any
 * mode. With loggingOn false nothing is logged, errors included (FMI 3.0.1, 2.3.1).
 */
#ifndef FMU3_COMMON_H
#define FMU3_COMMON_H

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#pragma GCC diagnostic ignored "-Wunused-parameter" /* the functions a test FMU refuses name every argument */

typedef enum { V_FLOAT64, V_INT32, V_BOOLEAN } VarType;

typedef enum {
    SET_NEVER,      /* calculated: outputs and locals */
    SET_START,      /* parameters and exact start values: in Instantiated and Initialization Mode */
    SET_CONTINUOUS, /* continuous inputs: in every mode but Terminated */
    SET_DISCRETE,   /* discrete inputs: in Instantiated, Initialization Mode and Event Mode */
} SetRule;

typedef struct {
    fmi3ValueReference vr;
    VarType type;
    SetRule set;
    size_t offset; /* offsetof(ModelData, field): a double for V_FLOAT64, an int for V_INT32 and V_BOOLEAN */
    const char *name;
} VarInfo;

typedef enum { M_INSTANTIATED, M_INIT, M_EVENT, M_CONT, M_TERMINATED } Mode;

static const char *const MODE_NAMES[] = {"Instantiated", "Initialization Mode", "Event Mode", "Continuous-Time Mode",
                                         "Terminated"};

#define IN(mode) (1u << (mode))
#define ANY_MODE (IN(M_INSTANTIATED) | IN(M_INIT) | IN(M_EVENT) | IN(M_CONT) | IN(M_TERMINATED))

typedef struct {
    fmi3Boolean discrete_states_need_update, terminate, values_changed, next_time_defined;
    fmi3Float64 next_time;
} EventInfo;

typedef struct {
    ModelData m;
    Mode mode;
    char *name;
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
    fmi3Boolean logging_on;
    double time;       /* the start time, then fmi3SetTime's */
    double start_time; /* fmi3EnterInitializationMode's */
} Instance;

/* ---- the hooks each model defines ------------------------------------------------------------------------------ */

static const VarInfo *model_variables(size_t *n);
static void model_start(ModelData *m);
/* The calculated variables (derivatives, outputs) from the states, inputs and parameters, at c->time. */
static void model_update(Instance *c);
/* At fmi3ExitInitializationMode: fmi3Error (after logging) when a parameter is out of range. */
static fmi3Status model_check(Instance *c);
static void model_get_states(const ModelData *m, double x[]);
static void model_set_states(ModelData *m, const double x[]);
static void model_get_derivatives(const ModelData *m, double dx[]);
static void model_get_indicators(const ModelData *m, double z[]);
/* The discrete update of fmi3UpdateDiscreteStates (also at the end of initialisation); info comes in zeroed. */
static void model_event(Instance *c, EventInfo *info);

/* ---- logging ------------------------------------------------------------------------------------------------- */

static void fmu_log(const Instance *c, fmi3Status status, const char *category, const char *format, ...) {
    char text[512];
    va_list args;
    if (c == NULL || c->log == NULL || !c->logging_on) return;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    c->log(c->env, status, category, text);
}

#define LOG_ERROR(c, ...) fmu_log((c), fmi3Error, "logStatusError", __VA_ARGS__)
#define LOG_EVENT(c, ...) fmu_log((c), fmi3OK, "logEvents", __VA_ARGS__)

static fmi3Status check_mode(const Instance *c, const char *function, unsigned allowed) {
    if (c == NULL) return fmi3Error;
    if (!(allowed & IN(c->mode))) {
        LOG_ERROR(c, "%s: not allowed in %s", function, MODE_NAMES[c->mode]);
        return fmi3Error;
    }
    return fmi3OK;
}

static fmi3Status unsupported(fmi3Instance instance, const char *function) {
    LOG_ERROR((Instance *)instance, "%s: not supported by this Model Exchange test FMU", function);
    return fmi3Error;
}

/* ---- instances --------------------------------------------------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    Instance *c = (Instance *)instance;
    (void)categories;
    if (check_mode(c, "fmi3SetDebugLogging", ANY_MODE)) return fmi3Error;
    if (nCategories == 0) c->logging_on = loggingOn;
    else if (loggingOn) c->logging_on = fmi3True;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    Instance probe, *c;
    size_t length;
    (void)resourcePath;
    (void)visible;
    memset(&probe, 0, sizeof probe);
    probe.log = logMessage;
    probe.env = instanceEnvironment;
    probe.logging_on = loggingOn;
    if (instanceName == NULL || instanceName[0] == '\0') {
        LOG_ERROR(&probe, "fmi3InstantiateModelExchange: the instance name is missing");
        return NULL;
    }
    if (instantiationToken == NULL || strcmp(instantiationToken, MODEL_TOKEN) != 0) {
        LOG_ERROR(&probe, "fmi3InstantiateModelExchange: wrong instantiationToken \"%s\" (this FMU's is \"%s\")",
                  instantiationToken ? instantiationToken : "(NULL)", MODEL_TOKEN);
        return NULL;
    }
    length = strlen(instanceName) + 1;
    c = (Instance *)calloc(1, sizeof(Instance) + length);
    if (c == NULL) return NULL;
    c->name = (char *)(c + 1);
    memcpy(c->name, instanceName, length);
    c->log = logMessage;
    c->env = instanceEnvironment;
    c->logging_on = loggingOn;
    c->mode = M_INSTANTIATED;
    model_start(&c->m);
    model_update(c);
    return c;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance probe;
    memset(&probe, 0, sizeof probe);
    probe.log = logMessage;
    probe.env = instanceEnvironment;
    probe.logging_on = loggingOn;
    LOG_ERROR(&probe, "fmi3InstantiateCoSimulation: this test FMU is Model Exchange only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3EnterInitializationMode", IN(M_INSTANTIATED))) return fmi3Error;
    if (stopTimeDefined && stopTime < startTime) {
        LOG_ERROR(c, "fmi3EnterInitializationMode: the stop time %g is before the start time %g", stopTime,
                  startTime);
        return fmi3Error;
    }
    c->start_time = c->time = startTime;
    c->mode = M_INIT;
    model_update(c);
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3ExitInitializationMode", IN(M_INIT))) return fmi3Error;
    model_update(c);
    if (model_check(c) != fmi3OK) return fmi3Error;
    c->mode = M_EVENT; /* Model Exchange: the initial event follows */
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3EnterEventMode", IN(M_EVENT) | IN(M_CONT))) return fmi3Error;
    c->mode = M_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3Terminate", IN(M_EVENT) | IN(M_CONT))) return fmi3Error;
    c->mode = M_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3Reset", ANY_MODE)) return fmi3Error;
    model_start(&c->m);
    c->mode = M_INSTANTIATED;
    c->time = c->start_time = 0.0;
    model_update(c);
    return fmi3OK;
}

/* ---- getting and setting variables --------------------------------------------------------------------------- */

static const char *const TYPE_NAMES[] = {"Float64", "Int32", "Boolean"};

static const VarInfo *find_variable(const Instance *c, const char *function, fmi3ValueReference vr, VarType type) {
    size_t n, i;
    const VarInfo *vars = model_variables(&n);
    for (i = 0; i < n; i++)
        if (vars[i].vr == vr && vars[i].type == type) return &vars[i];
    LOG_ERROR(c, "%s: no %s variable has the value reference %u", function, TYPE_NAMES[type], (unsigned)vr);
    return NULL;
}

static fmi3Status get_values(fmi3Instance instance, const char *function, VarType type, const fmi3ValueReference vr[],
                             size_t nvr, void *values, size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t i;
    if (check_mode(c, function, ANY_MODE)) return fmi3Error;
    if (nValues != nvr || (nvr > 0 && (vr == NULL || values == NULL))) {
        LOG_ERROR(c, "%s: %u values for %u scalar variables, or a NULL array", function, (unsigned)nValues,
                  (unsigned)nvr);
        return fmi3Error;
    }
    model_update(c);
    for (i = 0; i < nvr; i++) {
        const VarInfo *v = find_variable(c, function, vr[i], type);
        const char *field;
        if (v == NULL) return fmi3Error;
        field = (const char *)&c->m + v->offset;
        if (type == V_FLOAT64) ((fmi3Float64 *)values)[i] = *(const double *)field;
        else if (type == V_INT32) ((fmi3Int32 *)values)[i] = *(const int *)field;
        else ((fmi3Boolean *)values)[i] = *(const int *)field != 0;
    }
    return fmi3OK;
}

static fmi3Status set_values(fmi3Instance instance, const char *function, VarType type, const fmi3ValueReference vr[],
                             size_t nvr, const void *values, size_t nValues) {
    Instance *c = (Instance *)instance;
    size_t i;
    if (check_mode(c, function, ANY_MODE & ~IN(M_TERMINATED))) return fmi3Error;
    if (nValues != nvr || (nvr > 0 && (vr == NULL || values == NULL))) {
        LOG_ERROR(c, "%s: %u values for %u scalar variables, or a NULL array", function, (unsigned)nValues,
                  (unsigned)nvr);
        return fmi3Error;
    }
    for (i = 0; i < nvr; i++) { /* all checked before any is set */
        const VarInfo *v = find_variable(c, function, vr[i], type);
        if (v == NULL) return fmi3Error;
        if (v->set == SET_NEVER) {
            LOG_ERROR(c, "%s: the variable %s cannot be set", function, v->name);
            return fmi3Error;
        }
        if (v->set == SET_START && c->mode != M_INSTANTIATED && c->mode != M_INIT) {
            LOG_ERROR(c, "%s: the variable %s can only be set before fmi3ExitInitializationMode", function, v->name);
            return fmi3Error;
        }
        if (v->set == SET_DISCRETE && c->mode == M_CONT) {
            LOG_ERROR(c, "%s: the discrete input %s cannot be set in %s", function, v->name, MODE_NAMES[c->mode]);
            return fmi3Error;
        }
        if (type == V_FLOAT64 && isnan(((const fmi3Float64 *)values)[i])) {
            LOG_ERROR(c, "%s: the value of %s is NaN", function, v->name);
            return fmi3Error;
        }
    }
    for (i = 0; i < nvr; i++) {
        const VarInfo *v = find_variable(c, function, vr[i], type);
        char *field = (char *)&c->m + v->offset;
        if (type == V_FLOAT64) *(double *)field = ((const fmi3Float64 *)values)[i];
        else if (type == V_INT32) *(int *)field = ((const fmi3Int32 *)values)[i];
        else *(int *)field = ((const fmi3Boolean *)values)[i] ? 1 : 0;
    }
    model_update(c);
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    return get_values(instance, "fmi3GetFloat64", V_FLOAT64, valueReferences, nValueReferences, values, nValues);
}
fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int32 values[], size_t nValues) {
    return get_values(instance, "fmi3GetInt32", V_INT32, valueReferences, nValueReferences, values, nValues);
}
fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Boolean values[], size_t nValues) {
    return get_values(instance, "fmi3GetBoolean", V_BOOLEAN, valueReferences, nValueReferences, values, nValues);
}
fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    return set_values(instance, "fmi3SetFloat64", V_FLOAT64, valueReferences, nValueReferences, values, nValues);
}
fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int32 values[], size_t nValues) {
    return set_values(instance, "fmi3SetInt32", V_INT32, valueReferences, nValueReferences, values, nValues);
}
fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Boolean values[], size_t nValues) {
    return set_values(instance, "fmi3SetBoolean", V_BOOLEAN, valueReferences, nValueReferences, values, nValues);
}

/* The types the models have no variable of: nothing to get or set. */
#define NO_SUCH_TYPE(Name, ctype)                                                                                 \
    fmi3Status fmi3Get##Name(fmi3Instance instance, const fmi3ValueReference valueReferences[],                   \
                             size_t nValueReferences, ctype values[], size_t nValues) {                           \
        return nValueReferences == 0 ? fmi3OK : unsupported(instance, "fmi3Get" #Name);                           \
    }                                                                                                             \
    fmi3Status fmi3Set##Name(fmi3Instance instance, const fmi3ValueReference valueReferences[],                   \
                             size_t nValueReferences, const ctype values[], size_t nValues) {                     \
        return nValueReferences == 0 ? fmi3OK : unsupported(instance, "fmi3Set" #Name);                           \
    }
NO_SUCH_TYPE(Float32, fmi3Float32)
NO_SUCH_TYPE(Int8, fmi3Int8)
NO_SUCH_TYPE(UInt8, fmi3UInt8)
NO_SUCH_TYPE(Int16, fmi3Int16)
NO_SUCH_TYPE(UInt16, fmi3UInt16)
NO_SUCH_TYPE(UInt32, fmi3UInt32)
NO_SUCH_TYPE(Int64, fmi3Int64)
NO_SUCH_TYPE(UInt64, fmi3UInt64)
NO_SUCH_TYPE(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    return unsupported(instance, "fmi3GetBinary");
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    return unsupported(instance, "fmi3SetBinary");
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[]) {
    return unsupported(instance, "fmi3GetClock");
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[]) {
    return unsupported(instance, "fmi3SetClock");
}

/* ---- what a test FMU does not do ---------------------------------------------------------------------------- */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    return unsupported(instance, "fmi3GetVariableDependencies");
}
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    return unsupported(instance, "fmi3GetFMUState");
}
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    return unsupported(instance, "fmi3SetFMUState");
}
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    return unsupported(instance, "fmi3FreeFMUState");
}
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    return unsupported(instance, "fmi3SerializedFMUStateSize");
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    return unsupported(instance, "fmi3SerializeFMUState");
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    return unsupported(instance, "fmi3DeserializeFMUState");
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    return unsupported(instance, "fmi3GetDirectionalDerivative");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    return unsupported(instance, "fmi3GetAdjointDerivative");
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterConfigurationMode");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3ExitConfigurationMode");
}
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    return unsupported(instance, "fmi3GetIntervalDecimal");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    return unsupported(instance, "fmi3GetIntervalFraction");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    return unsupported(instance, "fmi3GetShiftDecimal");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    return unsupported(instance, "fmi3GetShiftFraction");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    return unsupported(instance, "fmi3SetIntervalDecimal");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    return unsupported(instance, "fmi3SetIntervalFraction");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    return unsupported(instance, "fmi3SetShiftDecimal");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    return unsupported(instance, "fmi3SetShiftFraction");
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return unsupported(instance, "fmi3EvaluateDiscreteStates");
}
fmi3Status fmi3EnterStepMode(fmi3Instance instance) { return unsupported(instance, "fmi3EnterStepMode"); }
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    return unsupported(instance, "fmi3GetOutputDerivatives");
}
fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    return unsupported(instance, "fmi3DoStep");
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    return unsupported(instance, "fmi3ActivateModelPartition");
}

/* ---- Model Exchange -------------------------------------------------------------------------------------------- */

static fmi3Status check_size(const Instance *c, const char *function, const void *array, size_t n, size_t expected) {
    if (n != expected || (n > 0 && array == NULL)) {
        LOG_ERROR(c, "%s: got %u values (the model has %u), or a NULL array", function, (unsigned)n,
                  (unsigned)expected);
        return fmi3Error;
    }
    return fmi3OK;
}

#define EVALUATION_MODES (IN(M_INIT) | IN(M_EVENT) | IN(M_CONT) | IN(M_TERMINATED))

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    Instance *c = (Instance *)instance;
    EventInfo info;
    if (check_mode(c, "fmi3UpdateDiscreteStates", IN(M_EVENT))) return fmi3Error;
    if (!discreteStatesNeedUpdate || !terminateSimulation || !nominalsOfContinuousStatesChanged ||
        !valuesOfContinuousStatesChanged || !nextEventTimeDefined || !nextEventTime) {
        LOG_ERROR(c, "fmi3UpdateDiscreteStates: an argument is NULL");
        return fmi3Error;
    }
    memset(&info, 0, sizeof info);
    model_update(c);
    model_event(c, &info);
    model_update(c);
    *discreteStatesNeedUpdate = info.discrete_states_need_update;
    *terminateSimulation = info.terminate;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = info.values_changed;
    *nextEventTimeDefined = info.next_time_defined;
    *nextEventTime = info.next_time;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3EnterContinuousTimeMode", IN(M_EVENT))) return fmi3Error;
    c->mode = M_CONT;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3CompletedIntegratorStep", IN(M_CONT))) return fmi3Error;
    if (enterEventMode == NULL || terminateSimulation == NULL) {
        LOG_ERROR(c, "fmi3CompletedIntegratorStep: an argument is NULL");
        return fmi3Error;
    }
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3SetTime", IN(M_EVENT) | IN(M_CONT))) return fmi3Error;
    if (isnan(time)) {
        LOG_ERROR(c, "fmi3SetTime: the time is NaN");
        return fmi3Error;
    }
    c->time = time;
    model_update(c);
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3SetContinuousStates", IN(M_CONT))) return fmi3Error;
    if (check_size(c, "fmi3SetContinuousStates", continuousStates, nContinuousStates, MODEL_N_STATES))
        return fmi3Error;
    model_set_states(&c->m, continuousStates);
    model_update(c);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3GetContinuousStateDerivatives", EVALUATION_MODES)) return fmi3Error;
    if (check_size(c, "fmi3GetContinuousStateDerivatives", derivatives, nContinuousStates, MODEL_N_STATES))
        return fmi3Error;
    model_update(c);
    model_get_derivatives(&c->m, derivatives);
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3GetEventIndicators", EVALUATION_MODES)) return fmi3Error;
    if (check_size(c, "fmi3GetEventIndicators", eventIndicators, nEventIndicators, MODEL_N_INDICATORS))
        return fmi3Error;
    model_update(c);
    model_get_indicators(&c->m, eventIndicators);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3GetContinuousStates", EVALUATION_MODES)) return fmi3Error;
    if (check_size(c, "fmi3GetContinuousStates", continuousStates, nContinuousStates, MODEL_N_STATES))
        return fmi3Error;
    model_get_states(&c->m, continuousStates);
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    Instance *c = (Instance *)instance;
    size_t i;
    if (check_mode(c, "fmi3GetNominalsOfContinuousStates", ANY_MODE)) return fmi3Error;
    if (check_size(c, "fmi3GetNominalsOfContinuousStates", nominals, nContinuousStates, MODEL_N_STATES))
        return fmi3Error;
    for (i = 0; i < nContinuousStates; i++) nominals[i] = 1.0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3GetNumberOfEventIndicators", ANY_MODE) || nEventIndicators == NULL) return fmi3Error;
    *nEventIndicators = MODEL_N_INDICATORS;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    Instance *c = (Instance *)instance;
    if (check_mode(c, "fmi3GetNumberOfContinuousStates", ANY_MODE) || nContinuousStates == NULL) return fmi3Error;
    *nContinuousStates = MODEL_N_STATES;
    return fmi3OK;
}

#endif /* FMU3_COMMON_H */
