// The C++ wrapper (ikd/client.hpp) against a real `ikd serve`, built against the installed
// library with -fno-exceptions, as a user's real-time project might be.
#include "support.h"

#include <ikd/client.hpp>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>

namespace {

using namespace std::chrono_literals;

constexpr auto kTimeout = 300ms;
constexpr double kSlack = 1.0;

std::optional<ikd::Client> client;
pid_t server = 0;

ikd::Options options() { return ikd::Options().config(test_config()).timeout(kTimeout); }

std::optional<ikd::Client> connect(const char* instance) {
    ikd::Options opts = options();
    ikd_client* raw = test_connect(instance, &opts.raw(), 30.0);
    if (raw == nullptr) {
        return std::nullopt;
    }
    ikd_client_destroy(raw);  // the server is up: connect through the wrapper
    auto connected = ikd::Client::connect(instance, opts);
    CHECK(connected.ok(), "connect: %s", connected.ok() ? "" : connected.error().message());
    if (!connected) {
        return std::nullopt;
    }
    return std::move(connected).value();
}

std::string flags(const std::array<double, 5>& q) {
    char qs[512], dx[512];
    test_format(q.data(), q.size(), qs, sizeof qs);
    test_format(TR400_DX, 5, dx, sizeof dx);
    return std::string("solve tr400 --q ") + qs + " --dx " + dx + " ";
}

void compare(const char* what, const std::string& args, const ikd::StepReport& report) {
    double want[16];
    int n = test_ikd_json(args.c_str(), "dq", want, 16);
    CHECK(n == 5 && report.dq().size() == 5, "%s: %d entries, %zu served", what, n, report.dq().size());
    if (n == 5) {
        test_close(what, report.dq().data(), want, 5);
    }
    double e[6];
    if (test_ikd_json(args.c_str(), "degenerate_direction", e, 6) == 5) {
        test_close("degenerate direction", report.degenerate_direction().data(), e, 5);
    }
}

void steps_match_ikd_solve() {
    std::array<double, 5> q{}, q_singular{};
    std::copy(TR400_Q, TR400_Q + 5, q.begin());
    std::copy(TR400_Q_SINGULAR, TR400_Q_SINGULAR + 5, q_singular.begin());
    ikd::StepRequest request(q, ikd::View<double>(TR400_DX, 5));
    CHECK(request.init_status() == IKD_OK, "init");
    ikd::StepReport report;
    ikd::Status status = client->step(request, report);
    CHECK(status.ok(), "step: %s", status.ok() ? "" : status.error().message());
    CHECK(report.instance_seq() == 0 && !report.in_region(), "first step, outside the region");
    compare("dq", flags(q), report);

    auto sing = connect("sing");
    if (!sing) {
        return;
    }
    ikd::StepRequest singular(q_singular, ikd::View<double>(TR400_DX, 5));
    singular.mode(IKD_MODE_WDLS)
        .dt(SINGULAR_DT)
        .epsilon(SINGULAR_EPSILON)
        .lambda_max(SINGULAR_LAMBDA_MAX)
        .w_min(SINGULAR_W_MIN)
        .weighted_rows(SINGULAR_WEIGHTED_MASK)
        .joint_weights(ikd::View<double>(SINGULAR_JOINT_WEIGHTS, 5));
    auto result = sing->step(singular);
    CHECK(result.ok(), "singular step: %s", result.ok() ? "" : result.error().message());
    if (!result) {
        return;
    }
    CHECK(result->in_region() && std::fabs(result->lambda() - SINGULAR_LAMBDA_MAX) < 1e-9,
          "region damping: lambda %g", result->lambda());
    CHECK(result->singular_values().size() == 5 && result->weights()[3] < 0.06, "report views");
    compare("dq at the singularity", flags(q_singular) + SINGULAR_FLAGS, result.value());
}

void describe_gives_the_instance() {
    auto described = client->describe();
    CHECK(described.ok(), "describe: %s", described.ok() ? "" : described.error().message());
    if (!described) {
        return;
    }
    CHECK(described->name() == "tr400" && described->profile() == "tr400", "names");
    CHECK(described->n_joints() == 5 && described->rate_hz() == 100.0, "sizes");
    CHECK(std::strcmp(described->task_component(3), "ang y tool") == 0, "task row 3");
    CHECK(described->joint_name(0) == "joint_1" && described->joint_name(4) == "joint_5" &&
              described->joint_name(5).empty(),
          "joint names");
    CHECK(described->upper()[1] == 1.2, "ranges");
    auto listed = ikd::Client::list_instances(options());
    CHECK(listed.ok() && listed->size() == 2, "two instances listed");
}

void bad_input_gets_its_code() {
    std::array<double, 4> four{};
    ikd::StepRequest wrong(four, ikd::View<double>(TR400_DX, 5));
    auto result = client->step(wrong);
    CHECK(!result.ok() && result.error().code() == IKD_ERR_WRONG_JOINT_COUNT, "4 joints");
    CHECK(!result.ok() && result.error().is_refusal(), "a refusal");
    CHECK(!result.ok() && std::strstr(result.error().message(), "joint") != nullptr, "message");
    std::array<double, 5> q{};
    std::copy(TR400_Q, TR400_Q + 5, q.begin());
    q[4] = std::nan("");
    ikd::StepRequest nan(q, ikd::View<double>(TR400_DX, 5));
    result = client->step(nan);
    CHECK(!result.ok() && result.error().code() == IKD_ERR_NON_FINITE, "NaN");
    CHECK(!result.ok() && std::strcmp(result.error().name(), "non_finite") == 0, "name");
    nan.lambda(0.1).lambda_max(0.2);
    q[4] = TR400_Q[4];
    nan.q(q);
    result = client->step(nan);
    CHECK(!result.ok() && result.error().code() == IKD_ERR_INVALID_SETTING, "conflicting bits");
    std::array<double, 17> many{};
    ikd::StepRequest too_large(many, ikd::View<double>(TR400_DX, 5));
    CHECK(too_large.init_status() == IKD_ERR_TOO_LARGE, "17 joints");
    nan.clear_overrides();
    CHECK(client->step(nan).ok(), "the client still steps");
}

void pose_solve_converges() {
    std::array<double, 3> position{};
    std::array<double, 9> rotation{};
    const char* at = "fk tr400 --q -0.4,0.2,-0.3,0.5,0.8";
    if (test_ikd_json(at, "position", position.data(), 3) != 3 ||
        test_ikd_json(at, "rotation", rotation.data(), 9) != 9) {
        return;
    }
    auto solved = client->ik(ikd::PoseRequest(position, rotation));
    CHECK(solved.ok(), "ik: %s", solved.ok() ? "" : solved.error().message());
    CHECK(solved.ok() && solved->converged() && solved->q().size() == 5, "converged");
}

void killed_server_times_out_and_a_restarted_one_is_used() {
    ikd::StepRequest request(ikd::View<double>(TR400_Q, 5), ikd::View<double>(TR400_DX, 5));
    ikd::StepReport report;
    CHECK(client->step(request, report).ok(), "before the kill");
    test_server_kill(server);
    const double start = test_now();
    ikd::Status status = client->step(request, report);
    const double elapsed = test_now() - start;
    CHECK(!status.ok() && status.error().code() == IKD_ERR_TIMEOUT, "timeout after the kill");
    const double timeout_s = std::chrono::duration<double>(kTimeout).count();
    CHECK(elapsed >= timeout_s && elapsed < timeout_s + kSlack, "reported after %.3f s", elapsed);
    server = test_server_start();
    const double deadline = test_now() + 30.0;
    do {
        status = client->step(request, report);
    } while (!status.ok() && test_now() < deadline);
    CHECK(status.ok(), "after the restart: %s", status.ok() ? "" : status.error().message());
    CHECK(report.instance_seq() == 0, "answered by the new server");
}

}  // namespace

int main() {
    server = test_server_start();
    client = connect("tr400");
    if (!client) {
        return test_finish("cpp_client_test");
    }
    test_case("steps_match_ikd_solve", steps_match_ikd_solve);
    test_case("describe_gives_the_instance", describe_gives_the_instance);
    test_case("bad_input_gets_its_code", bad_input_gets_its_code);
    test_case("pose_solve_converges", pose_solve_converges);
    test_case("killed_server_times_out_and_a_restarted_one_is_used",
              killed_server_times_out_and_a_restarted_one_is_used);
    client.reset();
    return test_finish("cpp_client_test");
}
