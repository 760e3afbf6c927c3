/* Doubles as CSV text, each exactly as Python's repr writes it (native/float_repr.c). */
#ifndef FLOAT_REPR_H
#define FLOAT_REPR_H

/* The longest text of one value (repr of a double is at most 24 characters) and its separator. */
#define FLOAT_REPR_MAX 25

/* n_rows rows of n_columns doubles as CSV lines into out (room for FLOAT_REPR_MAX bytes a value
 * plus a newline a row); returns the bytes written. */
long long cosim_format_rows(const double* values, long long n_rows, int n_columns, char* out);

#endif
