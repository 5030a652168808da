/* The FMI 3.0 counterpart of tests/c/state_master.c: it runs the gear and writes the
 * state serialized after step K (fmi3SerializeFMUState) to a file, and/or reads a
 * serialized state from a file into a second, differently initialised instance
 * (fmi3DeserializeFMUState, fmi3SetFMUState) and continues from there. Compiled at test
 * time against the official FMI 3.0 headers shipped with FMPy, for Linux (dlopen) and
 * for Windows (x86_64-w64-mingw32-gcc, LoadLibrary, run under Wine).
 *
 * usage and output: tests/c/state_master.h. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#include "state_master.h"

static int errors_logged = 0;

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message) {
    (void)env;
    if (status >= fmi3Error) errors_logged++;
    fprintf(stderr, "%d %s: %s\n", (int)status, category ? category : "?", message ? message : "?");
}

#define CHECK(call) do { fmi3Status s_ = (call); if (s_ != fmi3OK) FAIL("%s returned %d", #call, (int)s_); } while (0)

#define RESOLVE(name) \
    name##TYPE *name = (name##TYPE *)find_symbol(lib, #name); \
    if (!name) FAIL("missing symbol %s", #name);

int main(int argc, char **argv) {
    state_scenario s;
    if (!parse_state_scenario(argc, argv, &s))
        FAIL("usage: state_master3 LIBRARY TOKEN TYREMODEL SPEED STEPS STEP K SAVE RESTORE NAME=VR...");
    library_t lib = open_library(s.library);
    if (!lib) FAIL("cannot load %s: %s", s.library, library_error());
    RESOLVE(fmi3GetVersion) RESOLVE(fmi3InstantiateCoSimulation) RESOLVE(fmi3FreeInstance)
    RESOLVE(fmi3SetDebugLogging) RESOLVE(fmi3EnterInitializationMode)
    RESOLVE(fmi3ExitInitializationMode) RESOLVE(fmi3Terminate) RESOLVE(fmi3GetFloat64)
    RESOLVE(fmi3SetFloat64) RESOLVE(fmi3SetInt32) RESOLVE(fmi3DoStep)
    RESOLVE(fmi3GetFMUState) RESOLVE(fmi3SetFMUState) RESOLVE(fmi3FreeFMUState)
    RESOLVE(fmi3SerializedFMUStateSize) RESOLVE(fmi3SerializeFMUState) RESOLVE(fmi3DeserializeFMUState)
    if (strcmp(fmi3GetVersion(), fmi3Version) != 0) FAIL("version %s", fmi3GetVersion());

    fmi3String errors_only[] = {"logStatusError"};
    const fmi3ValueReference vr_v = 0, vr_tyre = 100;
    double stop = (double)s.steps * s.h, t = 0.0;
    size_t ny = s.n_outputs;
    double *y = calloc(ny ? ny : 1, sizeof *y);
    if (!y) FAIL("out of memory");
    fmi3Boolean event, terminate, early;
    fmi3Float64 reached;

    if (s.save) {
        fmi3Instance a = fmi3InstantiateCoSimulation("a", s.token, "/tmp/", fmi3False, fmi3False,
            fmi3False, fmi3False, NULL, 0, NULL, logger, NULL);
        if (!a) FAIL("fmi3InstantiateCoSimulation returned NULL");
        CHECK(fmi3SetDebugLogging(a, fmi3True, 1, errors_only));
        CHECK(fmi3EnterInitializationMode(a, fmi3False, 0.0, 0.0, fmi3True, stop));
        fmi3Int32 tyre = s.tyre_model;
        CHECK(fmi3SetInt32(a, &vr_tyre, 1, &tyre, 1));
        CHECK(fmi3SetFloat64(a, &vr_v, 1, &s.speed, 1));
        CHECK(fmi3ExitInitializationMode(a));
        for (long k = 0; k < s.steps; k++) {
            if (k == s.k) {
                fmi3FMUState state = NULL;
                size_t size = 0;
                CHECK(fmi3GetFMUState(a, &state));
                CHECK(fmi3SerializedFMUStateSize(a, state, &size));
                fmi3Byte *buf = malloc(size ? size : 1);
                if (!buf) FAIL("out of memory");
                CHECK(fmi3SerializeFMUState(a, state, buf, size));
                if (!write_state_file(s.save, buf, size)) FAIL("cannot write %s", s.save);
                printf("saved %ld %lu\n", k, (unsigned long)size);
                free(buf);
                CHECK(fmi3FreeFMUState(a, &state));
            }
            /* The grid as FMPy makes it: points k h, steps their differences. */
            CHECK(fmi3DoStep(a, t, (double)(k + 1) * s.h - t, fmi3True, &event, &terminate, &early, &reached));
            if (event || terminate || early) FAIL("step %ld: event %d terminate %d early %d", k + 1, event, terminate, early);
            t = (double)(k + 1) * s.h;
            if (reached != t) FAIL("lastSuccessfulTime %.17g at %.17g", reached, t);
            if (ny) CHECK(fmi3GetFloat64(a, s.vr, ny, y, ny));
            print_state_outputs(&s, "run", k + 1, y);
        }
        CHECK(fmi3Terminate(a));
        fmi3FreeInstance(a);
    }

    if (s.restore) {
        size_t size = 0;
        unsigned char *bytes = read_state_file(s.restore, &size);
        if (!bytes) FAIL("cannot read %s", s.restore);
        fmi3Instance b = fmi3InstantiateCoSimulation("b", s.token, "/tmp/", fmi3False, fmi3False,
            fmi3False, fmi3False, NULL, 0, NULL, logger, NULL);
        if (!b) FAIL("fmi3InstantiateCoSimulation returned NULL");
        CHECK(fmi3SetDebugLogging(b, fmi3True, 1, errors_only));
        /* Deliberately not the saved instance's set-up: the state must carry all of it. */
        CHECK(fmi3EnterInitializationMode(b, fmi3False, 0.0, 0.0, fmi3False, 0.0));
        fmi3Int32 other = s.tyre_model == 1 ? 2 : 1;
        double slow = 5.0;
        CHECK(fmi3SetInt32(b, &vr_tyre, 1, &other, 1));
        CHECK(fmi3SetFloat64(b, &vr_v, 1, &slow, 1));
        CHECK(fmi3ExitInitializationMode(b));
        fmi3FMUState restored = NULL;
        int before = errors_logged;
        fmi3Status status = fmi3DeserializeFMUState(b, bytes, size, &restored);
        free(bytes);
        if (status != fmi3OK) {
            printf("refused deserialize %d %d\n", (int)status, errors_logged - before);
            if (restored) FAIL("a refused state gave a state");
            fmi3FreeInstance(b);
            close_library(lib);
            return 2;
        }
        CHECK(fmi3SetFMUState(b, restored));
        CHECK(fmi3FreeFMUState(b, &restored));
        t = (double)s.k * s.h;
        if (ny) CHECK(fmi3GetFloat64(b, s.vr, ny, y, ny));
        print_state_outputs(&s, "restored", s.k, y);
        for (long k = s.k; k < s.steps; k++) {
            CHECK(fmi3DoStep(b, t, (double)(k + 1) * s.h - t, fmi3True, &event, &terminate, &early, &reached));
            if (event || terminate || early) FAIL("step %ld: event %d terminate %d early %d", k + 1, event, terminate, early);
            t = (double)(k + 1) * s.h;
            if (reached != t) FAIL("lastSuccessfulTime %.17g at %.17g", reached, t);
            if (ny) CHECK(fmi3GetFloat64(b, s.vr, ny, y, ny));
            print_state_outputs(&s, "restored", k + 1, y);
        }
        CHECK(fmi3Terminate(b));
        fmi3FreeInstance(b);
    }
    free(y);
    close_library(lib);
    printf("OK\n");
    return 0;
}
