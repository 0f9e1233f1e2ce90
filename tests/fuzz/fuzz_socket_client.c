/* fuzz_socket_client: the client side of the socket protocol (`headingd record`, `watch`,
 * tests): socket_protocol_message_class, socket_protocol_parse_heading and
 * socket_protocol_parse_raw, two ways.
 *
 * Text mode (any input not starting with 'B'): the bytes are one line from a server, decoded
 * with jansson as a client does and handed to all three readers. Properties: no crash, 0 or
 * -EINVAL with a message, and a HEADING or RAW that reads back builds again to an object that
 * reads back to the same values.
 *
 * Build mode ('B' then bytes): the bytes fill a struct heading_output and a struct sample
 * (any doubles, NaN and infinities included, any flags), the server's builders turn them into
 * JSON, socket_protocol_serialize makes the line, and the client reads it back. Property: what
 * the daemon sends, its own client reads, with every finite value kept to the 12 digits the
 * line carries and every non-finite one as NaN; and the HEADING line the daemon actually
 * sends (socket_line_heading_format, fixed decimals) reads back to every value within half
 * its last decimal (6 for t and age, 9 for the rest) and to the same flags, mask and utime,
 * and the RAW line likewise. */
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <string.h>

#include "fuzz_check.h"
#include "headingd/publish/socket/socket_line.h"
#include "headingd/publish/socket/socket_protocol.h"

struct byte_reader {
	const uint8_t *p;
	size_t n;
};

static uint64_t take_u64(struct byte_reader *r)
{
	uint64_t v = 0;

	for (int i = 0; i < 8; i++) {
		v = (v << 8) | (r->n ? *r->p : 0u);
		if (r->n) {
			r->p++;
			r->n--;
		}
	}
	return v;
}

static double take_double(struct byte_reader *r)
{
	uint64_t bits = take_u64(r);
	double v;

	memcpy(&v, &bits, sizeof(v));
	return v;
}

/* b is a (parsed) a: equal to the printed precision, non-finite as NaN. */
static bool kept(double a, double b)
{
	if (!isfinite(a))
		return isnan(b);
	return isfinite(b) && fabs(a - b) <= 1e-11 * fabs(a);
}

static json_t *reparse(const json_t *obj)
{
	size_t len;
	char *line;
	json_t *back;
	json_error_t jerr;

	FUZZ_REQUIRE(obj != NULL, "builder returned NULL");
	line = socket_protocol_serialize(obj, &len);
	FUZZ_REQUIRE(line && len > 0 && line[len - 1] == '\n' && memchr(line, '\n', len - 1) == NULL,
		     "serialised message is not one line");
	back = json_loadb(line, len, 0, &jerr);
	FUZZ_REQUIRE(back != NULL, "the daemon's own line is not JSON (%s): %s", jerr.text, line);
	free(line);
	return back;
}

static void check_heading_kept(const struct heading_output *h, int64_t utime, const struct heading_output *b,
			       int64_t butime)
{
	FUZZ_REQUIRE(kept(h->t_s, b->t_s) && kept(h->heading_mag_deg, b->heading_mag_deg) &&
			     kept(h->heading_true_deg, b->heading_true_deg) &&
			     kept(h->heading_grid_deg, b->heading_grid_deg) &&
			     kept(h->declination_deg, b->declination_deg) &&
			     kept(h->convergence_deg, b->convergence_deg) && kept(h->pitch_deg, b->pitch_deg) &&
			     kept(h->roll_deg, b->roll_deg) && kept(h->field_ut, b->field_ut) &&
			     kept(h->dip_deg, b->dip_deg) && kept(h->age_s, b->age_s),
		     "a HEADING number changed on the way");
	FUZZ_REQUIRE(h->valid == b->valid && h->reject == b->reject &&
			     h->declination_flagged == b->declination_flagged && utime == butime,
		     "a HEADING flag changed on the way");
}

/* b is a (parsed) a printed to decimals: within half the last decimal (and the parse's own
 * rounding), non-finite as NaN. */
static bool kept_fixed(double a, double b, int decimals)
{
	if (!isfinite(a))
		return isnan(b);
	return isfinite(b) &&
	       fabs(a - b) <= 0.5 * pow(10.0, -decimals) * (1.0 + 1e-9) + 4.0 * (nextafter(fabs(a), INFINITY) - fabs(a));
}

/* The line the daemon sends for h, read back as a client reads it. */
static void check_heading_line(const struct heading_output *h, int64_t utime)
{
	struct socket_line line = { 0 };
	struct heading_output b;
	struct error_info err;
	int64_t butime = 0;
	json_error_t jerr;
	json_t *obj;

	FUZZ_REQUIRE(socket_line_heading_format(&line, h, utime) == 0, "the HEADING line was not written");
	FUZZ_REQUIRE(line.len > 0 && line.text[line.len - 1] == '\n' && memchr(line.text, '\n', line.len - 1) == NULL &&
			     line.len < line.cap,
		     "the HEADING line is not one line inside its buffer");
	obj = json_loadb(line.text, line.len, JSON_REJECT_DUPLICATES, &jerr);
	FUZZ_REQUIRE(obj != NULL, "the daemon's HEADING line is not JSON (%s): %s", jerr.text, line.text);
	FUZZ_REQUIRE(socket_protocol_parse_heading(obj, &b, &butime, &err) == 0, "the HEADING line does not read back: %s",
		     err.text);
	FUZZ_REQUIRE(kept_fixed(h->t_s, b.t_s, 6) && kept_fixed(h->age_s, b.age_s, 6) &&
			     kept_fixed(h->heading_mag_deg, b.heading_mag_deg, 9) &&
			     kept_fixed(h->heading_true_deg, b.heading_true_deg, 9) &&
			     kept_fixed(h->heading_grid_deg, b.heading_grid_deg, 9) &&
			     kept_fixed(h->declination_deg, b.declination_deg, 9) &&
			     kept_fixed(h->convergence_deg, b.convergence_deg, 9) &&
			     kept_fixed(h->pitch_deg, b.pitch_deg, 9) && kept_fixed(h->roll_deg, b.roll_deg, 9) &&
			     kept_fixed(h->field_ut, b.field_ut, 9) && kept_fixed(h->dip_deg, b.dip_deg, 9),
		     "a HEADING line number is off by more than its decimals: %s", line.text);
	FUZZ_REQUIRE(h->valid == b.valid && h->reject == b.reject && h->declination_flagged == b.declination_flagged &&
			     utime == butime,
		     "a HEADING line flag changed on the way: %s", line.text);
	json_decref(obj);
	socket_line_free(&line);
}

/* The RAW line the daemon sends for s, read back as a client reads it. */
static void check_raw_line(const struct sample *s, const struct raw_truth *truth)
{
	struct socket_line line = { 0 };
	struct sample b;
	struct raw_truth tb;
	struct error_info err;
	bool has_truth = false;
	json_t *obj;

	FUZZ_REQUIRE(socket_line_raw_format(&line, s, truth, NULL, 0, 0) == 0, "the RAW line was not written");
	obj = json_loadb(line.text, line.len, JSON_REJECT_DUPLICATES, NULL);
	FUZZ_REQUIRE(obj != NULL && line.len < line.cap, "the daemon's RAW line is not JSON: %s", line.text);
	FUZZ_REQUIRE(socket_protocol_parse_raw(obj, &b, &tb, &has_truth, &err) == 0, "the RAW line does not read back: %s",
		     err.text);
	FUZZ_REQUIRE(kept_fixed(s->t_s, b.t_s, 6) && has_truth == (truth != NULL) && b.saturated == s->saturated,
		     "RAW line t, truth or saturated changed: %s", line.text);
	for (int k = 0; k < 3; k++)
		FUZZ_REQUIRE(kept_fixed(s->has_accel ? s->accel_mps2[k] : NAN, b.accel_mps2[k], 9) &&
				     kept_fixed(s->has_mag ? s->mag_ut[k] : NAN, b.mag_ut[k], 9),
			     "RAW line axis %d is off by more than its decimals: %s", k, line.text);
	if (truth)
		FUZZ_REQUIRE(kept_fixed(truth->heading_mag_deg, tb.heading_mag_deg, 9) &&
				     kept_fixed(truth->pitch_deg, tb.pitch_deg, 9) && kept_fixed(truth->roll_deg, tb.roll_deg, 9),
			     "RAW line truth is off: %s", line.text);
	json_decref(obj);
	socket_line_free(&line);
}

static void check_raw_kept(const struct sample *s, const struct raw_truth *truth, const struct sample *b,
			   const struct raw_truth *btruth, bool has_truth)
{
	FUZZ_REQUIRE(kept(s->t_s, b->t_s), "RAW t");
	for (int k = 0; k < 3; k++) {
		FUZZ_REQUIRE(kept(s->has_accel ? s->accel_mps2[k] : NAN, b->accel_mps2[k]), "RAW accel %d", k);
		FUZZ_REQUIRE(kept(s->has_mag ? s->mag_ut[k] : NAN, b->mag_ut[k]), "RAW mag %d", k);
	}
	FUZZ_REQUIRE(b->saturated == s->saturated, "RAW saturated");
	FUZZ_REQUIRE(b->has_temperature == (s->has_temperature && isfinite(s->temperature_c)), "RAW temp flag");
	if (b->has_temperature)
		FUZZ_REQUIRE(kept(s->temperature_c, b->temperature_c), "RAW temp");
	FUZZ_REQUIRE(has_truth == (truth != NULL), "RAW truth presence");
	if (truth)
		FUZZ_REQUIRE(kept(truth->heading_mag_deg, btruth->heading_mag_deg) &&
				     kept(truth->pitch_deg, btruth->pitch_deg) && kept(truth->roll_deg, btruth->roll_deg),
			     "RAW truth values");
}

static void build_mode(const uint8_t *data, size_t size)
{
	struct byte_reader r = { data, size };
	struct heading_output h, hb;
	struct sample s, sb;
	struct raw_truth truth, tb;
	struct error_info err;
	uint64_t flags;
	int64_t utime, butime = -1;
	bool has_truth = false, with_truth;
	json_t *obj, *back;
	int rc;

	memset(&h, 0, sizeof(h));
	h.t_s = take_double(&r);
	h.heading_mag_deg = take_double(&r);
	h.heading_true_deg = take_double(&r);
	h.heading_grid_deg = take_double(&r);
	h.declination_deg = take_double(&r);
	h.convergence_deg = take_double(&r);
	h.pitch_deg = take_double(&r);
	h.roll_deg = take_double(&r);
	h.field_ut = take_double(&r);
	h.dip_deg = take_double(&r);
	h.age_s = take_double(&r);
	flags = take_u64(&r);
	h.valid = flags & 1u;
	h.declination_flagged = flags & 2u;
	h.reject = (unsigned)(flags >> 32);
	utime = (int64_t)take_u64(&r);
	/* Every heading is stamped with its sample's monotonic time: never NaN or infinite. */
	if (!isfinite(h.t_s))
		h.t_s = 0;

	obj = socket_protocol_build_heading(&h, utime);
	back = reparse(obj);
	rc = socket_protocol_parse_heading(back, &hb, &butime, &err);
	FUZZ_REQUIRE(rc == 0, "the daemon's HEADING does not read back: %s", err.text);
	check_heading_kept(&h, utime, &hb, butime);
	json_decref(obj);
	json_decref(back);
	check_heading_line(&h, utime);

	memset(&s, 0, sizeof(s));
	s.t_s = take_double(&r);
	for (int k = 0; k < 3; k++)
		s.accel_mps2[k] = take_double(&r);
	for (int k = 0; k < 3; k++)
		s.mag_ut[k] = take_double(&r);
	s.temperature_c = take_double(&r);
	truth.heading_mag_deg = take_double(&r);
	truth.pitch_deg = take_double(&r);
	truth.roll_deg = take_double(&r);
	flags = take_u64(&r);
	s.has_accel = flags & 1u;
	s.has_mag = flags & 2u;
	s.has_temperature = flags & 4u;
	with_truth = flags & 8u;
	s.saturated = (unsigned)(flags >> 32);
	/* Likewise a sample's t is its read's monotonic time. */
	if (!isfinite(s.t_s))
		s.t_s = 0;

	obj = socket_protocol_build_raw(&s, with_truth ? &truth : NULL);
	back = reparse(obj);
	rc = socket_protocol_parse_raw(back, &sb, &tb, &has_truth, &err);
	FUZZ_REQUIRE(rc == 0, "the daemon's RAW does not read back: %s", err.text);
	check_raw_kept(&s, with_truth ? &truth : NULL, &sb, &tb, has_truth);
	json_decref(obj);
	json_decref(back);
	check_raw_line(&s, with_truth ? &truth : NULL);
}

static void text_mode(const uint8_t *data, size_t size)
{
	json_error_t jerr;
	struct heading_output h, h2;
	struct sample s, s2;
	struct raw_truth truth, truth2;
	struct error_info err;
	int64_t utime = 0, utime2 = 0;
	bool has_truth = false, has_truth2 = false;
	json_t *obj = json_loadb((const char *)data, size, 0, &jerr);
	const char *cls;
	int rc;

	if (!obj) {
		FUZZ_NOTE("not JSON: %s", jerr.text);
		return;
	}
	cls = socket_protocol_message_class(obj);
	FUZZ_REQUIRE(!cls || json_is_object(obj), "a class from a non-object");

	rc = socket_protocol_parse_heading(obj, &h, &utime, &err);
	FUZZ_REQUIRE(rc == 0 || (rc == -EINVAL && err.text[0] != '\0'), "HEADING rc %d", rc);
	FUZZ_NOTE("HEADING: %s", rc == 0 ? "read" : err.text);
	if (rc == 0) {
		json_t *again = socket_protocol_build_heading(&h, utime), *back = reparse(again);

		FUZZ_REQUIRE(cls && strcmp(cls, "HEADING") == 0, "a HEADING from class %s", cls ? cls : "(none)");
		rc = socket_protocol_parse_heading(back, &h2, &utime2, &err);
		FUZZ_REQUIRE(rc == 0, "a HEADING rebuilt from a read one does not read back: %s", err.text);
		check_heading_kept(&h, utime, &h2, utime2);
		json_decref(again);
		json_decref(back);
	}
	/* Without a utime out-parameter and without an error sink: both optional. */
	(void)socket_protocol_parse_heading(obj, &h, NULL, NULL);

	rc = socket_protocol_parse_raw(obj, &s, &truth, &has_truth, &err);
	FUZZ_REQUIRE(rc == 0 || (rc == -EINVAL && err.text[0] != '\0'), "RAW rc %d", rc);
	FUZZ_NOTE("RAW: %s", rc == 0 ? "read" : err.text);
	if (rc == 0) {
		json_t *again = socket_protocol_build_raw(&s, has_truth ? &truth : NULL), *back = reparse(again);

		FUZZ_REQUIRE(cls && strcmp(cls, "RAW") == 0, "a RAW from class %s", cls ? cls : "(none)");
		rc = socket_protocol_parse_raw(back, &s2, &truth2, &has_truth2, &err);
		FUZZ_REQUIRE(rc == 0, "a RAW rebuilt from a read one does not read back: %s", err.text);
		check_raw_kept(&s, has_truth ? &truth : NULL, &s2, &truth2, has_truth2);
		json_decref(again);
		json_decref(back);
	}
	/* truth is optional (a caller that ignores ground truth). */
	(void)socket_protocol_parse_raw(obj, &s, NULL, &has_truth, NULL);
	json_decref(obj);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (size > 0 && data[0] == 'B')
		build_mode(data + 1, size - 1);
	else
		text_mode(data, size);
	return 0;
}
