/* The FMI 2.0 co-simulation interface of the standalone rotor FMU.  Part of rotorsim (MIT licence).
 *
 * Variables come from the generated table RS_MODEL.variables (value reference = index), the
 * same list as the pythonfmu FMU's (rotorsim.fmuspec).  Every refused call returns fmi2Error
 * with a logged message and leaves the instance as it was; nothing is written to stdout;
 * all memory is allocated in fmi2Instantiate, fmi2ExitInitializationMode and the FMU-state
 * functions, none in fmi2DoStep.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rs_engine.h"
#include "rs_fmi2.h"
#include "rs_model.h"

enum { PH_INSTANTIATED, PH_INITIALIZATION, PH_STEPPING, PH_TERMINATED };
static const char* PHASE_NAMES[] = {"instantiated", "initialization", "stepping", "terminated"};

typedef struct {
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    char* name;
    int logging;
    int phase;
    double start_time;
    double* reals;    /* value per value reference (Real variables) */
    int* ints;        /* Integer and Boolean */
    char** strings;   /* String */
    rs_engine* engine;
    double *forces, *y, *z, *fy, *fz; /* engine inputs and outputs */
    double spin[3];
    int vr_speed, vr_accel, vr_torque, *vr_force; /* value references by role (-1: none) */
    char msg[600];
} instance;

typedef struct {
    uint32_t magic;
    int phase;
    double start_time;
    double* reals;
    int* ints;
    char** strings;
    size_t snap_size;
    double* snapshot; /* NULL before initialisation */
} fmu_state;

#define STATE_MAGIC 0x52534653u /* "RSFS" */
#define SERIAL_VERSION 1u

static const rs_model* const MODEL = &RS_MODEL;

/* ------------------------------------------------------------------------------------------ */
static void logmsg(instance* c, fmi2Status status, const char* category, const char* fmt, ...) {
    if (!c || !c->logger) return;
    if (status < fmi2Error && !c->logging) return;
    char text[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    for (char* p = text; *p; p++) /* the message is passed as a format string: no conversions in it */
        if (*p == '%') *p = '#';
    c->logger(c->env, c->name ? c->name : "", status, category, text);
}

#define FAIL(c, ...)                                             \
    do {                                                         \
        logmsg((c), fmi2Error, "logStatusError", __VA_ARGS__);   \
        return fmi2Error;                                        \
    } while (0)

static char* dup(const char* s) {
    size_t n = strlen(s ? s : "") + 1;
    char* d = (char*)malloc(n);
    if (d) memcpy(d, s ? s : "", n);
    return d;
}

static const rs_variable* var(fmi2ValueReference vr) {
    return vr < (fmi2ValueReference)MODEL->n_variables ? &MODEL->variables[vr] : NULL;
}

static int find_role(int role, int index) {
    for (int k = 0; k < MODEL->n_variables; k++)
        if (MODEL->variables[k].role == role && MODEL->variables[k].index == index) return k;
    return -1;
}

static void start_values(instance* c) {
    for (int k = 0; k < MODEL->n_variables; k++) {
        const rs_variable* v = &MODEL->variables[k];
        c->reals[k] = v->start_real;
        c->ints[k] = v->start_int;
        if (v->type == RS_STRING) {
            free(c->strings[k]);
            c->strings[k] = dup(v->start_string);
        }
    }
}

static double real_of(const instance* c, int role, int index, double fallback) {
    int k = find_role(role, index);
    return k < 0 ? fallback : c->reals[k];
}

/* Engine outputs into the output variables. */
static void publish(instance* c) {
    rs_engine_outputs(c->engine, c->y, c->z, c->fy, c->fz, c->spin);
    for (int k = 0; k < MODEL->n_variables; k++) {
        const rs_variable* v = &MODEL->variables[k];
        switch (v->role) {
            case RS_SENSOR_Y: c->reals[k] = c->y[v->index]; break;
            case RS_SENSOR_Z: c->reals[k] = c->z[v->index]; break;
            case RS_BEARING_FY: c->reals[k] = c->fy[v->index]; break;
            case RS_BEARING_FZ: c->reals[k] = c->fz[v->index]; break;
            case RS_SPIN_SPEED: c->reals[k] = c->spin[0]; break;
            case RS_SPIN_ANGLE: c->reals[k] = c->spin[1]; break;
            case RS_SPIN_ACCELERATION: c->reals[k] = c->spin[2]; break;
            default: break;
        }
    }
}

static void read_forces(instance* c) {
    for (int f = 0; f < 2 * MODEL->n_force; f++) c->forces[f] = c->vr_force[f] < 0 ? 0.0 : c->reals[c->vr_force[f]];
}

static double input(const instance* c, int vr) { return vr < 0 ? 0.0 : c->reals[vr]; }

/* ------------------------------------------------------------------------------------------ */
const char* fmi2GetTypesPlatform(void) { return "default"; }
const char* fmi2GetVersion(void) { return "2.0"; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]) {
    instance* c = (instance*)comp;
    (void)nCategories, (void)categories;
    if (!c) return fmi2Error;
    c->logging = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID, fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions* functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation, (void)visible;
    instance probe;
    memset(&probe, 0, sizeof probe);
    if (functions) probe.logger = functions->logger, probe.env = functions->componentEnvironment;
    probe.name = (char*)(instanceName ? instanceName : "");
    probe.logging = 1;
    if (fmuType != fmi2CoSimulation) {
        logmsg(&probe, fmi2Error, "logStatusError", "this FMU is for co-simulation only (fmuType = fmi2CoSimulation)");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL->guid) != 0) {
        logmsg(&probe, fmi2Error, "logStatusError", "GUID %s does not match this FMU's %s (modelDescription.xml from another build?)",
               fmuGUID ? fmuGUID : "(null)", MODEL->guid);
        return NULL;
    }
    instance* c = (instance*)calloc(1, sizeof(instance));
    if (!c) return NULL;
    c->logger = probe.logger, c->env = probe.env;
    c->name = dup(instanceName);
    c->logging = loggingOn ? 1 : 0;
    int nv = MODEL->n_variables, nf = MODEL->n_force, ns = MODEL->n_sensor, nb = MODEL->n_bearing;
    c->reals = (double*)calloc(nv ? nv : 1, sizeof(double));
    c->ints = (int*)calloc(nv ? nv : 1, sizeof(int));
    c->strings = (char**)calloc(nv ? nv : 1, sizeof(char*));
    c->forces = (double*)calloc(2 * nf + 2 * ns + 2 * nb + 1, sizeof(double));
    if (!c->name || !c->reals || !c->ints || !c->strings || !c->forces) {
        logmsg(&probe, fmi2Error, "logStatusError", "out of memory");
        fmi2FreeInstance(c);
        return NULL;
    }
    c->y = c->forces + 2 * nf, c->z = c->y + ns, c->fy = c->z + ns, c->fz = c->fy + nb;
    c->vr_force = (int*)calloc(2 * nf + 1, sizeof(int));
    if (!c->vr_force) {
        fmi2FreeInstance(c);
        return NULL;
    }
    for (int f = 0; f < nf; f++) c->vr_force[2 * f] = find_role(RS_FORCE_Y, f), c->vr_force[2 * f + 1] = find_role(RS_FORCE_Z, f);
    c->vr_speed = find_role(RS_SPEED, 0), c->vr_accel = find_role(RS_ACCELERATION, 0), c->vr_torque = find_role(RS_DRIVE_TORQUE, 0);
    start_values(c);
    c->phase = PH_INSTANTIATED;
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    instance* c = (instance*)comp;
    if (!c) return;
    rs_engine_free(c->engine);
    if (c->strings)
        for (int k = 0; k < MODEL->n_variables; k++) free(c->strings[k]);
    free(c->strings);
    free(c->reals);
    free(c->ints);
    free(c->forces);
    free(c->vr_force);
    free(c->name);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    instance* c = (instance*)comp;
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    if (!c) return fmi2Error;
    if (c->phase != PH_INSTANTIATED)
        FAIL(c, "setupExperiment called in the %s phase; it must come right after instantiation", PHASE_NAMES[c->phase]);
    if (!isfinite(startTime)) FAIL(c, "start time must be finite, got %g", startTime);
    c->start_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    instance* c = (instance*)comp;
    if (!c) return fmi2Error;
    if (c->phase != PH_INSTANTIATED) FAIL(c, "enterInitializationMode called in the %s phase", PHASE_NAMES[c->phase]);
    c->phase = PH_INITIALIZATION;
    return fmi2OK;
}

/* Engine settings from the parameter values; 0, or an error message in c->msg. */
static int settings_from(instance* c, rs_settings* s, int* initial) {
    int k;
    for (k = 0; k < MODEL->n_variables; k++) {
        const rs_variable* v = &MODEL->variables[k];
        if (v->role == RS_SCENARIO && c->strings[k] && c->strings[k][0]) {
            snprintf(c->msg, sizeof c->msg,
                     "parameter scenario: this standalone FMU has the rotor of \"%s\" compiled in and cannot read another "
                     "scenario (got \"%.120s\"); build an FMU of that scenario with: rotorsim fmu SCENARIO --standalone",
                     MODEL->title, c->strings[k]);
            return 1;
        }
    }
    memset(s, 0, sizeof *s);
    k = find_role(RS_MODES, 0);
    s->modes = k < 0 ? 0 : c->ints[k];
    if (s->modes < 0 || s->modes > MODEL->half) {
        snprintf(c->msg, sizeof c->msg, "parameter modes must be 0 (full model) .. %d for this mesh, got %d", MODEL->half, s->modes);
        return 1;
    }
    k = find_role(RS_GRAVITY, 0);
    int gravity = k < 0 ? 1 : c->ints[k];
    s->gravity_y = gravity ? MODEL->gravity_y : 0.0;
    s->gravity_z = gravity ? MODEL->gravity_z : 0.0;
    s->unbalance = real_of(c, RS_UNBALANCE_SCALE, 0, 1.0);
    s->load_torque = real_of(c, RS_LOAD_TORQUE, 0, 0.0);
    s->load_viscous = real_of(c, RS_LOAD_VISCOUS, 0, 0.0);
    s->load_quadratic = real_of(c, RS_LOAD_QUADRATIC, 0, 0.0);
    const char* names[3] = {"load_torque", "load_viscous", "load_quadratic"};
    double values[3] = {s->load_torque, s->load_viscous, s->load_quadratic};
    for (int i = 0; i < 3; i++)
        if (values[i] < 0) {
            snprintf(c->msg, sizeof c->msg, "parameter %s must be >= 0, got %g", names[i], values[i]);
            return 1;
        }
    k = find_role(RS_INITIAL, 0);
    const char* init = k < 0 ? "steady" : c->strings[k];
    if (!strcmp(init, "steady")) *initial = RS_STEADY;
    else if (!strcmp(init, "sag")) *initial = RS_SAG;
    else if (!strcmp(init, "rest")) *initial = RS_REST;
    else {
        snprintf(c->msg, sizeof c->msg, "parameter initial must be 'steady', 'sag' or 'rest', got '%.80s'", init);
        return 1;
    }
    return 0;
}

static int start_engine(instance* c) {
    rs_settings s;
    int initial = RS_STEADY;
    if (settings_from(c, &s, &initial)) return 1;
    rs_engine_free(c->engine);
    c->engine = rs_engine_new(MODEL, &s, c->msg, sizeof c->msg);
    if (!c->engine) return 1;
    double speed, drive;
    if (MODEL->drive == 1) {
        speed = real_of(c, RS_INITIAL_SPEED, 0, 0.0);
        drive = real_of(c, RS_DRIVE_TORQUE, 0, 0.0);
    } else {
        speed = real_of(c, RS_SPEED, 0, 0.0);
        drive = real_of(c, RS_ACCELERATION, 0, 0.0);
    }
    if (rs_engine_reset(c->engine, speed, drive, initial, c->msg, sizeof c->msg)) {
        rs_engine_free(c->engine);
        c->engine = NULL;
        return 1;
    }
    read_forces(c); /* the outputs at t = 0 see the forces' start values (their static correction) */
    rs_engine_set_forces(c->engine, c->forces);
    return 0;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    instance* c = (instance*)comp;
    if (!c) return fmi2Error;
    if (c->phase != PH_INITIALIZATION) FAIL(c, "exitInitializationMode called in the %s phase", PHASE_NAMES[c->phase]);
    if (start_engine(c)) FAIL(c, "exitInitializationMode: %s", c->msg);
    publish(c);
    c->phase = PH_STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    instance* c = (instance*)comp;
    if (!c) return fmi2Error;
    c->phase = PH_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    instance* c = (instance*)comp;
    if (!c) return fmi2Error;
    rs_engine_free(c->engine);
    c->engine = NULL;
    start_values(c);
    c->start_time = 0.0;
    c->phase = PH_INSTANTIATED;
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------ */
static fmi2Status check_get(instance* c, const fmi2ValueReference vr[], size_t nvr, int type, const char* what) {
    if (!c) return fmi2Error;
    if (nvr && !vr) FAIL(c, "%s: no value references", what);
    for (size_t i = 0; i < nvr; i++) {
        const rs_variable* v = var(vr[i]);
        if (!v) FAIL(c, "%s: value reference %u does not exist (this FMU has 0 .. %d)", what, vr[i], MODEL->n_variables - 1);
        if (v->type != type) FAIL(c, "%s: %s (value reference %u) is not of that type", what, v->name, vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    instance* c = (instance*)comp;
    if (check_get(c, vr, nvr, RS_REAL, "getReal") != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) value[i] = c->reals[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    instance* c = (instance*)comp;
    if (check_get(c, vr, nvr, RS_INTEGER, "getInteger") != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) value[i] = c->ints[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    instance* c = (instance*)comp;
    if (check_get(c, vr, nvr, RS_BOOLEAN, "getBoolean") != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) value[i] = c->ints[vr[i]] ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    instance* c = (instance*)comp;
    if (check_get(c, vr, nvr, RS_STRING, "getString") != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) value[i] = c->strings[vr[i]];
    return fmi2OK;
}

/* May variable v be set now? */
static fmi2Status settable(instance* c, const rs_variable* v, fmi2ValueReference vr, const char* what) {
    if (!v) FAIL(c, "%s: value reference %u does not exist (this FMU has 0 .. %d)", what, vr, MODEL->n_variables - 1);
    if (c->phase == PH_TERMINATED) FAIL(c, "cannot set %s: the instance is terminated", v->name);
    if (v->causality == RS_OUTPUT) FAIL(c, "cannot set %s: it is an output", v->name);
    if (v->causality == RS_PARAMETER && c->phase == PH_STEPPING)
        FAIL(c, "cannot set parameter %s after initialisation (it is fixed); set it before exitInitializationMode", v->name);
    return fmi2OK;
}

static fmi2Status check_set(instance* c, const fmi2ValueReference vr[], size_t nvr, int type, const char* what) {
    if (!c) return fmi2Error;
    if (nvr && !vr) FAIL(c, "%s: no value references", what);
    for (size_t i = 0; i < nvr; i++) {
        const rs_variable* v = var(vr[i]);
        if (settable(c, v, vr[i], what) != fmi2OK) return fmi2Error;
        if (v->type != type) FAIL(c, "%s: %s (value reference %u) is not of that type", what, v->name, vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    instance* c = (instance*)comp;
    if (check_set(c, vr, nvr, RS_REAL, "setReal") != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (!isfinite(value[i])) FAIL(c, "%s must be finite, got %g", MODEL->variables[vr[i]].name, value[i]);
    for (size_t i = 0; i < nvr; i++) c->reals[vr[i]] = value[i];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    instance* c = (instance*)comp;
    if (check_set(c, vr, nvr, RS_INTEGER, "setInteger") != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) c->ints[vr[i]] = value[i];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    instance* c = (instance*)comp;
    if (check_set(c, vr, nvr, RS_BOOLEAN, "setBoolean") != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) c->ints[vr[i]] = value[i] ? 1 : 0;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    instance* c = (instance*)comp;
    if (check_set(c, vr, nvr, RS_STRING, "setString") != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        char* copy = dup(value[i]);
        if (!copy) FAIL(c, "setString: out of memory");
        free(c->strings[vr[i]]);
        c->strings[vr[i]] = copy;
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------ */
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    instance* c = (instance*)comp;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c) return fmi2Error;
    if (c->phase != PH_STEPPING)
        FAIL(c, "doStep called in the %s phase; call exitInitializationMode first", PHASE_NAMES[c->phase]);
    if (!c->engine) FAIL(c, "doStep: the instance has no model (a failed setFMUstate?); reset or restore a state first");
    if (!(communicationStepSize > 0) || !isfinite(communicationStepSize))
        FAIL(c, "communication step size must be a positive finite number of seconds, got %g", communicationStepSize);
    double now = c->start_time + rs_engine_time(c->engine);
    if (!(fabs(currentCommunicationPoint - now) <= 1e-9 * fmax(1.0, fabs(now))))
        FAIL(c, "doStep at t = %.17g s, but this instance is at t = %.17g s (restore a state first)", currentCommunicationPoint, now);
    read_forces(c);
    double speed = input(c, c->vr_speed), accel = input(c, c->vr_accel), torque = input(c, c->vr_torque);
    if (rs_engine_step(c->engine, communicationStepSize, speed, accel, torque, c->forces, c->msg, sizeof c->msg))
        FAIL(c, "doStep: %s", c->msg);
    publish(c);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    instance* c = (instance*)comp;
    if (!c) return fmi2Error;
    FAIL(c, "cancelStep: doStep never returns fmi2Pending here, there is no step to cancel");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status* value) {
    instance* c = (instance*)comp;
    if (!c) return fmi2Error;
    if (s == fmi2DoStepStatus) {
        *value = fmi2OK;
        return fmi2OK;
    }
    FAIL(c, "getStatus: status kind %d is not provided", (int)s);
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real* value) {
    instance* c = (instance*)comp;
    if (!c) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) {
        *value = c->start_time + (c->engine ? rs_engine_time(c->engine) : 0.0);
        return fmi2OK;
    }
    FAIL(c, "getRealStatus: status kind %d is not provided", (int)s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer* value) {
    instance* c = (instance*)comp;
    (void)value;
    if (!c) return fmi2Error;
    FAIL(c, "getIntegerStatus: status kind %d is not provided", (int)s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean* value) {
    instance* c = (instance*)comp;
    if (!c) return fmi2Error;
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    FAIL(c, "getBooleanStatus: status kind %d is not provided", (int)s);
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String* value) {
    instance* c = (instance*)comp;
    (void)value;
    if (!c) return fmi2Error;
    FAIL(c, "getStringStatus: status kind %d is not provided", (int)s);
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    instance* c = (instance*)comp;
    (void)vr, (void)nvr, (void)order, (void)value;
    if (!c) return fmi2Error;
    FAIL(c, "setRealInputDerivatives: inputs are held over a step (canInterpolateInputs = false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    instance* c = (instance*)comp;
    (void)vr, (void)nvr, (void)order, (void)value;
    if (!c) return fmi2Error;
    FAIL(c, "getRealOutputDerivatives: output derivatives are not provided (maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    instance* c = (instance*)comp;
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    if (!c) return fmi2Error;
    FAIL(c, "getDirectionalDerivative: not provided (providesDirectionalDerivative = false)");
}

/* ------------------------------------------------------------------------------------------ */
static void free_state(fmu_state* s) {
    if (!s) return;
    if (s->strings)
        for (int k = 0; k < MODEL->n_variables; k++) free(s->strings[k]);
    free(s->strings);
    free(s->reals);
    free(s->ints);
    free(s->snapshot);
    free(s);
}

static fmu_state* new_state(size_t snap_size) {
    int nv = MODEL->n_variables ? MODEL->n_variables : 1;
    fmu_state* s = (fmu_state*)calloc(1, sizeof(fmu_state));
    if (!s) return NULL;
    s->magic = STATE_MAGIC;
    s->reals = (double*)calloc(nv, sizeof(double));
    s->ints = (int*)calloc(nv, sizeof(int));
    s->strings = (char**)calloc(nv, sizeof(char*));
    s->snap_size = snap_size;
    s->snapshot = snap_size ? (double*)calloc(snap_size, sizeof(double)) : NULL;
    if (!s->reals || !s->ints || !s->strings || (snap_size && !s->snapshot)) {
        free_state(s);
        return NULL;
    }
    return s;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate* state) {
    instance* c = (instance*)comp;
    if (!c) return fmi2Error;
    if (!state) FAIL(c, "getFMUstate: no place for the state");
    size_t snap = c->engine ? rs_engine_snapshot_size(c->engine) : 0;
    fmu_state* s = (fmu_state*)*state;
    if (s && (s->magic != STATE_MAGIC || s->snap_size != snap)) s = NULL; /* not reusable: a new one */
    if (!s) {
        s = new_state(snap);
        if (!s) FAIL(c, "getFMUstate: out of memory");
    }
    for (int k = 0; k < MODEL->n_variables; k++) {
        s->reals[k] = c->reals[k];
        s->ints[k] = c->ints[k];
        if (MODEL->variables[k].type == RS_STRING) {
            char* copy = dup(c->strings[k]);
            if (!copy) {
                if (s != (fmu_state*)*state) free_state(s);
                FAIL(c, "getFMUstate: out of memory");
            }
            free(s->strings[k]);
            s->strings[k] = copy;
        }
    }
    s->phase = c->phase;
    s->start_time = c->start_time;
    if (c->engine) rs_engine_save(c->engine, s->snapshot);
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    instance* c = (instance*)comp;
    fmu_state* s = (fmu_state*)state;
    if (!c) return fmi2Error;
    if (!s || s->magic != STATE_MAGIC) FAIL(c, "setFMUstate: not a state of this FMU");
    /* parameters first: an engine for the state's parameters (modes may differ from this instance's) */
    char** keep = c->strings;
    double* keep_reals = c->reals;
    int* keep_ints = c->ints;
    c->strings = s->strings, c->reals = s->reals, c->ints = s->ints;
    int failed = 0;
    if (s->snapshot) {
        int need = !c->engine || rs_engine_snapshot_size(c->engine) != s->snap_size;
        for (int k = 0; k < MODEL->n_variables && !need; k++) { /* another instance's parameters? */
            const rs_variable* v = &MODEL->variables[k];
            if (v->causality != RS_PARAMETER) continue;
            if (v->type == RS_REAL) need = keep_reals[k] != s->reals[k];
            else if (v->type == RS_STRING) need = strcmp(keep[k] ? keep[k] : "", s->strings[k] ? s->strings[k] : "") != 0;
            else need = keep_ints[k] != s->ints[k];
        }
        if (need) failed = start_engine(c);
        if (!failed && rs_engine_restore(c->engine, s->snapshot, c->msg, sizeof c->msg)) failed = 1;
    }
    c->strings = keep, c->reals = keep_reals, c->ints = keep_ints;
    if (failed) FAIL(c, "setFMUstate: %s", c->msg);
    if (!s->snapshot) {
        rs_engine_free(c->engine);
        c->engine = NULL;
    }
    for (int k = 0; k < MODEL->n_variables; k++) {
        c->reals[k] = s->reals[k];
        c->ints[k] = s->ints[k];
        if (MODEL->variables[k].type == RS_STRING) {
            char* copy = dup(s->strings[k]);
            if (copy) free(c->strings[k]), c->strings[k] = copy;
        }
    }
    c->phase = s->phase;
    c->start_time = s->start_time;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate* state) {
    (void)comp;
    if (state && *state) {
        free_state((fmu_state*)*state);
        *state = NULL;
    }
    return fmi2OK;
}

/* Serialised layout (little or big endian as the machine; states move between instances of one build):
 * u32 magic, u32 version, u64 GUID hash, i32 phase, f64 start_time, u32 n_variables, u32 snapshot size,
 * n_variables f64 reals, n_variables i32 ints, for each String: u32 length + bytes, snapshot f64. */
static uint64_t guid_hash(void) {
    uint64_t h = 1469598103934665603ull;
    for (const char* p = MODEL->guid; *p; p++) h = (h ^ (unsigned char)*p) * 1099511628211ull;
    return h;
}

static size_t serial_size(const fmu_state* s) {
    size_t n = 4 + 4 + 8 + 4 + 8 + 4 + 4 + (size_t)MODEL->n_variables * (8 + 4) + s->snap_size * 8;
    for (int k = 0; k < MODEL->n_variables; k++)
        if (MODEL->variables[k].type == RS_STRING) n += 4 + strlen(s->strings[k] ? s->strings[k] : "");
    return n;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t* size) {
    instance* c = (instance*)comp;
    fmu_state* s = (fmu_state*)state;
    if (!c) return fmi2Error;
    if (!s || s->magic != STATE_MAGIC) FAIL(c, "serializedFMUstateSize: not a state of this FMU");
    *size = serial_size(s);
    return fmi2OK;
}

#define PUT(ptr, value)                          \
    do {                                         \
        memcpy(ptr, &(value), sizeof(value));    \
        ptr += sizeof(value);                    \
    } while (0)
#define TAKE(ptr, value)                         \
    do {                                         \
        memcpy(&(value), ptr, sizeof(value));    \
        ptr += sizeof(value);                    \
    } while (0)

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    instance* c = (instance*)comp;
    fmu_state* s = (fmu_state*)state;
    if (!c) return fmi2Error;
    if (!s || s->magic != STATE_MAGIC) FAIL(c, "serializeFMUstate: not a state of this FMU");
    if (size < serial_size(s)) FAIL(c, "serializeFMUstate: %zu bytes given, %zu needed", size, serial_size(s));
    char* p = bytes;
    uint32_t magic = STATE_MAGIC, version = SERIAL_VERSION, nv = (uint32_t)MODEL->n_variables, ns = (uint32_t)s->snap_size;
    uint64_t hash = guid_hash();
    int32_t phase = s->phase;
    PUT(p, magic);
    PUT(p, version);
    PUT(p, hash);
    PUT(p, phase);
    PUT(p, s->start_time);
    PUT(p, nv);
    PUT(p, ns);
    for (int k = 0; k < MODEL->n_variables; k++) PUT(p, s->reals[k]);
    for (int k = 0; k < MODEL->n_variables; k++) {
        int32_t v = s->ints[k];
        PUT(p, v);
    }
    for (int k = 0; k < MODEL->n_variables; k++)
        if (MODEL->variables[k].type == RS_STRING) {
            const char* str = s->strings[k] ? s->strings[k] : "";
            uint32_t len = (uint32_t)strlen(str);
            PUT(p, len);
            memcpy(p, str, len);
            p += len;
        }
    if (ns) memcpy(p, s->snapshot, 8 * (size_t)ns);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size, fmi2FMUstate* state) {
    instance* c = (instance*)comp;
    if (!c) return fmi2Error;
    if (!bytes || !state) FAIL(c, "deSerializeFMUstate: no bytes or no place for the state");
    const char *p = bytes, *end = bytes + size;
    uint32_t magic, version, nv, ns;
    uint64_t hash;
    int32_t phase;
    double start;
    if (size < 36) FAIL(c, "deSerializeFMUstate: %zu bytes is too short for a state", size);
    TAKE(p, magic);
    TAKE(p, version);
    TAKE(p, hash);
    TAKE(p, phase);
    TAKE(p, start);
    TAKE(p, nv);
    TAKE(p, ns);
    if (magic != STATE_MAGIC || version != SERIAL_VERSION)
        FAIL(c, "deSerializeFMUstate: not a serialised state of this FMU version");
    if (hash != guid_hash() || nv != (uint32_t)MODEL->n_variables)
        FAIL(c, "deSerializeFMUstate: the state comes from another FMU (GUID differs)");
    if (phase < PH_INSTANTIATED || phase > PH_TERMINATED || ns > 100000000u)
        FAIL(c, "deSerializeFMUstate: the state is damaged");
    if ((size_t)(end - p) < (size_t)nv * 12 + (size_t)ns * 8) FAIL(c, "deSerializeFMUstate: the state is truncated");
    fmu_state* s = new_state(ns);
    if (!s) FAIL(c, "deSerializeFMUstate: out of memory");
    s->phase = phase, s->start_time = start;
    for (uint32_t k = 0; k < nv; k++) TAKE(p, s->reals[k]);
    for (uint32_t k = 0; k < nv; k++) {
        int32_t v;
        TAKE(p, v);
        s->ints[k] = v;
    }
    for (uint32_t k = 0; k < nv; k++)
        if (MODEL->variables[k].type == RS_STRING) {
            uint32_t len;
            if ((size_t)(end - p) < 4) break;
            TAKE(p, len);
            if ((size_t)(end - p) < len) {
                free_state(s);
                FAIL(c, "deSerializeFMUstate: the state is truncated");
            }
            s->strings[k] = (char*)malloc(len + 1);
            if (!s->strings[k]) {
                free_state(s);
                FAIL(c, "deSerializeFMUstate: out of memory");
            }
            memcpy(s->strings[k], p, len);
            s->strings[k][len] = 0;
            p += len;
        }
    if ((size_t)(end - p) != (size_t)ns * 8) {
        free_state(s);
        FAIL(c, "deSerializeFMUstate: the state has %zu bytes where %zu were expected", (size_t)(end - p), (size_t)ns * 8);
    }
    if (ns) memcpy(s->snapshot, p, 8 * (size_t)ns);
    if (!ns) s->snapshot = NULL;
    *state = s;
    return fmi2OK;
}
