/*
 * stewart.h - the C ABI of stewart: an electrohydraulic Stewart-Gough
 * platform's plant, forward kinematics, controllers and closed loop.
 *
 * Link with libstewart_ffi.so, or with libstewart_ffi.a and -lpthread -ldl -lm.
 *
 * Conventions
 * - SI units throughout: m, s, rad, Pa, N, valve commands in A.
 * - Arrays are doubles with their element count passed beside them; a wrong
 *   count is STEWART_BAD_LENGTH, a NULL pointer STEWART_NULL_POINTER.
 * - A pose is 7 doubles: x, y, z [m] of the platform's centre of mass in the
 *   world frame, then the unit quaternion qw, qx, qy, qz (platform to world).
 *   A twist is 6: vx, vy, vz [m/s], wx, wy, wz [rad/s], both in the world
 *   frame. Pressures are 12: cap, rod [Pa] for leg 1, then leg 2, ...
 * - Every function returns a stewart_status. On a failure the message is
 *   kept in the handle: stewart_last_error(handle). Failures without a usable
 *   handle (a failed create, a NULL or wrong handle) leave their message on
 *   the calling thread: stewart_last_error(NULL).
 * - No panic crosses this boundary: one becomes STEWART_PANIC and the handle
 *   refuses further calls (destroy it).
 * - stewart_plant_step, stewart_fk, stewart_controller_update (unless the
 *   saturation QP re-solves) and stewart_closed_loop_step do not allocate.
 * - A handle is used by one thread at a time; different handles are
 *   independent.
 */
#ifndef STEWART_H
#define STEWART_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum stewart_status {
    STEWART_OK = 0,
    /* a pointer argument was NULL */
    STEWART_NULL_POINTER = 1,
    /* an array argument has the wrong number of elements */
    STEWART_BAD_LENGTH = 2,
    /* a value, an option or a name was refused */
    STEWART_INVALID_ARGUMENT = 3,
    /* a computation failed: FK did not converge, the state diverged, the controller failed */
    STEWART_FAILED = 4,
    /* the handle is not one of this kind, or was destroyed */
    STEWART_WRONG_HANDLE = 5,
    /* a bug inside the library panicked; the handle is unusable from then on */
    STEWART_PANIC = 6
} stewart_status;

typedef struct stewart_plant stewart_plant;
typedef struct stewart_controller stewart_controller;
typedef struct stewart_closed_loop stewart_closed_loop;

/* The message of the last failed call on handle (any kind of handle), or
 * with NULL of the last failure on this thread that had no handle; "" when
 * there was none. Valid until the next failing call on the same handle (or
 * thread). */
const char *stewart_last_error(const void *handle);

/* ---- plant ---------------------------------------------------------- */

/* The plant of a preset, "davliakos2008" or "bose" (theta_s: the bose
 * design angle [rad], NULL for its default 5 degrees), at rest at its
 * neutral pose in hydraulic equilibrium, time 0. */
stewart_status stewart_plant_create(const char *preset, const double *theta_s, stewart_plant **out);
/* NULL is accepted. */
void stewart_plant_destroy(stewart_plant *plant);
/* Back to the equilibrium at the neutral pose, time 0; holding (6 doubles,
 * or NULL with any n) receives the valve commands that hold it there. */
stewart_status stewart_plant_reset(stewart_plant *plant, double *holding, size_t n);
/* The valve commands that hold the plant at rest at its neutral pose (6). */
stewart_status stewart_plant_holding_commands(stewart_plant *plant, double *out, size_t n);
/* One classical RK4 step of dt [s] (at most the plant's stability bound)
 * under six valve commands [A] held over it. A step whose state would not
 * be finite is not taken (STEWART_FAILED). */
stewart_status stewart_plant_step(stewart_plant *plant, const double *commands, size_t n, double dt);
/* Readers of the current state. */
stewart_status stewart_plant_time(stewart_plant *plant, double *out, size_t n);        /* 1 [s] */
stewart_status stewart_plant_pose(stewart_plant *plant, double *out, size_t n);        /* 7 */
stewart_status stewart_plant_twist(stewart_plant *plant, double *out, size_t n);       /* 6 */
stewart_status stewart_plant_leg_lengths(stewart_plant *plant, double *out, size_t n); /* 6 [m] */
stewart_status stewart_plant_leg_speeds(stewart_plant *plant, double *out, size_t n);  /* 6 [m/s] */
stewart_status stewart_plant_pressures(stewart_plant *plant, double *out, size_t n);   /* 12 [Pa] */
/* The legs' forces on the platform [N] under the last step's commands (6). */
stewart_status stewart_plant_leg_forces(stewart_plant *plant, double *out, size_t n);

/* The main parameters of a plant, SI units. The others (valve, friction,
 * end stops, leg inertia, joint limits) are the preset's. */
typedef struct stewart_plant_parameters {
    double mass;                  /* platform mass [kg] */
    double inertia[3];            /* principal moments Ixx, Iyy, Izz in the platform frame [kg m^2]
                                     (the preset's products of inertia are kept) */
    double supply_pressure;       /* [Pa] */
    double tank_pressure;         /* [Pa] */
    double bulk_modulus;          /* effective bulk modulus of the oil [Pa] */
    double cap_area;              /* piston area, cap side [m^2] */
    double rod_area;              /* annulus area, rod side [m^2] */
    double dead_volume_cap;       /* cap chamber volume at zero extension [m^3] */
    double dead_volume_rod;       /* rod chamber volume at full extension [m^3] */
    double internal_leakage;      /* [m^3/(s Pa)] */
    double min_length;            /* leg length fully retracted [m] */
    double stroke;                /* piston stroke [m] */
    double base_joints[6][3];     /* a_i in the world frame [m] */
    double platform_joints[6][3]; /* b_i in the platform frame [m] */
} stewart_plant_parameters;

/* The main parameters of plant. */
stewart_status stewart_plant_parameters_get(stewart_plant *plant, stewart_plant_parameters *out);
/* The plant of a preset (as stewart_plant_create) with parameters in place
 * of its own, validated: a bad value is STEWART_INVALID_ARGUMENT with the
 * field named in the message. A changed geometry (joints, min_length,
 * stroke) gets its own neutral pose: level, legs at mid-stroke. */
stewart_status stewart_plant_create_with_parameters(const char *preset, const double *theta_s,
                                                    const stewart_plant_parameters *parameters,
                                                    stewart_plant **out);

/* ---- forward kinematics --------------------------------------------- */

/* The pose (7) whose leg lengths are lengths (6) on the plant's geometry,
 * by Newton from guess (7, or NULL for the neutral pose): pass the last
 * solution for a warm start. */
stewart_status stewart_fk(stewart_plant *plant, const double *lengths, size_t n_lengths, const double *guess,
                          size_t n_guess, double *pose, size_t n_pose);

/* ---- controller ----------------------------------------------------- */

/* The controller of the run options: TOML text with the keys of the
 * `stewart simulate` config file (preset, theta_s_deg, controller, scheme,
 * law, saturation, mismatch, natural_frequency, damping, ...); NULL or ""
 * for the defaults (the model-based controller of the reference run). */
stewart_status stewart_controller_create(const char *options, stewart_controller **out);
/* NULL is accepted. */
void stewart_controller_destroy(stewart_controller *controller);
/* The valve commands [A] (6) for time t [s].
 * desired: 7 doubles (a pose held still) or 19 (pose 7, twist 6, linear
 *   acceleration 3 [m/s^2], angular acceleration 3 [rad/s^2]).
 * measured: 12 doubles (leg lengths 6 [m], leg speeds 6 [m/s]) or 37 (those,
 *   the pose 7, the twist 6, the pressures 12); the scheme "os" and the law
 *   "force-loop" need all 37. */
stewart_status stewart_controller_update(stewart_controller *controller, double t, const double *desired,
                                         size_t n_desired, const double *measured, size_t n_measured,
                                         double *commands, size_t n_commands);

/* ---- closed loop ---------------------------------------------------- */

/* The run of the run options (TOML text as for stewart_controller_create;
 * NULL or "" for the reference run) at time 0: plant, controller, sensors
 * and desired motion stepped exactly as `stewart simulate` steps them. The
 * option duration is not used: the loop runs as far as it is stepped. */
stewart_status stewart_closed_loop_create(const char *options, stewart_closed_loop **out);
/* NULL is accepted. */
void stewart_closed_loop_destroy(stewart_closed_loop *closed_loop);
/* Back to time 0 with a fresh controller. */
stewart_status stewart_closed_loop_reset(stewart_closed_loop *closed_loop);
/* steps RK4 steps of dt, the controller updated first whenever its period
 * has come. On a failure the steps before it stay taken. */
stewart_status stewart_closed_loop_step(stewart_closed_loop *closed_loop, uint64_t steps);
/* The RK4 step dt [s] and the steps per controller update (1 for a law
 * evaluated at every RK4 stage). */
stewart_status stewart_closed_loop_timing(stewart_closed_loop *closed_loop, double *dt, uint64_t *control_every);
/* The desired motion at time t (19 doubles, laid out as the controller's). */
stewart_status stewart_closed_loop_desired(stewart_closed_loop *closed_loop, double t, double *out, size_t n);
stewart_status stewart_closed_loop_time(stewart_closed_loop *closed_loop, double *out, size_t n);        /* 1 [s] */
stewart_status stewart_closed_loop_pose(stewart_closed_loop *closed_loop, double *out, size_t n);        /* 7 */
stewart_status stewart_closed_loop_leg_lengths(stewart_closed_loop *closed_loop, double *out, size_t n); /* 6 [m] */
stewart_status stewart_closed_loop_pressures(stewart_closed_loop *closed_loop, double *out, size_t n);   /* 12 [Pa] */
/* The valve commands held since the last controller update [A] (6). */
stewart_status stewart_closed_loop_commands(stewart_closed_loop *closed_loop, double *out, size_t n);

#ifdef __cplusplus
}
#endif

#endif /* STEWART_H */
