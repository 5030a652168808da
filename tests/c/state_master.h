/* What the FMU-state C masters of the gear (state_master.c: FMI 2.0, state_master3.c:
 * FMI 3.0) share: the command line, the state file, and the output lines. Built like
 * master.c and master3.c, with the system compiler for Linux and with
 * x86_64-w64-mingw32-gcc for Windows (run under Wine), so that a state serialized by one
 * platform's library can be restored by the other's.
 *
 * usage: MASTER LIBRARY TOKEN TYREMODEL SPEED STEPS STEP K SAVE RESTORE NAME=VR...
 *   TOKEN     the FMI 2.0 guid or the FMI 3.0 instantiationToken
 *   SPEED     V in m/s, STEP the communication step in s: each as the 16 hex digits of
 *             its IEEE-754 bits (no decimal conversion, whose rounding may differ
 *             between C runtimes)
 *   STEPS     the number of communication steps, on the grid k STEP
 *   K         the communication point (0 < K < STEPS) at which the state is taken
 *   SAVE      a file, or "-": run STEPS steps uninterrupted with TYREMODEL at SPEED and
 *             write the FMU state taken after step K there, as the raw bytes of
 *             fmi2SerializeFMUstate / fmi3SerializeFMUState
 *   RESTORE   a file, or "-": in a second instance, initialised deliberately
 *             differently (another tyre model, V = 5 m/s), deserialize the state in that
 *             file, restore it and continue from step K to STEPS
 *   NAME=VR   the outputs recorded, by name and value reference
 *
 * prints, one item a line:
 *   run NAME J BITS        output NAME after step J (1..STEPS) of the uninterrupted run,
 *                          as the 16 hex digits of its IEEE-754 bits
 *   saved K SIZE           the state after step K, SIZE bytes, written to SAVE
 *   restored NAME J BITS   output NAME after the restore (J = K) and after each step J
 *                          (K+1..STEPS) of the continued run
 *   refused deserialize STATUS LOGGED   the state in RESTORE was refused: the status, the
 *                          errors logged (the messages on stderr); exit status 2
 *   OK
 * Nothing platform-dependent (pointers, paths, decimal renderings) is printed on stdout. */
#ifndef NGS_TEST_STATE_MASTER_H
#define NGS_TEST_STATE_MASTER_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "master_common.h"

#define STATE_MAX_OUTPUTS 64
#define STATE_MAX_BYTES ((size_t)1 << 28)

typedef struct {
    const char *library, *token, *save, *restore;
    int tyre_model;
    double speed, h;
    long steps, k;
    const char *name[STATE_MAX_OUTPUTS];
    unsigned int vr[STATE_MAX_OUTPUTS];
    size_t n_outputs;
} state_scenario;

/* 16 hex digits, most significant first, to the double with those bits. */
static int state_parse_bits(const char *text, double *x) {
    uint64_t bits = 0;
    if (strlen(text) != 16) return 0;
    for (int i = 0; i < 16; i++) {
        char c = text[i];
        int d = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
        if (d < 0) return 0;
        bits = bits << 4 | (uint64_t)d;
    }
    memcpy(x, &bits, sizeof *x);
    return 1;
}

static int state_parse_long(const char *text, long *v) {
    char *end = NULL;
    *v = strtol(text, &end, 10);
    return end != text && *end == '\0';
}

static int parse_state_scenario(int argc, char **argv, state_scenario *s) {
    long tyre = 0;
    memset(s, 0, sizeof *s);
    if (argc < 11 || argc - 10 > STATE_MAX_OUTPUTS) return 0;
    s->library = argv[1];
    s->token = argv[2];
    if (!state_parse_long(argv[3], &tyre) || !state_parse_bits(argv[4], &s->speed)
        || !state_parse_long(argv[5], &s->steps) || !state_parse_bits(argv[6], &s->h)
        || !state_parse_long(argv[7], &s->k))
        return 0;
    s->tyre_model = (int)tyre;
    if (!(s->h > 0) || s->k <= 0 || s->k >= s->steps) return 0;
    s->save = strcmp(argv[8], "-") == 0 ? NULL : argv[8];
    s->restore = strcmp(argv[9], "-") == 0 ? NULL : argv[9];
    for (int i = 10; i < argc; i++) {
        char *eq = strchr(argv[i], '='), *end = NULL;
        if (!eq || eq == argv[i]) return 0;
        unsigned long vr = strtoul(eq + 1, &end, 10);
        if (end == eq + 1 || *end != '\0' || vr > 0xffffffffUL) return 0;
        *eq = '\0';
        s->name[s->n_outputs] = argv[i];
        s->vr[s->n_outputs] = (unsigned int)vr;
        s->n_outputs++;
    }
    return 1;
}

/* "WHAT NAME J BITS" for each output (print_bits of master_common.h). */
static void print_state_outputs(const state_scenario *s, const char *what, long j, const double *y) {
    for (size_t i = 0; i < s->n_outputs; i++) {
        char label[80];
        snprintf(label, sizeof label, "%s %s", what, s->name[i]);
        print_bits(label, j, y[i]);
    }
}

/* Binary mode: Windows' C runtime would otherwise translate line ends. */
static int write_state_file(const char *path, const void *bytes, size_t size) {
    FILE *f = fopen(path, "wb");
    if (!f) return 0;
    int ok = fwrite(bytes, 1, size, f) == size;
    return fclose(f) == 0 && ok;
}

/* The whole file into a malloc'd buffer; NULL if it cannot be read. */
static unsigned char *read_state_file(const char *path, size_t *size) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 4096, n = 0;
    unsigned char *buf = malloc(cap);
    while (buf) {
        n += fread(buf + n, 1, cap - n, f);
        if (n < cap) break;
        if (cap >= STATE_MAX_BYTES) { free(buf); buf = NULL; break; }
        unsigned char *bigger = realloc(buf, cap * 2);
        if (!bigger) { free(buf); buf = NULL; break; }
        buf = bigger;
        cap *= 2;
    }
    if (buf && ferror(f)) { free(buf); buf = NULL; }
    fclose(f);
    *size = n;
    return buf;
}

#endif
