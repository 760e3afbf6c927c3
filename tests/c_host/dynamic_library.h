/* Loading a shared library and its functions, for the tests' C hosts (host.c, init_params_host.c,
 * misuse.c, misuse3.c, libcosim_host.c, ecos_host.c, closed_loop.c, signal_source_host.c). open_library and
 * symbol end the host with exit code 2 and a line naming what could not be loaded, as a host cannot go on
 * without it; closed_loop.c and signal_source_host.c, which say so in their own words, take the
 * platform's calls beneath them: load_library, find_symbol/optional_symbol, load_error.
 *
 *   open_library(path)          the library, loaded with all its symbols bound at once (RTLD_NOW)
 *   symbol(library, name)       a function it must have
 *   optional_symbol(library, n) a function it may have (NULL if it has none)
 *   release_pythonfmu(library)  a pythonfmu FMU's global state released before the host exits
 *                               (pythonfmu 0.7 otherwise frees it twice at exit; docs/fmus.md)
 *
 * On Windows (host.c cross-built and run under wine: tests/native/test_native_cross.py) the same
 * calls go through LoadLibraryA and GetProcAddress. */
#ifndef DYNAMIC_LIBRARY_H
#define DYNAMIC_LIBRARY_H

#include <stdio.h>
#include <stdlib.h>

#ifdef _WIN32
#include <windows.h>
static inline void* load_library(const char* path) { return (void*)LoadLibraryA(path); }
static inline void* find_symbol(void* library, const char* name) { return (void*)GetProcAddress((HMODULE)library, name); }
static inline const char* load_error(void) { return "LoadLibraryA failed"; }
#else
#include <dlfcn.h>
static inline void* load_library(const char* path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static inline void* find_symbol(void* library, const char* name) { return dlsym(library, name); }
static inline const char* load_error(void) { return dlerror(); }
#endif

static inline void* open_library(const char* path)
{
    void* library = load_library(path);
    if (!library) {
        fprintf(stderr, "cannot load %s: %s\n", path, load_error());
        exit(2);
    }
    return library;
}

static inline void* optional_symbol(void* library, const char* name)
{
    return find_symbol(library, name);
}

static inline void* symbol(void* library, const char* name)
{
    void* f = find_symbol(library, name);
    if (!f) {
        fprintf(stderr, "the library has no %s\n", name);
        exit(2);
    }
    return f;
}

static inline void release_pythonfmu(void* library)
{
    void (*release)(void) = (void (*)(void))optional_symbol(library, "finalizePythonInterpreter");
    if (release)
        release();
}

#endif
