/* raw_csv_write: the header line and the rows (raw_csv_write.h). */
#include "headingd/recording/raw_csv_write.h"

#include <errno.h>

int raw_csv_write_header_lines(FILE *out, bool with_truth, const char *const *names, size_t count)
{
	if (fprintf(out, "t,ax,ay,az,mx,my,mz%s", with_truth ? ",true_heading_mag,true_pitch,true_roll" : "") < 0)
		return -EIO;
	for (size_t i = 0; i < count && i < RAW_CSV_DISRUPTORS_MAX; i++)
		if (fprintf(out, "," RAW_CSV_DISRUPTOR_PREFIX "%s", names[i]) < 0)
			return -EIO;
	return fputc('\n', out) == EOF ? -EIO : 0;
}

int raw_csv_write_header(FILE *out, bool with_truth)
{
	return raw_csv_write_header_lines(out, with_truth, NULL, 0);
}

/* %.9g keeps a value to ~1e-9 relative, far below sensor resolution, so replaying a recording
 * reproduces the daemon's headings. Unknown truth is written as "nan", which the parser reads
 * back as unknown. */
int raw_csv_write_row_lines(FILE *out, const struct sample *s, const struct raw_truth *truth, unsigned lines,
			    size_t count)
{
	int n = fprintf(out, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", s->t_s, s->accel_mps2[0], s->accel_mps2[1],
			s->accel_mps2[2], s->mag_ut[0], s->mag_ut[1], s->mag_ut[2]);
	if (n >= 0 && truth)
		n = fprintf(out, ",%.6f,%.6f,%.6f", truth->heading_mag_deg, truth->pitch_deg, truth->roll_deg);
	for (size_t i = 0; n >= 0 && i < count && i < RAW_CSV_DISRUPTORS_MAX; i++)
		n = fputs((lines >> i) & 1u ? ",1" : ",0", out) == EOF ? -1 : n;
	if (n >= 0)
		n = fputc('\n', out) == EOF ? -1 : n;
	return n < 0 ? -EIO : 0;
}

int raw_csv_write_row(FILE *out, const struct sample *s, const struct raw_truth *truth)
{
	return raw_csv_write_row_lines(out, s, truth, 0, 0);
}
