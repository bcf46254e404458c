/* Shared by the C and C++ tests: a real `ikd serve` in the private iceoryx2 namespace that
 * run-tests.sh made (IKD_BIN, IKD_TEST_CONFIG, IKD_TEST_DIR), the in-process reference
 * `ikd --json solve`, and checks that count failures instead of stopping at the first. */
#ifndef IKD_TEST_SUPPORT_H
#define IKD_TEST_SUPPORT_H

#include <ikd_client.h>
#include <stddef.h>
#include <sys/types.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The TR400 start of the paper's experiment and its step, one 100 Hz period. */
extern const double TR400_Q[5];
extern const double TR400_DX[5];
/* The wrist singularity, q5 = pi/2 (sigma-hat = 0). */
extern const double TR400_Q_SINGULAR[5];
/* The overrides of the singular case, as `ikd solve` flags and as their values. */
#define SINGULAR_FLAGS "--mode wdls --epsilon 0.25 --lambda-max 0.2 --w-min 0.05 " \
    "--weighted 'ang y tool' --joint-weights 1,1,1,2,1 --dt 0.01"
#define SINGULAR_EPSILON 0.25
#define SINGULAR_LAMBDA_MAX 0.2
#define SINGULAR_W_MIN 0.05
#define SINGULAR_WEIGHTED_MASK (1u << 3)
extern const double SINGULAR_JOINT_WEIGHTS[5];
#define SINGULAR_DT 0.01
/* Instances every test server serves: "tr400" and "sing" (both the tr400 profile). */
#define TEST_INSTANCES "--instance tr400=tr400 --instance sing=tr400"
/* Tolerance of the comparison with `ikd solve --json`. */
#define SAME 1e-12

/* Failed checks so far. */
extern int test_failures;

/* Records a failed check (with its location and a printf message) unless `ok`. */
void test_check(int ok, const char *file, int line, const char *fmt, ...);
#define CHECK(ok, ...) test_check((ok) != 0, __FILE__, __LINE__, __VA_ARGS__)

/* Seconds of a monotonic clock. */
double test_now(void);

/* The iceoryx2 config file of the namespace. */
const char *test_config(void);

/* Starts `ikd serve` with TEST_INSTANCES (output to serve.log in the namespace folder);
 * returns its pid (the test exits on failure). The server is killed when the test exits. */
pid_t test_server_start(void);

/* SIGKILLs the server and reaps it. */
void test_server_kill(pid_t pid);

/* Connects to `instance`, retrying while no server serves it yet (a starting server), for at
 * most `seconds`; NULL (after a failed check) if it never answers. */
ikd_client *test_connect(const char *instance, const ikd_options *options, double seconds);

/* Runs `ikd --json <args>` and parses the numbers of the array `key` of its output (nested
 * arrays flattened) into `out`; returns how many, -1 on failure (after a failed check). */
int test_ikd_json(const char *args, const char *key, double *out, size_t capacity);

/* "a,b,c" with every double in full precision. */
void test_format(const double *values, size_t n, char *out, size_t capacity);

/* Checks `got` against `want` to SAME, naming `what`. */
void test_close(const char *what, const double *got, const double *want, size_t n);

/* Runs one test case: it passes if no check failed while it ran. */
void test_case(const char *name, void (*run)(void));

/* Prints the closing line ("c_client_test: N passed, N failed", cases) and returns the exit
 * code. */
int test_finish(const char *program);

#ifdef __cplusplus
}
#endif

#endif
