/* A plain C FMI 2.0 co-simulation host for the standalone rotor FMU (tests/test_standalone_fmu.py,
 * benchmarks/standalone_fmu.py).  No Python anywhere in this process: it refuses to run if a
 * libpython is mapped (checked in /proc/self/maps after the FMU is loaded).
 *
 * usage:
 *   standalone_host run    FMU_DIR STEPS STEP_S [name=value ...]   outputs after each step, one line each
 *   standalone_host time   FMU_DIR STEPS STEP_S REPEATS [name=value ...]   median CPU time per step (ns)
 *   standalone_host cycles FMU_DIR CYCLES STEPS [name=value ...]    instantiate / steps / free, CYCLES times
 *
 * name=value sets a variable before initialisation (Real, Integer, Boolean as 0/1, String);
 * "ramp=A" makes the kinematic input follow speed(t) = speed + A t with acceleration A, set before
 * every step (as an importer that drives a run-up).  FMU_DIR is the unzipped FMU.
 * Built against the FMI standard's headers (FMPy's c-code folder), not the FMU's own.
 */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

#define MAXV 512
static char names[MAXV][128], types[MAXV][16], causality[MAXV][16];
static unsigned vrs[MAXV];
static int nvars;
static char guid[128], ident[128];

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category, fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "[%s] status %d %s: %s\n", name, (int)status, category ? category : "", message);
}

static const char* attr(const char* tag, const char* key, char* out, size_t len) {
    char pat[64];
    snprintf(pat, sizeof pat, " %s=\"", key);
    const char* p = strstr(tag, pat);
    if (!p) return NULL;
    p += strlen(pat);
    size_t k = 0;
    while (*p && *p != '"' && k + 1 < len) out[k++] = *p++;
    out[k] = 0;
    return out;
}

static int read_description(const char* dir) {
    char path[4096];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    FILE* f = fopen(path, "rb");
    if (!f) return fprintf(stderr, "host: cannot open %s\n", path), 1;
    static char xml[1 << 22];
    size_t n = fread(xml, 1, sizeof xml - 1, f);
    fclose(f);
    xml[n] = 0;
    if (!attr(xml, "guid", guid, sizeof guid) || !attr(strstr(xml, "<CoSimulation"), "modelIdentifier", ident, sizeof ident))
        return fprintf(stderr, "host: no guid or modelIdentifier\n"), 1;
    for (char* p = strstr(xml, "<ScalarVariable"); p && nvars < MAXV; p = strstr(p + 1, "<ScalarVariable")) {
        char* end = strstr(p, "</ScalarVariable>");
        char tag[2048], vr[32];
        size_t len = (size_t)(strchr(p, '>') - p);
        memcpy(tag, p, len < sizeof tag - 1 ? len : sizeof tag - 1);
        tag[len < sizeof tag - 1 ? len : sizeof tag - 1] = 0;
        attr(tag, "name", names[nvars], sizeof names[0]);
        attr(tag, "valueReference", vr, sizeof vr);
        attr(tag, "causality", causality[nvars], sizeof causality[0]);
        vrs[nvars] = (unsigned)atoi(vr);
        const char* kinds[] = {"Real", "Integer", "Boolean", "String"};
        for (int k = 0; k < 4; k++) {
            char open[16];
            snprintf(open, sizeof open, "<%s", kinds[k]);
            char* t = strstr(strchr(p, '>'), open);
            if (t && (!end || t < end)) strcpy(types[nvars], kinds[k]);
        }
        nvars++;
    }
    return 0;
}

static int find(const char* name) {
    for (int k = 0; k < nvars; k++)
        if (!strcmp(names[k], name)) return k;
    return -1;
}

static int python_mapped(void) {
    FILE* f = fopen("/proc/self/maps", "r");
    if (!f) return 0;
    char line[4096];
    int found = 0;
    while (fgets(line, sizeof line, f))
        if (strstr(line, "libpython")) found = 1;
    fclose(f);
    return found;
}

typedef struct {
    fmi2InstantiateTYPE* instantiate;
    fmi2FreeInstanceTYPE* free_instance;
    fmi2SetupExperimentTYPE* setup;
    fmi2EnterInitializationModeTYPE* enter;
    fmi2ExitInitializationModeTYPE* exit_init;
    fmi2SetRealTYPE* set_real;
    fmi2SetIntegerTYPE* set_integer;
    fmi2SetBooleanTYPE* set_boolean;
    fmi2SetStringTYPE* set_string;
    fmi2GetRealTYPE* get_real;
    fmi2DoStepTYPE* do_step;
    fmi2TerminateTYPE* terminate;
} api;

#define LOAD(field, symbol)                                                           \
    if (!(a->field = (void*)dlsym(lib, #symbol))) {                                   \
        fprintf(stderr, "host: missing %s: %s\n", #symbol, dlerror());                \
        return 1;                                                                     \
    }

static int load_api(void* lib, api* a) {
    LOAD(instantiate, fmi2Instantiate);
    LOAD(free_instance, fmi2FreeInstance);
    LOAD(setup, fmi2SetupExperiment);
    LOAD(enter, fmi2EnterInitializationMode);
    LOAD(exit_init, fmi2ExitInitializationMode);
    LOAD(set_real, fmi2SetReal);
    LOAD(set_integer, fmi2SetInteger);
    LOAD(set_boolean, fmi2SetBoolean);
    LOAD(set_string, fmi2SetString);
    LOAD(get_real, fmi2GetReal);
    LOAD(do_step, fmi2DoStep);
    LOAD(terminate, fmi2Terminate);
    return 0;
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

/* Instantiate and initialise with the name=value settings; ramp gets the "ramp" value (or NAN). */
static fmi2Component start(api* a, const char* dir, int argc, char** argv, double* ramp) {
    char uri[4200];
    snprintf(uri, sizeof uri, "file://%s/resources", dir);
    fmi2Component c = a->instantiate("rotor", fmi2CoSimulation, guid, uri, &callbacks, fmi2False, fmi2False);
    if (!c) return NULL;
    if (a->setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK) return NULL;
    *ramp = NAN;
    for (int i = 0; i < argc; i++) {
        char key[128];
        const char* eq = strchr(argv[i], '=');
        if (!eq) return fprintf(stderr, "host: expected name=value, got %s\n", argv[i]), NULL;
        snprintf(key, sizeof key, "%.*s", (int)(eq - argv[i]), argv[i]);
        if (!strcmp(key, "ramp")) {
            *ramp = atof(eq + 1);
            continue;
        }
        int k = find(key);
        if (k < 0) return fprintf(stderr, "host: no variable %s\n", key), NULL;
        fmi2ValueReference vr = vrs[k];
        fmi2Status s;
        if (!strcmp(types[k], "Real")) {
            fmi2Real v = atof(eq + 1);
            s = a->set_real(c, &vr, 1, &v);
        } else if (!strcmp(types[k], "Integer")) {
            fmi2Integer v = atoi(eq + 1);
            s = a->set_integer(c, &vr, 1, &v);
        } else if (!strcmp(types[k], "Boolean")) {
            fmi2Boolean v = atoi(eq + 1) != 0;
            s = a->set_boolean(c, &vr, 1, &v);
        } else {
            fmi2String v = eq + 1;
            s = a->set_string(c, &vr, 1, &v);
        }
        if (s != fmi2OK) return NULL;
    }
    if (a->enter(c) != fmi2OK || a->exit_init(c) != fmi2OK) return NULL;
    return c;
}

static double now(void) { /* CPU time of this process: the cost, whatever else the machine runs */
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int cmp(const void* x, const void* y) {
    double a = *(const double*)x, b = *(const double*)y;
    return (a > b) - (a < b);
}

int main(int argc, char** argv) {
    if (argc < 5) {
        fprintf(stderr, "usage: %s run|time|cycles FMU_DIR ...\n", argv[0]);
        return 2;
    }
    const char* mode = argv[1];
    const char* dir = argv[2];
    if (read_description(dir)) return 3;
    char lib_path[4400];
    snprintf(lib_path, sizeof lib_path, "%s/binaries/linux64/%s.so", dir, ident);
    void* lib = dlopen(lib_path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) return fprintf(stderr, "host: cannot load %s: %s\n", lib_path, dlerror()), 3;
    if (python_mapped()) return fprintf(stderr, "host: a libpython is mapped into this process\n"), 5;
    api a;
    if (load_api(lib, &a)) return 3;
    int outs[MAXV], nout = 0;
    for (int k = 0; k < nvars; k++)
        if (!strcmp(causality[k], "output")) outs[nout++] = k;
    fmi2ValueReference out_vr[MAXV];
    for (int k = 0; k < nout; k++) out_vr[k] = vrs[outs[k]];
    double values[MAXV];
    int ks = find("speed"), ka = find("acceleration");
    fmi2ValueReference ramp_vr[2] = {ks >= 0 ? vrs[ks] : 0, ka >= 0 ? vrs[ka] : 0};

    if (!strcmp(mode, "run") || !strcmp(mode, "time")) {
        int steps = atoi(argv[3]);
        double h = atof(argv[4]);
        int repeats = !strcmp(mode, "time") ? atoi(argv[5]) : 1;
        int first = !strcmp(mode, "time") ? 6 : 5;
        double* per = (double*)calloc(repeats > 0 ? repeats : 1, sizeof(double));
        for (int r = 0; r < repeats; r++) {
            double ramp;
            fmi2Component c = start(&a, dir, argc - first, argv + first, &ramp);
            if (!c) return fprintf(stderr, "host: initialisation failed\n"), 4;
            double speed0 = 0.0;
            if (!isnan(ramp) && ks >= 0) { /* the ramp starts at the speed input's value */
                double tmp[1];
                fmi2GetRealTYPE* get = a.get_real;
                fmi2ValueReference vr = vrs[ks];
                get(c, &vr, 1, tmp);
                speed0 = tmp[0];
            }
            double t = 0.0, t0 = now();
            for (int k = 0; k < steps; k++) {
                if (!isnan(ramp)) {
                    fmi2Real in[2] = {speed0 + ramp * (k * h), ramp};
                    if (a.set_real(c, ramp_vr, 2, in) != fmi2OK) return 4;
                }
                if (a.do_step(c, t, h, fmi2True) != fmi2OK) return fprintf(stderr, "host: doStep failed at step %d\n", k), 4;
                t = (k + 1) * h;
                if (a.get_real(c, out_vr, nout, values) != fmi2OK) return 4;
                if (repeats == 1 && !strcmp(mode, "run")) {
                    printf("%.17g", t);
                    for (int i = 0; i < nout; i++) printf(" %.17g", values[i]);
                    printf("\n");
                }
            }
            per[r] = (now() - t0) / steps;
            a.terminate(c);
            a.free_instance(c);
        }
        if (!strcmp(mode, "time")) {
            qsort(per, repeats, sizeof(double), cmp);
            printf("%.3f\n", 1e9 * per[repeats / 2]);
        }
        free(per);
    } else if (!strcmp(mode, "cycles")) {
        int cycles = atoi(argv[3]), steps = atoi(argv[4]);
        for (int r = 0; r < cycles; r++) {
            double ramp;
            fmi2Component c = start(&a, dir, argc - 5, argv + 5, &ramp);
            if (!c) return fprintf(stderr, "host: initialisation failed in cycle %d\n", r), 4;
            for (int k = 0; k < steps; k++)
                if (a.do_step(c, k * 1e-3, 1e-3, fmi2True) != fmi2OK) return 4;
            a.get_real(c, out_vr, nout, values);
            a.terminate(c);
            a.free_instance(c);
        }
        /* peak resident memory: flat if nothing leaks across cycles */
        long hwm = -1;
        FILE* st = fopen("/proc/self/status", "r");
        if (st) {
            char line[256];
            while (fgets(line, sizeof line, st))
                if (!strncmp(line, "VmHWM:", 6)) hwm = atol(line + 6);
            fclose(st);
        }
        printf("%.17g %ld\n", values[0], hwm);
    } else {
        fprintf(stderr, "host: unknown mode %s\n", mode);
        return 2;
    }
    dlclose(lib);
    fprintf(stderr, "host: done, no libpython mapped\n");
    return 0;
}
