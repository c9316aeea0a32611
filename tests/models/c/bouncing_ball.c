/* bouncing_ball: a ball falling onto the floor and bouncing back with restitution e (Model Exchange and
 * Co-Simulation).
 *
 *   der(h) = v, der(v) = -g; at the floor (h <= 0) falling: v := -e*v, h := 0, bounces += 1;
 *   when the speed after a bounce is below v_min the ball rests: h = v = 0, the derivatives 0, contact = true.
 *
 * Model Exchange: one event indicator, h (1 while the ball rests, so no more events); the bounce happens in
 * fmi2NewDiscreteStates when h <= 0 (h is set back to 0; the speed is reversed when falling). An event with h > 0,
 * as a fixed-step integrator reports right after a bounce (the indicator's previous value was the one below 0),
 * changes nothing.
 * Co-Simulation: fixed-step forward Euler inside fmi2DoStep, sub-steps of at most 1 ms that end on the
 * communication point; a sub-step that ends with h < 0 bounces the ball there.
 *
 * v_min is 0.1 m/s by default (the lowest bounce is then 0.5 mm high and 20 ms long). With 1e-3 m/s the last bounces
 * are under 1e-7 m, below a variable-step solver's absolute tolerance (fmpy's CVode: 1e-5 for the nominal 1): it then
 * reports thousands of events at the floor before the ball rests. Forward Euler gains about g*dt of speed per bounce,
 * so its bounces settle where that gain matches the loss: about 0.036 m/s with the 1 ms sub-steps of fmi2DoStep (the
 * Co-Simulation ball rests with the default v_min) and about 0.36 m/s for a Model Exchange host's Euler with 10 ms
 * steps (never at rest unless v_min is above that).
 */
#define MODEL_GUID "{3f4b2a10-8d61-4c2e-9a57-0b0a11ba11e1}"
#define MODEL_HAS_ME 1
#define MODEL_HAS_CS 1
#define MODEL_N_STATES 2
#define MODEL_N_INDICATORS 1

typedef struct {
    double h, der_h, v, der_v, g, e, v_min;
    int bounces, contact;
} ModelData;

#include "fmu_common.h"

#define SUB_STEP 1e-3

static const VarInfo VARIABLES[] = {
    {0, V_REAL, SET_START, offsetof(ModelData, h), "h"},
    {1, V_REAL, SET_NEVER, offsetof(ModelData, der_h), "der(h)"},
    {2, V_REAL, SET_START, offsetof(ModelData, v), "v"},
    {3, V_REAL, SET_NEVER, offsetof(ModelData, der_v), "der(v)"},
    {4, V_REAL, SET_START, offsetof(ModelData, g), "g"},
    {5, V_REAL, SET_ALWAYS, offsetof(ModelData, e), "e"},
    {6, V_REAL, SET_START, offsetof(ModelData, v_min), "v_min"},
    {7, V_INTEGER, SET_START, offsetof(ModelData, bounces), "bounces"},
    {8, V_BOOLEAN, SET_START, offsetof(ModelData, contact), "contact"},
};

static const VarInfo *model_variables(size_t *n) {
    *n = sizeof VARIABLES / sizeof VARIABLES[0];
    return VARIABLES;
}

static void model_start(ModelData *m) {
    m->h = 1.0;
    m->v = 0.0;
    m->g = 9.81;
    m->e = 0.7;
    m->v_min = 0.1;
    m->bounces = 0;
    m->contact = 0;
}

static void model_update(ModelData *m) {
    m->der_h = m->contact ? 0.0 : m->v;
    m->der_v = m->contact ? 0.0 : -m->g;
}

static fmi2Status model_check(Instance *c) {
    if (!(c->m.e >= 0.0 && c->m.e <= 1.0)) {
        LOG_ERROR(c, "the restitution e = %g is not in [0, 1]", c->m.e);
        return fmi2Error;
    }
    if (!(c->m.v_min >= 0.0)) {
        LOG_ERROR(c, "v_min = %g is negative", c->m.v_min);
        return fmi2Error;
    }
    if (!isfinite(c->m.h) || !isfinite(c->m.v) || !isfinite(c->m.g)) {
        LOG_ERROR(c, "h, v and g must be finite");
        return fmi2Error;
    }
    return fmi2OK;
}

/* The ball at the floor (h <= 0): back to h = 0, the speed reversed and reduced when falling, at rest when slow. */
static void bounce(Instance *c) {
    ModelData *m = &c->m;
    m->h = 0.0;
    if (m->v < 0.0) {
        m->v = -m->e * m->v;
        m->bounces += 1;
        LOG_EVENT(c, "bounce %d at t = %.9g: v = %g", m->bounces, c->time, m->v);
    }
    if (m->v < m->v_min || m->v == 0.0) {
        m->v = 0.0;
        m->contact = 1;
        LOG_EVENT(c, "the ball rests from t = %.9g", c->time);
    }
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

static void model_get_indicators(const ModelData *m, double z[]) { z[0] = m->contact ? 1.0 : m->h; }

static void model_event(Instance *c, fmi2EventInfo *info) {
    if (!c->m.contact && c->m.h <= 0.0) {
        bounce(c);
        info->valuesOfContinuousStatesChanged = fmi2True;
    }
}

static fmi2Status model_do_step(Instance *c, double step) {
    ModelData *m = &c->m;
    double n = ceil(step / SUB_STEP - 1e-9), dt, t0 = c->time;
    long i, count;
    if (n < 1.0) n = 1.0;
    count = (long)n;
    dt = step / n;
    for (i = 0; i < count && !m->contact; i++) {
        double v = m->v;
        m->h += dt * v;
        m->v -= dt * m->g;
        if (m->h < 0.0) {
            c->time = t0 + (double)(i + 1) * dt; /* for the log */
            bounce(c);
        }
    }
    c->time = t0;
    return fmi2OK;
}
