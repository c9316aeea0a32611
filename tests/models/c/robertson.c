/* robertson: Robertson's stiff chemical kinetics (Model Exchange only), the classic stiff test problem.
 *
 *   der(y1) = -k1 y1 + k3 y2 y3,  der(y2) = k1 y1 - k3 y2 y3 - k2 y2^2,  der(y3) = k2 y2^2
 *
 * with k1 = 0.04, k2 = 3e7, k3 = 1e4 (rate constants, 1/s), y = (1, 0, 0) at the start. The rates span eleven orders
 * of magnitude, so an explicit integrator needs steps below about 1e-3 s / 2 to stay stable while a BDF one
 * (CVode) takes large steps; y1 + y2 + y3 = 1 for ever (total = their sum, an output).
 */
#define MODEL_GUID "{2c4e6a8b-0d1f-4e3a-9b5c-7d9f1b3d5e08}"
#define MODEL_HAS_ME 1
#define MODEL_HAS_CS 0
#define MODEL_N_STATES 3
#define MODEL_N_INDICATORS 0

typedef struct {
    double y[3], dy[3], k1, k2, k3, total;
} ModelData;

#include "fmu_common.h"

static const VarInfo VARIABLES[] = {
    {0, V_REAL, SET_START, offsetof(ModelData, y[0]), "y1"},
    {1, V_REAL, SET_START, offsetof(ModelData, y[1]), "y2"},
    {2, V_REAL, SET_START, offsetof(ModelData, y[2]), "y3"},
    {3, V_REAL, SET_NEVER, offsetof(ModelData, dy[0]), "der(y1)"},
    {4, V_REAL, SET_NEVER, offsetof(ModelData, dy[1]), "der(y2)"},
    {5, V_REAL, SET_NEVER, offsetof(ModelData, dy[2]), "der(y3)"},
    {6, V_REAL, SET_START, offsetof(ModelData, k1), "k1"},
    {7, V_REAL, SET_START, offsetof(ModelData, k2), "k2"},
    {8, V_REAL, SET_START, offsetof(ModelData, k3), "k3"},
    {9, V_REAL, SET_NEVER, offsetof(ModelData, total), "total"},
};

static const VarInfo *model_variables(size_t *n) {
    *n = sizeof VARIABLES / sizeof VARIABLES[0];
    return VARIABLES;
}

static void model_start(ModelData *m) {
    memset(m, 0, sizeof *m);
    m->y[0] = 1.0;
    m->k1 = 0.04;
    m->k2 = 3e7;
    m->k3 = 1e4;
}

static void model_update(ModelData *m) {
    double y1 = m->y[0], y2 = m->y[1], y3 = m->y[2];
    m->dy[0] = -m->k1 * y1 + m->k3 * y2 * y3;
    m->dy[2] = m->k2 * y2 * y2;
    m->dy[1] = -m->dy[0] - m->dy[2];
    m->total = y1 + y2 + y3;
}

static fmi2Status model_check(Instance *c) {
    (void)c;
    return fmi2OK;
}

static void model_get_states(const ModelData *m, double x[]) { memcpy(x, m->y, sizeof m->y); }

static void model_set_states(ModelData *m, const double x[]) { memcpy(m->y, x, sizeof m->y); }

static void model_get_derivatives(const ModelData *m, double dx[]) { memcpy(dx, m->dy, sizeof m->dy); }

static void model_get_indicators(const ModelData *m, double z[]) {
    (void)m;
    (void)z;
}

static void model_event(Instance *c, fmi2EventInfo *info) {
    (void)c;
    (void)info;
}
