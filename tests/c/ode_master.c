/* A generic FMI 2.0 Co-Simulation master in C for an FMU whose variables of interest are
 * reals (the example aircraft, crates/aircraft-fmu), compiled at test time against the
 * official headers shipped with FMPy (fmpy/c-code): with the system compiler for Linux
 * (dlopen) and with x86_64-w64-mingw32-gcc for Windows (LoadLibrary, run under Wine), so
 * that the two platforms' binaries are driven by identical calls and their outputs can be
 * compared line by line. tests/c/master.c is the gear's, with its value references.
 *
 * usage and output: tests/c/ode_master.h (the scenario and its numbers as IEEE-754 bits).
 * The run: instantiate (a wrong guid must be refused), set the parameters and inputs in
 * Initialization Mode, then STEPS steps on the grid k STEP, the inputs set before each,
 * the outputs read after each; the FMU state taken at step STEPS/2, serialized,
 * deserialized and restored, and the second half replayed, which must give the same bits.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#include "ode_master.h"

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
    scenario s;
    if (!parse_scenario(argc, argv, &s))
        FAIL("usage: ode_master LIBRARY GUID STEPS STEP [-p VR=BITS]... [-u VR=BITS]... -y VR [-y VR]...");
    library_t lib = open_library(s.library);
    if (!lib) FAIL("cannot load %s: %s", s.library, library_error());
    RESOLVE(fmi2GetVersion) RESOLVE(fmi2GetTypesPlatform) RESOLVE(fmi2Instantiate)
    RESOLVE(fmi2FreeInstance) RESOLVE(fmi2SetupExperiment) RESOLVE(fmi2EnterInitializationMode)
    RESOLVE(fmi2ExitInitializationMode) RESOLVE(fmi2Terminate) RESOLVE(fmi2GetReal)
    RESOLVE(fmi2SetReal) RESOLVE(fmi2DoStep) RESOLVE(fmi2GetFMUstate) RESOLVE(fmi2SetFMUstate)
    RESOLVE(fmi2FreeFMUstate) RESOLVE(fmi2SerializedFMUstateSize) RESOLVE(fmi2SerializeFMUstate)
    RESOLVE(fmi2DeSerializeFMUstate)
    if (strcmp(fmi2GetVersion(), fmi2Version) != 0) FAIL("version %s", fmi2GetVersion());
    if (strcmp(fmi2GetTypesPlatform(), fmi2TypesPlatform) != 0) FAIL("types platform %s", fmi2GetTypesPlatform());

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    int before = errors_logged;
    fmi2Component wrong = fmi2Instantiate("bad", fmi2CoSimulation, "{not-the-guid}", NULL, &cb, fmi2False, fmi2False);
    if (wrong || errors_logged - before != 1) FAIL("a wrong guid must give NULL and one logged error");
    fmi2Component c = fmi2Instantiate("master", fmi2CoSimulation, s.token, "file:///tmp", &cb, fmi2False, fmi2False);
    if (!c) FAIL("fmi2Instantiate returned NULL");
    double stop = (double)s.steps * s.h;
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, stop));
    CHECK(fmi2EnterInitializationMode(c));
    if (s.n_params) CHECK(fmi2SetReal(c, s.param_vr, s.n_params, s.param));
    if (s.n_inputs) CHECK(fmi2SetReal(c, s.input_vr, s.n_inputs, s.input));
    CHECK(fmi2ExitInitializationMode(c));

    size_t ny = s.n_outputs;
    double *trajectory = calloc((size_t)(s.steps + 1) * ny, sizeof *trajectory);
    double *y = calloc(ny, sizeof *y);
    if (!trajectory || !y) FAIL("out of memory");
    CHECK(fmi2GetReal(c, s.output_vr, ny, trajectory));
    print_outputs(&s, 0, trajectory);
    long half = s.steps / 2;
    fmi2FMUstate state = NULL;
    double t = 0.0;
    for (long k = 0; k < s.steps; k++) {
        if (k == half) CHECK(fmi2GetFMUstate(c, &state));
        if (s.n_inputs) CHECK(fmi2SetReal(c, s.input_vr, s.n_inputs, s.input));
        /* The grid as FMPy makes it: points k h, steps their differences. */
        CHECK(fmi2DoStep(c, t, (double)(k + 1) * s.h - t, fmi2True));
        t = (double)(k + 1) * s.h;
        double *row = trajectory + (size_t)(k + 1) * ny;
        CHECK(fmi2GetReal(c, s.output_vr, ny, row));
        print_outputs(&s, k + 1, row);
    }

    size_t size = 0;
    CHECK(fmi2SerializedFMUstateSize(c, state, &size));
    fmi2Byte *buf = malloc(size);
    if (!buf) FAIL("out of memory");
    CHECK(fmi2SerializeFMUstate(c, state, buf, size));
    fmi2FMUstate restored = NULL;
    CHECK(fmi2DeSerializeFMUstate(c, buf, size, &restored));
    CHECK(fmi2SetFMUstate(c, restored));
    t = (double)half * s.h;
    for (long k = half; k < s.steps; k++) {
        if (s.n_inputs) CHECK(fmi2SetReal(c, s.input_vr, s.n_inputs, s.input));
        CHECK(fmi2DoStep(c, t, (double)(k + 1) * s.h - t, fmi2True));
        t = (double)(k + 1) * s.h;
        CHECK(fmi2GetReal(c, s.output_vr, ny, y));
        if (memcmp(y, trajectory + (size_t)(k + 1) * ny, ny * sizeof *y) != 0) FAIL("replay differs at step %ld", k + 1);
    }
    printf("replayed %ld\n", s.steps - half);
    CHECK(fmi2FreeFMUstate(c, &state));
    CHECK(fmi2FreeFMUstate(c, &restored));
    free(buf);
    free(y);
    free(trajectory);
    CHECK(fmi2Terminate(c));
    fmi2FreeInstance(c);
    close_library(lib);
    if (errors_logged != 1) FAIL("%d errors logged (only the wrong guid's expected)", errors_logged);
    printf("OK\n");
    return 0;
}
