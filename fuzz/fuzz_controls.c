/* fuzz_controls.c: rtbush-drive's axis mapping file (controls_load, clients/drive/controls.c)
 * on any bytes. A failed load names file:line (the message starts with the path); a loaded
 * mapping shapes every raw axis value into a finite steering angle and pedals within 0..1. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "controls.h"
#include "fuzz_util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_file(data, size);
    controls_t c;
    controls_default(&c);
    char err[512] = "";
    if (controls_load(path, &c, err, sizeof err)) {
        FUZZ_CHECK(!strncmp(err, path, strlen(path)) && err[strlen(path)] == ':');
        return 0;
    }
    static const int raws[] = {-32768, -16384, -1, 0, 1, 16384, 32767};
    for (size_t k = 0; k < sizeof raws / sizeof raws[0]; k++) {
        FUZZ_CHECK(isfinite(controls_steer(&c.steering, raws[k])));
        double t = controls_pedal(&c.throttle, raws[k]), b = controls_pedal(&c.brake, raws[k]);
        FUZZ_CHECK(t >= 0 && t <= 1 && b >= 0 && b <= 1);
    }
    return 0;
}
