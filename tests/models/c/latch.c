/* latch: a discrete feedthrough beside a discrete state, for algebraic loops through Model Exchange (issue 36).
 *
 *   yd = ud          (a discrete Real input straight to a discrete output: a direct feedthrough)
 *   changes          (a discrete state, an Integer output: how many event instants found ud changed since the
 *                     instant before; updated in fmi2NewDiscreteStates only, as FMI 2.0 has a discrete state updated,
 *                     so it depends on ud in Event Mode only: dependenciesKind="discrete")
 *   der(x) = ud      (a continuous state, so that the integrators have something to integrate)
 *
 * ud is refused in Continuous-Time Mode, as FMI 2.0 says of discrete inputs (MODEL_STRICT_FIELD, always on). A master
 * that solves a loop through ud by iterating in Event Mode counts one change per communication point where ud moves;
 * one that handles an event per iterate counts every iterate.
 */
#define MODEL_GUID "{a7c3e5f1-2b4d-4c6e-8a0b-1c3e5a7c9e10}"
#define MODEL_HAS_ME 1
#define MODEL_HAS_CS 0
#define MODEL_N_STATES 1
#define MODEL_N_INDICATORS 0
#define MODEL_STRICT_FIELD strict

typedef struct {
    double x, der_x, ud, yd, previous;
    int changes, strict;
} ModelData;

#include "fmu_common.h"

static const VarInfo VARIABLES[] = {
    {0, V_REAL, SET_START, offsetof(ModelData, x), "x"},
    {1, V_REAL, SET_NEVER, offsetof(ModelData, der_x), "der(x)"},
    {2, V_REAL, SET_DISCRETE, offsetof(ModelData, ud), "ud"},
    {3, V_REAL, SET_NEVER, offsetof(ModelData, yd), "yd"},
    {4, V_INTEGER, SET_NEVER, offsetof(ModelData, changes), "changes"},
};

static const VarInfo *model_variables(size_t *n) {
    *n = sizeof VARIABLES / sizeof VARIABLES[0];
    return VARIABLES;
}

static void model_start(ModelData *m) {
    memset(m, 0, sizeof *m);
    m->strict = 1;
}

static void model_update(ModelData *m) {
    m->der_x = m->ud;
    m->yd = m->ud;
}

static fmi2Status model_check(Instance *c) {
    c->m.previous = c->m.ud; /* the value at the initial instant: no change yet */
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
    (void)info;
    if (c->m.ud != c->m.previous) { /* the discrete state moves only here, from its value at the instant before */
        c->m.changes += 1;
        c->m.previous = c->m.ud;
    }
}
