/* The compiled rotor: the data that rotorsim generates into rs_model_data.c for one scenario.
 *
 * The rotating-frame system of Eq. (25) with the time-varying-speed terms of rotorsim.simulate:
 *   M q'' + (C + W G) q' + (K + W D - W^2 N + W' H) q = W^2 U + W' V + g_Y(th) L_Y + g_Z(th) L_Z + R(th)^T f
 * (W = spin speed, W' its rate, th = int W dt).  Matrices are the full system's (ndof x ndof,
 * row-major, SI units); the engine reduces them itself (Sec. 4) when modes > 0.
 * Part of rotorsim (MIT licence).
 */
#ifndef RS_MODEL_H
#define RS_MODEL_H

enum rs_type { RS_REAL, RS_INTEGER, RS_BOOLEAN, RS_STRING };
enum rs_causality { RS_PARAMETER, RS_INPUT, RS_OUTPUT };
enum rs_role {
    RS_SCENARIO,
    RS_MODES,
    RS_GRAVITY,
    RS_UNBALANCE_SCALE,
    RS_INITIAL,
    RS_INITIAL_SPEED,
    RS_LOAD_TORQUE,
    RS_LOAD_VISCOUS,
    RS_LOAD_QUADRATIC,
    RS_DRIVE_TORQUE,
    RS_SPEED,
    RS_ACCELERATION,
    RS_FORCE_Y,
    RS_FORCE_Z,
    RS_SENSOR_Y,
    RS_SENSOR_Z,
    RS_BEARING_FY,
    RS_BEARING_FZ,
    RS_SPIN_SPEED,
    RS_SPIN_ANGLE,
    RS_SPIN_ACCELERATION
};

typedef struct {
    const char* name;
    int type;      /* enum rs_type */
    int causality; /* enum rs_causality */
    int role;      /* enum rs_role */
    int index;     /* force, sensor or bearing index for per-node roles */
    double start_real;
    int start_int; /* Integer and Boolean start */
    const char* start_string;
} rs_variable;

typedef struct {
    const char* guid;
    const char* title;
    int ndof, half;
    const double *M, *C, *G, *K, *D, *N, *H; /* ndof x ndof */
    const double *U, *V, *LY, *LZ;           /* ndof */
    int n_force;
    const int* force_dofs; /* (Y, Z) system index of each force node */
    int n_sensor;
    const int* sensor_dofs; /* (Y, Z) system index of each sensor node */
    int n_bearing;
    const int* bearing_dofs; /* (Y, Z) system index of each bearing */
    const double* bearing_K; /* stationary (kyy, kyz, kzy, kzz) per bearing, N/m */
    const double* bearing_C; /* stationary (cyy, cyz, czy, czz) per bearing, N s/m */
    double polar_inertia;    /* kg m^2 */
    double gravity_y, gravity_z; /* the scenario's stationary gravity, m/s^2 */
    int drive;                   /* 0 kinematic, 1 torque */
    double refresh;              /* reduced basis rebuilt when |W - W_b| > refresh * max(|W_b|, refresh_floor) */
    double refresh_floor;        /* rad/s */
    double refresh_interval;     /* s between the checks (0: every step) */
    double max_substep_reduced;  /* s, Magnus sub-step of the tabulated transitions */
    double max_substep_full;
    int n_variables;
    const rs_variable* variables; /* value reference = index */
} rs_model;

extern const rs_model RS_MODEL;

#endif
