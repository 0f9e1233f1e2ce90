/* daemon_disruptor_lines: the [disruptors] GPIO lines (motor enables and the like) watched on
 * the event loop, edges serviced as they come, and which lines are active read out for each
 * sample (heading_engine_step_lines). Their learnt fields are daemon_disruptors'.
 *
 * Disruptor lines are optional hardware: lines that cannot be had are logged and noted, and
 * the gate simply never fires for them; they never stop the daemon. A leaf of the daemon: it
 * is given the loop to watch the lines' descriptors on and a note for its problems. */
#ifndef HEADINGD_DAEMON_DISRUPTOR_LINES_H
#define HEADINGD_DAEMON_DISRUPTOR_LINES_H

#include <stddef.h>

#include "headingd/base/event_loop.h"
#include "headingd/config/config_settings.h"
#include "headingd/daemon/daemon_note.h"
#include "headingd/engine/disruptor_model.h"
#include "headingd/sensor/gpio_lines.h"

struct daemon_disruptor_lines {
	struct gpio_line_set *set;       /* NULL = none configured, or they could not be had */
	struct event_loop *loop;
	struct daemon_note note;
};

/* Before the first open; nothing to undo. */
void daemon_disruptor_lines_init(struct daemon_disruptor_lines *dl, struct event_loop *loop,
				 struct daemon_note note);
/* Open cfg's [disruptors] lines (both edges) and watch them; nothing without any. */
void daemon_disruptor_lines_open(struct daemon_disruptor_lines *dl, const struct headingd_config *cfg);
/* Unwatch and close them (nothing when none are open). */
void daemon_disruptor_lines_close(struct daemon_disruptor_lines *dl);

/* The lines active now, bit i = line i (as configured and opened). Inline: asked once per
 * sample. */
static inline unsigned daemon_disruptor_lines_active(const struct daemon_disruptor_lines *dl)
{
	unsigned lines = 0;

	for (size_t i = 0; dl->set && i < gpio_line_set_count(dl->set) && i < DISRUPTOR_MODEL_LINES_MAX; i++)
		if (gpio_line_set_active(dl->set, i))
			lines |= 1u << i;
	return lines;
}

#endif
