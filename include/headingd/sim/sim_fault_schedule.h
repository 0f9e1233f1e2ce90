/* sim_fault_schedule: when the simulated LSM303's bus faults, on the device's clock.
 *
 * The windows themselves are sim_params' (sim_world_fault_at, sim_world_fault_window_at:
 * fault_start_s, fault_duration_s, fault_period_s). This module keeps what a running device
 * adds to them:
 * - the schedule's clock: from creation, or from the N-th bus transfer with
 *   fault_after_transfers (nothing is scheduled before that transfer);
 * - an injected fault (sim_lsm303_inject_fault), which takes precedence over the scheduled
 *   one while it lasts;
 * - which scheduled brown-out (RESET) window was applied last, so each window resets the
 *   registers once.
 * What a fault does to the registers and transfers is sim_lsm303's. The params are passed to
 * every call: they belong to the simulator and may be replaced (sim_fault_schedule_set_params). */
#ifndef HEADINGD_SIM_FAULT_SCHEDULE_H
#define HEADINGD_SIM_FAULT_SCHEDULE_H

#include <stdbool.h>

#include "headingd/sim/sim_world.h"

struct sim_fault_schedule {
	enum sim_fault injected;
	double injected_until_s;
	long reset_window_done;   /* last scheduled RESET window applied, -1 none */
	unsigned long transfers;  /* bus transfers so far (fault_after_transfers) */
	bool armed;               /* the schedule's clock runs (always, unless after_transfers) */
	double origin_s;          /* sim time the schedule's times count from */
};

/* A schedule at sim time 0: armed unless p->fault_after_transfers, nothing injected. */
void sim_fault_schedule_init(struct sim_fault_schedule *s, const struct sim_params *p);

/* Count a bus transfer at t_s; the fault_after_transfers-th one starts the schedule's clock. */
void sim_fault_schedule_note_transfer(struct sim_fault_schedule *s, const struct sim_params *p, double t_s);

/* The fault active at t_s: the injected one while it lasts, else the scheduled one. */
enum sim_fault sim_fault_schedule_fault_at(const struct sim_fault_schedule *s, const struct sim_params *p,
					   double t_s);

/* Whether a scheduled brown-out window has opened by t_s that has not been applied yet
 * (even if no transfer fell inside it); true once per window: the caller resets then. */
bool sim_fault_schedule_reset_due(struct sim_fault_schedule *s, const struct sim_params *p, double t_s);

/* Force fault from t_s for duration_s seconds of sim time. */
void sim_fault_schedule_inject(struct sim_fault_schedule *s, enum sim_fault fault, double t_s, double duration_s);

/* New params at t_s: a schedule without fault_after_transfers runs from time 0; the
 * transfer count and the schedule's origin carry over; a brown-out window already open
 * by t_s is not replayed. */
void sim_fault_schedule_set_params(struct sim_fault_schedule *s, const struct sim_params *p, double t_s);

#endif
