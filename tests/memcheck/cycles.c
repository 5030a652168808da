/* Memory-check driver: instantiate / simulate / serialize / free cycles through the
 * FMU's shared library, as an importer would (dlopen + the official FMI 2.0 typedefs
 * from FMPy's headers). Run under valgrind by tests/memcheck.sh.
 *
 * usage: cycles LIBRARY GUID CYCLES [RELOADS]
 * With RELOADS > 0 the library is dlopen()ed and dlclose()d RELOADS times, running
 * CYCLES cycles each time (what FMPy does per simulation): a static the library
 * allocates and never frees shows up as a definite leak then.
 * Each cycle alternates the tyre model (1 Somieski, 2 von Schlippe), initialises,
 * steps, ramps the inputs, takes, serializes, deserializes and restores FMU states,
 * makes refused calls (which allocate and log messages), and every 10th cycle also
 * resets, provokes a discarded step, and a refused instantiation. Prints "OK <n>".
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static unsigned long messages = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    char buf[2048];
    va_list ap;
    (void)env; (void)name; (void)status; (void)category;
    va_start(ap, message);
    vsnprintf(buf, sizeof buf, message, ap);
    va_end(ap);
    messages++;
}

#define FAIL(...) do { fprintf(stderr, __VA_ARGS__); fputc('\n', stderr); exit(1); } while (0)
#define EXPECT(want, call) do { fmi2Status s_ = (call); if (s_ != (want)) \
    FAIL("cycle %d: %s returned %d, expected %d", cycle, #call, (int)s_, (int)(want)); } while (0)
#define RESOLVE(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) FAIL("missing symbol %s", #name);

static double run(void *lib, const char *guid, int cycles) {
    RESOLVE(fmi2Instantiate) RESOLVE(fmi2FreeInstance) RESOLVE(fmi2SetupExperiment)
    RESOLVE(fmi2EnterInitializationMode) RESOLVE(fmi2ExitInitializationMode)
    RESOLVE(fmi2Terminate) RESOLVE(fmi2Reset) RESOLVE(fmi2GetReal) RESOLVE(fmi2SetReal)
    RESOLVE(fmi2SetInteger) RESOLVE(fmi2GetFMUstate) RESOLVE(fmi2SetFMUstate)
    RESOLVE(fmi2FreeFMUstate) RESOLVE(fmi2SerializedFMUstateSize)
    RESOLVE(fmi2SerializeFMUstate) RESOLVE(fmi2DeSerializeFMUstate)
    RESOLVE(fmi2SetRealInputDerivatives) RESOLVE(fmi2GetRealOutputDerivatives)
    RESOLVE(fmi2DoStep) RESOLVE(fmi2GetRealStatus) RESOLVE(fmi2SetDebugLogging)

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    const fmi2ValueReference vr_in[2] = {0, 1}, vr_out[9] = {2, 3, 4, 5, 6, 7, 8, 9, 10};
    const fmi2ValueReference vr_tyre = 100, vr_bad = 9999;
    const fmi2Integer order[2] = {1, 1};
    double checksum = 0.0;
    for (int cycle = 0; cycle < cycles; cycle++) {
        fmi2Integer tyre = 1 + cycle % 2;
        fmi2Component c = fmi2Instantiate("memcheck", fmi2CoSimulation, guid,
                                          "file:///tmp/memcheck%20resources", &cb,
                                          fmi2False, cycle % 7 == 0);
        if (!c) FAIL("cycle %d: fmi2Instantiate returned NULL", cycle);
        /* The refused calls below allocate and log their messages only when logged. */
        if (cycle % 7 != 0) {
            fmi2String errors[] = {"logStatusError"};
            if (fmi2SetDebugLogging(c, fmi2True, 1, errors) != fmi2OK) FAIL("cycle %d: fmi2SetDebugLogging", cycle);
        }
        for (int pass = 0; pass < (cycle % 10 == 0 ? 2 : 1); pass++) {
            double t = 0.0, in[2] = {20.0 + cycle % 60, 9000.0}, out[9], rate[2] = {-5.0, 100.0};
            EXPECT(fmi2OK, fmi2SetupExperiment(c, fmi2True, 1e-6, 0.0, fmi2False, 0.0));
            EXPECT(fmi2OK, fmi2EnterInitializationMode(c));
            EXPECT(fmi2OK, fmi2SetInteger(c, &vr_tyre, 1, &tyre));
            EXPECT(fmi2OK, fmi2SetReal(c, vr_in, 2, in));
            EXPECT(fmi2OK, fmi2ExitInitializationMode(c));
            for (int k = 0; k < 20; k++, t += 0.01) EXPECT(fmi2OK, fmi2DoStep(c, t, 0.01, fmi2True));
            EXPECT(fmi2OK, fmi2SetRealInputDerivatives(c, vr_in, 2, order, rate));
            for (int k = 0; k < 5; k++, t += 0.005) EXPECT(fmi2OK, fmi2DoStep(c, t, 0.005, fmi2True));
            EXPECT(fmi2OK, fmi2GetReal(c, vr_out, 9, out));
            EXPECT(fmi2OK, fmi2GetRealOutputDerivatives(c, vr_out, 2, order, out));
            checksum += out[0];

            /* FMU state: get, serialize, deserialize (new and reused), restore, free. */
            fmi2FMUstate s1 = NULL, s2 = NULL;
            size_t n = 0;
            EXPECT(fmi2OK, fmi2GetFMUstate(c, &s1));
            EXPECT(fmi2OK, fmi2GetFMUstate(c, &s1)); /* reuse */
            EXPECT(fmi2OK, fmi2SerializedFMUstateSize(c, s1, &n));
            fmi2Byte *bytes = malloc(n);
            EXPECT(fmi2OK, fmi2SerializeFMUstate(c, s1, bytes, n));
            EXPECT(fmi2OK, fmi2DeSerializeFMUstate(c, bytes, n, &s2));
            EXPECT(fmi2OK, fmi2DeSerializeFMUstate(c, bytes, n, &s2)); /* into existing */
            double t_saved = t;
            for (int k = 0; k < 3; k++, t += 0.01) EXPECT(fmi2OK, fmi2DoStep(c, t, 0.01, fmi2False));
            EXPECT(fmi2OK, fmi2SetFMUstate(c, s2));
            t = t_saved;
            bytes[n / 2] ^= 0x40; /* corrupted: refused, logged */
            EXPECT(fmi2Error, fmi2DeSerializeFMUstate(c, bytes, n, &s2));
            EXPECT(fmi2Error, fmi2DeSerializeFMUstate(c, bytes, 7, &s2));
            free(bytes);
            EXPECT(fmi2OK, fmi2FreeFMUstate(c, &s1));
            EXPECT(fmi2OK, fmi2FreeFMUstate(c, &s2));

            /* Refused calls (messages are formatted and logged). */
            EXPECT(fmi2Error, fmi2GetReal(c, &vr_bad, 1, out));
            EXPECT(fmi2Error, fmi2DoStep(c, t + 1.0, 0.01, fmi2True));
            EXPECT(fmi2Error, fmi2SetReal(c, vr_in, 2, NULL));
            EXPECT(fmi2Error, fmi2EnterInitializationMode(c));
            fmi2String cats[1] = {"noSuchCategory"};
            EXPECT(fmi2Error, fmi2SetDebugLogging(c, fmi2True, 1, cats));

            if (cycle % 10 == 0) {
                /* A step that cannot be completed: fmi2Discard, then status and Terminate. */
                double fast = 1e300;
                fmi2Real last = -1.0;
                EXPECT(fmi2OK, fmi2SetReal(c, vr_in, 1, &fast));
                fmi2Status s = fmi2DoStep(c, t, 0.01, fmi2True);
                if (s != fmi2Discard && s != fmi2OK) FAIL("cycle %d: step at 1e300 m/s -> %d", cycle, (int)s);
                EXPECT(fmi2OK, fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &last));
                EXPECT(fmi2OK, fmi2Terminate(c));
                EXPECT(fmi2OK, fmi2Reset(c));
            }
        }
        fmi2FreeInstance(c);
        if (cycle % 10 == 0) {
            if (fmi2Instantiate("bad", fmi2CoSimulation, "{wrong}", NULL, &cb, fmi2False, fmi2False))
                FAIL("instantiate with a wrong GUID succeeded");
        }
    }
    return checksum;
}

int main(int argc, char **argv) {
    if (argc != 4 && argc != 5) FAIL("usage: cycles LIBRARY GUID CYCLES [RELOADS]");
    int cycles = atoi(argv[3]), reloads = argc == 5 ? atoi(argv[4]) : 0;
    double checksum = 0.0;
    for (int r = 0; r < (reloads > 0 ? reloads : 1); r++) {
        void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
        if (!lib) FAIL("dlopen: %s", dlerror());
        checksum += run(lib, argv[2], cycles);
        if (reloads > 0) dlclose(lib);
    }
    printf("OK %d cycles x %d loads, %lu messages, checksum %.17g\n", cycles,
           reloads > 0 ? reloads : 1, messages, checksum);
    return 0;
}
