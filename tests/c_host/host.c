/*
 * host.c - a minimal FMI co-simulation importer in C, for the test that a
 * native FMU of fmu.export_native runs with no Python in the process.
 *
 * Build (FMI 2):  cc -I<fmu>/sources host.c -o host -ldl
 * Build (FMI 3):  cc -DHOST_FMI3 -I<fmu>/sources host.c -o host -ldl
 * Run:   host LIB TOKEN STEP NSTEPS NIN VR... NOUT VR...
 *
 * Input j at step k is 0.1 * ((k * (j + 1)) % 7 - 3); before each step the
 * host sets the inputs, prints the outputs (one line, %.17g, space separated)
 * and then steps. It frees the instance, closes the library and exits 0, or
 * exits 1 with a message on stderr at the first failure.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#ifdef HOST_FMI3
#include "fmi3Functions.h"
#else
#include "fmi2Functions.h"
#endif

static void *lib;

static void *load(const char *name)
{
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "host: %s not found: %s\n", name, dlerror());
        exit(1);
    }
    return f;
}

#define CHECK(call)                                                                                \
    do {                                                                                           \
        int st_ = (int)(call);                                                                     \
        if (st_ != 0) {                                                                            \
            fprintf(stderr, "host: %s returned %d\n", #call, st_);                                 \
            return 1;                                                                              \
        }                                                                                          \
    } while (0)

#ifdef HOST_FMI3
static void log_message(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                        fmi3String message)
{
    (void)env;
    fprintf(stderr, "[%d] %s: %s\n", (int)status, category, message);
}
#else
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    fprintf(stderr, "[%d] %s %s: %s\n", (int)status, name, category, message);
}
#endif

int main(int argc, char **argv)
{
    const char *token;
    double h;
    int nsteps, nin, nout, i, j, k;
    unsigned int vin[64], vout[64];
    double u[64], y[64];

    if (argc < 7) {
        fprintf(stderr, "usage: host LIB TOKEN STEP NSTEPS NIN VR... NOUT VR...\n");
        return 1;
    }
    token = argv[2];
    h = atof(argv[3]);
    nsteps = atoi(argv[4]);
    nin = atoi(argv[5]);
    if (nin > 64 || argc < 7 + nin) return 1;
    for (i = 0; i < nin; i++) vin[i] = (unsigned int)strtoul(argv[6 + i], NULL, 10);
    nout = atoi(argv[6 + nin]);
    if (nout > 64 || argc < 7 + nin + nout) return 1;
    for (i = 0; i < nout; i++) vout[i] = (unsigned int)strtoul(argv[7 + nin + i], NULL, 10);

    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "host: dlopen: %s\n", dlerror());
        return 1;
    }
    {
#ifdef HOST_FMI3
        fmi3InstantiateCoSimulationTYPE *instantiate = load("fmi3InstantiateCoSimulation");
        fmi3EnterInitializationModeTYPE *enter = load("fmi3EnterInitializationMode");
        fmi3ExitInitializationModeTYPE *exit_init = load("fmi3ExitInitializationMode");
        fmi3SetFloat64TYPE *set = load("fmi3SetFloat64");
        fmi3GetFloat64TYPE *get = load("fmi3GetFloat64");
        fmi3DoStepTYPE *step = load("fmi3DoStep");
        fmi3TerminateTYPE *terminate = load("fmi3Terminate");
        fmi3FreeInstanceTYPE *free_instance = load("fmi3FreeInstance");
        fmi3Boolean event, stop, early;
        fmi3Float64 last;
        fmi3Instance c = instantiate("host", token, NULL, fmi3False, fmi3False, fmi3False, fmi3False,
                                     NULL, 0, NULL, log_message, NULL);
        if (!c) {
            fprintf(stderr, "host: instantiation failed\n");
            return 1;
        }
        CHECK(enter(c, fmi3False, 0.0, 0.0, fmi3False, 0.0));
        CHECK(exit_init(c));
#else
        fmi2CallbackFunctions functions = {logger, calloc, free, NULL, NULL};
        fmi2InstantiateTYPE *instantiate = load("fmi2Instantiate");
        fmi2SetupExperimentTYPE *setup = load("fmi2SetupExperiment");
        fmi2EnterInitializationModeTYPE *enter = load("fmi2EnterInitializationMode");
        fmi2ExitInitializationModeTYPE *exit_init = load("fmi2ExitInitializationMode");
        fmi2SetRealTYPE *set = load("fmi2SetReal");
        fmi2GetRealTYPE *get = load("fmi2GetReal");
        fmi2DoStepTYPE *step = load("fmi2DoStep");
        fmi2TerminateTYPE *terminate = load("fmi2Terminate");
        fmi2FreeInstanceTYPE *free_instance = load("fmi2FreeInstance");
        fmi2Component c = instantiate("host", fmi2CoSimulation, token, NULL, &functions, fmi2False,
                                      fmi2False);
        if (!c) {
            fprintf(stderr, "host: instantiation failed\n");
            return 1;
        }
        CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(enter(c));
        CHECK(exit_init(c));
#endif
        for (k = 0; k < nsteps; k++) {
            for (j = 0; j < nin; j++) u[j] = 0.1 * ((k * (j + 1)) % 7 - 3);
#ifdef HOST_FMI3
            CHECK(set(c, vin, (size_t)nin, u, (size_t)nin));
            CHECK(get(c, vout, (size_t)nout, y, (size_t)nout));
#else
            CHECK(set(c, vin, (size_t)nin, u));
            CHECK(get(c, vout, (size_t)nout, y));
#endif
            for (i = 0; i < nout; i++) printf(i ? " %.17g" : "%.17g", y[i]);
            printf("\n");
#ifdef HOST_FMI3
            CHECK(step(c, k * h, h, fmi3True, &event, &stop, &early, &last));
#else
            CHECK(step(c, k * h, h, fmi2True));
#endif
        }
        CHECK(terminate(c));
        free_instance(c);
    }
    if (dlclose(lib) != 0) {
        fprintf(stderr, "host: dlclose: %s\n", dlerror());
        return 1;
    }
    return 0;
}
