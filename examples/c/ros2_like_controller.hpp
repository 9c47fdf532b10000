// A controller shaped like a ros2_control controller (on_configure /
// on_activate / update(time, period)), without ROS, through dualctl.hpp; and
// the hardware it drives in the examples (a loaded Neurobot, the discrete
// model (6) of the paper). Used by examples/c/ros2_like_controller.cpp and by
// the wheel-order test crates/ffi/tests/c/wheel_order.cpp.
//
// Wheel order. Every wheel pair of dualctl.h is [right, left] (index
// DUALCTL_WHEEL_RIGHT = 0, DUALCTL_WHEEL_LEFT = 1), the core's order.
// ros2_control's diff_drive_controller names the wheels the other way round
// (parameters left_wheel_names, then right_wheel_names), and a hardware
// interface lists its joints in the URDF's order. So the controller never
// takes an interface by its position: on_configure looks each joint's
// "/velocity" state and "/effort" command interface up by name (the
// parameters left_wheel_name and right_wheel_name) and stores it at the
// dualctl index of that wheel. update() also checks the mapping at run time:
// the heading rate the mapped wheel speeds imply, r (nu_right - nu_left) /
// (2 b), must turn the same way as the measured pose; if they disagree (the
// left and right joint names swapped) the controller latches a wheel-order
// fault, commands zero effort and returns ERROR.
//
// In a ROS 2 package (crates/ffi/README.md, "ros2_control") the class derives
// from controller_interface::ControllerInterface and
//   - on_configure reads the parameters with get_node()->get_parameter(...)
//     into Parameters (period = the controller manager's update period);
//   - command_interface_configuration() returns {left + "/effort", right +
//     "/effort"} and state_interface_configuration() the two "/velocity"
//     interfaces, built from the two joint names (the pose comes from a
//     subscription to an odometry or motion-capture topic, kept in a
//     realtime_tools::RealtimeBuffer);
//   - on_activate finds each loaned interface by get_name() (as find() below)
//     in command_interfaces_ / state_interfaces_, whatever their order;
//   - update() calls get_value() / set_value() on those instead of the
//     pointers here;
//   - the plugin is exported with PLUGINLIB_EXPORT_CLASS(..., controller_interface::ControllerInterface)
//     and CMakeLists.txt adds find_package(dualctl) and
//     target_link_libraries(<target> dualctl::dualctl).
#ifndef DUALCTL_ROS2_LIKE_CONTROLLER_HPP
#define DUALCTL_ROS2_LIKE_CONTROLLER_HPP

#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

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

// A loaned interface, named "<joint>/<interface>" as ros2_control names it.
struct StateInterface {
    std::string name;
    const double *value;
};
struct CommandInterface {
    std::string name;
    double *value;
};

// What the controller manager hands over: the interfaces in the hardware's
// order (not the controller's), and the pose x, y, phi from odometry / mocap.
struct Hardware {
    std::vector<StateInterface> state;
    std::vector<CommandInterface> command;
    const double *pose[3];
};

// The controller's parameters: the joints by name, as diff_drive_controller's
// left_wheel_names / right_wheel_names.
struct Parameters {
    std::string left_wheel_name = "left_wheel_joint";
    std::string right_wheel_name = "right_wheel_joint";
    double period = 0.05;
};

class DualAdaptiveController {
  public:
    CallbackReturn on_configure(const Parameters &params, const Hardware &hw) {
        // The joints by name, stored at dualctl's index of each wheel.
        const std::string *joint[2] = {nullptr, nullptr};
        joint[DUALCTL_WHEEL_RIGHT] = &params.right_wheel_name;
        joint[DUALCTL_WHEEL_LEFT] = &params.left_wheel_name;
        for (std::size_t w = 0; w < 2; ++w) {
            velocity_[w] = find(hw.state, *joint[w] + "/velocity");
            effort_[w] = find(hw.command, *joint[w] + "/effort");
            if (!velocity_[w] || !effort_[w]) {
                std::fprintf(stderr, "on_configure: no interface %s/velocity or %s/effort\n",
                             joint[w]->c_str(), joint[w]->c_str());
                return CallbackReturn::ERROR;
            }
        }
        try {
            dualctl::Config cfg(DUALCTL_KIND_UT_DUA);
            cfg.raw.period = params.period;
            cfg.raw.safety = DUALCTL_SAFETY_ROBUST;  // NIS gate, frozen-sensor detection, ...
            cfg.raw.torque_limit = 6.0;
            controller_.emplace(cfg);  // allocates: here, never in update()
            // The path: a 1 m circle at 0.3 m/s, counter-clockwise (a real
            // controller may take a scenario's [trajectory] from parameters).
            dualctl::TrajectoryConfig path(DUALCTL_TRAJECTORY_CIRCLE);
            path.raw.radius = 1.0;
            path.raw.speed = 0.3;
            trajectory_.emplace(path);
            r_ = cfg.raw.robot_r;
            b_ = cfg.raw.robot_b;
        } catch (const dualctl::Error &e) {
            std::fprintf(stderr, "on_configure: %s\n", e.what());
            return CallbackReturn::ERROR;
        }
        pose_ = {hw.pose[0], hw.pose[1], hw.pose[2]};
        period_ = params.period;
        return CallbackReturn::SUCCESS;
    }

    CallbackReturn on_activate() {
        check_ = {};
        fault_ = false;
        return controller_ && controller_->reset() == DUALCTL_OK ? CallbackReturn::SUCCESS
                                                                 : CallbackReturn::ERROR;
    }

    // The real-time loop: no allocation, no exception, no lock.
    ReturnType update(const Time &time, const Duration & /*period*/) {
        dualctl::Measurement m;
        m.pose = {*pose_[0], *pose_[1], *pose_[2]};
        for (std::size_t w = 0; w < 2; ++w) m.nu[w] = *velocity_[w];
        check_wheel_order(m);
        if (fault_ || trajectory_->reference(time.seconds, period_, ref_) != DUALCTL_OK ||
            controller_->step(time.seconds, m, ref_, out_) != DUALCTL_OK) {
            for (double *e : effort_) *e = 0.0;  // safe stop
            return ReturnType::ERROR;
        }
        for (std::size_t w = 0; w < 2; ++w) *effort_[w] = out_.torque[w];
        return ReturnType::OK;
    }

    // At shutdown (ros2_control: on_deactivate or on_cleanup): the learned
    // weights z and their covariance P, to be stored and given to a new
    // controller's reset_estimate at the next start. Allocates.
    void save_estimate(std::vector<double> &z, std::vector<double> &p) const {
        controller_->estimate(z, p);
    }

    const dualctl::Output &last_output() const { return out_; }
    const dualctl::Reference &last_reference() const { return ref_; }
    // The mapped wheel speeds turned the other way than the pose: the left
    // and right joints are swapped (latched until on_activate).
    bool wheel_order_fault() const { return fault_; }

  private:
    template <class I>
    static auto find(const std::vector<I> &interfaces, const std::string &name)
        -> decltype(interfaces[0].value) {
        for (const I &i : interfaces)
            if (i.name == name) return i.value;
        return nullptr;
    }

    // The heading rate of the mapped wheel speeds against the pose's, over
    // the steps where the robot turns: their normalised correlation is
    // about +1 with the right mapping and -1 with the wheels swapped.
    void check_wheel_order(const dualctl::Measurement &m) {
        const double w_wheels =
            r_ * (m.nu[DUALCTL_WHEEL_RIGHT] - m.nu[DUALCTL_WHEEL_LEFT]) / (2.0 * b_);
        if (check_.has_previous) {
            const double d = m.pose[2] - check_.phi;
            const double w_pose = std::atan2(std::sin(d), std::cos(d)) / period_;
            if (std::isfinite(w_wheels) && std::isfinite(w_pose)) {
                check_.cross += w_wheels * w_pose;
                check_.wheels += w_wheels * w_wheels;
                check_.pose += w_pose * w_pose;
                ++check_.n;
            }
        }
        check_.phi = m.pose[2];
        check_.has_previous = std::isfinite(m.pose[2]);
        // Judged once the pose has turned (mean |omega| above 0.05 rad/s
        // over at least 20 steps).
        if (check_.n >= 20 && check_.pose > check_.n * 0.05 * 0.05 &&
            check_.cross < -0.5 * std::sqrt(check_.wheels * check_.pose))
            fault_ = true;
    }

    struct WheelOrderCheck {
        double phi = 0.0, cross = 0.0, wheels = 0.0, pose = 0.0;
        long n = 0;
        bool has_previous = false;
    };

    std::optional<dualctl::Controller> controller_;
    std::optional<dualctl::Trajectory> trajectory_;
    std::array<const double *, 2> velocity_{};  // [DUALCTL_WHEEL_RIGHT], [DUALCTL_WHEEL_LEFT]
    std::array<double *, 2> effort_{};          // the same order
    std::array<const double *, 3> pose_{};
    double period_ = 0.05, r_ = 0.0, b_ = 0.0;
    dualctl::Reference ref_{};
    dualctl::Output out_{};
    WheelOrderCheck check_{};
    bool fault_ = false;
};

// The hardware: a Neurobot with a 4 kg load 0.1 m ahead, viscous friction,
// the discrete model (6) under a zero-order hold. Its state is indexed by
// dualctl's wheel order (the model's nu = [nu_r, nu_l]).
struct Robot {
    double r = 0.0625, b = 0.2295, m_w = 1.5, I_w = 0.0006, I_m = 0.01;
    double m_c = 25.0, d = 0.016, I_c = 0.55 + 21.0 * 0.016 * 0.016 + 4.0 * 0.084 * 0.084;
    double fr = 0.2, fl = 0.3;
    double pose[3] = {0.0, -0.1, 0.0};
    double nu[2] = {0.0, 0.0}, effort[2] = {0.0, 0.0};  // [right, left]

    // The interfaces as a diff-drive URDF lists its joints: left, then right.
    Hardware interfaces() {
        const int L = DUALCTL_WHEEL_LEFT, R = DUALCTL_WHEEL_RIGHT;
        return {{{"left_wheel_joint/velocity", &nu[L]}, {"right_wheel_joint/velocity", &nu[R]}},
                {{"left_wheel_joint/effort", &effort[L]}, {"right_wheel_joint/effort", &effort[R]}},
                {&pose[0], &pose[1], &pose[2]}};
    }

    void advance(double T) {
        const int L = DUALCTL_WHEEL_LEFT, R = DUALCTL_WHEEL_RIGHT;
        const double m = m_c + 2 * m_w, I = I_c + m_c * d * d + 2 * (I_m + m_w * b * b);
        const double k = r * r / (4 * b * b), a = k * (m * b * b + I) + I_w, c = k * (m * b * b - I);
        const double det = a * a - c * c, kv = m_c * d * r * r * r / (4 * b * b);
        const double ur = effort[R] - kv * (nu[R] * nu[L] - nu[L] * nu[L]) - fr * nu[R];
        const double ul = effort[L] - kv * (nu[R] * nu[L] - nu[R] * nu[R]) - fl * nu[L];
        const double v = 0.5 * r * (nu[R] + nu[L]), w = r * (nu[R] - nu[L]) / (2 * b);
        pose[0] += T * v * std::cos(pose[2]);
        pose[1] += T * v * std::sin(pose[2]);
        pose[2] = std::atan2(std::sin(pose[2] + T * w), std::cos(pose[2] + T * w));
        nu[R] += T * (a * ur - c * ul) / det;
        nu[L] += T * (-c * ur + a * ul) / det;
    }
};

}  // namespace demo

#endif  // DUALCTL_ROS2_LIKE_CONTROLLER_HPP
