/* What the FMU's loaders (phri_fmu_loader.c and phri_fmu_loader3.c, the FMU's binary) and its Python bridge
 * (phri_fmu_bridge.c) share:
 * the table of FMI functions the bridge implements, and the reader of resources/phri_fmu.cfg.
 *
 * phri_fmu.cfg is written by fmus/build.py: one "key=value" per line, '#' starts a comment. Keys:
 *   python_version  the Python ABI the loader was compiled for, e.g. 3.11 (for the reader; the loader knows it)
 *   package         the FMU's private Python package inside resources/ (unique per FMU and per content)
 *   module, class   the slave module in that package and its Fmi2Slave class
 *   guid            the GUID of the model description
 * No path of the build machine is recorded: where the Python comes from is the target machine's business (see
 * phri_fmu_loader.c).
 */
#ifndef PHRI_FMU_RUNTIME_H
#define PHRI_FMU_RUNTIME_H

#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"

#define PHRI_CONFIG_FILE "phri_fmu.cfg"
#define PHRI_BRIDGE_FILE "phri_fmu_bridge.so"
#define PHRI_CONFIG_VALUE 4096

/* The FMI 2.0 co-simulation functions, as the bridge implements them; the loader's exports forward to these (all
 * but fmi2GetTypesPlatform and fmi2GetVersion, which need no instance). The loader and the bridge of one FMU are
 * built together; `version` catches a bridge copied in from another build. */
#define PHRI_BRIDGE_VERSION 3
typedef struct {
    int version;
    fmi2SetDebugLoggingTYPE *setDebugLogging;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2GetRealTYPE *getReal;
    fmi2GetIntegerTYPE *getInteger;
    fmi2GetBooleanTYPE *getBoolean;
    fmi2GetStringTYPE *getString;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetBooleanTYPE *setBoolean;
    fmi2SetStringTYPE *setString;
    fmi2GetFMUstateTYPE *getFMUstate;
    fmi2SetFMUstateTYPE *setFMUstate;
    fmi2FreeFMUstateTYPE *freeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *serializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *serializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *deSerializeFMUstate;
    fmi2GetDirectionalDerivativeTYPE *getDirectionalDerivative;
    fmi2SetRealInputDerivativesTYPE *setRealInputDerivatives;
    fmi2GetRealOutputDerivativesTYPE *getRealOutputDerivatives;
    fmi2DoStepTYPE *doStep;
    fmi2CancelStepTYPE *cancelStep;
    fmi2GetStatusTYPE *getStatus;
    fmi2GetRealStatusTYPE *getRealStatus;
    fmi2GetIntegerStatusTYPE *getIntegerStatus;
    fmi2GetBooleanStatusTYPE *getBooleanStatus;
    fmi2GetStringStatusTYPE *getStringStatus;
    /* how many instances are alive: the loader unloads the bridge only when none is */
    int (*liveInstances)(void);
    /* for the FMI 3.0 loader (phri_fmu_loader3.c): fmi2Instantiate for an instance whose lines are in FMI 3.0's
       words, and, since it keeps no state machine of its own, the instance's state
       (a bit of phri_fmu_contract.h), time and whether its model gave up a step; 0 when `c` is not an instance */
    fmi2InstantiateTYPE *instantiate3;
    int (*machineOf)(fmi2Component c, unsigned *state, double *time, int *gaveUp);
    /* refuse an FMI 3.0 call the 2.0 functions cannot say: `message` logged as an error, the instance in Error */
    fmi2Status (*refuseCall)(fmi2Component c, const char *message);
} PhriBridgeTable;

/* Copy `text` into `out` (at most `size` bytes, NUL-terminated) as an FMI logger message: the logger takes a printf
 * format, so '%' is doubled, and FMI 2.0 reserves '#' for variable references (#r17#), so '#' is doubled too. */
static inline void phri_log_escape(const char *text, char *out, size_t size) {
    size_t j = 0;
    if (size == 0) return;
    for (size_t i = 0; text[i] != '\0' && j + 3 < size; i++) {
        if (text[i] == '%' || text[i] == '#') out[j++] = text[i];
        out[j++] = text[i];
    }
    out[j] = '\0';
}

typedef const PhriBridgeTable *PhriBridgeTableFunction(void);
#define PHRI_BRIDGE_TABLE_SYMBOL "phri_bridge_table"

/* Copy the value of `key` in the config file `path` into `value` (at most `size` bytes, NUL-terminated).
 * Returns 1 when found, 0 when the file or the key is missing. Surrounding blanks are dropped. */
static inline int phri_config_value(const char *path, const char *key, char *value, size_t size) {
    FILE *file = fopen(path, "r");
    char line[PHRI_CONFIG_VALUE + 128];
    size_t key_length = strlen(key);
    int found = 0;
    if (file == NULL || size == 0) {
        if (file) fclose(file);
        return 0;
    }
    while (!found && fgets(line, sizeof line, file) != NULL) {
        char *start = line, *end;
        while (*start == ' ' || *start == '\t') start++;
        if (*start == '#' || strncmp(start, key, key_length) != 0) continue;
        start += key_length;
        while (*start == ' ' || *start == '\t') start++;
        if (*start != '=') continue;
        start++;
        while (*start == ' ' || *start == '\t') start++;
        end = start + strlen(start);
        while (end > start && (end[-1] == '\n' || end[-1] == '\r' || end[-1] == ' ' || end[-1] == '\t')) end--;
        if ((size_t)(end - start) >= size) break; /* too long: treated as missing rather than cut */
        memcpy(value, start, (size_t)(end - start));
        value[end - start] = '\0';
        found = 1;
    }
    fclose(file);
    return found;
}

#endif
