/* check.h: compile-time checks of a program's #defines. A define out of
 * its range stops the build with one line naming it, the value given and
 * what is allowed, under gcc (kilobee's host build) and avr-gcc 5.4 alike:
 *
 *   error: static assertion failed: "LAMBDA = 600: interdependence ..."
 *
 * _Static_assert rather than #if/#error: in #if a fraction (LAMBDA=0.6) is
 * only "floating constant in preprocessor expression", whereas here a
 * fraction fails the whole-number test with the same message as a value
 * out of range. A floating constant may appear in a constant expression as
 * the operand of a cast, hence the (long long) casts. */
#ifndef ROBOTS_CHECK_H
#define ROBOTS_CHECK_H

#define CHECK_STR_(x) #x
#define CHECK_STR(x) CHECK_STR_(x)

/* 1 for an integer constant, 0 for a floating one. */
#define CHECK_WHOLE(x) _Generic((x), float: 0, double: 0, long double: 0, default: 1)

/* Stops the build unless `name` is a whole number in lo..hi; `what` says
 * what it is, its unit and the range, after "NAME = value: ". */
#define CHECK_RANGE(name, lo, hi, what)                                                            \
    _Static_assert(CHECK_WHOLE(name) && (long long)(name) >= (lo) && (long long)(name) <= (hi),   \
                   #name " = " CHECK_STR(name) ": " what)

#endif
