/* What the FMI 2.0 and FMI 3.0 C masters (master.c, master3.c) share: loading a shared
 * library and finding its functions (dlopen on Linux, LoadLibrary on Windows:
 * x86_64-w64-mingw32-gcc, run under Wine), printing a double's bits, and failing. */
#ifndef NGS_TEST_MASTER_COMMON_H
#define NGS_TEST_MASTER_COMMON_H

#include <stdint.h>
#include <stdio.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library_t;
static library_t open_library(const char *path) { return LoadLibraryA(path); }
static void *find_symbol(library_t lib, const char *name) { return (void *)GetProcAddress(lib, name); }
static void close_library(library_t lib) { FreeLibrary(lib); }
static const char *library_error(void) {
    static char text[32];
    snprintf(text, sizeof text, "Windows error %lu", (unsigned long)GetLastError());
    return text;
}
#else
#include <dlfcn.h>
typedef void *library_t;
static library_t open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *find_symbol(library_t lib, const char *name) { return dlsym(lib, name); }
static void close_library(library_t lib) { dlclose(lib); }
static const char *library_error(void) { return dlerror(); }
#endif

/* printf's %a and %llx differ between C runtimes; the bits are printed by hand. */
static void print_bits(const char *label, long k, double x) {
    uint64_t bits;
    char hex[17];
    memcpy(&bits, &x, sizeof bits);
    for (int i = 15; i >= 0; i--, bits >>= 4) hex[i] = "0123456789abcdef"[bits & 15];
    hex[16] = '\0';
    printf("%s %ld %s\n", label, k, hex);
}

#define FAIL(...) do { fprintf(stderr, __VA_ARGS__); fputc('\n', stderr); return 1; } while (0)

#endif
