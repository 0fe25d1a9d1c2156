/* fuzz_scenario.c: the scenario loader (rb_scenario_load, server/load/load.c) on any bytes.
 * Only the scenario file itself is read (its vehicle, road and inputs are paths, not opened).
 * A loaded scenario has a name, finite non-negative numbers and a positive duration; a failed
 * one an error naming the file. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "fuzz_util.h"
#include "rb_car.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_file(data, size);
    rb_error e;
    rb_scenario sc;
    if (rb_scenario_load(path, &sc, &e)) {
        fuzz_check_error(&e, path);
        return 0;
    }
    FUZZ_CHECK(sc.name[0] && sc.vehicle[0] && (sc.road[0] || sc.odr[0]) && sc.inputs[0]);
    FUZZ_CHECK(isfinite(sc.speed) && sc.speed >= 0);
    FUZZ_CHECK(isfinite(sc.duration) && sc.duration > 0);
    FUZZ_CHECK(isfinite(sc.settle) && sc.settle >= 0);
    FUZZ_CHECK(isfinite(sc.max_drive_torque) && sc.max_drive_torque >= 0);
    return 0;
}
