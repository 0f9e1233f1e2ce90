/* calib_method: the calibration methods' names (declared in headingd/calib/calib_fit.h). */
#include <errno.h>
#include <string.h>

#include "headingd/calib/calib_fit.h"

/* `fit --method`, the daemon's calibrate request and calibration files name the methods
 * by these. A module of its own: the fits name their method in messages and the ladder
 * calls the fits, so in either of them it would make the two call each other. */
static const char *const method_names[] = {
	[CALIB_METHOD_AUTO] = "auto",         [CALIB_METHOD_ELLIPSOID] = "ellipsoid",
	[CALIB_METHOD_DIAGONAL] = "diagonal", [CALIB_METHOD_SPHERE] = "sphere",
	[CALIB_METHOD_PLANAR] = "planar",     [CALIB_METHOD_MINMAX] = "minmax",
};

const char *calib_method_name(enum calib_method method)
{
	if ((unsigned)method < sizeof(method_names) / sizeof(method_names[0]))
		return method_names[method];
	return "unknown";
}

int calib_method_parse(const char *name, enum calib_method *out)
{
	for (unsigned i = 0; i < sizeof(method_names) / sizeof(method_names[0]); i++) {
		if (name && strcmp(name, method_names[i]) == 0) {
			*out = (enum calib_method)i;
			return 0;
		}
	}
	return -EINVAL;
}
