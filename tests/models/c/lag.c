/* lag: a first-order lag (Model Exchange only).
 *
 *   der(x) = (u - x)/T, or 0 while hold is true;  y = x * gain_mode
 *
 * u is a continuous Real input, hold a discrete Boolean input and gain_mode a discrete Integer input; both discrete
 * inputs are accepted in any mode after instantiation (FMI 2.0 asks for Event or Initialization Mode), unless the
 * parameter strict_modes is true: then they are refused in Continuous-Time Mode, as FMI 2.0 says. y has no direct
 * feedthrough from u.
 */
#define MODEL_GUID "{c4e6f8a0-2b4d-4f6a-8c0e-1a61a61a61a6}"
#define MODEL_HAS_ME 1
#define MODEL_HAS_CS 0
#define MODEL_N_STATES 1
#define MODEL_N_INDICATORS 0
#define MODEL_STRICT_FIELD strict

typedef struct {
    double x, der_x, u, T, y;
    int gain_mode, hold, strict;
} ModelData;

#include "fmu_common.h"

static const VarInfo VARIABLES[] = {
    {0, V_REAL, SET_START, offsetof(ModelData, x), "x"},
    {1, V_REAL, SET_NEVER, offsetof(ModelData, der_x), "der(x)"},
    {2, V_REAL, SET_ALWAYS, offsetof(ModelData, u), "u"},
    {3, V_REAL, SET_START, offsetof(ModelData, T), "T"},
    {4, V_REAL, SET_NEVER, offsetof(ModelData, y), "y"},
    {5, V_INTEGER, SET_DISCRETE, offsetof(ModelData, gain_mode), "gain_mode"},
    {6, V_BOOLEAN, SET_DISCRETE, offsetof(ModelData, hold), "hold"},
    {7, V_BOOLEAN, SET_START, offsetof(ModelData, strict), "strict_modes"},
};

static const VarInfo *model_variables(size_t *n) {
    *n = sizeof VARIABLES / sizeof VARIABLES[0];
    return VARIABLES;
}

static void model_start(ModelData *m) {
    m->x = 0.0;
    m->u = 0.0;
    m->T = 0.1;
    m->gain_mode = 1;
    m->hold = 0;
    m->strict = 0;
}

static void model_update(ModelData *m) {
    m->der_x = m->hold ? 0.0 : (m->u - m->x) / m->T;
    m->y = m->x * (double)m->gain_mode;
}

static fmi2Status model_check(Instance *c) {
    if (!(c->m.T > 0.0) || isinf(c->m.T)) {
        LOG_ERROR(c, "the time constant T = %g is not a finite number > 0", c->m.T);
        return fmi2Error;
    }
    if (!isfinite(c->m.x)) {
        LOG_ERROR(c, "the start value of x is not finite");
        return fmi2Error;
    }
    return fmi2OK;
}

static void model_get_states(const ModelData *m, double x[]) { x[0] = m->x; }

static void model_set_states(ModelData *m, const double x[]) { m->x = x[0]; }

static void model_get_derivatives(const ModelData *m, double dx[]) { dx[0] = m->der_x; }

static void model_get_indicators(const ModelData *m, double z[]) {
    (void)m;
    (void)z;
}

static void model_event(Instance *c, fmi2EventInfo *info) {
    (void)c;
    (void)info;
}
