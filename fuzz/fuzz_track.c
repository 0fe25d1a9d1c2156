/* fuzz_track.c: the closed-loop driver's track file (drv_track_load, clients/driver/driver.c:
 * the rb_yreader getters of server/yaml) on any bytes, then the cone layout and the reference
 * path of what loaded. A failed load names the file (the message starts with the path). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "driver.h"
#include "fuzz_util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_file(data, size);
    static drv_track t; /* large: sections and cones */
    char err[512] = "";
    if (drv_track_load(path, &t, err, sizeof err)) {
        FUZZ_CHECK(!strncmp(err, path, strlen(path)) && err[strlen(path)] == ':');
        return 0;
    }
    drv_track_cones(&t);
    for (double x = -10; x < 200; x += 7.3)
        (void)drv_track_yref(&t, x);
    return 0;
}
