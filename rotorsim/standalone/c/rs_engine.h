/* The rotor's time stepping for the standalone FMU: coordinates, propagators, outputs, state.
 * Part of rotorsim (MIT licence).  See docs/standalone-fmu.md for the scheme.
 */
#ifndef RS_ENGINE_H
#define RS_ENGINE_H

#include <stddef.h>

#include "rs_model.h"

typedef struct rs_engine rs_engine;

typedef struct {
    int modes;                  /* modes per plane of the reduced model, 0 = full model */
    double gravity_y, gravity_z; /* stationary gravity (m/s^2); (0, 0) for none */
    double unbalance;           /* factor on U, V */
    double load_torque, load_viscous, load_quadratic; /* torque drive: T0 + c1 W + c2 W|W| */
} rs_settings;

enum rs_initial { RS_STEADY, RS_SAG, RS_REST };

/* Counters of what the engine did (for tests and benchmarks). */
typedef struct {
    long exact_steps, tabulated_steps, transitions_built, exponentials, basis_builds;
    double max_interpolation_estimate; /* largest |quartic - cubic| / |x| seen on a tabulated step */
} rs_stats;

/* Allocates everything the engine will ever need; NULL with a message on failure. */
rs_engine* rs_engine_new(const rs_model* model, const rs_settings* settings, char* msg, size_t msglen);
void rs_engine_free(rs_engine* e);
/* Time 0 at speed W with the state of `initial`; `drive` is the acceleration (kinematic) or drive torque. */
int rs_engine_reset(rs_engine* e, double speed, double drive, int initial, char* msg, size_t msglen);
/* One communication step of h seconds with held inputs: kinematic (speed, acceleration),
 * torque (drive_torque); forces holds (f_y, f_z) per force node.  Nonzero (and the state unchanged)
 * with a message if the step cannot be taken. */
int rs_engine_step(rs_engine* e, double h, double speed, double acceleration, double drive_torque, const double* forces,
                   char* msg, size_t msglen);
/* Stationary displacements of the sensors (m), bearing forces (N), spin speed, angle, acceleration. */
void rs_engine_outputs(rs_engine* e, double* y, double* z, double* fy, double* fz, double* spin);
/* The held forces (f_y, f_z per force node) that the outputs' static correction sees before a step. */
void rs_engine_set_forces(rs_engine* e, const double* forces);
double rs_engine_time(const rs_engine* e);
double rs_engine_speed(const rs_engine* e);
size_t rs_engine_snapshot_size(const rs_engine* e); /* doubles */
void rs_engine_save(const rs_engine* e, double* snapshot);
int rs_engine_restore(rs_engine* e, const double* snapshot, char* msg, size_t msglen);
void rs_engine_stats(const rs_engine* e, rs_stats* stats);
int rs_engine_coordinates(const rs_engine* e); /* n of the integrated coordinates */

#endif
