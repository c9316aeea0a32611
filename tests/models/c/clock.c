/* clock: time events every `period` seconds (Model Exchange only, no continuous states, no event indicators).
 *
 * The k-th time event is at startTime + k*period (k = 1, 2, ...; computed from k, so no drift): there ticks := k,
 * phase toggles between low (1) and high (2), starting low, and level := ticks. fmi2NewDiscreteStates always defines
 * the next event time; when called late by more than one period it handles one tick per call and asks for another
 * (newDiscreteStatesNeeded), so no tick is lost.
 */
#define MODEL_GUID "{a7c1d9e2-4b3f-4e8a-b6d0-c10c0c10c0c1}"
#define MODEL_HAS_ME 1
#define MODEL_HAS_CS 0
#define MODEL_N_STATES 0
#define MODEL_N_INDICATORS 0

typedef struct {
    double period, level;
    int ticks, phase;
} ModelData;

#include "fmu_common.h"

enum { PHASE_LOW = 1, PHASE_HIGH = 2 };

static const VarInfo VARIABLES[] = {
    {0, V_REAL, SET_START, offsetof(ModelData, period), "period"},
    {1, V_INTEGER, SET_START, offsetof(ModelData, ticks), "ticks"},
    {2, V_INTEGER, SET_START, offsetof(ModelData, phase), "phase"},
    {3, V_REAL, SET_START, offsetof(ModelData, level), "level"},
};

static const VarInfo *model_variables(size_t *n) {
    *n = sizeof VARIABLES / sizeof VARIABLES[0];
    return VARIABLES;
}

static void model_start(ModelData *m) {
    m->period = 0.25;
    m->ticks = 0;
    m->phase = PHASE_LOW;
    m->level = 0.0;
}

static void model_update(ModelData *m) { (void)m; }

static fmi2Status model_check(Instance *c) {
    if (!(c->m.period > 0.0) || isinf(c->m.period)) {
        LOG_ERROR(c, "the period %g is not a finite number > 0", c->m.period);
        return fmi2Error;
    }
    if (c->m.ticks < 0) {
        LOG_ERROR(c, "ticks = %d is negative", c->m.ticks);
        return fmi2Error;
    }
    if (c->m.phase != PHASE_LOW && c->m.phase != PHASE_HIGH) {
        LOG_ERROR(c, "phase = %d is neither low (1) nor high (2)", c->m.phase);
        return fmi2Error;
    }
    return fmi2OK;
}

static void model_get_states(const ModelData *m, double x[]) {
    (void)m;
    (void)x;
}

static void model_set_states(ModelData *m, const double x[]) {
    (void)m;
    (void)x;
}

static void model_get_derivatives(const ModelData *m, double dx[]) {
    (void)m;
    (void)dx;
}

static void model_get_indicators(const ModelData *m, double z[]) {
    (void)m;
    (void)z;
}

static double event_time(const Instance *c, int k) { return c->start_time + (double)k * c->m.period; }

/* The event is due when the time is at it, to a billionth of the period (a host's time may come from a sum of
 * steps); a tolerance relative to the time itself would fire whole steps early at large times. */
static int due(const Instance *c, double t_event) {
    return c->time >= t_event - 1e-9 * c->m.period;
}

static void model_event(Instance *c, fmi2EventInfo *info) {
    ModelData *m = &c->m;
    if (due(c, event_time(c, m->ticks + 1))) {
        m->ticks += 1;
        m->phase = (m->phase == PHASE_LOW) ? PHASE_HIGH : PHASE_LOW;
        m->level = (double)m->ticks;
        LOG_EVENT(c, "tick %d at t = %.9g: phase %s", m->ticks, c->time, m->phase == PHASE_LOW ? "low" : "high");
        info->newDiscreteStatesNeeded = due(c, event_time(c, m->ticks + 1)) ? fmi2True : fmi2False;
    }
    info->nextEventTimeDefined = fmi2True;
    info->nextEventTime = event_time(c, m->ticks + 1);
}
