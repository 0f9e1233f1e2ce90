/* sim_fault_schedule: the simulated device's fault clock, injection and brown-out windows
 * (see sim_fault_schedule.h). */
#include "headingd/sim/sim_fault_schedule.h"

void sim_fault_schedule_init(struct sim_fault_schedule *s, const struct sim_params *p)
{
	*s = (struct sim_fault_schedule){
		.injected = SIM_FAULT_NONE,
		.reset_window_done = -1,
		.armed = p->fault_after_transfers == 0,
	};
}

/* The params' window index on the schedule's own clock; -1 while it does not run. */
static long schedule_window(const struct sim_fault_schedule *s, const struct sim_params *p, double t_s)
{
	if (!s->armed)
		return -1;
	return sim_world_fault_window_at(p, t_s - s->origin_s);
}

void sim_fault_schedule_note_transfer(struct sim_fault_schedule *s, const struct sim_params *p, double t_s)
{
	s->transfers++;
	if (!s->armed && p->fault_after_transfers > 0 && s->transfers >= (unsigned long)p->fault_after_transfers) {
		s->armed = true;
		s->origin_s = t_s;
	}
}

enum sim_fault sim_fault_schedule_fault_at(const struct sim_fault_schedule *s, const struct sim_params *p,
					   double t_s)
{
	if (s->injected != SIM_FAULT_NONE && t_s < s->injected_until_s)
		return s->injected;
	if (!s->armed)
		return SIM_FAULT_NONE;
	return sim_world_fault_at(p, t_s - s->origin_s);
}

bool sim_fault_schedule_reset_due(struct sim_fault_schedule *s, const struct sim_params *p, double t_s)
{
	long window = p->fault == SIM_FAULT_RESET ? schedule_window(s, p, t_s) : -1;

	if (window <= s->reset_window_done)
		return false;
	s->reset_window_done = window;
	return true;
}

void sim_fault_schedule_inject(struct sim_fault_schedule *s, enum sim_fault fault, double t_s, double duration_s)
{
	s->injected = fault;
	s->injected_until_s = t_s + duration_s;
}

void sim_fault_schedule_set_params(struct sim_fault_schedule *s, const struct sim_params *p, double t_s)
{
	if (!s->armed && p->fault_after_transfers == 0) {
		s->armed = true;
		s->origin_s = 0.0;
	}
	s->reset_window_done = p->fault == SIM_FAULT_RESET ? schedule_window(s, p, t_s) : -1;
}
