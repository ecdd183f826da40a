/* A minimal non-Python FMI 2.0 co-simulation host, for tests/test_fmu_c_host.py.
 *
 * usage: host FMU_DIR MODEL_IDENTIFIER LIBPYTHON STEPS STEP_SIZE VR[,VR...] [MODE]
 *
 * FMU_DIR is the unzipped FMU.  pythonfmu's binary calls the Python C API without
 * linking libpython (it expects to live inside a Python process), so a C host must
 * make libpython's symbols global before loading it: here with
 * dlopen(LIBPYTHON, RTLD_NOW | RTLD_GLOBAL) (LD_PRELOAD=libpython3.x.so does the same;
 * pass "" for LIBPYTHON to rely on that).  The host instantiates the FMU, runs STEPS
 * steps of STEP_SIZE seconds, prints the listed Real value references after each
 * step as "t v1 v2 ...", terminates, frees the instance and returns from main, so
 * that the process exits as any C host does.
 *
 * MODE says who owns the Python interpreter:
 *   "host" (default): the host initialises Python before it loads the FMU and
 *          finalises it before returning from main, as the python executable does;
 *          pythonfmu then finds Python initialised and leaves it alone;
 *   "fmu":  pythonfmu initialises Python itself, and finalises it from its library's
 *          static destructor during exit(), after the destructors of the extension
 *          modules loaded later (numpy, scipy's C++ modules) have already run: this
 *          is the crash at exit of numpy/scipy FMUs in C hosts (docs/fmu.md);
 *   "fmu-dlclose": as "fmu", but dlclose the FMU before returning from main.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "[%s] status %d %s: %s\n", name, (int)status, category ? category : "", message);
}

#define LOAD(name)                                                               \
    name##TYPE* name = (name##TYPE*)dlsym(lib, #name);                          \
    if (!name) {                                                                 \
        fprintf(stderr, "host: missing symbol %s: %s\n", #name, dlerror());      \
        return 3;                                                                \
    }

#define CHECK(call)                                                              \
    do {                                                                         \
        fmi2Status s_ = (call);                                                  \
        if (s_ != fmi2OK) {                                                      \
            fprintf(stderr, "host: %s returned status %d\n", #call, (int)s_);    \
            return 4;                                                            \
        }                                                                        \
    } while (0)

typedef void PyInitializeExTYPE(int);
typedef int PyFinalizeExTYPE(void);
typedef void* PyEvalSaveThreadTYPE(void);
typedef void PyEvalRestoreThreadTYPE(void*);

int main(int argc, char** argv) {
    if (argc != 7 && argc != 8) {
        fprintf(stderr, "usage: %s FMU_DIR MODEL_IDENTIFIER LIBPYTHON STEPS STEP_SIZE VR[,VR...] [host|fmu|fmu-dlclose]\n", argv[0]);
        return 2;
    }
    const char* mode = argc == 8 ? argv[7] : "host";
    int own = strcmp(mode, "host") == 0;
    const char* dir = argv[1];
    const char* id = argv[2];
    const char* libpython = argv[3];
    int steps = atoi(argv[4]);
    double h = atof(argv[5]);
    fmi2ValueReference vrs[64];
    size_t nvr = 0;
    for (char* tok = strtok(argv[6], ","); tok && nvr < 64; tok = strtok(NULL, ",")) vrs[nvr++] = (fmi2ValueReference)atoi(tok);

    void* py = libpython[0] ? dlopen(libpython, RTLD_NOW | RTLD_GLOBAL) : dlopen(NULL, RTLD_NOW | RTLD_GLOBAL);
    if (!py) {
        fprintf(stderr, "host: cannot load %s: %s\n", libpython, dlerror());
        return 3;
    }
    void* main_thread = NULL;
    PyFinalizeExTYPE* Py_FinalizeEx = (PyFinalizeExTYPE*)dlsym(py, "Py_FinalizeEx");
    PyEvalRestoreThreadTYPE* PyEval_RestoreThread = (PyEvalRestoreThreadTYPE*)dlsym(py, "PyEval_RestoreThread");
    if (own) {
        PyInitializeExTYPE* Py_InitializeEx = (PyInitializeExTYPE*)dlsym(py, "Py_InitializeEx");
        PyEvalSaveThreadTYPE* PyEval_SaveThread = (PyEvalSaveThreadTYPE*)dlsym(py, "PyEval_SaveThread");
        if (!Py_InitializeEx || !PyEval_SaveThread || !Py_FinalizeEx || !PyEval_RestoreThread) {
            fprintf(stderr, "host: libpython lacks the embedding API\n");
            return 3;
        }
        Py_InitializeEx(0);
        main_thread = PyEval_SaveThread(); /* release the GIL: the FMU takes it per call */
    }
    char path[4096], uri[4096];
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
    fmi2Component c = fmi2Instantiate("rotor", fmi2CoSimulation, "", uri, &callbacks, fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "host: fmi2Instantiate failed\n");
        return 4;
    }
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(fmi2EnterInitializationMode(c));
    CHECK(fmi2ExitInitializationMode(c));
    double t = 0.0, values[64];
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
    fflush(stdout);
    if (own) {
        PyEval_RestoreThread(main_thread);
        if (Py_FinalizeEx() != 0) fprintf(stderr, "host: Py_FinalizeEx reported an error\n");
    } else if (strcmp(mode, "fmu-dlclose") == 0) {
        dlclose(lib);
    }
    fprintf(stderr, "host: done\n");
    return 0;
}
