/*
 * fmu_core.c - the bookkeeping every core of rotormodel's native FMUs shares:
 * messages, the refusals worded the same for every kind, the checks of a
 * communication step and the frame of the FMU state (see fmu_core.h).
 *
 * Part of rotormodel (fmu/native.py, fmu/actuator.py); MIT license.
 */
#include "fmu_core.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

void fmu_base_init(FmuBase *b, FmuAlloc alloc, FmuFree dealloc, FmuLogger log, void *owner)
{
    b->alloc = alloc;
    b->dealloc = dealloc;
    b->log = log;
    b->owner = owner;
    b->mode = FMU_MODE_INSTANTIATED;
    b->time = 0.0;
}

void fmu_error(FmuBase *b, int status, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    size_t i;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* The FMI 2 logger is variadic: importers pass the message to printf-like
     * code, so a '%' in it would read garbage. Names and numbers never need one. */
    for (i = 0; msg[i]; i++)
        if (msg[i] == '%') msg[i] = '#';
    if (b && b->log) b->log(b->owner, status, msg);
}

int fmu_all_finite(const double *v, int n)
{
    int i;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i])) return 0;
    return 1;
}

/* ------------------------------------------------------------------ */
/* refusals                                                           */
/* ------------------------------------------------------------------ */

int fmu_unknown_reference(FmuBase *b, const char *what, unsigned int vr,
                          const char *model_identifier)
{
    fmu_error(b, FMU_ERROR, "%s: unknown value reference %u of model %s", what, vr,
              model_identifier);
    return FMU_ERROR;
}

int fmu_refuse_set_in_error(FmuBase *b, const char *name)
{
    fmu_error(b, FMU_ERROR, "set: %s cannot be set: the instance is in the error state after a "
              "step that gave non-finite values; reset it or restore an FMU state", name);
    return FMU_ERROR;
}

int fmu_refuse_input(FmuBase *b, const char *name, double v)
{
    fmu_error(b, FMU_ERROR, "set: %s = %.17g is not allowed: inputs must be finite numbers", name,
              v);
    return FMU_ERROR;
}

int fmu_refuse_fixed(FmuBase *b, const char *name)
{
    fmu_error(b, FMU_ERROR, "set: %s cannot be changed after initialization (variability fixed); "
              "reset the instance to change it", name);
    return FMU_ERROR;
}

int fmu_refuse_output(FmuBase *b, const char *name)
{
    fmu_error(b, FMU_ERROR, "set: %s cannot be set (only inputs and parameters can)", name);
    return FMU_ERROR;
}

int fmu_check_step(FmuBase *b, double t, double h)
{
    if (!isfinite(t)) {
        fmu_error(b, FMU_ERROR, "doStep: current communication point = %.17g s is not allowed: it "
                  "must be a finite number", t);
        return FMU_ERROR;
    }
    if (!isfinite(h) || !(h > 0.0) || !isfinite(t + h)) {
        fmu_error(b, FMU_ERROR, "doStep: communication step size = %.17g s is not allowed: it must "
                  "be a positive finite number (and t + h finite)", h);
        return FMU_ERROR;
    }
    return FMU_OK;
}

/* ------------------------------------------------------------------ */
/* the frame of the FMU state                                         */
/* ------------------------------------------------------------------ */

/* 32-bit FNV-1a of the token: a state of another model is refused. */
static double token_hash(const char *s)
{
    unsigned long h = 2166136261UL;
    for (; *s; s++) h = ((h ^ (unsigned char)*s) * 16777619UL) & 0xffffffffUL;
    return (double)h;
}

void fmu_state_begin(double *buf, double magic, const char *token)
{
    buf[0] = magic;
    buf[1] = 1.0; /* format version */
    buf[2] = token_hash(token);
}

int fmu_state_is_of(const double *buf, size_t length, size_t expected, double magic,
                    const char *token)
{
    return length == expected && buf[0] == magic && buf[1] == 1.0 && buf[2] == token_hash(token);
}

int fmu_refuse_foreign_state(FmuBase *b, const char *model_identifier)
{
    fmu_error(b, FMU_ERROR, "the FMU state does not belong to model %s (wrong size, version or "
              "instantiation token); state not restored", model_identifier);
    return FMU_ERROR;
}

const char *fmu_invalid_mode_time(double mode, double time)
{
    if (!(mode >= FMU_MODE_INSTANTIATED && mode <= FMU_MODE_ERROR && mode == floor(mode)))
        return "its mode is not one of the instance states";
    if (!isfinite(time)) return "its time is not finite";
    return NULL;
}
