/* frames: the one set of axis and angle conventions the whole project uses.
 *
 * Body / sensor frame (after the mounting remap): x forward, y left, z up (FLU,
 * right-handed). The accelerometer reports specific force, so a level sensor at rest
 * reads (0, 0, +9.81) m/s^2.
 *
 * Heading: of the body x axis, degrees in [0, 360), clockwise from north seen from
 * above (0 = north, 90 = east). Computed as in the talk: East = m x a, North = a x East,
 * heading = atan2(East . x, North . x), with East and North normalised first (North = a x East
 * is |a| times longer than East; unnormalised, only the four cardinal headings come out right).
 * Pitch: nose (x) up positive, pitch = asin(a_x / |a|), in [-90, 90].
 * Roll: right side down positive, roll = atan2(a_y, a_z), in (-180, 180].
 * World frame for the simulator: NED (north, east, down); Earth field given as NED
 * components in microtesla (down component positive in the northern hemisphere).
 *
 * For a body with heading psi, pitch theta and roll phi, the body-FRD to NED rotation is
 * R = Rz(psi) Ry(theta) Rx(phi) (mat3_from_euler_zyx); FLU = diag(1, -1, -1) * FRD. */
#ifndef HEADINGD_FRAMES_H
#define HEADINGD_FRAMES_H
#endif
