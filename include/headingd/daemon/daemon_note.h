/* daemon_note: how a part of the daemon reports a problem worth showing in `headingd status`
 * ("last_error") without knowing who keeps that note. The daemon hands each part one of
 * these, so the parts never call back into the daemon. */
#ifndef HEADINGD_DAEMON_NOTE_H
#define HEADINGD_DAEMON_NOTE_H

struct daemon_note {
	void (*error)(void *user, const char *text);   /* NULL = nobody listens */
	void *user;
};

/* Tell the keeper of the note about text (already logged by the caller). */
void daemon_note_error(const struct daemon_note *note, const char *text);

#endif
