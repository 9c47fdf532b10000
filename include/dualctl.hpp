// dualctl.hpp: a header-only C++17 wrapper over the C ABI of dualctl.h.
//
//   dualctl::Config cfg;                       // the defaults (UT-DUA, Section IV-A)
//   cfg.raw.safety = DUALCTL_SAFETY_ROBUST;    // any field of dualctl_config
//   dualctl::Controller ctl(cfg);              // throws dualctl::Error on a bad setting
//   dualctl::Output out;
//   ctl.step(t, measurement, reference, out);  // noexcept, real-time safe
//   out.torque;                                // std::array<double, 2>, N m
//
// Errors: building a controller (the constructor, Config's) throws
// dualctl::Error, a std::runtime_error whose what() is the library's message
// (e.g. "controller.period = -1: must be in (0, 1] s") and whose status() is
// the dualctl_status. Calls meant for the control loop (step, reset,
// reset_estimate) are noexcept and return the dualctl_status instead: they
// throw nothing and allocate nothing, so they are safe on a real-time thread.
//
// Wheel pairs (std::array<double, 2>) are [right, left], as every array of
// dualctl.h: index DUALCTL_WHEEL_RIGHT = 0, DUALCTL_WHEEL_LEFT = 1 (the
// reverse of ros2_control's diff_drive_controller, which lists left then
// right: map joints by name, as examples/c/ros2_like_controller.hpp does).
//
// dualctl::Trajectory samples a scenario's reference trajectory (the
// simulator's own): trajectory.reference(t, period, r) fills the Reference
// of a step.
//
// Controller and Trajectory own their handles (RAII, move-only): the destructor frees it, a
// moved-from one holds none. Threads: as the C API (one handle, one
// thread at a time; different Controllers on different threads freely).
#ifndef DUALCTL_HPP
#define DUALCTL_HPP

#include <array>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "dualctl.h"

namespace dualctl {

/// This thread's last error message (dualctl_last_error).
inline std::string last_error() {
    std::size_t n = dualctl_last_error(nullptr, 0);
    std::string s(n + 1, '\0');
    dualctl_last_error(s.data(), s.size());
    s.resize(n);
    return s;
}

/// A failed call: what() is the library's message, status() its code.
class Error : public std::runtime_error {
  public:
    Error(dualctl_status status, const std::string &message)
        : std::runtime_error(message), status_(status) {}
    /// The status code of the failed call.
    dualctl_status status() const noexcept { return status_; }

  private:
    dualctl_status status_;
};

/// Throws Error with the last error message unless `s` is DUALCTL_OK.
inline void check(dualctl_status s) {
    if (s != DUALCTL_OK) throw Error(s, last_error());
}

/// The library's version ("0.1.0").
inline std::string version() { return dualctl_version(); }

/// A controller configuration: `raw` is the C struct, filled with the
/// defaults (change any field; they are validated when a Controller is built).
struct Config {
    dualctl_config raw{};
    Config() {
        raw.size = sizeof raw;
        check(dualctl_config_default(&raw));
    }
    /// The defaults with controller `kind`.
    explicit Config(dualctl_kind kind) : Config() { raw.kind = static_cast<uint32_t>(kind); }
};

/// The measurements at a step.
struct Measurement {
    /// Measured pose: x (m), y (m), phi (rad).
    std::array<double, 3> pose{};
    /// Measured wheel speeds [right, left] rad/s; both NaN: no sample.
    std::array<double, 2> nu{};
    /// y_k = nu_k - nu_{k-1} [right, left] when a sensor gives it directly.
    std::optional<std::array<double, 2>> y{};
    /// The torque really applied over the last period [right, left] (N m).
    std::optional<std::array<double, 2>> applied_torque{};
};

/// One sample of the reference: pose (x_r m, y_r m, phi_r rad), v_r m/s, omega_r rad/s.
struct RefSample {
    std::array<double, 3> pose{};
    double v = 0.0;
    double omega = 0.0;
};

/// The reference at t and at t + T.
struct Reference {
    RefSample now{};
    RefSample next{};
};

/// The result of a step: the torque, and the whole health record in `health`.
struct Output {
    /// The torque [right, left] N m to hold until the next step; always finite.
    std::array<double, 2> torque{};
    /// The kinematic law's wheel-speed command [right, left] rad/s.
    std::array<double, 2> nu_command{};
    /// The C output: update status, NIS, trace P, flags, counters.
    dualctl_output health{};
    /// What the estimator did.
    dualctl_update update() const noexcept { return static_cast<dualctl_update>(health.update); }
    /// Whether DUALCTL_FLAG_* `flag` is set.
    bool flag(uint32_t flag) const noexcept { return (health.flags & flag) != 0; }
};

/// A controller (RAII owner of a dualctl_controller handle; move-only).
class Controller {
  public:
    /// Builds the controller; throws Error on a rejected setting.
    explicit Controller(const Config &config) {
        check(dualctl_controller_new(&config.raw, &handle_));
    }
    Controller(const Controller &) = delete;
    Controller &operator=(const Controller &) = delete;
    Controller(Controller &&other) noexcept : handle_(std::exchange(other.handle_, nullptr)) {}
    Controller &operator=(Controller &&other) noexcept {
        if (this != &other) {
            dualctl_controller_free(&handle_);
            handle_ = std::exchange(other.handle_, nullptr);
        }
        return *this;
    }
    ~Controller() { dualctl_controller_free(&handle_); }

    /// One control step at time t (s); `out` is written on DUALCTL_OK.
    /// noexcept and allocation-free: for the real-time loop.
    dualctl_status step(double t, const Measurement &m, const Reference &r,
                        Output &out) noexcept {
        dualctl_measurement cm{};
        cm.size = sizeof cm;
        for (std::size_t i = 0; i < 3; ++i) cm.pose[i] = m.pose[i];
        for (std::size_t i = 0; i < 2; ++i) cm.nu[i] = m.nu[i];
        if (m.y) {
            cm.has_y = 1;
            for (std::size_t i = 0; i < 2; ++i) cm.y[i] = (*m.y)[i];
        }
        if (m.applied_torque) {
            cm.has_applied_torque = 1;
            for (std::size_t i = 0; i < 2; ++i) cm.applied_torque[i] = (*m.applied_torque)[i];
        }
        dualctl_reference cr{};
        cr.size = sizeof cr;
        cr.now = sample(r.now);
        cr.next = sample(r.next);
        out.health.size = sizeof out.health;
        dualctl_status s = dualctl_controller_step(handle_, t, &cm, &cr, &out.health);
        if (s == DUALCTL_OK) {
            out.torque = {out.health.torque[0], out.health.torque[1]};
            out.nu_command = {out.health.nu_command[0], out.health.nu_command[1]};
        }
        return s;
    }

    /// Forgets all history (the state after construction). noexcept.
    dualctl_status reset() noexcept { return dualctl_controller_reset(handle_); }

    /// Resets the estimate to its initial value. noexcept.
    dualctl_status reset_estimate() noexcept {
        return dualctl_controller_reset_estimate(handle_, nullptr, 0, nullptr, 0);
    }

    /// Resets the estimate to z (N entries) and P (N x N, column-major). noexcept.
    dualctl_status reset_estimate(const std::vector<double> &z,
                                  const std::vector<double> &p) noexcept {
        return dualctl_controller_reset_estimate(handle_, z.data(), z.size(), p.data(), p.size());
    }

    /// Copies the estimate out: z (N entries) and P (N x N, row-major; P is
    /// exactly symmetric, so also the column-major layout reset_estimate
    /// reads), both resized to fit. Allocates when they are too small (call
    /// it at shutdown, or with vectors sized once); throws Error (status
    /// DUALCTL_ERR_NOT_ADAPTIVE for NTNA and PTNA).
    void estimate(std::vector<double> &z, std::vector<double> &p) const {
        std::size_t n = parameters();
        z.resize(n);
        p.resize(n * n);
        check(dualctl_controller_estimate(handle_, z.data(), z.size(), p.data(), p.size()));
    }

    /// N = 5 L + 2 estimated parameters (0 for NTNA and PTNA).
    std::size_t parameters() const {
        std::size_t n = 0;
        check(dualctl_controller_parameters(handle_, &n));
        return n;
    }

    /// The C handle (for calls this wrapper does not cover); still owned here.
    dualctl_controller *get() const noexcept { return handle_; }

  private:
    static dualctl_ref_sample sample(const RefSample &s) noexcept {
        dualctl_ref_sample c{};
        for (std::size_t i = 0; i < 3; ++i) c.pose[i] = s.pose[i];
        c.v = s.v;
        c.omega = s.omega;
        return c;
    }

    dualctl_controller *handle_ = nullptr;
};

/// A trajectory configuration: `raw` is the C struct, filled with the
/// defaults of a scenario's [trajectory] (the demanding trajectory).
struct TrajectoryConfig {
    dualctl_trajectory_config raw{};
    TrajectoryConfig() {
        raw.size = sizeof raw;
        check(dualctl_trajectory_default(&raw));
    }
    /// The defaults with trajectory `kind`.
    explicit TrajectoryConfig(dualctl_trajectory_kind kind) : TrajectoryConfig() {
        raw.kind = static_cast<uint32_t>(kind);
    }
};

/// A reference trajectory (RAII owner of a dualctl_trajectory; move-only):
/// the simulator's trajectory, sampled at any t.
class Trajectory {
  public:
    /// Builds it (the waypoints of `config.raw` are copied); throws Error on
    /// a rejected setting.
    explicit Trajectory(const TrajectoryConfig &config) {
        check(dualctl_trajectory_new(&config.raw, &handle_));
    }
    Trajectory(const Trajectory &) = delete;
    Trajectory &operator=(const Trajectory &) = delete;
    Trajectory(Trajectory &&other) noexcept : handle_(std::exchange(other.handle_, nullptr)) {}
    Trajectory &operator=(Trajectory &&other) noexcept {
        if (this != &other) {
            dualctl_trajectory_free(&handle_);
            handle_ = std::exchange(other.handle_, nullptr);
        }
        return *this;
    }
    ~Trajectory() { dualctl_trajectory_free(&handle_); }

    /// The reference at t (s) into `out`. noexcept, allocation-free.
    dualctl_status sample(double t, RefSample &out) const noexcept {
        dualctl_ref_sample c{};
        dualctl_status s = dualctl_trajectory_sample(handle_, t, &c);
        if (s == DUALCTL_OK) out = of(c);
        return s;
    }

    /// The reference of a step: at t and at t + period. noexcept,
    /// allocation-free.
    dualctl_status reference(double t, double period, Reference &out) const noexcept {
        dualctl_reference c{};
        c.size = sizeof c;
        dualctl_status s = dualctl_trajectory_reference(handle_, t, period, &c);
        if (s == DUALCTL_OK) out = {of(c.now), of(c.next)};
        return s;
    }

    /// Its duration (s).
    double duration() const {
        double d = 0.0;
        check(dualctl_trajectory_duration(handle_, &d));
        return d;
    }

    /// The C handle; still owned here.
    dualctl_trajectory *get() const noexcept { return handle_; }

  private:
    static RefSample of(const dualctl_ref_sample &c) noexcept {
        return {{c.pose[0], c.pose[1], c.pose[2]}, c.v, c.omega};
    }

    dualctl_trajectory *handle_ = nullptr;
};

/// The C ABI version of the loaded library (DUALCTL_ABI_VERSION of the
/// header it was built with, the N of libdualctl_ffi.so.N).
inline uint32_t abi_version() noexcept { return dualctl_abi_version(); }

}  // namespace dualctl

#endif  // DUALCTL_HPP
