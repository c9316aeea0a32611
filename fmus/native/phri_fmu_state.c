/* The FMU states of a phri-cosim FMU (fmi2GetFMUstate and the functions after it): the model's own saved state
 * (PhriSlave._get_fmu_state) with the bridge's machine state beside it, and their serialized form, tied to the FMU
 * by its GUID and checksummed. A state pointer a host passes is used only if this bridge made it and has not freed
 * it: a foreign or freed pointer is refused, never dereferenced. */
#include "phri_fmu_bridge.h"

#include <pthread.h>
#include <string.h>

/* -- the states made here ---------------------------------------------------------------------------------------- */

static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;
static FmuState *g_states;

static FmuState *registered_state(fmi2FMUstate state) {
    FmuState *found = NULL;
    if (state == NULL) return NULL;
    pthread_mutex_lock(&g_lock);
    for (FmuState *s = g_states; s != NULL; s = s->next)
        if (s == (FmuState *)state) {
            found = s;
            break;
        }
    pthread_mutex_unlock(&g_lock);
    return found && found->magic == STATE_MAGIC ? found : NULL;
}

static void register_state(FmuState *state) {
    pthread_mutex_lock(&g_lock);
    state->next = g_states;
    g_states = state;
    pthread_mutex_unlock(&g_lock);
}

/* Take one state (`only`), or every state of `owner`, out of the list; returns them chained by `next`. */
FmuState *unregister_states(FmuState *only, Instance *owner) {
    FmuState *taken = NULL, **link;
    pthread_mutex_lock(&g_lock);
    for (link = &g_states; *link != NULL;) {
        FmuState *s = *link;
        if (s == only || (only == NULL && s->owner == owner)) {
            *link = s->next;
            s->next = taken;
            taken = s;
        } else {
            link = &s->next;
        }
    }
    pthread_mutex_unlock(&g_lock);
    return taken;
}

void free_fmu_states(FmuState *states) {
    while (states != NULL) {
        FmuState *next = states->next;
        Py_CLEAR(states->python);
        states->magic = 0;
        free(states);
        states = next;
    }
}

/* -- FMU state: the model's _get_fmu_state object, with the bridge's machine state ------------------------------- */

/* The FMU state a host passes back: one this instance made (or deserialized) and has not freed, or NULL after
 * refusing the call. A state belongs to its instance, as the standard has it (another instance of the same FMU
 * takes it as serialized bytes). */
static FmuState *state_of(Instance *inst, Function f, fmi2FMUstate state) {
    FmuState *found = registered_state(state);
    if (found == NULL) refuse(inst, f, "%p is not an FMU state of this FMU (freed already, or another FMU's)", state);
    else if (found->owner != inst) refuse(inst, f, "the FMU state %p belongs to another instance of this FMU", state);
    return found && found->owner == inst ? found : NULL;
}

fmi2Status bridge_get_fmu_state(fmi2Component c, fmi2FMUstate *state) {
    PyGILState_STATE gil;
    PyObject *saved;
    FmuState *target = NULL;
    fmi2Status status = fmi2OK;
    ENTER(F_GetFMUstate)
    NOT_NULL(F_GetFMUstate, state)
    if (*state != NULL && (target = state_of(inst, F_GetFMUstate, *state)) == NULL) return fmi2Error;
    gil = PyGILState_Ensure();
    saved = PyObject_CallMethod(inst->slave, "_get_fmu_state", NULL);
    if (saved == NULL) {
        status = python_error(inst, F_GetFMUstate);
    } else if (target != NULL) { /* a state given back is overwritten, as the standard suggests */
        Py_XDECREF(target->python);
        target->python = saved;
        target->machine = inst->machine;
    } else if ((target = calloc(1, sizeof *target)) == NULL) {
        Py_DECREF(saved);
        status = refuse(inst, F_GetFMUstate, "out of memory");
    } else {
        target->magic = STATE_MAGIC;
        target->owner = inst;
        target->python = saved;
        target->machine = inst->machine;
        register_state(target);
        *state = target;
    }
    if (status == fmi2OK) drain_log(inst);
    PyGILState_Release(gil);
    return status;
}

fmi2Status bridge_set_fmu_state(fmi2Component c, fmi2FMUstate state) {
    FmuState *saved;
    fmi2Status status;
    ENTER(F_SetFMUstate)
    NOT_NULL(F_SetFMUstate, state)
    if ((saved = state_of(inst, F_SetFMUstate, state)) == NULL) return fmi2Error;
    status = call_method(inst, F_SetFMUstate, "_set_fmu_state", "(O)", saved->python);
    if (status == fmi2OK) inst->machine = saved->machine; /* from the error state too: back to where it was saved */
    return status;
}

fmi2Status bridge_free_fmu_state(fmi2Component c, fmi2FMUstate *state) {
    FmuState *saved;
    PyGILState_STATE gil;
    ENTER(F_FreeFMUstate)
    if (state == NULL || *state == NULL) return fmi2OK; /* "if a null pointer is provided, the call is ignored" */
    if ((saved = state_of(inst, F_FreeFMUstate, *state)) == NULL || unregister_states(saved, NULL) == NULL)
        return fmi2Error;
    gil = PyGILState_Ensure();
    free_fmu_states(saved);
    PyGILState_Release(gil);
    *state = NULL;
    return fmi2OK;
}

/* Serialized: MAGIC, the header (version, machine, GUID length), the GUID, the model's bytes, an FNV-1a checksum of
 * everything before it. The GUID ties the bytes to this FMU; the checksum refuses truncated or altered bytes. */
static const char SERIAL_MAGIC[8] = {'P', 'h', 'R', 'i', 'F', 'M', 'U', '2'};
#define SERIAL_VERSION 1u

typedef struct {
    uint32_t version, state, model_gave_up, stop_defined;
    double time, stop_time;
    uint64_t guid_length, payload_length;
} SerialHeader;

static uint64_t fnv1a(const unsigned char *bytes, size_t n) {
    uint64_t hash = 1469598103934665603ull;
    for (size_t i = 0; i < n; i++) hash = (hash ^ bytes[i]) * 1099511628211ull;
    return hash;
}

/* The serialized state as a fresh malloc'd buffer of *size bytes, or NULL after refusing the call. GIL held. */
static unsigned char *serialize(Instance *inst, Function f, FmuState *saved, size_t *size) {
    const char *guid = inst->guid;
    PyObject *bytes = PyObject_CallMethod(inst->slave, "_fmu_state_to_bytes", "(O)", saved->python);
    SerialHeader header = {SERIAL_VERSION, saved->machine.state, (uint32_t)saved->machine.model_gave_up,
                           (uint32_t)saved->machine.stop_defined, saved->machine.time, saved->machine.stop_time, 0, 0};
    unsigned char *out;
    size_t at = 0;
    if (bytes != NULL && !PyBytes_Check(bytes)) {
        PyErr_SetString(PyExc_TypeError, "_fmu_state_to_bytes did not return bytes");
        Py_CLEAR(bytes);
    }
    if (bytes == NULL) {
        python_error(inst, f);
        return NULL;
    }
    header.guid_length = strlen(guid);
    header.payload_length = (uint64_t)PyBytes_Size(bytes);
    *size = sizeof SERIAL_MAGIC + sizeof header + header.guid_length + header.payload_length + sizeof(uint64_t);
    out = malloc(*size);
    if (out != NULL) {
        uint64_t check;
        memcpy(out + at, SERIAL_MAGIC, sizeof SERIAL_MAGIC), at += sizeof SERIAL_MAGIC;
        memcpy(out + at, &header, sizeof header), at += sizeof header;
        memcpy(out + at, guid, header.guid_length), at += header.guid_length;
        memcpy(out + at, PyBytes_AsString(bytes), header.payload_length), at += header.payload_length;
        check = fnv1a(out, at);
        memcpy(out + at, &check, sizeof check);
    } else {
        refuse(inst, f, "out of memory for a serialized state of %zu bytes", *size);
    }
    Py_DECREF(bytes);
    return out;
}

fmi2Status bridge_serialized_size(fmi2Component c, fmi2FMUstate state, size_t *size) {
    FmuState *saved;
    PyGILState_STATE gil;
    unsigned char *bytes;
    ENTER(F_SerializedFMUstateSize)
    NOT_NULL(F_SerializedFMUstateSize, size)
    if ((saved = state_of(inst, F_SerializedFMUstateSize, state)) == NULL) return fmi2Error;
    gil = PyGILState_Ensure();
    bytes = serialize(inst, F_SerializedFMUstateSize, saved, size);
    PyGILState_Release(gil);
    free(bytes);
    return bytes ? fmi2OK : fmi2Error;
}

fmi2Status bridge_serialize(fmi2Component c, fmi2FMUstate state, fmi2Byte out[], size_t size) {
    FmuState *saved;
    PyGILState_STATE gil;
    unsigned char *bytes;
    size_t needed = 0;
    ENTER(F_SerializeFMUstate)
    NOT_NULL(F_SerializeFMUstate, out)
    if ((saved = state_of(inst, F_SerializeFMUstate, state)) == NULL) return fmi2Error;
    gil = PyGILState_Ensure();
    bytes = serialize(inst, F_SerializeFMUstate, saved, &needed);
    PyGILState_Release(gil);
    if (bytes == NULL) return fmi2Error;
    if (needed > size) {
        free(bytes);
        return refuse(inst, F_SerializeFMUstate, "the buffer of %zu bytes is smaller than the state's %zu (ask %s)",
                      size, needed, inst->words->serialized_size);
    }
    memcpy(out, bytes, needed);
    free(bytes);
    return fmi2OK;
}

fmi2Status bridge_deserialize(fmi2Component c, const fmi2Byte in[], size_t size, fmi2FMUstate *state) {
    const char *guid;
    SerialHeader header;
    FmuState *target = NULL;
    PyGILState_STATE gil;
    PyObject *bytes, *restored;
    const unsigned char *data = (const unsigned char *)in;
    size_t fixed = sizeof SERIAL_MAGIC + sizeof header + sizeof(uint64_t);
    uint64_t check;
    fmi2Status status = fmi2OK;
    ENTER(F_DeSerializeFMUstate)
    guid = inst->guid;
    NOT_NULL(F_DeSerializeFMUstate, in)
    NOT_NULL(F_DeSerializeFMUstate, state) /* *state is an output: the standard returns a new copy there */
    if (size < fixed || memcmp(data, SERIAL_MAGIC, sizeof SERIAL_MAGIC) != 0)
        return refuse(inst, F_DeSerializeFMUstate, "the %zu bytes are not a serialized state of a phri-cosim FMU", size);
    memcpy(&header, data + sizeof SERIAL_MAGIC, sizeof header);
    if (header.version != SERIAL_VERSION || header.guid_length > size || header.payload_length > size ||
        fixed + header.guid_length + header.payload_length != size)
        return refuse(inst, F_DeSerializeFMUstate, "the %zu bytes are a truncated or unknown serialized state", size);
    memcpy(&check, data + size - sizeof check, sizeof check);
    if (check != fnv1a(data, size - sizeof check))
        return refuse(inst, F_DeSerializeFMUstate, "the serialized state's checksum does not match: it was altered");
    if (header.guid_length != strlen(guid) || memcmp(data + sizeof SERIAL_MAGIC + sizeof header, guid, strlen(guid)))
        return refuse(inst, F_DeSerializeFMUstate, "the serialized state belongs to another FMU (its %s differs)",
                      inst->words->token);
    if (!(header.state & ALIVE_AT_REST) || (header.state & (header.state - 1)) || !isfinite(header.time))
        return refuse(inst, F_DeSerializeFMUstate, "the serialized state's machine state %u is not one", header.state);
    gil = PyGILState_Ensure();
    bytes = PyBytes_FromStringAndSize((const char *)data + sizeof SERIAL_MAGIC + sizeof header + header.guid_length,
                                      (Py_ssize_t)header.payload_length);
    restored = bytes ? PyObject_CallMethod(inst->slave, "_fmu_state_from_bytes", "(O)", bytes) : NULL;
    Py_XDECREF(bytes);
    if (restored == NULL) {
        status = python_error(inst, F_DeSerializeFMUstate);
    } else if ((target = calloc(1, sizeof *target)) == NULL) {
        Py_DECREF(restored);
        status = refuse(inst, F_DeSerializeFMUstate, "out of memory");
    } else {
        target->python = restored;
        target->machine.state = header.state;
        target->machine.model_gave_up = header.model_gave_up != 0;
        target->machine.stop_defined = header.stop_defined != 0;
        target->machine.time = header.time;
        target->machine.stop_time = header.stop_time;
        target->magic = STATE_MAGIC;
        target->owner = inst;
        register_state(target);
        *state = target;
        drain_log(inst);
    }
    PyGILState_Release(gil);
    return status;
}

