// A control loop at a fixed rate (1 kHz by default) that steps one served instance and
// prints the round-trip latency percentiles. Every step is timed around ikd::Client::step;
// the loop allocates nothing (the samples are reserved before it starts).
//
//   ikd serve --instance tr400=tr400 &
//   ./latency --instance tr400 --seconds 5
//
// Options: --instance NAME, --config FILE (iceoryx2 config of the server's namespace),
// --rate HZ (0: back to back), --seconds S or --steps N, --warmup N, --wait hybrid|spin|event,
// --spin-us N, --path FILE (requests to replay: one line per step, n joint positions then
// m task increments, space-separated), --json FILE (the samples, for `ikd bench`).
#include <ikd/client.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#ifdef __linux__
#include <sys/prctl.h>
#endif

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kPi = 3.14159265358979323846;

struct Args {
    std::string instance = "tr400";
    const char* config = nullptr;
    double rate_hz = 1000.0;
    double seconds = 5.0;
    long steps = -1;
    long warmup = 200;
    ikd::Wait wait = ikd::Wait::hybrid;
    long spin_us = 20;
    std::string path, json;
};

[[noreturn]] void usage(const char* why) {
    std::fprintf(stderr, "latency: %s\nusage: latency [--instance NAME] [--config FILE] [--rate HZ] "
                         "[--seconds S | --steps N] [--warmup N] [--wait hybrid|spin|event] "
                         "[--spin-us N] [--path FILE] [--json FILE]\n", why);
    std::exit(2);
}

Args parse(int argc, char** argv) {
    Args a;
    for (int i = 1; i < argc; i++) {
        const std::string flag = argv[i];
        if (i + 1 >= argc) {
            usage(("missing value of " + flag).c_str());
        }
        const char* v = argv[++i];
        if (flag == "--instance") a.instance = v;
        else if (flag == "--config") a.config = v;
        else if (flag == "--rate") a.rate_hz = std::atof(v);
        else if (flag == "--seconds") a.seconds = std::atof(v);
        else if (flag == "--steps") a.steps = std::atol(v);
        else if (flag == "--warmup") a.warmup = std::atol(v);
        else if (flag == "--spin-us") a.spin_us = std::atol(v);
        else if (flag == "--path") a.path = v;
        else if (flag == "--json") a.json = v;
        else if (flag == "--wait") {
            const std::string w = v;
            a.wait = w == "spin" ? ikd::Wait::spin : w == "event" ? ikd::Wait::event : ikd::Wait::hybrid;
            if (w != "spin" && w != "event" && w != "hybrid") usage("--wait is hybrid, spin or event");
        } else usage(("unknown option " + flag).c_str());
    }
    return a;
}

// The requests to step through: the replayed path, or a slow sway of every joint about the
// middle of its range with a zero task increment.
std::vector<ikd::StepRequest> requests(const Args& a, const ikd::Instance& robot) {
    std::vector<ikd::StepRequest> out;
    const std::size_t n = robot.n_joints(), m = robot.n_rows();
    if (!a.path.empty()) {
        std::ifstream file(a.path);
        std::string line;
        while (std::getline(file, line)) {
            std::istringstream words(line);
            std::vector<double> v{std::istream_iterator<double>(words), std::istream_iterator<double>()};
            if (v.size() != n + m) usage(("a line of --path has not n + m numbers: " + line).c_str());
            out.emplace_back(ikd::View<double>(v.data(), n), ikd::View<double>(v.data() + n, m));
        }
        if (out.empty()) usage("--path has no lines");
        return out;
    }
    std::vector<double> q(n), dx(m, 0.0);
    for (int k = 0; k < 1000; k++) {
        for (std::size_t j = 0; j < n; j++) {
            const double lo = std::max(robot.lower()[j], -3.0), hi = std::min(robot.upper()[j], 3.0);
            q[j] = 0.5 * (lo + hi) + 0.2 * (hi - lo) * std::sin(2 * kPi * k / 1000.0 + j);
        }
        out.emplace_back(ikd::View<double>(q.data(), n), ikd::View<double>(dx.data(), m));
    }
    return out;
}

long percentile(std::vector<long>& sorted, double p) {
    if (sorted.empty()) return 0;
    const auto i = static_cast<std::size_t>(std::ceil(p / 100.0 * sorted.size())) - (p > 0 ? 1 : 0);
    return sorted[std::min(i, sorted.size() - 1)];
}

}  // namespace

int main(int argc, char** argv) {
    const Args a = parse(argc, argv);
#ifdef __linux__
    // Linux ends a sleep up to the thread's timer slack late (50 us by default): at 1 kHz that
    // is 5 % of the period. 1 us keeps the ticks (and the client's waits) on time.
    prctl(PR_SET_TIMERSLACK, 1000UL, 0UL, 0UL, 0UL);
#endif
    const auto options = ikd::Options().config(a.config).wait(a.wait, std::chrono::microseconds(a.spin_us));
    // Waits for a server that is still starting (up to 10 s).
    auto connected = ikd::Client::connect(a.instance.c_str(), options);
    for (int tries = 0; !connected && connected.error().code() == IKD_ERR_NO_SERVER && tries < 500; tries++) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        connected = ikd::Client::connect(a.instance.c_str(), options);
    }
    if (!connected) {
        std::fprintf(stderr, "latency: %s\n", connected.error().message());
        return 1;
    }
    ikd::Client client = std::move(connected).value();
    auto robot = client.describe();
    if (!robot) {
        std::fprintf(stderr, "latency: %s\n", robot.error().message());
        return 1;
    }
    const std::vector<ikd::StepRequest> path = requests(a, robot.value());
    const long steps = a.steps >= 0 ? a.steps : static_cast<long>(a.seconds * std::max(a.rate_hz, 1.0));
    std::vector<long> rtt, solve;
    rtt.reserve(static_cast<std::size_t>(steps));
    solve.reserve(static_cast<std::size_t>(steps));
    ikd::StepReport report;
    long errors = 0;
    const auto period = a.rate_hz > 0 ? std::chrono::nanoseconds(static_cast<long>(1e9 / a.rate_hz))
                                      : std::chrono::nanoseconds(0);
    auto tick = Clock::now();
    for (long k = -a.warmup; k < steps; k++) {
        if (period.count() > 0) {
            tick += period;
            std::this_thread::sleep_until(tick);
        }
        const ikd::StepRequest& request = path[static_cast<std::size_t>(k + a.warmup) % path.size()];
        const auto start = Clock::now();
        const ikd::Status status = client.step(request, report);
        const auto end = Clock::now();
        if (!status) {
            if (errors++ == 0) std::fprintf(stderr, "latency: %s\n", status.error().message());
            continue;
        }
        if (k >= 0) {
            rtt.push_back(std::chrono::duration_cast<std::chrono::nanoseconds>(end - start).count());
            solve.push_back(report.solve_time().count());
        }
    }
    if (!a.json.empty()) {
        std::ofstream out(a.json);
        out << "{\"wait\": \"" << (a.wait == ikd::Wait::spin ? "spin" : a.wait == ikd::Wait::event ? "event" : "hybrid")
            << "\", \"spin_us\": " << a.spin_us << ", \"errors\": " << errors << ", \"rtt_ns\": [";
        for (std::size_t i = 0; i < rtt.size(); i++) out << (i ? "," : "") << rtt[i];
        out << "], \"solve_ns\": [";
        for (std::size_t i = 0; i < solve.size(); i++) out << (i ? "," : "") << solve[i];
        out << "]}\n";
    }
    std::sort(rtt.begin(), rtt.end());
    std::sort(solve.begin(), solve.end());
    std::printf("%s: %zu steps at %s, %ld errors\n", a.instance.c_str(), rtt.size(),
                a.rate_hz > 0 ? (std::to_string(a.rate_hz) + " Hz").c_str() : "back to back", errors);
    std::printf("round trip (us): p50 %.1f  p90 %.1f  p99 %.1f  p99.9 %.1f  max %.1f   (solve p50 %.1f)\n",
                percentile(rtt, 50) / 1e3, percentile(rtt, 90) / 1e3, percentile(rtt, 99) / 1e3,
                percentile(rtt, 99.9) / 1e3, percentile(rtt, 100) / 1e3, percentile(solve, 50) / 1e3);
    return errors == 0 ? 0 : 1;
}
