/* A plain C FMI 2.0 co-simulation host that checks an FMU against the standard's calling rules, as a careless tool or
 * a fuzzer calls it (dlopen RTLD_NOW | RTLD_LOCAL, nothing preloaded, no Python of its own).
 *
 *   fmi_check table SPEC        every FMI function in every state a host can reach: prints "STATE FUNCTION STATUS"
 *   fmi_check variables SPEC    fmi2Set* of every variable in instantiated, initializationMode and stepComplete, with
 *                               a valid value and with invalid ones: prints "STATE VARIABLE CASE STATUS"
 *   fmi_check arguments SPEC    bad arguments in stepComplete (NULL arrays, unknown value references, steps, ...):
 *                               prints "CASE STATUS LOGGED" (LOGGED: 1 when a line naming the function was logged)
 *   fmi_check instantiate SPEC  fmi2Instantiate with bad arguments: prints "CASE RESULT LINES"
 *   fmi_check cycles SPEC N     N times: load the FMU, instantiate, step, free, unload; prints the resident set size
 *                               after half of the cycles and at the end ("cycles N KB KB": the first half lets the
 *                               allocators and the garbage collector settle)
 *   fmi_check together SPEC N   four threads at once with one instance each, the process's first instances, then N
 *                               instances of the first FMU alive at once, stepped in turn: every run must give the
 *                               clean run's outputs bit for bit
 *   fmi_check fuzz SPEC SEED N  N seeded random sequences of 1-30 calls with random arguments, checked against a model
 *                               of the standard's state machine written here from the standard (not from the FMU);
 *                               then a clean run that must repeat the one made before the fuzz bit for bit.
 *                               Prints a summary line; exit 1 and the first mismatches when the FMU and the model
 *                               disagree.
 *
 * The SPEC file, one item per line (the test writes it from the model description):
 *   fmu DIR MODEL_IDENTIFIER GUID
 *   var VR TYPE CAUSALITY VARIABILITY MIN MAX START NAME   (TYPE r i b s; CAUSALITY p i o l; VARIABILITY f t d c;
 *                                                          MIN MAX as numbers or -inf/inf; START a valid value, or -)
 *   fail VR VALUE      a value that makes the first step fail in the model (reaches 'step failed'), optional: an
 *                      input's, set before the step, or a parameter's, set in initialization mode
 *   string VR VALUE... a String value the model refuses at initialisation (optional), for the fuzz
 * Several fmu blocks may follow each other (the fuzz then also calls one FMU with another's instance and states).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <float.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"

#define MAX_VARS 512
#define MAX_FMUS 8

typedef struct {
    unsigned vr;
    char type, causality, variability;
    double min, max, start;
    char text[256]; /* a String start value */
    int has_start;
    char name[128];
} Var;

typedef struct Fmu {
    char dir[4096], id[256], guid[256], resources[4200];
    void *handle;
    Var vars[MAX_VARS];
    int n;
    int fail_vr;
    double fail_value;
    char bad_string[256];
    int bad_string_vr;
#define FMI(name) fmi2##name##TYPE *name;
    FMI(Instantiate) FMI(FreeInstance) FMI(SetDebugLogging) FMI(SetupExperiment) FMI(EnterInitializationMode)
    FMI(ExitInitializationMode) FMI(Terminate) FMI(Reset) FMI(GetReal) FMI(GetInteger) FMI(GetBoolean)
    FMI(GetString) FMI(SetReal) FMI(SetInteger) FMI(SetBoolean) FMI(SetString) FMI(GetFMUstate) FMI(SetFMUstate)
    FMI(FreeFMUstate) FMI(SerializedFMUstateSize) FMI(SerializeFMUstate) FMI(DeSerializeFMUstate)
    FMI(GetDirectionalDerivative) FMI(SetRealInputDerivatives) FMI(GetRealOutputDerivatives) FMI(DoStep)
    FMI(CancelStep) FMI(GetStatus) FMI(GetRealStatus) FMI(GetIntegerStatus) FMI(GetBooleanStatus)
    FMI(GetStringStatus)
#undef FMI
} Fmu;

static Fmu fmus[MAX_FMUS];
static int n_fmus;

/* -- the logger: what the FMU said during the last call ----------------------------------------------------------- */

static char last_message[8192];
static int messages, contract_messages, model_messages, error_messages;
static int verbose;
/* a careless logger: on an error line it calls back into the FMU, with another list of value references */
static struct {
    struct Fmu *f;
    fmi2Component c;
    fmi2ValueReference vr[2];
    int status;
} calling_back;

static void call_back(void);

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    char text[8192];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    messages++;
    if (status >= fmi2Error) error_messages++;
    /* the bridge's own lines name the FMI function first; the model's name the model */
    if (strncmp(text, "fmi2", 4) == 0) contract_messages++;
    else model_messages++;
    snprintf(last_message, sizeof last_message, "%s", text);
    if (verbose) fprintf(stderr, "[%d %s] %s: %s\n", (int)status, category ? category : "", name ? name : "", text);
    if (calling_back.f != NULL && status >= fmi2Error) call_back();
}

static void reset_log(void) {
    messages = contract_messages = model_messages = error_messages = 0;
    last_message[0] = '\0';
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

/* -- reading the spec ------------------------------------------------------------------------------------------ */

static double number(const char *text) {
    if (strcmp(text, "inf") == 0) return INFINITY;
    if (strcmp(text, "-inf") == 0) return -INFINITY;
    return strtod(text, NULL);
}

#define SYMBOL(f, name)                                                                    \
    if (((f)->name = (fmi2##name##TYPE *)dlsym((f)->handle, "fmi2" #name)) == NULL) {      \
        fprintf(stderr, "fmi_check: %s has no fmi2%s\n", (f)->id, #name);                 \
        exit(3);                                                                           \
    }

static void load(Fmu *f) {
    char path[8192];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", f->dir, f->id);
    snprintf(f->resources, sizeof f->resources, "file://%s/resources", f->dir);
    f->handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (f->handle == NULL) {
        fprintf(stderr, "fmi_check: dlopen %s: %s\n", path, dlerror());
        exit(3);
    }
    SYMBOL(f, Instantiate) SYMBOL(f, FreeInstance) SYMBOL(f, SetDebugLogging) SYMBOL(f, SetupExperiment)
    SYMBOL(f, EnterInitializationMode) SYMBOL(f, ExitInitializationMode) SYMBOL(f, Terminate) SYMBOL(f, Reset)
    SYMBOL(f, GetReal) SYMBOL(f, GetInteger) SYMBOL(f, GetBoolean) SYMBOL(f, GetString) SYMBOL(f, SetReal)
    SYMBOL(f, SetInteger) SYMBOL(f, SetBoolean) SYMBOL(f, SetString) SYMBOL(f, GetFMUstate) SYMBOL(f, SetFMUstate)
    SYMBOL(f, FreeFMUstate) SYMBOL(f, SerializedFMUstateSize) SYMBOL(f, SerializeFMUstate)
    SYMBOL(f, DeSerializeFMUstate) SYMBOL(f, GetDirectionalDerivative) SYMBOL(f, SetRealInputDerivatives)
    SYMBOL(f, GetRealOutputDerivatives) SYMBOL(f, DoStep) SYMBOL(f, CancelStep) SYMBOL(f, GetStatus)
    SYMBOL(f, GetRealStatus) SYMBOL(f, GetIntegerStatus) SYMBOL(f, GetBooleanStatus) SYMBOL(f, GetStringStatus)
}

static void read_spec(const char *file) {
    char line[16384];
    FILE *in = fopen(file, "r");
    Fmu *f = NULL;
    if (in == NULL) {
        fprintf(stderr, "fmi_check: cannot read %s\n", file);
        exit(2);
    }
    while (fgets(line, sizeof line, in) != NULL) {
        char word[64], a[4096], b[4096], c[4096], d[64], e[64], g[64], h[256], name[256];
        line[strcspn(line, "\n")] = '\0';
        if (sscanf(line, "%63s", word) != 1 || word[0] == '#') continue;
        if (strcmp(word, "fmu") == 0 && sscanf(line, "%*s %4095s %4095s %4095s", a, b, c) == 3) {
            f = &fmus[n_fmus++];
            memset(f, 0, sizeof *f);
            snprintf(f->dir, sizeof f->dir, "%s", a);
            snprintf(f->id, sizeof f->id, "%s", b);
            snprintf(f->guid, sizeof f->guid, "%s", c);
            f->fail_vr = f->bad_string_vr = -1;
            load(f);
        } else if (f && strcmp(word, "var") == 0 &&
                   sscanf(line, "%*s %4095s %4095s %4095s %63s %63s %63s %63s %255s %255s", a, b, c, d, e, g, h,
                          name, name) >= 8) {
            Var *v = &f->vars[f->n++];
            char *last = strrchr(line, ' ');
            v->vr = (unsigned)strtoul(a, NULL, 10);
            v->type = b[0];
            v->causality = c[0];
            v->variability = d[0];
            v->min = number(e);
            v->max = number(g);
            v->has_start = strcmp(h, "-") != 0;
            if (v->type == 's') snprintf(v->text, sizeof v->text, "%s", strcmp(h, "''") ? h : "");
            else v->start = v->has_start ? number(h) : 0.0;
            snprintf(v->name, sizeof v->name, "%s", last ? last + 1 : "?");
        } else if (f && strcmp(word, "fail") == 0 && sscanf(line, "%*s %4095s %4095s", a, b) == 2) {
            f->fail_vr = atoi(a);
            f->fail_value = number(b);
        } else if (f && strcmp(word, "string") == 0 && sscanf(line, "%*s %4095s %4095s", a, b) == 2) {
            f->bad_string_vr = atoi(a);
            snprintf(f->bad_string, sizeof f->bad_string, "%s", b);
        }
    }
    fclose(in);
    if (n_fmus == 0) {
        fprintf(stderr, "fmi_check: %s names no FMU\n", file);
        exit(2);
    }
}

static const Var *first(const Fmu *f, char type, const char *causalities) {
    for (int i = 0; i < f->n; i++)
        if (f->vars[i].type == type && strchr(causalities, f->vars[i].causality)) return &f->vars[i];
    return NULL;
}

/* -- the states a host can reach, and every function called with valid arguments ------------------------------ */

static const char *STATES[] = {"instantiated", "initializationMode", "stepComplete", "stepFailed", "terminated",
                               "error"};
#define N_STATES (sizeof STATES / sizeof *STATES)
#define H 1e-3

static fmi2Component instantiate(Fmu *f, fmi2Boolean logging) {
    return f->Instantiate("check", fmi2CoSimulation, f->guid, f->resources, &callbacks, fmi2False, logging);
}

static int failing_parameter(const Fmu *f) {
    for (int i = 0; i < f->n; i++)
        if ((int)f->vars[i].vr == f->fail_vr && f->vars[i].type == 'r') return f->vars[i].causality == 'p';
    return 0;
}

/* A fresh instance in `state`, or NULL when the FMU offers no way there (no failing input for 'step failed'). */
static fmi2Component reach(Fmu *f, const char *state) {
    fmi2Component c = instantiate(f, fmi2True);
    if (c == NULL) {
        fprintf(stderr, "fmi_check: fmi2Instantiate of %s failed: %s\n", f->id, last_message);
        exit(3);
    }
    if (strcmp(state, "instantiated") == 0) return c;
    if (f->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 1.0) != fmi2OK || f->EnterInitializationMode(c) != fmi2OK)
        goto broken;
    if (strcmp(state, "initializationMode") == 0) return c;
    if (strcmp(state, "stepFailed") == 0 && f->fail_vr >= 0 && failing_parameter(f)) {
        fmi2ValueReference vr = (fmi2ValueReference)f->fail_vr;
        if (f->SetReal(c, &vr, 1, &f->fail_value) != fmi2OK) goto broken;
    }
    if (f->ExitInitializationMode(c) != fmi2OK) goto broken;
    if (strcmp(state, "stepComplete") == 0) return c;
    if (strcmp(state, "terminated") == 0) {
        if (f->Terminate(c) != fmi2OK) goto broken;
        return c;
    }
    if (strcmp(state, "error") == 0) {
        if (f->DoStep(c, 123.0, H, fmi2True) != fmi2Error) goto broken; /* not the FMU's time */
        return c;
    }
    if (f->fail_vr < 0) {
        f->FreeInstance(c);
        return NULL;
    }
    if (!failing_parameter(f)) {
        fmi2ValueReference vr = (fmi2ValueReference)f->fail_vr;
        if (f->SetReal(c, &vr, 1, &f->fail_value) != fmi2OK) goto broken;
    }
    if (f->DoStep(c, 0.0, H, fmi2True) != fmi2Discard) goto broken;
    return c;
broken:
    fprintf(stderr, "fmi_check: %s could not be brought to '%s': %s\n", f->id, state, last_message);
    exit(3);
}

static const char *FUNCTIONS[] = {
    "fmi2SetDebugLogging", "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
    "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal",
    "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
    "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus", "fmi2FreeInstance"};
#define N_FUNCTIONS (sizeof FUNCTIONS / sizeof *FUNCTIONS)

/* value references for a getter or setter of `type`: the first variable of that type and causality, or none */
static size_t pick(const Fmu *f, char type, const char *causalities, fmi2ValueReference *vr) {
    const Var *v = first(f, type, causalities);
    if (v == NULL) return 0;
    *vr = v->vr;
    return 1;
}

/* Call `function` with valid arguments in the instance's state; the FMU state `saved` was taken in that state. */
static int call(Fmu *f, fmi2Component c, const char *function, fmi2FMUstate saved) {
    fmi2ValueReference vr = 0;
    fmi2Real real = 0.0;
    fmi2Integer integer = 0;
    fmi2Boolean boolean = fmi2False;
    fmi2String string = "";
    fmi2Status status_value;
    size_t n, size = 0;
    const Var *v;
#define IS(name) (strcmp(function, name) == 0)
    if (IS("fmi2SetDebugLogging")) return f->SetDebugLogging(c, fmi2True, 0, NULL);
    if (IS("fmi2SetupExperiment")) return f->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 10.0);
    if (IS("fmi2EnterInitializationMode")) return f->EnterInitializationMode(c);
    if (IS("fmi2ExitInitializationMode")) return f->ExitInitializationMode(c);
    if (IS("fmi2Terminate")) return f->Terminate(c);
    if (IS("fmi2Reset")) return f->Reset(c);
    if (IS("fmi2GetReal")) return n = pick(f, 'r', "o", &vr), f->GetReal(c, &vr, n, &real);
    if (IS("fmi2GetInteger")) return n = pick(f, 'i', "poil", &vr), f->GetInteger(c, &vr, n, &integer);
    if (IS("fmi2GetBoolean")) return n = pick(f, 'b', "poil", &vr), f->GetBoolean(c, &vr, n, &boolean);
    if (IS("fmi2GetString")) return n = pick(f, 's', "poil", &vr), f->GetString(c, &vr, n, &string);
    if (IS("fmi2SetReal")) {
        n = pick(f, 'r', "i", &vr);
        v = first(f, 'r', "i");
        real = v ? v->start : 0.0;
        return f->SetReal(c, &vr, n, &real);
    }
    if (IS("fmi2SetInteger")) return n = pick(f, 'i', "i", &vr), f->SetInteger(c, &vr, n, &integer);
    if (IS("fmi2SetBoolean")) return n = pick(f, 'b', "i", &vr), f->SetBoolean(c, &vr, n, &boolean);
    if (IS("fmi2SetString")) return n = pick(f, 's', "i", &vr), f->SetString(c, &vr, n, &string);
    if (IS("fmi2GetFMUstate")) {
        fmi2FMUstate state = NULL;
        int status = f->GetFMUstate(c, &state);
        if (state) f->FreeFMUstate(c, &state);
        return status;
    }
    if (IS("fmi2SetFMUstate")) return f->SetFMUstate(c, saved);
    if (IS("fmi2FreeFMUstate")) return f->FreeFMUstate(c, &saved);
    if (IS("fmi2SerializedFMUstateSize")) return f->SerializedFMUstateSize(c, saved, &size);
    if (IS("fmi2SerializeFMUstate")) {
        static fmi2Byte buffer[1 << 20];
        return f->SerializeFMUstate(c, saved, buffer, sizeof buffer);
    }
    if (IS("fmi2DeSerializeFMUstate")) {
        static fmi2Byte buffer[1 << 20];
        fmi2FMUstate state = NULL;
        int status;
        if (saved == NULL || f->SerializedFMUstateSize(c, saved, &size) != fmi2OK ||
            f->SerializeFMUstate(c, saved, buffer, size) != fmi2OK)
            size = 0; /* the state cannot be serialized here: the call gets no bytes */
        status = f->DeSerializeFMUstate(c, buffer, size, &state);
        if (state) f->FreeFMUstate(c, &state);
        return status;
    }
    if (IS("fmi2GetDirectionalDerivative")) {
        fmi2ValueReference known = 0, unknown = 0;
        fmi2Real dv = 1.0, out = 0.0;
        return f->GetDirectionalDerivative(c, &unknown, 1, &known, 1, &dv, &out);
    }
    if (IS("fmi2SetRealInputDerivatives")) {
        fmi2Integer order = 1;
        n = pick(f, 'r', "i", &vr);
        return f->SetRealInputDerivatives(c, &vr, n, &order, &real);
    }
    if (IS("fmi2GetRealOutputDerivatives")) {
        fmi2Integer order = 1;
        n = pick(f, 'r', "o", &vr);
        return f->GetRealOutputDerivatives(c, &vr, n, &order, &real);
    }
    if (IS("fmi2DoStep")) return f->DoStep(c, 0.0, H, fmi2True);
    if (IS("fmi2CancelStep")) return f->CancelStep(c);
    if (IS("fmi2GetStatus")) return f->GetStatus(c, fmi2DoStepStatus, &status_value);
    if (IS("fmi2GetRealStatus")) return f->GetRealStatus(c, fmi2LastSuccessfulTime, &real);
    if (IS("fmi2GetIntegerStatus")) return f->GetIntegerStatus(c, fmi2DoStepStatus, &integer);
    if (IS("fmi2GetBooleanStatus")) return f->GetBooleanStatus(c, fmi2Terminated, &boolean);
    if (IS("fmi2GetStringStatus")) return f->GetStringStatus(c, fmi2PendingStatus, &string);
    if (IS("fmi2FreeInstance")) return f->FreeInstance(c), -1;
#undef IS
    fprintf(stderr, "fmi_check: no function %s\n", function);
    exit(2);
}

static int table(void) {
    for (int k = 0; k < n_fmus; k++) {
        Fmu *f = &fmus[k];
        for (size_t s = 0; s < N_STATES; s++) {
            for (size_t i = 0; i < N_FUNCTIONS; i++) {
                fmi2FMUstate saved = NULL;
                fmi2Component c = reach(f, STATES[s]);
                int status;
                if (c == NULL) break; /* the state cannot be reached in this FMU */
                /* a state of the same FMU, saved in this state (allowed in every state reached here) */
                if (f->GetFMUstate(c, &saved) != fmi2OK) saved = NULL;
                reset_log();
                status = call(f, c, FUNCTIONS[i], saved);
                printf("%s %s %s %d %d\n", f->id, STATES[s], FUNCTIONS[i], status, contract_messages > 0);
                if (status != -1) f->FreeInstance(c);
            }
        }
    }
    return 0;
}

/* -- fmi2Set* of every variable, valid and invalid values ------------------------------------------------------ */

static int set_one(Fmu *f, fmi2Component c, const Var *v, double value, const char *text) {
    fmi2ValueReference vr = v->vr;
    fmi2Real real = value;
    fmi2Integer integer = (fmi2Integer)value;
    fmi2Boolean boolean = value != 0.0;
    fmi2String string = text;
    switch (v->type) {
    case 'r': return f->SetReal(c, &vr, 1, &real);
    case 'i': return f->SetInteger(c, &vr, 1, &integer);
    case 'b': return f->SetBoolean(c, &vr, 1, &boolean);
    default: return f->SetString(c, &vr, 1, &string);
    }
}

/* One instance per state, brought back to it after each case by the FMU state saved there (fmi2SetFMUstate is
 * allowed in the error state a refusal leaves): no instantiation per case. */
static fmi2Component case_instance;
static fmi2FMUstate case_state;

static void variable_case(Fmu *f, const char *state, const Var *v, const char *name, double value, const char *text) {
    int status;
    if (f->SetFMUstate(case_instance, case_state) != fmi2OK) {
        fprintf(stderr, "fmi_check: %s could not go back to '%s': %s\n", f->id, state, last_message);
        exit(3);
    }
    reset_log();
    status = set_one(f, case_instance, v, value, text);
    /* LOGGED: the refusal named the variable */
    printf("%s %s %s %s %d %d\n", f->id, state, v->name, name, status, strstr(last_message, v->name) != NULL);
}

static int variables(void) {
    for (int k = 0; k < n_fmus; k++) {
        Fmu *f = &fmus[k];
        for (size_t s = 0; s < 3; s++) {
            case_instance = reach(f, STATES[s]);
            case_state = NULL;
            if (f->GetFMUstate(case_instance, &case_state) != fmi2OK) {
                fprintf(stderr, "fmi_check: %s: no FMU state in '%s': %s\n", f->id, STATES[s], last_message);
                return 3;
            }
            for (int i = 0; i < f->n; i++) {
                const Var *v = &f->vars[i];
                variable_case(f, STATES[s], v, "valid", v->start, v->type == 's' ? v->text : "");
                if (v->type == 'r') {
                    variable_case(f, STATES[s], v, "nan", NAN, NULL);
                    variable_case(f, STATES[s], v, "inf", INFINITY, NULL);
                    variable_case(f, STATES[s], v, "-inf", -INFINITY, NULL);
                }
                if ((v->type == 'r' || v->type == 'i') && isfinite(v->min))
                    variable_case(f, STATES[s], v, "below-min", v->min - 1.0, NULL);
                if ((v->type == 'r' || v->type == 'i') && isfinite(v->max))
                    variable_case(f, STATES[s], v, "above-max", v->max + 1.0, NULL);
                if (v->type == 's') variable_case(f, STATES[s], v, "null", 0.0, NULL);
            }
            f->FreeInstance(case_instance);
        }
    }
    return 0;
}

/* -- bad arguments, in stepComplete unless named ---------------------------------------------------------------- */

static void argument_case(Fmu *f, const char *name, int status) {
    printf("%s %s %d %d\n", f->id, name, status, contract_messages > 0);
}

static unsigned unknown_vr(const Fmu *f) {
    unsigned largest = 0;
    for (int i = 0; i < f->n; i++)
        if (f->vars[i].vr > largest) largest = f->vars[i].vr;
    return largest + 1000;
}

static void call_back(void) {
    fmi2Real values[2] = {0.0, 0.0};
    Fmu *f = calling_back.f;
    calling_back.f = NULL; /* once */
    calling_back.status = f->SetReal(calling_back.c, calling_back.vr, 2, values);
}

/* A refused fmi2SetReal of a list the FMU keeps, whose line reaches a logger that calls fmi2SetReal with another
 * list: the nested call is refused too (the instance is in the error state), and nothing is freed twice. */
static int logger_calls_back(Fmu *f, fmi2Component c) {
    const Var *input = first(f, 'r', "i");
    fmi2ValueReference vr;
    fmi2Real value = 0.0, nan_value = NAN;
    int status;
    if (input == NULL) return -2;
    vr = input->vr;
    if (f->SetReal(c, &vr, 1, &value) != fmi2OK) return -3;
    /* the nested list names the input twice: another list than the one the FMU keeps */
    calling_back.f = f, calling_back.c = c, calling_back.vr[0] = calling_back.vr[1] = input->vr;
    calling_back.status = -1;
    status = f->SetReal(c, &vr, 1, &nan_value);
    calling_back.f = NULL;
    return status == fmi2Error && calling_back.status == fmi2Error ? fmi2Error : 100 + calling_back.status;
}

/* fmi2DeSerializeFMUstate into a pointer that holds a live state: a new state comes back, and the old one is intact
 * (fmi2SetFMUstate of it still works). */
static int deserialize_into_a_live_state(Fmu *f, fmi2Component c) {
    static fmi2Byte bytes[1 << 20];
    fmi2FMUstate state = NULL, alias;
    size_t size = 0;
    if (f->GetFMUstate(c, &state) || f->SerializedFMUstateSize(c, state, &size) || size > sizeof bytes ||
        f->SerializeFMUstate(c, state, bytes, size) || f->DoStep(c, 0.0, H, fmi2True))
        return -2;
    alias = state;
    if (f->DeSerializeFMUstate(c, bytes, size, &state) != fmi2OK || state == alias) return -3;
    return f->SetFMUstate(c, alias);
}

/* fmi2DoStep whose end is no finite time (from half the largest time), in an instance without a stop time; 1 in the
 * logged column when the line says so */
static int step_to_no_finite_time(Fmu *f) {
    fmi2Component c = instantiate(f, fmi2True);
    int status;
    if (c == NULL || f->SetupExperiment(c, fmi2False, 0, DBL_MAX / 2, fmi2False, 0.0) ||
        f->EnterInitializationMode(c) || f->ExitInitializationMode(c))
        return -2;
    reset_log();
    status = f->DoStep(c, DBL_MAX / 2, DBL_MAX, fmi2True);
    contract_messages = strstr(last_message, "ends at no finite time") != NULL;
    f->FreeInstance(c);
    return status;
}

/* fmi2SetFMUstate, or fmi2GetFMUstate into the state, with a state another instance of the FMU made */
static int another_instances_state(Fmu *f, fmi2Component c, int overwrite) {
    fmi2Component other = instantiate(f, fmi2True);
    fmi2FMUstate state = NULL;
    int status;
    f->GetFMUstate(other, &state);
    reset_log();
    status = overwrite ? f->GetFMUstate(c, &state) : f->SetFMUstate(c, state);
    f->FreeInstance(other);
    return status;
}

static int arguments(void) {
    for (int k = 0; k < n_fmus; k++) {
        Fmu *f = &fmus[k];
        const Var *output = first(f, 'r', "o"), *input = first(f, 'r', "i"), *integer_var = first(f, 'i', "poil");
        fmi2ValueReference out_vr = output ? output->vr : 0, in_vr = input ? input->vr : 0, bad = unknown_vr(f);
        fmi2Real real = 0.0, reals[4] = {0};
        fmi2Integer integer = 0;
        fmi2FMUstate state = NULL, foreign = (fmi2FMUstate)&real;
        fmi2Byte bytes[64] = "not a state";
        size_t size;
        const char *bogus = "logBogus", *none = NULL;
        fmi2Component c;
#define CASE(name, expression)                 \
    do {                                        \
        c = reach(f, "stepComplete");           \
        reset_log();                            \
        argument_case(f, name, (expression));   \
        f->FreeInstance(c);                     \
    } while (0)
        CASE("getreal-null-vr", f->GetReal(c, NULL, 1, &real));
        CASE("getreal-null-value", f->GetReal(c, &out_vr, 1, NULL));
        CASE("getreal-null-both-n0", f->GetReal(c, NULL, 0, NULL));
        CASE("getreal-unknown-vr", f->GetReal(c, &bad, 1, &real));
        CASE("getreal-huge-n", f->GetReal(c, &out_vr, (size_t)1 << 61, &real));
        CASE("setreal-huge-n", f->SetReal(c, &in_vr, SIZE_MAX / 2, &real));
        CASE("getinteger-of-a-real", f->GetInteger(c, &out_vr, 1, &integer));
        CASE("setreal-null-vr", f->SetReal(c, NULL, 1, &real));
        CASE("setreal-null-value", f->SetReal(c, &in_vr, 1, NULL));
        CASE("setreal-unknown-vr", f->SetReal(c, &bad, 1, &real));
        CASE("setreal-output", f->SetReal(c, &out_vr, 1, &real));
        if (integer_var) {
            fmi2ValueReference ivr = integer_var->vr;
            CASE("getreal-of-an-integer", f->GetReal(c, &ivr, 1, &real));
        }
        CASE("setstring-null-array", f->SetString(c, &in_vr, 1, NULL));
        CASE("getstring-null-value", f->GetString(c, &in_vr, 1, NULL));
        CASE("getboolean-null-vr", f->GetBoolean(c, NULL, 2, NULL));
        CASE("dostep-h-zero", f->DoStep(c, 0.0, 0.0, fmi2True));
        CASE("dostep-h-negative", f->DoStep(c, 0.0, -H, fmi2True));
        CASE("dostep-h-nan", f->DoStep(c, 0.0, NAN, fmi2True));
        CASE("dostep-h-inf", f->DoStep(c, 0.0, INFINITY, fmi2True));
        CASE("dostep-t-nan", f->DoStep(c, NAN, H, fmi2True));
        CASE("dostep-t-123", f->DoStep(c, 123.0, H, fmi2True));
        CASE("dostep-t-ahead-by-a-tenth-of-the-step", f->DoStep(c, 1e-4, H, fmi2True));
        CASE("dostep-t-within-tolerance", f->DoStep(c, 1e-13, H, fmi2True));
        CASE("dostep-past-the-stop-time", f->DoStep(c, 0.0, 1.5, fmi2True));
        CASE("dostep-to-the-stop-time", f->DoStep(c, 0.0, 1.0, fmi2True));
        CASE("setdebuglogging-unknown-category", f->SetDebugLogging(c, fmi2True, 1, &bogus));
        CASE("setdebuglogging-null-category", f->SetDebugLogging(c, fmi2True, 1, &none));
        CASE("setdebuglogging-null-array", f->SetDebugLogging(c, fmi2True, 2, NULL));
        CASE("getfmustate-null", f->GetFMUstate(c, NULL));
        CASE("getfmustate-foreign", (state = foreign, f->GetFMUstate(c, &state)));
        CASE("setfmustate-null", f->SetFMUstate(c, NULL));
        CASE("setfmustate-of-another-instance", another_instances_state(f, c, 0));
        CASE("logger-calls-back-during-a-refusal", logger_calls_back(f, c));
        CASE("deserialize-into-a-live-state", deserialize_into_a_live_state(f, c));
        CASE("getfmustate-into-another-instances-state", another_instances_state(f, c, 1));
        CASE("setfmustate-foreign", f->SetFMUstate(c, foreign));
        CASE("freefmustate-foreign", (state = foreign, f->FreeFMUstate(c, &state)));
        CASE("freefmustate-null", (state = NULL, f->FreeFMUstate(c, &state)));
        CASE("freefmustate-null-pointer", f->FreeFMUstate(c, NULL));
        CASE("setfmustate-freed", (state = NULL, f->GetFMUstate(c, &state), f->FreeFMUstate(c, &(fmi2FMUstate){state}),
                                   f->SetFMUstate(c, state)));
        CASE("serializedsize-null-size", (state = NULL, f->GetFMUstate(c, &state), f->SerializedFMUstateSize(c, state, NULL)));
        CASE("serialize-null-buffer", (state = NULL, f->GetFMUstate(c, &state), f->SerializeFMUstate(c, state, NULL, 100)));
        CASE("serialize-small-buffer", (state = NULL, f->GetFMUstate(c, &state), f->SerializeFMUstate(c, state, bytes, 4)));
        CASE("deserialize-null-bytes", (state = NULL, f->DeSerializeFMUstate(c, NULL, 100, &state)));
        CASE("deserialize-null-state", f->DeSerializeFMUstate(c, bytes, sizeof bytes, NULL));
        CASE("deserialize-garbage", (state = NULL, f->DeSerializeFMUstate(c, bytes, sizeof bytes, &state)));
        CASE("deserialize-empty", (state = NULL, f->DeSerializeFMUstate(c, bytes, 0, &state)));
        CASE("getstatus-null-value", f->GetStatus(c, fmi2DoStepStatus, NULL));
        CASE("getrealstatus-unknown-kind", f->GetRealStatus(c, (fmi2StatusKind)99, &real));
        CASE("getrealstatus-null-value", f->GetRealStatus(c, fmi2LastSuccessfulTime, NULL));
        CASE("getbooleanstatus-wrong-kind", f->GetBooleanStatus(c, fmi2DoStepStatus, &(fmi2Boolean){0}));
        CASE("getrealstatus-last-successful-time", f->GetRealStatus(c, fmi2LastSuccessfulTime, &real));
        reset_log();
        argument_case(f, "dostep-to-no-finite-time", step_to_no_finite_time(f));
        /* another FMU's instance or pointers that are no instance: refused, never dereferenced */
        CASE("call-with-a-foreign-instance", f->DoStep((fmi2Component)reals, 0.0, H, fmi2True));
        CASE("call-with-null-instance", f->DoStep(NULL, 0.0, H, fmi2True));
        /* a second fmi2FreeInstance is ignored, and calls on the freed instance refused */
        c = reach(f, "stepComplete");
        f->FreeInstance(c);
        reset_log();
        f->FreeInstance(c);
        argument_case(f, "freeinstance-twice", 0);
        argument_case(f, "call-after-free", f->DoStep(c, 0.0, H, fmi2True));
        f->FreeInstance(NULL);
        (void)size;
#undef CASE
    }
    return 0;
}

/* -- fmi2Instantiate with bad arguments ---------------------------------------------------------------------- */

static int instantiation(void) {
    for (int k = 0; k < n_fmus; k++) {
        Fmu *f = &fmus[k];
        fmi2CallbackFunctions no_logger = {NULL, calloc, free, NULL, NULL};
        char wrong[300], other_host[4300];
        fmi2Component c;
        snprintf(wrong, sizeof wrong, "%s-not", f->guid);
        snprintf(other_host, sizeof other_host, "file://elsewhere%s", f->resources + 7);
#define CASE(name, expression)                                                     \
    do {                                                                            \
        reset_log();                                                                \
        c = (expression);                                                           \
        printf("%s %s %s %d\n", f->id, name, c ? "instance" : "null", error_messages); \
        if (c) f->FreeInstance(c);                                                  \
    } while (0)
        CASE("valid", f->Instantiate("i", fmi2CoSimulation, f->guid, f->resources, &callbacks, 0, 0));
        CASE("null-name", f->Instantiate(NULL, fmi2CoSimulation, f->guid, f->resources, &callbacks, 0, 0));
        CASE("blank-name", f->Instantiate("  ", fmi2CoSimulation, f->guid, f->resources, &callbacks, 0, 0));
        CASE("null-guid", f->Instantiate("i", fmi2CoSimulation, NULL, f->resources, &callbacks, 0, 0));
        CASE("wrong-guid", f->Instantiate("i", fmi2CoSimulation, wrong, f->resources, &callbacks, 0, 0));
        CASE("model-exchange", f->Instantiate("i", fmi2ModelExchange, f->guid, f->resources, &callbacks, 0, 0));
        CASE("null-resources", f->Instantiate("i", fmi2CoSimulation, f->guid, NULL, &callbacks, 0, 0));
        CASE("http-resources", f->Instantiate("i", fmi2CoSimulation, f->guid, "http://example.org/r", &callbacks, 0, 0));
        CASE("other-host-resources", f->Instantiate("i", fmi2CoSimulation, f->guid, other_host, &callbacks, 0, 0));
        CASE("plain-path-resources", f->Instantiate("i", fmi2CoSimulation, f->guid, f->resources + 7, &callbacks, 0, 0));
        CASE("null-callbacks", f->Instantiate("i", fmi2CoSimulation, f->guid, f->resources, NULL, 0, 0));
        CASE("null-logger", f->Instantiate("i", fmi2CoSimulation, f->guid, f->resources, &no_logger, 0, 0));
        CASE("latin1-name", f->Instantiate("caf\xe9", fmi2CoSimulation, f->guid, f->resources, &callbacks, 0, 0));
#undef CASE
    }
    return 0;
}

/* -- the fuzz --------------------------------------------------------------------------------------------------- */

static uint64_t rng_state;
static uint64_t next_random(void) { /* xorshift64* */
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 2685821657736338717ull;
}
static unsigned below(unsigned n) { return (unsigned)(next_random() % n); }
static int chance(unsigned percent) { return below(100) < percent; }
/* a call on the happy path of its state takes valid arguments but now and then; a careless one, often not */
static int careful;
static int bad(unsigned percent) { return chance(careful ? (percent + 7) / 8 : percent); }

/* The model: the standard's state machine (FMI 2.0.x, 4.2.4) and argument rules, written again from the standard. */
enum { S_INSTANTIATED, S_INIT, S_STEP_COMPLETE, S_STEP_FAILED, S_TERMINATED, S_ERROR };
static const char *MODEL_STATES[] = {"instantiated", "initializationMode", "stepComplete", "stepFailed", "terminated",
                                     "error"};

typedef struct {
    int state, gave_up, stop_defined;
    double time, stop;
} Machine;

#define MAX_STATES 16
typedef struct {
    fmi2FMUstate pointer;
    Machine machine;
} Saved;

static const char *CATEGORIES[] = {"logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logAll"};
#define N_CATEGORIES 5
#define ERROR_CATEGORIES ((1u << 2) | (1u << 4)) /* logStatusError, logAll: either shows the errors */

typedef struct {
    int k; /* the FMU's index */
    Fmu *fmu;
    fmi2Component c;
    Machine m;
    unsigned logging; /* the categories on, one bit each in the order of CATEGORIES */
    Saved live[MAX_STATES];
    int n_live;
    fmi2FMUstate dead[MAX_STATES];
    int n_dead;
} Subject;

/* the last state each FMU serialized, and the machine it was saved in: bytes outlive their instance */
static fmi2Byte *g_bytes[MAX_FMUS];
static size_t g_n_bytes[MAX_FMUS];
static Machine g_bytes_machine[MAX_FMUS];

/* The states in which the standard's table allows each function; "-" marks none. */
static int allowed(const char *function, int s) {
    static const struct {
        const char *name;
        const char *states; /* I init C(omplete) F(ailed) T(erminated) E(rror) */
    } table[] = {
        {"fmi2SetDebugLogging", "IiCFTE"}, {"fmi2SetupExperiment", "I"}, {"fmi2EnterInitializationMode", "I"},
        {"fmi2ExitInitializationMode", "i"}, {"fmi2Terminate", "CF"}, {"fmi2Reset", "IiCFTE"},
        {"fmi2GetReal", "iCFTE"}, {"fmi2GetInteger", "iCFTE"}, {"fmi2GetBoolean", "iCFTE"}, {"fmi2GetString", "iCFTE"},
        {"fmi2SetReal", "IiC"}, {"fmi2SetInteger", "IiC"}, {"fmi2SetBoolean", "IiC"}, {"fmi2SetString", "IiC"},
        {"fmi2GetFMUstate", "IiCFTE"}, {"fmi2SetFMUstate", "IiCFTE"}, {"fmi2FreeFMUstate", "IiCFTE"},
        {"fmi2SerializedFMUstateSize", "IiCFTE"}, {"fmi2SerializeFMUstate", "IiCFTE"},
        {"fmi2DeSerializeFMUstate", "IiCFTE"}, {"fmi2GetDirectionalDerivative", "iCFTE"},
        {"fmi2SetRealInputDerivatives", "IiC"}, {"fmi2GetRealOutputDerivatives", "CFTE"}, {"fmi2DoStep", "C"},
        {"fmi2CancelStep", "-"}, {"fmi2GetStatus", "CFT"}, {"fmi2GetRealStatus", "CFT"},
        {"fmi2GetIntegerStatus", "CFT"}, {"fmi2GetBooleanStatus", "CFT"}, {"fmi2GetStringStatus", "CFT"},
    };
    const char letters[] = {'I', 'i', 'C', 'F', 'T', 'E'};
    for (size_t i = 0; i < sizeof table / sizeof *table; i++)
        if (strcmp(table[i].name, function) == 0) return strchr(table[i].states, letters[s]) != NULL;
    fprintf(stderr, "fmi_check: the model has no row for %s\n", function);
    exit(2);
}

/* May the variable be set in state s (FMI 2.0.x 4.2.4 footnotes; inputs in instantiated as Reference-FMUs)? */
static int may_set(const Var *v, int s) {
    if (v->causality != 'p' && v->causality != 'i') return 0;
    if (v->causality == 'p' && v->variability == 'f') return s == S_INSTANTIATED || s == S_INIT;
    return 1;
}

static int value_valid(const Var *v, double value) {
    if (v->type == 'b' || v->type == 's') return 1;
    return isfinite(value) && value >= v->min && value <= v->max;
}

/* Expectations: EXPECT_OK, EXPECT_ERROR, EXPECT_DISCARD; a call the model finds valid may also fail in the model
 * (the FMU then logs the model's message, not the bridge's): MODEL_MAY_FAIL. */
enum { EXPECT_OK = 1, EXPECT_ERROR = 2, EXPECT_DISCARD = 4, MODEL_MAY_FAIL = 8 };

static long mismatches, calls_made, discards_seen, model_failures, refusals_seen, calls_in[6];
static const int MAX_REPORTED = 20;

static void mismatch(Subject *x, const char *function, const char *what, int status, int expected) {
    if (mismatches++ < MAX_REPORTED)
        printf("MISMATCH %s %s in %s: %s (status %d, expected mask %d; last message: %.300s)\n", x->fmu->id,
               function, MODEL_STATES[x->m.state], what, status, expected, last_message);
}

/* Compare the FMU's answer with the model's, and move the model on. Returns the status. */
static int check(Subject *x, const char *function, int status, int expected, Machine *after_ok) {
    calls_made++;
    if (status == fmi2Error && (expected & EXPECT_ERROR)) {
        refusals_seen++;
        if ((x->logging & ERROR_CATEGORIES) && contract_messages == 0) mismatch(x, function, "refused without a line", status, expected);
        x->m.state = S_ERROR;
        return status;
    }
    if (status == fmi2OK && (expected & EXPECT_OK)) {
        if (after_ok) x->m = *after_ok;
        return status;
    }
    if (status == fmi2Discard && (expected & EXPECT_DISCARD)) return status;
    if ((expected & MODEL_MAY_FAIL) && (status == fmi2Error || status == fmi2Discard)) {
        /* the model failed: it must have said so (not the bridge refusing a call the standard allows) */
        if ((x->logging & ERROR_CATEGORIES) && (model_messages == 0 || contract_messages > 0))
            mismatch(x, function, "a model failure without the model's message", status, expected);
        model_failures++;
        if (status == fmi2Error) x->m.state = S_ERROR;
        else x->m.state = S_STEP_FAILED, x->m.gave_up = 1, discards_seen++;
        return status;
    }
    mismatch(x, function, "the status differs from the standard's", status, expected);
    if (status == fmi2Error) x->m.state = S_ERROR;
    return status;
}

/* a value for the variable: valid mostly, else NaN, infinite, huge or outside the declared range */
static double fuzz_value(const Var *v) {
    switch (careful && chance(90) ? 9 : below(10)) {
    case 0: return NAN;
    case 1: return chance(50) ? INFINITY : -INFINITY;
    case 2: return chance(50) ? 1e300 : -1e300;
    case 3: return isfinite(v->min) ? v->min - 1.0 : -1e6;
    case 4: return isfinite(v->max) ? v->max + 1.0 : 1e6;
    default: return v->start + (v->type == 'r' ? 1e-3 * (double)(below(200) - 100.0) * (fabs(v->start) + 1e-3) : 0);
    }
}

/* value references of `type` for a get or set: mostly of the type, sometimes of another type or unknown */
static size_t fuzz_references(Subject *x, char type, const char *causalities, fmi2ValueReference *vr, const Var **vars,
                              size_t capacity, int *all_known) {
    size_t n = bad(5) ? 0 : 1 + below(4);
    Fmu *f = x->fmu;
    *all_known = 1;
    if (n > capacity) n = capacity;
    for (size_t i = 0; i < n; i++) {
        const Var *candidates[MAX_VARS];
        int m = 0;
        for (int k = 0; k < f->n; k++)
            if (f->vars[k].type == type && (causalities == NULL || strchr(causalities, f->vars[k].causality)))
                candidates[m++] = &f->vars[k];
        if (m == 0 && careful) return 0; /* nothing of the type to set: a careful host sets nothing */
        if (m == 0 || bad(4)) {
            const Var *other = &f->vars[below((unsigned)f->n)];
            vr[i] = chance(50) ? unknown_vr(f) + below(1000) : other->vr;
            vars[i] = other->type == type && vr[i] == other->vr ? other : NULL;
        } else {
            vars[i] = candidates[below((unsigned)m)];
            vr[i] = vars[i]->vr;
        }
        if (vars[i] == NULL) *all_known = 0;
    }
    return n;
}

static void forget_live(Subject *x, fmi2FMUstate pointer) {
    for (int i = 0; i < x->n_live; i++)
        if (x->live[i].pointer == pointer) {
            x->live[i] = x->live[--x->n_live];
            if (x->n_dead < MAX_STATES) x->dead[x->n_dead++] = pointer;
            return;
        }
}

static void add_live(Subject *x, fmi2FMUstate pointer, Machine m) {
    for (int i = 0; i < x->n_dead; i++) /* an address freed before and handed out again */
        if (x->dead[i] == pointer) x->dead[i] = x->dead[--x->n_dead];
    for (int i = 0; i < x->n_live; i++)
        if (x->live[i].pointer == pointer) {
            x->live[i].machine = m;
            return;
        }
    if (x->n_live < MAX_STATES) x->live[x->n_live++] = (Saved){pointer, m};
}

static Saved *find_live(Subject *x, fmi2FMUstate pointer) {
    for (int i = 0; i < x->n_live; i++)
        if (x->live[i].pointer == pointer) return &x->live[i];
    return NULL;
}

/* an FMU state pointer: a live one, NULL, a freed one, or one that is no state at all */
static fmi2FMUstate fuzz_state(Subject *x) {
    static double not_a_state[4];
    unsigned pick = below(10);
    if (pick < 6 && x->n_live) return x->live[below((unsigned)x->n_live)].pointer;
    if (pick < 7) return NULL;
    if (pick < 8 && x->n_dead) return x->dead[below((unsigned)x->n_dead)];
    return (fmi2FMUstate)not_a_state;
}

/* The call a host on the happy path would make next in the model's state. */
static const char *progress(int s) {
    static const char *instantiated[] = {"fmi2SetupExperiment", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
                                         "fmi2EnterInitializationMode", "fmi2SetReal", "fmi2SetString",
                                         "fmi2SetInteger", "fmi2GetFMUstate"};
    static const char *init[] = {"fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString", "fmi2GetReal",
                                 "fmi2ExitInitializationMode", "fmi2ExitInitializationMode",
                                 "fmi2ExitInitializationMode"};
    static const char *complete[] = {"fmi2SetReal", "fmi2GetReal", "fmi2DoStep", "fmi2DoStep", "fmi2DoStep",
                                     "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2SerializeFMUstate",
                                     "fmi2DeSerializeFMUstate", "fmi2GetRealStatus", "fmi2GetInteger"};
    static const char *failed[] = {"fmi2GetBooleanStatus", "fmi2GetRealStatus", "fmi2SetFMUstate", "fmi2Reset",
                                   "fmi2Terminate", "fmi2GetReal"};
    static const char *terminated[] = {"fmi2GetReal", "fmi2Reset", "fmi2GetFMUstate", "fmi2GetString"};
    static const char *error[] = {"fmi2Reset", "fmi2Reset", "fmi2Reset", "fmi2SetFMUstate", "fmi2GetReal",
                                  "fmi2SetDebugLogging"};
#define ONE_OF(list) list[below(sizeof list / sizeof *list)]
    switch (s) {
    case S_INSTANTIATED: return ONE_OF(instantiated);
    case S_INIT: return ONE_OF(init);
    case S_STEP_COMPLETE: return ONE_OF(complete);
    case S_STEP_FAILED: return ONE_OF(failed);
    case S_TERMINATED: return ONE_OF(terminated);
    default: return ONE_OF(error);
    }
#undef ONE_OF
}

static void fuzz_call(Subject *x, Subject *other) {
    Fmu *f = x->fmu;
    fmi2Component c = x->c;
    Machine ok = x->m;
    fmi2ValueReference vr[8];
    const Var *vars[8];
    int known, s = x->m.state, valid;
    unsigned which = below(31);
    const char *function;
    reset_log();
    calls_in[s]++;
    careful = chance(70);
    if (!careful && which == 30 && other != NULL) { /* another FMU's function with this instance: refused, nothing touched */
        calls_made++;
        if (other->fmu->DoStep(c, x->m.time, H, fmi2True) != fmi2Error)
            mismatch(x, "fmi2DoStep", "another FMU accepted this FMU's instance", 0, EXPECT_ERROR);
        return;
    }
    which %= 30;
    function = careful ? progress(s) : FUNCTIONS[which];
    if (careful && strcmp(function, "fmi2SetFMUstate") == 0 && x->n_live == 0 && s == S_ERROR) function = "fmi2Reset";
    if (!allowed(function, s)) {
        /* out of the standard's order: fmi2Error, whatever the arguments (valid ones here) */
        check(x, function, call(f, c, function, x->n_live ? x->live[0].pointer : NULL), EXPECT_ERROR, NULL);
        /* a state that call freed, serialized or overwrote is untouched: the call was refused */
        return;
    }
#define IS(name) (strcmp(function, name) == 0)
    if (IS("fmi2SetDebugLogging")) {
        size_t n = below(4);
        fmi2String categories[4];
        int on = chance(60), bad_name = 0, null_array = n && bad(8);
        unsigned bits = 0;
        for (size_t i = 0; i < n; i++) {
            unsigned k = below(N_CATEGORIES + 2);
            if (careful && k >= N_CATEGORIES) k = 2;
            categories[i] = k < N_CATEGORIES ? CATEGORIES[k] : k == N_CATEGORIES ? "logBogus" : NULL;
            if (k < N_CATEGORIES) bits |= 1u << k;
            else bad_name = 1;
        }
        if (n == 0) bits = (1u << N_CATEGORIES) - 1;
        if (check(x, function, f->SetDebugLogging(c, on, n, null_array ? NULL : categories),
                  bad_name || null_array ? EXPECT_ERROR : EXPECT_OK, &ok) == fmi2OK)
            x->logging = on ? x->logging | bits : x->logging & ~bits;
        return;
    }
    if (IS("fmi2SetupExperiment")) {
        double start = !bad(15) ? 0.0 : chance(50) ? NAN : 1.0, stop = !bad(30) ? 10.0 : chance(50) ? 0.004 : -1;
        int stop_defined = chance(80);
        if (bad(5)) stop = NAN;
        valid = isfinite(start) && !(stop_defined && (isnan(stop) || stop < start));
        ok.time = start;
        ok.stop_defined = stop_defined && isfinite(stop);
        ok.stop = stop;
        check(x, function, f->SetupExperiment(c, chance(50), 1e-6, start, stop_defined, stop),
              valid ? EXPECT_OK : EXPECT_ERROR, &ok);
        return;
    }
    if (IS("fmi2EnterInitializationMode")) {
        ok.state = S_INIT;
        check(x, function, f->EnterInitializationMode(c), EXPECT_OK, &ok);
        return;
    }
    if (IS("fmi2ExitInitializationMode")) { /* parameters the model refuses make it fail here */
        ok.state = S_STEP_COMPLETE;
        check(x, function, f->ExitInitializationMode(c), EXPECT_OK | MODEL_MAY_FAIL, &ok);
        return;
    }
    if (IS("fmi2Terminate")) {
        ok.state = S_TERMINATED;
        check(x, function, f->Terminate(c), EXPECT_OK, &ok);
        return;
    }
    if (IS("fmi2Reset")) {
        memset(&ok, 0, sizeof ok);
        ok.state = S_INSTANTIATED;
        check(x, function, f->Reset(c), EXPECT_OK, &ok);
        return;
    }
    if (strncmp(function, "fmi2Get", 7) == 0 && (IS("fmi2GetReal") || IS("fmi2GetInteger") || IS("fmi2GetBoolean") ||
                                                 IS("fmi2GetString"))) {
        char type = IS("fmi2GetReal") ? 'r' : IS("fmi2GetInteger") ? 'i' : IS("fmi2GetBoolean") ? 'b' : 's';
        union {
            fmi2Real r[8];
            fmi2Integer i[8];
            fmi2Boolean b[8];
            fmi2String s[8];
        } values;
        size_t n = fuzz_references(x, type, NULL, vr, vars, 8, &known);
        int null_vr = n && bad(5), null_value = n && bad(5), status;
        valid = n == 0 || (!null_vr && !null_value && known);
        if (type == 'r') status = f->GetReal(c, null_vr ? NULL : vr, n, null_value ? NULL : values.r);
        else if (type == 'i') status = f->GetInteger(c, null_vr ? NULL : vr, n, null_value ? NULL : values.i);
        else if (type == 'b') status = f->GetBoolean(c, null_vr ? NULL : vr, n, null_value ? NULL : values.b);
        else status = f->GetString(c, null_vr ? NULL : vr, n, null_value ? NULL : values.s);
        /* outputs are computed when read: the model may fail there (a value it cannot handle) */
        check(x, function, status, valid ? EXPECT_OK | MODEL_MAY_FAIL * (type == 'r') : EXPECT_ERROR, &ok);
        return;
    }
    if (IS("fmi2SetReal") || IS("fmi2SetInteger") || IS("fmi2SetBoolean") || IS("fmi2SetString")) {
        char type = IS("fmi2SetReal") ? 'r' : IS("fmi2SetInteger") ? 'i' : IS("fmi2SetBoolean") ? 'b' : 's';
        fmi2Real reals[8];
        fmi2Integer integers[8];
        fmi2Boolean booleans[8];
        fmi2String strings[8];
        size_t n = fuzz_references(x, type, !bad(15) ? (s == S_STEP_COMPLETE && careful ? "i" : "pi") : NULL, vr,
                                   vars, 8, &known);
        int null_vr = n && bad(4), null_value = n && bad(4), status;
        valid = n == 0 || (!null_vr && !null_value && known);
        for (size_t i = 0; i < n; i++) {
            const Var *v = vars[i] ? vars[i] : &f->vars[0];
            double value = f->fail_vr == (int)v->vr && chance(careful ? 25 : 3) ? f->fail_value : fuzz_value(v);
            reals[i] = value;
            integers[i] = (fmi2Integer)(isfinite(value) && fabs(value) < 2e9 ? value : v->start);
            booleans[i] = (fmi2Boolean)below(3); /* 2 is a careless host's true */
            strings[i] = bad(8) ? NULL : !bad(30) ? v->text : f->bad_string_vr == (int)v->vr ? f->bad_string : "";
            if (n && vars[i] != NULL) {
                double as_set = type == 'r' ? reals[i] : type == 'i' ? (double)integers[i] : 0.0;
                if (!may_set(vars[i], s) || (type != 's' && type != 'b' && !value_valid(vars[i], as_set)) ||
                    (type == 's' && strings[i] == NULL))
                    valid = 0;
            }
        }
        if (type == 'r') status = f->SetReal(c, null_vr ? NULL : vr, n, null_value ? NULL : reals);
        else if (type == 'i') status = f->SetInteger(c, null_vr ? NULL : vr, n, null_value ? NULL : integers);
        else if (type == 'b') status = f->SetBoolean(c, null_vr ? NULL : vr, n, null_value ? NULL : booleans);
        else status = f->SetString(c, null_vr ? NULL : vr, n, null_value ? NULL : strings);
        check(x, function, status, valid ? EXPECT_OK : EXPECT_ERROR, &ok);
        return;
    }
    if (IS("fmi2GetFMUstate")) {
        fmi2FMUstate state = !bad(30) ? NULL : fuzz_state(x);
        int pointer_ok = state == NULL || find_live(x, state) != NULL, null_arg = bad(4), status;
        status = f->GetFMUstate(c, null_arg ? NULL : &state);
        if (check(x, function, status, !null_arg && pointer_ok ? EXPECT_OK : EXPECT_ERROR, &ok) == fmi2OK && !null_arg)
            add_live(x, state, x->m);
        return;
    }
    if (IS("fmi2SetFMUstate")) {
        fmi2FMUstate state = careful && x->n_live ? x->live[below((unsigned)x->n_live)].pointer : fuzz_state(x);
        Saved *saved = find_live(x, state);
        if (saved) ok = saved->machine;
        /* restoring runs the model's state back in: it may refuse (its message) */
        check(x, function, f->SetFMUstate(c, state), saved ? EXPECT_OK | MODEL_MAY_FAIL : EXPECT_ERROR, &ok);
        return;
    }
    if (IS("fmi2FreeFMUstate")) {
        fmi2FMUstate state = fuzz_state(x), given = state;
        int null_arg = chance(5), live = find_live(x, state) != NULL;
        int expected = null_arg || state == NULL || live ? EXPECT_OK : EXPECT_ERROR;
        if (check(x, function, f->FreeFMUstate(c, null_arg ? NULL : &state), expected, &ok) == fmi2OK && !null_arg) {
            if (state != NULL) mismatch(x, function, "the freed state pointer was not set to NULL", 0, 0);
            if (live) forget_live(x, given);
        }
        return;
    }
    if (IS("fmi2SerializedFMUstateSize")) {
        size_t size = 0;
        fmi2FMUstate state = fuzz_state(x);
        int null_size = chance(5);
        check(x, function, f->SerializedFMUstateSize(c, state, null_size ? NULL : &size),
              find_live(x, state) && !null_size ? EXPECT_OK : EXPECT_ERROR, &ok);
        return;
    }
    if (IS("fmi2SerializeFMUstate")) {
        fmi2FMUstate state = fuzz_state(x);
        Saved *saved = find_live(x, state);
        size_t size = 64, given;
        fmi2Byte *buffer;
        int null_buffer = chance(4);
        if (saved != NULL && f->SerializedFMUstateSize(c, state, &size) != fmi2OK) {
            mismatch(x, "fmi2SerializedFMUstateSize", "failed on a live state", 0, EXPECT_OK);
            return;
        }
        given = saved && chance(80) ? size : size / 2;
        buffer = malloc(given + 1);
        if (check(x, function, f->SerializeFMUstate(c, state, null_buffer ? NULL : buffer, given),
                  saved && !null_buffer && given >= size ? EXPECT_OK : EXPECT_ERROR, &ok) == fmi2OK) {
            free(g_bytes[x->k]);
            g_bytes[x->k] = buffer, g_n_bytes[x->k] = size, g_bytes_machine[x->k] = saved->machine;
        } else {
            free(buffer);
        }
        return;
    }
    if (IS("fmi2DeSerializeFMUstate")) {
        fmi2FMUstate state = chance(70) ? NULL : fuzz_state(x);
        int from = n_fmus > 1 && chance(15) ? (x->k + 1) % n_fmus : x->k; /* another FMU's bytes: refused */
        fmi2Byte *bytes = NULL;
        size_t size = 0;
        int intact = 0, null_arg = chance(4);
        unsigned kind = below(6);
        if (g_bytes[from] != NULL && kind < 4) {
            bytes = malloc(g_n_bytes[from]);
            memcpy(bytes, g_bytes[from], g_n_bytes[from]);
            size = g_n_bytes[from];
            intact = from == x->k;
            if (kind == 1) size = below((unsigned)size), intact = 0; /* truncated */
            if (kind == 2) bytes[below((unsigned)size)] ^= (fmi2Byte)(1u << below(8)), intact = 0; /* a bit flipped */
        } else if (kind == 4) { /* garbage */
            size = 1 + below(200);
            bytes = malloc(size);
            for (size_t i = 0; i < size; i++) bytes[i] = (fmi2Byte)next_random();
        }
        /* *state is an output (a new copy): what was there, a live state or garbage, is neither read nor freed */
        if (check(x, function, f->DeSerializeFMUstate(c, bytes, size, null_arg ? NULL : &state),
                  intact && !null_arg ? EXPECT_OK : EXPECT_ERROR, &ok) == fmi2OK)
            add_live(x, state, g_bytes_machine[from]);
        free(bytes);
        return;
    }
    if (IS("fmi2GetDirectionalDerivative") || IS("fmi2SetRealInputDerivatives") || IS("fmi2GetRealOutputDerivatives") ||
        IS("fmi2CancelStep")) {
        check(x, function, call(f, c, function, NULL), EXPECT_ERROR, NULL); /* the capabilities rule them out */
        return;
    }
    if (IS("fmi2DoStep")) {
        double t = x->m.time, h = H, tolerance;
        switch (careful && chance(90) ? 11 : below(12)) {
        case 0: h = 0.0; break;
        case 1: h = -H; break;
        case 2: h = chance(50) ? NAN : INFINITY; break;
        case 3: t = 123.0; break;
        case 4: t = NAN; break;
        case 5: t = x->m.time + 1e-13; break; /* within the tolerance */
        case 6: t = x->m.time + 1e-4; break;  /* a tenth of the step off: outside */
        case 7: h = 1e-9 + 1e-6 * below(1000); break;
        case 8: h = 2.0 + below(20); break; /* past a stop time of 10 sometimes */
        default: break;
        }
        tolerance = 1e-6 * h + 4 * DBL_EPSILON * fabs(x->m.time);
        valid = h > 0 && isfinite(h) && isfinite(t) && isfinite(t + h) && fabs(t - x->m.time) <= tolerance &&
                !(x->m.stop_defined && t + h > x->m.stop + 1e-6 * h + 4 * DBL_EPSILON * fabs(x->m.stop));
        ok.time = t + h;
        check(x, function, f->DoStep(c, t, h, fmi2True), valid ? EXPECT_OK | MODEL_MAY_FAIL : EXPECT_ERROR, &ok);
        return;
    }
    if (IS("fmi2GetStatus") || IS("fmi2GetRealStatus") || IS("fmi2GetIntegerStatus") || IS("fmi2GetBooleanStatus") ||
        IS("fmi2GetStringStatus")) {
        fmi2StatusKind kind = (fmi2StatusKind)(chance(90) ? below(4) : 7);
        int null_value = chance(5), status, answers;
        fmi2Status status_value;
        fmi2Real real = -1;
        fmi2Integer integer;
        fmi2Boolean boolean = 7;
        fmi2String string;
        if (IS("fmi2GetStatus")) status = f->GetStatus(c, kind, null_value ? NULL : &status_value), answers = 0;
        else if (IS("fmi2GetRealStatus"))
            status = f->GetRealStatus(c, kind, null_value ? NULL : &real), answers = kind == fmi2LastSuccessfulTime;
        else if (IS("fmi2GetIntegerStatus")) status = f->GetIntegerStatus(c, kind, null_value ? NULL : &integer), answers = 0;
        else if (IS("fmi2GetBooleanStatus"))
            status = f->GetBooleanStatus(c, kind, null_value ? NULL : &boolean), answers = kind == fmi2Terminated;
        else status = f->GetStringStatus(c, kind, null_value ? NULL : &string), answers = 0;
        valid = !null_value && kind <= fmi2Terminated;
        check(x, function, status, !valid ? EXPECT_ERROR : answers ? EXPECT_OK : EXPECT_DISCARD, &ok);
        if (status == fmi2OK && IS("fmi2GetRealStatus") && real != x->m.time)
            mismatch(x, function, "fmi2LastSuccessfulTime is not the end of the last step", status, 0);
        if (status == fmi2OK && IS("fmi2GetBooleanStatus") && boolean != (x->m.gave_up ? fmi2True : fmi2False))
            mismatch(x, function, "fmi2Terminated does not say whether the model gave up", status, 0);
        return;
    }
#undef IS
    fprintf(stderr, "fmi_check: the fuzz has no case for %s\n", function);
    exit(2);
}

/* The happy path: instantiate, initialise, N steps with the inputs at their start values, every Real output kept. */
static size_t clean_run(Fmu *f, double *out, size_t capacity) {
    fmi2Component c = instantiate(f, fmi2False);
    fmi2ValueReference in[MAX_VARS], outputs[MAX_VARS];
    fmi2Real in_values[MAX_VARS];
    size_t n_in = 0, n_out = 0, used = 0;
    for (int i = 0; i < f->n; i++) {
        if (f->vars[i].type == 'r' && f->vars[i].causality == 'i') in_values[n_in] = f->vars[i].start, in[n_in++] = f->vars[i].vr;
        if (f->vars[i].type == 'r' && f->vars[i].causality == 'o') outputs[n_out++] = f->vars[i].vr;
    }
    if (c == NULL || f->SetupExperiment(c, fmi2False, 0, 0.0, fmi2True, 1.0) || f->EnterInitializationMode(c) ||
        f->ExitInitializationMode(c)) {
        fprintf(stderr, "fmi_check: the clean run of %s could not start: %s\n", f->id, last_message);
        if (c) f->FreeInstance(c);
        return 0;
    }
    for (int k = 0; k < 50 && used + n_out <= capacity; k++) {
        in_values[0] += n_in ? 1e-4 : 0; /* inputs that move a little (the first by 1e-4 a step) */
        if ((n_in && f->SetReal(c, in, n_in, in_values)) || f->GetReal(c, outputs, n_out, out + used) ||
            f->DoStep(c, k * H, H, fmi2True)) {
            fprintf(stderr, "fmi_check: the clean run of %s failed: %s\n", f->id, last_message);
            exit(3);
        }
        used += n_out;
    }
    f->Terminate(c);
    f->FreeInstance(c);
    return used;
}

static int fuzz(unsigned long seed, long sequences) {
    static double before[MAX_FMUS][50 * MAX_VARS], after[MAX_FMUS][50 * MAX_VARS];
    size_t n_before[MAX_FMUS], n_after;
    long instantiations = 0, lengths = 0;
    rng_state = seed * 0x9E3779B97F4A7C15ull + 1;
    for (int k = 0; k < n_fmus; k++) n_before[k] = clean_run(&fmus[k], before[k], 50 * MAX_VARS);
    for (long q = 0; q < sequences; q++) {
        Subject x = {0}, y = {0};
        int length = 1 + (int)below(30), logging = chance(70);
        x.k = (int)(q % n_fmus);
        x.fmu = &fmus[x.k];
        y.fmu = n_fmus > 1 ? &fmus[(q + 1) % n_fmus] : NULL;
        reset_log();
        x.c = instantiate(x.fmu, logging);
        instantiations++;
        if (x.c == NULL) {
            printf("MISMATCH %s fmi2Instantiate failed: %s\n", x.fmu->id, last_message);
            mismatches++;
            continue;
        }
        x.m.state = S_INSTANTIATED;
        /* loggingOn switches every category; warnings and errors are on either way */
        x.logging = logging ? (1u << N_CATEGORIES) - 1 : (1u << 0) | (1u << 2) | (1u << 3);
        if (chance(50)) { /* half the sequences start from an initialised instance, checked on the way */
            Machine ready = {S_STEP_COMPLETE, 0, 1, 0.0, 10.0}, init = {S_INIT, 0, 1, 0.0, 10.0};
            Machine set_up = {S_INSTANTIATED, 0, 1, 0.0, 10.0};
            reset_log();
            check(&x, "fmi2SetupExperiment", x.fmu->SetupExperiment(x.c, fmi2False, 0, 0.0, fmi2True, 10.0), EXPECT_OK,
                  &set_up);
            reset_log();
            check(&x, "fmi2EnterInitializationMode", x.fmu->EnterInitializationMode(x.c), EXPECT_OK, &init);
            reset_log();
            check(&x, "fmi2ExitInitializationMode", x.fmu->ExitInitializationMode(x.c), EXPECT_OK, &ready);
        }
        for (int i = 0; i < length; i++) {
            if (chance(3)) { /* a careless host frees early, and twice */
                x.fmu->FreeInstance(x.c);
                if (chance(50)) x.fmu->FreeInstance(x.c);
                x.c = NULL;
                break;
            }
            fuzz_call(&x, y.fmu ? &y : NULL);
            lengths++;
        }
        if (x.c != NULL) {
            x.fmu->FreeInstance(x.c);
            if (chance(10)) x.fmu->FreeInstance(x.c); /* the second free is ignored */
        }
        if (mismatches > MAX_REPORTED) break;
    }
    for (int k = 0; k < n_fmus; k++) {
        n_after = clean_run(&fmus[k], after[k], 50 * MAX_VARS);
        if (n_after != n_before[k] || memcmp(before[k], after[k], n_after * sizeof(double)) != 0) {
            printf("MISMATCH %s the clean run after the fuzz differs from the one before\n", fmus[k].id);
            mismatches++;
        }
    }
    printf("fuzz seed %lu: %ld sequences, %ld calls, %ld refused as the standard says, %ld model failures (%ld "
           "discarded steps), %ld mismatches\n", seed, instantiations, calls_made, refusals_seen, model_failures,
           discards_seen, mismatches);
    printf("calls made in:");
    for (int s = 0; s < 6; s++) printf(" %s %ld", MODEL_STATES[s], calls_in[s]);
    printf("\n");
    return mismatches ? 1 : 0;
}

/* -- load/unload cycles ------------------------------------------------------------------------------------ */

static long resident_kb(void) {
    long pages = 0, resident = 0;
    FILE *statm = fopen("/proc/self/statm", "r");
    if (statm == NULL || fscanf(statm, "%ld %ld", &pages, &resident) != 2) resident = -1;
    if (statm) fclose(statm);
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

static int cycles(long n) {
    Fmu *f = &fmus[0];
    long early = 0;
    dlclose(f->handle); /* read_spec loaded it: every cycle loads it itself */
    for (long i = 0; i < n; i++) {
        fmi2Component c;
        load(f);
        c = instantiate(f, fmi2False);
        if (c == NULL || f->SetupExperiment(c, fmi2False, 0, 0.0, fmi2False, 0.0) || f->EnterInitializationMode(c) ||
            f->ExitInitializationMode(c) || f->DoStep(c, 0.0, H, fmi2True)) {
            fprintf(stderr, "fmi_check: cycle %ld failed: %s\n", i, last_message);
            return 3;
        }
        f->Terminate(c);
        f->FreeInstance(c);
        if (dlclose(f->handle) != 0) {
            fprintf(stderr, "fmi_check: dlclose: %s\n", dlerror());
            return 3;
        }
        if (i == n / 2) early = resident_kb();
    }
    printf("cycles %ld %ld %ld\n", n, early, resident_kb());
    return 0;
}

/* -- many instances at once, and threads ------------------------------------------------------------------ */

#define RUN_STEPS 50
#define THREADS 4
typedef struct {
    Fmu *f;
    double out[RUN_STEPS * MAX_VARS];
    size_t n;
} Run;
static pthread_barrier_t start_together;

static void *threaded_run(void *argument) {
    Run *run = argument;
    pthread_barrier_wait(&start_together); /* the first fmi2Instantiate of the process, from every thread at once */
    run->n = clean_run(run->f, run->out, RUN_STEPS * MAX_VARS);
    return NULL;
}

static int together(long n) {
    static double reference[RUN_STEPS * MAX_VARS], values[RUN_STEPS * MAX_VARS];
    Fmu *f = &fmus[0];
    fmi2Component *c = calloc((size_t)n, sizeof *c);
    fmi2ValueReference in[MAX_VARS], out[MAX_VARS];
    fmi2Real in_values[MAX_VARS];
    size_t n_in = 0, n_out = 0, n_reference, different = 0;
    static Run runs[THREADS];
    pthread_t threads[THREADS];
    pthread_barrier_init(&start_together, NULL, THREADS);
    for (int t = 0; t < THREADS; t++) runs[t].f = f, pthread_create(&threads[t], NULL, threaded_run, &runs[t]);
    for (int t = 0; t < THREADS; t++) pthread_join(threads[t], NULL);
    n_reference = clean_run(f, reference, RUN_STEPS * MAX_VARS);
    for (int t = 0; t < THREADS; t++)
        if (runs[t].n != n_reference || memcmp(runs[t].out, reference, n_reference * sizeof(double)) != 0) different++;
    for (int i = 0; i < f->n; i++) {
        if (f->vars[i].type == 'r' && f->vars[i].causality == 'i') in_values[n_in] = f->vars[i].start, in[n_in++] = f->vars[i].vr;
        if (f->vars[i].type == 'r' && f->vars[i].causality == 'o') out[n_out++] = f->vars[i].vr;
    }
    for (long i = 0; i < n; i++) {
        c[i] = instantiate(f, fmi2False);
        if (c[i] == NULL || f->SetupExperiment(c[i], fmi2False, 0, 0.0, fmi2True, 1.0) ||
            f->EnterInitializationMode(c[i]) || f->ExitInitializationMode(c[i])) {
            fprintf(stderr, "fmi_check: instance %ld of %ld: %s\n", i, n, last_message);
            return 3;
        }
    }
    for (int k = 0; k < RUN_STEPS; k++) { /* every instance the same inputs as the clean run, one after the other */
        in_values[0] += n_in ? 1e-4 : 0;
        for (long i = 0; i < n; i++) {
            if ((n_in && f->SetReal(c[i], in, n_in, in_values)) || f->GetReal(c[i], out, n_out, values) ||
                f->DoStep(c[i], k * H, H, fmi2True))
                return fprintf(stderr, "fmi_check: instance %ld failed: %s\n", i, last_message), 3;
            if (memcmp(values, reference + k * n_out, n_out * sizeof *values) != 0) different++;
        }
    }
    for (long i = 0; i < n; i++) f->FreeInstance(c[i]);
    free(c);
    printf("together %d threads, %ld instances: %zu differences from the clean run\n", THREADS, n, different);
    return different ? 1 : 0;
}

int main(int argc, char **argv) {
    verbose = getenv("FMI_CHECK_VERBOSE") != NULL;
    if (argc < 3) {
        fprintf(stderr, "usage: fmi_check table|variables|arguments|instantiate|fuzz SPEC [SEED N]\n");
        return 2;
    }
    read_spec(argv[2]);
    setvbuf(stdout, NULL, _IOLBF, 0);
    if (strcmp(argv[1], "table") == 0) return table();
    if (strcmp(argv[1], "variables") == 0) return variables();
    if (strcmp(argv[1], "arguments") == 0) return arguments();
    if (strcmp(argv[1], "instantiate") == 0) return instantiation();
    if (strcmp(argv[1], "together") == 0 && argc == 4) return together(strtol(argv[3], NULL, 10));
    if (strcmp(argv[1], "cycles") == 0 && argc == 4) return cycles(strtol(argv[3], NULL, 10));
    if (strcmp(argv[1], "fuzz") == 0 && argc == 5) return fuzz(strtoul(argv[3], NULL, 10), strtol(argv[4], NULL, 10));
    fprintf(stderr, "fmi_check: unknown mode %s\n", argv[1]);
    return 2;
}
