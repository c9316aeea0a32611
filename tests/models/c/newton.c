/* newton: one Newton step for the square root of r, a direct feedthrough with a pole at u = 0 (Co-Simulation only).
 *
 *   y = (u + r/u) / 2     (direct feedthrough from u; its dependencies declared)
 *
 * Connected to itself (y -> u), its fixed point is sqrt(r): a real algebraic loop that converges from u's start
 * value, 1, and has no first iterate from 0 (y is infinite there).
 */
#define MODEL_GUID "{3d5f7a9c-1e2b-4d6f-8a0c-2e4a6c8e0b13}"
#define MODEL_HAS_ME 0
#define MODEL_HAS_CS 1
#define MODEL_N_STATES 0
#define MODEL_N_INDICATORS 0

typedef struct {
    double r, u, y;
} ModelData;

#include "fmu_common.h"

static const VarInfo VARIABLES[] = {
    {0, V_REAL, SET_START, offsetof(ModelData, r), "r"},
    {1, V_REAL, SET_ALWAYS, offsetof(ModelData, u), "u"},
    {2, V_REAL, SET_NEVER, offsetof(ModelData, y), "y"},
};

static const VarInfo *model_variables(size_t *n) {
    *n = sizeof VARIABLES / sizeof VARIABLES[0];
    return VARIABLES;
}

static void model_start(ModelData *m) {
    m->r = 2.0;
    m->u = 1.0;
}

static void model_update(ModelData *m) { m->y = (m->u + m->r / m->u) / 2.0; }

static fmi2Status model_check(Instance *c) {
    (void)c;
    return fmi2OK;
}

static fmi2Status model_do_step(Instance *c, double h) {
    (void)c;
    (void)h;
    return fmi2OK;
}
