/* feed: a direct feedthrough beside a state, for the master's loops, records and logs (Co-Simulation only).
 *
 *   z = k*u + c + a*sin(omega*t)   (direct feedthrough from u; its dependencies declared: u)
 *   w = v                          (no dependencies declared: by FMI 2.0 it depends on every input, u and v)
 *   y = x, der(x) = (u - x)/T      (no feedthrough: dependencies="", x by forward Euler over each step)
 *
 * x is a local variable, also named `position` (an alias: the same value reference); rate = 1/T is a calculated
 * parameter; steps (a local Integer) counts the steps taken. A step that would end past t_discard is not taken: it
 * returns fmi2Discard after a message formatted by the host's logger, as FMI 2.0 has it (a printf format and its
 * values), with a variable reference (#r1#, t_discard) and an escaped '#'; with the parameter anonymous_log set, the
 * message goes to the logger with a NULL componentEnvironment, as some FMUs pass it.
 */
#define MODEL_GUID "{5e6d7c8b-9a0f-4e1d-8c2b-3a4f5e6d7c80}"
#define MODEL_HAS_ME 0
#define MODEL_HAS_CS 1
#define MODEL_N_STATES 0
#define MODEL_N_INDICATORS 0

typedef struct {
    double k, t_discard, T, u, v, z, w, y, x, rate, c, a, omega, time;
    int steps, anonymous_log;
} ModelData;

#include "fmu_common.h"

static const VarInfo VARIABLES[] = {
    {0, V_REAL, SET_START, offsetof(ModelData, k), "k"},
    {1, V_REAL, SET_START, offsetof(ModelData, t_discard), "t_discard"},
    {2, V_REAL, SET_START, offsetof(ModelData, T), "T"},
    {3, V_REAL, SET_ALWAYS, offsetof(ModelData, u), "u"},
    {4, V_REAL, SET_ALWAYS, offsetof(ModelData, v), "v"},
    {5, V_REAL, SET_NEVER, offsetof(ModelData, z), "z"},
    {6, V_REAL, SET_NEVER, offsetof(ModelData, w), "w"},
    {7, V_REAL, SET_NEVER, offsetof(ModelData, y), "y"},
    {8, V_REAL, SET_START, offsetof(ModelData, x), "x"},
    {9, V_REAL, SET_NEVER, offsetof(ModelData, rate), "rate"},
    {10, V_REAL, SET_START, offsetof(ModelData, c), "c"},
    {11, V_REAL, SET_START, offsetof(ModelData, a), "a"},
    {12, V_REAL, SET_START, offsetof(ModelData, omega), "omega"},
    {13, V_INTEGER, SET_NEVER, offsetof(ModelData, steps), "steps"},
    {14, V_BOOLEAN, SET_START, offsetof(ModelData, anonymous_log), "anonymous_log"},
};

static const VarInfo *model_variables(size_t *n) {
    *n = sizeof VARIABLES / sizeof VARIABLES[0];
    return VARIABLES;
}

static void model_start(ModelData *m) {
    memset(m, 0, sizeof *m);
    m->k = 0.5;
    m->t_discard = 1e300;
    m->T = 0.1;
}

static void model_update(ModelData *m) {
    m->z = m->k * m->u + m->c + m->a * sin(m->omega * m->time);
    m->w = m->v;
    m->y = m->x;
    m->rate = 1.0 / m->T;
}

static fmi2Status model_check(Instance *c) {
    c->m.time = c->time; /* the start time */
    model_update(&c->m);
    if (!(c->m.T > 0.0) || isinf(c->m.T)) {
        LOG_ERROR(c, "the time constant T = %g is not a finite number > 0", c->m.T);
        return fmi2Error;
    }
    return fmi2OK;
}

static fmi2Status model_do_step(Instance *c, double h) {
    ModelData *m = &c->m;
    if (c->time + h > m->t_discard) {
        if (c->logger != NULL) /* the host formats the message: a printf format and its values */
            c->logger(m->anonymous_log ? NULL : c->env, c->name, fmi2Discard, "logStatusDiscard",
                      "[%s] cannot evaluate the model at t = %.6f s, beyond t_discard = %.6f s (#r1# is %g; ##%d, "
                      "100%%)", c->name, c->time + h, m->t_discard, m->t_discard, m->steps);
        return fmi2Discard;
    }
    m->x += h * (m->u - m->x) / m->T;
    m->steps += 1;
    m->time = c->time + h; /* the time the outputs are computed at (model_update) */
    return fmi2OK;
}
