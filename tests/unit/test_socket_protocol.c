/* test_socket_protocol: command parsing (valid, malformed, fuzzed) and message building
 * (round trips through the wire format with a stated tolerance). */
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "headingd/publish/socket/socket_line.h"
#include "headingd/publish/socket/socket_protocol.h"

static int parse(const char *line, struct socket_command *cmd, struct error_info *err)
{
	return socket_protocol_parse_command(line, strlen(line), cmd, err);
}

static void test_valid_commands(void)
{
	struct socket_command cmd;
	struct error_info err;

	CHECK_INT_EQ(parse("{\"cmd\":\"watch\"}", &cmd, &err), 0);
	CHECK_INT_EQ(cmd.kind, SOCKET_CMD_WATCH);
	CHECK(cmd.watch_enable && !cmd.watch_raw && !cmd.requires_auth && cmd.args != NULL);
	socket_command_release(&cmd);
	CHECK(cmd.args == NULL);

	CHECK_INT_EQ(parse("  {\"cmd\":\"watch\",\"enable\":false}\r", &cmd, &err), 0);
	CHECK(cmd.kind == SOCKET_CMD_WATCH && !cmd.watch_enable);
	socket_command_release(&cmd);

	CHECK_INT_EQ(parse("{\"raw\":true,\"cmd\":\"watch\"}\n", &cmd, &err), 0);
	CHECK(cmd.watch_enable && cmd.watch_raw);
	socket_command_release(&cmd);

	CHECK_INT_EQ(parse("{\"cmd\":\"poll\"}", &cmd, &err), 0);
	CHECK(cmd.kind == SOCKET_CMD_POLL && !cmd.requires_auth);
	socket_command_release(&cmd);
	CHECK_INT_EQ(parse("{\"cmd\":\"status\"}", &cmd, &err), 0);
	CHECK(cmd.kind == SOCKET_CMD_STATUS && !cmd.requires_auth && strcmp(cmd.name, "status") == 0);
	socket_command_release(&cmd);
	CHECK_INT_EQ(parse("{\"cmd\":\"version\"}", &cmd, &err), 0);
	CHECK(cmd.kind == SOCKET_CMD_VERSION);
	socket_command_release(&cmd);

	CHECK_INT_EQ(parse("{\"cmd\":\"reload\"}", &cmd, &err), 0);
	CHECK(cmd.kind == SOCKET_CMD_RELOAD && cmd.requires_auth);
	socket_command_release(&cmd);

	/* disruptor forget NAME: authorised only; anything else is refused saying what to give */
	CHECK_INT_EQ(parse("{\"cmd\":\"disruptor\",\"action\":\"forget\",\"name\":\"left\"}", &cmd, &err), 0);
	CHECK(cmd.kind == SOCKET_CMD_DISRUPTOR && cmd.requires_auth && !strcmp(cmd.action, "forget"));
	CHECK(!strcmp(json_string_value(json_object_get(cmd.args, "name")), "left"));
	socket_command_release(&cmd);
	CHECK_INT_EQ(parse("{\"cmd\":\"disruptor\",\"action\":\"learn\",\"name\":\"left\"}", &cmd, &err), -EINVAL);
	CHECK(strstr(err.text, "\"action\": \"forget\"") != NULL);
	CHECK_INT_EQ(parse("{\"cmd\":\"disruptor\",\"action\":\"forget\"}", &cmd, &err), -EINVAL);
	CHECK_INT_EQ(parse("{\"cmd\":\"disruptor\",\"action\":\"forget\",\"name\":\"a\",\"x\":1}", &cmd, &err),
		     -EINVAL);
	CHECK(strstr(err.text, "allowed: action, name") != NULL);

	/* calibrate: the whole object is handed on, every action but progress needs auth */
	CHECK_INT_EQ(parse("{\"cmd\":\"calibrate\",\"action\":\"start\",\"method\":\"ellipsoid\",\"timeout\":60}",
			   &cmd, &err), 0);
	CHECK(cmd.kind == SOCKET_CMD_CALIBRATE && cmd.requires_auth && strcmp(cmd.action, "start") == 0);
	CHECK(strcmp(json_string_value(json_object_get(cmd.args, "method")), "ellipsoid") == 0);
	CHECK_INT_EQ(json_integer_value(json_object_get(cmd.args, "timeout")), 60);
	socket_command_release(&cmd);
	CHECK_INT_EQ(parse("{\"cmd\":\"calibrate\",\"action\":\"progress\"}", &cmd, &err), 0);
	CHECK(cmd.kind == SOCKET_CMD_CALIBRATE && !cmd.requires_auth);
	socket_command_release(&cmd);
	{
		static const char *const privileged[] = { "cancel", "fit", "apply", "rollback" };
		size_t i;

		for (i = 0; i < 4; i++) {
			char line[96];

			snprintf(line, sizeof(line), "{\"cmd\":\"calibrate\",\"action\":\"%s\"}", privileged[i]);
			CHECK_INT_EQ(parse(line, &cmd, &err), 0);
			CHECK_MSG(cmd.requires_auth, "%s", privileged[i]);
			socket_command_release(&cmd);
		}
	}

	/* blank line: nothing to do, not an error (gpsd clients send keep-alive newlines) */
	CHECK_INT_EQ(parse("   \r\n", &cmd, &err), 0);
	CHECK(cmd.kind == SOCKET_CMD_NONE && cmd.args == NULL);
	/* not NUL-terminated: only len bytes count */
	CHECK_INT_EQ(socket_protocol_parse_command("{\"cmd\":\"poll\"}XYZ", 14, &cmd, &err), 0);
	CHECK(cmd.kind == SOCKET_CMD_POLL);
	socket_command_release(&cmd);
}

static void test_malformed_commands(void)
{
	static const char *const bad[] = {
		"hello",
		"[1,2]",
		"\"watch\"",
		"{}",
		"{\"cmd\":5}",
		"{\"cmd\":null}",
		"{\"cmd\":\"shutdown\"}",
		"{\"cmd\":\"WATCH\"}",
		"{\"cmd\":\"watch\",\"enable\":\"yes\"}",
		"{\"cmd\":\"watch\",\"raw\":1}",
		"{\"cmd\":\"watch\",\"rwa\":true}",
		"{\"cmd\":\"poll\",\"extra\":1}",
		"{\"cmd\":\"reload\",\"force\":true}",
		"{\"cmd\":\"calibrate\"}",
		"{\"cmd\":\"calibrate\",\"action\":\"explode\"}",
		"{\"cmd\":\"calibrate\",\"action\":7}",
		"{\"cmd\":\"poll\",\"cmd\":\"reload\"}",
		"{\"cmd\":\"poll\"",
		"{\"cmd\":\"poll\"}{\"cmd\":\"poll\"}",
		"{\"cmd\":\"poll\"} x",
	};
	struct socket_command cmd;
	struct error_info err;
	size_t i;

	for (i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		int rc = parse(bad[i], &cmd, &err);

		CHECK_MSG(rc == -EINVAL, "\"%s\" gave %d", bad[i], rc);
		CHECK_MSG(cmd.args == NULL && err.text[0] != '\0', "\"%s\"", bad[i]);
	}
	/* the ERROR names the command when it was readable, never an unknown name */
	CHECK_INT_EQ(parse("{\"cmd\":\"watch\",\"enable\":3}", &cmd, &err), -EINVAL);
	CHECK(cmd.name && strcmp(cmd.name, "watch") == 0);
	CHECK(strstr(err.text, "enable") != NULL);
	CHECK_INT_EQ(parse("{\"cmd\":\"rm -rf\"}", &cmd, &err), -EINVAL);
	CHECK(cmd.name == NULL && strstr(err.text, "rm -rf") == NULL);
	/* calibrate fields of the wrong type are refused, naming the field (not defaulted) */
	{
		static const struct { const char *line, *field; } wrong[] = {
			{ "{\"cmd\":\"calibrate\",\"action\":\"start\",\"method\":7}", "\"method\"" },
			{ "{\"cmd\":\"calibrate\",\"action\":\"start\",\"method\":null}", "\"method\"" },
			{ "{\"cmd\":\"calibrate\",\"action\":\"start\",\"timeout\":\"x\"}", "\"timeout\"" },
			{ "{\"cmd\":\"calibrate\",\"action\":\"start\",\"timeout\":-5}", "\"timeout\"" },
			{ "{\"cmd\":\"calibrate\",\"action\":\"start\",\"accel\":\"yes\"}", "\"accel\"" },
			{ "{\"cmd\":\"calibrate\",\"action\":\"start\",\"accel\":1}", "\"accel\"" },
			{ "{\"cmd\":\"calibrate\",\"action\":\"fit\",\"samples\":\"true\"}", "\"samples\"" },
		};

		for (i = 0; i < sizeof(wrong) / sizeof(wrong[0]); i++) {
			CHECK_MSG(parse(wrong[i].line, &cmd, &err) == -EINVAL, "%s accepted", wrong[i].line);
			CHECK_MSG(cmd.name && strcmp(cmd.name, "calibrate") == 0, "%s", wrong[i].line);
			CHECK_MSG(strstr(err.text, wrong[i].field) != NULL, "%s: \"%s\" does not name %s",
				  wrong[i].line, err.text, wrong[i].field);
		}
		/* the right types still pass */
		CHECK_INT_EQ(parse("{\"cmd\":\"calibrate\",\"action\":\"start\",\"method\":\"planar\","
				   "\"timeout\":0,\"accel\":true}", &cmd, &err), 0);
		socket_command_release(&cmd);
		CHECK_INT_EQ(parse("{\"cmd\":\"calibrate\",\"action\":\"start\",\"timeout\":2.5}", &cmd, &err), 0);
		socket_command_release(&cmd);
	}
	/* an embedded NUL byte is not JSON */
	CHECK_INT_EQ(socket_protocol_parse_command("{\"cmd\":\"po\0ll\"}", 15, &cmd, &err), -EINVAL);
}

/* Deterministic fuzzing: mutate valid lines byte by byte; the parser must never crash, and
 * success must always come with a consistent struct. ASan/UBSan check the memory side. */
static void test_fuzz(void)
{
	static const char *const seeds[] = {
		"{\"cmd\":\"watch\",\"enable\":true,\"raw\":false}",
		"{\"cmd\":\"calibrate\",\"action\":\"start\",\"method\":\"auto\",\"goal\":[1,2,{\"a\":null}]}",
		"{\"cmd\":\"poll\"}",
	};
	uint32_t state = 12345u;
	unsigned accepted = 0, refused = 0, i;
	int bad_consistency = 0;

	for (i = 0; i < 20000; i++) {
		char line[160];
		const char *seed = seeds[i % 3];
		size_t len = strlen(seed);
		struct socket_command cmd;
		struct error_info err;
		unsigned k, mutations;

		memcpy(line, seed, len);
		state = state * 1664525u + 1013904223u;
		mutations = 1 + (state >> 28);
		for (k = 0; k < mutations; k++) {
			state = state * 1664525u + 1013904223u;
			line[(state >> 8) % len] = (char)(state >> 24);
		}
		state = state * 1664525u + 1013904223u;
		if ((state >> 30) == 0)
			len = (state >> 8) % len;   /* truncation */
		if (socket_protocol_parse_command(line, len, &cmd, &err) == 0) {
			accepted++;
			if (cmd.kind != SOCKET_CMD_NONE && (!json_is_object(cmd.args) || !cmd.name))
				bad_consistency++;
			if (cmd.kind == SOCKET_CMD_CALIBRATE && !socket_protocol_calibrate_action_known(cmd.action))
				bad_consistency++;
			socket_command_release(&cmd);
		} else {
			refused++;
			if (cmd.args != NULL || err.text[0] == '\0')
				bad_consistency++;
		}
	}
	CHECK_INT_EQ(bad_consistency, 0);
	CHECK(accepted > 0 && refused > 0);
	printf("fuzz: %u accepted, %u refused\n", accepted, refused);
}

static json_t *wire(json_t *obj)
{
	size_t len;
	char *line = socket_protocol_serialize(obj, &len);
	json_t *back;

	json_decref(obj);
	CHECK(line != NULL);
	if (!line)
		return NULL;
	/* one line, compact, exactly one newline at the end */
	CHECK(len > 1 && line[len - 1] == '\n' && memchr(line, '\n', len - 1) == NULL);
	CHECK_INT_EQ(strlen(line), len);
	back = json_loadb(line, len, 0, NULL);
	free(line);
	CHECK(back != NULL);
	return back;
}

static void test_heading(void)
{
	struct heading_output h, back;
	int64_t utime = 0;
	json_t *obj, *reject;
	struct error_info err;

	memset(&h, 0, sizeof(h));
	h.t_s = 86399.123456;
	h.heading_mag_deg = 359.87654321;
	h.heading_true_deg = 3.5;
	h.heading_grid_deg = 2.25;
	h.declination_deg = 3.62345678;
	h.convergence_deg = 1.25;
	h.pitch_deg = -12.5;
	h.roll_deg = 45.125;
	h.field_ut = 49.876;
	h.dip_deg = 66.5;
	h.valid = false;
	h.reject = HEADING_REJECT_FIELD | HEADING_REJECT_HOLDOFF;
	h.age_s = 0.75;
	h.declination_flagged = true;
	obj = wire(socket_protocol_build_heading(&h, 1700000000123456LL));
	if (!obj)
		return;
	CHECK(strcmp(socket_protocol_message_class(obj), "HEADING") == 0);
	CHECK_INT_EQ(json_integer_value(json_object_get(obj, "utime")), 1700000000123456LL);
	/* 12 significant digits on the wire */
	CHECK_NEAR(json_number_value(json_object_get(obj, "heading_mag")), 359.87654321, 1e-9);
	CHECK_NEAR(json_number_value(json_object_get(obj, "t")), 86399.123456, 1e-6);
	CHECK_NEAR(json_number_value(json_object_get(obj, "age")), 0.75, 1e-12);
	reject = json_object_get(obj, "reject");
	CHECK(json_array_size(reject) == 2);
	CHECK(strcmp(json_string_value(json_array_get(reject, 0)), "field") == 0);
	CHECK(strcmp(json_string_value(json_array_get(reject, 1)), "holdoff") == 0);
	CHECK(json_is_false(json_object_get(obj, "valid")));
	CHECK_INT_EQ(socket_protocol_parse_heading(obj, &back, &utime, &err), 0);
	CHECK_INT_EQ(utime, 1700000000123456LL);
	CHECK_NEAR(back.heading_true_deg, 3.5, 1e-12);
	CHECK_NEAR(back.heading_grid_deg, 2.25, 1e-12);
	CHECK_NEAR(back.declination_deg, 3.62345678, 1e-9);
	CHECK_NEAR(back.convergence_deg, 1.25, 1e-12);
	CHECK_NEAR(back.pitch_deg, -12.5, 1e-12);
	CHECK_NEAR(back.roll_deg, 45.125, 1e-12);
	CHECK_NEAR(back.field_ut, 49.876, 1e-9);
	CHECK_NEAR(back.dip_deg, 66.5, 1e-12);
	CHECK(!back.valid && back.reject == h.reject && back.declination_flagged);
	json_decref(obj);

	/* no location: true/grid/declination/convergence go out as null and come back NAN */
	h.heading_true_deg = h.heading_grid_deg = h.declination_deg = h.convergence_deg = NAN;
	h.valid = true;
	h.reject = 0;
	obj = wire(socket_protocol_build_heading(&h, 0));
	if (!obj)
		return;
	CHECK(json_is_null(json_object_get(obj, "heading_true")));
	CHECK(json_is_null(json_object_get(obj, "convergence")));
	CHECK(json_object_get(obj, "utime") == NULL);
	CHECK(json_array_size(json_object_get(obj, "reject")) == 0);
	CHECK_INT_EQ(socket_protocol_parse_heading(obj, &back, &utime, &err), 0);
	CHECK(isnan(back.heading_true_deg) && isnan(back.declination_deg) && back.valid && utime == 0);
	json_decref(obj);

	/* every reject bit has a name on the wire */
	h.reject = (1u << HEADING_REJECT_COUNT) - 1;
	obj = wire(socket_protocol_build_heading(&h, 0));
	CHECK(obj && json_array_size(json_object_get(obj, "reject")) == HEADING_REJECT_COUNT);
	json_decref(obj);
}

static void test_version_error_watch(void)
{
	json_t *obj = wire(socket_protocol_build_version());

	if (obj) {
		CHECK(strcmp(socket_protocol_message_class(obj), "VERSION") == 0);
		const char *release = json_string_value(json_object_get(obj, "release"));

		/* tests are not given HEADINGD_VERSION: a "major.minor..." string is what clients need */
		CHECK(release && release[0] >= '0' && release[0] <= '9' && strchr(release, '.') != NULL);
		CHECK_INT_EQ(json_integer_value(json_object_get(obj, "proto_major")), 1);
		CHECK_INT_EQ(json_integer_value(json_object_get(obj, "proto_minor")), 0);
		json_decref(obj);
	}
	obj = wire(socket_protocol_build_error("poll", "no \"heading\"\nyet"));
	if (obj) {
		CHECK(strcmp(socket_protocol_message_class(obj), "ERROR") == 0);
		CHECK(strcmp(json_string_value(json_object_get(obj, "cmd")), "poll") == 0);
		CHECK(strcmp(json_string_value(json_object_get(obj, "message")), "no \"heading\"\nyet") == 0);
		json_decref(obj);
	}
	obj = wire(socket_protocol_build_watch(true, false));
	if (obj) {
		CHECK(json_is_true(json_object_get(obj, "enable")) && json_is_false(json_object_get(obj, "raw")));
		json_decref(obj);
	}
}

static void test_status(void)
{
	struct socket_status st;
	json_t *extra = json_pack("{s:{s:f},s:s}", "calibration_session", "coverage", 0.42, "class", "BOGUS");
	json_t *obj, *gates;

	socket_status_init(&st);
	st.part = "LSM303AGR";
	st.sensor_state = "ok";
	st.rate_configured_hz = 100.0;
	st.rate_measured_hz = 99.5;
	st.calibrated = true;
	st.calibration_method = "ellipsoid";
	st.calibration_expected_error_deg = 0.8;
	st.counters.samples = 1000;
	st.counters.valid = 900;
	st.counters.rejected[1] = 77;  /* dip */
	st.uptime_s = 12.5;
	st.clients = 3;
	st.extra = extra;
	obj = wire(socket_protocol_build_status(&st));
	json_decref(extra);
	if (!obj)
		return;
	CHECK(strcmp(socket_protocol_message_class(obj), "STATUS") == 0);  /* extra cannot override */
	CHECK(strcmp(json_string_value(json_object_get(obj, "part")), "LSM303AGR") == 0);
	CHECK_NEAR(json_number_value(json_object_get(obj, "rate_measured_hz")), 99.5, 1e-12);
	CHECK(json_is_null(json_object_get(obj, "last_error")));
	CHECK(json_is_null(json_object_get(obj, "last_heading_age_s")));
	CHECK(json_is_true(json_object_get(json_object_get(obj, "calibration"), "calibrated")));
	CHECK(json_is_null(json_object_get(json_object_get(obj, "calibration"), "residual_pct")));
	gates = json_object_get(obj, "gates");
	CHECK_INT_EQ(json_integer_value(json_object_get(gates, "samples")), 1000);
	CHECK_INT_EQ(json_integer_value(json_object_get(json_object_get(gates, "rejected"), "dip")), 77);
	CHECK_INT_EQ(json_integer_value(json_object_get(json_object_get(gates, "rejected"), "field")), 0);
	CHECK_INT_EQ(json_integer_value(json_object_get(obj, "clients")), 3);
	CHECK_NEAR(json_number_value(json_object_get(json_object_get(obj, "calibration_session"), "coverage")),
		   0.42, 1e-12);
	json_decref(obj);
}

static void test_raw(void)
{
	struct sample s, back;
	struct raw_truth truth = { 123.25, -5.5, 7.75 }, truth_back;
	bool has_truth = false;
	struct error_info err;
	json_t *obj;

	memset(&s, 0, sizeof(s));
	s.t_s = 3.01;
	s.accel_mps2[0] = 0.1;
	s.accel_mps2[1] = -0.2;
	s.accel_mps2[2] = 9.80665;
	s.mag_ut[0] = 20.5;
	s.mag_ut[1] = -3.25;
	s.mag_ut[2] = -44.125;
	s.has_accel = s.has_mag = true;
	s.saturated = SAMPLE_SAT_MAG_Z;
	obj = wire(socket_protocol_build_raw(&s, &truth));
	if (!obj)
		return;
	CHECK_INT_EQ(socket_protocol_parse_raw(obj, &back, &truth_back, &has_truth, &err), 0);
	CHECK(has_truth && back.has_accel && back.has_mag && !back.has_temperature);
	CHECK_NEAR(back.accel_mps2[2], 9.80665, 1e-10);
	CHECK_NEAR(back.mag_ut[2], -44.125, 1e-10);
	CHECK_INT_EQ(back.saturated, SAMPLE_SAT_MAG_Z);
	CHECK_NEAR(truth_back.heading_mag_deg, 123.25, 1e-12);
	CHECK_NEAR(truth_back.roll_deg, 7.75, 1e-12);
	json_decref(obj);

	s.has_temperature = true;
	s.temperature_c = 21.5;
	obj = wire(socket_protocol_build_raw(&s, NULL));
	if (!obj)
		return;
	CHECK(json_object_get(obj, "true_heading_mag") == NULL);
	CHECK_INT_EQ(socket_protocol_parse_raw(obj, &back, NULL, &has_truth, &err), 0);
	CHECK(!has_truth && back.has_temperature);
	CHECK_NEAR(back.temperature_c, 21.5, 1e-12);
	/* the [disruptors] lines ride along by name */
	{
		static const char *const names[2] = { "left", "right" };
		const char *got[4];
		unsigned lines = 0;

		CHECK_INT_EQ(socket_protocol_parse_raw_lines(obj, got, 4, &lines), 0);
		CHECK_INT_EQ(socket_protocol_raw_add_lines(obj, names, 2, 2u), 0);
		json_t *again = wire(json_incref(obj));
		CHECK_INT_EQ(socket_protocol_parse_raw_lines(again, got, 4, &lines), 2);
		CHECK(!strcmp(got[0], "left") && !strcmp(got[1], "right"));
		CHECK_INT_EQ(lines, 2u);
		json_decref(again);
	}
	/* a HEADING is not a RAW */
	CHECK_INT_EQ(socket_protocol_parse_heading(obj, &(struct heading_output){ 0 }, NULL, &err), -EINVAL);
	json_decref(obj);
}

/* Whether line holds "key":TEXT followed by ',' or '}', TEXT being printf's "%.*f" of v
 * (null for a non-finite v): the wire's digits are exactly printf's. */
static bool line_has_real(const char *line, const char *key, double v, int decimals)
{
	char want[400];
	const char *at;

	if (isfinite(v))
		snprintf(want, sizeof(want), "\"%s\":%.*f", key, decimals, v);
	else
		snprintf(want, sizeof(want), "\"%s\":null", key);
	at = strstr(line, want);
	return at && (at[strlen(want)] == ',' || at[strlen(want)] == '}');
}

/* A real read back from the line against the value sent: null for non-finite, else within
 * half a unit of the last decimal (plus the parse's own rounding, a few ulp). */
static bool real_within(const json_t *v, double sent, int decimals)
{
	double got, tol;

	if (!isfinite(sent))
		return json_is_null(v);
	if (!json_is_number(v))
		return false;
	got = json_number_value(v);
	tol = 0.5 * pow(10.0, -decimals) * (1.0 + 1e-9) + 4.0 * (nextafter(fabs(sent), INFINITY) - fabs(sent));
	return fabs(got - sent) <= tol;
}

/* The reused HEADING line (written fixed-point, socket_line_heading_format) against the
 * values it was given and the reference object (socket_protocol_build_heading): over 2000
 * samples whose angles, gate bits, NaN/number changes and utime presence vary, plus edge
 * values (negative zero, rounding to 360, 1e300, subnormals, infinities, utime beyond 2^53),
 * each line is one JSON object ending in its only newline, with the reference's members in
 * the reference's order, t and age within 0.5e-6 and the angles and field within 0.5e-9 of
 * the doubles, each real's text exactly printf's "%.6f" / "%.9f", and it reads back through
 * the client's parser to the same flags, mask and utime. */
static void test_heading_line(void)
{
	static const double edges[] = { -0.0, 359.9999999995, 359.99999999949, 1e300, -1e300, 4.9e-324,
					-2.5e-10, 0.5e-9, 1.5e-9, INFINITY, -INFINITY, 1e17, -123456.0000000005 };
	static const char *const real_keys[] = { "heading_mag", "heading_true", "heading_grid", "declination",
						 "convergence", "pitch", "roll", "field", "dip" };
	struct socket_line line = { 0 };
	unsigned bad_text = 0, bad_json = 0, bad_members = 0, bad_values = 0, bad_digits = 0, bad_back = 0;
	size_t longest = 0;
	uint64_t state = 99;

	for (int i = 0; i < 2000 + (int)(sizeof(edges) / sizeof(edges[0])); i++) {
		struct heading_output h, back;
		double *angles[] = { &h.heading_mag_deg, &h.heading_true_deg, &h.heading_grid_deg,
				     &h.declination_deg, &h.convergence_deg, &h.pitch_deg, &h.roll_deg,
				     &h.field_ut, &h.dip_deg, &h.age_s };
		int64_t utime = (i / 700) % 2 ? 0 : 1700000000000000LL + i * 10000LL;
		int64_t utime_back = -1;
		json_t *obj, *ref;
		const char *key;
		json_t *value;
		void *ref_it;
		struct error_info err;

		memset(&h, 0, sizeof(h));
		h.t_s = 1234.5 + i * 0.01;
		for (size_t k = 0; k < sizeof(angles) / sizeof(angles[0]); k++) {
			state = state * 6364136223846793005ULL + 1442695040888963407ULL;
			*angles[k] = (state >> 40) % 17 == 0 ? NAN : (double)(state >> 11) / 9007199254740992.0 * 360.0 - 90.0;
		}
		if (i >= 2000) {
			/* every real at once at an edge value; utime past 2^53 and negative */
			double e = edges[i - 2000];

			for (size_t k = 0; k < sizeof(angles) / sizeof(angles[0]); k++)
				*angles[k] = e;
			h.t_s = e;
			utime = i % 2 ? INT64_MAX : -(INT64_C(1) << 60) - 7;
		}
		state = state * 6364136223846793005ULL + 1442695040888963407ULL;
		h.reject = (state >> 33) % 5 == 0 ? (unsigned)(state >> 20) & ((1u << HEADING_REJECT_COUNT) - 1) : 0;
		if (i == 1999)
			h.reject = (1u << HEADING_REJECT_COUNT) - 1;
		h.valid = h.reject == 0;
		h.declination_flagged = i % 3 == 0;
		CHECK_INT_EQ(socket_line_heading_format(&line, &h, utime), 0);
		if (!line.text)
			break;
		if (line.len < 2 || strlen(line.text) != line.len || line.text[line.len - 1] != '\n' ||
		    memchr(line.text, '\n', line.len - 1) != NULL || line.len + 1 > line.cap)
			bad_text++;
		if (line.len > longest)
			longest = line.len;
		obj = json_loadb(line.text, line.len, JSON_REJECT_DUPLICATES, NULL);
		if (!json_is_object(obj)) {
			if (bad_json++ == 0)
				printf("heading line %d is not a JSON object: %s", i, line.text);
			json_decref(obj);
			continue;
		}
		/* the reference's members, in its order, of the same JSON types (reals may be null) */
		ref = socket_protocol_build_heading(&h, utime);
		ref_it = json_object_iter(ref);
		json_object_foreach(obj, key, value) {
			json_t *r = ref_it ? json_object_iter_value(ref_it) : NULL;
			bool same_type = r && (json_typeof(r) == json_typeof(value) ||
					       (json_is_number(r) && json_is_number(value)));

			if (!ref_it || strcmp(json_object_iter_key(ref_it), key) != 0 || !same_type ||
			    (json_is_string(r) && strcmp(json_string_value(r), json_string_value(value)) != 0) ||
			    (json_is_array(r) && !json_equal(r, value)) ||
			    (json_is_integer(r) && !json_equal(r, value))) {
				if (bad_members++ == 0)
					printf("heading line %d: member %s differs from the reference\n", i, key);
			}
			ref_it = ref_it ? json_object_iter_next(ref, ref_it) : NULL;
		}
		if (ref_it)
			bad_members++;
		json_decref(ref);
		/* the values, to the stated decimals, and their exact text */
		if (!real_within(json_object_get(obj, "t"), h.t_s, 6) ||
		    !real_within(json_object_get(obj, "age"), h.age_s, 6))
			bad_values++;
		if (!line_has_real(line.text, "t", h.t_s, 6) || !line_has_real(line.text, "age", h.age_s, 6))
			bad_digits++;
		for (size_t k = 0; k < sizeof(real_keys) / sizeof(real_keys[0]); k++) {
			if (!real_within(json_object_get(obj, real_keys[k]), *angles[k], 9)) {
				if (bad_values++ == 0)
					printf("heading line %d: %s %.17g is off: %s", i, real_keys[k], *angles[k], line.text);
			}
			if (!line_has_real(line.text, real_keys[k], *angles[k], 9)) {
				if (bad_digits++ == 0)
					printf("heading line %d: %s is not printf's %%.9f of %.17g: %s", i, real_keys[k],
					       *angles[k], line.text);
			}
		}
		/* and the client reads it back */
		if (isfinite(h.t_s)) {
			if (socket_protocol_parse_heading(obj, &back, &utime_back, &err) != 0 || utime_back != utime ||
			    back.valid != h.valid || back.reject != h.reject ||
			    back.declination_flagged != h.declination_flagged)
				bad_back++;
		}
		json_decref(obj);
	}
	CHECK_INT_EQ(bad_text, 0);
	CHECK_INT_EQ(bad_json, 0);
	CHECK_INT_EQ(bad_members, 0);
	CHECK_INT_EQ(bad_values, 0);
	CHECK_INT_EQ(bad_digits, 0);
	CHECK_INT_EQ(bad_back, 0);
	printf("heading line: %zu bytes at most over the run\n", longest);
	socket_line_free(&line);
	CHECK(line.text == NULL);
}

/* The RAW line (socket_line_raw_format) against its values and the reference object
 * (socket_protocol_build_raw): over 1000 samples with and without accel, mag, temperature
 * and truth, NaN and edge values, one JSON object per line with the reference's members in
 * its order, t within 0.5e-6 and the rest within 0.5e-9, each real's text printf's, the
 * client's parse back; and its "t" is the HEADING line's "t" text for the same sample. */
static void test_raw_line(void)
{
	static const char *const keys[] = { "ax", "mx", "ay", "my", "az", "mz" };
	struct socket_line line = { 0 }, heading = { 0 };
	unsigned bad_json = 0, bad_members = 0, bad_values = 0, bad_digits = 0, bad_back = 0, bad_t = 0;
	uint64_t state = 7;

	for (int i = 0; i < 1000; i++) {
		struct sample s, back;
		struct raw_truth truth = { 0 }, truth_back;
		struct heading_output h;
		bool with_truth = i % 4 != 0, has_truth = false;
		double vals[6], *each[] = { &s.t_s, &truth.heading_mag_deg, &truth.pitch_deg, &truth.roll_deg,
					     &s.temperature_c };
		json_t *obj, *ref, *value;
		const char *key;
		void *it;
		const char *t_raw, *t_head;
		struct error_info err;

		memset(&s, 0, sizeof(s));
		for (int k = 0; k < 6; k++) {
			state = state * 6364136223846793005ULL + 1442695040888963407ULL;
			vals[k] = (state >> 40) % 23 == 0 ? NAN : ((double)(state >> 11) / 9007199254740992.0 - 0.5) * 200.0;
		}
		for (int k = 0; k < 3; k++) {
			s.accel_mps2[k] = vals[k];
			s.mag_ut[k] = vals[3 + k];
		}
		for (size_t k = 0; k < sizeof(each) / sizeof(each[0]); k++) {
			state = state * 6364136223846793005ULL + 1442695040888963407ULL;
			*each[k] = (double)(state >> 11) / 9007199254740992.0 * 1e6 - (k == 0 ? 0.0 : 5e5);
		}
		if (i == 1)
			s.t_s = 1e7 + 0.0000005; /* a 116-day uptime; a tie at the 6th decimal */
		if (i == 2)
			truth.pitch_deg = -0.0;
		s.has_accel = i % 3 != 1;
		s.has_mag = i % 5 != 2;
		s.has_temperature = i % 2 == 0;
		s.saturated = (unsigned)(state >> 50);
		/* every third sample with two disruptor lines (a third, longer name on some) */
		static const char *const line_names[] = { "wheel_motor", "pump", "winch-0123456789abcdef" };
		size_t line_count = i % 3 == 0 ? 2 + (i % 2) : 0;
		unsigned lines = (unsigned)i & 7u;

		CHECK_INT_EQ(socket_line_raw_format(&line, &s, with_truth ? &truth : NULL, line_names, line_count, lines), 0);
		obj = json_loadb(line.text, line.len, JSON_REJECT_DUPLICATES, NULL);
		if (!json_is_object(obj) || line.text[line.len - 1] != '\n' || memchr(line.text, '\n', line.len - 1)) {
			if (bad_json++ == 0)
				printf("raw line %d is not one JSON object line: %s", i, line.text);
			json_decref(obj);
			continue;
		}
		ref = socket_protocol_build_raw(&s, with_truth ? &truth : NULL);
		if (line_count) {
			CHECK_INT_EQ(socket_protocol_raw_add_lines(ref, line_names, line_count, lines), 0);
			if (!json_equal(json_object_get(ref, "disruptors"), json_object_get(obj, "disruptors")))
				bad_members++;
		}
		it = json_object_iter(ref);
		json_object_foreach(obj, key, value) {
			json_t *r = it ? json_object_iter_value(it) : NULL;

			if (!it || strcmp(json_object_iter_key(it), key) != 0 ||
			    !(json_typeof(r) == json_typeof(value) || (json_is_number(r) && json_is_number(value))) ||
			    ((json_is_integer(r) || json_is_string(r)) && !json_equal(r, value)))
				bad_members++;
			it = it ? json_object_iter_next(ref, it) : NULL;
		}
		if (it)
			bad_members++;
		json_decref(ref);
		if (!real_within(json_object_get(obj, "t"), s.t_s, 6) || !line_has_real(line.text, "t", s.t_s, 6))
			bad_values++;
		for (int k = 0; k < 6; k++) {
			double v = k % 2 == 0 ? (s.has_accel ? s.accel_mps2[k / 2] : NAN) : (s.has_mag ? s.mag_ut[k / 2] : NAN);

			if (!real_within(json_object_get(obj, keys[k]), v, 9))
				bad_values++;
			if (!line_has_real(line.text, keys[k], v, 9))
				bad_digits++;
		}
		if (s.has_temperature && !line_has_real(line.text, "temp", s.temperature_c, 9))
			bad_digits++;
		if (with_truth && (!line_has_real(line.text, "true_heading_mag", truth.heading_mag_deg, 9) ||
				   !line_has_real(line.text, "true_pitch", truth.pitch_deg, 9) ||
				   !line_has_real(line.text, "true_roll", truth.roll_deg, 9)))
			bad_digits++;
		/* a vector with a null axis reads back as absent, as the client reads any RAW */
		if (socket_protocol_parse_raw(obj, &back, &truth_back, &has_truth, &err) != 0 ||
		    has_truth != with_truth || back.saturated != s.saturated ||
		    back.has_accel != (s.has_accel && isfinite(vals[0]) && isfinite(vals[1]) && isfinite(vals[2])) ||
		    back.has_mag != (s.has_mag && isfinite(vals[3]) && isfinite(vals[4]) && isfinite(vals[5])) ||
		    back.has_temperature != s.has_temperature)
			bad_back++;
		json_decref(obj);
		/* the HEADING of the same sample: the same "t" text */
		memset(&h, 0, sizeof(h));
		h.t_s = s.t_s;
		CHECK_INT_EQ(socket_line_heading_format(&heading, &h, 0), 0);
		t_raw = strstr(line.text, "\"t\":");
		t_head = strstr(heading.text, "\"t\":");
		if (!t_raw || !t_head || strcspn(t_raw, ",") != strcspn(t_head, ",") ||
		    strncmp(t_raw, t_head, strcspn(t_raw, ",")) != 0)
			bad_t++;
	}
	CHECK_INT_EQ(bad_json, 0);
	CHECK_INT_EQ(bad_members, 0);
	CHECK_INT_EQ(bad_values, 0);
	CHECK_INT_EQ(bad_digits, 0);
	CHECK_INT_EQ(bad_back, 0);
	CHECK_INT_EQ(bad_t, 0);
	socket_line_free(&line);
	socket_line_free(&heading);
}

int main(void)
{
	test_valid_commands();
	test_malformed_commands();
	test_fuzz();
	test_heading();
	test_heading_line();
	test_raw_line();
	test_version_error_watch();
	test_status();
	test_raw();
	return check_exit();
}
