/* tilt: heading, pitch, roll and dip from one magnetometer and one accelerometer vector,
 * the method of the talk (frames.h has the conventions):
 *
 *   East  = m x a          (a: specific force, pointing up at rest)
 *   North = a x East
 *   heading of body x = atan2(East . x, North . x), in [0, 360) clockwise from north.
 *
 * Written the way the slide reads it, atan2(North . x, East . x) would give 90 - heading;
 * test_tilt pins the convention at every quadrant. Only cross and dot products are used,
 * so the result does not depend on how the body is tilted, and no frame is assumed beyond
 * "a points up". Pure functions, radians inside, degrees out. */
#ifndef HEADINGD_TILT_H
#define HEADINGD_TILT_H

struct tilt_solution {
	double heading_deg;   /* [0, 360) clockwise from the north of m */
	double pitch_deg;     /* asin(a_x / |a|): nose up + */
	double roll_deg;      /* atan2(a_y, a_z): right side down + */
	double dip_deg;       /* asin(-(m . a) / (|m| |a|)): down +, like the inclination */
	double field_ut;      /* |m| */
	double gravity_mps2;  /* |a| */
};

/* Fills *out. Returns 0, or -EDOM when no heading exists: |a| or |m| zero, m (anti)parallel
 * to a (no horizontal field), or the body x axis vertical. On -EDOM the heading is NaN and
 * the other members are still filled where defined. */
int tilt_compensate(const double mag_ut[3], const double accel_mps2[3], struct tilt_solution *out);

double tilt_pitch_deg(const double accel_mps2[3]);
double tilt_roll_deg(const double accel_mps2[3]);
/* Dip of m against the plane normal to a, degrees (down positive); NaN for zero vectors. */
double tilt_dip_deg(const double mag_ut[3], const double accel_mps2[3]);

#endif
