/* The binary of every phri-cosim FMI 2.0 FMU (binaries/linux64/<modelIdentifier>.so): the FMI 2.0 co-simulation
 * functions, forwarded to the FMU's Python bridge once phri_fmu_python.c (linked in) has found a Python and loaded
 * the bridge on it. It references no Python symbol (see phri_fmu_python.c). */
#include <stdlib.h>
#include <string.h>

#include "phri_fmu_python.h"

/* The loader's own messages (no instance yet): '%' and '#' escaped as for any FMI logger message. */
static void log_problem(const fmi2CallbackFunctions *functions, fmi2String instanceName, const char *problem) {
    char escaped[2 * PHRI_PROBLEM_SIZE + 4];
    if (functions == NULL || functions->logger == NULL) return;
    phri_log_escape(problem, escaped, sizeof escaped);
    functions->logger(functions->componentEnvironment, instanceName && instanceName[0] ? instanceName : "?",
                      fmi2Error, "logStatusError", escaped);
}

/* -- the FMI 2.0 co-simulation interface -------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    char problem[PHRI_PROBLEM_SIZE];
    const PhriBridgeTable *bridge = phri_bridge_to_instantiate(problem, sizeof problem);
    if (bridge == NULL) {
        log_problem(functions, instanceName, problem);
        return NULL;
    }
    return bridge->instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn);
}

/* Without a bridge there is no instance: every call on one is refused. */
#define FORWARD(call) return g_bridge ? g_bridge->call : fmi2Error

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    FORWARD(setDebugLogging(c, on, n, categories));
}

void fmi2FreeInstance(fmi2Component c) {
    if (g_bridge) g_bridge->freeInstance(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    FORWARD(setupExperiment(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { FORWARD(enterInitializationMode(c)); }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { FORWARD(exitInitializationMode(c)); }
fmi2Status fmi2Terminate(fmi2Component c) { FORWARD(terminate(c)); }
fmi2Status fmi2Reset(fmi2Component c) { FORWARD(reset(c)); }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    FORWARD(getReal(c, vr, n, value));
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    FORWARD(getInteger(c, vr, n, value));
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    FORWARD(getBoolean(c, vr, n, value));
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    FORWARD(getString(c, vr, n, value));
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    FORWARD(setReal(c, vr, n, value));
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    FORWARD(setInteger(c, vr, n, value));
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    FORWARD(setBoolean(c, vr, n, value));
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    FORWARD(setString(c, vr, n, value));
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) { FORWARD(getFMUstate(c, state)); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) { FORWARD(setFMUstate(c, state)); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) { FORWARD(freeFMUstate(c, state)); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    FORWARD(serializedFMUstateSize(c, state, size));
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    FORWARD(serializeFMUstate(c, state, bytes, size));
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    FORWARD(deSerializeFMUstate(c, bytes, size, state));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    FORWARD(getDirectionalDerivative(c, vUnknown, nUnknown, vKnown, nKnown, dvKnown, dvUnknown));
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    FORWARD(setRealInputDerivatives(c, vr, n, order, value));
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    FORWARD(getRealOutputDerivatives(c, vr, n, order, value));
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentTime, fmi2Real stepSize, fmi2Boolean noSetPrior) {
    FORWARD(doStep(c, currentTime, stepSize, noSetPrior));
}
fmi2Status fmi2CancelStep(fmi2Component c) { FORWARD(cancelStep(c)); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) { FORWARD(getStatus(c, s, value)); }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    FORWARD(getRealStatus(c, s, value));
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    FORWARD(getIntegerStatus(c, s, value));
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    FORWARD(getBooleanStatus(c, s, value));
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    FORWARD(getStringStatus(c, s, value));
}
