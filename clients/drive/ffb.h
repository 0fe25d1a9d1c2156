/* Force feedback level for rtbush-drive from the front tires' aligning moments. */
#ifndef RTBUSH_DRIVE_FFB_H
#define RTBUSH_DRIVE_FFB_H

/* The constant-force level (-32767..32767, SDL_HapticConstant.level) for the front tires'
 * aligning moments mz_fl and mz_fr (N m, VEHICLE_STATE aligning_moment[0] and [1], about the road
 * normal, positive turning the wheels left): gain * (mz_fl + mz_fr) / max_nm, saturated to
 * -1..1, times 32767, rounded to the nearest integer. Sign: positive pushes the steering wheel
 * towards the left (a positive aligning moment turns the road wheels left, and the rack carries
 * it back to the hand wheel), negative towards the right; a negative gain flips it. Returns 0 for
 * max_nm <= 0 or a non-finite input. Pure. */
int ffb_level(double mz_fl, double mz_fr, double gain, double max_nm);

#endif
