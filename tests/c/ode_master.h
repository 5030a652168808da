/* What the generic C masters of an FMU with real variables only (ode_master.c: FMI 2.0,
 * ode_master3.c: FMI 3.0) share: the scenario from the command line, every number given
 * as the 16 hex digits of its IEEE-754 bits (no decimal conversion, whose rounding may
 * differ between C runtimes), and one output line per communication point.
 *
 * usage: MASTER LIBRARY TOKEN STEPS STEP [-p VR=BITS]... [-u VR=BITS]... -y VR [-y VR]...
 *   TOKEN    the FMI 2.0 guid or the FMI 3.0 instantiationToken
 *   STEPS    the number of communication steps
 *   STEP     the communication step size, as bits
 *   -p       a parameter (or any tunable start value), set in Initialization Mode
 *   -u       an input, set in Initialization Mode and before every step
 *   -y       an output, recorded at each communication point
 *
 * prints, one item a line:
 *   yVR K BITS       output VR at t = K STEP (K = 0 after initialization .. STEPS), as
 *                    the 16 hex digits of its IEEE-754 bits; the outputs of one point in
 *                    the order of -y
 *   replayed N       the FMU state taken half-way, serialized, deserialized, restored and
 *                    the N last steps replayed: bit-identical to the first run
 *   OK
 * Nothing platform-dependent (pointers, paths, decimal renderings) is printed on stdout. */
#ifndef NGS_TEST_ODE_MASTER_H
#define NGS_TEST_ODE_MASTER_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "master_common.h"

#define ODE_MAX_VARIABLES 64

typedef struct {
    const char *library, *token;
    long steps;
    double h;
    unsigned int param_vr[ODE_MAX_VARIABLES], input_vr[ODE_MAX_VARIABLES], output_vr[ODE_MAX_VARIABLES];
    double param[ODE_MAX_VARIABLES], input[ODE_MAX_VARIABLES];
    size_t n_params, n_inputs, n_outputs;
} scenario;

/* 16 hex digits, most significant first, to the double with those bits. */
static int parse_bits(const char *text, double *x) {
    uint64_t bits = 0;
    if (strlen(text) != 16) return 0;
    for (int i = 0; i < 16; i++) {
        char c = text[i];
        int d = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10
              : c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
        if (d < 0) return 0;
        bits = bits << 4 | (uint64_t)d;
    }
    memcpy(x, &bits, sizeof *x);
    return 1;
}

static int parse_vr(const char *text, unsigned int *vr) {
    char *end = NULL;
    unsigned long v = strtoul(text, &end, 10);
    if (end == text || (*end != '\0' && *end != '=') || v > 0xffffffffUL) return 0;
    *vr = (unsigned int)v;
    return 1;
}

/* VR=BITS */
static int parse_setting(const char *text, unsigned int *vr, double *x) {
    const char *eq = strchr(text, '=');
    return eq && parse_vr(text, vr) && parse_bits(eq + 1, x);
}

static int parse_scenario(int argc, char **argv, scenario *s) {
    memset(s, 0, sizeof *s);
    if (argc < 5) return 0;
    s->library = argv[1];
    s->token = argv[2];
    char *end = NULL;
    s->steps = strtol(argv[3], &end, 10);
    if (*end != '\0' || s->steps < 2 || !parse_bits(argv[4], &s->h) || !(s->h > 0)) return 0;
    for (int i = 5; i < argc; i += 2) {
        if (i + 1 >= argc) return 0;
        const char *flag = argv[i], *value = argv[i + 1];
        if (strcmp(flag, "-p") == 0 && s->n_params < ODE_MAX_VARIABLES) {
            if (!parse_setting(value, &s->param_vr[s->n_params], &s->param[s->n_params])) return 0;
            s->n_params++;
        } else if (strcmp(flag, "-u") == 0 && s->n_inputs < ODE_MAX_VARIABLES) {
            if (!parse_setting(value, &s->input_vr[s->n_inputs], &s->input[s->n_inputs])) return 0;
            s->n_inputs++;
        } else if (strcmp(flag, "-y") == 0 && s->n_outputs < ODE_MAX_VARIABLES) {
            if (strchr(value, '=') || !parse_vr(value, &s->output_vr[s->n_outputs])) return 0;
            s->n_outputs++;
        } else {
            return 0;
        }
    }
    return s->n_outputs > 0;
}

/* The outputs at communication point K, one line each: "yVR K BITS" (print_bits of
 * master_common.h). */
static void print_outputs(const scenario *s, long k, const double *y) {
    for (size_t i = 0; i < s->n_outputs; i++) {
        char label[16];
        snprintf(label, sizeof label, "y%u", s->output_vr[i]);
        print_bits(label, k, y[i]);
    }
}

#endif
