/* daemon_note: a problem passed on to whoever keeps the note (see daemon_note.h). */
#include "headingd/daemon/daemon_note.h"

#include <stddef.h>

void daemon_note_error(const struct daemon_note *note, const char *text)
{
	if (note && note->error)
		note->error(note->user, text);
}
