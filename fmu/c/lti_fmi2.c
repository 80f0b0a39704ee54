/*
 * lti_fmi2.c - FMI 2.0 co-simulation interface of the native FMU of a linear
 * system: the wrapper all of rotormodel's native FMUs share (fmu_fmi2.c),
 * compiled against this kind's core (lti_core.h).
 *
 * Part of rotormodel (fmu/native.py); MIT license.
 */
#include "lti_core.h"

#include "fmu_fmi2.c"
