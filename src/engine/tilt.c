/* tilt: the talk's tilt compensation (see tilt.h for the method and conventions). */
#include "headingd/engine/tilt.h"

#include <errno.h>
#include <math.h>

#include "headingd/base/vec3.h"

/* Below this relative size a cross product is treated as zero: the vectors are parallel to
 * within ~1e-9 rad, far beyond anything a real sensor resolves. */
#define TILT_DEGENERATE_REL 1e-9

double tilt_pitch_deg(const double accel_mps2[3])
{
	double n = vec3_norm(accel_mps2);
	double s;

	if (!(n > 0.0))
		return NAN;
	s = accel_mps2[0] / n;
	/* rounding can push |s| a hair over 1 at pitch +-90 */
	if (s > 1.0)
		s = 1.0;
	else if (s < -1.0)
		s = -1.0;
	return asin(s) * DEG_PER_RAD;
}

double tilt_roll_deg(const double accel_mps2[3])
{
	if (accel_mps2[1] == 0.0 && accel_mps2[2] == 0.0)
		return accel_mps2[0] == 0.0 ? (double)NAN : 0.0;
	return atan2(accel_mps2[1], accel_mps2[2]) * DEG_PER_RAD;
}

double tilt_dip_deg(const double mag_ut[3], const double accel_mps2[3])
{
	double nm = vec3_norm(mag_ut), na = vec3_norm(accel_mps2);
	double s;

	if (!(nm > 0.0) || !(na > 0.0))
		return NAN;
	/* a points up, so a field pointing down (northern hemisphere) has m . a < 0 */
	s = -vec3_dot(mag_ut, accel_mps2) / (nm * na);
	if (s > 1.0)
		s = 1.0;
	else if (s < -1.0)
		s = -1.0;
	return asin(s) * DEG_PER_RAD;
}

int tilt_compensate(const double mag_ut[3], const double accel_mps2[3], struct tilt_solution *out)
{
	double east[3], north[3];
	double nm = vec3_norm(mag_ut), na = vec3_norm(accel_mps2);
	double ne, nn, east_x, north_x;

	out->field_ut = nm;
	out->gravity_mps2 = na;
	out->pitch_deg = tilt_pitch_deg(accel_mps2);
	out->roll_deg = tilt_roll_deg(accel_mps2);
	out->dip_deg = tilt_dip_deg(mag_ut, accel_mps2);
	out->heading_deg = NAN;
	if (!(nm > 0.0) || !(na > 0.0))
		return -EDOM;

	vec3_cross(mag_ut, accel_mps2, east);      /* horizontal, towards magnetic east */
	ne = vec3_norm(east);
	if (!(ne > TILT_DEGENERATE_REL * nm * na))
		return -EDOM;                      /* field along gravity: no horizontal part */
	vec3_cross(accel_mps2, east, north);       /* horizontal, towards magnetic north */
	nn = ne * na;                              /* |a x East| = |a||East|: they are orthogonal */

	/* Components of the body x axis (1, 0, 0) along unit East and unit North. Normalising
	 * both matters: |North| = |a| |East|, so raw components would skew the angle. */
	east_x = east[0] / ne;
	north_x = north[0] / nn;
	if (hypot(east_x, north_x) < TILT_DEGENERATE_REL)
		return -EDOM;                      /* x axis vertical: heading undefined */
	out->heading_deg = angle_wrap_360_deg(atan2(east_x, north_x) * DEG_PER_RAD);
	return 0;
}
