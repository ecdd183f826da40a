/* rotorsim's FMI 2.0 co-simulation backend: the binary of every FMU that rotorsim builds.
 *
 * It drives a pythonfmu ``Fmi2Slave`` subclass (the FMU's Python model, in the FMU's
 * resources) through ``fmi2_loader.py``, the Python half of this backend, which it runs
 * in the importing process's Python.  Written for rotorsim from the FMI 2.0 standard
 * (docs/fmu.md says what it does differently from pythonfmu's own binary and why).
 *
 * Rules it keeps, and why:
 *
 * - Python is found at run time.  If the process already has the Python C API in its
 *   global symbol scope (a Python importer: FMPy, libcosimpy), it uses that interpreter
 *   and never initialises or finalises it.  Otherwise (a C host) it loads the shared
 *   libpython recorded when the FMU was built (or $ROTORSIM_FMU_LIBPYTHON) with
 *   RTLD_GLOBAL, so that extension modules (numpy, scipy) find the C API, starts the
 *   interpreter once, and never finalises it: finalising Python after the static
 *   destructors of C++ extension modules have run (inside exit()) is what crashes
 *   pythonfmu's binary, and Python cannot be restarted in a process anyway.
 * - Only functions of CPython's stable ABI (limited API of 3.8+), resolved by name with
 *   dlsym, so one binary serves every Python 3 from 3.8 on (tested: 3.11 to 3.13); no
 *   Python headers are needed to build it.
 * - Every FMI function takes the GIL with PyGILState_Ensure/Release (importers such as
 *   libcosim call from worker threads) and calls the importer's logger after releasing
 *   it (a Python logger takes the GIL itself).
 * - C only: no static object has a destructor, nothing runs at library unload or exit.
 * - A Python exception becomes fmi2Error with one log message (the refusal's text, or
 *   the exception and its traceback for a bug); the instance keeps its references and
 *   stays usable, can be reset, restored from a saved state or freed.  fmi2Fatal is
 *   never returned.  Log messages of status warning and above always reach the logger;
 *   status OK ones only with debug logging on (loggingOn, fmi2SetDebugLogging).
 *
 * Build: python -m rotorsim.fmu.backend (the command, its flags and the check that the
 * shipped binary comes from this source are in rotorsim/fmu/backend.py).
 */
#define _GNU_SOURCE /* RTLD_DEFAULT, RTLD_NODELETE */
#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <wchar.h>

#ifndef ROTORSIM_FMI2_SOURCE_SHA256
#define ROTORSIM_FMI2_SOURCE_SHA256 "unknown"
#endif

/* The source hash in the binary: rotorsim.fmu.backend checks that the shipped binary
 * was compiled from the shipped source. */
__attribute__((used)) static const char BUILD_ID[] = "rotorsim-fmi2-backend source-sha256=" ROTORSIM_FMI2_SOURCE_SHA256;

/* Bind the dl functions to their oldest x86_64 symbol versions (glibc 2.34 gave them
 * new ones), so that the binary also loads on distributions older than glibc 2.34. */
#if defined(__x86_64__) && defined(__GLIBC__) && !defined(ROTORSIM_FMI2_NO_SYMVER)
__asm__(".symver dlopen,dlopen@GLIBC_2.2.5");
__asm__(".symver dlsym,dlsym@GLIBC_2.2.5");
__asm__(".symver dlerror,dlerror@GLIBC_2.2.5");
#endif

/* ---------------------------------------------------------------------------------------
 * FMI 2.0 types (fmi2TypesPlatform.h, fmi2FunctionTypes.h).  With -DROTORSIM_FMI2_HEADERS
 * the standard's own headers are used instead, and the compiler checks every function
 * below against the standard's prototypes (tests/test_fmu_c_host.py does that).
 * ------------------------------------------------------------------------------------ */
#ifdef ROTORSIM_FMI2_HEADERS
#include "fmi2Functions.h"
#define EXPORT
#else
#define EXPORT __attribute__((visibility("default")))
typedef void* fmi2Component;
typedef void* fmi2ComponentEnvironment;
typedef void* fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char* fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef void* (*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void*);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    const fmi2CallbackLogger logger;
    const fmi2CallbackAllocateMemory allocateMemory;
    const fmi2CallbackFreeMemory freeMemory;
    const fmi2StepFinished stepFinished;
    const fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;
#endif

/* ---------------------------------------------------------------------------------------
 * The Python C API, resolved at run time.  Every entry is a stable-ABI function; with
 * -DROTORSIM_FMI2_ABI_PROBE and Py_LIMITED_API set, the file includes Python.h and the
 * compiler checks each name and prototype against the limited API (the test does so
 * for the oldest and newest Python it supports).
 * ------------------------------------------------------------------------------------ */
#ifdef ROTORSIM_FMI2_ABI_PROBE
#include <Python.h>
#else
typedef struct _object PyObject;
typedef struct _ts PyThreadState;
typedef ssize_t Py_ssize_t;
typedef int PyGILState_STATE; /* an enum of two values in Python.h: int-sized */
#endif

#define PY_API(X)                                                                   \
    X(int, Py_IsInitialized, (void))                                                \
    X(void, Py_InitializeEx, (int))                                                 \
    X(const char*, Py_GetVersion, (void))                                           \
    X(wchar_t*, Py_DecodeLocale, (const char*, size_t*))                            \
    X(PyThreadState*, PyEval_SaveThread, (void))                                    \
    X(PyGILState_STATE, PyGILState_Ensure, (void))                                  \
    X(void, PyGILState_Release, (PyGILState_STATE))                                 \
    X(void, PyErr_Fetch, (PyObject**, PyObject**, PyObject**))                      \
    X(void, PyErr_NormalizeException, (PyObject**, PyObject**, PyObject**))         \
    X(void, PyErr_Clear, (void))                                                    \
    X(void, Py_IncRef, (PyObject*))                                                 \
    X(void, Py_DecRef, (PyObject*))                                                 \
    X(PyObject*, PyEval_GetBuiltins, (void))                                        \
    X(PyObject*, PyDict_New, (void))                                                \
    X(int, PyDict_SetItemString, (PyObject*, const char*, PyObject*))               \
    X(PyObject*, PyDict_GetItemString, (PyObject*, const char*))                    \
    X(PyObject*, PyObject_GetAttrString, (PyObject*, const char*))                  \
    X(PyObject*, PyObject_CallObject, (PyObject*, PyObject*))                       \
    X(int, PyObject_IsTrue, (PyObject*))                                            \
    X(PyObject*, PyTuple_New, (Py_ssize_t))                                         \
    X(int, PyTuple_SetItem, (PyObject*, Py_ssize_t, PyObject*))                     \
    X(PyObject*, PyBytes_FromStringAndSize, (const char*, Py_ssize_t))              \
    X(int, PyBytes_AsStringAndSize, (PyObject*, char**, Py_ssize_t*))               \
    X(PyObject*, PyFloat_FromDouble, (double))                                      \
    X(PyObject*, PyLong_FromLong, (long))

/* Optional: used if present.  Py_SetPythonHome is deprecated since 3.11 (PyConfig,
 * its replacement, is not in the stable ABI); without it a started Python computes
 * its home from the libpython's compiled-in prefix. */
#define PY_API_OPTIONAL(X) X(void, Py_SetPythonHome, (const wchar_t*))

static struct {
#define PY_FIELD(ret, name, args) ret(*name) args;
    PY_API(PY_FIELD)
    PY_API_OPTIONAL(PY_FIELD)
#undef PY_FIELD
} py;

#ifdef ROTORSIM_FMI2_ABI_PROBE
void rotorsim_fmi2_abi_probe(void);
void rotorsim_fmi2_abi_probe(void) {
#define PY_PROBE(ret, name, args) \
    {                             \
        ret(*p) args = &name;     \
        (void)p;                  \
    }
    PY_API(PY_PROBE)
    PY_API_OPTIONAL(PY_PROBE)
#undef PY_PROBE
}
#endif

/* ---------------------------------------------------------------------------------------
 * Small helpers
 * ------------------------------------------------------------------------------------ */
#define INSTANCE_MAGIC 0x526f7431u /* "Rot1" */
#define STATE_MAGIC 0x53746131u    /* "Sta1" */
#define MESSAGE_MAX 8192

typedef struct {
    char* data;
    size_t len, cap;
} Buffer;

static int buffer_add(Buffer* b, const void* data, size_t n) {
    if (b->len + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 256;
        while (cap < b->len + n + 1) cap *= 2;
        char* p = realloc(b->data, cap);
        if (!p) return -1;
        b->data = p;
        b->cap = cap;
    }
    memcpy(b->data + b->len, data, n);
    b->len += n;
    b->data[b->len] = '\0';
    return 0;
}

static void buffer_free(Buffer* b) {
    free(b->data);
    b->data = NULL;
    b->len = b->cap = 0;
}

static char* copy_string(const char* s) {
    size_t n = strlen(s) + 1;
    char* p = malloc(n);
    if (p) memcpy(p, s, n);
    return p;
}

/* ---------------------------------------------------------------------------------------
 * The instance and its log
 * ------------------------------------------------------------------------------------ */
typedef struct {
    unsigned magic;
    char* name;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    int logging_on;
    Buffer categories; /* enabled debug categories, each followed by '\0'; empty = all */
    Buffer log;        /* pending messages: status byte, category '\0', message '\0' */
    PyObject* instance; /* the loader's Instance (fmi2_loader.py) */
    PyObject* describe; /* the loader's describe(call, exception[, traceback]) */
    Buffer strings;     /* the values of the last fmi2GetString */
    const char** string_values;
    double last_time;
    int terminated; /* the model asked to stop (doStep returned False: fmi2Discard) */
} Instance;

typedef struct {
    unsigned magic;
    PyObject* object;
    Buffer bytes; /* the serialised state, once asked for */
    int serialised;
} State;

static Instance* instance_of(fmi2Component c) {
    Instance* in = (Instance*)c;
    return in && in->magic == INSTANCE_MAGIC ? in : NULL;
}

/* Queue a message (delivered by deliver_log once the GIL is released). */
static void queue_message(Instance* in, fmi2Status status, const char* category, const char* message) {
    unsigned char s = (unsigned char)status;
    buffer_add(&in->log, &s, 1);
    buffer_add(&in->log, category, strlen(category) + 1);
    buffer_add(&in->log, message, strlen(message) + 1);
}

static void queue_error(Instance* in, const char* fmt, ...) __attribute__((format(printf, 2, 3)));

static void queue_error(Instance* in, const char* fmt, ...) {
    char message[MESSAGE_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    queue_message(in, fmi2Error, "logStatusError", message);
}

static int category_enabled(const Instance* in, const char* category) {
    if (in->categories.len == 0) return 1;
    for (size_t i = 0; i < in->categories.len; i += strlen(in->categories.data + i) + 1) {
        const char* c = in->categories.data + i;
        if (strcmp(c, category) == 0 || strcmp(c, "logAll") == 0) return 1;
    }
    return 0;
}

/* Hand the queued messages to the importer's logger (without the GIL).  The logger's
 * message is a printf format: '%' is doubled so that no text is read as a directive. */
static void deliver_log(Instance* in) {
    size_t i = 0;
    while (i < in->log.len) {
        fmi2Status status = (fmi2Status)(unsigned char)in->log.data[i++];
        const char* category = in->log.data + i;
        i += strlen(category) + 1;
        const char* message = in->log.data + i;
        i += strlen(message) + 1;
        int wanted = status >= fmi2Warning || (in->logging_on && category_enabled(in, category));
        if (!wanted || !in->logger) continue;
        Buffer escaped = {0};
        for (const char* p = message; *p; p++) {
            if (*p == '%') buffer_add(&escaped, "%", 1);
            buffer_add(&escaped, p, 1);
        }
        in->logger(in->environment, in->name, status, category, escaped.data ? escaped.data : "");
        buffer_free(&escaped);
    }
    in->log.len = 0;
}

/* Move the model's log queue (the loader's take_log(): the same records as
 * bytes) into the instance's pending messages.  Called with the GIL held. */
static void drain_model_log(Instance* in) {
    if (!in->instance) return;
    PyObject* m = py.PyObject_GetAttrString(in->instance, "take_log");
    PyObject* r = m ? py.PyObject_CallObject(m, NULL) : NULL;
    char* data;
    Py_ssize_t n;
    if (r && py.PyBytes_AsStringAndSize(r, &data, &n) == 0) buffer_add(&in->log, data, (size_t)n);
    else py.PyErr_Clear();
    py.Py_DecRef(r);
    py.Py_DecRef(m);
}

/* The current Python exception as one error message: the loader's describe() gives the
 * refusal's text, or the exception with its traceback.  Called with the GIL held. */
static void queue_exception(Instance* in, const char* call) {
    PyObject *type = NULL, *value = NULL, *traceback = NULL;
    py.PyErr_Fetch(&type, &value, &traceback);
    drain_model_log(in); /* what the model logged comes before the error */
    if (!type) {
        queue_error(in, "%s failed without a Python exception", call);
        return;
    }
    py.PyErr_NormalizeException(&type, &value, &traceback);
    PyObject* text = NULL;
    if (in->describe && value) {
        PyObject* args = py.PyTuple_New(traceback ? 3 : 2);
        if (args) {
            py.PyTuple_SetItem(args, 0, py.PyBytes_FromStringAndSize(call, (Py_ssize_t)strlen(call)));
            py.Py_IncRef(value);
            py.PyTuple_SetItem(args, 1, value);
            if (traceback) {
                py.Py_IncRef(traceback);
                py.PyTuple_SetItem(args, 2, traceback);
            }
            text = py.PyObject_CallObject(in->describe, args);
            py.Py_DecRef(args);
        }
    }
    char* data;
    Py_ssize_t n;
    if (text && py.PyBytes_AsStringAndSize(text, &data, &n) == 0) {
        queue_message(in, fmi2Error, "logStatusError", data);
    } else {
        py.PyErr_Clear();
        queue_error(in, "%s failed with a Python exception that could not be described", call);
    }
    py.Py_DecRef(text);
    py.Py_DecRef(type);
    py.Py_DecRef(value);
    py.Py_DecRef(traceback);
}

/* inst.<method>(*args): a new reference, or NULL with the error queued.  Steals args. */
static PyObject* call_method(Instance* in, const char* call, const char* method, PyObject* args) {
    PyObject* result = NULL;
    PyObject* m = py.PyObject_GetAttrString(in->instance, method);
    if (m) result = py.PyObject_CallObject(m, args);
    py.Py_DecRef(m);
    py.Py_DecRef(args);
    if (!result) queue_exception(in, call);
    return result;
}

/* A tuple of n new references (NULL items allowed: the tuple is then discarded). */
static PyObject* make_args(int n, PyObject* a, PyObject* b, PyObject* c) {
    PyObject* items[3] = {a, b, c};
    int ok = 1;
    for (int i = 0; i < n; i++) ok = ok && items[i];
    PyObject* t = ok ? py.PyTuple_New(n) : NULL;
    for (int i = 0; i < n; i++) {
        if (t) py.PyTuple_SetItem(t, i, items[i]);
        else py.Py_DecRef(items[i]);
    }
    return t;
}

static PyObject* bytes_of(const void* data, size_t n) {
    return py.PyBytes_FromStringAndSize((const char*)data, (Py_ssize_t)n);
}

/* ---------------------------------------------------------------------------------------
 * Finding and, for C hosts, starting Python
 * ------------------------------------------------------------------------------------ */
typedef struct {
    char guid[128];
    char libpython[4096];
    char home[4096];
    char stdlib[4096];
} Config;

static pthread_mutex_t python_lock = PTHREAD_MUTEX_INITIALIZER;
static int python_found;   /* py is filled */
static int python_started; /* this library started the interpreter (it never ends it) */

/* resources/fmi2_backend.cfg: key=value lines written by the build. */
static int read_config(const char* resources, Config* cfg, char* err, size_t errlen) {
    char path[4200], line[4200];
    memset(cfg, 0, sizeof *cfg);
    snprintf(path, sizeof path, "%s/fmi2_backend.cfg", resources);
    FILE* f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "cannot read %s: the FMU's resources are incomplete or the resource location is wrong", path);
        return -1;
    }
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = '\0';
        char* eq = strchr(line, '=');
        if (!eq) continue;
        *eq = '\0';
        const char* value = eq + 1;
        char* target = strcmp(line, "guid") == 0        ? cfg->guid
                       : strcmp(line, "libpython") == 0 ? cfg->libpython
                       : strcmp(line, "home") == 0      ? cfg->home
                       : strcmp(line, "stdlib") == 0    ? cfg->stdlib
                                                        : NULL;
        size_t size = target == cfg->guid ? sizeof cfg->guid : sizeof cfg->libpython;
        if (target) snprintf(target, size, "%s", value);
    }
    fclose(f);
    return 0;
}

static int resolve_python(void* handle, char* err, size_t errlen) {
#define PY_RESOLVE(ret, name, args)                                                                  \
    *(void**)(&py.name) = dlsym(handle, #name);                                                     \
    if (!py.name) {                                                                                  \
        snprintf(err, errlen, "the Python in this process lacks the C API function %s", #name);     \
        return -1;                                                                                   \
    }
    PY_API(PY_RESOLVE)
#undef PY_RESOLVE
    *(void**)(&py.Py_SetPythonHome) = dlsym(handle, "Py_SetPythonHome");
    return 0;
}

/* Make py usable and Python initialised; sets err on failure.  Runs once per load of
 * this library (under python_lock: two instances may be created on two threads). */
static int ensure_python(const Config* cfg, char* err, size_t errlen) {
    int rc = 0;
    pthread_mutex_lock(&python_lock);
    if (python_found) goto done;
    void* handle = RTLD_DEFAULT;
    int recorded = 1; /* the libpython is the one recorded at build time */
    if (!dlsym(RTLD_DEFAULT, "Py_IsInitialized") || !dlsym(RTLD_DEFAULT, "PyGILState_Ensure")) {
        /* No Python in the global scope: a C host.  Load libpython for the whole process
         * (extension modules resolve the C API globally) and keep it loaded. */
        const char* lib = getenv("ROTORSIM_FMU_LIBPYTHON");
        if (lib && *lib) recorded = 0;
        else lib = cfg->libpython;
        if (!*lib) {
            snprintf(err, errlen,
                     "this process has no Python, and the FMU was built by a Python without a shared libpython "
                     "(it was not configured with --enable-shared): set ROTORSIM_FMU_LIBPYTHON to the path of a "
                     "libpython3.x.so whose Python has rotorsim installed");
            rc = -1;
            goto done;
        }
        handle = dlopen(lib, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE);
        if (!handle) {
            const char* why = dlerror();
            snprintf(err, errlen,
                     "this process has no Python and the FMU cannot load %s%s: %s. Set ROTORSIM_FMU_LIBPYTHON to the "
                     "path of a libpython3.x.so whose Python has rotorsim installed",
                     lib, recorded ? " (the libpython of the Python that built it)" : " ($ROTORSIM_FMU_LIBPYTHON)",
                     why ? why : "unknown error");
            rc = -1;
            goto done;
        }
    }
    if (resolve_python(handle, err, errlen) != 0) {
        rc = -1;
        goto done;
    }
    const char* version = py.Py_GetVersion();
    int major = 0, minor = 0;
    if (sscanf(version, "%d.%d", &major, &minor) != 2 || major != 3 || minor < 8) {
        snprintf(err, errlen, "the Python in this process is %.40s; the FMU needs Python 3.8 or newer", version);
        rc = -1;
        goto done;
    }
    if (!py.Py_IsInitialized()) {
        if (!getenv("PYTHONHOME") && recorded && cfg->home[0]) {
            /* The home of the Python that built the FMU, so that a relocatable Python
             * finds its standard library; checked first, since Python aborts the
             * process when it cannot find it. */
            char os_py[4200];
            snprintf(os_py, sizeof os_py, "%s/os.py", cfg->stdlib);
            FILE* probe = fopen(os_py, "r"); /* fopen, not stat: stat needs glibc 2.33 */
            if (probe) fclose(probe);
            if (!probe) {
                snprintf(err, errlen,
                         "cannot start Python: its standard library %s (recorded when the FMU was built) is missing; "
                         "set PYTHONHOME, or ROTORSIM_FMU_LIBPYTHON and PYTHONHOME, to a Python with rotorsim installed",
                         cfg->stdlib);
                rc = -1;
                goto done;
            }
            wchar_t* home = py.Py_SetPythonHome ? py.Py_DecodeLocale(cfg->home, NULL) : NULL;
            if (home) py.Py_SetPythonHome(home); /* Python keeps the pointer: never freed */
        }
        py.Py_InitializeEx(0); /* no signal handlers: the host owns the signals */
        py.PyEval_SaveThread(); /* release the GIL; every FMI call takes it */
        python_started = 1;
    }
    python_found = 1;
done:
    pthread_mutex_unlock(&python_lock);
    return rc;
}

/* "file:///a/b%20c/resources" (or file:/..., file://localhost/..., or a plain path)
 * -> "/a/b c/resources"; NULL with err set if the URI is not a local file URI. */
static char* resource_path(const char* uri, char* err, size_t errlen) {
    if (!uri || !*uri) {
        snprintf(err, errlen, "fmuResourceLocation is empty; it must be the file URI of the FMU's resources folder");
        return NULL;
    }
    const char* p = uri;
    if (strncmp(p, "file:", 5) == 0) {
        p += 5;
        if (p[0] == '/' && p[1] == '/') {
            p += 2;
            if (strncmp(p, "localhost/", 10) == 0) p += 9;
            else if (*p != '/') {
                snprintf(err, errlen, "fmuResourceLocation %s names a remote host; only local file URIs are supported", uri);
                return NULL;
            }
        }
    } else if (*p != '/') {
        snprintf(err, errlen, "fmuResourceLocation %s is not a file URI (file:///...)", uri);
        return NULL;
    }
    size_t n = strlen(p);
    char* out = malloc(n + 1);
    if (!out) return NULL;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        if (p[i] == '%') {
            char hex[3] = {i + 1 < n ? p[i + 1] : 0, i + 2 < n ? p[i + 2] : 0, 0};
            char* end;
            long v = strtol(hex, &end, 16);
            if (!hex[0] || !hex[1] || *end || v == 0) {
                snprintf(err, errlen, "fmuResourceLocation %s has an invalid escape %%%s", uri, hex);
                free(out);
                return NULL;
            }
            out[k++] = (char)v;
            i += 2;
        } else {
            out[k++] = p[i];
        }
    }
    while (k > 1 && out[k - 1] == '/') k--;
    out[k] = '\0';
    return out;
}

/* Run fmi2_loader.py from the resources in a fresh namespace (it is never put in
 * sys.modules, so that FMUs built by different rotorsim versions do not share it).  The
 * bootstrap's describe() reports a failure to read the loader; the loader replaces it. */
static const char BOOTSTRAP[] =
    "__name__ = 'rotorsim_fmi2_loader'\n"
    "def describe(call, exc, tb=None):\n"
    "    return ('%s: %s: %s' % (call.decode(), type(exc).__name__, exc)).encode('utf-8', 'replace')\n"
    "import os as _os\n"
    "__file__ = _os.path.join(_os.fsdecode(_resources), 'fmi2_loader.py')\n"
    "with open(__file__, 'rb') as _f:\n"
    "    exec(compile(_f.read(), __file__, 'exec'), globals())\n";

static PyObject* run_loader(Instance* in, const char* resources) {
    PyObject* builtins = py.PyEval_GetBuiltins(); /* borrowed */
    PyObject* exec = builtins ? py.PyDict_GetItemString(builtins, "exec") : NULL; /* borrowed */
    PyObject* ns = py.PyDict_New();
    if (!exec || !ns) {
        py.Py_DecRef(ns);
        queue_error(in, "fmi2Instantiate: the Python in this process has no builtins");
        return NULL;
    }
    PyObject* path = bytes_of(resources, strlen(resources));
    int ok = path && py.PyDict_SetItemString(ns, "__builtins__", builtins) == 0 &&
             py.PyDict_SetItemString(ns, "_resources", path) == 0;
    py.Py_DecRef(path);
    PyObject* result = NULL;
    if (ok) {
        py.Py_IncRef(ns);
        result = py.PyObject_CallObject(exec, make_args(2, bytes_of(BOOTSTRAP, sizeof BOOTSTRAP - 1), ns, NULL));
    }
    if (!result) {
        PyObject* describe = py.PyDict_GetItemString(ns, "describe"); /* borrowed: the bootstrap's */
        if (describe) py.Py_IncRef(describe);
        in->describe = describe;
        queue_exception(in, "fmi2Instantiate (running fmi2_loader.py)");
        py.Py_DecRef(in->describe);
        in->describe = NULL;
        py.Py_DecRef(ns);
        return NULL;
    }
    py.Py_DecRef(result);
    return ns;
}

/* ---------------------------------------------------------------------------------------
 * Entering and leaving an FMI call on an instance: take the GIL, and at the end move the
 * model's log into the queue, release the GIL and hand the messages to the logger.
 * ------------------------------------------------------------------------------------ */
static Instance* enter(fmi2Component c, PyGILState_STATE* gil) {
    Instance* in = instance_of(c);
    if (in) *gil = py.PyGILState_Ensure();
    return in;
}

static fmi2Status leave(Instance* in, PyGILState_STATE gil, fmi2Status status) {
    drain_model_log(in);
    py.PyGILState_Release(gil);
    deliver_log(in);
    return status;
}

/* A call whose Python result is only success or failure. */
static fmi2Status simple_call(fmi2Component c, const char* call, const char* method, int nargs, double a, double b) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    PyObject* args = nargs ? make_args(nargs, py.PyFloat_FromDouble(a), nargs > 1 ? py.PyFloat_FromDouble(b) : NULL, NULL)
                           : NULL;
    PyObject* r = call_method(in, call, method, args);
    fmi2Status status = r ? fmi2OK : fmi2Error;
    py.Py_DecRef(r);
    return leave(in, gil, status);
}

/* ---------------------------------------------------------------------------------------
 * FMI 2.0: common functions
 * ------------------------------------------------------------------------------------ */
EXPORT const char* fmi2GetTypesPlatform(void) { return "default"; }

EXPORT const char* fmi2GetVersion(void) { return "2.0"; }

static void free_instance_memory(Instance* in) {
    in->magic = 0;
    buffer_free(&in->categories);
    buffer_free(&in->log);
    buffer_free(&in->strings);
    free(in->string_values);
    free(in->name);
    free(in);
}

EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                     fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                                     fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance* in = calloc(1, sizeof *in);
    if (!in) return NULL;
    in->magic = INSTANCE_MAGIC;
    in->name = copy_string(instanceName && *instanceName ? instanceName : "(unnamed)");
    if (functions) { /* copied: the importer need not keep the struct alive */
        in->logger = functions->logger;
        in->environment = functions->componentEnvironment;
    }
    in->logging_on = loggingOn == fmi2True;
    in->last_time = NAN;
    char err[MESSAGE_MAX] = "";
    char* resources = NULL;
    Config cfg;
    int ok = 0;
    if (!in->name) {
        snprintf(err, sizeof err, "out of memory");
    } else if (!instanceName || !*instanceName) {
        snprintf(err, sizeof err, "instanceName must be a non-empty string");
    } else if (fmuType != fmi2CoSimulation) {
        snprintf(err, sizeof err, "this FMU supports co-simulation only (fmuType fmi2CoSimulation), not model exchange");
    } else if ((resources = resource_path(fmuResourceLocation, err, sizeof err)) == NULL) {
        if (!err[0]) snprintf(err, sizeof err, "out of memory");
    } else if (read_config(resources, &cfg, err, sizeof err) != 0) {
        /* err is set */
    } else if (!fmuGUID || strcmp(fmuGUID, cfg.guid) != 0) {
        snprintf(err, sizeof err, "fmuGUID %s does not match this FMU's guid %s (in its modelDescription.xml)",
                 fmuGUID ? fmuGUID : "(null)", cfg.guid);
    } else if (ensure_python(&cfg, err, sizeof err) == 0) {
        ok = 1;
    }
    if (!ok) {
        queue_error(in, "fmi2Instantiate: %s", err);
        deliver_log(in);
        free(resources);
        free_instance_memory(in);
        return NULL;
    }
    PyGILState_STATE gil = py.PyGILState_Ensure();
    PyObject* ns = run_loader(in, resources);
    if (ns) {
        PyObject* describe = py.PyDict_GetItemString(ns, "describe");  /* borrowed */
        PyObject* open = py.PyDict_GetItemString(ns, "open_instance"); /* borrowed */
        if (describe && open) {
            py.Py_IncRef(describe);
            in->describe = describe;
            PyObject* args = py.PyTuple_New(5);
            if (args) {
                py.PyTuple_SetItem(args, 0, bytes_of(resources, strlen(resources)));
                py.PyTuple_SetItem(args, 1, bytes_of(in->name, strlen(in->name)));
                py.PyTuple_SetItem(args, 2, py.PyLong_FromLong(visible == fmi2True));
                py.PyTuple_SetItem(args, 3, py.PyLong_FromLong(python_started));
                py.PyTuple_SetItem(args, 4, py.PyLong_FromLong(in->logging_on));
                in->instance = py.PyObject_CallObject(open, args);
                py.Py_DecRef(args);
            }
            if (!in->instance) queue_exception(in, "fmi2Instantiate");
        } else {
            queue_error(in, "fmi2Instantiate: fmi2_loader.py defines no open_instance or describe");
        }
        py.Py_DecRef(ns);
    }
    drain_model_log(in);
    if (!in->instance) {
        py.Py_DecRef(in->describe);
        in->describe = NULL;
    }
    py.PyGILState_Release(gil);
    deliver_log(in);
    free(resources);
    if (!in->instance) {
        free_instance_memory(in);
        return NULL;
    }
    return in;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return;
    py.Py_DecRef(call_method(in, "fmi2FreeInstance", "free", NULL));
    drain_model_log(in);
    py.Py_DecRef(in->instance);
    py.Py_DecRef(in->describe);
    in->instance = in->describe = NULL;
    py.PyGILState_Release(gil);
    deliver_log(in);
    free_instance_memory(in);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                                      const fmi2String categories[]) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    if (nCategories > 0 && !categories) {
        queue_error(in, "fmi2SetDebugLogging: nCategories is %zu but categories is NULL", nCategories);
        return leave(in, gil, fmi2Error);
    }
    Buffer list = {0};
    for (size_t i = 0; i < nCategories; i++) {
        const char* s = categories[i] ? categories[i] : "";
        buffer_add(&list, s, strlen(s) + 1);
    }
    PyObject* r = call_method(in, "fmi2SetDebugLogging", "check_categories",
                              make_args(1, bytes_of(list.data ? list.data : "", list.len), NULL, NULL));
    fmi2Status status = fmi2Error;
    if (r) { /* categories known: take the new settings */
        status = fmi2OK;
        in->logging_on = loggingOn == fmi2True;
        buffer_free(&in->categories);
        in->categories = list;
        list.data = NULL;
        py.Py_DecRef(r);
    }
    buffer_free(&list);
    return leave(in, gil, status);
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                      fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    PyObject* args = py.PyTuple_New(5);
    if (args) {
        py.PyTuple_SetItem(args, 0, py.PyFloat_FromDouble(startTime));
        py.PyTuple_SetItem(args, 1, py.PyLong_FromLong(stopTimeDefined == fmi2True));
        py.PyTuple_SetItem(args, 2, py.PyFloat_FromDouble(stopTime));
        py.PyTuple_SetItem(args, 3, py.PyLong_FromLong(toleranceDefined == fmi2True));
        py.PyTuple_SetItem(args, 4, py.PyFloat_FromDouble(tolerance));
    }
    PyObject* r = call_method(in, "fmi2SetupExperiment", "setup_experiment", args);
    fmi2Status status = r ? fmi2OK : fmi2Error;
    if (r) in->last_time = startTime;
    py.Py_DecRef(r);
    return leave(in, gil, status);
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return simple_call(c, "fmi2EnterInitializationMode", "enter_initialization_mode", 0, 0, 0);
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return simple_call(c, "fmi2ExitInitializationMode", "exit_initialization_mode", 0, 0, 0);
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return simple_call(c, "fmi2Terminate", "terminate", 0, 0, 0); }

EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    fmi2Status status = simple_call(c, "fmi2Reset", "reset", 0, 0, 0);
    Instance* in = instance_of(c);
    if (in && status == fmi2OK) {
        in->terminated = 0;
        in->last_time = NAN;
    }
    return status;
}

/* ---------------------------------------------------------------------------------------
 * Getting and setting variables: value references and values cross as bytes (arrays
 * of C unsigned int, double and int; strings '\0'-separated).
 * ------------------------------------------------------------------------------------ */
static fmi2Status get_values(fmi2Component c, const char* call, const char* method, const fmi2ValueReference vr[],
                             size_t nvr, void* values, size_t item) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    if (nvr == 0) return leave(in, gil, fmi2OK);
    if (!vr || !values) {
        queue_error(in, "%s: vr or value is NULL for %zu variables", call, nvr);
        return leave(in, gil, fmi2Error);
    }
    PyObject* r = call_method(in, call, method, make_args(1, bytes_of(vr, nvr * sizeof *vr), NULL, NULL));
    fmi2Status status = fmi2Error;
    char* data;
    Py_ssize_t n;
    if (r && py.PyBytes_AsStringAndSize(r, &data, &n) == 0) {
        if ((size_t)n == nvr * item) {
            memcpy(values, data, (size_t)n);
            status = fmi2OK;
        } else {
            queue_error(in, "%s: the model returned %zd bytes for %zu values", call, n, nvr);
        }
    } else if (r) {
        py.PyErr_Clear();
        queue_error(in, "%s: the model did not return bytes", call);
    }
    py.Py_DecRef(r);
    return leave(in, gil, status);
}

static fmi2Status set_values(fmi2Component c, const char* call, const char* method, const fmi2ValueReference vr[],
                             size_t nvr, const void* values, size_t item) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    if (nvr == 0) return leave(in, gil, fmi2OK);
    if (!vr || !values) {
        queue_error(in, "%s: vr or value is NULL for %zu variables", call, nvr);
        return leave(in, gil, fmi2Error);
    }
    PyObject* r = call_method(in, call, method,
                              make_args(2, bytes_of(vr, nvr * sizeof *vr), bytes_of(values, nvr * item), NULL));
    fmi2Status status = r ? fmi2OK : fmi2Error;
    py.Py_DecRef(r);
    return leave(in, gil, status);
}

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return get_values(c, "fmi2GetReal", "get_real", vr, nvr, value, sizeof(fmi2Real));
}

EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    return get_values(c, "fmi2GetInteger", "get_integer", vr, nvr, value, sizeof(fmi2Integer));
}

EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    return get_values(c, "fmi2GetBoolean", "get_boolean", vr, nvr, value, sizeof(fmi2Boolean));
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return set_values(c, "fmi2SetReal", "set_real", vr, nvr, value, sizeof(fmi2Real));
}

EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    return set_values(c, "fmi2SetInteger", "set_integer", vr, nvr, value, sizeof(fmi2Integer));
}

EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    return set_values(c, "fmi2SetBoolean", "set_boolean", vr, nvr, value, sizeof(fmi2Boolean));
}

/* The returned strings stay valid until the next fmi2GetString or fmi2FreeInstance. */
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    if (nvr == 0) return leave(in, gil, fmi2OK);
    if (!vr || !value) {
        queue_error(in, "fmi2GetString: vr or value is NULL for %zu variables", nvr);
        return leave(in, gil, fmi2Error);
    }
    PyObject* r = call_method(in, "fmi2GetString", "get_string", make_args(1, bytes_of(vr, nvr * sizeof *vr), NULL, NULL));
    fmi2Status status = fmi2Error;
    char* data;
    Py_ssize_t n;
    if (r && py.PyBytes_AsStringAndSize(r, &data, &n) == 0) {
        const char** ptrs = realloc(in->string_values, nvr * sizeof *ptrs);
        in->strings.len = 0;
        if (ptrs && buffer_add(&in->strings, data, (size_t)n) == 0) {
            in->string_values = ptrs;
            size_t k = 0, i = 0;
            while (k < nvr && i < (size_t)n) { /* n strings, each ending in '\0' */
                ptrs[k++] = in->strings.data + i;
                i += strlen(in->strings.data + i) + 1;
            }
            if (k == nvr) {
                for (k = 0; k < nvr; k++) value[k] = ptrs[k];
                status = fmi2OK;
            } else {
                queue_error(in, "fmi2GetString: the model returned %zu strings for %zu variables", k, nvr);
            }
        } else {
            if (ptrs) in->string_values = ptrs;
            queue_error(in, "fmi2GetString: out of memory");
        }
    } else if (r) {
        py.PyErr_Clear();
        queue_error(in, "fmi2GetString: the model did not return bytes");
    }
    py.Py_DecRef(r);
    return leave(in, gil, status);
}

EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    if (nvr == 0) return leave(in, gil, fmi2OK);
    if (!vr || !value) {
        queue_error(in, "fmi2SetString: vr or value is NULL for %zu variables", nvr);
        return leave(in, gil, fmi2Error);
    }
    Buffer joined = {0};
    for (size_t i = 0; i < nvr; i++) {
        if (!value[i]) {
            queue_error(in, "fmi2SetString: value[%zu] (value reference %u) is NULL; pass \"\" for an empty string", i, vr[i]);
            buffer_free(&joined);
            return leave(in, gil, fmi2Error);
        }
        buffer_add(&joined, value[i], strlen(value[i]) + 1);
    }
    PyObject* r = call_method(in, "fmi2SetString", "set_string",
                              make_args(2, bytes_of(vr, nvr * sizeof *vr), bytes_of(joined.data, joined.len), NULL));
    buffer_free(&joined);
    fmi2Status status = r ? fmi2OK : fmi2Error;
    py.Py_DecRef(r);
    return leave(in, gil, status);
}

/* ---------------------------------------------------------------------------------------
 * FMU states: a State holds the model's state object (a Python reference) and, once
 * asked for, its serialised bytes.
 * ------------------------------------------------------------------------------------ */
static State* state_of(Instance* in, const char* call, fmi2FMUstate s) {
    State* st = (State*)s;
    if (!st || st->magic != STATE_MAGIC) {
        queue_error(in, "%s: the FMU state is NULL or was not made by this FMU (or was freed)", call);
        return NULL;
    }
    return st;
}

/* Put a new state object into *FMUstate: reuse the state there if there is one. */
static fmi2Status store_state(Instance* in, fmi2FMUstate* FMUstate, PyObject* object) {
    State* st = *FMUstate ? (State*)*FMUstate : NULL;
    if (st && st->magic != STATE_MAGIC) st = NULL;
    if (!st) {
        st = calloc(1, sizeof *st);
        if (!st) {
            py.Py_DecRef(object);
            queue_error(in, "out of memory for an FMU state");
            return fmi2Error;
        }
        st->magic = STATE_MAGIC;
    }
    py.Py_DecRef(st->object);
    st->object = object;
    st->bytes.len = 0;
    st->serialised = 0;
    *FMUstate = st;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    if (!FMUstate) {
        queue_error(in, "fmi2GetFMUstate: FMUstate is NULL");
        return leave(in, gil, fmi2Error);
    }
    PyObject* r = call_method(in, "fmi2GetFMUstate", "get_state", NULL);
    return leave(in, gil, r ? store_state(in, FMUstate, r) : fmi2Error);
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    State* st = state_of(in, "fmi2SetFMUstate", FMUstate);
    if (!st) return leave(in, gil, fmi2Error);
    py.Py_IncRef(st->object);
    PyObject* r = call_method(in, "fmi2SetFMUstate", "set_state", make_args(1, st->object, NULL, NULL));
    fmi2Status status = r ? fmi2OK : fmi2Error;
    if (r) in->terminated = 0;
    py.Py_DecRef(r);
    return leave(in, gil, status);
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    if (!FMUstate || !*FMUstate) return leave(in, gil, fmi2OK); /* nothing to free */
    State* st = state_of(in, "fmi2FreeFMUstate", *FMUstate);
    if (!st) return leave(in, gil, fmi2Error);
    py.Py_DecRef(st->object);
    buffer_free(&st->bytes);
    st->magic = 0;
    free(st);
    *FMUstate = NULL;
    return leave(in, gil, fmi2OK);
}

/* Serialise st once (the size query and the copy must agree). */
static int serialise(Instance* in, const char* call, State* st) {
    if (st->serialised) return 0;
    py.Py_IncRef(st->object);
    PyObject* r = call_method(in, call, "serialize", make_args(1, st->object, NULL, NULL));
    char* data;
    Py_ssize_t n;
    int rc = -1;
    if (r && py.PyBytes_AsStringAndSize(r, &data, &n) == 0) {
        st->bytes.len = 0;
        if (buffer_add(&st->bytes, data, (size_t)n) == 0) {
            st->serialised = 1;
            rc = 0;
        } else {
            queue_error(in, "%s: out of memory", call);
        }
    } else if (r) {
        py.PyErr_Clear();
        queue_error(in, "%s: the model's serialised state is not bytes", call);
    }
    py.Py_DecRef(r);
    return rc;
}

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t* size) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    State* st = state_of(in, "fmi2SerializedFMUstateSize", FMUstate);
    if (!st || !size) {
        if (st) queue_error(in, "fmi2SerializedFMUstateSize: size is NULL");
        return leave(in, gil, fmi2Error);
    }
    if (serialise(in, "fmi2SerializedFMUstateSize", st) != 0) return leave(in, gil, fmi2Error);
    *size = st->bytes.len;
    return leave(in, gil, fmi2OK);
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    State* st = state_of(in, "fmi2SerializeFMUstate", FMUstate);
    if (!st) return leave(in, gil, fmi2Error);
    if (serialise(in, "fmi2SerializeFMUstate", st) != 0) return leave(in, gil, fmi2Error);
    if (!serializedState || size < st->bytes.len) {
        queue_error(in, "fmi2SerializeFMUstate: the buffer holds %zu bytes, the state needs %zu (fmi2SerializedFMUstateSize)",
                    serializedState ? size : 0, st->bytes.len);
        return leave(in, gil, fmi2Error);
    }
    memcpy(serializedState, st->bytes.data, st->bytes.len);
    return leave(in, gil, fmi2OK);
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                          fmi2FMUstate* FMUstate) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    if (!FMUstate || (!serializedState && size)) {
        queue_error(in, "fmi2DeSerializeFMUstate: FMUstate or serializedState is NULL");
        return leave(in, gil, fmi2Error);
    }
    PyObject* r = call_method(in, "fmi2DeSerializeFMUstate", "deserialize",
                              make_args(1, bytes_of(serializedState ? serializedState : "", size), NULL, NULL));
    return leave(in, gil, r ? store_state(in, FMUstate, r) : fmi2Error);
}

/* ---------------------------------------------------------------------------------------
 * What this FMU does not provide (its modelDescription says so)
 * ------------------------------------------------------------------------------------ */
static fmi2Status not_provided(fmi2Component c, fmi2Status status, const char* what) {
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    queue_message(in, status, status == fmi2Error ? "logStatusError" : "logStatusDiscard", what);
    return leave(in, gil, status);
}

EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                               const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                               const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    return not_provided(c, fmi2Error,
                        "fmi2GetDirectionalDerivative: not provided by this FMU (providesDirectionalDerivative=false)");
}

EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                              const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return not_provided(c, fmi2Error,
                        "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false): inputs are held over a step");
}

EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                               const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return not_provided(c, fmi2Error, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder=0)");
}

/* ---------------------------------------------------------------------------------------
 * Co-simulation
 * ------------------------------------------------------------------------------------ */
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                             fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    PyGILState_STATE gil;
    Instance* in = enter(c, &gil);
    if (!in) return fmi2Error;
    PyObject* r = call_method(in, "fmi2DoStep", "do_step",
                              make_args(2, py.PyFloat_FromDouble(currentCommunicationPoint),
                                        py.PyFloat_FromDouble(communicationStepSize), NULL));
    fmi2Status status = fmi2Error;
    if (r) {
        int done = py.PyObject_IsTrue(r);
        if (done < 0) {
            queue_exception(in, "fmi2DoStep");
        } else if (done) {
            status = fmi2OK;
            in->last_time = currentCommunicationPoint + communicationStepSize;
        } else { /* the model asks to stop here: fmi2Discard, fmi2Terminated is true */
            status = fmi2Discard;
            in->terminated = 1;
            in->last_time = currentCommunicationPoint;
        }
        py.Py_DecRef(r);
    }
    return leave(in, gil, status);
}

EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    return not_provided(c, fmi2Error, "fmi2CancelStep: fmi2DoStep runs to its end (it never returns fmi2Pending)");
}

EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value) {
    (void)s, (void)value;
    return not_provided(c, fmi2Discard, "fmi2GetStatus: no status to report: fmi2DoStep never returns fmi2Pending");
}

EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
    Instance* in = instance_of(c);
    if (in && s == fmi2LastSuccessfulTime && value) {
        *value = in->last_time;
        return fmi2OK;
    }
    return not_provided(c, fmi2Discard, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is available");
}

EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* value) {
    (void)s, (void)value;
    return not_provided(c, fmi2Discard, "fmi2GetIntegerStatus: no integer status is defined");
}

EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
    Instance* in = instance_of(c);
    if (in && s == fmi2Terminated && value) {
        *value = in->terminated ? fmi2True : fmi2False;
        return fmi2OK;
    }
    return not_provided(c, fmi2Discard, "fmi2GetBooleanStatus: only fmi2Terminated is available");
}

EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value) {
    (void)s, (void)value;
    return not_provided(c, fmi2Discard, "fmi2GetStringStatus: no status to report: fmi2DoStep never returns fmi2Pending");
}
