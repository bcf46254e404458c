#define _GNU_SOURCE
#include "support.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

extern char **environ;

const double TR400_Q[5] = {0.0, -0.1, 0.1, -0.1, 1.5707963267948966 - 0.4};
const double TR400_DX[5] = {0.0, 0.0, 0.0, 0.07 * 0.01, 0.17 * 0.01};
const double TR400_Q_SINGULAR[5] = {0.0, -0.1, 0.1, -0.1, 1.5707963267948966};
const double SINGULAR_JOINT_WEIGHTS[5] = {1.0, 1.0, 1.0, 2.0, 1.0};

int test_failures = 0;
static pid_t servers[8];
static size_t n_servers = 0;

void test_check(int ok, const char *file, int line, const char *fmt, ...) {
    if (ok) {
        return;
    }
    test_failures++;
    fprintf(stderr, "FAILED %s:%d: ", file, line);
    va_list args;
    va_start(args, fmt);
    vfprintf(stderr, fmt, args);
    va_end(args);
    fputc('\n', stderr);
}

double test_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static const char *env(const char *name) {
    const char *value = getenv(name);
    if (value == NULL || *value == '\0') {
        fprintf(stderr, "%s is not set (run clients/cpp/run-tests.sh)\n", name);
        exit(2);
    }
    return value;
}

const char *test_config(void) { return env("IKD_TEST_CONFIG"); }

static void kill_servers(void) {
    for (size_t i = 0; i < n_servers; i++) {
        if (servers[i] > 0) {
            kill(servers[i], SIGKILL);
            waitpid(servers[i], NULL, 0);
        }
    }
}

pid_t test_server_start(void) {
    char log[4096];
    snprintf(log, sizeof log, "%s/serve.log", env("IKD_TEST_DIR"));
    posix_spawn_file_actions_t files;
    posix_spawn_file_actions_init(&files);
    posix_spawn_file_actions_addopen(&files, 1, log, O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&files, 1, 2);
    char *ikd = (char *)env("IKD_BIN");
    char *args[] = {ikd, "serve", "--iceoryx-config", (char *)test_config(), "--summary-secs",
                    "3600", "--instance", "tr400=tr400", "--instance", "sing=tr400", NULL};
    pid_t pid = 0;
    int rc = posix_spawn(&pid, ikd, &files, NULL, args, environ);
    posix_spawn_file_actions_destroy(&files);
    if (rc != 0) {
        fprintf(stderr, "cannot start %s: %s\n", ikd, strerror(rc));
        exit(2);
    }
    if (n_servers == 0) {
        atexit(kill_servers);
    }
    if (n_servers < sizeof servers / sizeof servers[0]) {
        servers[n_servers++] = pid;
    }
    return pid;
}

void test_server_kill(pid_t pid) {
    kill(pid, SIGKILL);
    waitpid(pid, NULL, 0);
    for (size_t i = 0; i < n_servers; i++) {
        if (servers[i] == pid) {
            servers[i] = 0;
        }
    }
}

ikd_client *test_connect(const char *instance, const ikd_options *options, double seconds) {
    double deadline = test_now() + seconds;
    for (;;) {
        ikd_client *client = NULL;
        ikd_error code = ikd_client_connect(instance, options, &client);
        if (code == IKD_OK) {
            return client;
        }
        if (code != IKD_ERR_NO_SERVER || test_now() > deadline) {
            CHECK(0, "connecting to %s: %s (%s)", instance, ikd_error_name(code),
                  ikd_last_error_message());
            return NULL;
        }
        usleep(20000);
    }
}

int test_ikd_json(const char *args, const char *key, double *out, size_t capacity) {
    char command[8192];
    snprintf(command, sizeof command, "'%s' --json %s", env("IKD_BIN"), args);
    FILE *pipe = popen(command, "r");
    if (pipe == NULL) {
        CHECK(0, "cannot run %s: %s", command, strerror(errno));
        return -1;
    }
    static char text[1 << 16];
    size_t len = fread(text, 1, sizeof text - 1, pipe);
    text[len] = '\0';
    int status = pclose(pipe);
    if (status != 0) {
        CHECK(0, "%s exited with %d: %s", command, status, text);
        return -1;
    }
    char quoted[128];
    snprintf(quoted, sizeof quoted, "\"%s\":", key);
    const char *at = strstr(text, quoted);
    if (at == NULL) {
        CHECK(0, "no %s in the output of %s: %s", quoted, command, text);
        return -1;
    }
    at += strlen(quoted);
    size_t n = 0;
    int depth = 0;
    do {
        if (*at == '[') {
            depth++, at++;
        } else if (*at == ']') {
            depth--, at++;
        } else if (*at == ',' || *at == ' ') {
            at++;
        } else {
            char *end = NULL;
            double value = strtod(at, &end);
            if (end == at || n == capacity) {
                CHECK(0, "unexpected %s output: %s", key, text);
                return -1;
            }
            out[n++] = value;
            at = end;
        }
    } while (depth > 0 && *at != '\0');
    return (int)n;
}

void test_format(const double *values, size_t n, char *out, size_t capacity) {
    size_t used = 0;
    out[0] = '\0';
    for (size_t i = 0; i < n && used < capacity; i++) {
        used += (size_t)snprintf(out + used, capacity - used, "%s%.17g", i ? "," : "", values[i]);
    }
}

void test_close(const char *what, const double *got, const double *want, size_t n) {
    for (size_t i = 0; i < n; i++) {
        CHECK(fabs(got[i] - want[i]) <= SAME, "%s[%zu] = %.17g, ikd solve says %.17g", what, i,
              got[i], want[i]);
    }
}

static int cases_passed = 0, cases_failed = 0;

void test_case(const char *name, void (*run)(void)) {
    int before = test_failures;
    double start = test_now();
    run();
    int ok = test_failures == before;
    ok ? cases_passed++ : cases_failed++;
    printf("%s %s (%.2f s)\n", ok ? "ok    " : "FAILED", name, test_now() - start);
    fflush(stdout);
}

int test_finish(const char *program) {
    /* A check that failed outside every case (setting up) fails the run too. */
    if (cases_passed + cases_failed == 0 || (test_failures > 0 && cases_failed == 0)) {
        cases_failed++;
    }
    printf("%s: %d passed, %d failed\n", program, cases_passed, cases_failed);
    return cases_failed == 0 ? 0 : 1;
}
