/* Force feedback level for rtbush-drive: see ffb.h. */
#include "ffb.h"

#include <math.h>

int ffb_level(double mz_fl, double mz_fr, double gain, double max_nm)
{
    if (!(max_nm > 0) || !isfinite(max_nm) || !isfinite(gain)) return 0;
    double u = gain * (mz_fl + mz_fr) / max_nm;
    if (isnan(u)) return 0;
    if (u > 1) u = 1;
    if (u < -1) u = -1;
    return (int)lround(32767.0 * u);
}
