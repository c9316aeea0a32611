/* The FMI 2.0 co-simulation contract as data: the standard's state machine (which function may be called in which
 * state), what each variable's causality and variability allow a setter, and the tolerance of a step's
 * communication point. FMI 2.0.x, section 4.2.4 ("State Machine of Calling Sequence from Master to Slave") and
 * section 2.2.7; docs/fmus.md's "The FMI contract" says the same in a table.
 *
 * Pure C, no Python: included by the bridge (phri_fmu_bridge.c), which checks every call against it before the
 * model sees the call.
 */
#ifndef PHRI_FMU_CONTRACT_H
#define PHRI_FMU_CONTRACT_H

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

/* -- the state machine: FMI 2.0.x, section 4.2.4, "State Machine of Calling Sequence from Master to Slave" ------- */

enum {
    StartAndEnd = 1 << 0,
    Instantiated = 1 << 1,
    InitializationMode = 1 << 2,
    StepComplete = 1 << 3,
    StepInProgress = 1 << 4, /* never entered: no step is asynchronous (fmi2Pending is never returned) */
    StepFailed = 1 << 5,
    StepCanceled = 1 << 6,   /* never entered: fmi2CancelStep is allowed only in StepInProgress */
    Terminated = 1 << 7,
    Error = 1 << 8,
    Fatal = 1 << 9,          /* never entered: nothing here corrupts every instance */
};

static inline const char *state_name(unsigned state) {
    switch (state) {
    case StartAndEnd: return "start/end";
    case Instantiated: return "instantiated";
    case InitializationMode: return "initialization mode";
    case StepComplete: return "step complete";
    case StepInProgress: return "step in progress";
    case StepFailed: return "step failed";
    case StepCanceled: return "step canceled";
    case Terminated: return "terminated";
    case Error: return "error";
    case Fatal: return "fatal";
    default: return "unknown";
    }
}

/* The same states by FMI 3.0's names, for the instances of the FMI 3.0 loader (phri_fmu_loader3.c): StepComplete is
 * its Step Mode, StepFailed Step Mode after a discarded step whose model cannot go on (terminateSimulation true). */
static inline const char *state_name3(unsigned state) {
    switch (state) {
    case Instantiated: return "Instantiated";
    case InitializationMode: return "Initialization Mode";
    case StepComplete: return "Step Mode";
    case StepFailed: return "Step Mode after a discarded step (terminateSimulation was true)";
    case Terminated: return "Terminated";
    case Error: return "error";
    default: return "unknown";
    }
}

/* What the contract's lines name, in the words of the FMI version an instance was made for. */
typedef struct {
    const char *set;                 /* the setters' prefix */
    const char *exit_initialization; /* the function after which a fixed parameter is set */
    const char *setup;               /* the function that gives the stop time */
    const char *serialized_size;     /* the function that tells a serialized state's size */
    const char *real;                /* the floating-point type */
    const char *token;               /* what the model description's identity is called */
    const char *resources;           /* what the host gives to find the resources folder */
    int resources_is_path;           /* FMI 3.0: a file system path; FMI 2.0: a URI */
    const char *(*state_name)(unsigned state);
    /* FMI 2.0: errors and warnings are said with loggingOn false (its fmi2Error and fmi2Warning say the logger "was
       called"; only fmi2Discard's message depends on debug mode). FMI 3.0.x (2.3.1): with loggingOn false "any
       logging is disabled and the logMessage callback function must not be called", errors included */
    int errors_said_without_logging;
    /* FMI 3.0 (2.3.2, Instantiated: "get variable start values"): the getters read, in Instantiated, the variables
       that have a start value (parameters and inputs); FMI 2.0's table allows no fmi2Get there */
    int start_values_readable_when_instantiated;
} Words;

typedef enum {
    F_SetDebugLogging, F_FreeInstance, F_SetupExperiment, F_EnterInitializationMode, F_ExitInitializationMode,
    F_Terminate, F_Reset, F_GetReal, F_GetInteger, F_GetBoolean, F_GetString, F_SetReal, F_SetInteger, F_SetBoolean,
    F_SetString, F_GetFMUstate, F_SetFMUstate, F_FreeFMUstate, F_SerializedFMUstateSize, F_SerializeFMUstate,
    F_DeSerializeFMUstate, F_GetDirectionalDerivative, F_SetRealInputDerivatives, F_GetRealOutputDerivatives,
    F_DoStep, F_CancelStep, F_GetStatus, F_GetRealStatus, F_GetIntegerStatus, F_GetBooleanStatus,
    F_GetStringStatus, F_Instantiate, N_FUNCTIONS
} Function;

/* The states each function may be called in: the columns of the standard's table, one row per function. The
 * footnotes (which variables a setter may set in which state) are in settable() below. */
#define ANY_LIVE (Instantiated | InitializationMode | StepComplete | StepInProgress | StepFailed | StepCanceled | \
                  Terminated | Error)
#define ALIVE_AT_REST (Instantiated | InitializationMode | StepComplete | StepFailed | StepCanceled | Terminated | Error)
#define READABLE (InitializationMode | StepComplete | StepFailed | StepCanceled | Terminated | Error)
#define WRITABLE (Instantiated | InitializationMode | StepComplete)
#define STATUS_KNOWN (StepComplete | StepInProgress | StepFailed | Terminated)

static const struct {
    const char *name;
    unsigned allowed;
} CALLS[N_FUNCTIONS] = {
    [F_SetDebugLogging] = {"fmi2SetDebugLogging", ANY_LIVE},
    [F_FreeInstance] = {"fmi2FreeInstance", ALIVE_AT_REST},
    [F_SetupExperiment] = {"fmi2SetupExperiment", Instantiated},
    [F_EnterInitializationMode] = {"fmi2EnterInitializationMode", Instantiated},
    [F_ExitInitializationMode] = {"fmi2ExitInitializationMode", InitializationMode},
    [F_Terminate] = {"fmi2Terminate", StepComplete | StepFailed},
    [F_Reset] = {"fmi2Reset", ALIVE_AT_REST},
    [F_GetReal] = {"fmi2GetReal", READABLE},
    [F_GetInteger] = {"fmi2GetInteger", READABLE},
    [F_GetBoolean] = {"fmi2GetBoolean", READABLE},
    [F_GetString] = {"fmi2GetString", READABLE},
    [F_SetReal] = {"fmi2SetReal", WRITABLE},
    [F_SetInteger] = {"fmi2SetInteger", WRITABLE},
    [F_SetBoolean] = {"fmi2SetBoolean", WRITABLE},
    [F_SetString] = {"fmi2SetString", WRITABLE},
    [F_GetFMUstate] = {"fmi2GetFMUstate", ALIVE_AT_REST},
    [F_SetFMUstate] = {"fmi2SetFMUstate", ALIVE_AT_REST},
    [F_FreeFMUstate] = {"fmi2FreeFMUstate", ALIVE_AT_REST},
    [F_SerializedFMUstateSize] = {"fmi2SerializedFMUstateSize", ALIVE_AT_REST},
    [F_SerializeFMUstate] = {"fmi2SerializeFMUstate", ALIVE_AT_REST},
    [F_DeSerializeFMUstate] = {"fmi2DeSerializeFMUstate", ALIVE_AT_REST},
    [F_GetDirectionalDerivative] = {"fmi2GetDirectionalDerivative", READABLE},
    [F_SetRealInputDerivatives] = {"fmi2SetRealInputDerivatives", WRITABLE},
    [F_GetRealOutputDerivatives] = {"fmi2GetRealOutputDerivatives", StepComplete | StepFailed | StepCanceled |
                                                                     Terminated | Error},
    [F_DoStep] = {"fmi2DoStep", StepComplete},
    [F_CancelStep] = {"fmi2CancelStep", StepInProgress},
    [F_GetStatus] = {"fmi2GetStatus", STATUS_KNOWN},
    [F_GetRealStatus] = {"fmi2GetRealStatus", STATUS_KNOWN},
    [F_GetIntegerStatus] = {"fmi2GetIntegerStatus", STATUS_KNOWN},
    [F_GetBooleanStatus] = {"fmi2GetBooleanStatus", STATUS_KNOWN},
    [F_GetStringStatus] = {"fmi2GetStringStatus", STATUS_KNOWN},
    [F_Instantiate] = {"fmi2Instantiate", StartAndEnd},
};

/* |currentCommunicationPoint - the FMU's time| allowed: a millionth of the step, and a few units in the last place
 * of the time (a master computing t = start + n h and the FMU's t + h differ by those). */
#define STEP_TOLERANCE 1e-6
#define TIME_ULPS 4.0

static inline double time_tolerance(double time, double step) {
    return STEP_TOLERANCE * step + TIME_ULPS * DBL_EPSILON * fabs(time);
}

/* -- the variables: what the model description says of each, as the slave declared them ----------------------- */

enum { T_REAL, T_INTEGER, T_BOOLEAN, T_STRING, N_TYPES };
static const char *const TYPE_NAMES[N_TYPES] = {"Real", "Integer", "Boolean", "String"};
#define MAX_VALUE_REFERENCE (1u << 20) /* the table is indexed by value reference */
#define MAX_VALUES (1u << 24)          /* values in one get or set: more is a host's wrong n */

typedef struct {
    fmi2ValueReference vr;
    int type;
    char causality;   /* p parameter, c calculatedParameter, i input, o output, l local, t independent */
    char variability; /* k constant, f fixed, t tunable, d discrete, c continuous */
    double min, max;  /* -inf, +inf when not declared */
    char *name;
} Variable;

typedef struct {
    Variable *items;
    size_t n;
    int32_t *by_vr[N_TYPES]; /* value reference → index in items, or -1 */
    size_t size[N_TYPES];
} Variables;

static inline const Variable *find_variable(const Variables *vars, int type, fmi2ValueReference vr) {
    int32_t k;
    if (vr >= vars->size[type] || (k = vars->by_vr[type][vr]) < 0) return NULL;
    return &vars->items[k];
}

static inline const char *causality_name(char causality) {
    switch (causality) {
    case 'p': return "parameter";
    case 'c': return "calculated parameter";
    case 'i': return "input";
    case 'o': return "output";
    case 'l': return "local variable";
    default: return "independent variable";
    }
}

/* Whether the variable can be set in `state` (FMI 2.0.x, the footnotes of the table in 4.2.4 and section 2.2.7): 1, or
 * 0 with why in `why`, in `words`. Inputs may also be set in Instantiated, as Reference-FMUs and fmpy's simulate_fmu
 * do (the table lists only variables with initial exact or approx there; an input's start value is its value until
 * set). */
static inline int settable(const Variable *v, unsigned state, const Words *words, char *why, size_t size) {
    if (v->causality == 'o' || v->causality == 'l' || v->causality == 'c' || v->causality == 't')
        snprintf(why, size, "its causality does not allow %s (only parameters and inputs are set)", words->set);
    else if (v->variability == 'k') snprintf(why, size, "it is a constant");
    else if (v->causality == 'p' && v->variability == 'f' && state == StepComplete)
        snprintf(why, size, "it is a fixed parameter: set it before %s", words->exit_initialization);
    else return 1;
    return 0;
}

#endif
