/* What the two loaders (phri_fmu_loader.c for FMI 2.0, phri_fmu_loader3.c for FMI 3.0) take from the part they share
 * (phri_fmu_python.c): the Python found and started when the FMU was loaded, and the bridge loaded on it. */
#ifndef PHRI_FMU_PYTHON_H
#define PHRI_FMU_PYTHON_H

#include <stddef.h>

#include "phri_fmu_runtime.h"

/* Longest reason why an FMU cannot run here. */
#define PHRI_PROBLEM_SIZE 4096

/* The bridge, or NULL before a Python runs (then, or when the host's own Python is not started yet, none). */
extern const PhriBridgeTable *g_bridge;

/* At instantiation: the bridge (loaded now if the host has started its own Python since), or NULL with why in
 * `problem`. */
const PhriBridgeTable *phri_bridge_to_instantiate(char *problem, size_t size);

#endif
