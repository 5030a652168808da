/* Loading a shared library and finding its functions: dlopen on Linux, LoadLibrary on
 * Windows (x86_64-w64-mingw32-gcc, run under Wine). Shared by the FMI 2.0 and FMI 3.0
 * C masters (master.c, master3.c). */
#ifndef NGS_TEST_LIBRARY_H
#define NGS_TEST_LIBRARY_H

#include <stdio.h>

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

#endif
