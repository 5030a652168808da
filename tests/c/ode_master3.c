/* The FMI 3.0 counterpart of tests/c/ode_master.c: the same scenario, calls and output
 * (tests/c/ode_master.h) through the official FMI 3.0 headers shipped with FMPy
 * (fmpy/c-code/fmi3Functions.h), for the FMI 3.0 archive's x86_64-linux and
 * x86_64-windows binaries. TOKEN is the instantiationToken; each step must end at its
 * communication point, without events, early return or a request to terminate.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#include "ode_master.h"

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
    scenario s;
    if (!parse_scenario(argc, argv, &s))
        FAIL("usage: ode_master3 LIBRARY TOKEN STEPS STEP [-p VR=BITS]... [-u VR=BITS]... -y VR [-y VR]...");
    library_t lib = open_library(s.library);
    if (!lib) FAIL("cannot load %s: %s", s.library, library_error());
    RESOLVE(fmi3GetVersion) RESOLVE(fmi3InstantiateCoSimulation) RESOLVE(fmi3FreeInstance)
    RESOLVE(fmi3EnterInitializationMode) RESOLVE(fmi3ExitInitializationMode) RESOLVE(fmi3Terminate)
    RESOLVE(fmi3GetFloat64) RESOLVE(fmi3SetFloat64) RESOLVE(fmi3DoStep) RESOLVE(fmi3GetFMUState)
    RESOLVE(fmi3SetFMUState) RESOLVE(fmi3FreeFMUState) RESOLVE(fmi3SerializedFMUStateSize)
    RESOLVE(fmi3SerializeFMUState) RESOLVE(fmi3DeserializeFMUState)
    if (strcmp(fmi3GetVersion(), fmi3Version) != 0) FAIL("version %s", fmi3GetVersion());

    int before = errors_logged;
    fmi3Instance wrong = fmi3InstantiateCoSimulation("bad", "{not-the-token}", NULL, fmi3False, fmi3False,
        fmi3False, fmi3False, NULL, 0, NULL, logger, NULL);
    if (wrong || errors_logged - before != 1) FAIL("a wrong token must give NULL and one logged error");
    fmi3Instance c = fmi3InstantiateCoSimulation("master", s.token, "/tmp/", fmi3False, fmi3False,
        fmi3False, fmi3False, NULL, 0, NULL, logger, NULL);
    if (!c) FAIL("fmi3InstantiateCoSimulation returned NULL");
    double stop = (double)s.steps * s.h;
    CHECK(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3True, stop));
    if (s.n_params) CHECK(fmi3SetFloat64(c, s.param_vr, s.n_params, s.param, s.n_params));
    if (s.n_inputs) CHECK(fmi3SetFloat64(c, s.input_vr, s.n_inputs, s.input, s.n_inputs));
    CHECK(fmi3ExitInitializationMode(c));

    size_t ny = s.n_outputs;
    double *trajectory = calloc((size_t)(s.steps + 1) * ny, sizeof *trajectory);
    double *y = calloc(ny, sizeof *y);
    if (!trajectory || !y) FAIL("out of memory");
    CHECK(fmi3GetFloat64(c, s.output_vr, ny, trajectory, ny));
    print_outputs(&s, 0, trajectory);
    long half = s.steps / 2;
    fmi3FMUState state = NULL;
    fmi3Boolean event, terminate, early;
    fmi3Float64 reached;
    double t = 0.0;
    for (long k = 0; k < s.steps; k++) {
        if (k == half) CHECK(fmi3GetFMUState(c, &state));
        if (s.n_inputs) CHECK(fmi3SetFloat64(c, s.input_vr, s.n_inputs, s.input, s.n_inputs));
        /* The grid as FMPy makes it: points k h, steps their differences. */
        CHECK(fmi3DoStep(c, t, (double)(k + 1) * s.h - t, fmi3True, &event, &terminate, &early, &reached));
        t = (double)(k + 1) * s.h;
        if (event || terminate || early) FAIL("step %ld: event %d terminate %d early %d", k + 1, event, terminate, early);
        if (reached != t) FAIL("step %ld: lastSuccessfulTime is not the communication point", k + 1);
        double *row = trajectory + (size_t)(k + 1) * ny;
        CHECK(fmi3GetFloat64(c, s.output_vr, ny, row, ny));
        print_outputs(&s, k + 1, row);
    }

    size_t size = 0;
    CHECK(fmi3SerializedFMUStateSize(c, state, &size));
    fmi3Byte *buf = malloc(size);
    if (!buf) FAIL("out of memory");
    CHECK(fmi3SerializeFMUState(c, state, buf, size));
    fmi3FMUState restored = NULL;
    CHECK(fmi3DeserializeFMUState(c, buf, size, &restored));
    CHECK(fmi3SetFMUState(c, restored));
    t = (double)half * s.h;
    for (long k = half; k < s.steps; k++) {
        if (s.n_inputs) CHECK(fmi3SetFloat64(c, s.input_vr, s.n_inputs, s.input, s.n_inputs));
        CHECK(fmi3DoStep(c, t, (double)(k + 1) * s.h - t, fmi3True, &event, &terminate, &early, &reached));
        t = (double)(k + 1) * s.h;
        CHECK(fmi3GetFloat64(c, s.output_vr, ny, y, ny));
        if (memcmp(y, trajectory + (size_t)(k + 1) * ny, ny * sizeof *y) != 0) FAIL("replay differs at step %ld", k + 1);
    }
    printf("replayed %ld\n", s.steps - half);
    CHECK(fmi3FreeFMUState(c, &state));
    CHECK(fmi3FreeFMUState(c, &restored));
    free(buf);
    free(y);
    free(trajectory);
    CHECK(fmi3Terminate(c));
    fmi3FreeInstance(c);
    close_library(lib);
    if (errors_logged != 1) FAIL("%d errors logged (only the wrong token's expected)", errors_logged);
    printf("OK\n");
    return 0;
}
