/* A small Co-Simulation master for the platform tests of C3P.fmu (FMI 2.0) and C3P3.fmu
 * (FMI 3.0): the one program drives either version's functions through the same plan loop.
 *
 * It is compiled for each platform (gcc for linux64, x86_64-w64-mingw32-gcc for win64,
 * aarch64-linux-gnu-gcc for aarch64-linux) and run natively, under wine64 and under
 * qemu-aarch64 by `cargo xtask test` (xtask/src/platforms/), which compares the outputs
 * byte for byte: across platforms, and FMI 3.0 against FMI 2.0 on each. Values cross the text
 * interface as IEEE-754 bit patterns (16 hex digits), so no printf/strtod rounding of any C
 * runtime takes part in the comparison.
 *
 * usage: fmi_master 2 BINARY GUID PLAN
 *        fmi_master 3 BINARY INSTANTIATION_TOKEN PLAN
 * PLAN, one directive a line (written by xtask from the variable table of that version):
 *   real VR BITS...   set a variable before initialization: FMI 2.0 one Real, FMI 3.0 all
 *                     the values of a Float64 (scalar or array); BITS: 16 hex digits each
 *   integer VR N      set an Integer (FMI 2.0) / Int32 (FMI 3.0) before initialization
 *   output VR N       record this variable's N values after every step (FMI 2.0: N = 1)
 *   run H N           initialize at t = 0, then N steps of size H (BITS)
 * stdout: one line per communication point: the step index and the recorded values' bits.
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdbool.h>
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

typedef unsigned int vr_t; /* fmi2ValueReference and fmi3ValueReference: 32 bits unsigned */
typedef int status_t;      /* 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal (both versions) */

static void *need(lib_t h, const char *n) {
    void *f = lib_sym(h, n);
    if (!f) {
        fprintf(stderr, "fmi_master: %s not exported\n", n);
        exit(2);
    }
    return f;
}

/* ------------------------------------------------------------------------------ FMI 2.0 */
typedef struct {
    void (*logger)(void *, const char *, status_t, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, status_t);
    void *componentEnvironment;
} fmi2CallbackFunctions;

static struct {
    void *(*instantiate)(const char *, int, const char *, const char *,
                         const fmi2CallbackFunctions *, int, int);
    void (*free_instance)(void *);
    status_t (*setup_experiment)(void *, int, double, double, int, double);
    status_t (*enter_initialization_mode)(void *);
    status_t (*exit_initialization_mode)(void *);
    status_t (*terminate)(void *);
    status_t (*set_real)(void *, const vr_t *, size_t, const double *);
    status_t (*get_real)(void *, const vr_t *, size_t, double *);
    status_t (*set_integer)(void *, const vr_t *, size_t, const int *);
    status_t (*do_step)(void *, double, double, int);
} f2;

static void logger2(void *env, const char *name, status_t st, const char *cat, const char *msg,
                    ...) {
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", name ? name : "", st, cat ? cat : "");
    va_start(ap, msg);
    vfprintf(stderr, msg ? msg : "", ap);
    va_end(ap);
    fputc('\n', stderr);
}

static fmi2CallbackFunctions callbacks2 = {logger2, calloc, free, NULL, NULL};

static void *open2(lib_t h, const char *guid) {
    f2.instantiate = need(h, "fmi2Instantiate");
    f2.free_instance = need(h, "fmi2FreeInstance");
    f2.setup_experiment = need(h, "fmi2SetupExperiment");
    f2.enter_initialization_mode = need(h, "fmi2EnterInitializationMode");
    f2.exit_initialization_mode = need(h, "fmi2ExitInitializationMode");
    f2.terminate = need(h, "fmi2Terminate");
    f2.set_real = need(h, "fmi2SetReal");
    f2.get_real = need(h, "fmi2GetReal");
    f2.set_integer = need(h, "fmi2SetInteger");
    f2.do_step = need(h, "fmi2DoStep");
    return f2.instantiate("master", 1 /* fmi2CoSimulation */, guid, NULL, &callbacks2, 0, 0);
}

static status_t set_real2(void *c, vr_t vr, const double *v, size_t n) {
    return n == 1 ? f2.set_real(c, &vr, 1, v) : 3;
}
static status_t set_integer2(void *c, vr_t vr, int v) { return f2.set_integer(c, &vr, 1, &v); }
static status_t initialize2(void *c) {
    status_t s = f2.setup_experiment(c, 0, 0.0, 0.0, 0, 0.0);
    if (s <= 1) s = f2.enter_initialization_mode(c);
    return s <= 1 ? f2.exit_initialization_mode(c) : s;
}
static status_t step2(void *c, double t, double h) { return f2.do_step(c, t, h, 1); }
static status_t get_reals2(void *c, const vr_t *vrs, size_t nvr, double *v, size_t nv) {
    return nv == nvr ? f2.get_real(c, vrs, nvr, v) : 3;
}
static status_t terminate2(void *c) { return f2.terminate(c); }
static void free2(void *c) { f2.free_instance(c); }

/* ------------------------------------------------------------------------------ FMI 3.0 */
typedef void (*fmi3LogMessageCallback)(void *, status_t, const char *, const char *);

static struct {
    void *(*instantiate_co_simulation)(const char *, const char *, const char *, bool, bool, bool,
                                       bool, const vr_t *, size_t, void *,
                                       fmi3LogMessageCallback, void *);
    void (*free_instance)(void *);
    status_t (*enter_initialization_mode)(void *, bool, double, double, bool, double);
    status_t (*exit_initialization_mode)(void *);
    status_t (*terminate)(void *);
    status_t (*set_float64)(void *, const vr_t *, size_t, const double *, size_t);
    status_t (*get_float64)(void *, const vr_t *, size_t, double *, size_t);
    status_t (*set_int32)(void *, const vr_t *, size_t, const int32_t *, size_t);
    status_t (*do_step)(void *, double, double, bool, bool *, bool *, bool *, double *);
} f3;

static void logger3(void *env, status_t st, const char *cat, const char *msg) {
    (void)env;
    fprintf(stderr, "[%d %s] %s\n", st, cat ? cat : "", msg ? msg : "");
}

static void *open3(lib_t h, const char *token) {
    f3.instantiate_co_simulation = need(h, "fmi3InstantiateCoSimulation");
    f3.free_instance = need(h, "fmi3FreeInstance");
    f3.enter_initialization_mode = need(h, "fmi3EnterInitializationMode");
    f3.exit_initialization_mode = need(h, "fmi3ExitInitializationMode");
    f3.terminate = need(h, "fmi3Terminate");
    f3.set_float64 = need(h, "fmi3SetFloat64");
    f3.get_float64 = need(h, "fmi3GetFloat64");
    f3.set_int32 = need(h, "fmi3SetInt32");
    f3.do_step = need(h, "fmi3DoStep");
    /* not visible, no logging, no event mode, no early return, no intermediate variables */
    return f3.instantiate_co_simulation("master", token, NULL, false, false, false, false, NULL,
                                        0, NULL, logger3, NULL);
}

static status_t set_real3(void *c, vr_t vr, const double *v, size_t n) {
    return f3.set_float64(c, &vr, 1, v, n);
}
static status_t set_integer3(void *c, vr_t vr, int v) {
    int32_t i = (int32_t)v;
    return f3.set_int32(c, &vr, 1, &i, 1);
}
static status_t initialize3(void *c) {
    status_t s = f3.enter_initialization_mode(c, false, 0.0, 0.0, false, 0.0);
    return s <= 1 ? f3.exit_initialization_mode(c) : s;
}
static status_t step3(void *c, double t, double h) {
    bool event = false, terminate = false, early = false;
    double last = 0.0;
    status_t s = f3.do_step(c, t, h, true, &event, &terminate, &early, &last);
    if (s <= 1 && (terminate || early)) { /* neither is expected on these scenarios */
        fprintf(stderr, "fmi_master: fmi3DoStep(%.17g, %.17g): terminateSimulation %d, "
                        "earlyReturn %d, lastSuccessfulTime %.17g\n", t, h, terminate, early, last);
        return 3;
    }
    return s;
}
static status_t get_reals3(void *c, const vr_t *vrs, size_t nvr, double *v, size_t nv) {
    return f3.get_float64(c, vrs, nvr, v, nv);
}
static status_t terminate3(void *c) { return f3.terminate(c); }
static void free3(void *c) { f3.free_instance(c); }

/* ------------------------------------------------------------------------- the plan loop */
typedef struct {
    const char *name;
    void *(*open)(lib_t, const char *);
    status_t (*set_real)(void *, vr_t, const double *, size_t);
    status_t (*set_integer)(void *, vr_t, int);
    status_t (*initialize)(void *);
    status_t (*step)(void *, double, double);
    status_t (*get_reals)(void *, const vr_t *, size_t, double *, size_t);
    status_t (*terminate)(void *);
    void (*free)(void *);
} Version;

static const Version versions[] = {
    {"fmi2", open2, set_real2, set_integer2, initialize2, step2, get_reals2, terminate2, free2},
    {"fmi3", open3, set_real3, set_integer3, initialize3, step3, get_reals3, terminate3, free3},
};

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
#define MAX_TOKENS 16

#define CHECK(call)                                                                      \
    do {                                                                                 \
        status_t s_ = (call);                                                            \
        if (s_ > 1) {                                                                    \
            fprintf(stderr, "fmi_master: %s returned %d\n", #call, s_);                  \
            return 3;                                                                    \
        }                                                                                \
    } while (0)

/* Runs PLAN on instance c of version v; 0 when every call succeeded. */
static int run_plan(const Version *v, void *c, FILE *plan) {
    vr_t outs[MAX_VARS];
    size_t nout = 0, nval = 0;
    double vals[MAX_VARS];
    char line[512];
    while (fgets(line, sizeof line, plan)) {
        char *tok[MAX_TOKENS];
        int n = 0;
        for (char *t = strtok(line, " \t\r\n"); t && n < MAX_TOKENS; t = strtok(NULL, " \t\r\n"))
            tok[n++] = t;
        if (n == 0) continue;
        if (!strcmp(tok[0], "real") && n >= 3) {
            size_t k = (size_t)(n - 2);
            for (size_t i = 0; i < k; i++) vals[i] = from_bits(tok[2 + i]);
            CHECK(v->set_real(c, (vr_t)strtoul(tok[1], NULL, 10), vals, k));
        } else if (!strcmp(tok[0], "integer") && n == 3) {
            CHECK(v->set_integer(c, (vr_t)strtoul(tok[1], NULL, 10), (int)strtol(tok[2], NULL, 10)));
        } else if (!strcmp(tok[0], "output") && n == 3 && nout < MAX_VARS) {
            outs[nout++] = (vr_t)strtoul(tok[1], NULL, 10);
            nval += strtoul(tok[2], NULL, 10);
            if (nval > MAX_VARS) break;
        } else if (!strcmp(tok[0], "run") && n == 3) {
            double hstep = from_bits(tok[1]);
            long steps = strtol(tok[2], NULL, 10);
            CHECK(v->initialize(c));
            for (long k = 0; k <= steps; k++) {
                if (k > 0) CHECK(v->step(c, (double)(k - 1) * hstep, hstep));
                CHECK(v->get_reals(c, outs, nout, vals, nval));
                printf("%ld", k);
                for (size_t i = 0; i < nval; i++) printf(" %016llx", to_bits(vals[i]));
                printf("\n");
            }
            CHECK(v->terminate(c));
        } else {
            fprintf(stderr, "fmi_master: bad plan line (%s): %s\n", v->name, tok[0]);
            return 2;
        }
    }
    if (nval > MAX_VARS) {
        fprintf(stderr, "fmi_master: more than %d output values\n", MAX_VARS);
        return 2;
    }
    return 0;
}

int main(int argc, char **argv) {
    if (argc != 5 || (strcmp(argv[1], "2") && strcmp(argv[1], "3"))) {
        fprintf(stderr, "usage: fmi_master 2|3 BINARY GUID|INSTANTIATION_TOKEN PLAN\n");
        return 2;
    }
    const Version *v = &versions[argv[1][0] == '3'];
    lib_t h = lib_open(argv[2]);
    if (!h) {
        fprintf(stderr, "fmi_master: cannot load %s: %s\n", argv[2], lib_error());
        return 2;
    }
    void *c = v->open(h, argv[3]);
    if (!c) {
        fprintf(stderr, "fmi_master: %s instantiation failed\n", v->name);
        return 3;
    }
    FILE *plan = fopen(argv[4], "r");
    if (!plan) {
        fprintf(stderr, "fmi_master: cannot open %s\n", argv[4]);
        return 2;
    }
    int rc = run_plan(v, c, plan);
    fclose(plan);
    v->free(c);
    lib_close(h);
    return rc;
}
