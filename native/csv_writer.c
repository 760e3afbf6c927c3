/* The CSV writer of a run (cosim/master/results.py, CsvRecorder): rows of doubles in, CSV text
 * out, formatted (native/float_repr.c) and written on a thread of its own, so the step loop
 * neither formats nor writes nor waits for the disk.
 *
 * The master pushes rows (time, then the columns) into a ring of a fixed number of rows; the
 * thread takes them in batches, formats each batch and writes it whole. The loop waits only when
 * the ring is full (the writer a ring behind: its time waiting is counted), the thread sleeps
 * only when fewer than a batch of rows is waiting, so a run wakes it once a batch, not once a
 * push. The memory is the ring and one batch's text, whatever the run's length.
 *
 * Errors: the file that cannot be opened is reported by cosim_writer_open (NULL, errno); the
 * first failed write (a full disk) stops the writing, and cosim_writer_close returns its errno.
 * A hard kill of the process leaves the rows written so far, possibly a last line cut short: the
 * file is the run's ".part" file, renamed only after a close that succeeded. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "float_repr.h"

#define BATCH_ROWS 1024                    /* rows formatted and written at once; the thread wakes for this many */
#define RING_BYTES ((long long)8 << 20)    /* the ring's doubles: ~20,000 rows of a 47-column paper run */

typedef struct {
    int fd, n_columns;
    long long capacity;      /* rows the ring holds */
    double* ring;            /* capacity rows of n_columns doubles */
    char* text;              /* one batch formatted */
    long long pushed, taken; /* rows so far (they only grow: the ring slot of row k is k % capacity) */
    int closing, error;      /* error: errno of the first failed write, else 0 */
    int thread_waits;        /* the thread sleeps until a batch is waiting (or the close) */
    double wait_seconds;     /* the pushing side's time waiting for room */
    pthread_mutex_t lock;
    pthread_cond_t rows_waiting, room;
    pthread_t thread;
} CsvWriter;

static double seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* All of text to fd (a write may take part of it, or be interrupted); errno of a failure, else 0. */
static int write_all(int fd, const char* text, size_t length)
{
    while (length > 0) {
        const ssize_t written = write(fd, text, length);
        if (written < 0) {
            if (errno == EINTR) continue;
            return errno;
        }
        text += written;
        length -= (size_t)written;
    }
    return 0;
}

/* The thread: a batch of contiguous ring rows at a time, formatted outside the lock, then written. */
static void* write_rows(void* argument)
{
    CsvWriter* w = argument;
    pthread_mutex_lock(&w->lock);
    for (;;) {
        while (w->pushed - w->taken < BATCH_ROWS && !w->closing) {
            w->thread_waits = 1;
            pthread_cond_wait(&w->rows_waiting, &w->lock);
            w->thread_waits = 0;
        }
        const long long waiting = w->pushed - w->taken;
        if (waiting == 0) break; /* closing, and every row written */
        const long long slot = w->taken % w->capacity;
        long long n = waiting < BATCH_ROWS ? waiting : BATCH_ROWS;
        if (n > w->capacity - slot) n = w->capacity - slot; /* (to the ring's end; the rest next time) */
        pthread_mutex_unlock(&w->lock);
        if (!w->error) {
            const long long length = cosim_format_rows(w->ring + slot * w->n_columns, n, w->n_columns, w->text);
            w->error = write_all(w->fd, w->text, (size_t)length);
        }
        pthread_mutex_lock(&w->lock);
        w->taken += n;
        pthread_cond_signal(&w->room);
    }
    pthread_mutex_unlock(&w->lock);
    return NULL;
}

static void release(CsvWriter* w)
{
    free(w->ring);
    free(w->text);
    free(w);
}

/* Create (or truncate) path, write the header line, start the thread; NULL with errno if not. */
__attribute__((visibility("default"))) CsvWriter* cosim_writer_open(const char* path, const char* header,
                                                                   int n_columns)
{
    CsvWriter* w = calloc(1, sizeof *w);
    if (!w) return NULL;
    w->n_columns = n_columns;
    const long long row_bytes = (long long)sizeof(double) * n_columns;
    w->capacity = RING_BYTES / row_bytes > 4 * BATCH_ROWS ? RING_BYTES / row_bytes : 4 * BATCH_ROWS;
    w->ring = malloc((size_t)(w->capacity * row_bytes));
    w->text = malloc((size_t)BATCH_ROWS * ((size_t)FLOAT_REPR_MAX * (size_t)n_columns + 1));
    if (!w->ring || !w->text) {
        release(w);
        errno = ENOMEM;
        return NULL;
    }
    w->fd = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    const int error = w->fd < 0 ? errno : write_all(w->fd, header, strlen(header));
    if (error) {
        if (w->fd >= 0) close(w->fd);
        release(w);
        errno = error;
        return NULL;
    }
    pthread_mutex_init(&w->lock, NULL);
    pthread_cond_init(&w->rows_waiting, NULL);
    pthread_cond_init(&w->room, NULL);
    sigset_t all, kept;
    sigfillset(&all);
    pthread_sigmask(SIG_BLOCK, &all, &kept); /* the thread takes no signal: the master's handlers stay the master's */
    const int started = pthread_create(&w->thread, NULL, write_rows, w);
    pthread_sigmask(SIG_SETMASK, &kept, NULL);
    if (started != 0) {
        close(w->fd);
        pthread_mutex_destroy(&w->lock);
        pthread_cond_destroy(&w->rows_waiting);
        pthread_cond_destroy(&w->room);
        release(w);
        errno = started;
        return NULL;
    }
    return w;
}

/* n_rows rows (n_columns doubles each) into the ring; waits only while the ring is full. */
__attribute__((visibility("default"))) void cosim_writer_push(CsvWriter* w, const double* rows, long long n_rows)
{
    pthread_mutex_lock(&w->lock);
    while (n_rows > 0) {
        if (w->pushed - w->taken == w->capacity) {
            const double started = seconds();
            while (w->pushed - w->taken == w->capacity) pthread_cond_wait(&w->room, &w->lock);
            w->wait_seconds += seconds() - started;
        }
        const long long slot = w->pushed % w->capacity, room = w->capacity - (w->pushed - w->taken);
        long long n = n_rows < room ? n_rows : room;
        if (n > w->capacity - slot) n = w->capacity - slot;
        pthread_mutex_unlock(&w->lock); /* (the thread reads no row before pushed passes it) */
        memcpy(w->ring + slot * w->n_columns, rows, (size_t)(n * w->n_columns) * sizeof *rows);
        pthread_mutex_lock(&w->lock);
        w->pushed += n;
        rows += n * w->n_columns;
        n_rows -= n;
        if (w->thread_waits && w->pushed - w->taken >= BATCH_ROWS) pthread_cond_signal(&w->rows_waiting);
    }
    pthread_mutex_unlock(&w->lock);
}

/* Seconds the pushing side has waited for room so far (the writer falling a ring behind). */
__attribute__((visibility("default"))) double cosim_writer_wait_seconds(CsvWriter* w)
{
    pthread_mutex_lock(&w->lock);
    const double waited = w->wait_seconds;
    pthread_mutex_unlock(&w->lock);
    return waited;
}

/* Write every row pushed, end the thread, close the file, free: 0, or the errno of the first
 * failed write or of the close. */
__attribute__((visibility("default"))) int cosim_writer_close(CsvWriter* w)
{
    pthread_mutex_lock(&w->lock);
    w->closing = 1;
    pthread_cond_signal(&w->rows_waiting);
    pthread_mutex_unlock(&w->lock);
    pthread_join(w->thread, NULL);
    int error = w->error;
    if (close(w->fd) != 0 && !error) error = errno;
    pthread_mutex_destroy(&w->lock);
    pthread_cond_destroy(&w->rows_waiting);
    pthread_cond_destroy(&w->room);
    release(w);
    return error;
}
