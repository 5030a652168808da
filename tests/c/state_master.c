/* An FMI 2.0 Co-Simulation master in C that moves the gear's FMU state through a file:
 * it runs the gear and writes the state serialized after step K to a file, and/or reads
 * a serialized state from a file into a second, differently initialised instance and
 * continues from there. Compiled at test time against the official headers shipped
 * with FMPy (fmpy/c-code), for Linux (dlopen) and for Windows (x86_64-w64-mingw32-gcc,
 * LoadLibrary, run under Wine), so that a state one platform's library serialized is
 * restored by the other's (tests/python/test_state_platforms.py).
 *
 * usage and output: tests/c/state_master.h. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#include "state_master.h"

static int errors_logged = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list ap;
    (void)env;
    if (status >= fmi2Error) errors_logged++;
    fprintf(stderr, "[%s] %d %s: ", name ? name : "?", (int)status, category ? category : "?");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

#define CHECK(call) do { fmi2Status s_ = (call); if (s_ != fmi2OK) FAIL("%s returned %d", #call, (int)s_); } while (0)

#define RESOLVE(name) \
    name##TYPE *name = (name##TYPE *)find_symbol(lib, #name); \
    if (!name) FAIL("missing symbol %s", #name);

int main(int argc, char **argv) {
    state_scenario s;
    if (!parse_state_scenario(argc, argv, &s))
        FAIL("usage: state_master LIBRARY GUID TYREMODEL SPEED STEPS STEP K SAVE RESTORE NAME=VR...");
    library_t lib = open_library(s.library);
    if (!lib) FAIL("cannot load %s: %s", s.library, library_error());
    RESOLVE(fmi2GetVersion) RESOLVE(fmi2Instantiate) RESOLVE(fmi2FreeInstance)
    RESOLVE(fmi2SetDebugLogging) RESOLVE(fmi2SetupExperiment) RESOLVE(fmi2EnterInitializationMode)
    RESOLVE(fmi2ExitInitializationMode) RESOLVE(fmi2Terminate) RESOLVE(fmi2GetReal)
    RESOLVE(fmi2SetReal) RESOLVE(fmi2SetInteger) RESOLVE(fmi2DoStep) RESOLVE(fmi2GetRealStatus)
    RESOLVE(fmi2GetFMUstate) RESOLVE(fmi2SetFMUstate) RESOLVE(fmi2FreeFMUstate)
    RESOLVE(fmi2SerializedFMUstateSize) RESOLVE(fmi2SerializeFMUstate) RESOLVE(fmi2DeSerializeFMUstate)
    if (strcmp(fmi2GetVersion(), fmi2Version) != 0) FAIL("version %s", fmi2GetVersion());

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2String errors_only[] = {"logStatusError"};
    const fmi2ValueReference vr_v = 0, vr_tyre = 100;
    double stop = (double)s.steps * s.h, t = 0.0;
    size_t ny = s.n_outputs;
    double *y = calloc(ny ? ny : 1, sizeof *y);
    if (!y) FAIL("out of memory");

    if (s.save) {
        fmi2Component a = fmi2Instantiate("a", fmi2CoSimulation, s.token, "file:///tmp", &cb, fmi2False, fmi2False);
        if (!a) FAIL("fmi2Instantiate returned NULL");
        CHECK(fmi2SetDebugLogging(a, fmi2True, 1, errors_only));
        CHECK(fmi2SetupExperiment(a, fmi2False, 0.0, 0.0, fmi2True, stop));
        CHECK(fmi2EnterInitializationMode(a));
        fmi2Integer tyre = s.tyre_model;
        CHECK(fmi2SetInteger(a, &vr_tyre, 1, &tyre));
        CHECK(fmi2SetReal(a, &vr_v, 1, &s.speed));
        CHECK(fmi2ExitInitializationMode(a));
        for (long k = 0; k < s.steps; k++) {
            if (k == s.k) {
                fmi2FMUstate state = NULL;
                size_t size = 0;
                CHECK(fmi2GetFMUstate(a, &state));
                CHECK(fmi2SerializedFMUstateSize(a, state, &size));
                fmi2Byte *buf = malloc(size ? size : 1);
                if (!buf) FAIL("out of memory");
                CHECK(fmi2SerializeFMUstate(a, state, buf, size));
                if (!write_state_file(s.save, buf, size)) FAIL("cannot write %s", s.save);
                printf("saved %ld %lu\n", k, (unsigned long)size);
                free(buf);
                CHECK(fmi2FreeFMUstate(a, &state));
            }
            /* The grid as FMPy makes it: points k h, steps their differences. */
            CHECK(fmi2DoStep(a, t, (double)(k + 1) * s.h - t, fmi2True));
            t = (double)(k + 1) * s.h;
            if (ny) CHECK(fmi2GetReal(a, s.vr, ny, y));
            print_state_outputs(&s, "run", k + 1, y);
        }
        CHECK(fmi2Terminate(a));
        fmi2FreeInstance(a);
    }

    if (s.restore) {
        size_t size = 0;
        unsigned char *bytes = read_state_file(s.restore, &size);
        if (!bytes) FAIL("cannot read %s", s.restore);
        fmi2Component b = fmi2Instantiate("b", fmi2CoSimulation, s.token, "file:///tmp", &cb, fmi2False, fmi2False);
        if (!b) FAIL("fmi2Instantiate returned NULL");
        CHECK(fmi2SetDebugLogging(b, fmi2True, 1, errors_only));
        /* Deliberately not the saved instance's set-up: the state must carry all of it. */
        CHECK(fmi2SetupExperiment(b, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(fmi2EnterInitializationMode(b));
        fmi2Integer other = s.tyre_model == 1 ? 2 : 1;
        double slow = 5.0;
        CHECK(fmi2SetInteger(b, &vr_tyre, 1, &other));
        CHECK(fmi2SetReal(b, &vr_v, 1, &slow));
        CHECK(fmi2ExitInitializationMode(b));
        fmi2FMUstate restored = NULL;
        int before = errors_logged;
        fmi2Status status = fmi2DeSerializeFMUstate(b, (const fmi2Byte *)bytes, size, &restored);
        free(bytes);
        if (status != fmi2OK) {
            printf("refused deserialize %d %d\n", (int)status, errors_logged - before);
            if (restored) FAIL("a refused state gave a state");
            fmi2FreeInstance(b);
            close_library(lib);
            return 2;
        }
        CHECK(fmi2SetFMUstate(b, restored));
        CHECK(fmi2FreeFMUstate(b, &restored));
        fmi2Real last = -1.0;
        t = (double)s.k * s.h;
        CHECK(fmi2GetRealStatus(b, fmi2LastSuccessfulTime, &last));
        if (memcmp(&last, &t, sizeof t) != 0) FAIL("restored at t = %.17g, expected %.17g", last, t);
        if (ny) CHECK(fmi2GetReal(b, s.vr, ny, y));
        print_state_outputs(&s, "restored", s.k, y);
        for (long k = s.k; k < s.steps; k++) {
            CHECK(fmi2DoStep(b, t, (double)(k + 1) * s.h - t, fmi2True));
            t = (double)(k + 1) * s.h;
            if (ny) CHECK(fmi2GetReal(b, s.vr, ny, y));
            print_state_outputs(&s, "restored", k + 1, y);
        }
        CHECK(fmi2Terminate(b));
        fmi2FreeInstance(b);
    }
    free(y);
    close_library(lib);
    printf("OK\n");
    return 0;
}
