/* ball3: an FMI 3.0 Model Exchange ball that bounces (state events) under a clock that ticks (time events), with a
 * continuous input and a discrete one.
 *
 *   der(h) = v, der(v) = lift - g; at the floor (h <= 0) falling: v := -e*v, bounces += 1; at rest (h = v = 0,
 *   contact) once a bounce is slower than v_min, as tests/fmus/c/bouncing_ball.c;
 *   ticks := k at the k-th time event, startTime + k*period (computed from k: no drift);
 *   shown = level (a discrete output of the discrete input level, set in Event Mode as FMI 3.0 requires).
 *
 * One event indicator, z = h (1 once the ball rests).
 */
#define MODEL_TOKEN "{b3a11c0e-3d2f-4a5b-9c8d-7e6f5a4b3c21}"
#define MODEL_N_STATES 2
#define MODEL_N_INDICATORS 1

typedef struct {
    double time, h, der_h, v, der_v, g, e, v_min, period, lift, z;
    int level, bounces, contact, ticks, shown;
} ModelData;

#include "fmu3_common.h"

static const VarInfo VARIABLES[] = {
    {0, V_FLOAT64, SET_NEVER, offsetof(ModelData, time), "time"},
    {1, V_FLOAT64, SET_START, offsetof(ModelData, h), "h"},
    {2, V_FLOAT64, SET_NEVER, offsetof(ModelData, der_h), "der(h)"},
    {3, V_FLOAT64, SET_START, offsetof(ModelData, v), "v"},
    {4, V_FLOAT64, SET_NEVER, offsetof(ModelData, der_v), "der(v)"},
    {5, V_FLOAT64, SET_START, offsetof(ModelData, g), "g"},
    {6, V_FLOAT64, SET_START, offsetof(ModelData, e), "e"},
    {7, V_FLOAT64, SET_START, offsetof(ModelData, v_min), "v_min"},
    {8, V_FLOAT64, SET_START, offsetof(ModelData, period), "period"},
    {9, V_FLOAT64, SET_CONTINUOUS, offsetof(ModelData, lift), "lift"},
    {10, V_INT32, SET_DISCRETE, offsetof(ModelData, level), "level"},
    {11, V_INT32, SET_NEVER, offsetof(ModelData, bounces), "bounces"},
    {12, V_BOOLEAN, SET_NEVER, offsetof(ModelData, contact), "contact"},
    {13, V_INT32, SET_NEVER, offsetof(ModelData, ticks), "ticks"},
    {14, V_INT32, SET_NEVER, offsetof(ModelData, shown), "shown"},
    {15, V_FLOAT64, SET_NEVER, offsetof(ModelData, z), "z"},
};

static const VarInfo *model_variables(size_t *n) {
    *n = sizeof VARIABLES / sizeof VARIABLES[0];
    return VARIABLES;
}

static void model_start(ModelData *m) {
    memset(m, 0, sizeof *m);
    m->h = 1.0;
    m->g = 9.81;
    m->e = 0.7;
    m->v_min = 0.1;
    m->period = 0.25;
}

static void model_update(Instance *c) {
    ModelData *m = &c->m;
    m->time = c->time;
    m->der_h = m->contact ? 0.0 : m->v;
    m->der_v = m->contact ? 0.0 : m->lift - m->g;
    m->z = m->contact ? 1.0 : m->h;
}

static fmi3Status model_check(Instance *c) {
    if (!(c->m.e >= 0.0 && c->m.e <= 1.0) || !(c->m.v_min >= 0.0) || !(c->m.period > 0.0) || isinf(c->m.period)) {
        LOG_ERROR(c, "e = %g must be in [0, 1], v_min = %g at least 0 and period = %g a finite number > 0", c->m.e,
                  c->m.v_min, c->m.period);
        return fmi3Error;
    }
    return fmi3OK;
}

static void model_get_states(const ModelData *m, double x[]) {
    x[0] = m->h;
    x[1] = m->v;
}

static void model_set_states(ModelData *m, const double x[]) {
    m->h = x[0];
    m->v = x[1];
}

static void model_get_derivatives(const ModelData *m, double dx[]) {
    dx[0] = m->der_h;
    dx[1] = m->der_v;
}

static void model_get_indicators(const ModelData *m, double z[]) { z[0] = m->z; }

static double tick_time(const Instance *c, int k) { return c->start_time + (double)k * c->m.period; }

static void model_event(Instance *c, EventInfo *info) {
    ModelData *m = &c->m;
    if (!m->contact && m->h <= 0.0) {
        m->h = 0.0;
        if (m->v < 0.0) {
            m->v = -m->e * m->v;
            m->bounces += 1;
            LOG_EVENT(c, "bounce %d at t = %.9g: v = %g", m->bounces, c->time, m->v);
        }
        if (m->v < m->v_min || m->v == 0.0) {
            m->v = 0.0;
            m->contact = 1;
        }
        info->values_changed = fmi3True;
    }
    if (c->time >= tick_time(c, m->ticks + 1) - 1e-12 * fmax(1.0, fabs(c->time))) {
        m->ticks += 1; /* one tick a call: a late call asks for another */
        info->discrete_states_need_update = c->time >= tick_time(c, m->ticks + 1);
    }
    m->shown = m->level;
    info->next_time_defined = fmi3True;
    info->next_time = tick_time(c, m->ticks + 1);
}
