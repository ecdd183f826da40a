/* A plain FMI 2.0 co-simulation host in C, for tests/test_fmu_c_host.py.
 *
 * usage: host FMU_DIR STEPS STEP_SIZE VR[,VR...] [errors]
 *
 * FMU_DIR is the unzipped FMU.  The host does only what the FMI 2.0 standard says a
 * co-simulation master does, and nothing about Python: it reads the model identifier
 * and the GUID from modelDescription.xml, dlopens binaries/linux64/<id>.so,
 * instantiates, sets up the experiment, initialises, runs STEPS steps of STEP_SIZE
 * seconds printing "t v1 v2 ..." (the listed Real value references) after each,
 * terminates, frees the instance, dlcloses the library and returns from main (so the
 * process ends through exit(), as every C program does).
 *
 * With "errors", before stepping it also makes calls that must be refused with
 * fmi2Error (not fmi2Fatal, no crash) and checks that the instance stays usable: a
 * negative step, an unknown value reference, a Real read of a String variable.
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static int errors_logged = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    if (status >= fmi2Error) errors_logged++;
    fprintf(stderr, "[%s] status %d %s: %s\n", name, (int)status, category ? category : "", message);
}

/* The value of attribute `name` of the first element `tag` in `xml` (into out). */
static int attribute(const char* xml, const char* tag, const char* name, char* out, size_t n) {
    const char* p = strstr(xml, tag);
    if (!p) return -1;
    char key[64];
    snprintf(key, sizeof key, " %s=\"", name);
    const char* end = strchr(p, '>');
    const char* a = strstr(p, key);
    if (!a || (end && a > end)) return -1;
    a += strlen(key);
    const char* b = strchr(a, '"');
    if (!b || (size_t)(b - a) >= n) return -1;
    memcpy(out, a, (size_t)(b - a));
    out[b - a] = '\0';
    return 0;
}

#define LOAD(name)                                                          \
    name##TYPE* name = (name##TYPE*)dlsym(lib, #name);                     \
    if (!name) {                                                            \
        fprintf(stderr, "host: missing symbol %s: %s\n", #name, dlerror()); \
        return 3;                                                           \
    }

#define CHECK(call)                                                           \
    do {                                                                      \
        fmi2Status s_ = (call);                                               \
        if (s_ != fmi2OK) {                                                   \
            fprintf(stderr, "host: %s returned status %d\n", #call, (int)s_); \
            return 4;                                                         \
        }                                                                     \
    } while (0)

#define EXPECT_ERROR(call)                                                                  \
    do {                                                                                    \
        fmi2Status s_ = (call);                                                             \
        if (s_ != fmi2Error) {                                                              \
            fprintf(stderr, "host: %s returned %d, expected fmi2Error (3)\n", #call, (int)s_); \
            return 5;                                                                       \
        }                                                                                   \
    } while (0)

int main(int argc, char** argv) {
    if (argc != 5 && argc != 6) {
        fprintf(stderr, "usage: %s FMU_DIR STEPS STEP_SIZE VR[,VR...] [errors]\n", argv[0]);
        return 2;
    }
    const char* dir = argv[1];
    int steps = atoi(argv[2]);
    double h = atof(argv[3]);
    int errors = argc == 6 && strcmp(argv[5], "errors") == 0;
    fmi2ValueReference vrs[64];
    size_t nvr = 0;
    for (char* tok = strtok(argv[4], ","); tok && nvr < 64; tok = strtok(NULL, ",")) vrs[nvr++] = (fmi2ValueReference)atoi(tok);

    char path[4096], uri[4096], id[256], guid[256];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    FILE* f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "host: cannot read %s\n", path);
        return 3;
    }
    static char xml[1 << 20];
    size_t n = fread(xml, 1, sizeof xml - 1, f);
    xml[n] = '\0';
    fclose(f);
    if (attribute(xml, "<fmiModelDescription", "guid", guid, sizeof guid) ||
        attribute(xml, "<CoSimulation", "modelIdentifier", id, sizeof id)) {
        fprintf(stderr, "host: no guid or CoSimulation modelIdentifier in %s\n", path);
        return 3;
    }

    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, id);
    void* lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "host: cannot load %s: %s\n", path, dlerror());
        return 3;
    }
    LOAD(fmi2Instantiate)
    LOAD(fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode)
    LOAD(fmi2DoStep)
    LOAD(fmi2GetReal)
    LOAD(fmi2Terminate)
    LOAD(fmi2FreeInstance)

    snprintf(uri, sizeof uri, "file://%s/resources", dir);
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("rotor", fmi2CoSimulation, guid, uri, &callbacks, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "host: fmi2Instantiate failed\n");
        return 4;
    }
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(fmi2EnterInitializationMode(c));
    CHECK(fmi2ExitInitializationMode(c));
    double t = 0.0, values[64];
    if (errors) {
        fmi2ValueReference unknown = 100000, string_vr = 0; /* vr 0 is the scenario parameter (a String) */
        EXPECT_ERROR(fmi2DoStep(c, t, -h, fmi2True));
        EXPECT_ERROR(fmi2GetReal(c, &unknown, 1, values));
        EXPECT_ERROR(fmi2GetReal(c, &string_vr, 1, values));
        if (errors_logged != 3) {
            fprintf(stderr, "host: %d error messages logged, expected 3 (one per refused call)\n", errors_logged);
            return 5;
        }
    }
    for (int k = 0; k < steps; k++) {
        CHECK(fmi2DoStep(c, t, h, fmi2True));
        t += h;
        CHECK(fmi2GetReal(c, vrs, nvr, values));
        printf("%.17g", t);
        for (size_t i = 0; i < nvr; i++) printf(" %.17g", values[i]);
        printf("\n");
    }
    CHECK(fmi2Terminate(c));
    fmi2FreeInstance(c);
    if (dlclose(lib) != 0) {
        fprintf(stderr, "host: dlclose failed: %s\n", dlerror());
        return 6;
    }
    fflush(stdout);
    fprintf(stderr, "host: done\n");
    return 0;
}
