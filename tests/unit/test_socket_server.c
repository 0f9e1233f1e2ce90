/* test_socket_server: the Unix-socket server over real AF_UNIX sockets in a temp dir.
 *
 * One thread plays both sides: the server is pumped with socket_server_dispatch() while the
 * test's clients read and write non-blocking sockets. Covered: socket file mode/group and
 * stale-file handling, VERSION greeting, peer credentials, several watchers receiving every
 * heading in order while a client that never reads is dropped, malformed input and over-long
 * lines answered with ERROR and no state change, max_clients, half-close, authorisation of
 * state-changing commands (a forked child running as nobody), and no busy EPOLLOUT when idle. */
#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "check.h"
#include "headingd/publish/socket/socket_server.h"

#define LINE_MAX_BYTES 256
#define QUEUE_BYTES 8192

struct tclient {
	int fd;
	char buf[1 << 16];
	size_t used;
	bool eof;
};

struct fake_daemon {
	unsigned control_calls;
	char last_control[32];
	unsigned disconnects;
	uint64_t last_disconnected;
	unsigned status_calls;
};

static char dir[40];
static char sock_path[96];

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void fake_status(void *user, struct socket_status *st)
{
	((struct fake_daemon *)user)->status_calls++;
	st->part = "simulator";
	st->sensor_state = "ok";
	st->rate_configured_hz = 100.0;
}

static json_t *fake_control(void *user, const struct socket_command *cmd, const struct socket_peer *peer)
{
	struct fake_daemon *d = user;

	(void)peer;
	d->control_calls++;
	snprintf(d->last_control, sizeof(d->last_control), "%s", cmd->action ? cmd->action : cmd->name);
	return json_pack("{s:s,s:s}", "class", "CONTROL", "done", d->last_control);
}

static void fake_disconnected(void *user, uint64_t id)
{
	struct fake_daemon *d = user;

	d->disconnects++;
	d->last_disconnected = id;
}

/* Let the server handle whatever is pending (a few rounds, no sleeping beyond ms). */
static void pump(struct socket_server *srv, int ms)
{
	struct pollfd p = { .fd = socket_server_fd(srv), .events = POLLIN };
	double end = now_s() + ms * 1e-3;

	do {
		if (poll(&p, 1, 1) > 0)
			socket_server_dispatch(srv);
	} while (now_s() < end);
}

static int tclient_connect(struct tclient *c)
{
	struct sockaddr_un addr = { .sun_family = AF_UNIX };

	memset(c, 0, sizeof(*c));
	snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", sock_path);
	c->fd = socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (c->fd < 0)
		return -errno;
	if (connect(c->fd, (struct sockaddr *)&addr, sizeof(addr)) < 0)
		return -errno;
	return 0;
}

static void tclient_send(struct tclient *c, const char *text)
{
	size_t len = strlen(text), off = 0;

	while (off < len) {
		ssize_t n = send(c->fd, text + off, len - off, MSG_NOSIGNAL);

		if (n <= 0)
			return;
		off += (size_t)n;
	}
}

/* Read what is available (non-blocking). */
static void tclient_fill(struct tclient *c)
{
	while (c->used < sizeof(c->buf)) {
		ssize_t n = recv(c->fd, c->buf + c->used, sizeof(c->buf) - c->used, MSG_DONTWAIT);

		if (n == 0)
			c->eof = true;
		if (n <= 0)
			return;
		c->used += (size_t)n;
	}
}

/* Next complete line as JSON, or NULL. */
static json_t *tclient_take(struct tclient *c)
{
	char *nl = memchr(c->buf, '\n', c->used);
	json_t *obj;
	size_t len;

	if (!nl)
		return NULL;
	len = (size_t)(nl - c->buf) + 1;
	obj = json_loadb(c->buf, len - 1, 0, NULL);
	memmove(c->buf, c->buf + len, c->used - len);
	c->used -= len;
	return obj ? obj : json_string("(unparseable line)");
}

/* Pump the server until c has a line (or timeout). */
static json_t *tclient_next(struct socket_server *srv, struct tclient *c, int timeout_ms)
{
	double end = now_s() + timeout_ms * 1e-3;
	json_t *obj;

	for (;;) {
		tclient_fill(c);
		obj = tclient_take(c);
		if (obj || c->eof || now_s() > end)
			return obj;
		pump(srv, 1);
	}
}

static bool is_class(const json_t *obj, const char *cls)
{
	const char *got = socket_protocol_message_class(obj);

	return got && strcmp(got, cls) == 0;
}

static json_t *request(struct socket_server *srv, struct tclient *c, const char *line)
{
	tclient_send(c, line);
	return tclient_next(srv, c, 2000);
}

static void test_config(struct socket_server_config *cfg, const char *group, unsigned mode)
{
	socket_server_config_defaults(cfg);
	cfg->path = sock_path;
	cfg->mode = mode;
	cfg->group = group;
	cfg->max_clients = 4;
	cfg->max_line_bytes = LINE_MAX_BYTES;
	cfg->max_output_bytes = QUEUE_BYTES;
}

static struct socket_server *open_server_with(struct fake_daemon *d, const struct socket_server_config *cfg,
					      struct error_info *err)
{
	struct socket_server_callbacks cb = { d, fake_status, fake_control, fake_disconnected };

	return socket_server_open(cfg, &cb, err);
}

static struct socket_server *open_server(struct fake_daemon *d, const char *group, unsigned mode,
					 struct error_info *err)
{
	struct socket_server_config cfg;

	test_config(&cfg, group, mode);
	return open_server_with(d, &cfg, err);
}

static void test_socket_file(void)
{
	struct fake_daemon d = { 0 };
	struct error_info err;
	struct socket_server *srv, *second;
	struct group *nog = getgrnam("nogroup");
	struct stat st;
	int fd;

	/* a regular file in the way is somebody's: refused and left alone */
	fd = open(sock_path, O_CREAT | O_WRONLY | O_CLOEXEC, 0600);
	CHECK(fd >= 0);
	if (fd >= 0)
		close(fd);
	srv = open_server(&d, NULL, 0660, &err);
	CHECK(srv == NULL);
	CHECK_INT_EQ(err.code, -EEXIST);
	CHECK(strstr(err.text, "not a socket") != NULL);
	CHECK(stat(sock_path, &st) == 0 && S_ISREG(st.st_mode));
	unlink(sock_path);

	/* a stale socket (its owner died without unlinking) is replaced */
	{
		struct sockaddr_un addr = { .sun_family = AF_UNIX };

		snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", sock_path);
		fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
		CHECK(bind(fd, (struct sockaddr *)&addr, sizeof(addr)) == 0);
		close(fd);
	}
	srv = open_server(&d, nog ? "nogroup" : NULL, 0660, &err);
	CHECK_MSG(srv != NULL, "%s", err.text);
	if (!srv)
		return;
	CHECK(lstat(sock_path, &st) == 0 && S_ISSOCK(st.st_mode));
	CHECK_INT_EQ(st.st_mode & 07777, 0660);
	if (nog)
		CHECK_INT_EQ(st.st_gid, nog->gr_gid);
	else
		printf("note: no group \"nogroup\": socket group not checked\n");

	/* a live socket belongs to another instance: refused, the first keeps working */
	second = open_server(&d, NULL, 0660, &err);
	CHECK(second == NULL);
	CHECK_INT_EQ(err.code, -EADDRINUSE);
	{
		struct tclient c;
		json_t *v;

		CHECK_INT_EQ(tclient_connect(&c), 0);
		v = tclient_next(srv, &c, 2000);
		CHECK(is_class(v, "VERSION"));
		CHECK_INT_EQ(json_integer_value(json_object_get(v, "proto_major")), 1);
		json_decref(v);
		close(c.fd);
	}
	/* an unknown group is a configuration error naming the group */
	socket_server_close(srv);
	CHECK(lstat(sock_path, &st) < 0 && errno == ENOENT);   /* close removes our socket */
	srv = open_server(&d, "no-such-group-xyz", 0660, &err);
	CHECK(srv == NULL && strstr(err.text, "no-such-group-xyz") != NULL);
	socket_server_close(srv);
}

static int compare_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

static void make_heading(struct heading_output *h, int i)
{
	memset(h, 0, sizeof(*h));
	h->t_s = i * 0.01;
	h->heading_mag_deg = fmod(i * 0.7, 360.0);
	h->heading_true_deg = h->heading_grid_deg = h->declination_deg = h->convergence_deg = NAN;
	h->field_ut = 50.0;
	h->dip_deg = 65.0;
	h->valid = true;
}

/* Count HEADING lines, check their t runs 0, 1, 2, ... (x 0.01) without a gap. */
static void drain_headings(struct tclient *c, int *next, int *out_of_order)
{
	json_t *obj;

	tclient_fill(c);
	while ((obj = tclient_take(c)) != NULL) {
		if (is_class(obj, "HEADING")) {
			int t = (int)lround(json_number_value(json_object_get(obj, "t")) * 100.0);

			if (t != *next)
				(*out_of_order)++;
			*next = t + 1;
		}
		json_decref(obj);
		tclient_fill(c);
	}
}

static void test_watchers_and_stuck_client(void)
{
	enum { N = 3000 };
	struct fake_daemon d = { 0 };
	struct error_info err;
	struct socket_server *srv = open_server(&d, NULL, 0660, &err);
	struct tclient a, b, stuck;
	struct socket_server_stats stats;
	struct socket_peer peers[8];
	size_t n_peers, i;
	int next_a = 0, next_b = 0, bad_a = 0, bad_b = 0;
	uint64_t stuck_id = 0;
	static double broadcast_s[N];
	double p50_s, p99_s;
	json_t *obj;
	int k;

	CHECK_MSG(srv != NULL, "%s", err.text);
	if (!srv)
		return;
	CHECK_INT_EQ(tclient_connect(&a), 0);
	CHECK_INT_EQ(tclient_connect(&b), 0);
	CHECK_INT_EQ(tclient_connect(&stuck), 0);
	pump(srv, 5);
	n_peers = socket_server_list_clients(srv, peers, 8);
	CHECK_INT_EQ(n_peers, 3);
	/* SO_PEERCRED: the kernel's view of who connected */
	for (i = 0; i < n_peers && i < 8; i++) {
		CHECK_INT_EQ(peers[i].pid, getpid());
		CHECK_INT_EQ(peers[i].uid, geteuid());
		CHECK_INT_EQ(peers[i].gid, getegid());
		CHECK(peers[i].client_id != 0);
	}
	stuck_id = peers[2].client_id;

	/* poll before any heading: an ERROR saying why */
	obj = tclient_next(srv, &a, 2000);   /* VERSION */
	CHECK(is_class(obj, "VERSION"));
	json_decref(obj);
	obj = request(srv, &a, "{\"cmd\":\"poll\"}\n");
	CHECK(is_class(obj, "ERROR"));
	json_decref(obj);

	/* several watch commands in one packet, the stuck one too */
	tclient_send(&a, "{\"cmd\":\"watch\"}\n");
	tclient_send(&b, "{\"cmd\":\"watch\"}\n");
	tclient_send(&stuck, "{\"cmd\":\"watch\"}\n");
	pump(srv, 10);
	socket_server_get_stats(srv, &stats);
	CHECK_INT_EQ(stats.watchers, 3);
	/* b: VERSION then WATCH */
	obj = tclient_next(srv, &b, 2000);
	CHECK(is_class(obj, "VERSION"));
	json_decref(obj);
	obj = tclient_next(srv, &b, 2000);
	CHECK(is_class(obj, "WATCH") && json_is_true(json_object_get(obj, "enable")));
	json_decref(obj);
	obj = tclient_next(srv, &a, 2000);
	CHECK(is_class(obj, "WATCH"));
	json_decref(obj);

	/* 3000 headings (~1 MB): far more than the stuck client's socket buffer plus its queue */
	for (k = 0; k < N; k++) {
		struct heading_output h;
		double t0;

		make_heading(&h, k);
		t0 = now_s();
		socket_server_broadcast_heading(srv, &h, 1700000000000000LL + k * 10000LL);
		broadcast_s[k] = now_s() - t0;
		socket_server_dispatch(srv);
		drain_headings(&a, &next_a, &bad_a);
		drain_headings(&b, &next_b, &bad_b);
	}
	pump(srv, 20);
	drain_headings(&a, &next_a, &bad_a);
	drain_headings(&b, &next_b, &bad_b);
	CHECK_INT_EQ(next_a, N);
	CHECK_INT_EQ(next_b, N);
	CHECK_INT_EQ(bad_a, 0);
	CHECK_INT_EQ(bad_b, 0);
	socket_server_get_stats(srv, &stats);
	CHECK_INT_EQ(stats.dropped_slow, 1);
	CHECK_INT_EQ(stats.clients, 2);
	CHECK_INT_EQ(stats.watchers, 2);
	CHECK_INT_EQ(d.disconnects, 1);
	CHECK(d.last_disconnected == stuck_id);
	/* never blocking: a broadcast is a few syscalls, not a wait for the slow reader (a
	 * blocking server would hang here). p99, not max: on a loaded 2-core machine any call can
	 * be preempted for a scheduler tick or two. */
	qsort(broadcast_s, N, sizeof(broadcast_s[0]), compare_double);
	p50_s = broadcast_s[N / 2];
	p99_s = broadcast_s[N * 99 / 100];
	CHECK_MSG(p99_s < 0.005, "broadcast p99 %.3f ms", p99_s * 1e3);
	printf("watchers: %d and %d of %d headings in order, stuck client dropped; broadcast p50 %.1f us, "
	       "p99 %.1f us, max %.1f us\n", next_a, next_b, N, p50_s * 1e6, p99_s * 1e6, broadcast_s[N - 1] * 1e6);
	/* the stuck client finds what the kernel had buffered, then EOF: nothing left hanging */
	{
		size_t total = 0;
		char sink[65536];
		ssize_t got;

		while ((got = recv(stuck.fd, sink, sizeof(sink), MSG_DONTWAIT)) > 0)
			total += (size_t)got;
		CHECK(got == 0);
		CHECK(total > 0);
	}
	close(stuck.fd);

	/* poll returns the latest heading */
	obj = request(srv, &a, "{\"cmd\":\"poll\"}\n");
	CHECK(is_class(obj, "HEADING"));
	CHECK_NEAR(json_number_value(json_object_get(obj, "t")), (N - 1) * 0.01, 1e-9);
	CHECK_INT_EQ(json_integer_value(json_object_get(obj, "utime")), 1700000000000000LL + (N - 1) * 10000LL);
	json_decref(obj);

	/* malformed input: ERROR, and the watch state is unchanged */
	obj = request(srv, &a, "this is not json\n");
	CHECK(is_class(obj, "ERROR"));
	json_decref(obj);
	obj = request(srv, &a, "{\"cmd\":\"watch\",\"enable\":\"no\"}\n");
	CHECK(is_class(obj, "ERROR"));
	CHECK(strcmp(json_string_value(json_object_get(obj, "cmd")), "watch") == 0);
	json_decref(obj);
	obj = request(srv, &a, "{\"cmd\":\"reload\",\"now\":true}\n");
	CHECK(is_class(obj, "ERROR"));
	json_decref(obj);
	socket_server_get_stats(srv, &stats);
	CHECK_INT_EQ(stats.watchers, 2);
	CHECK_INT_EQ(d.control_calls, 0);
	CHECK_INT_EQ(stats.malformed, 3);

	/* over-long line: one ERROR, the rest of the line is skipped, the connection stays usable */
	{
		char longline[3 * LINE_MAX_BYTES];

		memset(longline, 'x', sizeof(longline) - 2);
		longline[0] = '{';
		longline[sizeof(longline) - 2] = '\n';
		longline[sizeof(longline) - 1] = '\0';
		obj = request(srv, &a, longline);
		CHECK(is_class(obj, "ERROR"));
		CHECK(obj && strstr(json_string_value(json_object_get(obj, "message")), "longer than 256") != NULL);
		json_decref(obj);
		/* a 100 KB flood without newline: still one ERROR, bounded memory, not dropped */
		for (k = 0; k < 50; k++) {
			memset(longline, 'y', sizeof(longline) - 1);
			longline[sizeof(longline) - 1] = '\0';
			tclient_send(&b, longline);
			pump(srv, 1);
		}
		tclient_send(&b, "\n{\"cmd\":\"version\"}\n");
		pump(srv, 10);
		drain_headings(&b, &next_b, &bad_b);  /* ERROR + VERSION are skipped by the counter... */
	}
	obj = request(srv, &a, "{\"cmd\":\"status\"}\n");
	CHECK(is_class(obj, "STATUS"));
	CHECK(obj && strcmp(json_string_value(json_object_get(obj, "part")), "simulator") == 0);
	CHECK_INT_EQ(json_integer_value(json_object_get(obj, "clients")), 2);
	CHECK_INT_EQ(json_integer_value(json_object_get(obj, "watchers")), 2);
	CHECK_INT_EQ(json_integer_value(json_object_get(obj, "clients_dropped")), 1);
	json_decref(obj);
	socket_server_get_stats(srv, &stats);
	CHECK_INT_EQ(stats.clients, 2);
	CHECK_INT_EQ(stats.malformed, 5);  /* + one long line from a, one flood from b */

	/* stop watching: no more headings for a */
	obj = request(srv, &a, "{\"cmd\":\"watch\",\"enable\":false}\n");
	CHECK(is_class(obj, "WATCH") && json_is_false(json_object_get(obj, "enable")));
	json_decref(obj);
	{
		struct heading_output h;

		make_heading(&h, N);
		socket_server_broadcast_heading(srv, &h, 0);
		pump(srv, 5);
		tclient_fill(&a);
		CHECK_INT_EQ(a.used, 0);
	}

	/* idle: no client has output pending, so EPOLLOUT is not armed and the fd is quiet */
	pump(srv, 5);
	drain_headings(&b, &next_b, &bad_b);
	{
		struct pollfd p = { .fd = socket_server_fd(srv), .events = POLLIN };

		CHECK_INT_EQ(poll(&p, 1, 0), 0);
	}
	close(a.fd);
	close(b.fd);
	pump(srv, 5);
	socket_server_get_stats(srv, &stats);
	CHECK_INT_EQ(stats.clients, 0);
	socket_server_close(srv);
}

static void test_limits_and_half_close(void)
{
	struct fake_daemon d = { 0 };
	struct error_info err;
	struct socket_server *srv = open_server(&d, NULL, 0660, &err);
	struct tclient c[5];
	struct socket_server_stats stats;
	json_t *obj;
	int i;

	CHECK_MSG(srv != NULL, "%s", err.text);
	if (!srv)
		return;
	for (i = 0; i < 4; i++) {
		CHECK_INT_EQ(tclient_connect(&c[i]), 0);
		pump(srv, 2);
	}
	/* the fifth is told why and closed */
	CHECK_INT_EQ(tclient_connect(&c[4]), 0);
	obj = tclient_next(srv, &c[4], 2000);
	CHECK(is_class(obj, "ERROR"));
	CHECK(obj && strstr(json_string_value(json_object_get(obj, "message")), "no free client slot") != NULL);
	json_decref(obj);
	obj = tclient_next(srv, &c[4], 500);
	CHECK(obj == NULL && c[4].eof);
	close(c[4].fd);
	socket_server_get_stats(srv, &stats);
	CHECK_INT_EQ(stats.refused_full, 1);
	CHECK_INT_EQ(stats.clients, 4);

	/* half-close: the reply still arrives, then the server closes */
	obj = tclient_next(srv, &c[0], 2000);
	CHECK(is_class(obj, "VERSION"));
	json_decref(obj);
	tclient_send(&c[0], "{\"cmd\":\"version\"}");   /* no newline: ends with the stream */
	shutdown(c[0].fd, SHUT_WR);
	obj = tclient_next(srv, &c[0], 2000);
	CHECK(is_class(obj, "VERSION"));
	json_decref(obj);
	obj = tclient_next(srv, &c[0], 500);
	CHECK(obj == NULL && c[0].eof);
	close(c[0].fd);
	pump(srv, 5);
	socket_server_get_stats(srv, &stats);
	CHECK_INT_EQ(stats.clients, 3);
	/* a slot is free again */
	CHECK_INT_EQ(tclient_connect(&c[0]), 0);
	obj = tclient_next(srv, &c[0], 2000);
	CHECK(is_class(obj, "VERSION"));
	json_decref(obj);

	/* out of file descriptors: the newcomer is told why instead of the listener spinning */
	{
		struct rlimit old, low;
		int fds[128], nfds = 0;
		struct tclient extra;
		unsigned long refused_before;

		close(c[1].fd);   /* make room under max_clients: this is about descriptors */
		pump(srv, 5);
		socket_server_get_stats(srv, &stats);
		refused_before = stats.refused_full;
		getrlimit(RLIMIT_NOFILE, &old);
		low = old;
		low.rlim_cur = 96;
		CHECK(setrlimit(RLIMIT_NOFILE, &low) == 0);
		while (nfds < 128 && (fds[nfds] = dup(0)) >= 0)
			nfds++;
		CHECK(nfds < 128 && errno == EMFILE);
		close(fds[--nfds]);                   /* exactly one left: the client's socket */
		CHECK_INT_EQ(tclient_connect(&extra), 0);
		pump(srv, 5);
		obj = tclient_next(srv, &extra, 1000);
		CHECK(is_class(obj, "ERROR"));
		CHECK(obj && strstr(json_string_value(json_object_get(obj, "message")), "file descriptors") != NULL);
		json_decref(obj);
		socket_server_get_stats(srv, &stats);
		CHECK_INT_EQ(stats.refused_full, refused_before + 1);
		close(extra.fd);
		while (nfds > 0)
			close(fds[--nfds]);
		setrlimit(RLIMIT_NOFILE, &old);
		/* and accepting works again */
		CHECK_INT_EQ(tclient_connect(&c[1]), 0);
		obj = tclient_next(srv, &c[1], 2000);
		CHECK(is_class(obj, "VERSION"));
		json_decref(obj);
	}

	/* control as the test's own user (root or the daemon's user: always allowed) */
	obj = request(srv, &c[0], "{\"cmd\":\"calibrate\",\"action\":\"start\",\"method\":\"auto\"}\n");
	CHECK(is_class(obj, "CONTROL"));
	CHECK_INT_EQ(d.control_calls, 1);
	CHECK(strcmp(d.last_control, "start") == 0);
	json_decref(obj);
	obj = request(srv, &c[0], "{\"cmd\":\"reload\"}\n");
	CHECK(is_class(obj, "CONTROL"));
	CHECK(strcmp(d.last_control, "reload") == 0);
	json_decref(obj);
	for (i = 0; i < 4; i++)
		close(c[i].fd);
	pump(srv, 5);
	socket_server_close(srv);
}

/* Child: connect as nobody, send each line, expect each reply class; exit 0 when all match. */
static int child_as_nobody(const char *const *lines, const char *const *classes, size_t n)
{
	struct tclient c;
	size_t i;

	if (setgroups(0, NULL) < 0 || setgid(65534) < 0 || setuid(65534) < 0)
		return 10;
	if (tclient_connect(&c) < 0)
		return 11;
	fcntl(c.fd, F_SETFL, 0);   /* blocking is fine for the child */
	for (i = 0; i <= n; i++) {
		json_t *obj;
		struct pollfd p = { .fd = c.fd, .events = POLLIN };

		for (;;) {
			if (poll(&p, 1, 3000) <= 0)
				return 12;
			tclient_fill(&c);
			obj = tclient_take(&c);
			if (obj || c.eof)
				break;
		}
		if (!obj)
			return 13;
		if (!is_class(obj, i == 0 ? "VERSION" : classes[i - 1])) {
			fprintf(stderr, "child: reply %zu: %s\n", i, json_dumps(obj, 0));
			return 20 + (int)i;
		}
		if (i > 0 && is_class(obj, "ERROR") &&
		    !strstr(json_string_value(json_object_get(obj, "message")), "permission denied"))
			return 30 + (int)i;
		json_decref(obj);
		if (i < n)
			tclient_send(&c, lines[i]);
	}
	close(c.fd);
	return 0;
}

static int run_child(struct socket_server *srv, const char *const *lines, const char *const *classes, size_t n)
{
	int status = -1;
	pid_t pid = fork();
	double end;

	if (pid == 0)
		_exit(child_as_nobody(lines, classes, n));
	end = now_s() + 10.0;
	while (waitpid(pid, &status, WNOHANG) == 0 && now_s() < end)
		pump(srv, 2);
	if (now_s() >= end) {
		kill(pid, SIGKILL);
		waitpid(pid, &status, 0);
	}
	return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static void test_authorisation(void)
{
	static const char *const lines[] = {
		"{\"cmd\":\"reload\"}\n",
		"{\"cmd\":\"calibrate\",\"action\":\"apply\"}\n",
		"{\"cmd\":\"calibrate\",\"action\":\"progress\"}\n",
		"{\"cmd\":\"status\"}\n",
	};
	static const char *const refused[] = { "ERROR", "ERROR", "CONTROL", "STATUS" };
	static const char *const allowed[] = { "CONTROL", "CONTROL", "CONTROL", "STATUS" };
	struct fake_daemon d = { 0 };
	struct error_info err;
	struct socket_server *srv;
	struct socket_server_stats stats;
	int rc;

	if (geteuid() != 0 || !getgrnam("nogroup")) {
		printf("SKIP authorisation: needs root (to run a client as nobody) and group nogroup\n");
		return;
	}
	/* nobody (gid nogroup) reaches the socket through its group, like a user in headingd's */
	chmod(dir, 0755);
	srv = open_server(&d, "nogroup", 0660, &err);
	CHECK_MSG(srv != NULL, "%s", err.text);
	if (!srv)
		return;
	rc = run_child(srv, lines, refused, 4);
	CHECK_INT_EQ(rc, 0);
	CHECK_INT_EQ(d.control_calls, 1);   /* only progress got through */
	CHECK(strcmp(d.last_control, "progress") == 0);
	socket_server_get_stats(srv, &stats);
	CHECK_INT_EQ(stats.denied, 2);
	{
		struct tclient me;
		json_t *obj;

		CHECK_INT_EQ(tclient_connect(&me), 0);
		obj = request(srv, &me, "{\"cmd\":\"status\"}\n");   /* VERSION */
		json_decref(obj);
		obj = tclient_next(srv, &me, 2000);
		CHECK(is_class(obj, "STATUS"));
		CHECK_INT_EQ(json_integer_value(json_object_get(obj, "commands_denied")), 2);
		json_decref(obj);
		close(me.fd);
		pump(srv, 5);
	}

	/* the admin group (here nobody's primary group) opens the state-changing commands */
	CHECK_INT_EQ(socket_server_set_admin_group(srv, "nogroup", &err), 0);
	rc = run_child(srv, lines, allowed, 4);
	CHECK_INT_EQ(rc, 0);
	CHECK_INT_EQ(d.control_calls, 4);
	/* a bad admin group on reload is refused and the old policy stays */
	CHECK(socket_server_set_admin_group(srv, "no-such-group-xyz", &err) < 0);
	rc = run_child(srv, lines, allowed, 4);
	CHECK_INT_EQ(rc, 0);
	/* and back to no admin group */
	CHECK_INT_EQ(socket_server_set_admin_group(srv, NULL, &err), 0);
	rc = run_child(srv, lines, refused, 4);
	CHECK_INT_EQ(rc, 0);
	socket_server_close(srv);
	chmod(dir, 0700);
}


static bool message_has(const json_t *obj, const char *text)
{
	const char *m = json_string_value(json_object_get(obj, "message"));

	return m && strstr(m, text) != NULL;
}

/* A pipelined burst is throttled, not dropped: 500 polls sent at once into a queue that holds
 * about 20 replies all get their reply, in order, while the client reads slowly; and one
 * dispatch answers at most the per-turn budget (4 requests) of one client. */
static void test_pipelined_burst(void)
{
	enum { N = 500 };
	struct fake_daemon d = { 0 };
	struct error_info err;
	struct socket_server *srv = open_server(&d, NULL, 0660, &err);
	struct socket_server_stats stats;
	struct heading_output h;
	struct pollfd p;
	struct tclient c;
	static char burst[N * 16];
	json_t *obj;
	int i, got = 0, wrong = 0, after_one = 0, sndbuf = 4096;
	double end;

	CHECK_MSG(srv != NULL, "%s", err.text);
	if (!srv)
		return;
	memset(&h, 0, sizeof(h));
	h.valid = true;
	h.heading_mag_deg = 123.0;
	socket_server_broadcast_heading(srv, &h, 1);
	CHECK_INT_EQ(tclient_connect(&c), 0);
	obj = tclient_next(srv, &c, 2000);
	CHECK(is_class(obj, "VERSION"));
	json_decref(obj);
	/* the budget: 100 status requests, one dispatch, at most 4 replies */
	for (i = 0; i < 100; i++)
		tclient_send(&c, "{\"cmd\":\"status\"}\n");
	p = (struct pollfd){ .fd = socket_server_fd(srv), .events = POLLIN };
	CHECK(poll(&p, 1, 1000) == 1);
	socket_server_dispatch(srv);
	usleep(20000);
	tclient_fill(&c);
	while ((obj = tclient_take(&c)) != NULL) {
		after_one += is_class(obj, "STATUS");
		json_decref(obj);
	}
	CHECK_MSG(after_one >= 1 && after_one <= 4, "%d replies after one dispatch, budget 4", after_one);
	/* ...and the status was built once for them all */
	CHECK_INT_EQ(d.status_calls, 1);
	for (i = after_one; i < 100; i++) {
		obj = tclient_next(srv, &c, 2000);
		wrong += !is_class(obj, "STATUS");
		json_decref(obj);
	}
	CHECK_INT_EQ(wrong, 0);
	CHECK_MSG(d.status_calls >= 25 && d.status_calls <= 50, "status built %u times for 100 requests",
		  d.status_calls);
	/* a later dispatch builds it afresh: a second client shows */
	{
		struct tclient other;

		CHECK_INT_EQ(tclient_connect(&other), 0);
		pump(srv, 5);
		obj = request(srv, &c, "{\"cmd\":\"status\"}\n");
		CHECK(is_class(obj, "STATUS"));
		CHECK_INT_EQ(json_integer_value(json_object_get(obj, "clients")), 2);
		json_decref(obj);
		close(other.fd);
		pump(srv, 5);
	}
	/* the burst: the kernel buffers on the client's side are small, so the server's queue
	 * (QUEUE_BYTES) is what fills */
	setsockopt(c.fd, SOL_SOCKET, SO_RCVBUF, &sndbuf, sizeof(sndbuf));
	burst[0] = '\0';
	for (i = 0; i < N; i++)
		strcat(burst, "{\"cmd\":\"poll\"}\n");
	tclient_send(&c, burst);
	pump(srv, 200);   /* the client reads nothing meanwhile */
	socket_server_get_stats(srv, &stats);
	CHECK_INT_EQ(stats.dropped_slow, 0);
	end = now_s() + 10.0;
	while (got + wrong < N && now_s() < end && !c.eof) {
		obj = tclient_next(srv, &c, 100);
		if (!obj)
			continue;
		if (is_class(obj, "HEADING"))
			got++;
		else
			wrong++;
		json_decref(obj);
	}
	CHECK_MSG(got == N, "%d of %d poll replies (%d other)", got, N, wrong);
	CHECK(!c.eof);
	socket_server_get_stats(srv, &stats);
	CHECK_INT_EQ(stats.dropped_slow, 0);
	printf("pipelined burst: %d of %d replies through a %d-byte queue, %d after one dispatch; "
	       "100 status requests built the status %u times\n", got, N, QUEUE_BYTES, after_one, d.status_calls);
	close(c.fd);
	pump(srv, 5);
	socket_server_close(srv);
}

/* Idle: a connection that neither watches nor sends is told why and closed after
 * idle_timeout_s; a watcher and a client that keeps asking stay. */
static void test_idle_timeout(void)
{
	struct fake_daemon d = { 0 };
	struct socket_server_config cfg;
	struct socket_server_stats stats;
	struct error_info err;
	struct socket_server *srv;
	struct tclient idle, watcher, asker, calibrating;
	json_t *obj;
	double end;
	bool idle_told = false;
	int asked = 0;

	test_config(&cfg, NULL, 0660);
	cfg.idle_timeout_s = 0.3;
	srv = open_server_with(&d, &cfg, &err);
	CHECK_MSG(srv != NULL, "%s", err.text);
	if (!srv)
		return;
	CHECK_INT_EQ(tclient_connect(&idle), 0);
	CHECK_INT_EQ(tclient_connect(&watcher), 0);
	CHECK_INT_EQ(tclient_connect(&asker), 0);
	obj = request(srv, &watcher, "{\"cmd\":\"watch\"}\n");   /* VERSION */
	json_decref(obj);
	obj = tclient_next(srv, &watcher, 1000);                 /* WATCH */
	CHECK(is_class(obj, "WATCH"));
	json_decref(obj);
	obj = tclient_next(srv, &idle, 1000);
	CHECK(is_class(obj, "VERSION"));
	json_decref(obj);
	/* waits on a calibration it started (the user turning the sensor): not idle */
	CHECK_INT_EQ(tclient_connect(&calibrating), 0);
	obj = request(srv, &calibrating, "{\"cmd\":\"calibrate\",\"action\":\"start\"}\n");
	json_decref(obj);
	obj = tclient_next(srv, &calibrating, 1000);
	CHECK(is_class(obj, "CONTROL"));
	json_decref(obj);
	end = now_s() + 1.2;   /* four idle timeouts */
	while (now_s() < end) {
		tclient_send(&asker, "{\"cmd\":\"version\"}\n");
		asked++;
		pump(srv, 100);
		tclient_fill(&asker);
		while ((obj = tclient_take(&asker)) != NULL)
			json_decref(obj);
		tclient_fill(&watcher);
		while ((obj = tclient_take(&watcher)) != NULL)
			json_decref(obj);
	}
	obj = tclient_next(srv, &idle, 500);
	idle_told = is_class(obj, "ERROR") && message_has(obj, "idle_timeout_s");
	json_decref(obj);
	CHECK(idle_told);
	obj = tclient_next(srv, &idle, 500);
	CHECK(obj == NULL && idle.eof);
	tclient_fill(&calibrating);
	CHECK(!watcher.eof && !asker.eof && !calibrating.eof);
	socket_server_get_stats(srv, &stats);
	CHECK_INT_EQ(stats.idle_closed, 1);
	CHECK_INT_EQ(stats.clients, 3);
	printf("idle timeout 0.3 s: the idle client closed, the watcher and the asker (%d requests) kept\n", asked);
	close(idle.fd);
	close(watcher.fd);
	close(asker.fd);
	close(calibrating.fd);
	pump(srv, 5);
	socket_server_close(srv);
}

/* Child as nobody: open n connections, report each greeting on report_fd ('V' VERSION, 'S' an
 * ERROR saying there is no free client slot, 'E' anything else), hold them until hold_fd
 * closes. */
static int child_connect_many(int n, int report_fd, int hold_fd)
{
	static struct tclient c[8];
	char byte;
	int i;

	if (setgroups(0, NULL) < 0 || setgid(65534) < 0 || setuid(65534) < 0)
		return 10;
	for (i = 0; i < n && i < 8; i++) {
		struct pollfd p;
		json_t *obj = NULL;
		char r = 'E';

		if (tclient_connect(&c[i]) < 0)
			return 11;
		p = (struct pollfd){ .fd = c[i].fd, .events = POLLIN };
		while (!obj && !c[i].eof && poll(&p, 1, 3000) > 0) {
			tclient_fill(&c[i]);
			obj = tclient_take(&c[i]);
		}
		if (is_class(obj, "VERSION"))
			r = 'V';
		else if (is_class(obj, "ERROR") && message_has(obj, "no free client slot"))
			r = 'S';
		json_decref(obj);
		if (write(report_fd, &r, 1) != 1)
			return 12;
	}
	while (read(hold_fd, &byte, 1) > 0) {
	}
	return 0;
}

/* Run child_connect_many as nobody; the greetings it saw into out (n + 1 bytes). Then, while
 * nobody holds its connections, connect as the test's user (root): *root_ok tells whether
 * that got VERSION. */
static int nobody_holds(struct socket_server *srv, int n, char *out, bool *root_ok)
{
	int report[2], hold[2], status = -1, got = 0;
	struct tclient mine;
	json_t *obj;
	double end;
	pid_t pid;

	if (pipe(report) < 0 || pipe(hold) < 0)
		return -1;
	pid = fork();
	if (pid == 0) {
		close(report[0]);
		close(hold[1]);
		_exit(child_connect_many(n, report[1], hold[0]));
	}
	close(report[1]);
	close(hold[0]);
	fcntl(report[0], F_SETFL, O_NONBLOCK);
	end = now_s() + 10.0;
	while (got < n && now_s() < end) {
		pump(srv, 2);
		if (read(report[0], out + got, 1) == 1)
			got++;
	}
	out[got] = '\0';
	*root_ok = false;
	if (tclient_connect(&mine) == 0) {
		obj = tclient_next(srv, &mine, 2000);
		*root_ok = is_class(obj, "VERSION");
		json_decref(obj);
		close(mine.fd);
	}
	close(hold[1]);
	end = now_s() + 5.0;
	while (waitpid(pid, &status, WNOHANG) == 0 && now_s() < end)
		pump(srv, 2);
	close(report[0]);
	pump(srv, 10);
	return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/* An unprivileged user cannot take the slots kept for root, the daemon's user and the admin
 * group, nor more than max_clients_per_uid. */
static void test_slots_for_privileged(void)
{
	struct fake_daemon d = { 0 };
	struct socket_server_config cfg;
	struct socket_server_stats stats;
	struct error_info err;
	struct socket_server *srv;
	char seen[16];
	bool root_ok;

	if (geteuid() != 0 || !getgrnam("nogroup")) {
		printf("SKIP slots: needs root (to run a client as nobody) and group nogroup\n");
		return;
	}
	chmod(dir, 0755);
	/* 6 slots, 2 kept: nobody gets 4; root still gets in */
	test_config(&cfg, "nogroup", 0660);
	cfg.max_clients = 6;
	cfg.reserved_clients = 2;
	cfg.max_clients_per_uid = 0;
	srv = open_server_with(&d, &cfg, &err);
	CHECK_MSG(srv != NULL, "%s", err.text);
	if (!srv)
		return;
	CHECK_INT_EQ(nobody_holds(srv, 6, seen, &root_ok), 0);
	CHECK_MSG(strcmp(seen, "VVVVSS") == 0, "nobody's 6 connections: %s (want VVVVSS)", seen);
	CHECK(root_ok);
	socket_server_get_stats(srv, &stats);
	CHECK_INT_EQ(stats.refused_full, 2);
	socket_server_close(srv);
	/* 3 per uid of 8: nobody gets 3; root still gets in */
	cfg.max_clients = 8;
	cfg.max_clients_per_uid = 3;
	srv = open_server_with(&d, &cfg, &err);
	CHECK_MSG(srv != NULL, "%s", err.text);
	if (!srv)
		return;
	CHECK_INT_EQ(nobody_holds(srv, 5, seen, &root_ok), 0);
	CHECK_MSG(strcmp(seen, "VVVSS") == 0, "nobody's 5 connections: %s (want VVVSS)", seen);
	CHECK(root_ok);
	socket_server_close(srv);
	chmod(dir, 0700);
}

/* The top reserved_fds descriptors are the daemon's: a connection whose accepted descriptor
 * would fall among them is refused with the reason, one just below is taken. The client's
 * own socket takes the lowest free descriptor p, so the server's accept gets p + 1. */
static void test_descriptor_reserve(void)
{
	struct fake_daemon d = { 0 };
	struct socket_server_config cfg;
	struct error_info err;
	struct socket_server *srv;
	struct rlimit old, low;
	struct tclient c;
	json_t *obj;
	int p, limit, i;

	test_config(&cfg, NULL, 0660);
	cfg.reserved_fds = 8;
	srv = open_server_with(&d, &cfg, &err);
	CHECK_MSG(srv != NULL, "%s", err.text);
	if (!srv)
		return;
	getrlimit(RLIMIT_NOFILE, &old);
	for (i = 0; i < 2; i++) {
		p = dup(0);
		close(p);
		/* i = 0: accept gets p + 1 and p + 1 + 8 = limit: refused; i = 1: one more allowed */
		limit = p + 1 + 8 + i;
		low = old;
		low.rlim_cur = (rlim_t)limit;
		CHECK(setrlimit(RLIMIT_NOFILE, &low) == 0);
		CHECK_INT_EQ(tclient_connect(&c), 0);
		obj = tclient_next(srv, &c, 2000);
		setrlimit(RLIMIT_NOFILE, &old);
		if (i == 0)
			CHECK_MSG(is_class(obj, "ERROR") && message_has(obj, "keeping its last 8 file descriptors"),
				  "descriptor %d of %d: not refused", p + 1, limit);
		else
			CHECK_MSG(is_class(obj, "VERSION"), "descriptor %d of %d: refused", p + 1, limit);
		json_decref(obj);
		close(c.fd);
		pump(srv, 5);
	}
	socket_server_close(srv);
}

int main(void)
{
	signal(SIGPIPE, SIG_IGN);
	snprintf(dir, sizeof(dir), "/tmp/headingd-sock-XXXXXX");
	if (!mkdtemp(dir)) {
		perror("mkdtemp");
		return 1;
	}
	snprintf(sock_path, sizeof(sock_path), "%s/headingd.sock", dir);
	test_socket_file();
	test_watchers_and_stuck_client();
	test_limits_and_half_close();
	test_authorisation();
	test_pipelined_burst();
	test_idle_timeout();
	test_slots_for_privileged();
	test_descriptor_reserve();
	unlink(sock_path);
	rmdir(dir);
	return check_exit();
}
