/* A minimal FMI 3.0 Co-Simulation master in C, compiled at test time against the
 * official FMI 3.0 headers shipped with FMPy (fmpy/c-code/fmi3Functions.h), driving the
 * library through dlopen (Linux) or LoadLibrary (Windows: x86_64-w64-mingw32-gcc, run
 * under Wine), as tests/c/master.c does for FMI 2.0 with the same calls, so that the two
 * standards' and the two platforms' outputs can be compared line by line.
 *
 * usage: master3 LIBRARY TOKEN TYREMODEL SPEED DURATION STEP [TOLERANCE]
 *
 * It resolves every one of the 75 functions of fmi3Functions.h through the official
 * typedefs, refuses a wrong instantiationToken, runs one co-simulation of DURATION s in
 * steps of STEP s with the given tyre model at SPEED m/s (TOLERANCE, if given, through
 * fmi3EnterInitializationMode), takes the FMU state half-way, serializes, deserializes
 * and restores it and replays from there (bit-identical), and sends bad inputs (NULL
 * arrays, NaN, an unknown value reference, nValues that does not match, a corrupted
 * state, a function of an interface type the FMU does not provide); then runs DURATION s as
 * one step in two further instances, one at the default work ceiling and one, allowed to
 * return early, at a ceiling of 5000 evaluations, stepping on from each early return.
 *
 * prints, one item a line (the format of tests/c/master.c):
 *   symbols 75
 *   psi K BITS            psi after step K, as the 16 hex digits of its IEEE-754 bits
 *   instantiated WHAT NULL LOGGED   a refused instantiation (wrong token, Model Exchange)
 *   refused WHAT STATUS LOGGED
 *   replayed N
 *   early_returns N       (the last psi equal in both)
 *   other_messages N
 *   psi_final %.17g, amplitude %.17g, OK
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#include "master_common.h"

static int errors_logged = 0, others_logged = 0;

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message) {
    (void)env;
    if (status >= fmi3Error) errors_logged++; else others_logged++;
    fprintf(stderr, "%d %s: %s\n", (int)status, category ? category : "?", message ? message : "?");
}

static int refused(const char *what, fmi3Status status, int logged_before) {
    int logged = errors_logged - logged_before;
    printf("refused %s %d %d\n", what, (int)status, logged);
    return status == fmi3Error && logged >= 1;
}

#define CHECK(call) do { fmi3Status s_ = (call); if (s_ != fmi3OK) FAIL("%s returned %d", #call, (int)s_); } while (0)
#define REFUSE(what, call) do { int before_ = errors_logged; \
    if (!refused(what, (call), before_)) FAIL("%s was not refused with fmi3Error and a message", what); } while (0)

#define RESOLVE(name) \
    name##TYPE *name = (name##TYPE *)find_symbol(lib, #name); \
    if (name) found++; else fprintf(stderr, "missing symbol %s\n", #name);

int main(int argc, char **argv) {
    if (argc != 7 && argc != 8) FAIL("usage: master3 LIBRARY TOKEN TYREMODEL SPEED DURATION STEP [TOLERANCE]");
    const char *path = argv[1], *token = argv[2];
    fmi3Int32 tyre_model = atoi(argv[3]);
    double speed = atof(argv[4]), duration = atof(argv[5]), h = atof(argv[6]);
    fmi3Boolean tolerance_defined = argc == 8;
    double tolerance = argc == 8 ? atof(argv[7]) : 0.0;
    library_t lib = open_library(path);
    if (!lib) FAIL("cannot load %s: %s", path, library_error());
    int found = 0;
    RESOLVE(fmi3GetVersion) RESOLVE(fmi3SetDebugLogging) RESOLVE(fmi3InstantiateModelExchange)
    RESOLVE(fmi3InstantiateCoSimulation) RESOLVE(fmi3InstantiateScheduledExecution)
    RESOLVE(fmi3FreeInstance) RESOLVE(fmi3EnterInitializationMode)
    RESOLVE(fmi3ExitInitializationMode) RESOLVE(fmi3EnterEventMode) RESOLVE(fmi3Terminate)
    RESOLVE(fmi3Reset) RESOLVE(fmi3GetFloat32) RESOLVE(fmi3GetFloat64) RESOLVE(fmi3GetInt8)
    RESOLVE(fmi3GetUInt8) RESOLVE(fmi3GetInt16) RESOLVE(fmi3GetUInt16) RESOLVE(fmi3GetInt32)
    RESOLVE(fmi3GetUInt32) RESOLVE(fmi3GetInt64) RESOLVE(fmi3GetUInt64) RESOLVE(fmi3GetBoolean)
    RESOLVE(fmi3GetString) RESOLVE(fmi3GetBinary) RESOLVE(fmi3GetClock) RESOLVE(fmi3SetFloat32)
    RESOLVE(fmi3SetFloat64) RESOLVE(fmi3SetInt8) RESOLVE(fmi3SetUInt8) RESOLVE(fmi3SetInt16)
    RESOLVE(fmi3SetUInt16) RESOLVE(fmi3SetInt32) RESOLVE(fmi3SetUInt32) RESOLVE(fmi3SetInt64)
    RESOLVE(fmi3SetUInt64) RESOLVE(fmi3SetBoolean) RESOLVE(fmi3SetString)
    RESOLVE(fmi3SetBinary) RESOLVE(fmi3SetClock) RESOLVE(fmi3GetNumberOfVariableDependencies)
    RESOLVE(fmi3GetVariableDependencies) RESOLVE(fmi3GetFMUState) RESOLVE(fmi3SetFMUState)
    RESOLVE(fmi3FreeFMUState) RESOLVE(fmi3SerializedFMUStateSize)
    RESOLVE(fmi3SerializeFMUState) RESOLVE(fmi3DeserializeFMUState)
    RESOLVE(fmi3GetDirectionalDerivative) RESOLVE(fmi3GetAdjointDerivative)
    RESOLVE(fmi3EnterConfigurationMode) RESOLVE(fmi3ExitConfigurationMode)
    RESOLVE(fmi3GetIntervalDecimal) RESOLVE(fmi3GetIntervalFraction)
    RESOLVE(fmi3GetShiftDecimal) RESOLVE(fmi3GetShiftFraction) RESOLVE(fmi3SetIntervalDecimal)
    RESOLVE(fmi3SetIntervalFraction) RESOLVE(fmi3SetShiftDecimal) RESOLVE(fmi3SetShiftFraction)
    RESOLVE(fmi3EvaluateDiscreteStates) RESOLVE(fmi3UpdateDiscreteStates)
    RESOLVE(fmi3EnterContinuousTimeMode) RESOLVE(fmi3CompletedIntegratorStep)
    RESOLVE(fmi3SetTime) RESOLVE(fmi3SetContinuousStates)
    RESOLVE(fmi3GetContinuousStateDerivatives) RESOLVE(fmi3GetEventIndicators)
    RESOLVE(fmi3GetContinuousStates) RESOLVE(fmi3GetNominalsOfContinuousStates)
    RESOLVE(fmi3GetNumberOfEventIndicators) RESOLVE(fmi3GetNumberOfContinuousStates)
    RESOLVE(fmi3EnterStepMode) RESOLVE(fmi3GetOutputDerivatives) RESOLVE(fmi3DoStep)
    RESOLVE(fmi3ActivateModelPartition)
    printf("symbols %d\n", found);
    if (found != 75) FAIL("only %d of 75 symbols", found);
    if (strcmp(fmi3GetVersion(), fmi3Version) != 0) FAIL("version %s", fmi3GetVersion());

    int before = errors_logged;
    fmi3Instance wrong = fmi3InstantiateCoSimulation("bad", "{not-the-token}", NULL, fmi3False, fmi3False,
        fmi3False, fmi3False, NULL, 0, NULL, logger, NULL);
    printf("instantiated wrong-token %s %d\n", wrong ? "instance" : "NULL", errors_logged - before);
    if (wrong || errors_logged - before != 1) FAIL("a wrong token must give NULL and one logged error");
    before = errors_logged;
    fmi3Instance me = fmi3InstantiateModelExchange("me", token, NULL, fmi3False, fmi3False, NULL, logger);
    printf("instantiated model-exchange %s %d\n", me ? "instance" : "NULL", errors_logged - before);
    if (me) FAIL("Model Exchange is not provided");
    fmi3Instance c = fmi3InstantiateCoSimulation("master", token, "/tmp/", fmi3False, fmi3False,
        fmi3False, fmi3False, NULL, 0, NULL, logger, NULL);
    if (!c) FAIL("fmi3InstantiateCoSimulation returned NULL");
    /* Errors only: loggingOn = fmi3False logs nothing; switch one category on. */
    fmi3String errors_only[] = {"logStatusError"};
    CHECK(fmi3SetDebugLogging(c, fmi3True, 1, errors_only));
    const fmi3ValueReference vr_v = 0, vr_psi = 2, vr_tyre = 100, vr_unknown = 4242;
    CHECK(fmi3EnterInitializationMode(c, tolerance_defined, tolerance, 0.0, fmi3True, duration));
    fmi3Int32 tyre = 0;
    CHECK(fmi3GetInt32(c, &vr_tyre, 1, &tyre, 1));
    if (tyre != 1) FAIL("tyreModel start %d", tyre);
    CHECK(fmi3SetInt32(c, &vr_tyre, 1, &tyre_model, 1));
    CHECK(fmi3SetFloat64(c, &vr_v, 1, &speed, 1));
    CHECK(fmi3ExitInitializationMode(c));

    double x = 0.0, nan = NAN;
    REFUSE("unknown-value-reference", fmi3GetFloat64(c, &vr_unknown, 1, &x, 1));
    REFUSE("null-value-array", fmi3GetFloat64(c, &vr_psi, 1, NULL, 1));
    REFUSE("null-reference-array", fmi3SetFloat64(c, NULL, 1, &speed, 1));
    REFUSE("nan-speed", fmi3SetFloat64(c, &vr_v, 1, &nan, 1));
    REFUSE("n-values", fmi3GetFloat64(c, &vr_psi, 1, &x, 2));
    REFUSE("event-mode", fmi3EnterEventMode(c));

    long n = lround(duration / h), half = n / 2;
    double t = 0.0, psi = 0.0, lo = INFINITY, hi = -INFINITY;
    fmi3FMUState state = NULL;
    double *trajectory = calloc((size_t)n, sizeof *trajectory);
    if (!trajectory) FAIL("out of memory");
    fmi3Boolean event, terminate, early;
    fmi3Float64 reached;
    for (long k = 0; k < n; k++) {
        if (k == half) CHECK(fmi3GetFMUState(c, &state));
        /* The grid as FMPy makes it: points k*h, steps their differences. */
        CHECK(fmi3DoStep(c, t, (k + 1) * h - t, fmi3True, &event, &terminate, &early, &reached));
        if (event || terminate || early) FAIL("step %ld: event %d terminate %d early %d", k + 1, event, terminate, early);
        t = (k + 1) * h;
        if (reached != t) FAIL("lastSuccessfulTime %.17g at %.17g", reached, t);
        CHECK(fmi3GetFloat64(c, &vr_psi, 1, &psi, 1));
        trajectory[k] = psi;
        print_bits("psi", k + 1, psi);
        if (t > duration / 2) { if (psi < lo) lo = psi; if (psi > hi) hi = psi; }
    }
    double psi_final = psi;
    size_t size = 0;
    CHECK(fmi3SerializedFMUStateSize(c, state, &size));
    fmi3Byte *buf = malloc(size);
    if (!buf) FAIL("out of memory");
    CHECK(fmi3SerializeFMUState(c, state, buf, size));
    fmi3FMUState restored = NULL;
    CHECK(fmi3DeserializeFMUState(c, buf, size, &restored));
    CHECK(fmi3SetFMUState(c, restored));
    t = half * h;
    for (long k = half; k < n; k++) {
        CHECK(fmi3DoStep(c, t, (k + 1) * h - t, fmi3True, &event, &terminate, &early, &reached));
        t = (k + 1) * h;
        CHECK(fmi3GetFloat64(c, &vr_psi, 1, &psi, 1));
        if (memcmp(&psi, &trajectory[k], sizeof psi) != 0) FAIL("replay differs at step %ld", k + 1);
    }
    printf("replayed %ld\n", n - half);
    buf[size / 2] ^= 0x20;
    fmi3FMUState bad = NULL;
    REFUSE("corrupted-state", fmi3DeserializeFMUState(c, buf, size, &bad));
    if (bad != NULL) FAIL("a corrupted state gave a state");
    CHECK(fmi3FreeFMUState(c, &state));
    CHECK(fmi3FreeFMUState(c, &restored));
    free(buf);
    free(trajectory);
    CHECK(fmi3Terminate(c));
    fmi3FreeInstance(c);

    /* The per-call work ceiling (maxEvaluationsPerStep): instantiated with
     * earlyReturnAllowed, one step of DURATION s at a ceiling of 5000 evaluations returns
     * early, fmi3OK, at lastSuccessfulTime, and stepping on from there ends where one
     * uninterrupted step to the same end does, to the bit. (The pieces run first: the
     * end a step from t by DURATION - t reaches is DURATION within a rounding unit.) */
    const fmi3ValueReference vr_ceiling = 126;
    double psi_whole = 0.0, psi_pieces = 0.0, end = duration;
    long early_returns = 0;
    for (int whole = 0; whole < 2; whole++) {
        int pieces = !whole;
        fmi3Instance u = fmi3InstantiateCoSimulation("ceiling", token, "/tmp/", fmi3False, fmi3False,
            fmi3False, pieces ? fmi3True : fmi3False, NULL, 0, NULL, logger, NULL);
        if (!u) FAIL("fmi3InstantiateCoSimulation returned NULL");
        double ceiling = pieces ? 5e3 : 4e7;
        CHECK(fmi3EnterInitializationMode(u, tolerance_defined, tolerance, 0.0, fmi3False, 0.0));
        CHECK(fmi3SetInt32(u, &vr_tyre, 1, &tyre_model, 1));
        CHECK(fmi3SetFloat64(u, &vr_v, 1, &speed, 1));
        CHECK(fmi3SetFloat64(u, &vr_ceiling, 1, &ceiling, 1));
        CHECK(fmi3ExitInitializationMode(u));
        double at = 0.0, target = pieces ? duration : end;
        for (;;) {
            CHECK(fmi3DoStep(u, at, target - at, fmi3True, &event, &terminate, &early, &reached));
            if (event || terminate) FAIL("ceiling step: event %d terminate %d", event, terminate);
            if (!early) {
                if (fabs(reached - target) > 1e-12 * target)
                    FAIL("lastSuccessfulTime %.17g at the end %.17g", reached, target);
                if (pieces) end = reached;
                break;
            }
            if (!pieces) FAIL("an early return without earlyReturnAllowed");
            if (!(reached > at && reached < duration)) FAIL("early return at %.17g from %.17g", reached, at);
            at = reached;
            early_returns++;
        }
        CHECK(fmi3GetFloat64(u, &vr_psi, 1, pieces ? &psi_pieces : &psi_whole, 1));
        CHECK(fmi3Terminate(u));
        fmi3FreeInstance(u);
    }
    printf("early_returns %ld\n", early_returns);
    if (memcmp(&psi_whole, &psi_pieces, sizeof psi_whole) != 0)
        FAIL("after %ld early returns psi %.17g, uninterrupted %.17g", early_returns, psi_pieces, psi_whole);
    close_library(lib);
    printf("other_messages %d\n", others_logged);
    printf("psi_final %.17g\namplitude %.17g\nOK\n", psi_final, 0.5 * (hi - lo));
    return 0;
}
