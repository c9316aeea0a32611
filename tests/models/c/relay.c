/* relay: a relay that chatters, many state events in one communication step (Model Exchange only).
 *
 *   der(x) = r, r in {-1, +1}; r := -1 when x reaches +eps, r := +1 when x reaches -eps (hysteresis)
 *
 * x is a triangle wave of period 4*eps: with eps = 0.2 ms, 2.5 switches in each 1 ms step. One event indicator,
 * the distance to the next switch (eps - x while rising, x + eps while falling); switches counts the events.
 */
#define MODEL_GUID "{7d1e3a5c-2b4f-4c6e-8a0b-5e1a7c3e9d12}"
#define MODEL_HAS_ME 1
#define MODEL_HAS_CS 0
#define MODEL_N_STATES 1
#define MODEL_N_INDICATORS 1

typedef struct {
    double x, der_x, eps;
    int r, switches;
} ModelData;

#include "fmu_common.h"

static const VarInfo VARIABLES[] = {
    {0, V_REAL, SET_START, offsetof(ModelData, x), "x"},
    {1, V_REAL, SET_NEVER, offsetof(ModelData, der_x), "der(x)"},
    {2, V_REAL, SET_START, offsetof(ModelData, eps), "eps"},
    {3, V_INTEGER, SET_NEVER, offsetof(ModelData, r), "r"},
    {4, V_INTEGER, SET_NEVER, offsetof(ModelData, switches), "switches"},
};

static const VarInfo *model_variables(size_t *n) {
    *n = sizeof VARIABLES / sizeof VARIABLES[0];
    return VARIABLES;
}

static void model_start(ModelData *m) {
    m->x = 0.0;
    m->eps = 2e-4;
    m->r = 1;
    m->switches = 0;
}

static void model_update(ModelData *m) { m->der_x = (double)m->r; }

static fmi2Status model_check(Instance *c) {
    if (!(c->m.eps > 0.0) || isinf(c->m.eps)) {
        LOG_ERROR(c, "eps = %g is not a finite number > 0", c->m.eps);
        return fmi2Error;
    }
    return fmi2OK;
}

static void model_get_states(const ModelData *m, double x[]) { x[0] = m->x; }

static void model_set_states(ModelData *m, const double x[]) { m->x = x[0]; }

static void model_get_derivatives(const ModelData *m, double dx[]) { dx[0] = m->der_x; }

static void model_get_indicators(const ModelData *m, double z[]) { z[0] = m->r > 0 ? m->eps - m->x : m->x + m->eps; }

static void model_event(Instance *c, fmi2EventInfo *info) {
    ModelData *m = &c->m;
    (void)info;
    if ((m->r > 0 && m->x >= m->eps) || (m->r < 0 && m->x <= -m->eps)) {
        m->r = -m->r;
        m->switches += 1;
    }
}
