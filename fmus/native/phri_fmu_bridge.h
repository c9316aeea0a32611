/* What the parts of an FMU's Python bridge share (phri_fmu_bridge.c: instances, logging, the model, the calls;
 * phri_fmu_state.c: FMU states and their serialization): an instance as the bridge keeps it, and the functions both
 * call. Internal: nothing here is exported from the bridge (-fvisibility=hidden) but its table of functions. */
#ifndef PHRI_FMU_BRIDGE_H
#define PHRI_FMU_BRIDGE_H

#define Py_LIMITED_API 0x030B0000
#include <Python.h>

#include <stdint.h>
#include <stdlib.h>

#include "phri_fmu_contract.h"
#include "phri_fmu_runtime.h"

/* -- instances and their FMU states --------------------------------------------------------------------------- */

/* a list of value references as a Python tuple, and the variables it names, kept while the host passes the same
   list again (a master passes one list per instance, every step): no tuple of n new integers and no lookups per
   call */
typedef struct {
    PyObject *tuple;
    size_t n;
    fmi2ValueReference *copy;
    const Variable **variables;
} VrCache;

typedef struct FmuState FmuState;

typedef struct {
    /* what the bridge keeps of the instance: the state machine and the time, independent of the model */
    unsigned state;
    double time, stop_time;
    int stop_defined;
    int model_gave_up; /* the last fmi2DoStep failed for good: fmi2GetBooleanStatus(fmi2Terminated) is fmi2True */
} Machine;

/* the words of FMI 2.0 and of FMI 3.0 (phri_fmu_bridge.c) */
extern const Words WORDS2, WORDS3;

typedef struct {
    char *name;
    const Words *words; /* the FMI version the instance was made for: its lines are in its words */
    fmi2CallbackFunctions callbacks;
    Machine machine;
    unsigned long logging; /* one bit per log category, in the order of categories */
    char **categories;     /* the log categories of the model description */
    size_t n_categories;
    char *resources; /* a file system path */
    char *guid;      /* of the model description: a serialized state carries it */
    char *run;       /* set in the environment once the interpreter the instance was made in is finalised */
    Variables vars;
    PyObject *cls;   /* the Fmi2Slave subclass */
    PyObject *slave; /* the instance */
    PyObject *log_queue;
    PyObject *do_step, *get_real, *set_real;
    PyObject *reported; /* the model's exception type for "failed, and the reason is logged" */
    VrCache get_vr, set_vr; /* the value references of the last fmi2GetReal and fmi2SetReal */
    PyObject *strings;      /* keeps the strings fmi2GetString returned valid until its next call */
} Instance;

#define STATE_MAGIC 0x50685269u /* "PhRi" */

struct FmuState {
    unsigned magic;
    Instance *owner; /* freed with it */
    FmuState *next;
    PyObject *python; /* what the model's _get_fmu_state returned */
    Machine machine;
};

/* -- shared by the parts --------------------------------------------------------------------------------------- */

/* The instance `c` if this bridge made it and has not freed it, else NULL (never dereferenced). */
Instance *registered(fmi2Component c);
/* Refuse the call: one line naming the function and why, the instance in the error state; returns fmi2Error. */
fmi2Status refuse(Instance *inst, Function f, const char *format, ...) __attribute__((format(printf, 3, 4)));
void log_format(const Instance *inst, fmi2Status status, const char *category, const char *format, ...)
    __attribute__((format(printf, 4, 5)));
/* With the GIL held: pass the model's queued messages to the logger; log the pending exception as the failure of f. */
void drain_log(Instance *inst);
fmi2Status python_error(Instance *inst, Function f);
/* Call the slave's method with the GIL held; fmi2OK, or fmi2Error with the exception logged. */
fmi2Status call_method(Instance *inst, Function f, const char *method, const char *format, ...);
/* The interpreter the instance was made in has been finalised (stopped, or stopped and started again). */
int interpreter_gone(const Instance *inst);
/* Refuse a call its state does not allow (ENTER): the function, the state and the states that allow it. */
fmi2Status refuse_state(Instance *inst, Function f);
/* The states the table allows `f` in, for the FMI version the instance was made for (Words). */
unsigned allowed_states(const Instance *inst, Function f);

/* Start of every function but fmi2Instantiate and fmi2FreeInstance: an instance of ours, a Python still running
 * (a host may finalise its own under live instances), and a state the standard's table allows for the function. */
#define ENTER(f)                                                                                                  \
    Instance *inst = registered(c);                                                                               \
    if (inst == NULL) return fmi2Error;                                                                           \
    if (interpreter_gone(inst))                                                                                   \
        return refuse(inst, f, "the Python this instance was made in has been finalised: free the instance");   \
    if (!(inst->machine.state & allowed_states(inst, f))) return refuse_state(inst, f);

#define NOT_NULL(f, pointer)                                                         \
    if ((pointer) == NULL) return refuse(inst, f, "argument %s is NULL", #pointer);

/* -- phri_fmu_state.c -------------------------------------------------------------------------------------------- */

/* Take the states of `owner` out of the list of live states (when it is freed), and free them (GIL held). */
FmuState *unregister_states(FmuState *only, Instance *owner);
void free_fmu_states(FmuState *states);
fmi2Status bridge_get_fmu_state(fmi2Component c, fmi2FMUstate *state);
fmi2Status bridge_set_fmu_state(fmi2Component c, fmi2FMUstate state);
fmi2Status bridge_free_fmu_state(fmi2Component c, fmi2FMUstate *state);
fmi2Status bridge_serialized_size(fmi2Component c, fmi2FMUstate state, size_t *size);
fmi2Status bridge_serialize(fmi2Component c, fmi2FMUstate state, fmi2Byte out[], size_t size);
fmi2Status bridge_deserialize(fmi2Component c, const fmi2Byte in[], size_t size, fmi2FMUstate *state);

#endif
