/* The C client against a real `ikd serve`, built against the installed library as a user's
 * project would be (find_package(ikd_client)). */
#include "support.h"

#include <ikd_client.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* The step timeout: far above a step's microseconds, short enough for the kill test. */
#define TIMEOUT_US 300000
/* Slack on top of the timeout for a debug build on a loaded two-core machine. */
#define SLACK_S 1.0

static ikd_options options;
static ikd_client *client;
static pid_t server;

static ikd_error step(ikd_client *c, const double *q, size_t n, const double *dx, size_t m,
                      ikd_step_response *out) {
    ikd_step_request request;
    ikd_error init = ikd_step_request_init(&request, q, n, dx, m);
    CHECK(init == IKD_OK, "init: %s", ikd_last_error_message());
    return ikd_client_step(c, &request, out);
}

static void describe_and_list(void) {
    ikd_instance_info info;
    ikd_error code = ikd_client_describe(client, &info);
    CHECK(code == IKD_OK, "describe: %s", ikd_client_error_message(client));
    CHECK(strcmp((const char *)info.name, "tr400") == 0, "name %s", (const char *)info.name);
    CHECK(strcmp((const char *)info.profile, "tr400") == 0, "profile");
    CHECK(info.n_joints == 5 && info.n_rows == 5 && info.rate_hz == 100.0, "sizes and rate");
    CHECK(info.lower[0] == -2.9 && info.upper[0] == 2.9 && info.velocity[4] == 2.5, "ranges");
    CHECK(strcmp((const char *)info.joint_names[0], "joint_1") == 0 &&
              strcmp((const char *)info.joint_names[4], "joint_5") == 0 && info.joint_names[5][0] == 0,
          "joint names %s ... %s", (const char *)info.joint_names[0], (const char *)info.joint_names[4]);
    const char *labels[5] = {"lin x base", "lin y base", "lin z base", "ang y tool", "ang z tool"};
    for (int r = 0; r < 5; r++) {
        const char *label = ikd_task_label(info.task[r]);
        CHECK(label != NULL && strcmp(label, labels[r]) == 0, "task row %d: %s", r, label);
    }
    ikd_instance_info listed[4];
    size_t count = 0;
    code = ikd_list_instances(&options, listed, 4, &count);
    CHECK(code == IKD_OK && count == 2, "list: %s, %zu", ikd_error_name(code), count);
    CHECK(count == 2 && strcmp((const char *)listed[0].name, "sing") == 0 &&
              strcmp((const char *)listed[1].name, "tr400") == 0,
          "sorted by name");
}

static void compare_with_solve(const char *what, const char *q_flags, const char *extra,
                               const ikd_step_response *got) {
    char args[4096];
    snprintf(args, sizeof args, "solve tr400 %s %s", q_flags, extra);
    double want[16];
    int n = test_ikd_json(args, "dq", want, 16);
    CHECK(n == 5, "%s: %d dq entries", what, n);
    if (n == 5) {
        test_close(what, got->dq, want, 5);
    }
    double sv[6];
    if (test_ikd_json(args, "singular_values", sv, 6) == 5) {
        test_close("singular values", got->singular_values, sv, 5);
    }
}

static void steps_match_ikd_solve(void) {
    char q[512], dx[512], flags[1200];
    ikd_step_response out;
    ikd_error code = step(client, TR400_Q, 5, TR400_DX, 5, &out);
    CHECK(code == IKD_OK, "step: %s", ikd_client_error_message(client));
    CHECK(out.instance_seq == 0 && out.n_joints == 5 && out.n_rows == 5, "first step");
    test_format(TR400_Q, 5, q, sizeof q);
    test_format(TR400_DX, 5, dx, sizeof dx);
    snprintf(flags, sizeof flags, "--q %s --dx %s", q, dx);
    compare_with_solve("dq", flags, "", &out);

    /* Every override the wire has that acts on a five-joint arm, at the singularity. */
    ikd_client *sing = test_connect("sing", &options, 5.0);
    if (sing == NULL) {
        return;
    }
    ikd_step_request request;
    CHECK(ikd_step_request_init(&request, TR400_Q_SINGULAR, 5, TR400_DX, 5) == IKD_OK, "init");
    request.mode = IKD_MODE_WDLS;
    request.dt = SINGULAR_DT;
    request.overrides = IKD_OVERRIDE_EPSILON | IKD_OVERRIDE_LAMBDA_MAX | IKD_OVERRIDE_W_MIN |
                        IKD_OVERRIDE_WEIGHTED | IKD_OVERRIDE_JOINT_WEIGHTS;
    request.epsilon = SINGULAR_EPSILON;
    request.lambda_max = SINGULAR_LAMBDA_MAX;
    request.w_min = SINGULAR_W_MIN;
    request.weighted_mask = SINGULAR_WEIGHTED_MASK;
    memcpy(request.joint_weights, SINGULAR_JOINT_WEIGHTS, sizeof SINGULAR_JOINT_WEIGHTS);
    code = ikd_client_step(sing, &request, &out);
    CHECK(code == IKD_OK, "singular step: %s", ikd_client_error_message(sing));
    CHECK(out.flags & IKD_FLAG_IN_REGION, "in the singular region (sigma-hat %g)", out.sigma_hat);
    CHECK(fabs(out.lambda - SINGULAR_LAMBDA_MAX) < 1e-9, "lambda %g at sigma-hat 0", out.lambda);
    CHECK(fabs(out.weights[3] - SINGULAR_W_MIN) < 1e-9, "w(ang y tool) %g", out.weights[3]);
    CHECK(out.joint_weights[3] == 2.0, "joint weights used");
    test_format(TR400_Q_SINGULAR, 5, q, sizeof q);
    snprintf(flags, sizeof flags, "--q %s --dx %s", q, dx);
    compare_with_solve("dq at the singularity", flags, SINGULAR_FLAGS, &out);
    ikd_client_destroy(sing);
}

static void bad_input_gets_its_code(void) {
    ikd_step_response out;
    ikd_error code = step(client, TR400_Q, 4, TR400_DX, 5, &out);
    CHECK(code == IKD_ERR_WRONG_JOINT_COUNT, "4 joints: %s", ikd_error_name(code));
    CHECK(strstr(ikd_client_error_message(client), "joint") != NULL, "message: %s",
          ikd_client_error_message(client));
    code = step(client, TR400_Q, 5, TR400_DX, 4, &out);
    CHECK(code == IKD_ERR_WRONG_TASK_SIZE, "4 rows: %s", ikd_error_name(code));
    double q[5];
    memcpy(q, TR400_Q, sizeof q);
    q[1] = NAN;
    code = step(client, q, 5, TR400_DX, 5, &out);
    CHECK(code == IKD_ERR_NON_FINITE, "NaN: %s", ikd_error_name(code));
    CHECK(strcmp(ikd_error_name(code), "non_finite") == 0, "name of %d", code);
    q[1] = 5.0;
    code = step(client, q, 5, TR400_DX, 5, &out);
    CHECK(code == IKD_ERR_OUT_OF_RANGE, "out of range: %s", ikd_error_name(code));
    ikd_step_request request;
    double many[17] = {0};
    code = ikd_step_request_init(&request, many, 17, TR400_DX, 5);
    CHECK(code == IKD_ERR_TOO_LARGE, "17 joints: %s", ikd_error_name(code));
    CHECK(ikd_client_step(client, NULL, &out) == IKD_ERR_NULL, "NULL request");
    CHECK(ikd_client_step(NULL, &request, &out) == IKD_ERR_NULL, "NULL handle");
    CHECK(strstr(ikd_last_error_message(), "handle") != NULL, "%s", ikd_last_error_message());
    code = step(client, TR400_Q, 5, TR400_DX, 5, &out);
    CHECK(code == IKD_OK, "still steps: %s", ikd_client_error_message(client));
}

static void pose_solve_converges(void) {
    double position[3], rotation[9];
    const char *at = "fk tr400 --q 0.3,-0.2,0.3,0.4,1.0";
    if (test_ikd_json(at, "position", position, 3) != 3 ||
        test_ikd_json(at, "rotation", rotation, 9) != 9) {
        return;
    }
    ikd_pose_request request;
    CHECK(ikd_pose_request_init(&request, position, rotation, TR400_Q, 5) == IKD_OK, "init");
    ikd_pose_response out;
    ikd_error code = ikd_client_ik(client, &request, &out);
    CHECK(code == IKD_OK, "ik: %s", ikd_client_error_message(client));
    CHECK(out.converged == 1 && out.stop == IKD_STOP_CONVERGED, "converged (stop %u)", out.stop);
    CHECK(out.position_error < 1e-5 && out.n_joints == 5, "error %g", out.position_error);
    request.rotation[0] = 2.0;
    code = ikd_client_ik(client, &request, &out);
    CHECK(code == IKD_ERR_INVALID_SETTING, "not a rotation: %s", ikd_error_name(code));
}

static void killed_server_times_out_and_a_restarted_one_is_used(void) {
    ikd_step_response out;
    CHECK(step(client, TR400_Q, 5, TR400_DX, 5, &out) == IKD_OK, "before the kill");
    test_server_kill(server);
    double start = test_now();
    ikd_error code = step(client, TR400_Q, 5, TR400_DX, 5, &out);
    double elapsed = test_now() - start;
    CHECK(code == IKD_ERR_TIMEOUT, "after the kill: %s", ikd_error_name(code));
    CHECK(elapsed >= TIMEOUT_US * 1e-6 && elapsed < TIMEOUT_US * 1e-6 + SLACK_S,
          "reported after %.3f s", elapsed);
    server = test_server_start();
    /* The same handle reconnects by itself once the new server serves the instance. */
    double deadline = test_now() + 30.0;
    do {
        code = step(client, TR400_Q, 5, TR400_DX, 5, &out);
    } while (code != IKD_OK && test_now() < deadline);
    CHECK(code == IKD_OK, "after the restart: %s", ikd_client_error_message(client));
    CHECK(out.instance_seq == 0, "answered by the new server (instance_seq %llu)",
          (unsigned long long)out.instance_seq);
}

int main(int argc, char **argv) {
    (void)argc;
    /* c_client_test or c_client_test_static: the same test, shared or static library. */
    const char *name = strrchr(argv[0], '/') ? strrchr(argv[0], '/') + 1 : argv[0];
    ikd_options_default(&options);
    options.iceoryx_config = test_config();
    options.timeout_us = TIMEOUT_US;
    server = test_server_start();
    client = test_connect("tr400", &options, 30.0);
    if (client == NULL) {
        return test_finish(name);
    }
    test_case("steps_match_ikd_solve", steps_match_ikd_solve);
    test_case("describe_and_list", describe_and_list);
    test_case("bad_input_gets_its_code", bad_input_gets_its_code);
    test_case("pose_solve_converges", pose_solve_converges);
    test_case("killed_server_times_out_and_a_restarted_one_is_used",
              killed_server_times_out_and_a_restarted_one_is_used);
    ikd_client_destroy(client);
    return test_finish(name);
}
