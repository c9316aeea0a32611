/* The FMI 2.0 logger the master gives each instance it makes (orchestrator/core/fmi/log.py).
 *
 * FMI 2.0's logger is variadic: its message is a printf format, its values follow it (FMI 2.0.4, 2.1.5: "provided in
 * the same way and with the same format control as in function printf"). Python's ctypes cannot receive C's
 * variadic arguments, so the message is formatted here with the FMU's own values, as the FMU meant it, and handed
 * to the master's Python logger as plain text. fmpy does the same (fmpy.logging.addLoggerProxy), with one logger for
 * the whole process; here each instance's componentEnvironment is its own route, so that every message reaches the
 * instance that said it, and a message of any length is formatted whole.
 *
 * An FMU that calls the logger with a NULL componentEnvironment (some pass NULL where they should pass back the one
 * they were given) still has its message shown: it goes to the fallback the master sets, with the instance name the
 * FMU gave, for the master to find the instance by.
 *
 * The master's code, not an FMU's: compiled once per content into the user's cache, loaded by the master's process.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

/* The master's logger of one instance: the formatted text, never a format. */
typedef void (*PhriTextLogger)(void *environment, fmi2String instanceName, fmi2Status status, fmi2String category,
                               fmi2String text);

/* An instance's componentEnvironment: where its messages go. */
typedef struct {
    PhriTextLogger to;
    void *environment;
} PhriLogRoute;

/* Where a message without a route goes (its environment NULL): set once by the master. */
static PhriTextLogger fallback = NULL;

__attribute__((visibility("default"))) void phri_log_set_fallback(PhriTextLogger to) { fallback = to; }

__attribute__((visibility("default"))) void phri_log_formatted(fmi2ComponentEnvironment componentEnvironment,
                                                               fmi2String instanceName, fmi2Status status,
                                                               fmi2String category, fmi2String message, ...) {
    const PhriLogRoute *route = componentEnvironment;
    PhriTextLogger to = route != NULL && route->to != NULL ? route->to : fallback;
    void *environment = route != NULL && route->to != NULL ? route->environment : NULL;
    char small[1024], *text = small;
    va_list args;
    int needed;
    if (to == NULL) return;
    if (message == NULL) {
        to(environment, instanceName, status, category, NULL);
        return;
    }
    va_start(args, message);
    needed = vsnprintf(small, sizeof small, message, args);
    va_end(args);
    if (needed < 0) {
        text = (char *)message; /* a format the C library refuses: said as it is */
    } else if ((size_t)needed >= sizeof small) {
        char *whole = malloc((size_t)needed + 1);
        if (whole != NULL) { /* else what fits in `small` */
            va_start(args, message);
            vsnprintf(whole, (size_t)needed + 1, message, args);
            va_end(args);
            text = whole;
        }
    }
    to(environment, instanceName, status, category, text);
    if (text != small && text != message) free(text);
}
