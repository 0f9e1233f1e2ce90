/* daemon_disruptor_lines: the [disruptors] GPIO lines on the event loop
 * (include/headingd/daemon/daemon_disruptor_lines.h). */
#include "headingd/daemon/daemon_disruptor_lines.h"

#include <sys/epoll.h>

#include "headingd/base/error_info.h"
#include "headingd/base/log.h"

void daemon_disruptor_lines_init(struct daemon_disruptor_lines *dl, struct event_loop *loop,
				 struct daemon_note note)
{
	dl->loop = loop;
	dl->note = note;
}

static void on_edge(void *ctx, int fd, uint32_t events)
{
	struct daemon_disruptor_lines *dl = ctx;
	struct error_info err;
	int index = gpio_line_set_index_of_fd(dl->set, fd);

	(void)events;
	if (index >= 0 && gpio_line_set_service(dl->set, (size_t)index, &err) < 0)
		log_warning("disruptor line: %s", err.text);
}

void daemon_disruptor_lines_open(struct daemon_disruptor_lines *dl, const struct headingd_config *cfg)
{
	struct gpio_line_spec specs[GPIO_LINES_MAX];
	struct error_info err;
	size_t n = cfg->disruptor_count < GPIO_LINES_MAX ? cfg->disruptor_count : GPIO_LINES_MAX;

	if (n == 0)
		return;
	for (size_t i = 0; i < n; i++)
		specs[i] = cfg->disruptors[i].line.spec;
	if (gpio_line_set_open(&dl->set, specs, n, GPIO_LINE_EDGE_BOTH, "headingd-disruptor", &err) < 0) {
		log_error("disruptor lines: %s; the disruptor gate is off", err.text);
		daemon_note_error(&dl->note, err.text);
		dl->set = NULL;
		return;
	}
	for (size_t i = 0; i < n; i++)
		event_loop_add(dl->loop, gpio_line_set_fd(dl->set, i), EPOLLIN, on_edge, dl);
	gpio_line_set_refresh(dl->set, NULL);
}

void daemon_disruptor_lines_close(struct daemon_disruptor_lines *dl)
{
	if (!dl->set)
		return;
	for (size_t i = 0; i < gpio_line_set_count(dl->set); i++)
		event_loop_remove(dl->loop, gpio_line_set_fd(dl->set, i));
	gpio_line_set_close(dl->set);
	dl->set = NULL;
}
