/* heading: the reject bits' names (include/headingd/engine/heading.h). */
#include "headingd/engine/heading.h"

static const char *const reject_names[] = {
	"field", "dip", "gravity", "rate", "disruptor", "saturated", "holdoff", "sensor", "uncalibrated", "tilt",
	"calibration", "yaw",
};
#define REJECT_NAME_COUNT (sizeof(reject_names) / sizeof(reject_names[0]))
_Static_assert(HEADING_REJECT_COUNT <= REJECT_NAME_COUNT, "every reject bit needs a name");
_Static_assert(HEADING_REJECT_YAW == 1u << (REJECT_NAME_COUNT - 1), "the last name is the yaw bit's");

const char *heading_reject_name(unsigned bit_index)
{
	return bit_index < REJECT_NAME_COUNT ? reject_names[bit_index] : "unknown";
}
