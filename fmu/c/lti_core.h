/*
 * lti_core.h - numerics and bookkeeping of a linear (LTI or LPV-in-speed)
 * system stepped by exact zero-order hold, shared by the FMI 2 and FMI 3
 * wrappers (lti_fmi2.c, lti_fmi3.c) of rotormodel's native FMU export.
 *
 * The model itself (matrices, sizes, names, value references) lives in the
 * generated model_data.c as one constant LtiModel named lti_model.
 *
 * Part of rotormodel (fmu/native.py); MIT license.
 */
#ifndef LTI_CORE_H
#define LTI_CORE_H

#include <stddef.h>

/* Internal symbols bind inside the shared object, so two of these FMUs in one
 * process (plant and controller) never call each other's functions. */
#ifndef LTI_INTERNAL /* a test build may define it empty to reach the numerics */
#if defined(__GNUC__) && !defined(_WIN32)
#define LTI_INTERNAL __attribute__((visibility("hidden")))
#else
#define LTI_INTERNAL
#endif
#endif

/* What a value reference names. */
enum {
    LTI_VR_UNKNOWN = 0,
    LTI_VR_TIME,       /* the independent variable (FMI 3 only)           */
    LTI_VR_INPUT,      /* u[i]                                            */
    LTI_VR_SPEED,      /* spin speed input of an LPV model [rad/s]        */
    LTI_VR_OUTPUT,     /* y[i]                                            */
    LTI_VR_X0,         /* initial state parameter x0[i+1]                 */
    LTI_VR_UNBALANCE,  /* unbalance of site i [kg m]                      */
    LTI_VR_PHASE       /* unbalance phase of site i [rad]                 */
};

/* Life cycle of an instance (the FMI states the wrappers need). */
enum {
    LTI_MODE_INSTANTIATED = 0,
    LTI_MODE_INITIALIZATION,
    LTI_MODE_STEP,
    LTI_MODE_TERMINATED,
    LTI_MODE_ERROR     /* a step gave non-finite values: reset or restore a state */
};

/* Status codes, numerically equal to fmi2Status / fmi3Status OK, Warning,
 * Discard, Error. */
enum { LTI_OK = 0, LTI_WARNING = 1, LTI_DISCARD = 2, LTI_ERROR = 3 };

typedef struct {
    const char *model_identifier;
    const char *token;                 /* GUID / instantiation token        */
    int n, m, p;                       /* states, inputs (no speed), outputs */
    double dt;                         /* sample time [s]; 0 = continuous   */
    int lpv;                           /* 1: A = A0 + w A1 + w^2 A2, w input */
    double speed;                      /* plant speed / speed start [rad/s] */
    double max_speed;                  /* largest |speed| accepted [rad/s]  */
    double step_rtol;                  /* relative step change reusing Phi  */
    double max_samples;                /* most samples of one discrete step */
    int n_unbalance;                   /* unbalance sites                   */
    const int *unbalance_ix;           /* input index of <site>.f_x          */
    const int *unbalance_iy;           /* input index of <site>.f_y          */
    const char *const *unbalance_names;
    const char *const *input_names;
    const char *const *output_names;
    /* row-major matrices; A1, A2 are NULL unless lpv; D may be NULL (zero) */
    const double *A0, *A1, *A2, *B, *C, *D;
    /* value-reference layout: consecutive blocks starting at these numbers */
    unsigned int vr_time, vr_input, vr_speed, vr_output, vr_x0, vr_unbalance;
} LtiModel;

typedef void (*LtiLogger)(void *owner, int status, const char *message);
/* allocator of the wrapper; owner is the instance (FMI 2 importers provide the memory functions) */
typedef void *(*LtiAlloc)(void *owner, size_t count, size_t size);
typedef void (*LtiFree)(void *owner, void *p);

typedef struct {
    const LtiModel *model;
    LtiAlloc alloc;
    LtiFree dealloc;
    LtiLogger log;                     /* wrapper's adapter to the FMI logger */
    void *owner;                       /* the wrapper's instance            */
    int mode;
    double time;                       /* [s]                               */
    double speed;                      /* current spin speed [rad/s]        */
    double angle;                      /* integral of the speed [rad]       */
    double *x, *u, *y, *x0, *unb;      /* unb: (U [kg m], phase [rad]) pairs */
    int y_valid;
    /* the discretization (Phi, Gamma, stored transposed) for step cache_h at cache_speed */
    int cache_valid;
    double cache_h, cache_speed;
    double *Phi, *Gamma;
    /* scratch */
    double *xnew, *xsave, *ueff, *work;
    int *piv;
} LtiCore;

LTI_INTERNAL int lti_core_init(LtiCore *c, const LtiModel *m, LtiAlloc alloc, LtiFree dealloc,
                               LtiLogger log, void *owner);
LTI_INTERNAL void lti_core_free(LtiCore *c);
LTI_INTERNAL void lti_core_reset(LtiCore *c);
LTI_INTERNAL void lti_core_error(LtiCore *c, int status, const char *fmt, ...);

LTI_INTERNAL int lti_core_classify(const LtiModel *m, unsigned int vr, int *index);
LTI_INTERNAL void lti_core_var_name(const LtiModel *m, unsigned int vr, char *buf, size_t size);
LTI_INTERNAL int lti_core_get(LtiCore *c, unsigned int vr, double *value);
LTI_INTERNAL int lti_core_set(LtiCore *c, unsigned int vr, double value);
LTI_INTERNAL int lti_core_step(LtiCore *c, double t, double h);

/* FMU state as a flat array of doubles (also the serialized form). */
LTI_INTERNAL size_t lti_core_state_length(const LtiModel *m);
LTI_INTERNAL void lti_core_save(const LtiCore *c, double *buf);
LTI_INTERNAL int lti_core_load(LtiCore *c, const double *buf, size_t length);
/* LTI_OK if buf is a valid state of this model (finite values, speed within
 * max_speed, a known mode), else LTI_ERROR after a logged message. */
LTI_INTERNAL int lti_core_check(LtiCore *c, const double *buf, size_t length);

/* Exposed for the wrappers' tests of the numerics: exact ZOH of (A, B) over h. */
LTI_INTERNAL int lti_zoh(int n, int m, const double *A, const double *B, double h,
                         double *Phi, double *Gamma, double *work, int *piv);

#endif
