// A controller shaped like a ros2_control controller (on_configure /
// on_activate / update(time, period)), without ROS: it reads two wheel
// velocity state interfaces and a pose, and writes two wheel effort command
// interfaces, through dualctl.hpp. main() plays the controller manager and
// the hardware (a loaded Neurobot, the discrete model (6) of the paper).
//
// Build (after `cargo build --release -p dualctl-ffi`):
//   g++ -std=c++17 -Wall -Wextra -Werror -Iinclude examples/c/ros2_like_controller.cpp
//       target/release/libdualctl_ffi.a -lm -lpthread -ldl -o ros2_like_controller
// (one line), or with CMake / pkg-config (crates/ffi/README.md).
//
// In a ROS 2 package (crates/ffi/README.md, "ros2_control") the class derives
// from controller_interface::ControllerInterface and
//   - on_configure reads the parameters with get_node()->get_parameter(...)
//     into the Config below (period = the controller manager's update period);
//   - command_interface_configuration() returns {"left_wheel_joint/effort",
//     "right_wheel_joint/effort"}, state_interface_configuration() the two
//     "/velocity" interfaces (the pose comes from a subscription to an
//     odometry or motion-capture topic, kept in a realtime_tools::RealtimeBuffer);
//   - update() reads state_interfaces_[i].get_value() and calls
//     command_interfaces_[i].set_value(torque) instead of the pointers here;
//   - the plugin is exported with PLUGINLIB_EXPORT_CLASS(..., controller_interface::ControllerInterface)
//     and CMakeLists.txt adds find_package(dualctl) and
//     target_link_libraries(<target> dualctl::dualctl).
#include <cmath>
#include <cstdio>
#include <optional>

#include "dualctl.hpp"

namespace demo {

// Stand-ins for ros2_control's return types and interfaces.
enum class CallbackReturn { SUCCESS, ERROR };
enum class ReturnType { OK, ERROR };
struct Time {
    double seconds;
};
struct Duration {
    double seconds;
};

// The hardware's interfaces as the controller manager loans them.
struct Interfaces {
    const double *wheel_velocity[2];  // state: right, left (rad/s)
    const double *pose[3];            // x, y, phi from odometry / mocap
    double *wheel_effort[2];          // command: right, left (N m)
};

class DualAdaptiveController {
  public:
    CallbackReturn on_configure(double period, const Interfaces &io) {
        try {
            dualctl::Config cfg(DUALCTL_KIND_UT_DUA);
            cfg.raw.period = period;
            cfg.raw.safety = DUALCTL_SAFETY_ROBUST;  // NIS gate, frozen-sensor detection, ...
            cfg.raw.torque_limit = 6.0;
            controller_.emplace(cfg);  // allocates: here, never in update()
        } catch (const dualctl::Error &e) {
            std::fprintf(stderr, "on_configure: %s\n", e.what());
            return CallbackReturn::ERROR;
        }
        io_ = io;
        period_ = period;
        return CallbackReturn::SUCCESS;
    }

    CallbackReturn on_activate() {
        return controller_ && controller_->reset() == DUALCTL_OK ? CallbackReturn::SUCCESS
                                                                 : CallbackReturn::ERROR;
    }

    // The real-time loop: no allocation, no exception, no lock.
    ReturnType update(const Time &time, const Duration & /*period*/) {
        dualctl::Measurement m;
        m.pose = {*io_.pose[0], *io_.pose[1], *io_.pose[2]};
        m.nu = {*io_.wheel_velocity[0], *io_.wheel_velocity[1]};
        dualctl::Reference r{reference(time.seconds), reference(time.seconds + period_)};
        if (controller_->step(time.seconds, m, r, out_) != DUALCTL_OK) {
            *io_.wheel_effort[0] = *io_.wheel_effort[1] = 0.0;  // safe stop
            return ReturnType::ERROR;
        }
        *io_.wheel_effort[0] = out_.torque[0];
        *io_.wheel_effort[1] = out_.torque[1];
        return ReturnType::OK;
    }

    const dualctl::Output &last_output() const { return out_; }

    // The path: a 1 m circle at 0.3 m/s (a real controller subscribes to a path).
    static dualctl::RefSample reference(double t) {
        const double w = 0.3;
        return {{std::sin(w * t), 1.0 - std::cos(w * t), std::atan2(std::sin(w * t), std::cos(w * t))},
                0.3,
                w};
    }

  private:
    std::optional<dualctl::Controller> controller_;
    Interfaces io_{};
    double period_ = 0.05;
    dualctl::Output out_{};
};

// The hardware: a Neurobot with a 4 kg load 0.1 m ahead, viscous friction,
// the discrete model (6) under a zero-order hold, 10 substeps per period.
struct Robot {
    double r = 0.0625, b = 0.2295, m_w = 1.5, I_w = 0.0006, I_m = 0.01;
    double m_c = 25.0, d = 0.016, I_c = 0.55 + 21.0 * 0.016 * 0.016 + 4.0 * 0.084 * 0.084;
    double fr = 0.2, fl = 0.3;
    double pose[3] = {0.0, -0.1, 0.0}, nu[2] = {0.0, 0.0}, effort[2] = {0.0, 0.0};

    void advance(double T) {
        const double m = m_c + 2 * m_w, I = I_c + m_c * d * d + 2 * (I_m + m_w * b * b);
        const double k = r * r / (4 * b * b), a = k * (m * b * b + I) + I_w, c = k * (m * b * b - I);
        const double det = a * a - c * c, kv = m_c * d * r * r * r / (4 * b * b);
        const double ur = effort[0] - kv * (nu[0] * nu[1] - nu[1] * nu[1]) - fr * nu[0];
        const double ul = effort[1] - kv * (nu[0] * nu[1] - nu[0] * nu[0]) - fl * nu[1];
        const double v = 0.5 * r * (nu[0] + nu[1]), w = r * (nu[0] - nu[1]) / (2 * b);
        pose[0] += T * v * std::cos(pose[2]);
        pose[1] += T * v * std::sin(pose[2]);
        pose[2] = std::atan2(std::sin(pose[2] + T * w), std::cos(pose[2] + T * w));
        nu[0] += T * (a * ur - c * ul) / det;
        nu[1] += T * (-c * ur + a * ul) / det;
    }
};

}  // namespace demo

int main() {
    using namespace demo;
    Robot robot;
    const double period = 0.05;
    Interfaces io{{&robot.nu[0], &robot.nu[1]},
                  {&robot.pose[0], &robot.pose[1], &robot.pose[2]},
                  {&robot.effort[0], &robot.effort[1]}};
    DualAdaptiveController controller;
    if (controller.on_configure(period, io) != CallbackReturn::SUCCESS) return 1;
    if (controller.on_activate() != CallbackReturn::SUCCESS) return 1;

    // A bad parameter is refused in on_configure, with the library's message.
    DualAdaptiveController bad;
    if (bad.on_configure(-1.0, io) != CallbackReturn::ERROR) return 1;

    double error = 0.0;
    const int steps = static_cast<int>(40.0 / period);
    for (int k = 0; k <= steps; ++k) {
        const double t = k * period;
        if (controller.update(Time{t}, Duration{period}) != ReturnType::OK) return 1;
        const auto ref = DualAdaptiveController::reference(t);
        error = std::hypot(ref.pose[0] - robot.pose[0], ref.pose[1] - robot.pose[1]);
        if (k % 100 == 0)
            std::printf("t = %5.1f s  error = %.4f m  effort = (%+.3f, %+.3f) N m  update %d\n", t,
                        error, robot.effort[0], robot.effort[1],
                        static_cast<int>(controller.last_output().update()));
        for (int i = 0; i < 10; ++i) robot.advance(period / 10);
    }
    std::printf("dualctl %s: final tracking error %.4f m\n", dualctl::version().c_str(), error);
    return error < 0.05 ? 0 : 1;
}
