/* A minimal FMI 2.0 co-simulation importer in C, as system simulators are
 * written: dlopen (LoadLibrary on Windows) the FMU's binary, a C-variadic
 * logger that formats with vsnprintf, the standard call sequence. It runs the internal 120 Hz
 * excitation from its steady state and prints, per communication point,
 * "t limb[1].f joint[4].v power.in"; then it checks that a bad input is
 * refused through the logger and that the instance is reset cleanly.
 *
 * usage: importer <unpacked FMU folder> <guid> <vr f1> <vr v4> <vr pin>
 *                 <vr excitation.Fx> <vr excitation.Fz> <vr excitation.My>
 *                 <vr excitation.startSteady> <vr source.Fz>
 * exit status 0 when every call returned what the standard says.
 */
#ifdef _WIN32
#include <windows.h>
#define PLATFORM "win64"
#define EXT "dll"
#else
#include <dlfcn.h>
#define PLATFORM "linux64"
#define EXT "so"
#endif
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

static int errors_logged = 0;
static char last_message[2048];

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    va_start(args, message);
    vsnprintf(last_message, sizeof last_message, message, args);
    va_end(args);
    if (env != (void *)&errors_logged || category == NULL || name == NULL) {
        fprintf(stderr, "logger called with a wrong environment, name or category\n");
        exit(3);
    }
    if (status == fmi2Error) errors_logged++;
    fprintf(stderr, "[%s] %s: %s\n", category, name, last_message);
}

#ifdef _WIN32
#define SYMBOL(lib, name) ((void *)GetProcAddress((HMODULE)(lib), name))
#else
#define SYMBOL(lib, name) dlsym(lib, name)
#endif
#define LOAD(name)                                                                   \
    name##_t name = (name##_t)SYMBOL(lib, #name);                                    \
    if (!name) {                                                                     \
        fprintf(stderr, "missing %s\n", #name);                                      \
        return 2;                                                                    \
    }

typedef fmi2Component (*fmi2Instantiate_t)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                          const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef void (*fmi2FreeInstance_t)(fmi2Component);
typedef fmi2Status (*fmi2SetupExperiment_t)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
typedef fmi2Status (*fmi2EnterInitializationMode_t)(fmi2Component);
typedef fmi2Status (*fmi2ExitInitializationMode_t)(fmi2Component);
typedef fmi2Status (*fmi2Terminate_t)(fmi2Component);
typedef fmi2Status (*fmi2Reset_t)(fmi2Component);
typedef fmi2Status (*fmi2SetReal_t)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
typedef fmi2Status (*fmi2GetReal_t)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*fmi2SetBoolean_t)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Boolean *);
typedef fmi2Status (*fmi2DoStep_t)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);

int main(int argc, char **argv) {
    if (argc != 11) {
        fprintf(stderr, "usage: see the source\n");
        return 2;
    }
    char path[4096], uri[13000];
    snprintf(path, sizeof path, "%s/binaries/" PLATFORM "/MultiDimIsolator." EXT, argv[1]);
    /* the resources folder as a file: URI, as importers build it:
     * file:///C:/dir/resources on Windows, file:///dir/resources elsewhere,
     * every byte outside the unreserved characters percent-encoded */
    {
        char folder[4200];
        snprintf(folder, sizeof folder, "%s/resources", argv[1]);
        size_t n = 0;
        n += (size_t)snprintf(uri, sizeof uri, folder[0] == '/' ? "file://" : "file:///");
        for (const unsigned char *p = (const unsigned char *)folder; *p && n + 4 < sizeof uri; p++) {
            unsigned char ch = *p == '\\' ? '/' : *p;
            if ((ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || strchr("-._~/:", ch))
                uri[n++] = (char)ch;
            else
                n += (size_t)snprintf(uri + n, sizeof uri - n, "%%%02X", ch);
        }
        uri[n] = 0;
    }
#ifdef _WIN32
    void *lib = (void *)LoadLibraryA(path);
    if (!lib) {
        fprintf(stderr, "LoadLibrary %s: error %lu\n", path, (unsigned long)GetLastError());
        return 2;
    }
#else
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 2;
    }
#endif
    LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2Terminate) LOAD(fmi2Reset) LOAD(fmi2SetReal) LOAD(fmi2GetReal)
    LOAD(fmi2SetBoolean) LOAD(fmi2DoStep)

    fmi2ValueReference out[3], exc[3], steady, fz;
    for (int i = 0; i < 3; i++) out[i] = (fmi2ValueReference)atoi(argv[3 + i]);
    for (int i = 0; i < 3; i++) exc[i] = (fmi2ValueReference)atoi(argv[6 + i]);
    steady = (fmi2ValueReference)atoi(argv[9]);
    fz = (fmi2ValueReference)atoi(argv[10]);

    fmi2CallbackFunctions cb = {logger, NULL, NULL, NULL, &errors_logged};
    fmi2Component c = fmi2Instantiate("c-importer", fmi2CoSimulation, argv[2], uri, &cb, 0, 1);
    if (!c) return 4;
    const fmi2Real ones[3] = {1.0, 1.0, 1.0};
    const fmi2Boolean yes = 1;
    if (fmi2SetReal(c, exc, 3, ones) != fmi2OK || fmi2SetBoolean(c, &steady, 1, &yes) != fmi2OK) return 5;
    if (fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) != fmi2OK) return 6;
    if (fmi2EnterInitializationMode(c) != fmi2OK || fmi2ExitInitializationMode(c) != fmi2OK) return 7;
    double t = 0.0, h = 1.0 / (120.0 * 32.0);
    for (int k = 0; k <= 64; k++) {
        fmi2Real y[3];
        if (fmi2GetReal(c, out, 3, y) != fmi2OK) return 8;
        printf("%.17g %.17g %.17g %.17g\n", t, y[0], y[1], y[2]);
        if (fmi2DoStep(c, t, h, 1) != fmi2OK) return 9;
        t += h;
    }
    /* a NaN input: refused, with a message through the variadic logger */
    const fmi2Real nan = strtod("nan", NULL);
    if (fmi2SetReal(c, &fz, 1, &nan) != fmi2Error) return 10;
    if (errors_logged != 1 || strstr(last_message, "source.Fz") == NULL) return 11;
    if (fmi2Reset(c) != fmi2OK) return 12;
    if (fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) != fmi2OK) return 13;
    if (fmi2EnterInitializationMode(c) != fmi2OK || fmi2ExitInitializationMode(c) != fmi2OK) return 14;
    if (fmi2DoStep(c, 0.0, h, 1) != fmi2OK || fmi2Terminate(c) != fmi2OK) return 15;
    fmi2FreeInstance(c);
#ifdef _WIN32
    FreeLibrary((HMODULE)lib);
#else
    dlclose(lib);
#endif
    return 0;
}
