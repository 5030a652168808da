/* A minimal FMI 2.0 Co-Simulation master in C, compiled at test time against the
 * official headers shipped with FMPy (fmpy/c-code). The same source is built twice:
 * with the system compiler for Linux (dlopen) and with x86_64-w64-mingw32-gcc for
 * Windows (LoadLibrary, run under Wine), so that the two platforms' binaries are driven
 * by identical calls and their outputs can be compared line by line.
 *
 * usage: master LIBRARY GUID TYREMODEL SPEED DURATION STEP [TOLERANCE]
 *
 * It resolves every one of the 34 functions through the official typedefs, refuses a
 * wrong GUID, runs one co-simulation of DURATION s in steps of STEP s with the given
 * tyre model at SPEED m/s (TOLERANCE, if given, through fmi2SetupExperiment), takes the FMU state half-way, serializes, deserializes and
 * restores it and replays from there (bit-identical), and sends bad inputs (NULL
 * arrays, NaN, an unknown value reference, a corrupted state).
 *
 * prints, one item a line:
 *   symbols 34
 *   psi K BITS            psi after step K, as the 16 hex digits of its IEEE-754 bits
 *   refused WHAT STATUS LOGGED   a bad input: the status it got, the errors it logged
 *   other_messages N      messages of other categories than logStatusError (0: only
 *                         errors were asked for)
 *   psi_final %.17g, amplitude %.17g, OK
 * Platform-dependent text (pointers, paths) is never printed on stdout.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#include "master_common.h"

static int errors_logged = 0, others_logged = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list ap;
    (void)env;
    if (status >= fmi2Error) errors_logged++; else others_logged++;
    fprintf(stderr, "[%s] %d %s: ", name ? name : "?", (int)status, category ? category : "?");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

/* A call that must be refused: fmi2Error and at least one logged error. */
static int refused(const char *what, fmi2Status status, int logged_before) {
    int logged = errors_logged - logged_before;
    printf("refused %s %d %d\n", what, (int)status, logged);
    return status == fmi2Error && logged >= 1;
}

#define CHECK(call) do { fmi2Status s_ = (call); if (s_ != fmi2OK) FAIL("%s returned %d", #call, (int)s_); } while (0)
#define REFUSE(what, call) do { int before_ = errors_logged; \
    if (!refused(what, (call), before_)) FAIL("%s was not refused with fmi2Error and a message", what); } while (0)

#define RESOLVE(name) \
    name##TYPE *name = (name##TYPE *)find_symbol(lib, #name); \
    if (name) found++; else fprintf(stderr, "missing symbol %s\n", #name);

int main(int argc, char **argv) {
    if (argc != 7 && argc != 8) FAIL("usage: master LIBRARY GUID TYREMODEL SPEED DURATION STEP [TOLERANCE]");
    const char *path = argv[1], *guid = argv[2];
    fmi2Integer tyre_model = atoi(argv[3]);
    double speed = atof(argv[4]), duration = atof(argv[5]), h = atof(argv[6]);
    fmi2Boolean tolerance_defined = argc == 8 ? fmi2True : fmi2False;
    double tolerance = argc == 8 ? atof(argv[7]) : 0.0;
    library_t lib = open_library(path);
    if (!lib) FAIL("cannot load %s: %s", path, library_error());
    int found = 0;
    RESOLVE(fmi2GetTypesPlatform) RESOLVE(fmi2GetVersion) RESOLVE(fmi2SetDebugLogging)
    RESOLVE(fmi2Instantiate) RESOLVE(fmi2FreeInstance) RESOLVE(fmi2SetupExperiment)
    RESOLVE(fmi2EnterInitializationMode) RESOLVE(fmi2ExitInitializationMode)
    RESOLVE(fmi2Terminate) RESOLVE(fmi2Reset) RESOLVE(fmi2GetReal) RESOLVE(fmi2GetInteger)
    RESOLVE(fmi2GetBoolean) RESOLVE(fmi2GetString) RESOLVE(fmi2SetReal) RESOLVE(fmi2SetInteger)
    RESOLVE(fmi2SetBoolean) RESOLVE(fmi2SetString) RESOLVE(fmi2GetFMUstate)
    RESOLVE(fmi2SetFMUstate) RESOLVE(fmi2FreeFMUstate) RESOLVE(fmi2SerializedFMUstateSize)
    RESOLVE(fmi2SerializeFMUstate) RESOLVE(fmi2DeSerializeFMUstate)
    RESOLVE(fmi2GetDirectionalDerivative) RESOLVE(fmi2SetRealInputDerivatives)
    RESOLVE(fmi2GetRealOutputDerivatives) RESOLVE(fmi2DoStep) RESOLVE(fmi2CancelStep)
    RESOLVE(fmi2GetStatus) RESOLVE(fmi2GetRealStatus) RESOLVE(fmi2GetIntegerStatus)
    RESOLVE(fmi2GetBooleanStatus) RESOLVE(fmi2GetStringStatus)
    printf("symbols %d\n", found);
    if (found != 34) FAIL("only %d of 34 symbols", found);
    if (strcmp(fmi2GetTypesPlatform(), fmi2TypesPlatform) != 0) FAIL("types platform %s", fmi2GetTypesPlatform());
    if (strcmp(fmi2GetVersion(), fmi2Version) != 0) FAIL("version %s", fmi2GetVersion());

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    int before = errors_logged;
    fmi2Component wrong = fmi2Instantiate("bad", fmi2CoSimulation, "{not-the-guid}", NULL, &cb, fmi2False, fmi2False);
    printf("refused wrong-guid %s %d\n", wrong ? "instance" : "NULL", errors_logged - before);
    if (wrong || errors_logged - before != 1) FAIL("a wrong GUID must give NULL and one logged error");
    fmi2Component c = fmi2Instantiate("master", fmi2CoSimulation, guid, "file:///tmp", &cb, fmi2False, fmi2False);
    if (!c) FAIL("fmi2Instantiate returned NULL");
    /* Errors only: loggingOn = fmi2False logs nothing, and a named category restricts. */
    fmi2String errors_only[] = {"logStatusError"};
    CHECK(fmi2SetDebugLogging(c, fmi2True, 1, errors_only));
    const fmi2ValueReference vr_v = 0, vr_psi = 2, vr_tyre = 100, vr_unknown = 4242;
    CHECK(fmi2SetupExperiment(c, tolerance_defined, tolerance, 0.0, fmi2True, duration));
    CHECK(fmi2EnterInitializationMode(c));
    fmi2Integer tyre = 0;
    CHECK(fmi2GetInteger(c, &vr_tyre, 1, &tyre));
    if (tyre != 1) FAIL("tyreModel start %d", tyre);
    CHECK(fmi2SetInteger(c, &vr_tyre, 1, &tyre_model));
    CHECK(fmi2SetReal(c, &vr_v, 1, &speed));
    CHECK(fmi2ExitInitializationMode(c));

    double x = 0.0, nan = NAN;
    REFUSE("unknown-value-reference", fmi2GetReal(c, &vr_unknown, 1, &x));
    REFUSE("null-value-array", fmi2GetReal(c, &vr_psi, 1, NULL));
    REFUSE("null-reference-array", fmi2SetReal(c, NULL, 1, &speed));
    REFUSE("nan-speed", fmi2SetReal(c, &vr_v, 1, &nan));

    long n = lround(duration / h), half = n / 2;
    double t = 0.0, psi = 0.0, lo = INFINITY, hi = -INFINITY;
    fmi2FMUstate state = NULL;
    double *trajectory = calloc((size_t)n, sizeof *trajectory);
    if (!trajectory) FAIL("out of memory");
    for (long k = 0; k < n; k++) {
        if (k == half) CHECK(fmi2GetFMUstate(c, &state));
        /* The grid as FMPy makes it: points k*h, steps their differences. */
        CHECK(fmi2DoStep(c, t, (k + 1) * h - t, fmi2True));
        t = (k + 1) * h;
        CHECK(fmi2GetReal(c, &vr_psi, 1, &psi));
        trajectory[k] = psi;
        print_bits("psi", k + 1, psi);
        if (t > duration / 2) { if (psi < lo) lo = psi; if (psi > hi) hi = psi; }
    }
    double psi_final = psi;
    /* Serialize the mid-run state, restore it and replay the second half: bit-identical. */
    size_t size = 0;
    CHECK(fmi2SerializedFMUstateSize(c, state, &size));
    fmi2Byte *buf = malloc(size);
    if (!buf) FAIL("out of memory");
    CHECK(fmi2SerializeFMUstate(c, state, buf, size));
    fmi2FMUstate restored = NULL;
    CHECK(fmi2DeSerializeFMUstate(c, buf, size, &restored));
    CHECK(fmi2SetFMUstate(c, restored));
    t = half * h;
    for (long k = half; k < n; k++) {
        CHECK(fmi2DoStep(c, t, (k + 1) * h - t, fmi2True));
        t = (k + 1) * h;
        CHECK(fmi2GetReal(c, &vr_psi, 1, &psi));
        if (memcmp(&psi, &trajectory[k], sizeof psi) != 0) FAIL("replay differs at step %ld", k + 1);
    }
    printf("replayed %ld\n", n - half);
    buf[size / 2] ^= 0x20;
    fmi2FMUstate bad = NULL;
    REFUSE("corrupted-state", fmi2DeSerializeFMUstate(c, buf, size, &bad));
    if (bad != NULL) FAIL("a corrupted state gave a state");
    CHECK(fmi2FreeFMUstate(c, &state));
    CHECK(fmi2FreeFMUstate(c, &restored));
    free(buf);
    free(trajectory);
    fmi2Real last = -1;
    CHECK(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &last));
    CHECK(fmi2Terminate(c));
    fmi2FreeInstance(c);
    close_library(lib);
    printf("other_messages %d\n", others_logged);
    printf("psi_final %.17g\namplitude %.17g\nOK\n", psi_final, 0.5 * (hi - lo));
    return 0;
}
