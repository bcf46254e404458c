// A teleoperation-like loop through the TR400's wrist singularity (cos q5 = 0): the paper's
// command ẋ = (0, 0, 0, 0.07, 0.17) held for 5 s at the robot's 100 Hz from q(0) =
// (0, −0.1, 0.1, −0.1, π/2 − 0.4), each step's δq added to q as a perfect servo would.
// Inside the singular region the server's weighted DLS raises λ and lowers the weight of
// "ang y tool", so the joint speeds stay bounded while q5 crosses π/2; the loop prints the
// crossing as it happens and the peak joint speed at the end.
//
//   ikd serve --instance tr400=tr400 &
//   ./teleop [--instance tr400] [--config FILE] [--fast]     (--fast: no 100 Hz pacing)
#include <ikd/client.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <thread>

int main(int argc, char** argv) {
    const char* instance = "tr400";
    const char* config = nullptr;
    bool fast = false;
    for (int i = 1; i < argc; i++) {
        if (std::strcmp(argv[i], "--fast") == 0) fast = true;
        else if (std::strcmp(argv[i], "--instance") == 0 && i + 1 < argc) instance = argv[++i];
        else if (std::strcmp(argv[i], "--config") == 0 && i + 1 < argc) config = argv[++i];
        else {
            std::fprintf(stderr, "usage: teleop [--instance NAME] [--config FILE] [--fast]\n");
            return 2;
        }
    }
    const auto options = ikd::Options().config(config);
    auto connected = ikd::Client::connect(instance, options);
    for (int tries = 0; !connected && connected.error().code() == IKD_ERR_NO_SERVER && tries < 500; tries++) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        connected = ikd::Client::connect(instance, options);
    }
    if (!connected) {
        std::fprintf(stderr, "teleop: %s\n", connected.error().message());
        return 1;
    }
    ikd::Client client = std::move(connected).value();

    constexpr double kHalfPi = 1.5707963267948966;
    constexpr double dt = 0.01;  // the TR400's 100 Hz
    std::array<double, 5> q{0.0, -0.1, 0.1, -0.1, kHalfPi - 0.4};
    const std::array<double, 5> xdot{0.0, 0.0, 0.0, 0.07, 0.17};
    std::array<double, 5> dx{};
    std::transform(xdot.begin(), xdot.end(), dx.begin(), [](double v) { return v * dt; });
    ikd::StepRequest request(q, dx);
    ikd::StepReport report;
    double peak_speed = 0.0, peak_lambda = 0.0;
    int region_steps = 0;
    bool crossed = false;
    std::printf("   t (s)   q5 - pi/2   sigma_hat   lambda   w(ang y)  region  max |qdot| (rad/s)\n");
    auto tick = std::chrono::steady_clock::now();
    for (int k = 0; k < 500; k++) {
        request.q(q);
        const ikd::Status status = client.step(request, report);
        if (!status) {
            std::fprintf(stderr, "teleop: step %d: %s (%s)\n", k, status.error().message(), status.error().name());
            return 1;
        }
        double speed = 0.0;
        for (std::size_t j = 0; j < q.size(); j++) {
            q[j] += report.dq()[j];
            speed = std::max(speed, std::fabs(report.dq()[j]) / dt);
        }
        peak_speed = std::max(peak_speed, speed);
        peak_lambda = std::max(peak_lambda, report.lambda());
        region_steps += report.in_region() ? 1 : 0;
        const bool crossing = !crossed && q[4] >= kHalfPi;
        crossed = crossed || crossing;
        if (k % 50 == 49 || crossing) {
            std::printf("%8.2f  %+10.4f  %10.4f  %7.4f  %8.4f  %6s  %8.3f%s\n", (k + 1) * dt, q[4] - kHalfPi,
                        report.sigma_hat(), report.lambda(), report.weights()[3], report.in_region() ? "yes" : "no",
                        speed, crossing ? "   <- q5 crosses pi/2" : "");
        }
        if (!fast) {
            tick += std::chrono::milliseconds(10);
            std::this_thread::sleep_until(tick);
        }
    }
    std::printf("crossed the singularity: %s; %d of 500 steps in the singular region; peak lambda %.3f; "
                "peak joint speed %.3f rad/s\n", crossed ? "yes" : "no", region_steps, peak_lambda, peak_speed);
    return crossed ? 0 : 1;
}
