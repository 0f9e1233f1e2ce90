/* commands: the `headingd <command>` entry points. Each lives in src/cmd_<name>.c,
 * parses its own options and returns a process exit status. */
#ifndef HEADINGD_COMMANDS_H
#define HEADINGD_COMMANDS_H

int cmd_probe_main(int argc, char **argv);
int cmd_run_main(int argc, char **argv);
int cmd_fit_main(int argc, char **argv);
int cmd_replay_main(int argc, char **argv);
int cmd_declination_main(int argc, char **argv);
int cmd_status_main(int argc, char **argv);
int cmd_watch_main(int argc, char **argv);
int cmd_record_main(int argc, char **argv);
int cmd_calibrate_main(int argc, char **argv);
int cmd_disruptor_main(int argc, char **argv);

#endif
