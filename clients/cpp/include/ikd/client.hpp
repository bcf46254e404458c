// ikd/client.hpp: header-only C++17 client of the ikd service, over the C library
// libikd_client (ikd_client.h). Steps and pose solves of served robots over iceoryx2 shared
// memory; see clients/c/README.md for the API, the error codes and thread-safety.
//
// Errors are results, not exceptions: every call returns an ikd::Result<T> (or ikd::Status)
// holding either the value or an ikd::Error (code and message). A control loop checks a
// step's result where it is, the failure path allocates and unwinds nothing, and the wrapper
// builds with -fno-exceptions, as real-time and embedded code often is. Nothing here allocates
// per step: requests and reports are the C structs, read through fixed-size views.
#ifndef IKD_CLIENT_HPP
#define IKD_CLIENT_HPP

#include <ikd_client.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace ikd {

/// A read-only view of `size()` contiguous values (C++17 has no std::span).
template <class T>
class View {
public:
    constexpr View() noexcept = default;
    constexpr View(const T* data, std::size_t size) noexcept : data_(data), size_(size) {}
    template <std::size_t N>
    constexpr View(const std::array<T, N>& a) noexcept : data_(a.data()), size_(N) {}
    template <std::size_t N>
    constexpr View(const T (&a)[N]) noexcept : data_(a), size_(N) {}
    View(const std::vector<T>& v) noexcept : data_(v.data()), size_(v.size()) {}

    constexpr const T* data() const noexcept { return data_; }
    constexpr std::size_t size() const noexcept { return size_; }
    constexpr bool empty() const noexcept { return size_ == 0; }
    constexpr const T* begin() const noexcept { return data_; }
    constexpr const T* end() const noexcept { return data_ + size_; }
    constexpr const T& operator[](std::size_t i) const noexcept { return data_[i]; }

private:
    const T* data_ = nullptr;
    std::size_t size_ = 0;
};

/// A failed call: its code (ikd_error) and message, copied out of the library so that it
/// outlives the next call.
class Error {
public:
    Error(ikd_error code, const char* message) noexcept : code_(code) {
        std::size_t n = message == nullptr ? 0 : std::strlen(message);
        n = std::min(n, message_.size() - 1);
        if (n > 0) {
            std::memcpy(message_.data(), message, n);
        }
        message_[n] = '\0';
    }
    ikd_error code() const noexcept { return code_; }
    /// The code's name, e.g. "wrong_joint_count" or "timeout".
    const char* name() const noexcept { return ikd_error_name(code_); }
    const char* message() const noexcept { return message_.data(); }
    /// Whether the server refused this request (a wire status, 1 to 11) rather than the
    /// connection failing.
    bool is_refusal() const noexcept { return code_ > IKD_OK && code_ < IKD_ERR_NULL; }

private:
    ikd_error code_;
    std::array<char, IKD_MESSAGE_CAPACITY> message_{};
};

/// Either a value or an Error. `value()` requires `ok()`.
template <class T>
class [[nodiscard]] Result {
public:
    Result(T value) noexcept(std::is_nothrow_move_constructible_v<T>) : v_(std::move(value)) {}
    Result(Error error) noexcept : v_(std::move(error)) {}
    bool ok() const noexcept { return v_.index() == 0; }
    explicit operator bool() const noexcept { return ok(); }
    T& value() & noexcept {
        assert(ok());
        return *std::get_if<0>(&v_);
    }
    const T& value() const& noexcept {
        assert(ok());
        return *std::get_if<0>(&v_);
    }
    T&& value() && noexcept {
        assert(ok());
        return std::move(*std::get_if<0>(&v_));
    }
    T* operator->() noexcept { return &value(); }
    const T* operator->() const noexcept { return &value(); }
    const Error& error() const noexcept {
        assert(!ok());
        return *std::get_if<1>(&v_);
    }

private:
    std::variant<T, Error> v_;
};

/// The outcome of a call with no value.
class [[nodiscard]] Status {
public:
    Status() noexcept = default;
    Status(Error error) noexcept : error_(std::move(error)) {}
    bool ok() const noexcept { return !error_.has_value(); }
    explicit operator bool() const noexcept { return ok(); }
    const Error& error() const noexcept {
        assert(!ok());
        return *error_;
    }

private:
    // Empty on success: a step's Status costs a flag, not a message buffer.
    std::optional<Error> error_;
};

/// How a client waits for an answer.
enum class Wait : std::uint32_t {
    /// Poll `spin`, then sleep on the response-ready event (the default).
    hybrid = IKD_WAIT_HYBRID,
    /// Poll until the answer arrives: lowest latency, burns a core.
    spin = IKD_WAIT_SPIN,
    /// Sleep on the event at once: no CPU while waiting.
    event = IKD_WAIT_EVENT,
};

/// Connection settings (ikd_options). `config` must outlive the connect call only.
class Options {
public:
    Options() noexcept { ikd_options_default(&raw_); }
    /// The iceoryx2 config file of the server's namespace (NULL: $IKD_ICEORYX_CONFIG, else
    /// iceoryx2's lookup).
    Options& config(const char* path) noexcept {
        raw_.iceoryx_config = path;
        return *this;
    }
    /// Longest wait for an answer: a dead server is reported after it.
    Options& timeout(std::chrono::microseconds t) noexcept {
        raw_.timeout_us = static_cast<std::uint64_t>(t.count());
        return *this;
    }
    Options& wait(Wait w, std::chrono::microseconds spin = std::chrono::microseconds(20)) noexcept {
        raw_.wait = static_cast<std::uint32_t>(w);
        raw_.spin_us = static_cast<std::uint32_t>(spin.count());
        return *this;
    }
    const ikd_options& raw() const noexcept { return raw_; }

private:
    ikd_options raw_{};
};

/// One step to ask for: q and δx, plus any of the wire's overrides (each setter sets its
/// override bit). Keep one and update `q()`/`dx()` every period: nothing allocates.
class StepRequest {
public:
    StepRequest() noexcept = default;
    /// q (n joints) and dx (m task rows); `ok()` is false beyond 16 joints or 6 rows.
    StepRequest(View<double> q, View<double> dx) noexcept {
        status_ = ikd_step_request_init(&raw_, q.data(), q.size(), dx.data(), dx.size());
    }
    /// Whether the constructor's sizes fit the wire (IKD_ERR_TOO_LARGE otherwise).
    ikd_error init_status() const noexcept { return status_; }

    /// Replaces q (the same joint count as before, or up to 16).
    StepRequest& q(View<double> q) noexcept {
        const std::size_t n = std::min<std::size_t>(q.size(), IKD_MAX_JOINTS);
        std::copy(q.begin(), q.begin() + n, raw_.q);
        raw_.n_joints = static_cast<std::uint32_t>(n);
        return *this;
    }
    StepRequest& dx(View<double> dx) noexcept {
        const std::size_t m = std::min<std::size_t>(dx.size(), IKD_MAX_TASK_ROWS);
        std::copy(dx.begin(), dx.begin() + m, raw_.dx);
        raw_.n_rows = static_cast<std::uint32_t>(m);
        return *this;
    }
    /// IKD_MODE_PINV, IKD_MODE_DLS, IKD_MODE_WDLS (IKD_MODE_DEFAULT: the profile's).
    StepRequest& mode(std::uint32_t mode) noexcept {
        raw_.mode = mode;
        return *this;
    }
    /// The control period in s for the speed limits (0: the profile's).
    StepRequest& dt(double seconds) noexcept {
        raw_.dt = seconds;
        return *this;
    }
    StepRequest& lambda(double value) noexcept { return set(IKD_OVERRIDE_LAMBDA, raw_.lambda, value); }
    StepRequest& lambda_max(double value) noexcept {
        return set(IKD_OVERRIDE_LAMBDA_MAX, raw_.lambda_max, value);
    }
    StepRequest& epsilon(double value) noexcept { return set(IKD_OVERRIDE_EPSILON, raw_.epsilon, value); }
    StepRequest& w_min(double value) noexcept { return set(IKD_OVERRIDE_W_MIN, raw_.w_min, value); }
    /// Fixed task weights, one per task row.
    StepRequest& weights(View<double> w) noexcept {
        return set_array(IKD_OVERRIDE_WEIGHTS, raw_.weights, IKD_MAX_TASK_ROWS, w);
    }
    /// Bit r set: task row r's weight follows the region law.
    StepRequest& weighted_rows(std::uint32_t mask) noexcept {
        raw_.overrides |= IKD_OVERRIDE_WEIGHTED;
        raw_.weighted_mask = mask;
        return *this;
    }
    StepRequest& joint_weights(View<double> w) noexcept {
        return set_array(IKD_OVERRIDE_JOINT_WEIGHTS, raw_.joint_weights, IKD_MAX_JOINTS, w);
    }
    /// Null-space joint-limit avoidance with this gain (1/s; 0 turns the profile's off).
    StepRequest& limit_avoidance(double gain) noexcept {
        return set(IKD_OVERRIDE_LIMIT_AVOIDANCE, raw_.limit_avoidance, gain);
    }
    /// Null-space pull towards `rest` with this gain (1/s).
    StepRequest& posture(View<double> rest, double gain) noexcept {
        raw_.posture_gain = gain;
        return set_array(IKD_OVERRIDE_POSTURE, raw_.posture, IKD_MAX_JOINTS, rest);
    }
    /// Clears every override bit (the profile's defaults again).
    StepRequest& clear_overrides() noexcept {
        raw_.overrides = 0;
        return *this;
    }
    ikd_step_request& raw() noexcept { return raw_; }
    const ikd_step_request& raw() const noexcept { return raw_; }

private:
    StepRequest& set(std::uint32_t bit, double& field, double value) noexcept {
        raw_.overrides |= bit;
        field = value;
        return *this;
    }
    StepRequest& set_array(std::uint32_t bit, double* field, std::size_t cap, View<double> v) noexcept {
        raw_.overrides |= bit;
        std::copy(v.begin(), v.begin() + std::min(v.size(), cap), field);
        return *this;
    }

    ikd_step_request raw_{};
    ikd_error status_ = IKD_OK;
};

/// The server's full report of one step, read through views sized by the instance.
class StepReport {
public:
    std::size_t n_joints() const noexcept { return std::min<std::size_t>(raw_.n_joints, IKD_MAX_JOINTS); }
    std::size_t n_rows() const noexcept { return std::min<std::size_t>(raw_.n_rows, IKD_MAX_TASK_ROWS); }
    /// The joint increment δq.
    View<double> dq() const noexcept { return {raw_.dq, n_joints()}; }
    /// δq's task and null-space parts before the range clip.
    View<double> dq_task() const noexcept { return {raw_.dq_task, n_joints()}; }
    View<double> dq_null() const noexcept { return {raw_.dq_null, n_joints()}; }
    /// Singular values of W J, largest first (min(m, n) of them).
    View<double> singular_values() const noexcept {
        return {raw_.singular_values, std::min(n_joints(), n_rows())};
    }
    /// The diagonal of W used.
    View<double> weights() const noexcept { return {raw_.weights, n_rows()}; }
    View<double> joint_weights() const noexcept { return {raw_.joint_weights, n_joints()}; }
    /// J δq and δx − J δq.
    View<double> achieved_dx() const noexcept { return {raw_.achieved_dx, n_rows()}; }
    View<double> task_error() const noexcept { return {raw_.task_error, n_rows()}; }
    /// The output singular vector of the smallest singular value.
    View<double> degenerate_direction() const noexcept { return {raw_.degenerate_direction, n_rows()}; }
    double lambda() const noexcept { return raw_.lambda; }
    double sigma_hat() const noexcept { return raw_.sigma_hat; }
    double condition_number() const noexcept { return raw_.condition_number; }
    double velocity_scale() const noexcept { return raw_.velocity_scale; }
    std::uint32_t flags() const noexcept { return raw_.flags; }
    bool in_region() const noexcept { return (raw_.flags & IKD_FLAG_IN_REGION) != 0; }
    bool scaled() const noexcept { return (raw_.flags & IKD_FLAG_SCALED) != 0; }
    bool clipped() const noexcept { return (raw_.flags & IKD_FLAG_CLIPPED) != 0; }
    /// Bit j set: joint j was clipped to its range.
    std::uint32_t clipped_joints() const noexcept { return raw_.clipped_joints; }
    /// The server's compute time for this step.
    std::chrono::nanoseconds solve_time() const noexcept {
        return std::chrono::nanoseconds(static_cast<std::int64_t>(raw_.solve_ns));
    }
    /// Where in the instance's request order this step fell.
    std::uint64_t instance_seq() const noexcept { return raw_.instance_seq; }
    ikd_step_response& raw() noexcept { return raw_; }
    const ikd_step_response& raw() const noexcept { return raw_; }

private:
    ikd_step_response raw_{};
};

/// A pose to solve for; the defaults (tolerance 1e-5, 5 ms, restarts) can be changed on
/// `raw()`.
class PoseRequest {
public:
    /// The tip at `position` (m, base frame) with `rotation` (base ← tip, row-major), from
    /// `seed` (empty: the middle of the joint ranges).
    PoseRequest(const std::array<double, 3>& position, const std::array<double, 9>& rotation,
                View<double> seed = {}) noexcept {
        status_ = ikd_pose_request_init(&raw_, position.data(), rotation.data(), seed.data(), seed.size());
    }
    ikd_error init_status() const noexcept { return status_; }
    ikd_pose_request& raw() noexcept { return raw_; }
    const ikd_pose_request& raw() const noexcept { return raw_; }

private:
    ikd_pose_request raw_{};
    ikd_error status_ = IKD_OK;
};

/// A pose solve's answer: the joint positions, converged or the best found.
class PoseSolution {
public:
    View<double> q() const noexcept { return {raw_.q, std::min<std::size_t>(raw_.n_joints, IKD_MAX_JOINTS)}; }
    bool converged() const noexcept { return raw_.converged != 0; }
    /// IKD_STOP_CONVERGED, IKD_STOP_TIMED_OUT or IKD_STOP_OUT_OF_RESTARTS.
    std::uint32_t stop() const noexcept { return raw_.stop; }
    double position_error() const noexcept { return raw_.position_error; }
    double rotation_error() const noexcept { return raw_.rotation_error; }
    std::uint32_t iterations() const noexcept { return raw_.iterations; }
    std::uint32_t restarts() const noexcept { return raw_.restarts; }
    ikd_pose_response& raw() noexcept { return raw_; }
    const ikd_pose_response& raw() const noexcept { return raw_; }

private:
    ikd_pose_response raw_{};
};

/// A served instance as its server describes it.
class Instance {
public:
    explicit Instance(const ikd_instance_info& info) noexcept : raw_(info) {}
    std::string_view name() const noexcept { return text(raw_.name); }
    /// The robot profile it runs.
    std::string_view profile() const noexcept { return text(raw_.profile); }
    std::size_t n_joints() const noexcept { return std::min<std::size_t>(raw_.n_joints, IKD_MAX_JOINTS); }
    std::size_t n_rows() const noexcept { return std::min<std::size_t>(raw_.n_rows, IKD_MAX_TASK_ROWS); }
    double rate_hz() const noexcept { return raw_.rate_hz; }
    /// Joint ranges (−∞/+∞ when unlimited) and speed limits (+∞ for none).
    View<double> lower() const noexcept { return {raw_.lower, n_joints()}; }
    View<double> upper() const noexcept { return {raw_.upper, n_joints()}; }
    View<double> velocity() const noexcept { return {raw_.velocity, n_joints()}; }
    /// Joint j's URDF name (joints in the order of q); empty beyond n_joints().
    std::string_view joint_name(std::size_t j) const noexcept {
        return j < n_joints() ? text(raw_.joint_names[j]) : std::string_view{};
    }
    /// Task row r's component, e.g. "ang y tool" ("?" for a code this library does not know).
    const char* task_component(std::size_t r) const noexcept {
        const char* label = r < n_rows() ? ikd_task_label(raw_.task[r]) : nullptr;
        return label != nullptr ? label : "?";
    }
    const ikd_instance_info& raw() const noexcept { return raw_; }

private:
    template <std::size_t N>
    static std::string_view text(const std::uint8_t (&field)[N]) noexcept {
        const auto* chars = reinterpret_cast<const char*>(field);
        return {chars, static_cast<std::size_t>(std::find(chars, chars + N, '\0') - chars)};
    }

    ikd_instance_info raw_;
};

/// A connection to one served instance (owns an ikd_client handle; move-only). It survives
/// its server: after a timeout or a lost server the next call reconnects. It belongs to the
/// thread that connected it (IKD_ERR_WRONG_THREAD from any other): connect where you step.
class Client {
public:
    /// Connects to `instance` (attaching to its server).
    static Result<Client> connect(const char* instance, const Options& options = Options()) noexcept {
        ikd_client* handle = nullptr;
        const ikd_error code = ikd_client_connect(instance, &options.raw(), &handle);
        if (code != IKD_OK) {
            return Error(code, ikd_last_error_message());
        }
        return Client(handle);
    }

    /// Lists the instances of every running server of the options' namespace (allocates).
    static Result<std::vector<Instance>> list_instances(const Options& options = Options()) {
        std::vector<ikd_instance_info> infos(16);
        std::size_t count = 0;
        for (;;) {
            const ikd_error code = ikd_list_instances(&options.raw(), infos.data(), infos.size(), &count);
            if (code != IKD_OK) {
                return Error(code, ikd_last_error_message());
            }
            if (count <= infos.size()) {
                break;
            }
            infos.resize(count);
        }
        return std::vector<Instance>(infos.begin(), infos.begin() + static_cast<std::ptrdiff_t>(count));
    }

    Client(Client&& other) noexcept : handle_(std::exchange(other.handle_, nullptr)) {}
    Client& operator=(Client&& other) noexcept {
        if (this != &other) {
            ikd_client_destroy(handle_);
            handle_ = std::exchange(other.handle_, nullptr);
        }
        return *this;
    }
    Client(const Client&) = delete;
    Client& operator=(const Client&) = delete;
    ~Client() { ikd_client_destroy(handle_); }

    /// One step into `report` (untouched on failure): no allocation, no lock.
    Status step(const StepRequest& request, StepReport& report) noexcept {
        return check(ikd_client_step(handle_, &request.raw(), &report.raw()));
    }

    /// One step, its report returned.
    Result<StepReport> step(const StepRequest& request) noexcept {
        StepReport report;
        Status status = step(request, report);
        if (!status) {
            return status.error();
        }
        return report;
    }

    /// A pose solve on the server's pose workers (milliseconds; allocates inside iceoryx2).
    Result<PoseSolution> ik(const PoseRequest& request) noexcept {
        PoseSolution solution;
        Status status = check(ikd_client_ik(handle_, &request.raw(), &solution.raw()));
        if (!status) {
            return status.error();
        }
        return solution;
    }

    /// This client's instance as its server describes it (a setup call: waits and allocates).
    Result<Instance> describe() noexcept {
        ikd_instance_info info{};
        Status status = check(ikd_client_describe(handle_, &info));
        if (!status) {
            return status.error();
        }
        return Instance(info);
    }

    ikd_client* handle() noexcept { return handle_; }

private:
    explicit Client(ikd_client* handle) noexcept : handle_(handle) {}
    Status check(ikd_error code) const noexcept {
        if (code == IKD_OK) {
            return Status();
        }
        return Error(code, ikd_client_error_message(handle_));
    }

    ikd_client* handle_ = nullptr;
};

}  // namespace ikd

#endif  // IKD_CLIENT_HPP
