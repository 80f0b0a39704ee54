/*
 * amb_fmi2.c - FMI 2.0 co-simulation interface of the actuator FMU (one
 * magnetic bearing's nonlinear actuator and touchdown bearing): the wrapper
 * all of rotormodel's native FMUs share (fmu_fmi2.c), compiled against this
 * kind's core (amb_actuator.h).
 *
 * Part of rotormodel (fmu/actuator.py); MIT license.
 */
#include "amb_actuator.h"

#include "fmu_fmi2.c"
