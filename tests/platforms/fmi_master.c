/* A small FMI 2.0 Co-Simulation master for the platform tests of C3P.fmu.
 *
 * It is compiled for each platform (gcc for linux64, x86_64-w64-mingw32-gcc for win64,
 * aarch64-linux-gnu-gcc for aarch64-linux) and run natively, under wine64 and under
 * qemu-aarch64 by `cargo xtask test` (xtask/src/platforms/), which compares the outputs
 * byte for byte. Values cross the text interface as IEEE-754 bit patterns (16 hex digits), so
 * no printf/strtod rounding of any C runtime takes part in the comparison.
 *
 * usage: fmi_master BINARY GUID PLAN
 * PLAN, one directive a line (written by xtask from the variable table):
 *   real VR BITS      set a Real before initialization (BITS: 16 hex digits)
 *   integer VR N      set an Integer before initialization
 *   output VR         record this Real after every step
 *   run H N           initialize at t = 0, then N steps of size H (BITS)
 * stdout: one line per communication point: the step index and the recorded outputs' bits.
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE lib_t;
static lib_t lib_open(const char *p) { return LoadLibraryA(p); }
static void *lib_sym(lib_t h, const char *n) { return (void *)GetProcAddress(h, n); }
static void lib_close(lib_t h) { FreeLibrary(h); }
static const char *lib_error(void) { return "LoadLibrary failed"; }
#else
#include <dlfcn.h>
typedef void *lib_t;
static lib_t lib_open(const char *p) { return dlopen(p, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(lib_t h, const char *n) { return dlsym(h, n); }
static void lib_close(lib_t h) { dlclose(h); }
static const char *lib_error(void) { return dlerror(); }
#endif

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef int fmi2Status; /* 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal, 5 Pending */

typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(const char *, int, const char *, const char *,
                                     const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef void (*FreeInstance)(fmi2Component);
typedef fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                                      fmi2Real);
typedef fmi2Status (*Simple)(fmi2Component);
typedef fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
typedef fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*SetInteger)(fmi2Component, const fmi2ValueReference *, size_t,
                                 const fmi2Integer *);
typedef fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);

static void logger(void *env, const char *name, fmi2Status st, const char *cat, const char *msg,
                   ...) {
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", name ? name : "", st, cat ? cat : "");
    va_start(ap, msg);
    vfprintf(stderr, msg ? msg : "", ap);
    va_end(ap);
    fputc('\n', stderr);
}

static double from_bits(const char *s) {
    uint64_t u = strtoull(s, NULL, 16);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

static unsigned long long to_bits(double d) {
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return (unsigned long long)u;
}

#define MAX_VARS 256

static void *need(lib_t h, const char *n) {
    void *f = lib_sym(h, n);
    if (!f) {
        fprintf(stderr, "fmi_master: %s not exported\n", n);
        exit(2);
    }
    return f;
}

#define CHECK(call)                                                                      \
    do {                                                                                 \
        fmi2Status s_ = (call);                                                          \
        if (s_ > 1) {                                                                    \
            fprintf(stderr, "fmi_master: %s returned %d\n", #call, s_);                  \
            return 3;                                                                    \
        }                                                                                \
    } while (0)

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: fmi_master BINARY GUID PLAN\n");
        return 2;
    }
    lib_t h = lib_open(argv[1]);
    if (!h) {
        fprintf(stderr, "fmi_master: cannot load %s: %s\n", argv[1], lib_error());
        return 2;
    }
    Instantiate inst = (Instantiate)need(h, "fmi2Instantiate");
    FreeInstance freei = (FreeInstance)need(h, "fmi2FreeInstance");
    SetupExperiment setup = (SetupExperiment)need(h, "fmi2SetupExperiment");
    Simple enter = (Simple)need(h, "fmi2EnterInitializationMode");
    Simple exitinit = (Simple)need(h, "fmi2ExitInitializationMode");
    Simple term = (Simple)need(h, "fmi2Terminate");
    SetReal setr = (SetReal)need(h, "fmi2SetReal");
    GetReal getr = (GetReal)need(h, "fmi2GetReal");
    SetInteger seti = (SetInteger)need(h, "fmi2SetInteger");
    DoStep dostep = (DoStep)need(h, "fmi2DoStep");

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = inst("master", 1 /* fmi2CoSimulation */, argv[2], NULL, &cb, 0, 0);
    if (!c) {
        fprintf(stderr, "fmi_master: fmi2Instantiate failed\n");
        return 3;
    }
    FILE *plan = fopen(argv[3], "r");
    if (!plan) {
        fprintf(stderr, "fmi_master: cannot open %s\n", argv[3]);
        return 2;
    }
    fmi2ValueReference outs[MAX_VARS];
    size_t nout = 0;
    char kw[32], a[64], b[64];
    char line[256];
    while (fgets(line, sizeof line, plan)) {
        int n = sscanf(line, "%31s %63s %63s", kw, a, b);
        if (n <= 0) continue;
        if (!strcmp(kw, "real") && n == 3) {
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(a, NULL, 10);
            fmi2Real v = from_bits(b);
            CHECK(setr(c, &vr, 1, &v));
        } else if (!strcmp(kw, "integer") && n == 3) {
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(a, NULL, 10);
            fmi2Integer v = (fmi2Integer)strtol(b, NULL, 10);
            CHECK(seti(c, &vr, 1, &v));
        } else if (!strcmp(kw, "output") && n == 2 && nout < MAX_VARS) {
            outs[nout++] = (fmi2ValueReference)strtoul(a, NULL, 10);
        } else if (!strcmp(kw, "run") && n == 3) {
            double hstep = from_bits(a);
            long steps = strtol(b, NULL, 10);
            fmi2Real vals[MAX_VARS];
            CHECK(setup(c, 0, 0.0, 0.0, 0, 0.0));
            CHECK(enter(c));
            CHECK(exitinit(c));
            for (long k = 0; k <= steps; k++) {
                if (k > 0) CHECK(dostep(c, (double)(k - 1) * hstep, hstep, 1));
                CHECK(getr(c, outs, nout, vals));
                printf("%ld", k);
                for (size_t i = 0; i < nout; i++) printf(" %016llx", to_bits(vals[i]));
                printf("\n");
            }
            CHECK(term(c));
        } else {
            fprintf(stderr, "fmi_master: bad plan line: %s", line);
            return 2;
        }
    }
    fclose(plan);
    freei(c);
    lib_close(h);
    return 0;
}
