/* fuzz_server_config.c: the server's configuration loader (rb_server_config_load,
 * server/app/server_config.c) and the cross-field check on any bytes. The file is read over the
 * defaults; a failed load names the file and a position. Keys that load keep their ranges. */
#include <stdint.h>
#include <string.h>

#include "fuzz_util.h"
#include "rb_server.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_file(data, size);
    rb_server_config c;
    rb_server_config_default(&c);
    rb_error e;
    memset(&e, 0, sizeof e);
    if (rb_server_config_load(path, &c, &e)) {
        fuzz_check_error(&e, path);
        return 0;
    }
    FUZZ_CHECK(c.rate_hz >= 1 && c.rate_hz <= 100000);
    FUZZ_CHECK(c.substeps >= 0 && c.stages >= 0);
    FUZZ_CHECK(memchr(c.scenario, 0, sizeof c.scenario) && memchr(c.lcm_url, 0, sizeof c.lcm_url));
    FUZZ_CHECK(memchr(c.prefix, 0, sizeof c.prefix) && memchr(c.variant, 0, sizeof c.variant));
    if (rb_server_config_check(&c, &e)) FUZZ_CHECK(e.msg[0] != 0);
    return 0;
}
