/* What a failed call reports: one message, formatted as the Python models word it
 * (their exceptions' text), so a host's log reads the same for either build. */
#ifndef TRACTION_PHYSICS_ERRORS_H
#define TRACTION_PHYSICS_ERRORS_H

#include <stddef.h>

#define TP_MESSAGE_SIZE 512

/* kind: the Python exception's class (ParameterError, SolverError, ValueError) */
typedef struct {
    char kind[32];
    char message[TP_MESSAGE_SIZE];
} tp_error;

/* Set err's kind and format its message (if err is not NULL); returns -1, the failure status. */
int tp_fail(tp_error* err, const char* kind, const char* format, ...) __attribute__((format(printf, 3, 4)));

/* repr(float) as Python writes it: the shortest string that reads back to x
 * ('0.1', '5.0', '1e-05', 'nan', '-inf'); buf of at least 32 chars. */
const char* tp_repr(double x, char* buf, size_t size);

/* printf's %.*g of x (digits significant digits), the decimal point a '.' whatever the locale the
 * host has set (one whose point is a comma would write 0,5), as Python writes f"{x:.9g}". */
const char* tp_format_g(double x, int digits, char* buf, size_t size);

#endif
