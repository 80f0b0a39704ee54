/*
 * amb_actuator.h - one magnetic bearing's nonlinear actuator (differential
 * magnet pair with saturation, amplifier with current and slew limits) and
 * touchdown bearing, stepped for co-simulation: the core (fmu_core.h) of
 * rotormodel's actuator FMU; its FMI 2 and FMI 3 interfaces are the shared
 * wrappers compiled against it (amb_fmi2.c, amb_fmi3.c).
 *
 * The equations are those of controllers/actuators.py (derived in its
 * docstring), line by line. The bearing itself (axes, names, parameter start
 * values, value references) lives in the generated model_data.c as one
 * constant AmbModel named amb_model.
 *
 * Part of rotormodel (fmu/actuator.py); MIT license.
 */
#ifndef AMB_ACTUATOR_H
#define AMB_ACTUATOR_H

#include "fmu_core.h"

/* Parameters, in value-reference order after the outputs. */
enum {
    AMB_P_FORCE_CONSTANT = 0, /* k [N m^2/A^2]                              */
    AMB_P_BIAS_CURRENT,       /* i0 [A]                                     */
    AMB_P_AIR_GAP,            /* g0 [m]                                     */
    AMB_P_SATURATION_RATIO,   /* cap of i_coil / g [A/m], INF: none         */
    AMB_P_MAX_CURRENT,        /* rated control current [A], INF: none       */
    AMB_P_TAU,                /* amplifier time constant [s], 0: ideal      */
    AMB_P_SLEW_RATE,          /* V_max / L [A/s], INF: none                 */
    AMB_P_TD_CLEARANCE,       /* touchdown clearance [m], INF: none         */
    AMB_P_TD_STIFFNESS,       /* [N/m]                                      */
    AMB_P_TD_DAMPING,         /* [N s/m]                                    */
    AMB_P_TD_FRICTION,        /* [-]                                        */
    AMB_P_TD_RADIUS,          /* journal radius [m]                         */
    AMB_N_PARAMETERS
};

/* What a value reference names. */
enum {
    AMB_VR_UNKNOWN = 0,
    AMB_VR_TIME,
    AMB_VR_COMMAND,      /* <name>.i_<axis> [A]                  */
    AMB_VR_DISPLACEMENT, /* <name>.actuator_<axis> [m]           */
    AMB_VR_VELOCITY,     /* <name>.actuator_v_<axis> [m/s]       */
    AMB_VR_SPEED,        /* speed [rad/s]                        */
    AMB_VR_LEVITATION,   /* <name>.levitation [-]                */
    AMB_VR_FORCE,        /* <name>.f_<axis> [N]                  */
    AMB_VR_CURRENT,      /* <name>.current_<axis> [A]            */
    AMB_VR_TOUCHDOWN,    /* <name>.touchdown_f_<axis> [N]        */
    AMB_VR_PARAMETER
};

#define AMB_MAX_AXES 2

typedef struct {
    const char *model_identifier;
    const char *token;
    int n_axes;                        /* 2: radial (x, y), 1: thrust (z)       */
    double friction_slip_speed;        /* tanh regularization of friction [m/s] */
    const char *const *input_names;    /* 3 n_axes + 2                          */
    const char *const *output_names;   /* 3 n_axes                              */
    const char *const *parameter_names;/* AMB_N_PARAMETERS                      */
    const double *parameter_start;     /* AMB_N_PARAMETERS                      */
    unsigned int vr_time, vr_input, vr_output, vr_parameter;
} AmbModel;

/* the FMU's bearing, written by fmu.export_actuator into model_data.c */
extern FMU_INTERNAL const AmbModel amb_model;

/* the core of fmu_core.h for an actuator */
struct FmuCore {
    FmuBase base;                       /* mode, time, the wrapper's callbacks */
    const AmbModel *model;
    double current[AMB_MAX_AXES];       /* amplifier state [A]              */
    double command[AMB_MAX_AXES];       /* [A]                              */
    double displacement[AMB_MAX_AXES];  /* [m]                              */
    double velocity[AMB_MAX_AXES];      /* [m/s]                            */
    double speed;                       /* [rad/s]                          */
    double levitation;                  /* [-]                              */
    double p[AMB_N_PARAMETERS];
};
typedef struct FmuCore AmbCore;
#define FMU_CORE_DEFINED /* struct FmuCore is complete: a wrapper may follow */

/* The equations, exposed for tests. */
FMU_INTERNAL double amb_pair_force(const double *p, double i, double x, double levitation);
FMU_INTERNAL double amb_amplifier_step(const double *p, double i, double command, double h);
FMU_INTERNAL void amb_touchdown(const double *p, int n_axes, double slip_speed, const double *d,
                                const double *v, double speed, double *f);

#endif
