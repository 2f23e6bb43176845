/*
 * The FMI 2.0 logger of the test kit: fmi2CallbackLogger is C-variadic, which stable Rust can
 * call and declare but not define. This function formats the message with the C library
 * (vsnprintf, so any format string with any arguments, on any platform's calling
 * convention) and hands the formatted text to the Rust receiver named in the
 * componentEnvironment (src/logger.rs, struct Sink).
 */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

/* Must match MAGIC in src/logger.rs. */
#define ASTSMC_TESTKIT_MAGIC UINT64_C(0x534b4e49534b4e49)

typedef void (*astsmc_testkit_receive)(void *env, const char *name, unsigned int status,
                                       const char *category, const char *format,
                                       const char *message);

/* The head of a Sink (repr(C) in Rust): what componentEnvironment points to. */
struct astsmc_testkit_env {
    uint64_t magic;
    astsmc_testkit_receive receive;
};

/* fmi2Status is a C enum without negative values: unsigned int (fmi-sys: c_uint). */
void astsmc_testkit_logger(void *env, const char *name, unsigned int status, const char *category,
                           const char *format, ...) {
    struct astsmc_testkit_env *e = env;
    if (e == NULL || e->magic != ASTSMC_TESTKIT_MAGIC) {
        /* Not one of ours (a foreign or null componentEnvironment): say so, never guess. */
        fprintf(stderr, "astsmc_testkit logger: call with a foreign componentEnvironment %p "
                        "(instance %s, category %s)\n",
                env, name ? name : "(null)", category ? category : "(null)");
        return;
    }
    if (format == NULL) {
        e->receive(env, name, status, category, NULL, NULL);
        return;
    }
    char small[512];
    va_list ap;
    va_start(ap, format);
    int n = vsnprintf(small, sizeof small, format, ap);
    va_end(ap);
    if (n < 0) {
        e->receive(env, name, status, category, format, NULL);
        return;
    }
    if ((size_t)n < sizeof small) {
        e->receive(env, name, status, category, format, small);
        return;
    }
    /* Longer than the stack buffer: format again into one of the exact size. */
    char *big = malloc((size_t)n + 1);
    if (big == NULL) {
        e->receive(env, name, status, category, format, small); /* truncated, NUL-terminated */
        return;
    }
    va_start(ap, format);
    vsnprintf(big, (size_t)n + 1, format, ap);
    va_end(ap);
    e->receive(env, name, status, category, format, big);
    free(big);
}
