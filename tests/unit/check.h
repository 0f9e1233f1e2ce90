/* check.h: the tiny assertion kit every C test uses. Each CHECK prints what it
 * compared on failure; check_exit() prints "N passed, N failed" and sets the exit code. */
#ifndef HEADINGD_TESTS_CHECK_H
#define HEADINGD_TESTS_CHECK_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static int check_passed;
static int check_failed;

#define CHECK(cond)                                                                       \
	do {                                                                              \
		if (cond) {                                                               \
			check_passed++;                                                   \
		} else {                                                                  \
			check_failed++;                                                   \
			fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
		}                                                                         \
	} while (0)

#define CHECK_MSG(cond, ...)                                                          \
	do {                                                                          \
		if (cond) {                                                           \
			check_passed++;                                               \
		} else {                                                              \
			check_failed++;                                               \
			fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond); \
			fprintf(stderr, __VA_ARGS__);                                 \
			fputc('\n', stderr);                                          \
		}                                                                     \
	} while (0)

#define CHECK_INT_EQ(a, b)                                                                  \
	do {                                                                                \
		long long check_a_ = (long long)(a), check_b_ = (long long)(b);             \
		CHECK_MSG(check_a_ == check_b_, "%s = %lld, %s = %lld", #a, check_a_, #b, check_b_); \
	} while (0)

#define CHECK_NEAR(a, b, tol)                                                                     \
	do {                                                                                      \
		double check_a_ = (a), check_b_ = (b), check_t_ = (tol);                          \
		CHECK_MSG(fabs(check_a_ - check_b_) <= check_t_, "%s = %.9g, %s = %.9g, |diff| %.3g > %.3g", \
			  #a, check_a_, #b, check_b_, fabs(check_a_ - check_b_), check_t_);        \
	} while (0)

static inline int check_exit(void)
{
	printf("%d passed, %d failed\n", check_passed, check_failed);
	return check_failed == 0 && check_passed > 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}

#endif
