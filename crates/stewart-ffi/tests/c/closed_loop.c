/*
 * One second of the reference run through stewart.h, twice: by the
 * closed-loop handle, and composed here from a plant and a controller handle
 * (the loop of `stewart simulate`: the controller at its rate with
 * zero-order hold, the plant stepped by RK4 at dt). Prints both final poses
 * and the final commands, one line each:
 *   loop x y z qw qx qy qz
 *   composed x y z qw qx qy qz
 *   commands c1 ... c6
 * Usage: closed_loop [seconds]   (default 1)
 * Exits 1 with the message when a call fails, 2 when an error check fails.
 */
#include "stewart.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void check(stewart_status s, const void *handle, const char *what) {
    if (s != STEWART_OK) {
        fprintf(stderr, "%s failed with status %d: %s\n", what, (int)s, stewart_last_error(handle));
        exit(1);
    }
}

static void expect(stewart_status s, stewart_status wanted, const void *handle, const char *what) {
    const char *message = stewart_last_error(handle);
    if (s != wanted || message == NULL || strlen(message) == 0) {
        fprintf(stderr, "%s: status %d (expected %d), message \"%s\"\n", what, (int)s, (int)wanted,
                message ? message : "(null)");
        exit(2);
    }
}

static void print_values(const char *label, const double *v, size_t n) {
    printf("%s", label);
    for (size_t i = 0; i < n; i++) {
        printf(" %.17g", v[i]);
    }
    printf("\n");
}

int main(int argc, char **argv) {
    double seconds = argc > 1 ? atof(argv[1]) : 1.0;
    stewart_closed_loop *run = NULL;
    check(stewart_closed_loop_create(NULL, &run), NULL, "stewart_closed_loop_create");
    double dt = 0.0;
    uint64_t control_every = 0;
    check(stewart_closed_loop_timing(run, &dt, &control_every), run, "stewart_closed_loop_timing");
    uint64_t steps = (uint64_t)llround(seconds / dt);

    /* the closed-loop handle */
    check(stewart_closed_loop_step(run, steps), run, "stewart_closed_loop_step");
    double pose[7];
    check(stewart_closed_loop_pose(run, pose, 7), run, "stewart_closed_loop_pose");
    print_values("loop", pose, 7);

    /* the same loop composed from a plant and a controller */
    stewart_plant *plant = NULL;
    stewart_controller *controller = NULL;
    check(stewart_plant_create("davliakos2008", NULL, &plant), NULL, "stewart_plant_create");
    check(stewart_controller_create("", &controller), NULL, "stewart_controller_create");
    double desired[19], measured[12], commands[6] = {0};
    for (uint64_t k = 0; k < steps; k++) {
        double t = (double)k * dt;
        if (k % control_every == 0) {
            check(stewart_closed_loop_desired(run, t, desired, 19), run, "stewart_closed_loop_desired");
            check(stewart_plant_leg_lengths(plant, measured, 6), plant, "stewart_plant_leg_lengths");
            check(stewart_plant_leg_speeds(plant, measured + 6, 6), plant, "stewart_plant_leg_speeds");
            check(stewart_controller_update(controller, t, desired, 19, measured, 12, commands, 6), controller,
                  "stewart_controller_update");
        }
        check(stewart_plant_step(plant, commands, 6, dt), plant, "stewart_plant_step");
    }
    check(stewart_plant_pose(plant, pose, 7), plant, "stewart_plant_pose");
    print_values("composed", pose, 7);
    print_values("commands", commands, 6);

    /* FK of the final lengths, warm-started at the final pose's neighbour */
    double lengths[6], guess[7], fk[7];
    check(stewart_plant_leg_lengths(plant, lengths, 6), plant, "stewart_plant_leg_lengths");
    memcpy(guess, pose, sizeof guess);
    guess[2] += 1e-3;
    check(stewart_fk(plant, lengths, 6, guess, 7, fk, 7), plant, "stewart_fk");
    print_values("fk", fk, 7);

    /* errors are statuses with messages */
    expect(stewart_plant_step(NULL, commands, 6, dt), STEWART_NULL_POINTER, NULL, "a NULL plant");
    expect(stewart_plant_step(plant, commands, 5, dt), STEWART_BAD_LENGTH, plant, "five commands");
    expect(stewart_plant_step(plant, commands, 6, -dt), STEWART_INVALID_ARGUMENT, plant, "a negative dt");
    expect(stewart_plant_pose(plant, NULL, 7), STEWART_NULL_POINTER, plant, "a NULL output");
    expect(stewart_plant_pose((stewart_plant *)(void *)controller, pose, 7), STEWART_WRONG_HANDLE, NULL,
           "a controller passed as a plant");
    stewart_plant *none = NULL;
    expect(stewart_plant_create("nonesuch", NULL, &none), STEWART_INVALID_ARGUMENT, NULL, "an unknown preset");
    stewart_controller *bad = NULL;
    expect(stewart_controller_create("damping = -1", &bad), STEWART_INVALID_ARGUMENT, NULL, "a negative damping");
    if (none != NULL || bad != NULL) {
        fprintf(stderr, "a failed create left a handle\n");
        return 2;
    }

    stewart_controller_destroy(controller);
    stewart_plant_destroy(plant);
    stewart_closed_loop_destroy(run);
    stewart_plant_destroy(NULL);
    return 0;
}
