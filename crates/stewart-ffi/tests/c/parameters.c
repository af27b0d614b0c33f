/* A plant from a parameter struct through stewart.h: the layout the C
 * compiler gives the struct, the parameters read back, the holding commands
 * of the modified plant, and the message of a refused value. */
#include <stddef.h>
#include <stdio.h>
#include "stewart.h"

static int check(stewart_status s, const void *handle, const char *what) {
    if (s != STEWART_OK) {
        fprintf(stderr, "%s: %d %s\n", what, (int)s, stewart_last_error(handle));
        return 1;
    }
    return 0;
}

int main(void) {
    printf("layout %zu %zu %zu %zu %zu\n", sizeof(stewart_plant_parameters),
           offsetof(stewart_plant_parameters, inertia), offsetof(stewart_plant_parameters, stroke),
           offsetof(stewart_plant_parameters, base_joints), offsetof(stewart_plant_parameters, platform_joints));
    stewart_plant *preset = NULL;
    if (check(stewart_plant_create("davliakos2008", NULL, &preset), NULL, "create")) return 1;
    stewart_plant_parameters p;
    if (check(stewart_plant_parameters_get(preset, &p), preset, "get")) return 1;
    printf("preset %.17g %.17g %.17g %.17g\n", p.mass, p.supply_pressure, p.bulk_modulus, p.base_joints[5][1]);
    p.supply_pressure = 100e5;
    p.bulk_modulus *= 0.5;
    p.mass *= 1.5;
    stewart_plant *plant = NULL;
    if (check(stewart_plant_create_with_parameters("davliakos2008", NULL, &p, &plant), NULL, "create_with")) return 1;
    stewart_plant_parameters back;
    if (check(stewart_plant_parameters_get(plant, &back), plant, "get back")) return 1;
    printf("back %.17g %.17g %.17g\n", back.mass, back.supply_pressure, back.bulk_modulus);
    double holding[6];
    if (check(stewart_plant_holding_commands(plant, holding, 6), plant, "holding")) return 1;
    printf("holding");
    for (int i = 0; i < 6; i++) printf(" %.17g", holding[i]);
    printf("\n");
    p.rod_area = 2.0 * p.cap_area;
    stewart_plant *refused = NULL;
    stewart_status s = stewart_plant_create_with_parameters("davliakos2008", NULL, &p, &refused);
    printf("refused %d %s\n", (int)s, refused == NULL ? stewart_last_error(NULL) : "a plant");
    stewart_plant_destroy(plant);
    stewart_plant_destroy(preset);
    return 0;
}
